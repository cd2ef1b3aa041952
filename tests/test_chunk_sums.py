"""The streamed metrics' sums (ftctrl.metrics.base) written on whole rows of a batch give, bit for
bit, what numpy's own sum of each member's chunk gives (the definition: a member's contiguous
values alone, ``np.sum``), for any block offset, length and mask; and the fast last-outside-row
search is the plain one."""

import numpy as np
import pytest

from ftctrl.metrics.base import SUM_ROWS, _chunk_sums, _last_outside, _last_true, _pairwise, _steps


def _reference_chunk_sums(v, k0, alive=None):
    """Each member's chunks as contiguous rows of a transposed copy, summed by ``np.sum``: (chunks, batch)."""
    vt = np.ascontiguousarray(v.T)
    B, n = vt.shape
    first = min(n, -k0 % SUM_ROWS)
    edges = [0, *([first] if first else []), *range(first + SUM_ROWS, n + 1, SUM_ROWS)]
    edges += [n] if edges[-1] < n else []
    out = np.empty((len(edges) - 1, B))
    for c, (lo, hi) in enumerate(zip(edges[:-1], edges[1:])):
        for j in range(B):
            row = vt[j, lo:hi] if alive is None else vt[j, lo:hi][alive[lo:hi, j]]
            out[c, j] = row.sum()
    return out


def _values(rng, shape):
    """Values whose sum depends on the order of the additions (magnitudes over 16 decades), some -0.0."""
    v = rng.standard_normal(shape) * 10.0 ** rng.integers(-8, 8, shape)
    v[rng.random(shape) < 0.02] = -0.0
    return v


@pytest.mark.parametrize("n", [1, 2, 7, 8, 9, 15, 16, 17, 63, 64, 95, 96, 97, 99, 100])
def test_the_row_wise_pairwise_sum_is_numpys_sum_of_each_column(n):
    rng = np.random.default_rng(n)
    x = _values(rng, (n, 300))
    ref = np.ascontiguousarray(x.T).sum(axis=1)
    got = _pairwise(x)
    assert np.array_equal(got, ref) and not np.signbit(got[ref == 0]).any()
    zeros = _pairwise(np.full((n, 3), -0.0))
    assert np.array_equal(zeros, np.zeros(3)) and not np.signbit(zeros).any()


@pytest.mark.parametrize("k0", [0, 1, 37, 99, 100, 250])
@pytest.mark.parametrize("n", [0, 1, 5, 64, 99, 100, 101, 250, 350])
def test_chunk_sums_are_each_members_numpy_sums(k0, n):
    rng = np.random.default_rng(1000 * k0 + n)
    block = _values(rng, (n, 4, 40))
    v = block[:, 2]  # a column of a block: a strided view, as the accumulators get it
    assert np.array_equal(_chunk_sums(v, k0), _reference_chunk_sums(v, k0))
    alive = np.ones((n, 40), dtype=bool)
    for j, stop in ((3, n // 2), (7, 0), (11, n - 1), (20, 1)):  # members that failed in the block
        alive[max(stop, 0):, j] = False
    assert np.array_equal(_chunk_sums(v, k0, alive), _reference_chunk_sums(v, k0, alive))


def test_steps_are_the_differences_from_the_row_before():
    rng = np.random.default_rng(3)
    u, prev = _values(rng, (50, 30)), _values(rng, 30)
    alive, prev_alive = np.ones((50, 30), dtype=bool), np.ones(30, dtype=bool)
    d, k, m = _steps(u, prev, 200, alive, prev_alive, full=True)
    assert k == 200 and m is None and np.array_equal(d, np.abs(np.diff(np.concatenate([prev[None], u]), axis=0)))
    prev_alive[4] = False
    alive[30:, 5] = False
    d2, _, m = _steps(u, prev, 200, alive, prev_alive)
    both = np.concatenate([prev_alive[None], alive])
    assert np.array_equal(d2, d) and np.array_equal(m, both[1:] & both[:-1])
    d, k, m = _steps(u, None, 0, np.ones((50, 30), dtype=bool), None, full=True)
    assert k == 1 and m is None and np.array_equal(d, np.abs(np.diff(u, axis=0)))


def test_the_last_outside_row_is_the_last_true_of_the_mask():
    rng = np.random.default_rng(4)
    a = np.abs(rng.standard_normal((100, 500))) * 0.02
    a[:, :100] *= 0.1  # inside on every row
    a[-1, 100:200] = 1.0  # outside on the last
    a[rng.random(a.shape) < 0.01] = np.nan
    for k0 in (0, 300):
        assert np.array_equal(_last_outside(a, 0.01, k0), _last_true(~(a <= 0.01), k0))
    assert np.array_equal(_last_outside(a[:0], 0.01, 7), np.full(500, -1))
