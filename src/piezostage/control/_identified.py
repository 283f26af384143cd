"""Design models identified on the virtual stage, as a user would identify them on hardware.

The controllers of :func:`~piezostage.control.design_tracking` are, by default, designed from
models identified on the stage, never from the twin's own parameters (the twin is a test bench:
no user has its true parameters). The two experiments are the thesis's:

- :func:`identify_plant_on_stage`: a log chirp 1 to 150 Hz (thesis 3.2, 300 s), its full-point
  FFT FRF and weighted transfer-function fits of order 2, 3 and 4; the 3rd-order fit (Eq. 3.1's
  structure) is the design plant.
- :func:`identify_hysteresis_on_stage`: the 0-150-0 V triangle test of Fig. 3.10 (2 cycles in
  4 s) and the Bouc-Wen GA of thesis 3.4 (Table 3.1's structure, population 200 x 20
  generations).

``piezostage reproduce`` runs the same two functions (one implementation). The models are
cached on disk (:func:`design_models`), keyed by the seed, a hash of the stage parameters, the
experiment's settings and the package version, so repeated commands stay fast: the cache
directory is ``$PIEZOSTAGE_CACHE_DIR``, else ``$XDG_CACHE_HOME/piezostage``, else
``~/.cache/piezostage``; ``PIEZOSTAGE_CACHE_DIR=off`` (or ``cache=False``) disables it. Each
entry is a model file (:func:`~piezostage.identification.save_model`), written atomically.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from .._errors import DataFileError, ParameterError
from .._frozen import frozen
from ..stage import VirtualStage

__all__ = [
    "CACHE_ENV",
    "DesignModels",
    "HysteresisIdentification",
    "PlantIdentification",
    "cache_directory",
    "check_design_play",
    "design_models",
    "identified_hysteresis",
    "identify_hysteresis_on_stage",
    "identify_plant_on_stage",
]

CACHE_ENV = "PIEZOSTAGE_CACHE_DIR"
_OFF = ("", "0", "off", "none", "false", "no")
_PLANT_ORDER = 3  # Eq. (3.1)'s structure: three poles, two zeros
# bump when an experiment changes in a way its settings below do not capture
_EXPERIMENT_REVISION = 2


def _plant_settings(quick: bool) -> dict[str, Any]:
    return {"experiment": "log chirp -> FFT FRF -> transfer-function fits",
            "duration": 30.0 if quick else 300.0, "f_min": 1.0, "f_max": 150.0,
            "orders": [2, 3, 4], "design_order": _PLANT_ORDER, "seed_offset": 0,
            "fit_phase_offset": True}


def _hysteresis_settings(quick: bool, play: float | str = 0.0) -> dict[str, Any]:
    pop, gens = (60, 10) if quick else (200, 20)
    s = {"experiment": "triangle 0-150-0 V -> Bouc-Wen GA", "duration": 4.0, "cycles": 2,
         "population": pop, "generations": gens, "seed_offset": 20}
    if play != 0.0:  # the plain operator's settings (and cache keys) as before the option
        s["play"] = play if isinstance(play, str) else float(play)
    return s


def check_design_play(play: float | str, *, name: str = "play") -> float | str:
    """Check the play option of the design's Bouc-Wen identification.

    Parameters
    ----------
    play : float or "fit"
        Half-width of the play ahead of the model's state, V (0: the plain operator), or
        ``"fit"`` (a GA variable, :func:`~piezostage.identification.identify_bouc_wen`).
    name : str
        The option's name in an error (``design_play`` for :class:`TrackingOptions`).

    Returns
    -------
    float or str
        The value (a float, or ``"fit"``).
    """
    from ..identification import PLAY_BOUNDS

    if isinstance(play, str):
        if play != "fit":
            raise ParameterError(name, play, "'fit' or a half-width in V, "
                                 f"{PLAY_BOUNDS[0]:g} to {PLAY_BOUNDS[1]:g}")
        return play
    from .._validate import check_range

    return float(check_range(name, play, PLAY_BOUNDS[0], PLAY_BOUNDS[1], unit="V"))


@frozen
class PlantIdentification:
    """The chirp experiment and its fits.

    Attributes
    ----------
    record : Record
        The chirp (u [V], y [m]).
    frf : FrequencyResponse
        Its FFT frequency response (Hz, m/V).
    fits : tuple of TransferFunctionFit
        Orders 2, 3, 4.
    fit : TransferFunctionFit
        The design fit (3rd order).
    source : str
        Description for ``plant_source``.
    """

    record: Any
    frf: Any
    fits: tuple
    fit: Any
    source: str


@frozen
class HysteresisIdentification:
    """The triangle experiment and its Bouc-Wen identification.

    Attributes
    ----------
    record : Record
        The triangle test (u [V], y [m]).
    identification : BoucWenIdentification
        The GA's result (the model, its VAF in percent).
    source : str
        Description for ``hysteresis_source``.
    """

    record: Any
    identification: Any
    source: str


def _record(stage: VirtualStage, values, seed: int, name: str):
    from ..data import Record

    r = stage.simulate(values, seed=seed)
    return Record(t=r.t, u=r.u, y=r.y, meta={"signal": name, "seed": seed})


def _plant_source(s: dict, seed: int, fit_percent: float, phase_lag: float) -> str:
    return (f"identified on the virtual stage: log chirp {s['f_min']:g}-{s['f_max']:g} Hz over "
            f"{s['duration']:g} s (noise seed {seed}), FFT FRF, {s['design_order']}rd-order "
            f"fit ({fit_percent:.1f} %) with a constant phase lag of "
            f"{np.degrees(phase_lag):.1f} deg fitted beside it (the hysteresis' describing "
            "function, which the feedforward linearises; stored, not in the design plant)")


def _hysteresis_source(s: dict, seed: int, vaf_percent: float, play: float = 0.0) -> str:
    with_play = ("" if "play" not in s else
                 f", play {'fitted' if s['play'] == 'fit' else 'fixed'}: {play:.3g} V")
    return (f"identified on the virtual stage: triangle 0-150-0 V, {s['cycles']} cycles in "
            f"{s['duration']:g} s (noise seed {seed + s['seed_offset']}), Bouc-Wen GA "
            f"{s['population']} x {s['generations']} seed {seed}{with_play} "
            f"(VAF {vaf_percent:.2f} %)")


def identify_plant_on_stage(stage: VirtualStage, *, seed: int = 0,
                            quick: bool = False) -> PlantIdentification:
    """Run the chirp experiment of thesis 3.2 on ``stage`` and fit orders 2, 3 and 4.

    Parameters
    ----------
    stage : VirtualStage
        The stage to run the experiment on.
    seed : int
        Noise seed of the chirp record.
    quick : bool
        A 30 s chirp instead of 300 s.

    Returns
    -------
    PlantIdentification
        The record, its FRF and the fits (the 3rd-order one in ``fit``).
    """
    from .. import signals
    from ..identification import estimate_frf, fit_orders

    s = _plant_settings(quick)
    rec = _record(stage, signals.log_chirp(f0=s["f_min"], f1=s["f_max"],
                                           duration=s["duration"]).values, seed, "log_chirp")
    frf = estimate_frf(rec, method="fft", f_min=s["f_min"], f_max=s["f_max"])
    # the twin's chirp FRF is the linear dynamics times the hysteresis' describing function
    # (a frequency-independent lag of about 9 deg): without a constant-phase term the fit
    # bends the poles to imitate it (Eq. 3.1's real pole comes out 23 % low)
    fits = tuple(fit_orders(frf, tuple(s["orders"]), fit_phase_offset=s["fit_phase_offset"]))
    fit = next(f for f in fits if f.order == s["design_order"])
    return PlantIdentification(record=rec, frf=frf, fits=fits, fit=fit,
                               source=_plant_source(s, seed, fit.fit_percent,
                                                    -fit.phase_offset))


def identify_hysteresis_on_stage(stage: VirtualStage, *, seed: int = 0, quick: bool = False,
                                 play: float | str = 0.0) -> HysteresisIdentification:
    """Run the triangle test of Fig. 3.10 on ``stage`` and identify Eq. (3.2)-(3.3) by GA.

    Parameters
    ----------
    stage : VirtualStage
        The stage to run the experiment on.
    seed : int
        Seed of the GA; the record's noise seed is ``seed + 20``.
    quick : bool
        A 60 x 10 GA instead of 200 x 20.
    play : float or "fit"
        The play ahead of the model's state, V, or ``"fit"``
        (:func:`~piezostage.identification.identify_bouc_wen`); default 0, the thesis's plain
        operator.

    Returns
    -------
    HysteresisIdentification
        The record and the Bouc-Wen identification.
    """
    from .. import signals
    from ..identification import identify_bouc_wen

    s = _hysteresis_settings(quick, play)
    p = stage.params
    half = 0.5 * (p.voltage_max - p.voltage_min)
    sig = signals.triangle(amplitude=half, offset=p.voltage_min + half, duration=s["duration"],
                           cycles=s["cycles"], sample_time=p.sample_time)
    rec = _record(stage, sig.values, seed + s["seed_offset"], "triangle")
    ident = identify_bouc_wen(rec, population=s["population"], generations=s["generations"],
                              seed=seed, play=play)
    return HysteresisIdentification(record=rec, identification=ident,
                                    source=_hysteresis_source(s, seed, ident.vaf_percent,
                                                              ident.model.play))


@frozen
class DesignModels:
    """Identified design models and where they came from.

    Attributes
    ----------
    plant : PlantModel or None
        u [V] -> y [m], with its fit, delay and phase lag
        (:class:`~piezostage.identification.PlantModel`).
    plant_source : str
        How the plant was obtained (experiment, seed, fit).
    hysteresis : BoucWenModel or None
        The Bouc-Wen model, u [V] -> y [m].
    hysteresis_source : str
        How the hysteresis model was obtained (experiment, GA, seed, VAF).
    cache_files : tuple of str
        The cache entries read or written (empty when the cache is off).
    """

    plant: Any
    plant_source: str
    hysteresis: Any
    hysteresis_source: str
    cache_files: tuple[str, ...] = ()


def cache_directory(cache: bool | str | os.PathLike[str] | None = None) -> Path | None:
    """Resolve the cache directory of the identified design models.

    Parameters
    ----------
    cache : bool or str or os.PathLike, optional
        A path: that directory; False: no cache; None or True: ``$PIEZOSTAGE_CACHE_DIR``
        (which may say off: ``0``, ``off``, ...), else ``$XDG_CACHE_HOME/piezostage`` or
        ``~/.cache/piezostage``.

    Returns
    -------
    pathlib.Path or None
        The directory (not created here), or None when the cache is off.
    """
    if cache is False:
        return None
    if cache not in (None, True):
        return Path(cache)
    env = os.environ.get(CACHE_ENV)
    if env is not None:
        return None if env.strip().lower() in _OFF else Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "piezostage"


def _key(kind: str, stage: VirtualStage, seed: int, settings: dict) -> str:
    from .._digest import source_digest

    # the code's own digest: a model identified by other code (its GA, its twin) may differ
    # in its last digits, and the same seed must give the same numbers
    doc = {"kind": kind, "seed": int(seed), "version": __version__,
           "revision": _EXPERIMENT_REVISION, "source": source_digest(), "settings": settings,
           "stage": dataclasses.asdict(stage.params)}
    digest = hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:20]
    return f"{kind}-seed{int(seed)}-{digest}"


def _cached(path: Path | None, kind: type):
    """Load the model in ``path`` if it is a readable model file of ``kind``, else None.

    A corrupt or foreign entry is recomputed and overwritten.
    """
    from ..identification import load_model

    if path is None or not path.is_file():
        return None
    try:
        m = load_model(path)
    except DataFileError:
        return None
    return m if isinstance(m, kind) else None


def design_models(stage: VirtualStage | None = None, *, seed: int = 0, plant: bool = True,
                  hysteresis: bool = True, quick: bool = False,
                  cache: bool | str | os.PathLike[str] | None = None,
                  play: float | str = 0.0) -> DesignModels:
    """Identify the design models of ``stage``, or read them from the cache.

    The 3rd-order plant of the chirp experiment and the Bouc-Wen model of the triangle test.

    Parameters
    ----------
    stage : VirtualStage, optional
        Default ``VirtualStage()``.
    seed : int
        Seed of the experiments (noise and GA); part of the cache key.
    plant, hysteresis : bool
        Which models to give (the other field is None).
    quick : bool
        Shorter experiments (a separate cache entry).
    cache : bool or path, optional
        None/True: :func:`cache_directory`; False: no cache; a path: that directory.
    play : float or "fit"
        The Bouc-Wen model's play, V, or ``"fit"`` (:func:`identify_hysteresis_on_stage`);
        part of the cache key.

    Returns
    -------
    DesignModels
        The models, their sources and the cache entries used.
    """
    from ..identification import BoucWenModel, PlantModel, save_model

    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ParameterError("seed", seed, "an integer >= 0")
    stage = stage if stage is not None else VirtualStage()
    folder = cache_directory(cache)
    files: list[str] = []
    tf = bw = None
    tf_source = bw_source = ""
    if plant:
        s = _plant_settings(quick)
        path = None if folder is None else folder / f"{_key('plant', stage, seed, s)}.json"
        tf = _cached(path, PlantModel)
        if tf is None:
            ident = identify_plant_on_stage(stage, seed=seed, quick=quick)
            tf = ident.fit.plant
            if path is not None:
                save_model(path, tf, source=ident.source)
        tf_source = _plant_source(s, seed, tf.fit_percent, tf.phase_lag)
        if path is not None:
            files.append(str(path))
    play = check_design_play(play)
    if hysteresis:
        s = _hysteresis_settings(quick, play)
        path = None if folder is None else folder / f"{_key('hysteresis', stage, seed, s)}.json"
        bw = _cached(path, BoucWenModel)
        if bw is None:
            ident = identify_hysteresis_on_stage(stage, seed=seed, quick=quick, play=play)
            bw = ident.identification.model.replace(source=ident.source)
            if path is not None:
                save_model(path, bw)
        bw_source = _hysteresis_source(s, seed, bw.vaf_percent, bw.play)
        if path is not None:
            files.append(str(path))
    return DesignModels(plant=tf, plant_source=tf_source, hysteresis=bw,
                        hysteresis_source=bw_source, cache_files=tuple(files))


def identified_hysteresis(stage: VirtualStage, *, seed: int = 0,
                          cache: bool | str | os.PathLike[str] | None = None,
                          ) -> tuple[Any, str]:
    """Bouc-Wen parameters identified on the stage itself, as a user would on hardware.

    The triangle test of Fig. 3.10 (0-150 V, 2 cycles in 4 s) open loop on ``stage`` and
    :func:`piezostage.identification.identify_bouc_wen` (GA seeded with ``seed``, Table 3.1's
    structure): :func:`design_models` (cached on disk).

    Parameters
    ----------
    stage : VirtualStage
        The stage to run the triangle test on.
    seed : int
        Seed of the experiment (noise and GA), >= 0.
    cache : bool or str or os.PathLike, optional
        As in :func:`design_models`.

    Returns
    -------
    (BoucWenParameters, str)
        The operator's parameters and a description for ``hysteresis_source``.
    """
    m = design_models(stage, seed=seed, plant=False, cache=cache)
    return m.hysteresis.hysteresis, m.hysteresis_source
