"""argsort_nonnegative: stable, -0.0 as 0.0, and its runs of exact ties; the thread helpers."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from lexfilter.core._kernels import argsort_nonnegative

_values = hnp.arrays(
    np.float64, st.integers(0, 400),
    elements=st.one_of(st.floats(0, 1e300), st.sampled_from([0.0, -0.0, np.inf, 1.0, 5e-324]),
                       st.integers(0, 3).map(float)))


# (generating these arrays is what costs: about 40 ms an example)
@settings(max_examples=100, deadline=None)
@given(_values)
def test_equals_numpy_stable_argsort(x):
    assert np.array_equal(argsort_nonnegative(x), np.argsort(x + 0.0, kind="stable"))


@settings(max_examples=100, deadline=None)
@given(_values)
def test_tie_runs_are_exactly_the_runs_of_equal_values(x):
    perm, ties = argsort_nonnegative(x, return_ties=True)
    sv = x[perm] + 0.0
    expected = [(s, e) for s, e in _runs(sv) if e - s > 1]
    assert [tuple(r) for r in ties.tolist()] == expected


def _runs(sv):
    s = 0
    while s < len(sv):
        e = s + 1
        while e < len(sv) and sv[e] == sv[s]:
            e += 1
        yield s, e
        s = e


def test_tie_runs_with_truncated_collisions():
    rng = np.random.default_rng(5)
    m = 1 << 17
    x = 1.0 + rng.integers(0, 50, m) * 2.0 ** -50
    perm, ties = argsort_nonnegative(x, return_ties=True)
    assert np.array_equal(perm, np.argsort(x, kind="stable"))
    assert [tuple(r) for r in ties.tolist()] == [r for r in _runs(x[perm]) if r[1] - r[0] > 1]


def test_threaded_kernels_are_bit_identical_to_serial(monkeypatch):
    # every stage of the pipeline at 1 and 3 threads (the engine's own rules
    # decide where threads pay)
    from lexfilter import Reconstructor

    from _clouds import sphere

    p = sphere(3000, seed=4)

    def stages(threads):
        monkeypatch.setenv("LEXFILTER_THREADS", str(threads))
        rec = Reconstructor(p, backend="qhull")
        d = rec.dual
        tv, fv = rec.filtration_values
        return [d.triangles, d.dual_edges, d.opposite, rec.order, tv, fv,
                rec.voids()[0].members(), rec.closed().faces]

    serial, threaded = stages(1), stages(3)
    for a, b in zip(serial, threaded):
        np.testing.assert_array_equal(a, b)


def test_thread_count_setting(monkeypatch):
    from lexfilter import InvalidInputError
    from lexfilter.core._kernels import thread_count

    monkeypatch.setenv("LEXFILTER_THREADS", "3")
    assert thread_count() == 3
    monkeypatch.setenv("LEXFILTER_THREADS", "many")
    with pytest.raises(InvalidInputError, match="LEXFILTER_THREADS must be a positive integer"):
        thread_count()


@pytest.mark.parametrize("m", [0, 1, 2, 7, 1001])
def test_argsort_nonnegative_equals_numpys_stable_argsort(m):
    v = np.random.default_rng(m).integers(0, 9, m) * 0.5
    np.testing.assert_array_equal(argsort_nonnegative(v), np.argsort(v, kind="stable"))
