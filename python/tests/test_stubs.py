"""The type stubs (libdeep/__init__.pyi) name what the module has: every public name, every class
member, and every function's parameters as the compiled module declares them (pybind11 writes
each signature at the head of its docstring, which help() shows)."""

import ast
import inspect
import pathlib
import re

import pytest

import libdeep

STUB = pathlib.Path(libdeep.__file__).with_name("__init__.pyi")
STUB_ONLY = {"PathLike", "BoxLike", "Progress", "SelectionLike", "LimitsLike", "AffineLike",
             "_Stats"}


def stub_tree():
    return ast.parse(STUB.read_text())


def stub_functions(body):
    """name -> list of parameter-name lists (one a declaration, overloads included)."""
    out = {}
    for node in body:
        decorators = {ast.unparse(d) for d in getattr(node, "decorator_list", [])}
        if isinstance(node, ast.FunctionDef) and not any(
                d == "property" or d.endswith(".setter") for d in decorators):
            a = node.args
            names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
            out.setdefault(node.name, []).append([n for n in names if n != "self"])
    return out


def stub_members(node):
    names = set()
    for item in node.body:
        if isinstance(item, ast.FunctionDef):
            names.add(item.name)
        elif isinstance(item, ast.AnnAssign):
            names.add(item.target.id)
    return names


def split_top_level(text):
    parts, depth, current = [], 0, ""
    for ch in text:
        if ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
        if ch == "," and depth == 0:
            parts.append(current)
            current = ""
        else:
            current += ch
    if current.strip():
        parts.append(current)
    return parts


def runtime_signatures(obj, name):
    """Parameter-name lists from the pybind11 signatures in the docstring."""
    doc = obj.__doc__ or ""
    sigs = []
    for match in re.finditer(rf"(?:^|\n)(?:\d+\. )?{re.escape(name)}\((.*?)\) ->", doc):
        names = []
        for part in split_top_level(match.group(1)):
            part = part.strip()
            if part in ("*", "/") or not part:
                continue
            names.append(part.split(":")[0].split("=")[0].strip())
        sigs.append([n for n in names if n != "self"])
    return sigs


def public(obj):
    return {n for n in dir(obj) if not n.startswith("_")}


def test_every_public_name_is_in_the_stub():
    tree = stub_tree()
    declared = set()
    for node in tree.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            declared.add(node.name)
        elif isinstance(node, ast.AnnAssign):
            declared.add(node.target.id)
        elif isinstance(node, ast.Assign):
            declared.update(t.id for t in node.targets)
    runtime = {n for n in public(libdeep) if not inspect.ismodule(getattr(libdeep, n))}
    assert runtime - declared == set()
    assert declared - STUB_ONLY - {"__version__"} - runtime == set()


def test_functions_have_the_stub_parameters():
    functions = stub_functions(stub_tree().body)
    for name, declarations in functions.items():
        runtime = runtime_signatures(getattr(libdeep, name), name)
        assert runtime, name
        for params in declarations:
            assert params in runtime, (name, params, runtime)


@pytest.mark.parametrize("cls", [n.name for n in ast.parse(STUB.read_text()).body
                                 if isinstance(n, ast.ClassDef) and n.name not in STUB_ONLY])
def test_classes_have_the_stub_members(cls):
    node = next(n for n in stub_tree().body if isinstance(n, ast.ClassDef) and n.name == cls)
    members = stub_members(node)
    if any(isinstance(b, ast.Name) and b.id == "_Stats" for b in node.bases):
        members |= {"to_dict", "__init__"}
    runtime = getattr(libdeep, cls)
    inherited = public(RuntimeError) if issubclass(runtime, BaseException) else set()
    assert public(runtime) - inherited - members == set(), cls
    assert {m for m in members if not m.startswith("_")} - public(runtime) == set(), cls
    for name, declarations in stub_functions(node.body).items():
        if name.startswith("__") and name != "__init__":
            continue
        sigs = runtime_signatures(getattr(runtime, name), name)
        for params in declarations:
            assert params in sigs, (cls, name, params, sigs)


def test_help_shows_the_options():
    doc = libdeep.flatten.__doc__
    for option in ("mode", "steps", "filter", "filter_width", "channels", "depth", "legacy",
                   "threads", "limits", "return_stats"):
        assert f"{option}:" in doc.splitlines()[0], option
    assert "gaussian" in doc
    assert "keyword" in libdeep.collapse.__doc__ or "..." in libdeep.collapse.__doc__
