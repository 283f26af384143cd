"""The shared GA set-up (piezostage._ga) on problems with a known optimum."""

import numpy as np
import pytest

from piezostage._ga import run_ga


def _bowl(X):
    return np.sum((X - 0.3) ** 2, axis=1)  # minimum 0 at (0.3, 0.3)


def test_finds_the_minimum_of_a_bowl_and_repeats_with_the_seed():
    kw = dict(lower=np.zeros(2), upper=np.ones(2), population=30, generations=40, crossover=0.8)
    a = run_ga(_bowl, seed=1, **kw)
    b = run_ga(_bowl, seed=1, **kw)
    # 1200 evaluations on a 2-D bowl: within 1 % of the box of the optimum
    np.testing.assert_allclose(a.X, [0.3, 0.3], atol=0.01)
    np.testing.assert_array_equal(a.X, b.X)


def test_constraint_moves_the_optimum_to_its_boundary():
    seen = []

    def objective(X):
        return _bowl(X), (0.5 - X[:, :1])  # x0 >= 0.5: optimum (0.5, 0.3)

    res = run_ga(objective, lower=np.zeros(2), upper=np.ones(2), population=30, generations=40,
                 crossover=0.8, seed=2, n_constraints=1,
                 on_generation=lambda alg: seen.append(alg.n_gen))
    assert float(np.ravel(res.CV)[0]) <= 0
    assert res.X[0] >= 0.5
    np.testing.assert_allclose(res.X, [0.5, 0.3], atol=0.02)  # active constraint: a looser 2 %
    assert seen == list(range(1, 41))
    assert float(res.F[0]) == pytest.approx(0.04, abs=0.005)  # 0.2^2 at the boundary
