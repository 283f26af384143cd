"""A disk cache of the report's experiments: identifications, FEM, tracking runs, figures.

``piezostage reproduce --reuse`` (``reproduce(reuse=True)``; off by default: a reproduction
computes everything it reports, except the identified design models every command shares)
reads back what an identical earlier run computed. The report's chirp and triangle
identifications, finite-element analyses and closed-loop runs depend only on the code, the
seed, the twin's parameters, their inputs (a tracking run's design) and the settings. They
are kept in the cache directory of the identified
design models (:func:`piezostage.control.cache_directory`: ``$PIEZOSTAGE_CACHE_DIR``, ``off``
disables it), under ``reproduce/<digest of every file of the installed package>/`` (so an
edited source is a new folder, not a stale result; the folders of all but the last three
versions used are removed), the rendered figures under ``figures/`` there (see
:meth:`piezostage.plotting.FigurePool.use_cache`), as pickles keyed by a hash of the entry's
kind, its inputs and settings, the package version and the versions of the libraries it
uses. Like numba's cache, the entries are
pickles: the directory must be the user's own.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import io
import json
import os
import pickle
import shutil
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path
from typing import Any, TypeVar

from .. import __version__
from .._atomic import pickled
from .._digest import source_digest

__all__ = ["cache_folder", "cached", "digest_of", "reusing", "source_digest", "stage_key"]

T = TypeVar("T")

# the libraries whose results the entries hold (a new version is a new entry)
_LIBRARIES = ("numpy", "scipy", "control", "scikit-fem", "gmsh", "numba", "pymoo", "polars",
              "matplotlib", "pillow")


@functools.lru_cache(maxsize=1)
def library_versions() -> dict[str, str]:
    """Return the installed versions of the libraries the cached results come from.

    Returns
    -------
    dict of str to str
        Distribution name -> version ("" when not installed).
    """
    from importlib import metadata

    out = {}
    for name in _LIBRARIES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = ""
    return out


# on only inside reproduce(reuse=True): a context variable, not a module flag, so that
# concurrent runs (threads, other contexts) each keep their own setting
_REUSE: ContextVar[bool] = ContextVar("piezostage_reproduce_reuse", default=False)


@contextmanager
def reusing(enabled: bool) -> Iterator[None]:
    """Read back (and write) cache entries inside the block when ``enabled``.

    Parameters
    ----------
    enabled : bool
        True: :func:`cached` reads an identical earlier result back; False: it computes.

    Yields
    ------
    None
    """
    token = _REUSE.set(bool(enabled))
    try:
        yield
    finally:
        _REUSE.reset(token)


_KEEP = 3  # code versions whose entries are kept (the others are removed)


def _prune(root: Path, current: Path) -> None:
    """Remove the entries of all but the ``_KEEP`` most recently used code versions."""
    try:
        others = sorted((p for p in root.iterdir() if p.is_dir() and p != current),
                        key=lambda p: p.stat().st_mtime, reverse=True)
    except OSError:
        return
    for old in others[_KEEP - 1:]:
        shutil.rmtree(old, ignore_errors=True)


def cache_folder() -> Path | None:
    """Return the folder of the report's cache entries for this code (None: cache off).

    ``reproduce/<digest>/`` in :func:`piezostage.control.cache_directory`, the digest that
    of the package's files (:func:`source_digest`): each version of the code has its own
    folder, and those of all but the last few versions used are removed.

    Returns
    -------
    pathlib.Path or None
        The folder (its parent pruned here; the folder itself is created when written).
    """
    from ..control import cache_directory

    base = cache_directory()
    if base is None:
        return None
    root = base / "reproduce"
    folder = root / source_digest()[:16]
    if folder.is_dir():
        os.utime(folder)  # used now: kept by the pruning
    else:
        _prune(root, folder)
    return folder


def digest_of(obj: Any) -> str:
    """Return a SHA-256 of ``obj``'s pickle: a key part for an input with arrays or models.

    Parameters
    ----------
    obj : object
        Picklable (e.g. a tracking design).

    Returns
    -------
    str
        Hex digest; equal pickles mean equal inputs.
    """
    buf = io.BytesIO()
    p = pickle.Pickler(buf, protocol=pickle.HIGHEST_PROTOCOL)
    # without the memo: the bytes do not depend on which equal strings or numbers happen to
    # be one object (a fresh result shares them, the same result read back does not)
    p.fast = True
    try:
        p.dump(obj)
    except (RecursionError, ValueError):  # a self-referencing object: with the memo
        return hashlib.sha256(pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)).hexdigest()
    return hashlib.sha256(buf.getvalue()).hexdigest()


def cached(kind: str, key: dict[str, Any], compute: Callable[[], T]) -> T:
    """Return ``compute()``, read from the cache when an entry for ``kind`` and ``key`` exists.

    Only inside :func:`reusing` (``reproduce(reuse=True)``); elsewhere it computes.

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
    folder = cache_folder() if _REUSE.get() else None
    if folder is None:
        return compute()
    doc = {"kind": kind, "version": __version__, "source": source_digest(),
           "libraries": library_versions(), "key": key}
    digest = hashlib.sha256(json.dumps(doc, sort_keys=True, default=repr).encode()).hexdigest()
    return pickled(folder / f"{kind}-{digest[:24]}.pickle", compute)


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
