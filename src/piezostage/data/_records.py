"""Measured-data records and their files: CSV with a header, and MATLAB ``.mat``.

A record holds ``t`` (s), ``u`` (V applied to the stack), ``y`` (m, measured displacement) and
optionally ``r`` (m, reference). The same files come from the virtual stage and from a user's
rig, so every later command works on either. On reading, the record is checked: equal lengths,
no NaN or inf, strictly increasing and uniformly sampled time.

CSV layout::

    # piezostage record: t [s], u [V], y [m], r [m]
    t,u,y,r
    0,0,1.2e-08,0
    ...

Lines starting with ``#`` are comments; the header row names the columns (any order; ``r``
optional). ``.mat`` files hold the variables ``t``, ``u``, ``y`` and optionally ``r``.

Files from other rigs (other column names, plain whitespace-separated ``.dat``/``.txt`` without
a header, other units) are read with a column map, converted to SI at this edge::

    read_record("Model_Vi_Do.dat", columns={"u": "1", "y": "5:um"}, sample_time=0.005)
    read_record("MultisineTypeA.mat", columns={"t": "time:us", "u": "iq_adx", "y": "theta_mx"})

A column is named by its header (CSV), its variable (MAT) or its 1-based number (``.dat``),
optionally followed by ``:unit`` (:data:`UNITS`); without a ``t`` column, ``sample_time``
(s) gives it. ``lag_samples`` pairs ``u[k]`` with ``y[k + lag]`` (a sensor that reports one or
more samples late).
"""

from __future__ import annotations

import io
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.io

from .._atomic import atomic_path
from .._errors import DataFileError

__all__ = ["UNITS", "Record", "parse_columns", "read_record", "write_record"]

#: Unit suffixes of a column map and their factor to SI (signals of other rigs: currents and
#: angles are kept in A and rad, which piezostage then treats as the "u" and "y" units).
UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9, "V": 1.0, "mV": 1e-3, "kV": 1e3,
         "m": 1.0, "mm": 1e-3, "um": 1e-6, "nm": 1e-9, "A": 1.0, "mA": 1e-3, "rad": 1.0,
         "mrad": 1e-3, "urad": 1e-6, "deg": float(np.pi / 180.0)}

_UNIFORM_TOL = 1e-3  # relative deviation of any time step from the median step
_MAT_HEADER = b"MATLAB 5.0 MAT-file, written by piezostage"


@dataclass(frozen=True)
class Record:
    """A sampled experiment: time, stack voltage, measured displacement, optional reference.

    Attributes
    ----------
    t : ndarray
        s, uniformly sampled, strictly increasing.
    u : ndarray
        V applied to the stack.
    y : ndarray
        m, measured displacement.
    r : ndarray or None
        m, reference (closed-loop records).
    meta : dict
        Free-form description (signal parameters, seed, ...), written as CSV comments.
    """

    t: np.ndarray
    u: np.ndarray
    y: np.ndarray
    r: np.ndarray | None = None
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        _check_columns({"t": self.t, "u": self.u, "y": self.y, "r": self.r}, "record")

    @property
    def sample_time(self) -> float:
        """Ts in s (median step)."""
        return float(np.median(np.diff(self.t)))

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0] + self.sample_time)

    def __len__(self) -> int:
        return int(self.t.size)


def _check_columns(cols: dict[str, np.ndarray | None], source: str) -> None:
    t = cols["t"]
    n = None
    for name, col in cols.items():
        if col is None:
            continue
        a = np.asarray(col)
        if a.ndim != 1:
            raise DataFileError(f"{source}: column {name} has shape {a.shape}; expected 1-D")
        if n is None:
            n = a.size
        elif a.size != n:
            raise DataFileError(f"{source}: column {name} has {a.size} samples but t has {n}; "
                                "all columns must have the same length")
        bad = ~np.isfinite(a)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise DataFileError(f"{source}: column {name} has a NaN or inf at sample {i}; "
                                "valid range is finite numbers")
    t = np.asarray(t, dtype=float)
    if t.size < 2:
        raise DataFileError(f"{source}: {t.size} samples; valid range is >= 2 samples")
    dt = np.diff(t)
    if np.any(dt <= 0):
        i = int(np.flatnonzero(dt <= 0)[0])
        raise DataFileError(f"{source}: time column t is not strictly increasing at sample {i + 1} "
                            f"(t = {t[i + 1]:.9g} s after {t[i]:.9g} s)")
    med = float(np.median(dt))
    dev = np.abs(dt - med) / med
    if np.any(dev > _UNIFORM_TOL):
        i = int(np.argmax(dev))
        raise DataFileError(f"{source}: time column t is not uniformly sampled: step {i + 1} is "
                            f"{dt[i]:.6g} s against a median of {med:.6g} s; valid range is "
                            f"within {_UNIFORM_TOL:.1%} of the median")


def write_record(path: str | os.PathLike[str], record: Record) -> Path:
    """Write ``record`` to ``path`` (``.csv`` or ``.mat``) atomically; returns the path.

    CSV numbers are written with 17 significant digits for t and 10 for the signals, so a
    write/read round trip keeps the sampling exact and the values to 1e-10 relative.
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".csv":
        with atomic_path(p) as tmp:
            tmp.write_bytes(_csv_bytes(record))
    elif suffix == ".mat":
        data = {"t": record.t[:, None], "u": record.u[:, None], "y": record.y[:, None]}
        if record.r is not None:
            data["r"] = record.r[:, None]
        buf = io.BytesIO()
        scipy.io.savemat(buf, data, format="5", oned_as="column", do_compression=False)
        raw = bytearray(buf.getvalue())
        # the MAT header carries a creation time; a fixed text keeps same-seed files identical
        raw[:116] = _MAT_HEADER.ljust(116, b" ")
        with atomic_path(p) as tmp:
            tmp.write_bytes(bytes(raw))
    else:
        raise DataFileError(f"output file {str(p)!r}: suffix {p.suffix!r}; valid range is .csv or .mat")
    return p


def _csv_bytes(record: Record) -> bytes:
    cols = [("t", record.t, "%.17g"), ("u", record.u, "%.10g"), ("y", record.y, "%.10g")]
    if record.r is not None:
        cols.append(("r", record.r, "%.10g"))
    units = {"t": "s", "u": "V", "y": "m", "r": "m"}
    head = ["# piezostage record: " + ", ".join(f"{n} [{units[n]}]" for n, _, _ in cols)]
    head += [f"# {k} = {v}" for k, v in record.meta.items()]
    head.append(",".join(n for n, _, _ in cols))
    buf = io.StringIO()
    np.savetxt(buf, np.column_stack([c for _, c, _ in cols]),
               fmt=[f for _, _, f in cols], delimiter=",")
    return ("\n".join(head) + "\n" + buf.getvalue()).encode()


def parse_columns(text: str) -> dict[str, str]:
    """``"u=1,y=5:um"`` -> ``{"u": "1", "y": "5:um"}`` (the CLI's ``--columns``)."""
    out: dict[str, str] = {}
    for part in (p.strip() for p in text.split(",") if p.strip()):
        name, sep, src = part.partition("=")
        name = name.strip().lower()
        if not sep or name not in ("t", "u", "y", "r") or not src.strip():
            raise DataFileError(f"column map {text!r}: item {part!r}; valid range is "
                                "name=source[:unit] with name t, u, y or r, e.g. u=1,y=5:um")
        out[name] = src.strip()
    return out


def _split_unit(spec: str, where: str) -> tuple[str, float]:
    src, sep, unit = spec.rpartition(":") if ":" in spec else (spec, "", "")
    if not sep:
        return spec, 1.0
    if unit not in UNITS:
        raise DataFileError(f"{where}: unit {unit!r} of column {spec!r}; valid range is "
                            + ", ".join(UNITS))
    return src, UNITS[unit]


def read_record(path: str | os.PathLike[str], *, columns: dict[str, str] | None = None,
                sample_time: float | None = None, lag_samples: int = 0) -> Record:
    """Read and check a record from ``.csv``, ``.mat`` or (with ``columns``) ``.dat``/``.txt``.

    Parameters
    ----------
    path : path-like
    columns : dict, optional
        ``{"u": source, "y": source, "t": source, "r": source}`` (see the module docstring);
        default: the columns named t, u, y, r.
    sample_time : float, optional
        s, when the file has no time column (then t = k * sample_time).
    lag_samples : int
        Samples by which the output lags the input in the file (dropped at the ends).

    Raises
    ------
    DataFileError
        Missing file or column, unequal lengths, NaN/inf, non-monotonic or non-uniform time.
    """
    p = Path(path)
    where = f"data file {str(p)!r}"
    if not p.is_file():
        raise DataFileError(f"{where} does not exist")
    suffix = p.suffix.lower()
    if sample_time is not None and not (np.isfinite(sample_time) and sample_time > 0):
        raise DataFileError(f"{where}: sample time {sample_time!r}; valid range is > 0 s")
    if isinstance(lag_samples, bool) or not isinstance(lag_samples, int | np.integer) \
            or lag_samples < 0:
        raise DataFileError(f"{where}: lag_samples = {lag_samples!r}; valid range is an "
                            "integer >= 0")
    meta: dict = {}
    if suffix == ".csv" and columns is None:
        cols, meta = _read_csv(p)
    elif suffix == ".mat":
        try:
            mat = scipy.io.loadmat(p, squeeze_me=False)
        except Exception as exc:  # scipy raises several types for corrupt files
            raise DataFileError(f"{where}: not a readable MAT file ({exc})") from None
        cols = {}
        if columns is None:
            for name in ("t", "u", "y", "r"):
                if name in mat:
                    cols[name] = np.asarray(mat[name], dtype=float).ravel()
        else:
            for name, spec in columns.items():
                var, factor = _split_unit(spec, where)
                if var not in mat:
                    names = sorted(k for k in mat if not k.startswith("__"))
                    raise DataFileError(f"{where}: no variable {var!r} for column {name}; "
                                        f"valid range is one of {', '.join(names)}")
                try:
                    cols[name] = np.asarray(mat[var], dtype=float).ravel() * factor
                except (TypeError, ValueError):
                    raise DataFileError(f"{where}: variable {var!r} is not numeric") from None
    elif columns is not None and suffix in (".csv", ".dat", ".txt"):
        cols = _read_mapped(p, columns, where, csv=suffix == ".csv")
    elif suffix in (".dat", ".txt"):
        raise DataFileError(f"{where}: a headerless {suffix} file needs a column map "
                            "(e.g. --columns u=1,y=5:um --sample-time-s 0.005)")
    else:
        raise DataFileError(f"{where}: suffix {p.suffix!r}; valid range is .csv, .mat, .dat "
                            "or .txt")
    if "t" not in cols and sample_time is not None and "u" in cols:
        cols["t"] = np.arange(np.asarray(cols["u"]).size) * float(sample_time)
    for name in ("t", "u", "y"):
        if name not in cols:
            hint = " (or give the sample time)" if name == "t" else ""
            raise DataFileError(f"{where}: no column {name!r}{hint}; "
                                "a record needs t [s], u [V] and y [m] (r [m] optional)")
    if lag_samples:
        n = np.asarray(cols["u"]).size
        if lag_samples >= n:
            raise DataFileError(f"{where}: lag_samples = {lag_samples}; valid range is < {n}")
        cols = {k: (np.asarray(v)[lag_samples:] if k == "y" else np.asarray(v)[: n - lag_samples])
                for k, v in cols.items()}
        meta["lag_samples"] = lag_samples
    _check_columns({k: cols.get(k) for k in ("t", "u", "y", "r")}, where)
    return Record(t=cols["t"], u=cols["u"], y=cols["y"], r=cols.get("r"), meta=meta)


def _read_mapped(p: Path, columns: dict[str, str], where: str, *, csv: bool
                 ) -> dict[str, np.ndarray]:
    header = None
    if csv:
        with open(p, encoding="utf-8", errors="replace") as fh:
            for line in fh:
                s = line.strip()
                if s and not s.startswith("#"):
                    header = [h.strip() for h in s.split(",")]
                    break
    try:
        data = np.loadtxt(p, delimiter="," if csv else None, skiprows=1 if csv else 0,
                          comments="#", ndmin=2)
    except ValueError as exc:
        raise DataFileError(f"{where}: cannot parse numbers ({exc})") from None
    out = {}
    for name, spec in columns.items():
        src, factor = _split_unit(spec, where)
        if header is not None and src in header:
            j = header.index(src)
        elif src.isdigit() and 1 <= int(src) <= data.shape[1]:
            j = int(src) - 1
        else:
            raise DataFileError(f"{where}: column {src!r} for {name}; valid range is "
                                f"1 to {data.shape[1]}" + (f" or one of {', '.join(header)}"
                                                           if header else ""))
        out[name] = data[:, j] * factor
    return out


def _read_csv(p: Path) -> tuple[dict[str, np.ndarray], dict]:
    meta: dict[str, str] = {}
    header: list[str] | None = None
    rows_start = 0
    with open(p, encoding="utf-8", errors="replace") as fh:
        for i, line in enumerate(fh):
            s = line.strip()
            if not s:
                continue
            if s.startswith("#"):
                if " = " in s:
                    k, v = s[1:].split(" = ", 1)
                    meta[k.strip()] = v.strip()
                continue
            header = [h.strip().lower() for h in s.split(",")]
            rows_start = i + 1
            break
    if header is None:
        raise DataFileError(f"data file {str(p)!r}: no header row (expected e.g. 't,u,y')")
    known = {"t", "u", "y", "r"}
    for h in header:
        if h not in known:
            raise DataFileError(f"data file {str(p)!r}: unknown column {h!r}; "
                                "valid columns are t, u, y, r")
    try:
        data = np.loadtxt(p, delimiter=",", skiprows=rows_start, comments="#", ndmin=2)
    except ValueError as exc:
        raise DataFileError(f"data file {str(p)!r}: cannot parse numbers ({exc})") from None
    if data.shape[1] != len(header):
        raise DataFileError(f"data file {str(p)!r}: {data.shape[1]} columns but the header "
                            f"names {len(header)}")
    return {h: data[:, j].copy() for j, h in enumerate(header)}, meta
