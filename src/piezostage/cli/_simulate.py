"""``piezostage simulate SIGNAL``: run the open-loop virtual stage and write t, u, y."""

from __future__ import annotations

import functools
from pathlib import Path

import typer

from .._errors import ParameterError
from ._common import (
    JSON_OPTION,
    RECORD,
    STAGE_CONFIG_OPTION,
    api_flags,
    emit,
    output_option,
    progress_bar,
    renamed,
    seed_option,
)
from ._main import app

__all__ = ["simulate_app"]

simulate_app = typer.Typer(
    help="Run the open-loop virtual stage (thesis set-up, 10 kHz) on a test signal and write "
    "t [s], u [V at the stack], y [m, measured] to CSV or MAT.",
    no_args_is_help=True,
)
app.add_typer(simulate_app, name="simulate")

_OUT = output_option(RECORD, ..., "--out", help="Output file, .csv or .mat (written atomically).")
_CONFIG = STAGE_CONFIG_OPTION
_JSON = JSON_OPTION
# the signal generators' parameters as the user wrote them
_SIGNAL_FLAGS = dict(f0="--f-min-hz", f1="--f-max-hz", duration="--duration-s",
                     amplitude="--amplitude-v", offset="--offset-v", dwell="--dwell-s",
                     frequency="--frequency-hz", step_time="--step-time-s", cycles="--cycles",
                     steps="--steps", periods="--periods")


def _duration(default: float):
    return renamed(default, "--duration-s", "--duration", help="Signal length, s.")


def _amplitude(default: float, what: str):
    return renamed(default, "--amplitude-v", "--amplitude", help=f"{what}, V at the stack.")


def _offset(default: float, what: str = "Mean voltage"):
    return renamed(default, "--offset-v", "--offset", help=f"{what}, V at the stack.")


def _run(sig, *, seed: int, config: Path | None, out: Path, as_json: bool, extra) -> None:
    """Simulate ``sig`` (a Signal, or a LogChirp made block by block during the run)."""
    import numpy as np

    from ..data import RecordWriter
    from ..signals import LogChirp
    from ..stage import VirtualStage, load_stage_parameters

    stage = VirtualStage(load_stage_parameters(config))
    p = stage.params
    if isinstance(sig, LogChirp):
        # the chirp's samples are made chunk by chunk in the stage's helper thread while the
        # kernel runs (3e6 exp and sin for 300 s); its range is the one it sweeps
        name, info, t, n = "chirp", sig.info, sig.times(), sig.samples
        lo, hi = sig.bounds
        u, fill = np.empty(n), functools.partial(sig.fill, t=t)
    else:
        name, info, t, n = sig.name, sig.info, sig.t, len(sig)
        lo, hi = float(sig.values.min()), float(sig.values.max())
        u, fill = sig.values, None
    if lo < p.voltage_min or hi > p.voltage_max:
        bad, which = ((lo, "--offset-v - --amplitude-v") if lo < p.voltage_min
                      else (hi, "--offset-v + --amplitude-v"))
        if name == "step":
            which = "--offset-v" if lo < p.voltage_min else "--offset-v + --amplitude-v"
        raise ParameterError(which, bad, f"[{p.voltage_min:g}, {p.voltage_max:g}] V "
                             "(the stack's voltage range)", unit="V")
    meta = {"signal": name, "seed": seed, **{k: v for k, v in info.items() if k != "lines"}}
    # the record is written while the stage runs (the writer in the stage's helper thread);
    # checked: a signal's time grid is uniform and the stage's outputs finite by construction
    with progress_bar(f"simulating {name}", total=n) as update, \
            RecordWriter(out, t, columns=("u", "y"), meta=meta, checked=True) as writer:
        resp = stage.simulate(u, seed=seed, progress=update, t=t, sink=writer.write, fill=fill)
    result = {
        "signal": name,
        "out": str(out),
        "samples": n,
        "duration": n * p.sample_time,
        "sample_time": p.sample_time,
        "seed": seed,
        "u_min": float(resp.u.min()),
        "u_max": float(resp.u.max()),
        "y_min": float(resp.y.min()),
        "y_max": float(resp.y.max()),
    }
    result.update(extra(resp))

    def lines() -> list[str]:
        out_lines = [
            f"{name}: {result['samples']} samples, {result['duration']:g} s at "
            f"{1 / p.sample_time:g} Hz, seed {seed} -> {out}",
            f"  u: {result['u_min']:.4g} to {result['u_max']:.4g} V;  "
            f"y: {result['y_min'] * 1e6:.4g} to {result['y_max'] * 1e6:.4g} um",
        ]
        if "final_displacement" in result:
            out_lines.append(f"  settled displacement: {result['final_displacement'] * 1e6:.2f} um "
                             f"(mean of the last 10 %)")
        if "loop_width_percent" in result:
            out_lines.append(f"  hysteresis loop width: {result['loop_width_percent']:.2f} % of range "
                             "(largest rising/falling gap, last cycle)")
        return out_lines

    emit(result, as_json=as_json, lines=lines)


def _sample_time(config: Path | None) -> float:
    """Read the stage's sample time (its --config may change it): every signal is made at it."""
    from ..stage import load_stage_parameters

    return load_stage_parameters(config).sample_time


def _no_extra(resp) -> dict:
    return {}


@simulate_app.command("chirp")
def chirp(
    out: Path = _OUT,
    duration: float = _duration(300.0),
    f0: float = renamed(1.0, "--f-min-hz", "--f0", help="Start frequency, Hz."),
    f1: float = renamed(150.0, "--f-max-hz", "--f1", help="End frequency, Hz (below Nyquist, 5 kHz)."),
    amplitude: float = _amplitude(50.0, "Half peak-to-peak"),
    offset: float = _offset(75.0),
    seed: int = seed_option(),
    config: Path | None = _CONFIG,
    as_json: bool = _JSON,
) -> None:
    """Logarithmic chirp --f-min-hz -> --f-max-hz (thesis 3.2: 1 to 150 Hz in 300 s)."""
    from .. import signals

    with api_flags(**_SIGNAL_FLAGS):
        sig = signals.LogChirp(f0=f0, f1=f1, duration=duration, amplitude=amplitude,
                               offset=offset, sample_time=_sample_time(config))
    _run(sig, seed=seed, config=config, out=out, as_json=as_json, extra=_no_extra)


@simulate_app.command("triangle")
def triangle(
    out: Path = _OUT,
    duration: float = _duration(4.0),
    amplitude: float = _amplitude(75.0, "Half peak-to-peak"),
    offset: float = _offset(75.0),
    cycles: int = typer.Option(2, "--cycles", help="Number of triangles in the record."),
    seed: int = seed_option(),
    config: Path | None = _CONFIG,
    as_json: bool = _JSON,
) -> None:
    """Triangle test of Fig. 3.10 (Bouc-Wen identification): prints the loop width."""
    from .. import signals
    from ..hysteresis import loop_width

    with api_flags(**_SIGNAL_FLAGS):
        sig = signals.triangle(amplitude=amplitude, offset=offset, duration=duration, cycles=cycles,
                           sample_time=_sample_time(config))

    def extra(resp) -> dict:
        last = resp.t >= resp.t[-1] - duration / cycles
        width = loop_width(resp.u[last], resp.y[last])
        return {"loop_width_percent": 100.0 * width}

    _run(sig, seed=seed, config=config, out=out, as_json=as_json, extra=extra)


@simulate_app.command("staircase")
def staircase(
    out: Path = _OUT,
    amplitude: float = _amplitude(120.0, "Height of the top level above --offset-v"),
    offset: float = _offset(0.0, "Lowest level"),
    steps: int = typer.Option(4, "--steps", help="Number of equal steps up (then as many down)."),
    dwell: float = renamed(1.0, "--dwell-s", "--dwell", help="Time on each level, s."),
    seed: int = seed_option(),
    config: Path | None = _CONFIG,
    as_json: bool = _JSON,
) -> None:
    """Staircase with sharp corners (Fig. 3.21), duration (2 steps + 1) x dwell."""
    from .. import signals

    with api_flags(**_SIGNAL_FLAGS):
        sig = signals.staircase(amplitude=amplitude, offset=offset, steps=steps, dwell=dwell,
                            sample_time=_sample_time(config))
    _run(sig, seed=seed, config=config, out=out, as_json=as_json, extra=_no_extra)


@simulate_app.command("sine")
def sine(
    out: Path = _OUT,
    duration: float = _duration(5.0),
    frequency: float = renamed(1.0, "--frequency-hz", "--frequency", help="Frequency, Hz."),
    amplitude: float = _amplitude(75.0, "Half peak-to-peak"),
    offset: float = _offset(75.0),
    seed: int = seed_option(),
    config: Path | None = _CONFIG,
    as_json: bool = _JSON,
) -> None:
    """Sine starting at its minimum (thesis 3.7 uses 1 Hz, 0 to 150 um)."""
    from .. import signals

    with api_flags(**_SIGNAL_FLAGS):
        sig = signals.sine(frequency=frequency, amplitude=amplitude, offset=offset, duration=duration,
                       sample_time=_sample_time(config))
    _run(sig, seed=seed, config=config, out=out, as_json=as_json, extra=_no_extra)


@simulate_app.command("step")
def step(
    out: Path = _OUT,
    duration: float = _duration(2.0),
    amplitude: float = _amplitude(120.0, "Step height (thesis 3.2: 120 V)"),
    offset: float = _offset(0.0, "Voltage before the step"),
    step_time: float = renamed(0.1, "--step-time-s", "--step-time", help="When the step is applied, s."),
    seed: int = seed_option(),
    config: Path | None = _CONFIG,
    as_json: bool = _JSON,
) -> None:
    """Voltage step (thesis 3.2, Fig. 3.7): prints the settled displacement."""
    import numpy as np

    from .. import signals

    with api_flags(**_SIGNAL_FLAGS):
        sig = signals.step(amplitude=amplitude, offset=offset, step_time=step_time, duration=duration,
                       sample_time=_sample_time(config))

    def extra(resp) -> dict:
        tail = resp.y[-max(1, resp.y.size // 10):]
        return {"final_displacement": float(np.mean(tail))}

    _run(sig, seed=seed, config=config, out=out, as_json=as_json, extra=extra)


@simulate_app.command("multisine")
def multisine(
    out: Path = _OUT,
    duration: float = _duration(10.0),
    f0: float = renamed(1.0, "--f-min-hz", "--f0", help="Lowest excited frequency, Hz."),
    f1: float = renamed(150.0, "--f-max-hz", "--f1", help="Highest excited frequency, Hz."),
    amplitude: float = _amplitude(50.0, "Peak deviation from --offset-v"),
    offset: float = _offset(75.0),
    periods: int = typer.Option(1, "--periods", help="Identical periods in the record."),
    seed: int = seed_option(),
    config: Path | None = _CONFIG,
    as_json: bool = _JSON,
) -> None:
    """Random-phase multisine (phases and noise from --seed)."""
    from .. import signals

    with api_flags(**_SIGNAL_FLAGS):
        sig = signals.multisine(f0=f0, f1=f1, duration=duration, amplitude=amplitude, offset=offset,
                            periods=periods, seed=seed,
                            sample_time=_sample_time(config))
    _run(sig, seed=seed, config=config, out=out, as_json=as_json, extra=_no_extra)
