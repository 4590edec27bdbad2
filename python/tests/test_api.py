"""Help that a numpy user expects: every public function, class and method has a
numpy-style docstring (Parameters where it takes any, Returns where it gives a value,
an example), `help()` shows no Rust source file, and the .pyi stubs name what the
module has, with the same parameters and defaults."""

import ast
import inspect
import pathlib
import pydoc
import re

import pytest

import sedof

STUBS = pathlib.Path(sedof.__file__).with_name("__init__.pyi")
PUBLIC = [n for n in sedof.__all__ if n != "__version__"]


def public_members(cls):
    """(name, object) of the public methods and properties a class defines itself
    (not its data: the exceptions' class-level defaults, the documents' UNITS)."""
    return [
        (k, v)
        for k, v in vars(cls).items()
        if not k.startswith("_") and (callable(v) or inspect.isdatadescriptor(v) or isinstance(v, staticmethod))
    ]


def callables():
    """Every public function and method, with a name for messages."""
    out = []
    for name in PUBLIC:
        obj = getattr(sedof, name)
        if inspect.isclass(obj):
            for k, v in public_members(obj):
                f = v.__func__ if isinstance(v, (staticmethod, classmethod)) else v
                if callable(f):
                    out.append((f"{name}.{k}", f))
        else:
            out.append((name, obj))
    try:
        import sedof.dask as sd
    except ImportError:
        return out
    out += [(f"dask.{n}", getattr(sd, n)) for n in sd.__all__ if not inspect.isclass(getattr(sd, n))]
    return out


def params_of(f):
    try:
        sig = inspect.signature(f)
    except (TypeError, ValueError):
        return []
    return [p for p in sig.parameters.values() if p.name != "self"]


@pytest.mark.parametrize("name, f", callables(), ids=[n for n, _ in callables()])
def test_every_public_function_has_a_numpy_style_docstring(name, f):
    doc = inspect.getdoc(f) or ""
    assert doc, f"{name}: no docstring"
    assert "Examples\n--------" in doc, f"{name}: no Examples section"
    if params_of(f):
        assert "Parameters\n----------" in doc, f"{name}: no Parameters section"
    if name not in ("Run.write_mcap", "Run.write_csv"):
        assert "Returns\n-------" in doc, f"{name}: no Returns section"


@pytest.mark.parametrize("name", PUBLIC)
def test_every_public_class_and_function_is_documented_and_help_names_no_rust_file(name):
    obj = getattr(sedof, name)
    doc = inspect.getdoc(obj) or ""
    assert len(doc) > 40, name
    if inspect.isclass(obj):
        assert "Examples\n--------" in doc, f"{name}: no Examples section"
    text = pydoc.render_doc(obj, renderer=pydoc.plaintext)
    assert not re.search(r"\b[a-z_]+\.rs\b", text), f"help({name}) names a Rust source file"
    assert "crate::" not in text and "sedof_core::" not in text, f"help({name}) names Rust items"


def stub_tree():
    return ast.parse(STUBS.read_text())


def stub_params(fn: ast.FunctionDef):
    """(name, kind, default) of a stub's parameters, self left out."""
    a = fn.args
    out = []
    positional = a.posonlyargs + a.args
    defaults = [None] * (len(positional) - len(a.defaults)) + list(a.defaults)
    for arg, d in zip(positional, defaults):
        if arg.arg != "self":
            out.append((arg.arg, "positional", None if d is None else ast.literal_eval(d)))
    for arg, d in zip(a.kwonlyargs, a.kw_defaults):
        out.append((arg.arg, "keyword", None if d is None else ast.literal_eval(d)))
    return out


def real_params(f):
    out = []
    for p in params_of(f):
        kind = "keyword" if p.kind is inspect.Parameter.KEYWORD_ONLY else "positional"
        out.append((p.name, kind, None if p.default is inspect.Parameter.empty else p.default))
    return out


def test_the_stubs_name_every_public_name_and_nothing_else():
    tree = stub_tree()
    names = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    names |= {t.id for n in tree.body if isinstance(n, ast.AnnAssign) for t in [n.target]}
    assert names - {"PathLike", "ScenarioLike", "Progress"} == set(sedof.__all__)


def test_the_stubs_functions_have_the_modules_parameters_and_defaults():
    tree = stub_tree()
    seen = set()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and node.name not in seen:
            seen.add(node.name)
            assert stub_params(node) == real_params(getattr(sedof, node.name)), node.name
        if isinstance(node, ast.ClassDef):
            cls = getattr(sedof, node.name)
            stubbed = {m.name: m for m in node.body if isinstance(m, ast.FunctionDef) and not m.name.startswith("_")}
            real = {k for k, _ in public_members(cls)} - {"with_traceback", "add_note", "args"}
            assert set(stubbed) == real, node.name
            for m_name, m in stubbed.items():
                attr = inspect.getattr_static(cls, m_name)
                if callable(attr) or isinstance(attr, staticmethod):
                    f = attr.__func__ if isinstance(attr, staticmethod) else attr
                    assert stub_params(m) == real_params(f), f"{node.name}.{m_name}"
