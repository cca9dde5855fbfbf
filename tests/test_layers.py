"""The layers of the code: analysis reads files, not drivers; the model needs no simulator.

Every import statement is read from the source (those inside functions too), so an import
made only on some path is caught as well as one at the top of a module."""
import ast
import glob
import os
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PY = "/usr/bin/python3"


def imported_modules(path):
    """Every module name an import statement of ``path`` names (absolute imports; a relative
    import is named by the package it resolves to)."""
    package = os.path.basename(os.path.dirname(path))
    names = set()
    for node in ast.walk(ast.parse(open(path, encoding="utf-8").read(), path)):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            names.add(node.module if node.level == 0 else f"{package}.{node.module or ''}".rstrip("."))
    return names


def _offending(paths, banned):
    out = {}
    for p in paths:
        bad = sorted(m for m in imported_modules(p) if any(m == b or m.startswith(b + ".") for b in banned))
        if bad:
            out[os.path.relpath(p, ROOT)] = bad
    return out


def test_the_import_reader_sees_imports_inside_functions(tmp_path):
    src = tmp_path / "pkg" / "mod.py"
    src.parent.mkdir()
    src.write_text("import os\n\ndef f():\n    from yade_scripts.reuse import copy_run\n    import yade\n"
                   "    from . import sibling\n")
    assert imported_modules(str(src)) == {"os", "yade_scripts.reuse", "yade", "pkg"}
    assert _offending([str(src)], ("yade_scripts", "yade")) == {os.path.relpath(str(src), ROOT):
                                                                 ["yade", "yade_scripts.reuse"]}


def test_analysis_imports_no_driver_and_no_yade():
    paths = sorted(glob.glob(os.path.join(ROOT, "analysis", "*.py")))
    assert len(paths) > 10
    assert _offending(paths, ("yade_scripts", "yade")) == {}


def test_the_model_imports_yade_only_in_its_adapter_and_no_driver():
    paths = [p for p in sorted(glob.glob(os.path.join(ROOT, "bagmodel", "*.py")))
             if os.path.basename(p) != "yade_adapter.py"]
    assert _offending(paths, ("yade_scripts", "yade")) == {}


def test_a_case_identity_needs_no_command_line_parser():
    path = os.path.join(ROOT, "bagmodel", "case_identity.py")
    assert _offending([path], ("argparse", "yade", "yade_scripts", "bagmodel.cli")) == {}


@pytest.mark.parametrize("module", ["analysis.cost", "analysis.run", "analysis.load", "analysis.accuracy_report"])
def test_importing_analysis_loads_no_driver(module):
    code = (f"import sys, {module}; bad = sorted(m for m in sys.modules if m.split('.')[0] in "
            "('yade_scripts', 'yade')); print(bad)")
    p = subprocess.run([PY, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "[]", p.stdout
