"""The type stubs (armcal.pyi) describe the module that is actually built."""

import ast
import inspect
import pathlib

import armcal

STUB = pathlib.Path(__file__).resolve().parents[1] / "armcal.pyi"


def stub_functions():
    tree = ast.parse(STUB.read_text())
    return {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}


def params(fn: ast.FunctionDef):
    a = fn.args
    return [p.arg for p in a.posonlyargs + a.args], [p.arg for p in a.kwonlyargs]


def test_every_function_has_a_stub_with_its_parameters():
    stubs = stub_functions()
    public = {n for n in dir(armcal) if not n.startswith("_") and inspect.isbuiltin(getattr(armcal, n))}
    assert public == set(stubs), public ^ set(stubs)
    for name, fn in stubs.items():
        sig = inspect.signature(getattr(armcal, name))
        positional = [p.name for p in sig.parameters.values() if p.kind is not p.KEYWORD_ONLY]
        keyword = [p.name for p in sig.parameters.values() if p.kind is p.KEYWORD_ONLY]
        assert (positional, keyword) == params(fn), name


def test_stub_defaults_are_the_runtime_defaults():
    for name, fn in stub_functions().items():
        sig = inspect.signature(getattr(armcal, name))
        a = fn.args
        for p, d in zip(a.kwonlyargs, a.kw_defaults):
            if d is not None:
                assert sig.parameters[p.arg].default == ast.literal_eval(d), f"{name}({p.arg})"


def test_every_function_documents_its_units():
    for name in stub_functions():
        doc = getattr(armcal, name).__doc__
        assert doc and "degrees" in doc, name


def _mypy(tmp_path, code):
    """mypy --strict's verdict on `code` (skipped where mypy is not installed)."""
    import subprocess
    import sys

    api = __import__("importlib").util.find_spec("mypy")
    if api is None:
        import pytest

        pytest.skip("mypy is not installed (scripts/test installs it)")
    f = tmp_path / "case.py"
    f.write_text(code)
    r = subprocess.run([sys.executable, "-m", "mypy", "--strict", "--no-incremental", str(f)], capture_output=True, text=True)
    return r.returncode, r.stdout


def test_mypy_flags_what_fails_at_run_time(tmp_path):
    """The three cases a researcher hit: each type-checks no more (they fail at run
    time on a spatial arm, a spatial result, and a plan's UnusableResultError)."""
    head = "import armcal\narm = armcal.Arm.from_toml('ur5.toml')\n"
    for case in (
        "x: float = arm.lengths[0]\n",
        "r = armcal.identify(arm, 'meas.csv')\nx: float = r['dl'][0]\n",
        "try:\n    armcal.plan(arm, 3)\nexcept armcal.UnusableResultError as e:\n    q = e.result['q']\n",
    ):
        code, out = _mypy(tmp_path, head + case)
        assert code != 0 and "error" in out, case
    code, out = _mypy(tmp_path, head + "r = armcal.identify(arm, 'meas.csv')\nx = r['parameters'][0]['estimate'] + 1.0\n")
    assert code == 0, out


def test_the_examples_pass_mypy_strict(tmp_path):
    root = STUB.parents[2] / "examples"
    for name in ("notebook.py", "spatial_notebook.py"):
        code, out = _mypy(tmp_path, (root / name).read_text())
        assert code == 0, f"{name}: {out}"
