"""The twin's per-sample linear step (used by the software-in-the-loop simulation): its block
path gives the banded loop's numbers exactly."""

import numpy as np

from piezostage.stage import VirtualStage, linear_step, modal_blocks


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
    blocks = modal_blocks(A, band)
    # the twin's A: a 1x1 block, a 2x2 block, then five 1x1 blocks, every row covered
    np.testing.assert_array_equal(blocks, [0, 1, 3, 4, 5, 6, 7])
    for v in rng.standard_normal(50) * 1e-5:
        expected = _banded(x, v, A, B, band)
        linear_step(x, v, A, B, band, blocks, work)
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
    blocks = modal_blocks(A, 1)
    np.testing.assert_array_equal(blocks, [0, 1, 3])  # rows 3-5 are left to the banded loop
    linear_step(x, 0.7, A, B, 1, blocks, np.empty(n))
    np.testing.assert_array_equal(x, expected)
    # as float64 (the loop runner's buffer) and without blocks (a dense A: band > 1)
    x2 = x.copy()
    expected = _banded(x2, -0.3, A, B, 1)
    linear_step(x2, -0.3, A, B, 1, blocks.astype(float), np.empty(n))
    np.testing.assert_array_equal(x2, expected)
    dense = rng.standard_normal((n, n)) * 0.2
    x3 = rng.standard_normal(n)
    assert modal_blocks(dense, n).tolist() == [0]
    expected = _banded(x3, 0.4, dense, B, n)
    linear_step(x3, 0.4, dense, B, n, modal_blocks(dense, n), np.empty(n))
    np.testing.assert_array_equal(x3, expected)
