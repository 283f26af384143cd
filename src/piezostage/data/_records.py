"""Measured-data records and their files: CSV with a header, and MATLAB ``.mat``.

A record holds ``t`` (s), ``u`` (V applied to the stack), ``y`` (m, measured displacement) and
optionally ``r`` (m, reference). The same files come from the virtual stage and from a user's
rig, so every later command works on either. On reading, the record is checked: equal lengths,
no NaN or inf, strictly increasing and uniformly sampled time.

CSV layout::

    # piezostage record: t [s], u [V], y [m], r [m]
    t,u,y,r
    0.0,0.0,1.2e-8,0.0
    ...

Lines starting with ``#`` are comments; the header row names the columns (any order; ``r``
optional, and so are a closed-loop run's ``u_ff`` [V] and ``r_loop`` [m]). ``.mat`` files hold
the variables ``t``, ``u``, ``y`` and optionally ``r``, ``u_ff``, ``r_loop``.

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

import contextlib
import os
import sys
from dataclasses import field
from pathlib import Path

import numpy as np

from .._atomic import atomic_path
from .._errors import DataFileError
from .._frozen import frozen

__all__ = ["UNITS", "Record", "RecordWriter", "parse_columns", "read_csv_table", "read_record",
           "write_record"]

#: Unit suffixes of a column map and their factor to SI (signals of other rigs: currents and
#: angles are kept in A and rad, which piezostage then treats as the "u" and "y" units).
UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9, "V": 1.0, "mV": 1e-3, "kV": 1e3,
         "m": 1.0, "mm": 1e-3, "um": 1e-6, "nm": 1e-9, "A": 1.0, "mA": 1e-3, "rad": 1.0,
         "mrad": 1e-3, "urad": 1e-6, "deg": float(np.pi / 180.0)}

_UNIFORM_TOL = 1e-3  # relative deviation of any time step from the median step
_CHECK_BLOCK = 1 << 16  # samples per block of the time-step check
_MAT_HEADER = b"MATLAB 5.0 MAT-file, written by piezostage"


@frozen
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
    u_ff : ndarray or None
        V, feedforward voltage of a closed-loop run (optional column ``u_ff``).
    r_loop : ndarray or None
        m, reference the loop received after shaper, ZPETC and learned feedforward (optional
        column ``r_loop``).

    Raises
    ------
    DataFileError
        Columns of unequal length or not 1-D, NaN or inf, fewer than 2 samples, or a time that
        is not strictly increasing and uniform (within 0.1 % of the median step).

    Examples
    --------
    >>> import numpy as np
    >>> from piezostage.data import Record
    >>> t = np.arange(5) * 1e-4
    >>> rec = Record(t=t, u=np.full(5, 10.0), y=np.zeros(5))
    >>> len(rec), round(rec.sample_time, 12), round(rec.duration, 12)
    (5, 0.0001, 0.0005)
    >>> Record(t=t[::-1], u=np.zeros(5), y=np.zeros(5))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    piezostage._errors.DataFileError: record: time column t is not strictly increasing ...
    """

    t: np.ndarray
    u: np.ndarray
    y: np.ndarray
    r: np.ndarray | None = None
    meta: dict = field(default_factory=dict)
    u_ff: np.ndarray | None = None
    r_loop: np.ndarray | None = None

    def __post_init__(self) -> None:
        _check_columns({"t": self.t, "u": self.u, "y": self.y, "r": self.r, "u_ff": self.u_ff,
                        "r_loop": self.r_loop}, "record")

    @property
    def sample_time(self) -> float:
        """Ts in s (median step)."""
        return float(np.median(np.diff(self.t)))

    @property
    def duration(self) -> float:
        """Length in s: ``n`` samples times the sample time."""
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
        if not np.isfinite(a).all():
            i = int(np.flatnonzero(~np.isfinite(a))[0])
            raise DataFileError(f"{source}: column {name} has a NaN or inf at sample {i}; "
                                "valid range is finite numbers")
    t = np.asarray(t, dtype=float)
    if t.size < 2:
        raise DataFileError(f"{source}: {t.size} samples; valid range is >= 2 samples")
    # steps block by block (no full-length temporaries): strictly increasing, and all within
    # the tolerance of each other, which puts each within it of the median (between them)
    lo, hi = np.inf, -np.inf
    for k0 in range(0, t.size - 1, _CHECK_BLOCK):
        d = np.diff(t[k0:k0 + _CHECK_BLOCK + 1])
        lo, hi = min(lo, float(d.min())), max(hi, float(d.max()))
    if lo > 0 and hi - lo <= _UNIFORM_TOL * lo:
        return
    dt = np.diff(t)
    if np.any(dt <= 0):
        i = int(np.flatnonzero(dt <= 0)[0])
        raise DataFileError(f"{source}: time column t is not strictly increasing at sample {i + 1} "
                            f"(t = {t[i + 1]:.9g} s after {t[i]:.9g} s)")
    med = float(np.median(dt, overwrite_input=True))  # reorders dt: fine for max and min
    # the largest deviation from two reductions; the per-step array only to report a failure
    if max(float(dt.max()) - med, med - float(dt.min())) > _UNIFORM_TOL * med:
        dt = np.diff(t)
        dev = np.abs(dt - med) / med
        i = int(np.argmax(dev))
        raise DataFileError(f"{source}: time column t is not uniformly sampled: step {i + 1} is "
                            f"{dt[i]:.6g} s against a median of {med:.6g} s; valid range is "
                            f"within {_UNIFORM_TOL:.1%} of the median")


def write_record(path: str | os.PathLike[str], record: Record) -> Path:
    """Write ``record`` to ``path`` (``.csv`` or ``.mat``) atomically.

    CSV numbers are written as the shortest decimal that reads back to the same float64
    (polars' ``write_csv``, the Ryu algorithm), so a write/read round trip is exact. The same
    record gives the same bytes (the MAT header carries no date). Both writers stream: CSV in
    batches of rows, MAT column by column into the file, so the memory a write takes beyond the
    record is a batch (CSV) or nothing (MAT: the bytes go straight from the arrays).

    Parameters
    ----------
    path : str or os.PathLike
        Output file; the suffix, ``.csv`` or ``.mat``, picks the format.
    record : Record
        What to write (t in s, u in V, y and r in m).

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    DataFileError
        Another suffix (nothing is written).

    Examples
    --------
    >>> import numpy as np
    >>> from piezostage.data import Record, read_record, write_record
    >>> rec = Record(t=np.arange(3) * 1e-4, u=np.array([0.0, 1.5, 3.0]), y=np.zeros(3))
    >>> p = write_record("step.csv", rec)
    >>> print(p.read_text())  # doctest: +NORMALIZE_WHITESPACE
    # piezostage record: t [s], u [V], y [m]
    t,u,y
    0.0,0.0,0.0
    0.0001,1.5,0.0
    0.0002,3.0,0.0
    >>> read_record(p).u.tolist()
    [0.0, 1.5, 3.0]
    """
    names = [n for n in _COLUMNS if n != "t" and getattr(record, n) is not None]
    with RecordWriter(path, record.t, columns=names, meta=record.meta, checked=True) as w:
        w.write(0, len(record), **{n: getattr(record, n) for n in names})
    return Path(path)


# the columns of a record file and their units: t, u, y required, the others optional
_COLUMNS = {"t": "s", "u": "V", "y": "m", "r": "m", "u_ff": "V", "r_loop": "m"}

# MAT-file level 5 (MathWorks, "MAT-File Format", 2021): data element types and array class
_MI_INT8, _MI_INT32, _MI_UINT32, _MI_DOUBLE, _MI_MATRIX = 1, 5, 6, 9, 14
_MX_DOUBLE_CLASS = 6
_CSV_ROWS = 1 << 16  # rows formatted per polars call (each call costs ~0.5 ms)


def _mat_element_head(name: str, n: int) -> bytes:
    """Tag and header of an n x 1 double matrix of a level-5 MAT file, up to its data."""
    raw = name.encode("ascii")
    if len(raw) <= 4:  # small data element: tag and name in 8 bytes
        name_el = np.array([(len(raw) << 16) | _MI_INT8], "<u4").tobytes() + raw.ljust(4, b"\0")
    else:
        pad = -len(raw) % 8
        name_el = np.array([_MI_INT8, len(raw)], "<u4").tobytes() + raw + bytes(pad)
    head = (np.array([_MI_UINT32, 8, _MX_DOUBLE_CLASS, 0], "<u4").tobytes()
            + np.array([_MI_INT32, 8], "<u4").tobytes() + np.array([n, 1], "<i4").tobytes()
            + name_el + np.array([_MI_DOUBLE, 8 * n], "<u4").tobytes())
    return np.array([_MI_MATRIX, len(head) + 8 * n], "<u4").tobytes() + head


class RecordWriter:
    """Write a record file (``.csv`` or ``.mat``) block by block, as its samples are computed.

    The time column is given whole at the start (a simulation knows its sample times); the
    other columns come in blocks of consecutive rows, in order, so a long simulation can stream
    its record to disk while it runs (``VirtualStage.simulate(..., sink=writer.write)``). The
    file is the one :func:`write_record` writes for the whole record, byte for byte (a MAT
    file's columns are written at their offsets, streamed from the arrays without a copy; a
    CSV file's rows as the shortest decimals that read back to the same float64), and it is
    written atomically: it appears under ``path`` only when the ``with`` block ends with every
    row written.

    Parameters
    ----------
    path : str or os.PathLike
        Output file; its suffix, ``.csv`` or ``.mat``, picks the format.
    t : ndarray
        Sample times, s: strictly increasing and uniform (checked here).
    columns : sequence of str
        The other columns, among ``u``, ``y`` (required), ``r``, ``u_ff``, ``r_loop``.
    meta : dict, optional
        Description written as CSV comments.
    checked : bool
        The columns were checked already (a :class:`Record`'s): skip the checks of the values.

    Raises
    ------
    DataFileError
        Another suffix, unknown or missing columns, a time column that is not uniform, a block
        out of order, of another length, or with a NaN or inf, or rows missing at the end.

    Examples
    --------
    >>> import numpy as np
    >>> from piezostage.data import RecordWriter, read_record
    >>> t = np.arange(4) * 1e-4
    >>> with RecordWriter("blocks.mat", t, columns=("u", "y")) as w:
    ...     w.write(0, 2, u=np.array([1.0, 2.0]), y=np.zeros(2))
    ...     w.write(2, 4, u=np.array([3.0, 4.0]), y=np.zeros(2))
    >>> read_record("blocks.mat").u.tolist()
    [1.0, 2.0, 3.0, 4.0]
    """

    def __init__(self, path: str | os.PathLike[str], t: np.ndarray, *,
                 columns=("u", "y"), meta: dict | None = None, checked: bool = False) -> None:
        self.path = Path(path)
        self._suffix = self.path.suffix.lower()
        where = f"output file {str(self.path)!r}"
        if self._suffix not in (".csv", ".mat"):
            raise DataFileError(f"{where}: suffix {self.path.suffix!r}; valid range is .csv or "
                                ".mat")
        unknown = [c for c in columns if c not in _COLUMNS or c == "t"]
        if unknown or not {"u", "y"} <= set(columns):
            raise DataFileError(f"{where}: columns {list(columns)}; valid range is u, y and "
                                "optionally r, u_ff, r_loop")
        self._t = np.ascontiguousarray(t, dtype="<f8")
        if not checked:
            _check_columns({"t": self._t}, where)
        self._where = where
        self._names = ["t", *(n for n in _COLUMNS if n in columns)]
        self._meta = dict(meta or {})
        self._checked = checked
        self._n = self._t.size
        self._done = 0
        self._fh = None
        self._stack: contextlib.ExitStack | None = None
        self._offsets: dict[str, int] = {}

    def __enter__(self) -> RecordWriter:
        self._stack = contextlib.ExitStack()
        tmp = self._stack.enter_context(atomic_path(self.path))
        try:
            self._fh = self._stack.enter_context(open(tmp, "wb"))
            if self._suffix == ".mat":
                self._start_mat()
            else:
                self._start_csv()
        except BaseException:
            self._close(*sys.exc_info())
            raise
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None and self._done != self._n:
            missing = DataFileError(f"{self._where}: {self._done} of {self._n} rows written; "
                                    "valid range is all of them")
            self._close(DataFileError, missing, None)
            raise missing
        self._close(exc_type, exc, tb)

    def _close(self, exc_type, exc, tb) -> None:
        """Close the file, then rename it onto the path (or remove it after an error)."""
        self._fh = None
        stack, self._stack = self._stack, None
        if stack is not None:
            stack.__exit__(exc_type, exc, tb)

    def write(self, k0: int, k1: int, **cols: np.ndarray) -> None:
        """Write rows ``k0:k1`` of every column (after rows ``0:k0``).

        Parameters
        ----------
        k0, k1 : int
            First and one-past-last row.
        **cols : ndarray
            Each column named at construction, ``k1 - k0`` values (in its unit).
        """
        if self._fh is None:
            raise DataFileError(f"{self._where}: written outside its with block")
        if k0 != self._done or not k0 < k1 <= self._n or set(cols) != set(self._names[1:]):
            raise DataFileError(f"{self._where}: rows {k0}:{k1} of columns {sorted(cols)}; "
                                f"valid range is rows {self._done}:<= {self._n} of columns "
                                f"{self._names[1:]}")
        block = {}
        for name in self._names[1:]:
            a = np.ascontiguousarray(cols[name], dtype="<f8")
            if a.shape != (k1 - k0,):
                raise DataFileError(f"{self._where}: column {name} block of shape {a.shape}; "
                                    f"valid range is ({k1 - k0},)")
            if not self._checked and not np.isfinite(a).all():
                i = k0 + int(np.flatnonzero(~np.isfinite(a))[0])
                raise DataFileError(f"{self._where}: column {name} has a NaN or inf at sample "
                                    f"{i}; valid range is finite numbers")
            block[name] = a
        if self._suffix == ".mat":
            fd = self._fh.fileno()
            # the time column's rows with the others' (in the writer's thread, not up front)
            for name, a in (("t", self._t[k0:k1]), *block.items()):
                os.pwrite(fd, memoryview(a).cast("B"), self._offsets[name] + 8 * k0)
        else:
            self._csv_rows(k0, k1, block)
        self._done = k1

    # MAT: the file header and every column's head now, the data at its offset as it comes
    def _start_mat(self) -> None:
        if 8 * self._n + 64 >= 2**31:
            raise DataFileError(f"record of {self._n} samples: above the 2 GB per variable of a "
                                "level-5 MAT file; valid range is < 2.7e8 samples (or write .csv)")
        fd = self._fh.fileno()
        header = (_MAT_HEADER.ljust(116, b" ") + bytes(8) + np.array([0x0100], "<u2").tobytes()
                  + b"IM")
        os.pwrite(fd, header, 0)
        pos = len(header)
        for name in self._names:
            head = _mat_element_head(name, self._n)
            os.pwrite(fd, head, pos)
            self._offsets[name] = pos + len(head)
            pos += len(head) + 8 * self._n
        os.truncate(fd, pos)

    # CSV: the comments and the header row now, the rows as they come
    def _start_csv(self) -> None:
        head = ["# piezostage record: " + ", ".join(f"{n} [{_COLUMNS[n]}]" for n in self._names)]
        head += [f"# {k} = {v}" for k, v in self._meta.items()]
        head.append(",".join(self._names))
        self._fh.write(("\n".join(head) + "\n").encode("utf-8"))
        self._fh.flush()

    def _csv_rows(self, k0: int, k1: int, block: dict[str, np.ndarray]) -> None:
        # polars formats the shortest round-trip decimals (Ryu) in compiled code; np.savetxt
        # or Python's % formatting cost about 1 us a value (a 300 s record has 9e6)
        import polars as pl  # only where a CSV record is written (0.2 s of import)

        for r0 in range(k0, k1, _CSV_ROWS):
            r1 = min(k1, r0 + _CSV_ROWS)
            frame = pl.DataFrame({"t": self._t[r0:r1],
                                  **{n: a[r0 - k0:r1 - k0] for n, a in block.items()}})
            frame.write_csv(self._fh, include_header=False, line_terminator="\n")


def parse_columns(text: str) -> dict[str, str]:
    """Parse a column map, ``"u=1,y=5:um"`` -> ``{"u": "1", "y": "5:um"}`` (``--columns``).

    Parameters
    ----------
    text : str
        Comma-separated ``name=source[:unit]`` items, name one of t, u, y, r; source a column
        number (1-based) or name; unit one of the units :func:`read_record` converts.

    Returns
    -------
    dict of str to str
        ``{name: "source[:unit]"}``, as ``read_record``'s ``columns``.

    Raises
    ------
    DataFileError
        An item without ``=``, an unknown name or an empty source.
    """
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
    path : str or os.PathLike
        A CSV file with a ``t,u,y[,r]`` header (any column order, ``#`` comments; ``# key =
        value`` comments become ``meta``), a MAT file with the variables ``t``, ``u``, ``y``
        and optionally ``r`` (t in s, u in V, y and r in m), or, with ``columns``, a
        whitespace- or comma-separated numeric table (``.dat``, ``.txt``, ``.csv``).
    columns : dict, optional
        ``{"u": source, "y": source, "t": source, "r": source}`` (see the module docstring);
        default: the columns named t, u, y, r.
    sample_time : float, optional
        s, when the file has no time column (then t = k * sample_time).
    lag_samples : int
        Samples by which the output lags the input in the file (dropped at the ends).

    Returns
    -------
    Record
        The checked record (``meta`` is empty for a MAT file).

    Raises
    ------
    DataFileError
        Missing file or column, unequal lengths, NaN/inf, non-monotonic or non-uniform time.
    """
    p, cols, meta = _read_columns(path, columns=columns, sample_time=sample_time,
                                  lag_samples=lag_samples)
    where = f"data file {str(p)!r}"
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
    _check_columns({k: cols.get(k) for k in _COLUMNS}, where)
    return Record(t=cols["t"], u=cols["u"], y=cols["y"], r=cols.get("r"), meta=meta,
                  u_ff=cols.get("u_ff"), r_loop=cols.get("r_loop"))


def _read_columns(path, *, columns: dict[str, str] | None = None,
                  sample_time: float | None = None, lag_samples: int = 0,
                  ) -> tuple[Path, dict[str, np.ndarray], dict]:
    """Read the named columns of a data file (``.csv`` with a header, ``.mat``, or mapped).

    The one reader behind :func:`read_record` and :func:`~piezostage.data.read_reference`,
    before the record's own checks.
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
        import scipy.io

        try:
            mat = scipy.io.loadmat(p, squeeze_me=False)
        except Exception as exc:  # scipy raises several types for corrupt files
            raise DataFileError(f"{where}: not a readable MAT file ({exc})") from None
        cols = {}
        if columns is None:
            for name in _COLUMNS:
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
    return p, cols, meta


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


def read_csv_table(path: str | os.PathLike[str], known, *, what: str = "data file",
                   example: str = "t,u,y", missing_as_nan: bool = False
                   ) -> tuple[dict[str, np.ndarray], list[str]]:
    """Read a CSV table with ``#`` comment lines, a header row of known column names and rows.

    The shared reader of piezostage's CSV formats (records, FRF files).

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    known : collection of str
        The valid column names (lower case; the header is matched case-insensitively).
    what : str
        How errors name the file (``"data file"``, ``"FRF file"``).
    example : str
        A valid header, for the error when there is none.
    missing_as_nan : bool
        Read an empty field as NaN (the caller checks it) instead of refusing the file.

    Returns
    -------
    columns : dict of str to ndarray
        Each column by its header name.
    comments : list of str
        The ``#`` lines before the header, without the ``#``, stripped.

    Raises
    ------
    DataFileError
        No header row, an unknown or repeated column, a value that is not a number, or rows
        with another number of columns than the header.
    """
    p = Path(path)
    where = f"{what} {str(p)!r}"
    comments: list[str] = []
    header: list[str] | None = None
    rows_start = 0
    with open(p, encoding="utf-8", errors="replace") as fh:
        for i, line in enumerate(fh):
            s = line.strip()
            if not s:
                continue
            if s.startswith("#"):
                comments.append(s[1:].strip())
                continue
            header = [h.strip().lower() for h in s.split(",")]
            rows_start = i + 1
            break
    if header is None:
        raise DataFileError(f"{where}: no header row (expected e.g. {example!r})")
    for h in header:
        if h not in known:
            raise DataFileError(f"{where}: unknown column {h!r} in the header; valid columns "
                                "are " + ", ".join(known))
    repeated = sorted({h for h in header if header.count(h) > 1})
    if repeated:
        # which of two same-named columns is meant cannot be told: refuse rather than pick one
        raise DataFileError(f"{where}: column {repeated[0]!r} appears "
                            f"{header.count(repeated[0])} times in the header; valid range is "
                            "each column once")
    try:
        if missing_as_nan:
            data = np.genfromtxt(p, delimiter=",", skip_header=rows_start, comments="#",
                                 ndmin=2, invalid_raise=True, filling_values=np.nan)
        else:
            data = np.loadtxt(p, delimiter=",", skiprows=rows_start, comments="#", ndmin=2)
    except ValueError as exc:
        raise DataFileError(f"{where}: cannot parse numbers ({exc})") from None
    n = data.shape[1] if data.size else 0
    if n != len(header):
        raise DataFileError(f"{where}: {n} columns but the header names {len(header)}")
    return {h: data[:, j].copy() for j, h in enumerate(header)}, comments


def _meta_value(text: str) -> int | float | str:
    """Parse a ``# key = value`` comment's value: the int or float written, else the text."""
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _read_csv(p: Path) -> tuple[dict[str, np.ndarray], dict]:
    cols, comments = read_csv_table(p, _COLUMNS)
    meta = {k.strip(): _meta_value(v.strip()) for k, v in
            (c.split(" = ", 1) for c in comments if " = " in c)}
    return cols, meta
