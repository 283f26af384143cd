"""The genetic-algorithm set-up shared by the design optimisation and the Bouc-Wen identification.

Both minimise a vectorised objective (the whole population in one numpy call) with pymoo's
single-objective GA as the thesis does (2.6 and 3.4): simulated binary crossover (SBX,
distribution index 15) with the given probability, polynomial mutation (distribution index 20),
duplicates removed, a fixed number of generations, one seed. pymoo is imported only when a GA
runs.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["CROSSOVER_ETA", "MUTATION_ETA", "run_ga"]

CROSSOVER_ETA = 15.0
"""Distribution index of the SBX crossover."""

MUTATION_ETA = 20.0
"""Distribution index of the polynomial mutation."""


def run_ga(
    objective: Callable[[np.ndarray], Any],
    *,
    lower: np.ndarray,
    upper: np.ndarray,
    population: int,
    generations: int,
    crossover: float,
    seed: int,
    n_constraints: int = 0,
    on_generation: Callable[[Any], None] | None = None,
) -> Any:
    """Minimise ``objective`` over the box ``[lower, upper]`` with pymoo's GA.

    Parameters
    ----------
    objective : callable
        ``objective(X)`` for a population ``X`` of shape (n, n_var) returns the objective
        values, shape (n,); with ``n_constraints > 0`` it returns ``(F, G)`` with ``G`` of shape
        (n, n_constraints), feasible where every ``G <= 0``.
    lower, upper : array_like
        Box bounds of the variables, in their units, shape (n_var,).
    population : int
        Population size.
    generations : int
        Number of generations (the only termination criterion).
    crossover : float
        Crossover probability, 0 to 1.
    seed : int
        Seed of pymoo's random generator: same seed, same result.
    n_constraints : int
        Number of inequality constraints ``objective`` returns.
    on_generation : callable, optional
        ``on_generation(algorithm)`` after each generation, with the pymoo algorithm (its
        ``pop``, ``opt``, ``n_gen`` and ``evaluator.n_eval``).

    Returns
    -------
    pymoo.core.result.Result
        ``X`` (best variables), ``F`` (its objective), ``CV`` (its constraint violation,
        0 when feasible; ``None`` when no feasible design was found with constraints).
    """
    from pymoo.algorithms.soo.nonconvex.ga import GA
    from pymoo.core.callback import Callback
    from pymoo.core.problem import Problem
    from pymoo.operators.crossover.sbx import SBX
    from pymoo.operators.mutation.pm import PM
    from pymoo.optimize import minimize

    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)

    class _Problem(Problem):
        def __init__(self) -> None:
            super().__init__(n_var=lo.size, n_obj=1, n_ieq_constr=n_constraints, xl=lo, xu=hi,
                             elementwise=False)

        def _evaluate(self, X, out, *args, **kwargs):
            if n_constraints:
                F, G = objective(X)
                out["G"] = G
            else:
                F = objective(X)
            out["F"] = np.asarray(F)[:, None]

    class _Notify(Callback):
        def notify(self, algorithm):
            if on_generation is not None:
                on_generation(algorithm)

    algorithm = GA(pop_size=population, crossover=SBX(prob=crossover, eta=CROSSOVER_ETA),
                   mutation=PM(eta=MUTATION_ETA), eliminate_duplicates=True)
    # the algorithm is made here and used once: no need for minimize() to copy it
    return minimize(_Problem(), algorithm, ("n_gen", generations), seed=seed,
                    callback=_Notify(), verbose=False, copy_algorithm=False)
