"""A digest of the installed package's files: what cached results are keyed by.

A result computed by one version of the code (a design model identified on the twin, a
report section) must not be read back by another whose numbers differ: every cache key holds
:func:`source_digest`, so a changed source file starts a new cache entry.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

__all__ = ["source_digest"]

_PACKAGE = Path(__file__).resolve().parent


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
