"""``piezostage rt run``: run an exported controller design in the paced C loop (10 kHz).

It runs on the virtual stage (``sim``) or on a Comedi DAQ board (``comedi``). SI units except
the timing columns (us).
"""

from __future__ import annotations

from pathlib import Path

import typer

from .._errors import ParameterError
from ._common import (
    JSON_OPTION,
    STAGE_CONFIG_OPTION,
    TABLE,
    emit,
    output_option,
    renamed,
    seed_option,
)
from ._design_inputs import _reference
from ._groups import option_group
from ._main import app

__all__ = ["rt_app"]

rt_app = typer.Typer(
    help="Real-time loop runner: an exported design (`piezostage export`) at a fixed period, "
    "on the virtual stage or on hardware through Comedi.",
    no_args_is_help=True,
)
app.add_typer(rt_app, name="rt")

# RunnerSettings / ComediSettings field -> the flag that sets it
_FLAGS = {
    "period_s": "--period-s", "u_min": "--u-min-v", "u_max": "--u-max-v",
    "slew_v_per_s": "--slew-v-per-s", "rest_v": "--rest-v", "y_min": "--y-min-m",
    "y_max": "--y-max-m", "max_overruns": "--max-overruns", "priority": "--priority",
    "device": "--device", "ao_subdevice": "--ao-subdevice", "ai_subdevice": "--ai-subdevice",
    "ao_channel": "--ao-channel", "ai_channel": "--ai-channel", "ao_range": "--ao-range",
    "ai_range": "--ai-range", "ai_aref": "--ai-aref", "amplifier_gain": "--amplifier-gain",
    "sensor_scale_m_per_v": "--sensor-scale-m-per-v", "sensor_offset_m": "--sensor-offset-m",
    "backend": "--backend",
}
_EXIT = {"completed": 0, "interrupted": 130}  # every other stop: 1


def _flagged(exc: ParameterError) -> ParameterError:
    if exc.name in _FLAGS:
        return ParameterError(_FLAGS[exc.name], exc.value, exc.valid, unit=exc.unit)
    return exc


_RUNNER_OPTIONS = {
    "period_s": typer.Option(1e-4, "--period-s", help="Loop period, s (the design's "
                             "sample time: 1e-4 s = 10 kHz)."),
    "u_min": typer.Option(None, "--u-min-v", help="Lowest command written, V at "
                          "the stack (default: the design's limit)."),
    "u_max": typer.Option(None, "--u-max-v", help="Highest command written, V "
                          "(default: the design's limit)."),
    "slew": typer.Option(1e5, "--slew-v-per-s", help="Largest command change, V/s (the "
                         "virtual stage's assumed amplifier slew rate; set your "
                         "amplifier's)."),
    "rest_v": typer.Option(None, "--rest-v", help="Safe output, V: the output "
                           "starts there and is ramped there (at the slew limit) "
                           "on any stop (default: the lowest command)."),
    "y_min": typer.Option(-20e-6, "--y-min-m", help="Lowest acceptable measurement, m; "
                          "below it the runner stops."),
    "y_max": typer.Option(200e-6, "--y-max-m", help="Highest acceptable measurement, m "
                          "(default: the thesis stage's 153 um stroke with margin)."),
    "max_overruns": typer.Option(100, "--max-overruns", help="Stop after more than this "
                                 "many overruns (commands written after the next "
                                 "deadline)."),
    "priority": typer.Option(80, "--priority", help="SCHED_FIFO priority of the loop, 1-99 "
                             "(0: normal scheduling)."),
    "lock_memory": typer.Option(True, "--lock-memory/--no-lock-memory", help="mlockall "
                                "during the run."),
}
#: the runner's period and safety limits (the fields of RunnerSettings), as the dict ``runner``
with_runner_options = option_group("runner", _RUNNER_OPTIONS, {
    "period_s": float, "u_min": float | None, "u_max": float | None, "slew": float,
    "rest_v": float | None, "y_min": float, "y_max": float, "max_overruns": int,
    "priority": int, "lock_memory": bool})

_COMEDI_OPTIONS = {
    "device": typer.Option("/dev/comedi0", "--device", help="comedi: device file."),
    "ao_subdevice": typer.Option(-1, "--ao-subdevice", help="comedi: analog-output "
                                 "subdevice (-1: the first)."),
    "ai_subdevice": typer.Option(-1, "--ai-subdevice", help="comedi: analog-input "
                                 "subdevice (-1: the first)."),
    "ao_channel": typer.Option(0, "--ao-channel", help="comedi: output channel (to the "
                               "amplifier)."),
    "ai_channel": typer.Option(0, "--ai-channel", help="comedi: input channel (from the "
                               "sensor)."),
    "range_index": typer.Option(0, "--range", help="comedi: range index of both channels "
                                "(0: +/-10 V on the NI PCI-6259)."),
    "ao_range": typer.Option(None, "--ao-range", help="comedi: output range index "
                             "(default --range)."),
    "ai_range": typer.Option(None, "--ai-range", help="comedi: input range index "
                             "(default --range)."),
    "ai_aref": typer.Option("ground", "--ai-aref", help="comedi: input reference: ground, "
                            "common, diff or other."),
    "amplifier_gain": typer.Option(None, "--amplifier-gain", help="comedi "
                                   "(required): V at the stack per V of DAC "
                                   "output (the thesis's E-413.D2: 50)."),
    "sensor_scale": typer.Option(None, "--sensor-scale-m-per-v", help="comedi "
                                 "(required): metres of displacement per volt at "
                                 "the ADC (the thesis's EX-V64: 3e-4)."),
    "sensor_offset": typer.Option(0.0, "--sensor-offset-m", help="comedi: added to the "
                                  "scaled reading, m."),
}
#: the Comedi board's channels and the rig's scales (the fields of ComediSettings), as the
#: dict ``comedi_options``
with_comedi_options = option_group("comedi_options", _COMEDI_OPTIONS, {
    "device": str, "ao_subdevice": int, "ai_subdevice": int, "ao_channel": int,
    "ai_channel": int, "range_index": int, "ao_range": int | None, "ai_range": int | None,
    "ai_aref": str, "amplifier_gain": float | None, "sensor_scale": float | None,
    "sensor_offset": float})


@rt_app.command("run")
@with_runner_options
@with_comedi_options
def run_command(
    backend: str = typer.Option("sim", "--backend", help="sim (the virtual stage, no hardware) "
                                "or comedi (a DAQ board through libcomedi)."),
    design: Path = typer.Option(..., "--design", help="Directory written by `piezostage "
                                "export` (piezoctl.h, piezoctl.c, piezoctl_params.c)."),
    reference: str = typer.Option("staircase", "--reference", help="staircase (0-120 um, 30 um "
                                  "steps), sine (1 Hz, 0-150 um), or a file with columns t [s], "
                                  "r [m] (.csv) or a record with r, sampled at the design's sample time."),
    duration: float | None = renamed(None, "--duration-s", "--duration", help="Length, s "
                                     "(staircase: 9 s, scales the dwell; sine: 5 s; a file: "
                                     "its first S s)."),
    log: Path = output_option(TABLE, ..., "--log", help="Write the log t [s], r [m], y [m], u [V], "
                             "latency_us, compute_us to this .csv (atomically), with the stop "
                             "reason."),
    seed: int = seed_option(),
    config: Path | None = STAGE_CONFIG_OPTION,
    as_json: bool = JSON_OPTION,
    runner: dict | None = None,
    comedi_options: dict | None = None,
) -> None:
    """Run an exported design at a fixed period, with voltage, slew and measurement limits."""
    from ..runtime import ComediSettings, RunnerSettings, run_design, write_run_log
    from ..stage import VirtualStage, load_stage_parameters

    if backend not in ("sim", "comedi"):
        raise ParameterError("--backend", backend, "one of: sim, comedi")
    if log.suffix.lower() != ".csv":
        raise ParameterError("--log", str(log), "a .csv file")
    comedi = None
    try:
        r = runner
        settings = RunnerSettings(period_s=r["period_s"], u_min=r["u_min"], u_max=r["u_max"],
                                  slew_v_per_s=r["slew"], rest_v=r["rest_v"], y_min=r["y_min"],
                                  y_max=r["y_max"], max_overruns=r["max_overruns"],
                                  priority=r["priority"], lock_memory=r["lock_memory"])
        if backend == "comedi":
            o = comedi_options
            amplifier_gain, sensor_scale = o["amplifier_gain"], o["sensor_scale"]
            for flag, value in (("--amplifier-gain", amplifier_gain),
                                ("--sensor-scale-m-per-v", sensor_scale)):
                if value is None:
                    raise ParameterError(flag, None, "a value: required with --backend comedi "
                                         "(the runner's voltage and position limits depend on "
                                         "it; no default is safe)")
            comedi = ComediSettings(
                amplifier_gain=amplifier_gain, sensor_scale_m_per_v=sensor_scale,
                sensor_offset_m=o["sensor_offset"], device=o["device"],
                ao_subdevice=o["ao_subdevice"], ao_channel=o["ao_channel"],
                ai_subdevice=o["ai_subdevice"], ai_channel=o["ai_channel"],
                ao_range=o["range_index"] if o["ao_range"] is None else o["ao_range"],
                ai_range=o["range_index"] if o["ai_range"] is None else o["ai_range"],
                ai_aref=o["ai_aref"])
        # the reference is sampled at the stage's (the design's) sample time; the period
        # paces the loop
        stage = VirtualStage(load_stage_parameters(config))
        sig = _reference(reference, duration, stage)
        res = run_design(design, sig, backend=backend, settings=settings, stage=stage,
                         seed=seed, comedi=comedi)
    except ParameterError as exc:
        raise _flagged(exc) from None
    write_run_log(log, res)
    result = {**res.summary(), "reference": sig.name, "design": str(design), "log": str(log)}
    if backend == "sim":
        result["seed"] = seed
    for w in res.warnings:
        typer.echo(f"warning: {w}", err=True)
    if res.stop != "completed":
        typer.echo(f"warning: stopped: {res.stop_reason}", err=True)

    def lines() -> list[str]:
        lat, comp = result["latency_us"], result["compute_us"]
        s = res.settings
        return [
            f"rt run ({backend}) of {design} on {sig.name}: {res.samples} samples at "
            f"{s.period_s:g} s, preview {res.preview} samples",
            f"  stop: {res.stop_reason}",
            f"  overruns {res.overruns}   wake-up latency us: median {lat['median']:.2f}, "
            f"p99 {lat['p99']:.2f}, p99.9 {lat['p999']:.2f}, max {lat['max']:.2f}",
            f"  compute us (read, controller, write): median {comp['median']:.2f}, p99 "
            f"{comp['p99']:.2f}, max {comp['max']:.2f}",
            f"  output to rest {s.rest_v:g} V in {res.rest_samples} samples after the last "
            f"row (final {res.final_output_v:g} V); limits [{s.u_min:g}, {s.u_max:g}] V, "
            f"{s.slew_v_per_s:g} V/s",
            f"  log: {log}",
        ]

    emit(result, as_json=as_json, lines=lines)
    code = _EXIT.get(res.stop, 1)
    if code:
        raise typer.Exit(code)
