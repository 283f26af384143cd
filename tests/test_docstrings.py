"""Docstring meta-test (after python-control's ``test_docstrings.py``).

For every public name in a package's ``__all__``:

- a function (or a public method of a public class) documents each of its parameters in a
  numpydoc ``Parameters`` section, and has a ``Returns`` (or ``Yields``) section unless it is
  annotated to return ``None``;
- a class documents each constructor parameter (the fields of a dataclass) under
  ``Parameters`` or ``Attributes``.

The packages are listed in ``PACKAGES``; a package joins the list once its docstrings pass.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import re

import pytest

PACKAGES = [
    "piezostage.control",
    "piezostage.data",
    "piezostage.design",
    "piezostage.experiments",
    "piezostage.fem",
    "piezostage.hysteresis",
    "piezostage.identification",
    "piezostage.metrics",
    "piezostage.plotting",
    "piezostage.report",
    "piezostage.runtime",
    "piezostage.signals",
    "piezostage.stage",
]

# modules of the listed packages kept by another work stream; the integrator empties this set
# once their docstrings pass
NOT_YET_CHECKED: set[str] = set()

_HEADER = re.compile(r"^(?P<indent>[ \t]*)(?P<title>[A-Z][A-Za-z ]+)\n(?P=indent)-{3,}[ \t]*$",
                     re.MULTILINE)


def _sections(doc: str) -> dict[str, str]:
    """Numpydoc sections of ``doc`` (dedented): title -> body text."""
    doc = inspect.cleandoc(doc)
    heads = list(_HEADER.finditer(doc))
    out = {}
    for i, m in enumerate(heads):
        end = heads[i + 1].start() if i + 1 < len(heads) else len(doc)
        out[m.group("title").strip()] = doc[m.end():end]
    return out


def _documented_names(body: str) -> set[str]:
    """Parameter names of a numpydoc section: ``a, b : type`` or ``a`` at the section's margin."""
    names: set[str] = set()
    for line in body.splitlines():
        if not line.strip() or line[0].isspace():
            continue
        head = line.split(" : ", 1)[0].rstrip(" :")
        for name in head.split(","):
            names.add(name.strip().lstrip("*"))
    return names


def _parameters(obj) -> list[str]:
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):  # builtins without a signature
        return []
    return [p.name for p in sig.parameters.values() if p.name not in ("self", "cls")]


def _returns_none(func) -> bool:
    ann = inspect.signature(func).return_annotation
    return ann is None or ann == "None"


def _check_function(qualname: str, func) -> list[str]:
    doc = inspect.getdoc(func)
    if not doc:
        return [f"{qualname}: no docstring"]
    sections = _sections(doc)
    problems = []
    params = _parameters(func)
    if params:
        documented = _documented_names(sections.get("Parameters", ""))
        missing = [p for p in params if p not in documented]
        if missing:
            problems.append(f"{qualname}: parameters not in 'Parameters': {missing}")
    if not _returns_none(func) and not ({"Returns", "Yields"} & sections.keys()):
        problems.append(f"{qualname}: no 'Returns' section")
    return problems


def _check_class(qualname: str, cls) -> list[str]:
    doc = inspect.getdoc(cls)
    if not doc or doc == inspect.getdoc(object):
        return [f"{qualname}: no docstring"]
    problems = []
    sections = _sections(doc)
    documented = (_documented_names(sections.get("Parameters", ""))
                  | _documented_names(sections.get("Attributes", "")))
    if dataclasses.is_dataclass(cls):
        params = [f.name for f in dataclasses.fields(cls) if f.init]
    elif issubclass(cls, BaseException) or "__init__" not in vars(cls):
        params = []  # exceptions take a message; a class without its own __init__ takes none
    else:
        params = _parameters(cls)
    missing = [p for p in params if p not in documented]
    if missing:
        problems.append(f"{qualname}: constructor parameters not documented: {missing}")
    for name, member in vars(cls).items():
        if name.startswith("_"):
            continue
        if isinstance(member, staticmethod | classmethod):
            member = member.__func__
        if inspect.isfunction(member):
            problems += _check_function(f"{qualname}.{name}", member)
    return problems


def _public(package: str):
    mod = importlib.import_module(package)
    for name in mod.__all__:
        obj = getattr(mod, name)
        obj = getattr(obj, "py_func", obj)  # a numba dispatcher: check the Python function
        if getattr(obj, "__module__", None) in NOT_YET_CHECKED:
            continue
        if inspect.isclass(obj) or inspect.isfunction(obj):
            yield f"{package}.{name}", obj


@pytest.mark.parametrize("package", PACKAGES)
def test_every_public_function_documents_its_parameters(package):
    problems = []
    for qualname, obj in _public(package):
        if inspect.isclass(obj):
            problems += _check_class(qualname, obj)
        else:
            problems += _check_function(qualname, obj)
    assert not problems, "\n".join(problems)


def test_the_checker_finds_an_undocumented_parameter():
    # the meta-test itself must be able to fail
    def documented(a, b):
        """Add.

        Parameters
        ----------
        a, b : float
            Terms.

        Returns
        -------
        float
        """
        return a + b

    def undocumented(a, b) -> float:
        """Add.

        Parameters
        ----------
        a : float
            A term.
        """
        return a + b

    @dataclasses.dataclass
    class Half:
        """A pair.

        Attributes
        ----------
        x : float
        """

        x: float
        y: float

    assert _check_function("documented", documented) == []
    problems = _check_function("undocumented", undocumented)
    assert len(problems) == 2 and "['b']" in problems[0] and "Returns" in problems[1]
    assert _check_class("Half", Half) == [
        "Half: constructor parameters not documented: ['y']"]
