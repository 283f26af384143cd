"""Public API only through package ``__init__``s: no module imports another package's private
module (``from ..pkg._mod import``, ``import piezostage.pkg._mod``), nor a private name from
another package (``from ..pkg import _name``); and every package's ``__all__`` lists exactly
its public names, each of which exists."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

import piezostage

SRC = Path(piezostage.__file__).parent

# control/ and cli/ are being restructured by another work stream; the integrator empties this
# set once their imports go through the packages' __init__s
ALLOWED_PACKAGES: set[str] = set()


def _modules():
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC).with_suffix("")
        parts = ("piezostage", *rel.parts)
        is_init = parts[-1] == "__init__"
        if is_init:
            parts = parts[:-1]
        yield path, parts, is_init


def _target(node: ast.ImportFrom, parts: tuple[str, ...], is_init: bool) -> tuple[str, ...]:
    """The absolute module path an ImportFrom names."""
    if node.level == 0:
        return tuple((node.module or "").split("."))
    pkg = parts if is_init else parts[:-1]
    base = pkg[: len(pkg) - (node.level - 1)]
    return base + (tuple(node.module.split(".")) if node.module else ())


def _violations(path: Path, parts: tuple[str, ...], is_init: bool) -> list[str]:
    own = parts[1] if len(parts) > 1 and not (len(parts) == 2 and parts[1].startswith("_")) else ""
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        targets: list[tuple[tuple[str, ...], list[str]]] = []
        if isinstance(node, ast.ImportFrom):
            targets.append((_target(node, parts, is_init), [a.name for a in node.names]))
        elif isinstance(node, ast.Import):
            targets += [(tuple(a.name.split(".")), []) for a in node.names]
        for mod, names in targets:
            if mod[:1] != ("piezostage",) or len(mod) < 2:
                continue
            pkg = mod[1]
            if pkg.startswith("_") or pkg == own:  # a common private module, or its own package
                continue
            private = [m for m in mod[2:] if m.startswith("_")]
            private += [n for n in names if n.startswith("_")] if len(mod) == 2 else []
            if private:
                where = path.relative_to(SRC) if path.is_relative_to(SRC) else path.name
                out.append(f"{where}:{node.lineno}: {'.'.join(mod)} "
                           f"({', '.join(private)})")
    return out


def test_no_private_cross_package_import():
    found = []
    for path, parts, is_init in _modules():
        if len(parts) > 1 and parts[1] in ALLOWED_PACKAGES:
            continue
        found += _violations(path, parts, is_init)
    assert not found, "private cross-package imports:\n" + "\n".join(found)


def test_the_checker_finds_a_private_import(tmp_path):
    # the detector itself: relative and absolute, module and name forms; own package allowed
    mod = tmp_path / "m.py"
    mod.write_text("from ..hysteresis._bouc_wen import x\nimport piezostage.fem._mesh\n"
                   "from ..stage import _private\nfrom ._own import y\nfrom .. import _errors\n"
                   "from ..stage import VirtualStage\n")
    found = _violations(mod, ("piezostage", "identification", "m"), False)
    assert [f.split(": ", 1)[1] for f in found] == [
        "piezostage.hysteresis._bouc_wen (_bouc_wen)", "piezostage.fem._mesh (_mesh)",
        "piezostage.stage (_private)"]


def _packages():
    return sorted(p.parent.name for p in SRC.glob("*/__init__.py"))


@pytest.mark.parametrize("name", _packages())
def test_all_is_complete(name):
    """``__all__`` holds every public name the package defines or imports from its own private
    modules, and nothing that does not exist."""
    if name in ALLOWED_PACKAGES:
        pytest.skip(f"{name}/ is restructured by another work stream")
    pkg = importlib.import_module(f"piezostage.{name}")
    listed = set(pkg.__all__)
    assert len(listed) == len(pkg.__all__), "duplicates in __all__"
    missing = [n for n in listed if not hasattr(pkg, n)]
    assert not missing, f"__all__ names that do not exist: {missing}"
    tree = ast.parse(Path(pkg.__file__).read_text())
    public = set()
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            for a in node.names:
                if a.name == "*":  # a star import exports the module's own __all__
                    public |= set(importlib.import_module(f"{pkg.__name__}.{node.module}").__all__)
                else:
                    public.add(a.asname or a.name)
        elif isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            public.add(node.name)
        elif isinstance(node, ast.Assign):
            public |= {t.id for t in node.targets if isinstance(t, ast.Name)}
    public = {n for n in public if not n.startswith("_")}
    assert public <= listed, f"public names not in __all__: {sorted(public - listed)}"
