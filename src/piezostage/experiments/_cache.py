"""A disk cache of the report's experiments: the identifications on the twin and the FEM.

``piezostage reproduce`` runs the same chirp and triangle identifications and the same
finite-element analyses every time; their results depend only on the code, the seed, the
twin's parameters and the settings. They are kept in the cache directory of the identified
design models (:func:`piezostage.control.cache_directory`: ``$PIEZOSTAGE_CACHE_DIR``, ``off``
disables it), under ``reproduce/`` (the rendered figures under ``reproduce/figures/``, see
:meth:`piezostage.plotting.FigurePool.use_cache`), as pickles keyed by a hash of: the entry's kind and
settings, the package version and a digest of every file of the installed package (so an
edited source is a new entry, not a stale result). Like numba's cache, the entries are
pickles: the directory must be the user's own.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import pickle
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from .. import __version__
from .._atomic import atomic_write_bytes

__all__ = ["cache_folder", "cached", "source_digest", "stage_key"]

T = TypeVar("T")

_PACKAGE = Path(__file__).resolve().parent.parent


@functools.lru_cache(maxsize=1)
def source_digest() -> str:
    """Return a SHA-256 of every file of the package (paths and bytes; caches excluded).

    Returns
    -------
    str
        Hex digest: a changed source file changes it.
    """
    h = hashlib.sha256()
    for path in sorted(_PACKAGE.rglob("*")):
        if "__pycache__" in path.parts or not path.is_file() or path.suffix in (".pyc", ".so"):
            continue
        h.update(str(path.relative_to(_PACKAGE)).encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def cache_folder() -> Path | None:
    """Return the folder of the report's cache entries (None when the cache is off).

    Returns
    -------
    pathlib.Path or None
        ``reproduce/`` in :func:`piezostage.control.cache_directory`.
    """
    from ..control import cache_directory

    folder = cache_directory()
    return None if folder is None else folder / "reproduce"


def cached(kind: str, key: dict[str, Any], compute: Callable[[], T]) -> T:
    """Return ``compute()``, read from the cache when an entry for ``kind`` and ``key`` exists.

    Parameters
    ----------
    kind : str
        The experiment (part of the file name).
    key : dict
        Everything else the result depends on (seed, twin parameters, settings), as JSON
        (dataclasses and other objects by their ``repr``).
    compute : callable
        Computes the result (picklable) when there is no readable entry; the entry is then
        written atomically.

    Returns
    -------
    object
        The result.
    """
    folder = cache_folder()
    if folder is None:
        return compute()
    doc = {"kind": kind, "version": __version__, "source": source_digest(), "key": key}
    digest = hashlib.sha256(json.dumps(doc, sort_keys=True, default=repr).encode()).hexdigest()
    path = folder / f"{kind}-{digest[:24]}.pickle"
    try:
        return pickle.loads(path.read_bytes())
    except Exception:  # missing, corrupt or foreign: recomputed and replaced
        pass
    value = compute()
    atomic_write_bytes(path, pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL))
    return value


def stage_key(ctx) -> dict[str, Any]:
    """Return the cache key of an experiment on ``ctx.stage`` with ``ctx``'s seed and mode.

    Parameters
    ----------
    ctx : Context
        The report's settings.

    Returns
    -------
    dict
        The seed, the quick flag, the twin's class and every parameter.
    """
    stage = ctx.stage
    return {"seed": int(ctx.seed), "quick": bool(ctx.quick),
            "stage": f"{type(stage).__module__}.{type(stage).__qualname__}",
            "params": dataclasses.asdict(stage.params)}
