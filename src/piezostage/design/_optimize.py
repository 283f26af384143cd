"""GA optimisation of the bridge amplifier (thesis 2.6, Eq. 2.22-2.27), with a gradient polish.

Maximise the amplification ratio over (R, t, b, alpha, l_a) within the bounds of Eq. (2.22)
subject to

- stress: bending + axial <= yield / safety factor at the working stroke (Eq. 2.26);
- K_in < K_pzt (Eq. 2.27);
- 0.05 <= t/R <= 0.65 (the thesis's range of the empirical hinge models) intersected with the
  chosen hinge models' own ranges;
- l_a > 2 R (the two notches of an arm must not overlap);
- optionally output stroke >= a minimum (the 200 um range requirement of 2.2).

pymoo's single-objective GA runs with the thesis's settings (population 200, crossover
probability 0.8, 20 generations), seeded, on a vectorised objective (the whole population in one
numpy call). From the GA's best design scipy's SLSQP polishes in scaled variables; if it cannot
improve the ratio by more than 1e-3 (relative), the GA's best is reported as a local optimum.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from .._errors import ParameterError
from .._frozen import frozen
from .._ga import run_ga
from .._validate import check_choice, check_integer, check_memory, check_positive, check_range
from ._bridge import (
    DEFAULT_AXIAL_MODEL,
    DEFAULT_ROTATION_MODEL,
    DEFAULT_SAFETY_FACTOR,
    BridgeAnalysis,
    analyze_bridge,
    bridge_arrays,
    hinge_loads,
    hinge_stresses,
)
from ._geometry import BridgeGeometry
from ._hinges import AXIAL_MODELS, HINGE_MODELS, ROTATION_MODELS
from ._materials import Material, StackActuator, get_material, get_stack

__all__ = ["THESIS_BOUNDS", "DesignBounds", "OptimizationResult", "max_output_stroke",
           "optimize_bridge"]

VARIABLES = ("notch_radius", "neck_thickness", "width", "alpha", "arm_length")

# relative gain of the polish below which the GA's best counts as a local optimum: SLSQP's own
# tolerance (ftol 1e-10) is far below, so 1e-3 separates "converged" from "GA stopped short"
LOCAL_OPTIMUM_TOLERANCE = 1e-3


@frozen
class DesignBounds:
    """Box bounds of the design variables (SI, rad), low < high each.

    The thesis's Eq. (2.22) bounds R, t, b and alpha; it prints none for l_a, whose optimum (30 mm)
    we take as the upper bound, with 10 mm as the lower one.

    Attributes
    ----------
    notch_radius, neck_thickness, width : (float, float)
        (low, high) of R, t and b, m.
    alpha : (float, float)
        (low, high) of the arm angle, rad, below pi/2.
    arm_length : (float, float)
        (low, high) of l_a, m.
    """

    notch_radius: tuple[float, float] = (2e-3, 6e-3)
    neck_thickness: tuple[float, float] = (0.3e-3, 1.2e-3)
    width: tuple[float, float] = (3e-3, 8e-3)
    alpha: tuple[float, float] = (math.radians(3.0), math.radians(45.0))
    arm_length: tuple[float, float] = (10e-3, 30e-3)

    def __post_init__(self) -> None:
        for name in VARIABLES:
            lo, hi = getattr(self, name)
            check_positive(f"bounds.{name}[0]", lo)
            if not hi > lo:
                raise ParameterError(f"bounds.{name}[1]", hi, f"> {lo:g}")
        if self.alpha[1] >= math.pi / 2:
            raise ParameterError("bounds.alpha[1]", self.alpha[1], "< pi/2 rad", unit="rad")

    @property
    def lower(self) -> np.ndarray:
        """Lower bounds in the order of ``VARIABLES`` (SI, rad)."""
        return np.array([getattr(self, n)[0] for n in VARIABLES])

    @property
    def upper(self) -> np.ndarray:
        """Upper bounds in the order of ``VARIABLES`` (SI, rad)."""
        return np.array([getattr(self, n)[1] for n in VARIABLES])


THESIS_BOUNDS = DesignBounds()
"""Eq. (2.22): 2 < R < 6 mm, 0.3 < t < 1.2 mm, 3 < b < 8 mm, 3 < alpha < 45 deg; 10 < l_a < 30 mm."""

# t/R range of the thesis's optimisation (its empirical hinge models)
THESIS_T_OVER_R = (0.05, 0.65)


@frozen
class OptimizationResult:
    """Outcome of :func:`optimize_bridge` (SI units).

    Attributes
    ----------
    geometry : BridgeGeometry
        The GA's best feasible design.
    analysis : BridgeAnalysis
        Its full analysis.
    margins : dict
        Per constraint: ``value``, ``limit`` and ``margin`` (relative, >= 0 when satisfied).
    history : dict of arrays
        Per generation: ``generation``, ``evaluations``, ``best_ratio`` (best feasible so far),
        ``mean_ratio`` (mean over the feasible individuals of the population), ``feasible``
        (count).
    polish : dict
        SLSQP from the GA's best: ``ratio``, ``geometry`` (dict), ``improvement`` (relative),
        ``feasible``, ``converged`` (SLSQP's flag), ``message``, ``ga_local_optimum`` (bool).
    settings : dict
        seed, population, generations, crossover, models, bounds, t/R range, minimum stroke.
    """

    geometry: BridgeGeometry
    analysis: BridgeAnalysis
    margins: dict
    history: dict
    polish: dict
    settings: dict

    @property
    def amplification_ratio(self) -> float:
        """Amplification ratio of the GA's best design."""
        return self.analysis.amplification_ratio

    def as_dict(self) -> dict:
        """JSON-ready result (SI units).

        Returns
        -------
        dict
            ``amplification_ratio``, ``best`` (:meth:`BridgeAnalysis.as_dict`), ``margins``,
            ``history`` (lists), ``polish`` and ``settings``.
        """
        return {
            "amplification_ratio": self.analysis.amplification_ratio,
            "best": self.analysis.as_dict(),
            "margins": self.margins,
            "history": {k: np.asarray(v).tolist() for k, v in self.history.items()},
            "polish": self.polish,
            "settings": self.settings,
        }


class _Evaluator:
    """Vectorised objective and constraints over a population X (n x 5, SI)."""

    def __init__(self, material: Material, stack: StackActuator, *, rotation_model: str,
                 axial_model: str, safety_factor: float, min_output_stroke: float,
                 t_over_r: tuple[float, float]) -> None:
        self.E = material.youngs_modulus
        self.allowable = material.yield_strength / safety_factor
        self.kp = stack.stiffness
        self.delta0 = stack.free_stroke
        self.rot = rotation_model
        self.ax = axial_model
        self.min_stroke = min_output_stroke
        self.tr_lo, self.tr_hi = t_over_r

    @property
    def n_constraints(self) -> int:
        return 6 if self.min_stroke > 0 else 5

    def __call__(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict]:
        R, t, b, alpha, la = (X[:, i] for i in range(5))
        core = bridge_arrays(R, t, b, alpha, la, self.E, rotation_model=self.rot,
                             axial_model=self.ax)
        k_in = core["K_in"]
        stroke = self.delta0 * self.kp / (self.kp + k_in)
        theta, N = hinge_loads(core, alpha, la, stroke)
        sb, sa = hinge_stresses(R, t, b, theta, N, core["K_r"])
        tr = t / R
        out_stroke = core["ratio"] * stroke
        G = [
            (sb + sa) / self.allowable - 1.0,
            k_in / self.kp - 1.0,
            self.tr_lo / tr - 1.0,
            tr / self.tr_hi - 1.0,
            2.0 * R / la - 1.0,
        ]
        if self.min_stroke > 0:
            G.append(1.0 - out_stroke / self.min_stroke)
        G = np.column_stack(G)
        G = np.where(np.isfinite(G), G, 1e6)
        ratio = np.where(np.isfinite(core["ratio"]), core["ratio"], -1e6)
        return ratio, G, {"stress": sb + sa, "k_in": k_in, "t_over_r": tr,
                          "output_stroke": out_stroke}


def max_output_stroke(stack: StackActuator | str = "pst150-10x10-20", *,
                      bounds: DesignBounds | None = None) -> float:
    """Upper bound of the output stroke any design within ``bounds`` reaches, m.

    The PRBM ratio ``s c (k_a - k_r) / (k_r c^2 + k_a s^2)`` is at most ``cot(alpha)`` (the
    ideal, lossless bridge) and the stack's elongation under load at most its free stroke, so
    the output stroke is at most ``free_stroke * cot(alpha_min)``.

    Parameters
    ----------
    stack : StackActuator or str
        The actuator, or the name of a stack in the materials file.
    bounds : DesignBounds, optional
        The GA's search bounds (default the thesis's, Eq. 2.26).

    Returns
    -------
    float
        The bound on the output stroke, m.
    """
    stk = get_stack(stack) if isinstance(stack, str) else stack
    b = THESIS_BOUNDS if bounds is None else bounds
    return stk.free_stroke / math.tan(b.alpha[0])


def _model_range(rotation_model: str, axial_model: str) -> tuple[float, float]:
    lo, hi = THESIS_T_OVER_R
    for m in {rotation_model, axial_model}:
        lo = max(lo, HINGE_MODELS[m].t_over_r_min)
        hi = min(hi, HINGE_MODELS[m].t_over_r_max)
    if not hi > lo:
        raise ParameterError("rotation_model/axial_model", f"{rotation_model}/{axial_model}",
                             "models whose t/R ranges overlap [0.05, 0.65]")
    return lo, hi


def optimize_bridge(material: Material | str = "al5083",
                    stack: StackActuator | str = "pst150-10x10-20", *,
                    seed: int = 0,
                    population: int = 200,
                    generations: int = 20,
                    crossover: float = 0.8,
                    rotation_model: str = DEFAULT_ROTATION_MODEL,
                    axial_model: str = DEFAULT_AXIAL_MODEL,
                    safety_factor: float = DEFAULT_SAFETY_FACTOR,
                    min_output_stroke: float = 0.0,
                    bounds: DesignBounds = THESIS_BOUNDS,
                    polish: bool = True,
                    progress: Callable[[float, float], None] | None = None,
                    ) -> OptimizationResult:
    """Maximise the bridge's amplification ratio with pymoo's GA (thesis 2.6).

    Parameters
    ----------
    material, stack : Material/StackActuator or str
        Mechanism material and piezo stack (objects or built-in names).
    seed : int
        Seed of the GA: same seed, same result.
    population : int
        Population size (thesis: 200).
    generations : int
        Number of generations (thesis: 20).
    crossover : float
        Crossover probability, in [0, 1] (thesis: 0.8). SBX crossover, polynomial mutation.
    rotation_model, axial_model : str
        Hinge models for K_r and K_a.
    safety_factor : float
        On the yield strength (Eq. 2.26).
    min_output_stroke : float
        If > 0, require the output stroke at full voltage to reach this, m (2.2: 200e-6).
    bounds : DesignBounds
        Box bounds of the design variables (SI, rad).
    polish : bool
        Run the SLSQP polish from the GA's best.
    progress : callable, optional
        ``progress(done, total)`` after each generation.

    Returns
    -------
    OptimizationResult
        Best feasible design, its analysis and constraint margins, the GA history, the polish.

    Raises
    ------
    ParameterError
        A setting out of range, or no feasible design among those evaluated.

    Examples
    --------
    A short run (the thesis's is ``population=200, generations=20``):

    >>> from piezostage.design import optimize_bridge
    >>> res = optimize_bridge(seed=0, population=40, generations=5)
    >>> res.amplification_ratio > 5, res.margins["stress"]["margin"] >= 0
    (True, True)
    """
    seed = check_integer("seed", seed, low=0, high=2**32 - 1)
    population = check_integer("population", population, low=4)
    # pymoo keeps every individual as an object (its variables, objective, constraints, a few
    # copies per generation): about 4 kB each
    check_memory("population", population, items=population, bytes_per_item=4096,
                 what="individuals")
    generations = check_integer("generations", generations, low=1)
    crossover = check_range("crossover", crossover, 0.0, 1.0)
    check_choice("rotation_model", rotation_model, ROTATION_MODELS)
    check_choice("axial_model", axial_model, AXIAL_MODELS)
    check_positive("safety_factor", safety_factor)
    check_positive("min_output_stroke", min_output_stroke, unit="m", allow_zero=True)
    mat = get_material(material) if isinstance(material, str) else material
    stk = get_stack(stack) if isinstance(stack, str) else stack
    reach = max_output_stroke(stk, bounds=bounds)
    if min_output_stroke > reach:
        raise ParameterError("min_output_stroke", min_output_stroke, f"at most {reach:.4g} m "
                             f"(free stroke {stk.free_stroke:.4g} m x cot of the smallest arm "
                             f"angle, {math.degrees(bounds.alpha[0]):g} deg)", unit="m")
    tr_range = _model_range(rotation_model, axial_model)
    ev = _Evaluator(mat, stk, rotation_model=rotation_model, axial_model=axial_model,
                    safety_factor=safety_factor, min_output_stroke=min_output_stroke,
                    t_over_r=tr_range)

    hist: dict[str, list] = {"generation": [], "evaluations": [], "best_ratio": [],
                             "mean_ratio": [], "feasible": []}

    def objective(X):
        ratio, G, _ = ev(X)
        return -ratio, G  # pymoo minimises

    def record(algorithm):
        pop = algorithm.pop
        F = pop.get("F")[:, 0]
        feas = pop.get("CV")[:, 0] <= 0
        opt = algorithm.opt
        best = -float(opt.get("F")[0, 0]) if opt is not None and opt.get("CV")[0, 0] <= 0 \
            else math.nan
        hist["generation"].append(int(algorithm.n_gen))
        hist["evaluations"].append(int(algorithm.evaluator.n_eval))
        hist["best_ratio"].append(best)
        hist["mean_ratio"].append(float(-F[feas].mean()) if feas.any() else math.nan)
        hist["feasible"].append(int(feas.sum()))
        if progress is not None:
            progress(algorithm.n_gen, generations)

    res = run_ga(objective, lower=bounds.lower, upper=bounds.upper, population=population,
                 generations=generations, crossover=crossover, seed=seed,
                 n_constraints=ev.n_constraints, on_generation=record)
    if res.X is None or res.CV is None or float(np.ravel(res.CV)[0]) > 0:
        raise ParameterError("generations", generations,
                             "enough generations (or population) to find a feasible design; "
                             "none of the evaluated designs met every constraint")
    x_best = np.asarray(res.X, dtype=float)
    geom = _geometry(x_best)
    analysis = analyze_bridge(geom, mat, stk, rotation_model=rotation_model,
                              axial_model=axial_model, safety_factor=safety_factor)
    margins = _margins(ev, x_best, bounds, stk)
    pol = _polish(ev, x_best, bounds) if polish else {}
    settings = {
        "seed": seed, "population": population, "generations": generations,
        "crossover": crossover, "rotation_model": rotation_model, "axial_model": axial_model,
        "safety_factor": safety_factor, "min_output_stroke": min_output_stroke,
        "t_over_r_range": list(tr_range), "material": mat.name, "stack": stk.name,
        "bounds": {n: list(getattr(bounds, n)) for n in VARIABLES},
    }
    return OptimizationResult(geometry=geom, analysis=analysis, margins=margins,
                              history={k: np.asarray(v) for k, v in hist.items()},
                              polish=pol, settings=settings)


def _geometry(x: np.ndarray) -> BridgeGeometry:
    return BridgeGeometry(**{n: float(v) for n, v in zip(VARIABLES, x, strict=True)})


def _margins(ev: _Evaluator, x: np.ndarray, bounds: DesignBounds, stk: StackActuator) -> dict:
    _, G, extra = ev(x[None, :])
    g = G[0]
    out = {
        "stress": {"value": float(extra["stress"][0]), "limit": ev.allowable,
                   "margin": float(-g[0])},
        "input_stiffness": {"value": float(extra["k_in"][0]), "limit": ev.kp,
                            "margin": float(-g[1])},
        "t_over_r_min": {"value": float(extra["t_over_r"][0]), "limit": ev.tr_lo,
                         "margin": float(-g[2])},
        "t_over_r_max": {"value": float(extra["t_over_r"][0]), "limit": ev.tr_hi,
                         "margin": float(-g[3])},
        "arm_length_vs_2R": {"value": float(x[4]), "limit": float(2 * x[0]),
                             "margin": float(-g[4])},
    }
    if ev.min_stroke > 0:
        out["output_stroke"] = {"value": float(extra["output_stroke"][0]),
                                "limit": ev.min_stroke, "margin": float(-g[5])}
    lo, hi = bounds.lower, bounds.upper
    for i, n in enumerate(VARIABLES):
        out[f"bound_{n}"] = {"value": float(x[i]), "limit": [float(lo[i]), float(hi[i])],
                             "margin": float(min(x[i] - lo[i], hi[i] - x[i]) / (hi[i] - lo[i]))}
    return out


def _polish(ev: _Evaluator, x0: np.ndarray, bounds: DesignBounds) -> dict:
    from scipy.optimize import minimize as sp_minimize

    lo, hi = bounds.lower, bounds.upper
    span = hi - lo

    def unscale(z):
        return lo + np.clip(z, 0.0, 1.0) * span

    def f(z):
        return -float(ev(unscale(z)[None, :])[0][0])

    def g(z):
        return -ev(unscale(z)[None, :])[1][0]

    z0 = (x0 - lo) / span
    r0 = -f(z0)
    sol = sp_minimize(f, z0, method="SLSQP", bounds=[(0.0, 1.0)] * 5,
                      constraints=[{"type": "ineq", "fun": g}],
                      options={"ftol": 1e-10, "maxiter": 200})
    z1 = np.clip(sol.x, 0.0, 1.0)
    # constraints are relative (g = 1 - value/limit); SLSQP lands on active ones only to
    # ~1e-6, so if it ends slightly outside, step back along z0 -> z1 to the feasible boundary
    # (bisection; z0, the GA's best, is feasible)
    feasible = bool(np.all(g(z1) >= 0.0))
    if not feasible:
        lo_l, hi_l = 0.0, 1.0
        for _ in range(50):
            mid = 0.5 * (lo_l + hi_l)
            if np.all(g(z0 + mid * (z1 - z0)) >= 0.0):
                lo_l = mid
            else:
                hi_l = mid
        z1 = z0 + lo_l * (z1 - z0)
        feasible = bool(np.all(g(z1) >= 0.0))
    if not feasible or -f(z1) < r0:
        z1 = z0
    x1 = unscale(z1)
    r1 = -f(z1)
    gain = (r1 - r0) / abs(r0)
    return {
        "ratio": float(r1),
        "ga_ratio": float(r0),
        "geometry": {n: float(v) for n, v in zip(VARIABLES, x1, strict=True)},
        "improvement": float(gain),
        "feasible": feasible,
        "converged": bool(sol.success),
        "message": str(sol.message),
        "ga_local_optimum": bool(gain <= LOCAL_OPTIMUM_TOLERANCE),
    }
