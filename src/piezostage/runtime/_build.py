"""Build and load the C controller runtime (``_c/piezoctl.c``) from Python.

The shipped sources are compiled on first use with the system C compiler (``$CC``, else
``cc``) into a per-user cache directory keyed by a hash of the sources and the compiler
command, then loaded with cffi in ABI mode (``ffi.dlopen``). The cffi declarations are read
from the header itself (between its ``cdef-begin`` and ``cdef-end`` markers), so the parameter
layout is written in one place: ``piezoctl.h``.

Numba calls the loaded functions in nopython mode: the struct types are registered with
numba as ``float64`` so that ``piezoctl_t *`` is a ``double *`` that ``ffi.from_buffer`` of a
float64 array (the controller's state buffer) provides.
"""

from __future__ import annotations

import functools
import hashlib
import os
import re
import shlex
import shutil
import subprocess
import tempfile
from collections.abc import Sequence
from importlib import resources
from pathlib import Path

import cffi

from .._errors import ParameterError

__all__ = ["CFLAGS", "c_sources", "compile_c", "ffi", "lib", "library_path"]

# the flags the issue asks every build to pass; -ffp-contract=off keeps results the same
# whether or not the target has fused multiply-add
CFLAGS = ("-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-O2", "-ffp-contract=off")

_C_DIR = resources.files("piezostage.runtime") / "_c"


def c_sources() -> tuple[Path, Path]:
    """Return the paths of the shipped ``piezoctl.h`` and ``piezoctl.c``.

    Returns
    -------
    header, source : Path
        The two files.
    """
    return Path(str(_C_DIR / "piezoctl.h")), Path(str(_C_DIR / "piezoctl.c"))


def _compiler(cc: str | None) -> list[str]:
    cmd = shlex.split(cc or os.environ.get("CC") or "cc")
    if not cmd or shutil.which(cmd[0]) is None:
        raise ParameterError("C compiler", cmd[0] if cmd else "", "an installed C99 compiler "
                             "(cc, gcc or clang on PATH, or $CC): piezostage compiles its "
                             "controller runtime with it (see README, prerequisites)")
    return cmd


def compile_c(sources: Sequence[str | os.PathLike], out: str | os.PathLike, *,
              flags: Sequence[str] = (), cc: str | None = None, shared: bool = False,
              include_dirs: Sequence[str | os.PathLike] = (), libs: Sequence[str] = ("m",),
              strict: bool = True) -> Path:
    """Compile C sources into an executable or (``shared=True``) a shared library.

    Parameters
    ----------
    sources : sequence of path
    out : path
        Output file, written atomically (built beside it, then renamed).
    flags : sequence of str
        Extra compiler flags (e.g. ``-fsanitize=address,undefined``).
    cc : str, optional
        Compiler command; default ``$CC`` or ``cc``.
    shared : bool
        Build a shared library (``-shared -fPIC``).
    include_dirs : sequence of path
    libs : sequence of str
        Libraries to link (``-l``), default libm.
    strict : bool
        Pass :data:`CFLAGS` (C99, every warning an error, -O2).

    Returns
    -------
    Path
        ``out``. A compiler error raises ``RuntimeError`` with the compiler's output.
    """
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    cmd = _compiler(cc)
    tmp = out.with_name(f".{out.name}.{os.getpid()}.tmp")
    args = [*cmd, *(CFLAGS if strict else ()), *flags]
    if shared:
        args += ["-shared", "-fPIC"]
    args += [f"-I{d}" for d in include_dirs]
    args += [str(s) for s in sources] + ["-o", str(tmp)] + [f"-l{x}" for x in libs]
    proc = subprocess.run(args, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        tmp.unlink(missing_ok=True)
        raise RuntimeError(f"C compilation failed ({shlex.join(args)}):\n{proc.stderr}")
    os.replace(tmp, out)
    return out


def _cache_root() -> Path:
    env = os.environ.get("PIEZOSTAGE_CACHE_DIR")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "piezostage"


@functools.cache
def library_path() -> Path:
    """Return the compiled runtime library, built on first use and cached by source hash.

    The cache directory is ``$PIEZOSTAGE_CACHE_DIR`` or ``$XDG_CACHE_HOME/piezostage`` (default
    ``~/.cache/piezostage``), under ``runtime/<hash>/``; the hash covers both sources, the
    compiler command and the flags, so an edited source or another compiler rebuilds.
    """
    h, c = c_sources()
    cmd = _compiler(None)
    digest = hashlib.sha256()
    for part in (h.read_bytes(), c.read_bytes(), " ".join(cmd + list(CFLAGS)).encode()):
        digest.update(part)
        digest.update(b"\0")
    key = digest.hexdigest()[:16]
    target = _cache_root() / "runtime" / key / "libpiezoctl.so"
    if not target.exists():
        try:
            compile_c([c], target, shared=True, include_dirs=[h.parent])
        except OSError:  # an unwritable cache: build into a temporary directory
            target = Path(tempfile.mkdtemp(prefix="piezoctl-")) / "libpiezoctl.so"
            compile_c([c], target, shared=True, include_dirs=[h.parent])
    return target


def _cdef_text() -> tuple[str, dict[str, int]]:
    text = c_sources()[0].read_text()
    m = re.search(r"/\* cdef-begin[^\n]*\n(.*?)/\* cdef-end \*/", text, re.S)
    if m is None:  # pragma: no cover - the shipped header has the markers
        raise RuntimeError("piezoctl.h lacks its cdef-begin/cdef-end markers")
    body = m.group(1)
    consts = {k: int(v) for k, v in re.findall(r"#define (PIEZOCTL_\w+) (\d+)", body)}
    body = re.sub(r"#[^\n]*\n", "", body)  # #define, #ifndef, #endif
    body = re.sub(r"/\*.*?\*/", "", body, flags=re.S)
    for name in sorted(consts, key=len, reverse=True):
        body = re.sub(rf"\b{name}\b", str(consts[name]), body)
    return body, consts


_CDEF, CONSTANTS = _cdef_text()
ffi = cffi.FFI()
ffi.cdef(_CDEF)


def _register_numba_types() -> None:
    from numba import types
    from numba.core.typing import cffi_utils

    for name in ("piezoctl_t", "piezoctl_signals_t"):
        cffi_utils.register_type(ffi.typeof(name), types.float64)


_register_numba_types()


@functools.cache
def lib():
    """Return the loaded runtime (cffi ABI-mode library object)."""
    return ffi.dlopen(str(library_path()))
