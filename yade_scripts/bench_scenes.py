"""The scenes that yade_scripts/bench.py times: one case, prepared once, one scene per variant.

Builds the full three-bag scene of one case (BiaxialTest: build, grow, consolidate,
start_shear), saves that state once (O.save to a temporary file), and loads the SAME
state into one YADE scene per variant (O.addScene / O.switchToScene):

    nolinks           bag particles present, links off (BagLinks.active = False; its
                      PyRunner still runs and returns at once).  The bags then open
                      under the discs' pressure and the scene loses contacts, so this
                      scene is also cheaper for that reason; the engine's own cost is
                      its execTime (engine_share in the output)
    python_reference  the Python link engine as it was before optimisation: the
                      BagLinks of git revision 8dd0d29, its bagmodel package
                      extracted with `git archive` and imported under another name
                      (reference_links; needs a git checkout)
    python            the Python link engine as it is (BagLinks.step)
    native            YADE's WirePM between the same pairs (yade_scripts/native_links.py;
                      the Python engine's PyRunner is dead)

Index: VARIANTS, PREP_OVERRIDES (the preparation caps per preset), prepare (build and
save one case), reference_links (the "before" engine), load_variant (one scene set up
as one variant), Scenes (all of them, and switching between them).  YADE is imported
inside the functions, so the module imports without it (bench.py imports it after
putting the repository root on sys.path).
"""
import copy
import os
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

#: the variants of the module docstring, in that order
VARIANTS = ("nolinks", "python_reference", "python", "native")
# Preparation caps per preset: the step cost needs a consolidated-looking state, not
# the paper's full preparation (40 000 growth steps, up to 2e6 consolidation steps at
# dt = 5e-7 s would take hours).  Recorded in the output.
PREP_OVERRIDES = {"paper": {"growth_steps": 8000, "consolidation_max_steps": 6000}}

REFERENCE_REV = "8dd0d29"      # the link engine before optimisation (docs/benchmarks.md)


def reference_links(links, rev=REFERENCE_REV):
    """A BagLinks of git revision ``rev`` carrying the state of ``links`` (a BagLinks).

    The revision's bagmodel package is extracted with ``git archive`` into a temporary
    folder as the package ``bagmodel_<rev>`` and imported from there, so the benchmark's
    "before" engine is the code of that revision itself, not a copy kept here."""
    import importlib
    import io
    import subprocess
    import tarfile
    pkg = f"bagmodel_{rev}"
    if pkg not in sys.modules:
        try:
            data = subprocess.run(["git", "-C", ROOT, "archive", rev, "bagmodel"], capture_output=True,
                                  check=True, timeout=60).stdout
        except (OSError, subprocess.SubprocessError) as exc:
            raise RuntimeError(f"variant python_reference needs git revision {rev} of the repository "
                               f"({exc}); leave it out with --variants") from None
        tmp = tempfile.mkdtemp(prefix="soilbag-bench-")
        with tarfile.open(fileobj=io.BytesIO(data)) as tf:
            tf.extractall(tmp)
        os.rename(os.path.join(tmp, "bagmodel"), os.path.join(tmp, pkg))
        sys.path.insert(0, tmp)
    old = importlib.import_module(f"{pkg}.yade_adapter")
    bag_ids, rests, off = [], [], 0
    for n in links.n_per_bag:
        bag_ids.append(links.ids[off:off + n].tolist())
        rests.append(links.rest[off:off + n])
        off += n
    ref = old.BagLinks(bag_ids, rests, links.k, links.eta, links.strength)
    ref.restore(links.state())
    return ref


def prepare(preset_name, delta, sigma3, overrides, log):
    """Build, grow, consolidate and start the shear of one case; save it.

    Returns (test, path of the saved scene, deep copy of the Python-side state, seconds)."""
    from bagmodel.parameters import load_preset
    from yade_scripts.scene import BiaxialTest
    from yade import O
    preset = load_preset(preset_name, overrides=overrides)
    test = BiaxialTest(preset, delta, sigma3, log=log)
    t0 = time.time()
    test.build()
    test.grow()
    test.consolidate()
    test.start_shear()
    prep_s = time.time() - t0
    folder = tempfile.mkdtemp(prefix="soilbag-bench-")
    path = os.path.join(folder, "state.yade.gz")
    O.save(path)
    state = copy.deepcopy(test.checkpoint_state())
    return test, path, state, prep_s


def load_variant(test, path, state, variant):
    """Load the saved state into the current scene and set it up as ``variant``."""
    from yade import O
    from yade_scripts import native_links
    O.load(path)
    test.restore_state(copy.deepcopy(state))
    links = test.links
    if variant == "nolinks":
        links.active = False
    elif variant == "python_reference":
        from bagmodel import yade_adapter as ya
        links = test.links = reference_links(links)
        ya.register("bag_links", links)
    elif variant == "native":
        native_links.install(links)
    return links


class Scenes:
    """One YADE scene per variant, all loaded from the same saved state.

    The scenes' PyRunners find their Python objects in __main__._soilbag_objects, one
    dict for all scenes: activate() switches scene and puts that scene's objects back.
    """

    def __init__(self, preset, delta, sigma3, path, state, variants, log):
        import __main__
        from yade_scripts.scene import BiaxialTest
        from yade import O
        self.index, self.tests, self.objects = {}, {}, {}
        for k, v in enumerate(variants):
            idx = O.thisScene if k == 0 else O.addScene()
            O.switchToScene(idx)
            t = BiaxialTest(preset, delta, sigma3, log=log)
            load_variant(t, path, state, v)
            self.index[v], self.tests[v] = idx, t
            self.objects[v] = dict(__main__._soilbag_objects)

    def activate(self, v):
        """Switch to the scene of variant ``v``, put its Python objects back; returns its BiaxialTest."""
        import __main__
        from yade import O
        O.switchToScene(self.index[v])
        __main__._soilbag_objects.update(self.objects[v])
        return self.tests[v]
