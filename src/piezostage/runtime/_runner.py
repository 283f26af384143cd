"""The 10 kHz loop runner, paced in C (issue 11, point 5).

An exported controller design closed on the virtual stage or on a Comedi DAQ board.

The loop itself is C (``_c/runner.c``), compiled together with the export directory's
``piezoctl.c`` and ``piezoctl_params.c`` into one shared library, so the runner runs exactly
what was exported. It wakes on an absolute deadline grid (``clock_nanosleep`` with
``TIMER_ABSTIME`` on ``CLOCK_MONOTONIC``), under ``SCHED_FIFO`` with the memory locked
(``mlockall``) where the system permits, and limits the command (voltage range, slew rate)
whatever the controller does. Input and output are two C callbacks:

- ``sim``: the virtual stage's own compiled kernel (:func:`piezostage.stage.output`,
  :func:`~piezostage.stage.sensor_reading`, :func:`~piezostage.stage.stage_step`) wrapped as
  numba ``@cfunc`` callbacks over one buffer that holds the twin's state, so there is no second
  copy of the twin; per sample the same order as :func:`piezostage.control.track`: read the
  sensor, compute, write the command.
- ``comedi``: one analog output and one analog input through libcomedi (``_c/rt_comedi.c``,
  built where ``<comedilib.h>`` exists).

The log (``t, r, y, u`` in SI, the wake-up latency and the compute time in microseconds) is
kept in memory during the run and written atomically afterwards, with the stop reason.
"""

from __future__ import annotations

import hashlib
import math
import os
import re
import shlex
import shutil
import subprocess
import tempfile
from dataclasses import field, replace
from pathlib import Path

import numba
import numpy as np
from numba import types

from .._atomic import atomic_path
from .._errors import DataFileError, ParameterError
from .._frozen import frozen
from .._validate import check_finite, check_integer, check_positive
from ..stage import VirtualStage, modal_blocks, output, sensor_reading, stage_step
from ._build import CFLAGS, compile_c

__all__ = [
    "STOP_REASONS",
    "ComediSettings",
    "RunResult",
    "RunnerSettings",
    "comedi_available",
    "latency_summary",
    "run_baseline",
    "run_design",
    "write_run_log",
]

_C_DIR = Path(__file__).with_name("_c")
_RUNNER_SOURCES = ("runner.c", "runner.h")
_COMEDI_SOURCES = ("rt_comedi.c", "rt_comedi.h")
_DESIGN_FILES = ("piezoctl.h", "piezoctl.c", "piezoctl_params.c")

# RT_STOP_* of runner.h, in order
STOP_REASONS = ("completed", "interrupted", "measurement-nan", "measurement-range", "overruns",
                "command-nan", "read-error", "write-error")
_AREF = {"ground": 0, "common": 1, "diff": 2, "other": 3}


@frozen
class RunnerSettings:
    """Timing and safety settings of the loop runner (SI; timing in s).

    Attributes
    ----------
    period_s : float
        Loop period T, s (the design's sample time, 1e-4 s for the thesis's 10 kHz).
    u_min, u_max : float or None
        Command range, V at the stack: the runner never writes outside it (None: the
        design's command limits, ``u_min``/``u_max`` of ``piezoctl_design``).
    slew_v_per_s : float
        Largest command change, V/s (``slew_v_per_s * period_s`` per sample).
    rest_v : float or None
        Safe output, V: where the output is at the start, and where the runner ramps it (at
        the slew limit) when it stops for any reason (None: ``u_min``, the stack's rest).
    y_min, y_max : float
        Acceptable measurement, m: outside it (or NaN) the runner stops.
    max_overruns : int
        The runner stops after more than this many overruns (a sample whose command was
        written after the next sample's deadline).
    priority : int
        ``SCHED_FIFO`` priority of the loop, 1 to 99 (0: keep the normal policy).
    lock_memory : bool
        ``mlockall`` during the run (no page faults in the loop).
    """

    period_s: float = 1e-4
    u_min: float | None = None
    u_max: float | None = None
    slew_v_per_s: float = 1e5
    rest_v: float | None = None
    y_min: float = -20e-6
    y_max: float = 200e-6
    max_overruns: int = 100
    priority: int = 80
    lock_memory: bool = True

    def __post_init__(self) -> None:
        check_positive("period_s", self.period_s, unit="s")
        if self.period_s > 1.0:
            raise ParameterError("period_s", self.period_s, "(0, 1] s", unit="s")
        if self.period_s < 1e-9:
            raise ParameterError("period_s", self.period_s, ">= 1e-9 s (1 ns, the clock's "
                                 "resolution)", unit="s")
        for name in ("u_min", "u_max", "rest_v"):
            if getattr(self, name) is not None:
                check_finite(name, getattr(self, name), unit="V")
        lo, hi = self.u_min, self.u_max
        if lo is not None and hi is not None and not hi > lo:
            raise ParameterError("u_max", hi, f"> u_min = {lo:g} V", unit="V")
        check_positive("slew_v_per_s", self.slew_v_per_s, unit="V/s")
        rest = self.rest_v
        if rest is not None and ((lo is not None and rest < lo) or (hi is not None and rest > hi)):
            raise ParameterError("rest_v", rest, f"[{lo if lo is not None else -math.inf:g}, "
                                 f"{hi if hi is not None else math.inf:g}] V (u_min to u_max)",
                                 unit="V")
        check_finite("y_min", self.y_min, unit="m")
        check_finite("y_max", self.y_max, unit="m")
        if not self.y_max > self.y_min:
            raise ParameterError("y_max", self.y_max, f"> y_min = {self.y_min:g} m", unit="m")
        check_integer("max_overruns", self.max_overruns, low=0)
        check_integer("priority", self.priority, low=0, high=99)


@frozen
class ComediSettings:
    """The DAQ channels of the ``comedi`` backend.

    Attributes
    ----------
    device : str
        Comedi device file, e.g. ``/dev/comedi0``.
    ao_subdevice, ai_subdevice : int
        Subdevice indices; -1 takes the board's first analog-output / analog-input one.
    ao_channel, ai_channel : int
    ao_range, ai_range : int
        Comedi range indices (``comedi_board_info`` lists them; 0 is +/-10 V on the NI
        PCI-6259).
    ai_aref : {"ground", "common", "diff", "other"}
        Input reference.
    amplifier_gain : float
        V at the stack per V of DAC output (the thesis's PI E-413.D2: 50). The command u (V at
        the stack) is written as ``u / amplifier_gain``.
    sensor_scale_m_per_v, sensor_offset_m : float
        The measurement is ``y = sensor_scale_m_per_v * v_adc + sensor_offset_m`` (m); the
        thesis's EX-V64 at 5 V/mm on aluminium with gain 1.5 reads 3e-4 m/V.
    """

    amplifier_gain: float
    sensor_scale_m_per_v: float
    device: str = "/dev/comedi0"
    ao_subdevice: int = -1
    ao_channel: int = 0
    ao_range: int = 0
    ai_subdevice: int = -1
    ai_channel: int = 0
    ai_range: int = 0
    ai_aref: str = "ground"
    sensor_offset_m: float = 0.0

    def __post_init__(self) -> None:
        check_positive("amplifier_gain", self.amplifier_gain, unit="V/V")
        check_finite("sensor_scale_m_per_v", self.sensor_scale_m_per_v, unit="m/V")
        if self.sensor_scale_m_per_v == 0:
            raise ParameterError("sensor_scale_m_per_v", 0.0, "a non-zero scale", unit="m/V")
        check_finite("sensor_offset_m", self.sensor_offset_m, unit="m")
        for name in ("ao_subdevice", "ai_subdevice"):
            check_integer(name, getattr(self, name), low=-1)
        for name in ("ao_channel", "ai_channel", "ao_range", "ai_range"):
            check_integer(name, getattr(self, name), low=0)
        if self.ai_aref not in _AREF:
            raise ParameterError("ai_aref", self.ai_aref, "one of: " + ", ".join(_AREF))


@frozen
class RunResult:
    """A run of the loop runner: the log and its timing summary.

    Attributes
    ----------
    t : ndarray
        Sample times on the deadline grid, ``k * period_s``, s.
    r : ndarray
        Reference sample k, m.
    y : ndarray
        Measurement, m.
    u : ndarray
        Command written (after the runner's limits), V.
    latency_us : ndarray
        Wake-up time after the sample's deadline, us.
    compute_us : ndarray
        From wake-up to the command written (read, controller, write), us.
    overruns : int
        Samples whose command was written after the next sample's deadline.
    stop : str
        One of :data:`STOP_REASONS`.
    stop_reason : str
        The stop in words (with the value and the sample that caused it).
    rest_samples : int
        Outputs written after the last row to bring the output to ``rest_v``.
    final_output_v : float
        Last command written, V.
    preview : int
        Samples of reference preview of the design.
    settings : RunnerSettings
    backend : str
    warnings : tuple of str
        Scheduling the system refused (SCHED_FIFO, mlockall), period unlike the design's.
    info : dict
        Run description for the log (design directory, backend options, seed).
    """

    t: np.ndarray
    r: np.ndarray
    y: np.ndarray
    u: np.ndarray
    latency_us: np.ndarray
    compute_us: np.ndarray
    overruns: int
    stop: str
    stop_reason: str
    rest_samples: int
    final_output_v: float
    preview: int
    settings: RunnerSettings
    backend: str
    warnings: tuple[str, ...] = ()
    info: dict = field(default_factory=dict)

    @property
    def samples(self) -> int:
        return int(self.t.size)

    def summary(self) -> dict:
        """Return a JSON-able summary of the run.

        Returns
        -------
        dict
            Samples, overruns, latency and compute percentiles (us), stop, settings.
        """
        return {
            "samples": self.samples, "overruns": self.overruns,
            "latency_us": latency_summary(self.latency_us),
            "compute_us": latency_summary(self.compute_us),
            "stop": self.stop, "stop_reason": self.stop_reason,
            "rest_samples": self.rest_samples, "final_output_v": self.final_output_v,
            "period_s": self.settings.period_s, "preview_steps": self.preview,
            "backend": self.backend, "warnings": list(self.warnings),
        }


def latency_summary(values_us: np.ndarray) -> dict:
    """Summarise a timing column.

    Parameters
    ----------
    values_us : array_like
        Times, us.

    Returns
    -------
    dict
        ``{median, p99, p999, max}`` in us (NaN for an empty column).

    Examples
    --------
    >>> from piezostage.runtime import latency_summary
    >>> {k: round(v, 3) for k, v in latency_summary(range(1, 1001)).items()}
    {'median': 500.5, 'p99': 990.01, 'p999': 999.001, 'max': 1000.0}
    """
    a = np.asarray(values_us, dtype=float)
    if a.size == 0:
        return {"median": math.nan, "p99": math.nan, "p999": math.nan, "max": math.nan}
    q = np.percentile(a, [50.0, 99.0, 99.9])
    return {"median": float(q[0]), "p99": float(q[1]), "p999": float(q[2]),
            "max": float(a.max())}


# -- building ------------------------------------------------------------------------------
def _cdef(header: Path) -> str:
    text = header.read_text()
    m = re.search(r"/\* cdef-begin \*/(.*?)/\* cdef-end \*/", text, re.S)
    if m is None:  # pragma: no cover - the shipped headers have the markers
        raise RuntimeError(f"{header}: no cdef-begin/cdef-end markers")
    return m.group(1)


def _compiler() -> str:
    cc = os.environ.get("CC") or "cc"
    if shutil.which(shlex.split(cc)[0]) is None:
        raise ParameterError("C compiler", cc, "an installed C99 compiler (cc, gcc or clang "
                             "on PATH, or $CC): the runner is compiled with the design")
    return cc


def comedi_available(cc: str | None = None) -> bool:
    """Tell whether libcomedi's header is found by the C compiler (Debian: libcomedi-dev).

    Parameters
    ----------
    cc : str, optional
        Compiler command (default ``$CC`` or ``cc``).

    Returns
    -------
    bool
        True when ``#include <comedilib.h>`` preprocesses.
    """
    cmd = shlex.split(cc or _compiler())
    try:
        proc = subprocess.run([*cmd, "-E", "-x", "c", "-", "-o", os.devnull],
                              input=b"#include <comedilib.h>\n", capture_output=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return proc.returncode == 0


def _cache_root() -> Path:
    env = os.environ.get("PIEZOSTAGE_CACHE_DIR")  # the runtime's cache (piezostage.runtime)
    if env:
        return Path(env) / "runner"
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "piezostage" / "runner"


def _design_files(design_dir: Path) -> list[Path]:
    d = Path(design_dir)
    if not d.is_dir():
        raise DataFileError(f"design directory {str(d)!r} does not exist (write one with "
                            "`piezostage export --out DIR`)")
    files = [d / f for f in _DESIGN_FILES]
    for f in files:
        if not f.is_file():
            raise DataFileError(f"design directory {str(d)!r} has no {f.name}; valid range is "
                                "a directory written by `piezostage export`")
    return files


def _build(design_dir: Path, *, comedi: bool) -> Path:
    """Compile runner.c (+ rt_comedi.c) with the design's C files into a cached .so.

    The build uses the runtime's own flags (:data:`piezostage.runtime.CFLAGS`, among them
    ``-ffp-contract=off``), so the runner's arithmetic is the simulations'.
    """
    cc = _compiler()
    design = _design_files(design_dir)
    own = [_C_DIR / f for f in _RUNNER_SOURCES + (_COMEDI_SOURCES if comedi else ())]
    h = hashlib.sha256()
    for part in (cc, *CFLAGS, str(comedi)):
        h.update(part.encode() + b"\0")
    for f in own + design:
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    lib = _cache_root() / h.hexdigest()[:20] / "librunner.so"
    if lib.is_file():
        return lib
    lib.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
        # the design's files in a directory of their own, so that `#include "piezoctl.h"`
        # finds the export's header (the one its params were written against)
        src = Path(tmp)
        for f in design:
            shutil.copyfile(f, src / f.name)
        sources = [_C_DIR / "runner.c", src / "piezoctl.c", src / "piezoctl_params.c"]
        if comedi:
            sources.append(_C_DIR / "rt_comedi.c")
        try:
            compile_c(sources, lib, cc=cc, shared=True, include_dirs=[src, _C_DIR],
                      libs=("comedi", "m") if comedi else ("m",))
        except RuntimeError as exc:
            lines = str(exc).splitlines()
            first = next((ln for ln in lines[1:] if "error" in ln), lines[-1] if lines else "")
            raise DataFileError(f"design directory {str(design_dir)!r}: the runner does not "
                                f"compile with it ({first.strip()})") from None
    return lib


_LIBS: dict[tuple[str, bool], tuple[object, object]] = {}


def _load(design_dir: Path, *, comedi: bool):
    """(ffi, lib) of the runner built for ``design_dir``."""
    import cffi

    path = _build(design_dir, comedi=comedi)
    key = (str(path), comedi)
    if key not in _LIBS:
        ffi = cffi.FFI()
        ffi.cdef(_cdef(_C_DIR / "runner.h"))
        ffi.cdef("const char *piezoctl_strerror(int code);")
        if comedi:
            ffi.cdef(_cdef(_C_DIR / "rt_comedi.h"))
        _LIBS[key] = (ffi, ffi.dlopen(str(path)))
    return _LIBS[key]


# -- the virtual stage as callbacks ---------------------------------------------------------
# buffer layout: a header of _HDR doubles, then x (n), A (n*n), B (n), C (n), work (n), pv,
# the linear step's block layout (modal_blocks, as doubles), noise (n_noise)
(_H_LEN, _H_N, _H_BAND, _H_K, _H_H, _H_U, _H_Q, _H_NPV, _H_NNOISE, _H_NBLOCKS) = range(10)
_HDR = 10
_READ_SIG = types.int32(types.voidptr, types.CPointer(types.float64))
_WRITE_SIG = types.int32(types.voidptr, types.float64)


@numba.njit(cache=True, inline="always")
def _sim_view(ctx):
    hdr = numba.carray(ctx, (_HDR,), np.float64)
    buf = numba.carray(ctx, (int(hdr[_H_LEN]),), np.float64)
    n = int(buf[_H_N])
    npv = int(buf[_H_NPV])
    o = _HDR
    x = buf[o:o + n]
    o += n
    A = buf[o:o + n * n].reshape((n, n))
    o += n * n
    B = buf[o:o + n]
    o += n
    C = buf[o:o + n]
    o += n
    work = buf[o:o + n]
    o += n
    pv = buf[o:o + npv]
    o += npv
    blocks = buf[o:o + int(buf[_H_NBLOCKS])]
    o += int(buf[_H_NBLOCKS])
    noise = buf[o:o + int(buf[_H_NNOISE])]
    return buf, x, A, B, C, work, pv, blocks, noise


@numba.cfunc(_READ_SIG, cache=True, error_model="numpy")
def _sim_read(ctx, y_out):
    buf, x, _A, _B, C, _work, pv, _blocks, noise = _sim_view(ctx)
    k = int(buf[_H_K])
    if k >= noise.shape[0]:
        return 1
    y_out[0] = sensor_reading(output(x, C), noise[k], pv)
    return 0


@numba.cfunc(_WRITE_SIG, cache=True, error_model="numpy")
def _sim_write(ctx, u):
    buf, x, A, B, _C, work, pv, blocks, _noise = _sim_view(ctx)
    u_stack, h, q = stage_step(x, buf[_H_H], buf[_H_Q], buf[_H_U], u, A, B, int(buf[_H_BAND]),
                               blocks, pv, work)
    buf[_H_U] = u_stack
    buf[_H_H] = h
    buf[_H_Q] = q
    buf[_H_K] += 1.0
    return 0


class _SimStage:
    """The twin's state in one float64 buffer the two callbacks work on."""

    def __init__(self, stage: VirtualStage, noise: np.ndarray) -> None:
        A, B, C, band, pv = stage.kernel_arrays()
        x, st = stage.initial_state()
        n = x.size
        blocks = modal_blocks(A, band).astype(np.float64)
        parts = [x, A.ravel(), B, C, np.zeros(n), pv, blocks, noise]
        hdr = np.zeros(_HDR)
        self.buf = np.ascontiguousarray(np.concatenate([hdr, *parts]), dtype=np.float64)
        b = self.buf
        b[_H_LEN] = b.size
        b[_H_N] = n
        b[_H_BAND] = band
        b[_H_K] = 0
        b[_H_H], b[_H_U], b[_H_Q] = st[0], st[1], st[2]
        b[_H_NPV] = pv.size
        b[_H_NNOISE] = noise.size
        b[_H_NBLOCKS] = blocks.size

    @property
    def stack_voltage(self) -> float:
        """The twin's stack voltage after the last command, V."""
        return float(self.buf[_H_U])

    @property
    def samples_applied(self) -> int:
        return int(self.buf[_H_K])


# -- running -------------------------------------------------------------------------------
def _reference_array(reference) -> np.ndarray:
    vals = getattr(reference, "values", reference)
    r = np.ascontiguousarray(vals, dtype=np.float64)
    if r.ndim != 1 or r.size < 1 or not np.all(np.isfinite(r)):
        raise ParameterError("reference", f"array of shape {r.shape}",
                             "a finite 1-D array of positions in m")
    return r


def _resolved(ffi, lib, s: RunnerSettings) -> RunnerSettings:
    """``s`` with the design's command limits where it leaves them to the design."""
    lo, hi = ffi.new("double *"), ffi.new("double *")
    lib.rt_design_limits(lo, hi)
    u_min = s.u_min if s.u_min is not None else float(lo[0])
    u_max = s.u_max if s.u_max is not None else float(hi[0])
    return replace(s, u_min=u_min, u_max=u_max, rest_v=s.rest_v if s.rest_v is not None
                   else u_min)


def _config(ffi, s: RunnerSettings):
    cfg = ffi.new("rt_config_t *")
    cfg.period_s = s.period_s
    cfg.u_min, cfg.u_max = s.u_min, s.u_max
    cfg.slew_v_per_s = s.slew_v_per_s
    cfg.rest_v = s.rest_v
    cfg.y_min, cfg.y_max = s.y_min, s.y_max
    cfg.max_overruns = int(s.max_overruns)
    cfg.priority = int(s.priority)
    cfg.lock_memory = 1 if s.lock_memory else 0
    return cfg


def _scheduling_warnings(res, s: RunnerSettings) -> list[str]:
    out = []
    if s.priority > 0 and res.fifo_errno:
        out.append(f"SCHED_FIFO priority {s.priority} not permitted "
                   f"({os.strerror(res.fifo_errno)}): the loop ran under the normal scheduler; "
                   "run as root or give the user an rtprio limit (/etc/security/limits.conf)")
    if s.lock_memory and res.mlock_errno:
        out.append(f"mlockall refused ({os.strerror(res.mlock_errno)}): page faults may delay "
                   "samples; raise the memlock limit (ulimit -l, /etc/security/limits.conf)")
    return out


def _stop_reason(stop: str, res, s: RunnerSettings, samples: int) -> str:
    k = samples - 1
    at = f" at sample {k} (t = {k * s.period_s:.6g} s)"
    v = float(res.stop_value)
    if stop == "completed":
        return f"completed: all {samples} samples"
    if stop == "interrupted":
        return "interrupted (SIGINT, Ctrl-C)" + at
    if stop == "measurement-nan":
        return f"measurement not finite (y = {v}){at}"
    if stop == "measurement-range":
        return (f"measurement out of range: y = {v:.6g} m outside [{s.y_min:g}, {s.y_max:g}] m"
                f"{at}")
    if stop == "overruns":
        return (f"too many overruns: {int(res.overruns)} > max {s.max_overruns} (commands "
                f"written after the next deadline){at}")
    if stop == "command-nan":
        return f"controller output not finite (u = {v}){at}"
    if stop == "read-error":
        return "input error (the measurement could not be read)" + at
    return "output error (the command could not be written)" + at


def _run(lib, ffi, r: np.ndarray, settings: RunnerSettings, read, write, ctx, *, backend: str,
         design_dir: Path, info: dict) -> RunResult:
    n = r.size
    logs = [np.empty(n) for _ in range(5)]
    settings = _resolved(ffi, lib, settings)
    cfg = _config(ffi, settings)
    io = ffi.new("rt_io_t *")
    io.read = read
    io.write = write
    io.ctx = ctx
    res = ffi.new("rt_result_t *")

    def ptr(a):
        return ffi.cast("double *", a.ctypes.data)

    rc = lib.rt_run(cfg, io, ptr(r), n, *map(ptr, logs), res)
    if rc == lib.RT_E_CONTROLLER:
        msg = ffi.string(lib.piezoctl_strerror(res.controller_error)).decode()
        raise DataFileError(f"design directory {str(design_dir)!r}: piezoctl_init refused the "
                            f"design (code {res.controller_error}: {msg})")
    if rc != lib.RT_OK:  # pragma: no cover - RunnerSettings checks what rt_check_config checks
        raise ParameterError("settings", settings, "settings rt_check_config accepts")
    m = int(res.samples)
    stop = STOP_REASONS[res.stop]
    warnings = _scheduling_warnings(res, settings)
    ts = float(lib.rt_design_sample_time())
    if abs(settings.period_s - ts) > 1e-9 * ts:
        warnings.append(f"the period {settings.period_s:g} s differs from the design's sample "
                        f"time {ts:g} s: the controller's discrete dynamics assume the design's")
    lr, ly, lu, lat, comp = (a[:m].copy() for a in logs)
    return RunResult(t=np.arange(m) * settings.period_s, r=lr, y=ly, u=lu, latency_us=lat,
                     compute_us=comp, overruns=int(res.overruns), stop=stop,
                     stop_reason=_stop_reason(stop, res, settings, m),
                     rest_samples=int(res.rest_samples),
                     final_output_v=float(res.final_output_v), preview=int(res.preview),
                     settings=settings, backend=backend, warnings=tuple(warnings),
                     info={"design": str(design_dir), "backend": backend, **info})


def run_design(design_dir: str | os.PathLike[str], reference, *, backend: str = "sim",
               settings: RunnerSettings | None = None, stage: VirtualStage | None = None,
               seed: int = 0, noise: np.ndarray | None = None,
               comedi: ComediSettings | None = None) -> RunResult:
    """Run an exported design in the paced C loop.

    Parameters
    ----------
    design_dir : path
        A directory written by ``piezostage export`` (``piezoctl.h``, ``piezoctl.c``,
        ``piezoctl_params.c``).
    reference : Signal or array_like
        Position reference, m, one value per period; the run lasts ``len(reference)``
        periods. At sample k the controller gets ``r[min(k + P, n - 1)]`` (P its preview).
    backend : {"sim", "comedi"}
        The virtual stage (its compiled kernel) or a Comedi DAQ board.
    settings : RunnerSettings, optional
        Period, limits and safety stops (default ``RunnerSettings()``).
    stage : VirtualStage, optional
        The twin of the ``sim`` backend (default ``VirtualStage()``).
    seed : int
        Seed of the twin's measurement noise (the stream :meth:`VirtualStage.noise` gives).
    noise : ndarray, optional
        The twin's measurement noise per sample, m, instead of the seeded stream (to try the
        safety stops, e.g. a NaN).
    comedi : ComediSettings
        Required with ``backend="comedi"``.

    Returns
    -------
    RunResult
        The log (t, r, y, u, latency) and the stop.
    """
    settings = settings if settings is not None else RunnerSettings()
    r = _reference_array(reference)
    design_dir = Path(design_dir)
    if backend == "sim":
        stage = stage if stage is not None else VirtualStage()
        if noise is None:
            noise = stage.noise(r.size, int(seed))
        noise = np.ascontiguousarray(noise, dtype=np.float64)
        if noise.shape != r.shape:
            raise ParameterError("noise", f"shape {noise.shape}", f"the reference's {r.shape}")
        ffi, lib = _load(design_dir, comedi=False)
        ts = float(lib.rt_design_sample_time())
        if abs(stage.params.sample_time - ts) > 1e-9 * ts:
            raise ParameterError("stage sample_time", stage.params.sample_time,
                                 f"the design's sample time {ts:g} s (the twin steps once per "
                                 "controller sample)", unit="s")
        sim = _SimStage(stage, noise)
        read = ffi.cast("int (*)(void *, double *)", _sim_read.address)
        write = ffi.cast("int (*)(void *, double)", _sim_write.address)
        ctx = ffi.cast("void *", sim.buf.ctypes.data)
        result = _run(lib, ffi, r, settings, read, write, ctx, backend="sim",
                      design_dir=design_dir, info={"seed": int(seed)})
        return replace(result, info={**result.info, "stage_voltage_final_v": sim.stack_voltage,
                                     "stage_samples": sim.samples_applied})
    if backend == "comedi":
        if comedi is None:
            raise ParameterError("comedi", None, "ComediSettings (device, channels, amplifier "
                                 "gain, sensor scale) with backend 'comedi'")
        if not comedi_available():
            raise ParameterError("backend", "comedi", "sim here: libcomedi's header "
                                 "<comedilib.h> is not installed (Debian: apt-get install "
                                 "libcomedi-dev)")
        ffi, lib = _load(design_dir, comedi=True)
        return _run_comedi(ffi, lib, r, settings, comedi, design_dir)
    raise ParameterError("backend", backend, "one of: sim, comedi")


def _run_comedi(ffi, lib, r, settings: RunnerSettings, c: ComediSettings,
                design_dir: Path) -> RunResult:
    settings = _resolved(ffi, lib, settings)
    cfg = ffi.new("rt_comedi_config_t *")
    dev = ffi.new("char[]", c.device.encode())
    cfg.device = dev
    cfg.ao_subdevice, cfg.ao_channel, cfg.ao_range = c.ao_subdevice, c.ao_channel, c.ao_range
    cfg.ai_subdevice, cfg.ai_channel, cfg.ai_range = c.ai_subdevice, c.ai_channel, c.ai_range
    cfg.ai_aref = _AREF[c.ai_aref]
    cfg.amplifier_gain = c.amplifier_gain
    cfg.sensor_scale_m_per_v = c.sensor_scale_m_per_v
    cfg.sensor_offset_m = c.sensor_offset_m
    err = ffi.new("char[]", 512)
    handle = lib.rt_comedi_open(cfg, err, 512)
    if handle == ffi.NULL:
        raise ParameterError("device", c.device, "a working Comedi device: "
                             + ffi.string(err).decode(errors="replace"))
    try:
        lo, hi, ai_lo, ai_hi = (ffi.new("double *") for _ in range(4))
        lib.rt_comedi_ranges(handle, lo, hi, ai_lo, ai_hi)
        for name, u in (("u_min", settings.u_min), ("u_max", settings.u_max)):
            v = u / c.amplifier_gain
            if not lo[0] <= v <= hi[0]:
                raise ParameterError(name, u, f"a command the output range reaches: "
                                     f"[{lo[0]:g}, {hi[0]:g}] V at the DAC times the amplifier "
                                     f"gain {c.amplifier_gain:g} = [{lo[0] * c.amplifier_gain:g}"
                                     f", {hi[0] * c.amplifier_gain:g}] V", unit="V")
        # the output starts at rest, as the loop assumes
        if lib.rt_comedi_write(handle, settings.rest_v) != 0:
            raise ParameterError("device", c.device, "a device that accepts the rest voltage "
                                 "on its analog output (the write failed)")
        read = ffi.cast("int (*)(void *, double *)", lib.rt_comedi_read)
        write = ffi.cast("int (*)(void *, double)", lib.rt_comedi_write)
        info = {"device": c.device, "amplifier_gain": c.amplifier_gain,
                "sensor_scale_m_per_v": c.sensor_scale_m_per_v,
                "sensor_offset_m": c.sensor_offset_m,
                "ao": f"subdevice {c.ao_subdevice} channel {c.ao_channel} range {c.ao_range}",
                "ai": f"subdevice {c.ai_subdevice} channel {c.ai_channel} range {c.ai_range} "
                      f"aref {c.ai_aref}"}
        return _run(lib, ffi, r, settings, read, write, ffi.cast("void *", handle),
                    backend="comedi", design_dir=design_dir, info=info)
    finally:
        lib.rt_comedi_close(handle)


def run_baseline(design_dir: str | os.PathLike[str], n: int, *,
                 settings: RunnerSettings | None = None) -> RunResult:
    """Run the runner's paced loop alone (no controller, no I/O) for ``n`` periods.

    The latency baseline of the same scheduling (``benchmarks/rt_latency.py``).

    Parameters
    ----------
    design_dir : str or path-like
        An export directory (its runner library is built from it).
    n : int
        Periods.
    settings : RunnerSettings, optional
        Period and scheduling (default ``RunnerSettings()``).

    Returns
    -------
    RunResult
        Only ``t`` and ``latency_us`` (us) are measured; the rest is NaN.
    """
    settings = settings if settings is not None else RunnerSettings()
    n = check_integer("n", n, low=1)
    ffi, lib = _load(Path(design_dir), comedi=False)
    settings = _resolved(ffi, lib, settings)
    lat = np.empty(n)
    res = ffi.new("rt_result_t *")
    lib.rt_baseline(_config(ffi, settings), n, ffi.cast("double *", lat.ctypes.data), res)
    m = int(res.samples)
    nan = np.full(m, np.nan)
    return RunResult(t=np.arange(m) * settings.period_s, r=nan, y=nan, u=nan,
                     latency_us=lat[:m].copy(), compute_us=nan, overruns=int(res.overruns),
                     stop=STOP_REASONS[res.stop], stop_reason="baseline", rest_samples=0,
                     final_output_v=math.nan, preview=0, settings=settings, backend="baseline",
                     warnings=tuple(_scheduling_warnings(res, settings)))


def write_run_log(path: str | os.PathLike[str], result: RunResult) -> Path:
    """Write the run's log as CSV atomically; returns the path.

    Columns ``t,r,y,u,latency_us,compute_us`` (s, m, m, V, us, us; r, y, u with 17
    significant digits, exact on reading back, t with 12, latency and compute to the ns);
    ``#`` comment lines before the header give
    the settings, and after the last row the stop (``# stop = ...``, ``# stop_reason = ...``)
    and the timing summary.

    Parameters
    ----------
    path : str or path-like
        A ``.csv`` file.
    result : RunResult
        The run.

    Returns
    -------
    Path
        The path written.
    """
    p = Path(path)
    if p.suffix.lower() != ".csv":
        raise ParameterError("log", str(p), "a .csv file")
    s = result.settings
    head = ["# piezostage rt run log: t [s] (deadline k T), r [m] (reference), y [m] "
            "(measured), u [V] (command written), latency_us [us after the deadline], "
            "compute_us [us from wake-up to the command written]"]
    for k, v in result.info.items():
        head.append(f"# {k} = {v}")
    for k in s.__dataclass_fields__:
        head.append(f"# {k} = {getattr(s, k)}")
    head.append(f"# preview_steps = {result.preview}")
    head.append("t,r,y,u,latency_us,compute_us")
    tail = [f"# stop = {result.stop}", f"# stop_reason = {result.stop_reason}",
            f"# samples = {result.samples}", f"# overruns = {result.overruns}",
            f"# rest_samples = {result.rest_samples}",
            f"# final_output_v = {result.final_output_v!r}"]
    for name, col in (("latency_us", result.latency_us), ("compute_us", result.compute_us)):
        q = latency_summary(col)
        tail.append(f"# {name} = " + ", ".join(f"{k} {v:.3f}" for k, v in q.items()))
    for w in result.warnings:
        tail.append(f"# warning = {w}")
    import io

    buf = io.StringIO()
    if result.samples:
        np.savetxt(buf, np.column_stack([result.t, result.r, result.y, result.u,
                                         result.latency_us, result.compute_us]),
                   fmt=["%.12g"] + ["%.17g"] * 3 + ["%.3f"] * 2, delimiter=",")
    text = "\n".join(head) + "\n" + buf.getvalue() + "\n".join(tail) + "\n"
    with atomic_path(p) as tmp:
        tmp.write_text(text)
    return p
