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
