"""The twin's per-sample linear step (used by the software-in-the-loop simulation): its block
path gives the banded loop's numbers exactly."""

import numpy as np

from piezostage.stage import VirtualStage, linear_step


def _banded(x, v, A, B, band):
    # linear_step's sums, in its order, in plain Python
    n = x.size
    out = np.empty(n)
    for i in range(n):
        acc = B[i] * v
        for j in range(max(0, i - band), min(n, i + band + 1)):
            acc += A[i, j] * x[j]
        out[i] = acc
    return out


def test_modal_form_equals_the_banded_loop_bit_for_bit():
    A, B, _, band, _ = VirtualStage().kernel_arrays()
    assert band == 1
    rng = np.random.default_rng(3)
    x = rng.standard_normal(A.shape[0]) * 1e-6
    work = np.empty_like(x)
    for v in rng.standard_normal(50) * 1e-5:
        expected = _banded(x, v, A, B, band)
        linear_step(x, v, A, B, band, work)
        # the same floating-point operations in the same order: equal, not close
        np.testing.assert_array_equal(x, expected)


def test_tridiagonal_chain_after_blocks_equals_the_banded_loop():
    # a 1x1 block, a 2x2 block, then three coupled states (not a block): the block path stops
    # there and the banded loop finishes
    rng = np.random.default_rng(4)
    n = 6
    A = np.diag(rng.uniform(0.5, 0.9, n))
    A[1, 2], A[2, 1] = 0.1, -0.2
    for i in (3, 4):
        A[i, i + 1], A[i + 1, i] = 0.05 * (i - 2), -0.03
    B = rng.standard_normal(n)
    x = rng.standard_normal(n)
    expected = _banded(x, 0.7, A, B, 1)
    linear_step(x, 0.7, A, B, 1, np.empty(n))
    np.testing.assert_array_equal(x, expected)
