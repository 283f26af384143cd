"""Reading TOML configuration files strictly.

Errors name the file and its table or key, and an unknown (e.g. misspelt) table or key is an
error that suggests the closest valid name.
"""

from __future__ import annotations

import difflib
import tomllib
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from ._errors import ParameterError

__all__ = ["check_keys", "closest", "read_toml", "unknown_key"]


def closest(key: str, valid: Iterable[str]) -> str:
    """Suggest the valid name closest to ``key``.

    Parameters
    ----------
    key : str
        The name given.
    valid : iterable of str
        The valid names.

    Returns
    -------
    str
        `` (did you mean 'x'?)``, or ``""`` if no valid name is close.
    """
    close = difflib.get_close_matches(str(key), sorted(str(v) for v in valid), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def unknown_key(where: str, key: str, valid: Iterable[str], *, what: str = "key") -> ParameterError:
    """Build the error for an unknown ``key``: it lists the valid names and suggests the closest.

    Parameters
    ----------
    where : str
        The file and table the key is in.
    key : str
        The unknown name.
    valid : iterable of str
        The valid names.
    what : str
        What the name is (``"key"``, ``"table"``).

    Returns
    -------
    ParameterError
        The error, to raise.
    """
    names = sorted(str(v) for v in valid)
    return ParameterError(f"{where}: {what}", str(key),
                          "one of: " + ", ".join(names) + closest(key, names))


def check_keys(where: str, table: dict[str, Any], valid: Iterable[str], *,
               what: str = "key") -> None:
    """Raise :func:`unknown_key` for the first key of ``table`` not in ``valid``.

    Parameters
    ----------
    where : str
        The file and table, for the message.
    table : dict
        The parsed table.
    valid : iterable of str
        The valid keys.
    what : str
        What the keys are (``"key"``, ``"table"``).
    """
    allowed = set(valid)
    for key in table:
        if key not in allowed:
            raise unknown_key(where, key, allowed, what=what)


def read_toml(path: str | Path, *, name: str = "config",
              tables: Iterable[str] | None = None) -> dict[str, Any]:
    """Parse a TOML file strictly.

    Parameters
    ----------
    path : str or pathlib.Path
        The TOML file.
    name : str
        The flag or argument the user gave the path with (named in the error).
    tables : iterable of str, optional
        The valid top-level names: any other is refused (with the closest valid one).

    Returns
    -------
    dict
        The parsed document.

    Raises
    ------
    ParameterError
        A missing, unreadable or malformed file, or an unknown top-level name.
    """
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
