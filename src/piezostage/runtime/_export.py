"""``piezostage export``: a tracking design as a deployable C controller directory.

:func:`export_controller` writes ``piezoctl.h`` and ``piezoctl.c`` (the runtime, verbatim),
``piezoctl_params.c`` (the design as ``const piezoctl_params_t piezoctl_design``, every value
printed with ``%.17g`` so that it reads back to the same double), ``controller.json`` (every
coefficient in SI with its meaning, read from the header's comments, and the design's source),
``vectors.csv`` (a closed-loop run of this controller on the virtual stage: a fresh controller
fed ``r_ahead`` and ``y`` returns ``u``) and ``README.txt``.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from .. import __version__
from .._atomic import atomic_write_text
from .._frozen import frozen
from .._json import jsonable
from ..signals import Signal
from ._build import c_sources, ffi
from ._params import ControllerParams, controller_params, params_fields

__all__ = ["ExportResult", "export_controller", "field_meanings", "vectors_reference"]


@frozen
class ExportResult:
    """What :func:`export_controller` wrote.

    Attributes
    ----------
    directory : Path
    files : tuple of Path
    samples : int
        Rows of ``vectors.csv``.
    preview_steps : int
    saturated_samples : int
        Samples of ``vectors.csv`` where the command is at a limit (u_min or u_max).
    params : ControllerParams
    """

    directory: Path
    files: tuple[Path, ...]
    samples: int
    preview_steps: int
    saturated_samples: int
    params: ControllerParams


def vectors_reference(*, sample_time: float = 1e-4, stroke: float = 153e-6) -> Signal:
    """Build the reference of ``vectors.csv``.

    2.5 s (25,000 samples at 10 kHz) through sharp corners (steps of 30, 60 and -30 um),
    beyond the stroke (``1.05 stroke`` for 0.4 s: the command saturates at u_max), a drop
    below it (``-0.05 stroke`` for 0.3 s: saturation at u_min) and a 5 Hz sine of 20 to
    120 um.

    Parameters
    ----------
    sample_time : float, optional
        s.
    stroke : float, optional
        Stage stroke, m.

    Returns
    -------
    Signal
        Position reference, m.

    Examples
    --------
    >>> from piezostage.runtime import vectors_reference
    >>> r = vectors_reference()
    >>> r.values.size, round(float(r.values.max()) * 1e6, 2), round(float(r.values.min()) * 1e6, 2)
    (25000, 160.65, -7.65)
    """
    t = np.arange(int(round(2.5 / sample_time))) * sample_time
    levels = [(0.2, 0.0), (0.5, 30e-6), (0.8, 90e-6), (1.1, 60e-6), (1.5, 1.05 * stroke),
              (1.8, -0.05 * stroke)]
    r = 70e-6 - 50e-6 * np.cos(2 * np.pi * 5.0 * (t - 1.8))
    for end, level in reversed(levels):
        r[t < end - 1e-12] = level
    return Signal(t, r, "export vectors", unit="m",
                  info={"segments": "0, 30, 90, 60 um, 1.05 x stroke, -0.05 x stroke, 5 Hz sine "
                              "20-120 um"})


def field_meanings() -> dict[str, tuple[str, str]]:
    """Read the meaning of every ``piezoctl_params_t`` field from ``piezoctl.h``'s comments.

    Returns
    -------
    dict
        ``{field: (meaning and unit, section)}``: the field's own comment, and the section
        comment above it.
    """
    text = c_sources()[0].read_text()
    body = text[text.index("typedef struct piezoctl_params {"):text.index("} piezoctl_params_t;")]
    out: dict[str, list[str]] = {}
    group = ""
    pending_group: list[str] = []
    last = None
    for line in body.splitlines()[1:]:
        s = line.strip()
        m = re.match(r"(?:const )?(?:double|int|long long)\s*\*?\s*(\w+)(\[[^;]*\])?;\s*"
                     r"(?:/\*\s*(.*?)\s*(\*/)?)?$", s)
        if m:
            name, comment = m.group(1), (m.group(3) or "")
            out[name] = [comment, group]
            last = name if m.group(4) is None and m.group(3) else None
            continue
        if last is not None:  # a field's comment continued on the next line
            out[last][0] += " " + s.rstrip("*/").strip()
            if s.endswith("*/"):
                last = None
            continue
        if s.startswith("/*"):
            pending_group = [s[2:].rstrip("*/").strip()]
            if s.endswith("*/"):
                group, pending_group = pending_group[0], []
        elif pending_group:
            pending_group.append(s.rstrip("*/").strip())
            if s.endswith("*/"):
                group, pending_group = " ".join(pending_group), []
    return {k: (v[0], v[1]) for k, v in out.items()}


def _c_value(v, is_int: bool) -> str:
    if is_int:
        return str(int(v))
    return f"{float(v):.17g}"


def params_c_source(params: ControllerParams, *, comment: str = "") -> str:
    """Write ``piezoctl_params.c``: the struct as designated initializers (``%.17g``)."""
    s = params.struct
    fields = params_fields(params)
    lines = ["/* piezoctl_params.c: a tracking design for the piezoctl runtime, written by",
             f"   piezostage {__version__} (`piezostage export`). {comment}".rstrip(),
             "   Every value in SI units; see controller.json for their meanings. */",
             '#include "piezoctl.h"', ""]
    if params.learned is not None:
        vals = params.learned
        lines.append(f"static const double piezoctl_learned[{vals.size}] = {{")
        for i in range(0, vals.size, 4):
            lines.append("    " + ", ".join(f"{x:.17g}" for x in vals[i:i + 4]) + ",")
        lines += ["};", ""]
    lines.append("const piezoctl_params_t piezoctl_design = {")
    for name, fld in ffi.typeof("piezoctl_params_t").fields:
        t = fld.type
        if name == "learned":
            lines.append("    .learned = piezoctl_learned," if params.learned is not None
                         else "    .learned = 0,")
            continue
        if t.kind == "array":
            v = fields[name]
            if not v:
                continue
            if t.item.kind == "array":
                rows = ["{" + ", ".join(_c_value(x, False) for x in row) + "}" for row in v]
                lines.append(f"    .{name} = {{" + ", ".join(rows) + "},")
            else:
                lines.append(f"    .{name} = {{")
                for i in range(0, len(v), 4):
                    lines.append("        " + ", ".join(_c_value(x, False) for x in v[i:i + 4])
                                 + ",")
                lines.append("    },")
        else:
            is_int = t.kind == "primitive" and t.cname in ("int", "long long")
            lines.append(f"    .{name} = {_c_value(getattr(s, name), is_int)},")
    lines += ["};", ""]
    return "\n".join(lines)


_README = """piezoctl controller exported by piezostage {version}
{underline}

Design: {source}
Sample time {ts:g} s, preview {preview} samples, command limits {u_min:g} .. {u_max:g} V.

Files
  piezoctl.h, piezoctl.c   the C99 controller runtime (no heap, no globals, libm only)
  piezoctl_params.c        this design: const piezoctl_params_t piezoctl_design
  controller.json          every coefficient in SI units with its meaning and source
  vectors.csv              r_ahead [m], y [m], u [V]: a closed-loop run on the virtual stage
                           ({samples} samples); a fresh controller fed r_ahead and y returns u

Build (with your own main.c):
  cc -std=c99 -Wall -Wextra -Wpedantic -O2 -o myloop main.c piezoctl.c piezoctl_params.c -lm

Use, once per sample period Ts (e.g. 10 kHz):
  #include "piezoctl.h"
  piezoctl_t c;                                   /* about {state_kb:.0f} kB, static or on the stack */
  int rc = piezoctl_init(&c, &piezoctl_design);   /* 0, or see piezoctl_strerror(rc) */
  int P = piezoctl_preview(&piezoctl_design);     /* the controller needs r[k + P] at step k */
  ...
  u = piezoctl_step(&c, r[k + P], y_measured_m);  /* command in V; send it to the amplifier */
                                  /* (after the end of the reference, keep giving its last sample) */

Check: replaying vectors.csv through piezoctl_step from a fresh init must give
max |u - u_expected| <= 1e-9 V. Docs: docs/runtime.md of piezostage.
"""


def export_controller(design, controller: str, out_dir: str | Path, *, stage=None,
                      seed: int = 0, learned: np.ndarray | None = None) -> ExportResult:
    """Write a design as a C controller directory (see the module docstring).

    Parameters
    ----------
    design : TrackingDesign
        From :func:`~piezostage.control.design_tracking`.
    controller : {"pi", "pi+ff", "pi+zpetc", "pi+ff+zpetc"}
        The architecture (as :func:`controller_params`).
    out_dir : path
        Created if missing; the files in it are replaced atomically one by one.
    stage : VirtualStage, optional
        The virtual stage of the vectors run (default ``VirtualStage()``).
    seed : int
        Noise seed of the vectors run.
    learned : array_like, optional
        Learned feedforward table, m (written as a static array).

    Returns
    -------
    ExportResult
        The files written and the vectors run's figures.
    """
    from ..control import run_closed_loop
    from ..stage import VirtualStage

    stage = stage if stage is not None else VirtualStage()
    params = controller_params(design, controller, learned=learned)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    h, c = c_sources()
    files = []
    for src in (h, c):
        atomic_write_text(out / src.name, src.read_text())
        files.append(out / src.name)
    source = f"{controller}; plant: {design.plant_source}; hysteresis: {design.hysteresis_source}"
    atomic_write_text(out / "piezoctl_params.c", params_c_source(params, comment=source))
    files.append(out / "piezoctl_params.c")

    ref = vectors_reference(sample_time=stage.params.sample_time,
                            stroke=stage.params.stroke_at_max_voltage)
    run = run_closed_loop(stage, ref.values, params, seed=seed)
    n = ref.values.size
    p_steps = params.preview
    r_ahead = ref.values[np.minimum(np.arange(n) + p_steps, n - 1)]
    s = params.struct
    sat = int(np.sum((run.u_command <= s.u_min) | (run.u_command >= s.u_max)))
    rows = "\n".join(f"{a:.17g},{b:.17g},{u:.17g}"
                     for a, b, u in zip(r_ahead, run.y_meas, run.u_command, strict=True))
    atomic_write_text(out / "vectors.csv", "r_ahead,y,u\n" + rows + "\n")
    files.append(out / "vectors.csv")

    meanings = field_meanings()
    values = params_fields(params)
    info = {
        "format": "piezostage controller export", "piezostage_version": __version__,
        "controller": controller, "sample_time": s.sample_time, "u_min": s.u_min,
        "u_max": s.u_max, "preview_steps": p_steps,
        "units": "SI (m, V, s); integer fields are counts or codes (see piezoctl.h)",
        "design_source": {"plant": design.plant_source,
                          "hysteresis": design.hysteresis_source if "ff" in controller
                          else None, **design.info()},
        "parameters": {name: {"value": values[name], "meaning": meanings[name][0],
                              "section": meanings[name][1]} for name in values},
        "codes": {"anti_windup": {"0": "none", "1": "back-calculation", "2": "clamping"},
                  "feedforward": {"0": "none", "1": "parallel", "2": "series"},
                  "inverse_kind": {"0": "bouc-wen", "1": "prandtl-ishlinskii"}},
        "vectors": {"file": "vectors.csv", "samples": n, "seed": seed,
                    "saturated_samples": sat, "reference": ref.info["segments"],
                    "columns": {"r_ahead": "reference sample k + preview_steps, m",
                                "y": "measured position at sample k, m",
                                "u": "piezoctl_step's command, V"}},
    }
    atomic_write_text(out / "controller.json", json.dumps(jsonable(info), indent=1) + "\n")
    files.append(out / "controller.json")
    atomic_write_text(out / "README.txt", _README.format(
        version=__version__, underline="=" * len(f"piezoctl controller exported by piezostage "
                                                  f"{__version__}"), source=source, ts=s.sample_time,
        preview=p_steps, u_min=s.u_min, u_max=s.u_max, samples=n,
        state_kb=ffi.sizeof("piezoctl_t") / 1024))
    files.append(out / "README.txt")
    return ExportResult(directory=out, files=tuple(files), samples=n, preview_steps=p_steps,
                        saturated_samples=sat, params=params)
