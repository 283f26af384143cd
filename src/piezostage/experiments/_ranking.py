"""The tracking ranking of thesis 3.7 (Tables 3.3, 3.4) as measured, with its margins.

Over noise seeds and over variations of the twin, so that no conclusion rests on one seed of
one twin. Each run designs the controllers as a user would (:func:`~piezostage.control.design_tracking`
from models identified on that twin with that seed, :func:`~piezostage.control.design_models`)
and tracks the thesis's sine and staircase with the four architectures. The twin variations
move what the twin's sources do not pin down: the resonance (+/-10 %), the Bouc-Wen shape
parameters alpha, beta, gamma (+/-20 %, the stroke kept), and the play ahead of the Bouc-Wen
state (off).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .._frozen import frozen
from ..stage import StageParameters, VirtualStage

__all__ = ["TWIN_VARIATIONS", "RankingSpread", "ranking_spread", "twin_variation"]

# name -> (what changes, factor or value)
TWIN_VARIATIONS: dict[str, tuple[str, float]] = {
    "nominal": ("none", 1.0),
    "resonance -10 %": ("resonance", 0.9),
    "resonance +10 %": ("resonance", 1.1),
    "hysteresis -20 %": ("hysteresis", 0.8),
    "hysteresis +20 %": ("hysteresis", 1.2),
    "no play": ("bw_play", 0.0),
}
_REFERENCES = ("sine", "staircase")
_THESIS_ORDER = ("pi", "pi+zpetc", "pi+ff", "pi+ff+zpetc")  # Table 3.4, worst to best


def twin_variation(name: str, params: StageParameters | None = None) -> StageParameters:
    """Return the stage parameters of the variation ``name`` of :data:`TWIN_VARIATIONS`.

    ``"resonance"`` scales the complex pole pair of Eq. (3.1) (its natural frequency, damping
    kept; the real pole and the zeros stay); ``"hysteresis"`` scales alpha, beta and gamma
    (``d`` is recalibrated to the stroke by the twin).

    Parameters
    ----------
    name : str
        A key of :data:`TWIN_VARIATIONS`.
    params : StageParameters, optional
        The nominal twin (default ``StageParameters()``).

    Returns
    -------
    StageParameters
        The varied twin.

    Examples
    --------
    The real pole stays, the resonance pair moves by 10 %:

    >>> import numpy as np
    >>> from piezostage.experiments import twin_variation
    >>> from piezostage.stage import StageParameters
    >>> nominal = np.sort_complex(np.roots(StageParameters().plant_den))
    >>> varied = np.sort_complex(np.roots(twin_variation("resonance +10 %").plant_den))
    >>> np.round(np.abs(varied) / np.abs(nominal), 6).tolist()
    [1.0, 1.1, 1.1]
    """
    from .._validate import check_choice

    check_choice("variation", name, tuple(TWIN_VARIATIONS))
    p = params if params is not None else StageParameters()
    what, value = TWIN_VARIATIONS[name]
    if what == "resonance":
        roots = np.roots(p.plant_den)
        roots = np.where(np.abs(roots.imag) > 0, roots * value, roots)
        den = np.real(np.poly(roots)) * p.plant_den[0]
        return p.replace(plant_den=tuple(float(c) for c in den))
    if what == "hysteresis":
        return p.replace(bw_alpha=p.bw_alpha * value, bw_beta=p.bw_beta * value,
                         bw_gamma=p.bw_gamma * value)
    if what == "bw_play":
        return p.replace(bw_play=value)
    return p


@frozen
class RankingSpread:
    """Metrics of every run and their summary.

    Attributes
    ----------
    runs : list of dict
        One per (variation, seed, reference, controller): ``vaf_percent``, ``rms_error`` (m),
        ``ringing_percent``, ``settling_time`` (s), ``overshoot_percent``.
    summary : list of dict
        One per (variation, reference): the VAF of each controller (min, max over seeds),
        how many seeds give Table 3.4's order PI < PI+ZPETC < PI+FF < PI+FF+ZPETC, the
        smallest VAF gap of that order over the seeds (negative: inverted), the best
        controller per seed, and the ratio of PI's RMS error to each other controller's
        (min over seeds).
    seeds : tuple of int
        The seeds run.
    variations : tuple of str
        The twin variations run.
    """

    runs: list[dict[str, Any]]
    summary: list[dict[str, Any]]
    seeds: tuple[int, ...]
    variations: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        """Return the runs and the summary as a JSON-ready dictionary (SI units).

        Returns
        -------
        dict
            ``seeds``, ``variations``, ``summary``, ``runs``.
        """
        return {"seeds": list(self.seeds), "variations": list(self.variations),
                "summary": self.summary, "runs": self.runs}


def _summary(runs: list[dict], variation: str, ref: str, seeds: Sequence[int]) -> dict:
    from ..control import CONTROLLERS

    sel = [r for r in runs if r["variation"] == variation and r["reference"] == ref]
    vaf = {c: np.array([r["vaf_percent"] for r in sel if r["controller"] == c])
           for c in CONTROLLERS}
    rms = {c: np.array([r["rms_error"] for r in sel if r["controller"] == c])
           for c in CONTROLLERS}
    gaps = np.min(np.stack([vaf[b] - vaf[a] for a, b in itertools.pairwise(_THESIS_ORDER)]),
                  axis=0)
    best = [max(CONTROLLERS, key=lambda c, i=i: vaf[c][i]) for i in range(len(seeds))]
    out = {
        "variation": variation, "reference": ref,
        "vaf_min": {c: float(v.min()) for c, v in vaf.items()},
        "vaf_max": {c: float(v.max()) for c, v in vaf.items()},
        "thesis_order_seeds": int(np.sum(gaps > 0)), "seeds": len(seeds),
        "thesis_order_margin": float(gaps.min()),
        "ff_vs_ffzpetc_gap_min": float(np.min(vaf["pi+ff+zpetc"] - vaf["pi+ff"])),
        "ff_vs_ffzpetc_gap_max": float(np.max(vaf["pi+ff+zpetc"] - vaf["pi+ff"])),
        "best": best,
        "rms_ratio_min": {c: float(np.min(rms["pi"] / rms[c])) for c in CONTROLLERS[1:]},
    }
    if ref == "staircase":
        for key in ("ringing_percent", "settling_time", "overshoot_percent"):
            vals = {c: [r[key] for r in sel if r["controller"] == c] for c in CONTROLLERS}
            out[key + "_max"] = {c: float(np.max(v)) for c, v in vals.items()}
            out[key + "_min"] = {c: float(np.min(v)) for c, v in vals.items()}
    return out


def _unphysical(model) -> bool:
    """Tell whether a Bouc-Wen model has a loop that a feedforward cannot invert."""
    params = getattr(model, "hysteresis", None)
    check = getattr(params, "physical_problem", None)
    return check is not None and check() is not None


def ranking_spread(*, seeds: Sequence[int] = (0, 1, 2, 3, 4),
                   variations: Sequence[str] = tuple(TWIN_VARIATIONS),
                   references: Sequence[str] = _REFERENCES,
                   params: StageParameters | None = None, cache=None, quick: bool = False,
                   progress: Callable[[int, int, str], None] | None = None) -> RankingSpread:
    """Track the thesis's references with the four architectures over seeds and twin variations.

    Each design is identified on its twin with its seed.

    Parameters
    ----------
    seeds : sequence of int
        Seed of the identification experiments and of the tracking run's noise.
    variations : sequence of str
        Keys of :data:`TWIN_VARIATIONS`.
    references : sequence of {"sine", "staircase"}
    params : StageParameters, optional
        The nominal twin (default ``StageParameters()``).
    cache : optional
        Cache of the identified models (:func:`~piezostage.control.design_models`).
    quick : bool
        The quick identification experiments (30 s chirp, 60 x 10 GA).
    progress : callable, optional
        ``progress(done, total, label)`` after each design.

    Returns
    -------
    RankingSpread
        Every run's metrics and the summary per variation and reference.
    """
    from ..control import CONTROLLERS, design_models, design_tracking, thesis_reference, track

    seeds = tuple(int(s) for s in seeds)
    variations = tuple(variations)
    refs = {name: thesis_reference(name) for name in references}
    runs: list[dict[str, Any]] = []
    total = len(seeds) * len(variations)
    done = 0
    for name in variations:
        stage = VirtualStage(twin_variation(name, params))
        for seed in seeds:
            m = design_models(stage, seed=seed, quick=quick, cache=cache)
            identification = "quick" if quick else "full"
            if quick and _unphysical(m.hysteresis):
                # the quick GA (60 x 10) can stop in an unphysical optimum (a loop no inverse
                # can follow, refused by the runtime): identify that design with the full
                # experiments, as a user would after seeing it, and say so in the run
                m = design_models(stage, seed=seed, quick=False, cache=cache)
                identification = "full (the quick GA gave an unphysical loop)"
            design = design_tracking(stage, plant=m.plant, plant_source=m.plant_source,
                                     hysteresis=m.hysteresis,
                                     hysteresis_source=m.hysteresis_source)
            for ref_name, ref in refs.items():
                for c in CONTROLLERS:
                    m = track(ref, c, design=design, stage=stage, seed=seed).metrics
                    runs.append({"variation": name, "seed": seed, "reference": ref_name,
                                 "controller": c, "identification": identification,
                                 "vaf_percent": m.vaf_percent,
                                 "rms_error": m.rms_error, "ringing_percent": m.ringing_percent,
                                 "settling_time": m.settling_time,
                                 "overshoot_percent": m.overshoot_percent})
            done += 1
            if progress is not None:
                progress(done, total, f"{name}, seed {seed}")
    summary = [_summary(runs, v, r, seeds) for v in variations for r in references]
    return RankingSpread(runs=runs, summary=summary, seeds=seeds, variations=variations)
