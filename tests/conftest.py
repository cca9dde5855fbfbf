import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

# YADE scenes in the test process run on one thread, as every case does (the runner sets
# OMP_NUM_THREADS=1): with OpenMP threads on a loaded 2-core machine one preparation took
# 140 s instead of 5, and its positions differed between two identical runs by 1e-5 m.
# Read by OpenMP when yade is first imported, hence here, before any test module.
os.environ.setdefault("OMP_NUM_THREADS", "1")
