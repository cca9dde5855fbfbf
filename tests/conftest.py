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

# The files that run YADE cases, longest first (seconds of one worker, measured on a clean
# clone): `make test` hands whole files to its two workers in collection order
# (`--dist loadfile`), so a long file collected last (test_stability.py, alphabetically
# near the end) left one worker idle for minutes; started first, the short files fill in
# around them.
LONGEST_FIRST = ("test_stability.py", "test_biaxial_cli.py", "test_precision.py", "test_preparation.py",
                 "test_batch.py", "test_stop_rule.py", "test_interface_shear.py", "test_yade_batch.py",
                 "test_bench.py", "test_analysis.py", "test_periodic.py", "test_wrapped_soil.py",
                 "test_uncertainty.py", "test_pair_contacts.py")


def pytest_collection_modifyitems(session, config, items):
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    order = {id(item): k for k, item in enumerate(items)}
    items.sort(key=lambda it: (rank.get(os.path.basename(str(it.fspath)), len(rank)), order[id(it)]))
