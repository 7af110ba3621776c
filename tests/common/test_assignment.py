"""The optimal one-to-one matching, against brute force."""

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from common.assignment import min_cost_matching


def brute_force(c: np.ndarray) -> tuple[int, float]:
    """(most pairs, least total cost with that many) by trying every matching."""
    n, m = c.shape
    for k in range(min(n, m), 0, -1):
        best = math.inf
        for rows in itertools.combinations(range(n), k):
            for cols in itertools.permutations(range(m), k):
                vals = [c[r, q] for r, q in zip(rows, cols)]
                if all(math.isfinite(v) for v in vals):
                    best = min(best, sum(vals))
        if math.isfinite(best):
            return k, best
    return 0, 0.0


entry = st.one_of(st.floats(0.0, 5.0), st.just(math.inf))


@settings(max_examples=150, deadline=None)
@given(st.integers(1, 4).flatmap(lambda n: st.integers(1, 4).flatmap(
    lambda m: st.lists(entry, min_size=n * m, max_size=n * m).map(lambda v: np.array(v).reshape(n, m)))))
def test_pairs_as_many_as_allowed_at_least_cost(c):
    pairs = min_cost_matching(c)
    k, best = brute_force(c)
    assert len(pairs) == k
    assert len({i for i, _ in pairs}) == k and len({j for _, j in pairs}) == k    # one to one
    assert all(math.isfinite(c[i, j]) for i, j in pairs)                           # no forbidden pair
    assert sum(c[i, j] for i, j in pairs) == pytest.approx(best, abs=1e-9)


def test_a_sliding_row_keeps_its_order_where_nearest_first_would_swap():
    # Two places 1 m apart both slide 0.45 m: each one's nearest successor is the other's.
    old, new = np.array([-0.12, 0.64]), np.array([-0.63, 0.19])
    d = np.abs(new[:, None] - old[None, :])
    c = np.where(d <= 0.76, d, math.inf)
    assert min_cost_matching(c) == [(0, 0), (1, 1)]


def test_empty_and_all_forbidden_give_no_pairs():
    assert min_cost_matching(np.zeros((0, 3))) == []
    assert min_cost_matching(np.full((2, 2), math.inf)) == []


@pytest.mark.parametrize("bad", [np.array([1.0, 2.0]), np.array([[math.nan]]), np.array([[-math.inf]])])
def test_bad_matrices_are_refused(bad):
    with pytest.raises(ValueError):
        min_cost_matching(bad)
