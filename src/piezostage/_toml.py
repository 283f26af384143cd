"""Reading TOML configuration files strictly: errors name the file and its table or key, and an
unknown (e.g. misspelt) table or key is an error that suggests the closest valid name."""

from __future__ import annotations

import difflib
import tomllib
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from ._errors import ParameterError

__all__ = ["check_keys", "closest", "read_toml", "unknown_key"]


def closest(key: str, valid: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the valid name closest to ``key``, or ``""``."""
    close = difflib.get_close_matches(str(key), sorted(str(v) for v in valid), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def unknown_key(where: str, key: str, valid: Iterable[str], *, what: str = "key") -> ParameterError:
    """The error for an unknown ``key`` in ``where`` (a file and table): lists the valid names
    and suggests the closest one."""
    names = sorted(str(v) for v in valid)
    return ParameterError(f"{where}: {what}", str(key),
                          "one of: " + ", ".join(names) + closest(key, names))


def check_keys(where: str, table: dict[str, Any], valid: Iterable[str], *,
               what: str = "key") -> None:
    """Raise :func:`unknown_key` for the first key of ``table`` not in ``valid``."""
    allowed = set(valid)
    for key in table:
        if key not in allowed:
            raise unknown_key(where, key, allowed, what=what)


def read_toml(path: str | Path, *, name: str = "config",
              tables: Iterable[str] | None = None) -> dict[str, Any]:
    """Parse the TOML file ``path``; a missing or malformed file raises :class:`ParameterError`
    naming ``name`` (the flag or argument the user gave the path with). With ``tables``, any
    other top-level name is refused (with the closest valid one)."""
    try:
        with open(path, "rb") as fh:
            doc = tomllib.load(fh)
    except FileNotFoundError:
        raise ParameterError(name, str(path), "an existing TOML file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(name, str(path), f"valid TOML ({exc})") from None
    except IsADirectoryError:
        raise ParameterError(name, str(path), "a TOML file, not a folder") from None
    except (PermissionError, OSError) as exc:
        raise ParameterError(name, str(path), f"a readable TOML file ({exc.strerror})") from None
    if tables is not None:
        check_keys(str(path), doc, tables, what="table")
    return doc
