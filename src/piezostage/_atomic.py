"""Atomic file writing: results files appear whole or not at all (temp file, then rename).

Inside a :func:`staged` block every :func:`atomic_path` write is held back: the temporary files
are renamed onto their targets only when the whole block succeeds, so a command that fails
half-way (after writing its record, before its figure) replaces nothing.

:func:`pickled` keeps a computed result in a file, read back on the next call (the disk caches
of ``piezostage reproduce --reuse`` and of its figures).
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import pickle
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any, TypeVar

__all__ = ["adopt_staged", "atomic_path", "atomic_write_bytes", "atomic_write_text", "pickled",
           "stage_in_child", "staged"]

T = TypeVar("T")

# (temporary, target) pairs of the innermost staged() block, or None outside one
_STAGED: contextvars.ContextVar[list[tuple[Path, Path]] | None] = contextvars.ContextVar(
    "piezostage_staged", default=None)


def _temporary(target: Path) -> Path:
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=f".tmp{target.suffix}",
                               dir=target.parent)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; results are ordinary files
    return Path(tmp)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` if the block succeeds.

    The temporary file keeps the target's suffix, so libraries that choose a format from the
    suffix (``scipy.io.savemat``, ``matplotlib.savefig``) behave as they would on ``path``.
    Inside :func:`staged`, the rename waits for the end of the staged block.

    Parameters
    ----------
    path : str or os.PathLike
        The target file (its folder is created if missing).

    Yields
    ------
    pathlib.Path
        The temporary file to write.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp_path = _temporary(target)
    pending = _STAGED.get()
    try:
        yield tmp_path
        if pending is None:
            os.replace(tmp_path, target)
        else:
            # a second write to the same target within one command replaces the first
            for i, (old_tmp, old_target) in enumerate(pending):
                if old_target == target:
                    old_tmp.unlink(missing_ok=True)
                    del pending[i]
                    break
            pending.append((tmp_path, target))
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
    finally:
        if pending is None and tmp_path.exists():
            tmp_path.unlink()


@contextlib.contextmanager
def staged() -> Iterator[None]:
    """Hold back every :func:`atomic_path` rename until the block ends without an exception.

    On success the temporary files are renamed onto their targets (in the order written); on any
    exception they are deleted and no target is touched.

    Yields
    ------
    None
        Inside the block, :func:`atomic_path` writes are held back.
    """
    pending: list[tuple[Path, Path]] = []
    token = _STAGED.set(pending)
    try:
        yield
    except BaseException:
        _STAGED.reset(token)
        for tmp, _ in pending:
            tmp.unlink(missing_ok=True)
        raise
    _STAGED.reset(token)
    try:
        for tmp, target in pending:
            os.replace(tmp, target)
    finally:
        for tmp, _ in pending:
            tmp.unlink(missing_ok=True)


def stage_in_child(*, hold: bool = True) -> list[tuple[Path, Path]] | None:
    """Start a forked child's own list of held-back renames.

    A forked child inherits its parent's :func:`staged` list as a copy, which the parent never
    sees: the child's writes would be neither renamed nor cleaned up. Call this first in the
    child; it reports the pairs the list collects to the parent, which takes them over with
    :func:`adopt_staged`.

    Parameters
    ----------
    hold : bool
        False: the child's writes are renamed at once (a cache's entries).

    Returns
    -------
    list of (Path, Path) or None
        The child's (temporary, target) pairs as they are written; None when the parent
        stages nothing or ``hold`` is False (then the child's writes are renamed at once).
    """
    held = hold and _STAGED.get() is not None
    mine: list[tuple[Path, Path]] | None = [] if held else None
    _STAGED.set(mine)
    return mine


def adopt_staged(pairs: list[tuple[Path, Path]]) -> None:
    """Take over the renames a forked child held back (:func:`stage_in_child`).

    Inside a :func:`staged` block they join it (renamed when it succeeds, removed when it
    fails); outside one they are renamed now.

    Parameters
    ----------
    pairs : list of (Path, Path)
        (temporary, target) pairs, in the order written.
    """
    pending = _STAGED.get()
    for tmp, target in pairs:
        if pending is None:
            os.replace(tmp, target)
        else:
            pending.append((Path(tmp), Path(target)))


def _write(path: str | os.PathLike[str], mode: str, writer: Callable[[IO], None]) -> None:
    with atomic_path(path) as tmp, open(tmp, mode) as fh:
        writer(fh)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The target file.
    text : str
        The content.
    """
    _write(path, "w", lambda fh: fh.write(text))


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The target file.
    data : bytes
        The content.
    """
    _write(path, "wb", lambda fh: fh.write(data))


def pickled(path: str | os.PathLike[str], compute: Callable[[], T], *,
            valid: Callable[[Any], bool] | None = None) -> T:
    """Return the result pickled in ``path``, or ``compute()``, then pickled there atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The entry's file (its name holds the key).
    compute : callable
        Computes the result (picklable) when the entry is missing, unreadable, or not
        ``valid``; the entry is then replaced.
    valid : callable, optional
        ``valid(value) -> bool`` for a value read back (default: any).

    Returns
    -------
    object
        The result. Entries are pickles: the folder must be the user's own.
    """
    try:
        value = pickle.loads(Path(path).read_bytes())
        if valid is None or valid(value):
            return value
    except Exception:  # missing, corrupt or foreign: recomputed and replaced
        pass
    value = compute()
    atomic_write_bytes(path, pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL))
    return value
