"""The user-facing API documents what it takes: every public function and
class of the namespaces users import, and every public method of the
classes they export, has a numpydoc ``Parameters`` section that names its
parameters, in the order of its signature (records, whose fields are under
``Attributes``, and enums excepted)."""

from __future__ import annotations

import dataclasses
import enum
import importlib
import inspect
import types

import pytest

NAMESPACES = [
    "binlin",
    "binlin.circuits",
    "binlin.contact",
    "binlin.plasticity",
    "binlin.engine",
    "binlin.io",
    "binlin.testing",
    "binlin.qp",
]


def _documented(doc: str) -> list[str] | None:
    """The names of a ``Parameters`` section (None without one)."""
    lines = inspect.cleandoc(doc).splitlines()
    for i, line in enumerate(lines[:-1]):
        if line.strip() == "Parameters" and set(lines[i + 1].strip()) == {"-"}:
            indent = len(line) - len(line.lstrip())
            names = []
            for j in range(i + 2, len(lines)):
                entry = lines[j]
                if not entry.strip() or len(entry) - len(entry.lstrip()) != indent:
                    continue
                if j + 1 < len(lines) and set(lines[j + 1].strip()) == {"-"}:
                    break  # the next section
                head = entry.split(" : ")[0]
                names += [n.strip().lstrip("*") for n in head.split(",")]
            return names
    return None


def _public():
    seen = set()
    for name in NAMESPACES:
        module = pytest.importorskip(name) if name == "binlin.qp" else importlib.import_module(name)
        for attr in module.__all__:
            obj = getattr(module, attr)
            if id(obj) in seen or not (inspect.isclass(obj) or inspect.isfunction(obj)):
                continue
            seen.add(id(obj))
            yield pytest.param(obj, id=f"{name}.{attr}")


@pytest.mark.parametrize("obj", list(_public()))
def test_parameters_are_documented_in_signature_order(obj):
    if inspect.isclass(obj) and (
        issubclass(obj, (BaseException, enum.Enum))
        or dataclasses.is_dataclass(obj)
        or hasattr(obj, "_fields")  # a named tuple
    ):
        return  # exceptions, enums, and records documented under Attributes
    try:
        signature = inspect.signature(obj)
    except (TypeError, ValueError):
        return
    plain = (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)
    names = [
        p.name for p in signature.parameters.values() if p.kind not in plain and p.name != "self"
    ]
    if not names:
        return
    doc = obj.__doc__ or ""
    if inspect.isclass(obj) and _documented(doc) is None:
        doc += "\n" + (obj.__init__.__doc__ or "")
    documented = _documented(doc)
    assert documented is not None, f"{obj.__qualname__}: no Parameters section for {names}"
    assert [n for n in documented if n in names] == names, (
        f"{obj.__qualname__}: documents {documented}, takes {names}"
    )


#: the namespaces whose exported classes' methods are checked too
METHOD_NAMESPACES = [
    "binlin",
    "binlin.circuits",
    "binlin.contact",
    "binlin.plasticity",
    "binlin.io",
    "binlin.testing",
]


def _public_methods():
    """The public methods (plain, static and class methods; not properties)
    of the exported classes and their binlin bases, each once, under the
    class that defines it: those of numpy or stdlib bases (``Enum``,
    ``Exception``, ``dict``) are documented there."""
    seen = set()
    for name in METHOD_NAMESPACES:
        module = importlib.import_module(name)
        for attr in module.__all__:
            obj = getattr(module, attr)
            if not inspect.isclass(obj):
                continue
            for cls in obj.__mro__:
                if not cls.__module__.startswith("binlin"):
                    continue
                for method, raw in vars(cls).items():
                    if method.startswith("_") or id(raw) in seen:
                        continue
                    if isinstance(raw, (staticmethod, classmethod, types.FunctionType)):
                        seen.add(id(raw))
                        yield pytest.param(cls, method, id=f"{cls.__qualname__}.{method}")


@pytest.mark.parametrize("cls, method", list(_public_methods()))
def test_method_parameters_are_documented_in_signature_order(cls, method):
    raw = vars(cls)[method]
    function = raw if isinstance(raw, types.FunctionType) else raw.__func__
    plain = (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)
    names = [p.name for p in inspect.signature(function).parameters.values() if p.kind not in plain]
    if not isinstance(raw, staticmethod):
        names = names[1:]  # self or cls
    if not names:
        return
    # a method overriding a documented one without a docstring shows its doc
    documented = _documented(inspect.getdoc(getattr(cls, method)) or "")
    where = f"{cls.__qualname__}.{method}"
    assert documented is not None, f"{where}: no Parameters section for {names}"
    assert [n for n in documented if n in names] == names, (
        f"{where}: documents {documented}, takes {names}"
    )
