"""The type stubs (armcal.pyi) describe the module that is actually built."""

import ast
import inspect
import pathlib

import pytest

import armcal

STUB = pathlib.Path(__file__).resolve().parents[1] / "armcal.pyi"


def stub_functions():
    tree = ast.parse(STUB.read_text())
    return {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef) and not n.name.startswith("_")}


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



HEAD = "import armcal\narm = armcal.Arm.from_toml('ur5.toml')\n"
# The three cases a researcher hit (each fails at run time on a spatial arm, a spatial
# result, and a plan's UnusableResultError), and one that is right.
MISLEADING = {
    "lengths": "x: float = arm.lengths[0]\n",
    "dl": "r = armcal.identify(arm, 'meas.csv')\nx: float = r['dl'][0]\n",
    "result": "try:\n    armcal.plan(arm, 3)\nexcept armcal.UnusableResultError as e:\n    q = e.result['q']\n",
}
RIGHT = "r = armcal.identify(arm, 'meas.csv')\nx = r['parameters'][0]['estimate'] + 1.0\n"


@pytest.fixture(scope="module")
def mypy_errors(tmp_path_factory):
    """mypy --strict's errors on each case and example, by file name, from one run
    (skipped where mypy is not installed; scripts/test installs it)."""
    import importlib.util
    import subprocess
    import sys

    if importlib.util.find_spec("mypy") is None:
        pytest.skip("mypy is not installed (scripts/test installs it)")
    d = tmp_path_factory.mktemp("mypy")
    files = {f"case_{k}.py": HEAD + v for k, v in MISLEADING.items()}
    files["case_right.py"] = HEAD + RIGHT
    root = STUB.parents[2] / "examples"
    for name in ("notebook.py", "spatial_notebook.py"):
        files[name] = (root / name).read_text()
    for name, text in files.items():
        (d / name).write_text(text)
    r = subprocess.run(
        [sys.executable, "-m", "mypy", "--strict", "--no-incremental", *[str(d / n) for n in files]],
        capture_output=True,
        text=True,
    )
    errors = {n: [line for line in r.stdout.splitlines() if line.startswith(str(d / n)) and ": error:" in line] for n in files}
    return errors


def test_mypy_flags_what_fails_at_run_time(mypy_errors):
    for k in MISLEADING:
        assert mypy_errors[f"case_{k}.py"], k
    assert not mypy_errors["case_right.py"], mypy_errors["case_right.py"]


def test_the_examples_pass_mypy_strict(mypy_errors):
    for name in ("notebook.py", "spatial_notebook.py"):
        assert not mypy_errors[name], mypy_errors[name]


def test_stubtest_is_clean():
    """mypy's stubtest finds the stubs and the built module in agreement (the
    extension submodule `armcal.armcal` is maturin's and has no stub of its own)."""
    import importlib.util
    import subprocess
    import sys

    if importlib.util.find_spec("mypy") is None:
        pytest.skip("mypy is not installed (scripts/test installs it)")
    allow = STUB.parent / "stubtest-allowlist.txt"
    r = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "armcal", "--allowlist", str(allow)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stdout + r.stderr
