"""The C99 controller runtime (``piezoctl``).

The controller `track` designs, as C sources shipped with the package, compiled on first use,
run by the simulations (numba calls ``piezoctl_step``) and written out by ``piezostage
export`` for real-time loops.

See ``docs/runtime.md``.
"""

from ._build import CFLAGS, CONSTANTS, c_sources, compile_c, ffi, lib, library_path
from ._export import ExportResult, export_controller, field_meanings, vectors_reference
from ._params import (
    ARCHITECTURES,
    Controller,
    ControllerParams,
    controller_params,
    params_fields,
    strerror,
)
from ._replay import replay
from ._runner import (
    STOP_REASONS,
    ComediSettings,
    RunnerSettings,
    RunResult,
    comedi_available,
    latency_summary,
    run_baseline,
    run_design,
    write_run_log,
)

__all__ = [
    "ARCHITECTURES",
    "CFLAGS",
    "CONSTANTS",
    "STOP_REASONS",
    "ComediSettings",
    "Controller",
    "ControllerParams",
    "ExportResult",
    "RunResult",
    "RunnerSettings",
    "c_sources",
    "comedi_available",
    "compile_c",
    "controller_params",
    "export_controller",
    "ffi",
    "field_meanings",
    "latency_summary",
    "lib",
    "library_path",
    "params_fields",
    "replay",
    "run_baseline",
    "run_design",
    "strerror",
    "vectors_reference",
    "write_run_log",
]
