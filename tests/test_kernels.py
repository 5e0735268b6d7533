"""The packed-key argsort equals NumPy's stable argsort, element for element."""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from lexfilter.core._kernels import argsort_nonnegative

_values = hnp.arrays(
    np.float64, st.integers(0, 400),
    elements=st.one_of(st.floats(0, 1e300), st.sampled_from([0.0, -0.0, np.inf, 1.0, 5e-324]),
                       st.integers(0, 3).map(float)))


@settings(max_examples=300, deadline=None)
@given(_values)
def test_equals_numpy_stable_argsort(x):
    assert np.array_equal(argsort_nonnegative(x), np.argsort(x + 0.0, kind="stable"))


@pytest.mark.parametrize("seed", range(3))
def test_values_sharing_the_truncated_bits_are_settled(seed):
    # 2**17 values: 17 index bits, 36 mantissa bits kept; these differ below that
    rng = np.random.default_rng(seed)
    m = 1 << 17
    x = 1.0 + rng.integers(0, 2000, m) * 2.0 ** -50
    x[rng.random(m) < 0.2] = 1.0  # and exact ties
    assert np.array_equal(argsort_nonnegative(x), np.argsort(x, kind="stable"))


def test_large_exact_ties_keep_index_order():
    x = np.zeros(100_000)
    x[::3] = 2.0
    assert np.array_equal(argsort_nonnegative(x), np.argsort(x, kind="stable"))


@settings(max_examples=200, deadline=None)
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
    # force threads on a small cloud: every row-parallel kernel of the pipeline
    from lexfilter import Reconstructor
    from lexfilter.core import _kernels

    from _clouds import sphere

    p = sphere(3000, seed=4)

    def stages(threads):
        monkeypatch.setenv("LEXFILTER_THREADS", str(threads))
        rec = Reconstructor(p, backend="qhull")
        d = rec.dual
        tv, fv = rec.filtration_values
        return [d.triangles, d.dual_edges, d.opposite, rec.order, tv, fv,
                rec.voids()[0].members(), rec.closed().faces]

    monkeypatch.setattr(_kernels, "_MIN_ROWS_PER_THREAD", 1)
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


@settings(max_examples=200, deadline=None)
@given(st.lists(st.one_of(st.integers(0, 2 ** 64 - 1), st.sampled_from([0, 1, 2 ** 63, 2 ** 64 - 1]),
                          st.integers(2 ** 40, 2 ** 40 + 5)), max_size=300))
def test_radix_sort_equals_numpy(keys):
    from lexfilter.core._kernels import _radix_sort

    x = np.array(keys, dtype=np.uint64)
    out = _radix_sort(x.copy(), np.empty_like(x), 0)
    np.testing.assert_array_equal(out, np.sort(x))


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 30), st.lists(st.integers(0, 2 ** 34 - 1), max_size=300),
       st.integers(0, 3))
def test_radix_sort_skips_the_digits_the_keys_come_sorted_by(bits, high, spread):
    # keys (high << bits) | position, as argsort_nonnegative packs them: the
    # passes over position bits alone are skipped, the result is still sorted
    from lexfilter.core._kernels import _radix_sort

    m = len(high)
    assume(m <= 2 ** bits)
    hi = (np.array(high, dtype=np.uint64) >> np.uint64(spread * 10)) << np.uint64(bits)
    x = hi | np.arange(m, dtype=np.uint64)
    out = _radix_sort(x.copy(), np.empty_like(x), bits)
    np.testing.assert_array_equal(out, np.sort(x))


# (first half, second half) -> radix passes: (1, 0), (1, 1), (2, 1), (2, 2)
@pytest.mark.parametrize("low, spread", [(2 ** 11, 1), (2 ** 11, 2 ** 11), (2 ** 22, 2 ** 11),
                                         (2 ** 22, 2 ** 22)])
def test_threaded_radix_halves_merge_wherever_they_ended(monkeypatch, low, spread):
    # halves whose keys share different digits end in different arrays (x or scratch)
    from lexfilter.core import _kernels

    monkeypatch.setattr(_kernels, "_MIN_ROWS_PER_THREAD", 4)
    monkeypatch.setenv("LEXFILTER_THREADS", "2")
    rng = np.random.default_rng(spread)
    x = np.r_[rng.integers(0, low, 500), rng.integers(0, spread, 500) * 2 ** 11 + 7]
    x = x.astype(np.uint64)
    np.testing.assert_array_equal(_kernels._sort_in_threads(x.copy()), np.sort(x))
    np.testing.assert_array_equal(_kernels._sort_in_threads(x[::-1].copy()), np.sort(x))


@pytest.mark.parametrize("m", [0, 1, 2, 7, 1001])
def test_threaded_sort_equals_numpy(monkeypatch, m):
    from lexfilter.core import _kernels

    monkeypatch.setattr(_kernels, "_MIN_ROWS_PER_THREAD", 1)
    monkeypatch.setenv("LEXFILTER_THREADS", "2")
    x = np.random.default_rng(m).integers(0, 50, m).astype(np.uint64)
    np.testing.assert_array_equal(_kernels._sort_in_threads(x.copy()), np.sort(x))
    v = np.random.default_rng(m).integers(0, 9, m) * 0.5
    np.testing.assert_array_equal(argsort_nonnegative(v), np.argsort(v, kind="stable"))
