"""Frozen outputs: today's faces on a few hundred clouds, reproduced face for face.

The golden data (``tests/golden/``, format in ``tests/_golden.py``) was
written by ``tests/golden/make_golden.py`` with the numba pipeline, before
the native engine replaced it (issue 17; DESIGN §7 rung 6). Each case is
rerun here through the public API only, and three things are compared:

- ``test_faces_as_sorted_triples``: the faces as a set of sorted vertex
  triples (the issue's equality), or the same error class and message;
- ``test_orientation_and_order``: orientation and output order too (the
  faces exactly as returned, by hash);
- ``test_reported_measures``: topology, points used, dropped points, seed
  source, repair / insertion counts, routed boundary paths, warnings.

By default every case runs on CGAL (the production backend) and a third of
them, plus every case whose backends disagreed when frozen, on qhull too;
``LEXFILTER_GOLDEN_ALL=1`` runs every case on both.
"""

import os

import numpy as np
import pytest

import _golden
import lexfilter

CASES, CLOUDS, FACES = _golden.load_golden()
RUN_ALL = bool(os.environ.get("LEXFILTER_GOLDEN_ALL"))


def _backend_built(backend):
    """Asked through the public API, so the check outlives any implementation."""
    tetrahedron = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    try:
        lexfilter.reconstruct_closed(tetrahedron, inside=[[0.1, 0.1, 0.1]], backend=backend)
    except lexfilter.BackendUnavailableError:
        return False
    return True


def _selected():
    out = []
    built = {b: _backend_built(b) for b in sorted({b for c in CASES for b in c["backends"]})}
    for i, case in enumerate(CASES):
        per_backend = "all" not in case["expected"]
        cech_only = all(call.get("kwargs", {}).get("complex") == "cech" for call in case["calls"])
        for backend in case["backends"]:
            # the Cech variant triangulates nothing the answer depends on: one backend is enough
            default = backend == "cgal" or per_backend or (i % 3 == 0 and not cech_only)
            marks = [] if built[backend] else [pytest.mark.skip(
                reason=f"Delaunay backend {backend!r} not available")]
            if default or RUN_ALL:
                out.append(pytest.param(case, backend, id=f"{case['id']}-{backend}", marks=marks))
    return out


PARAMS = _selected()
_RESULTS = {}


def _rerun(case, backend):
    """The current code's results for a case (computed once, shared by the three tests)."""
    key = (case["id"], backend)
    if key not in _RESULTS:
        _RESULTS[key] = _golden.run_case(case, CLOUDS, backend)
    return _RESULTS[key]


def _describe_difference(want, got):
    w = {tuple(f) for f in want.tolist()}
    g = {tuple(f) for f in got.tolist()}
    return (f"{len(want)} faces frozen, {len(got)} now; {len(w - g)} frozen faces missing, "
            f"{len(g - w)} new faces (symmetric difference {len(w ^ g)})")


def test_enough_cases_run():
    """The issue asks for at least 200 clouds; this selection must keep that many."""
    assert len(CASES) >= 200
    assert len({p.values[0]["id"] for p in PARAMS}) >= 200


@pytest.mark.parametrize("case, backend", PARAMS)
def test_faces_as_sorted_triples(case, backend):
    results = _rerun(case, backend)
    expected = _golden.expected_results(case, backend)
    assert len(results) == len(expected)
    for k, (got, want) in enumerate(zip(results, expected)):
        where = f"{case['id']} call {k} on {backend}"
        if "error" in want:
            assert "error" in got, (f"{where}: frozen answer is {want['error']['class']}: "
                                    f"{want['error']['message']!r}, now {got['n_faces']} faces")
            assert got["error"]["class"] == want["error"]["class"], where
            assert (_golden.comparable_message(got["error"]["message"])
                    == _golden.comparable_message(want["error"]["message"])), where
            continue
        assert "error" not in got, (f"{where}: frozen answer has {want['n_faces']} faces, now "
                                    f"{got['error']['class']}: {got['error']['message']}")
        if got["sorted_sha256"] != want["sorted_sha256"]:
            frozen = _golden.decode_sorted_faces(FACES[want["sorted_sha256"]])
            pytest.fail(f"{where}: faces differ: {_describe_difference(frozen, got['triples'])}")
        # the hash is of the stored array: check it still decodes to what was frozen
        np.testing.assert_array_equal(
            _golden.decode_sorted_faces(FACES[want["sorted_sha256"]]), got["triples"])


@pytest.mark.parametrize("case, backend", PARAMS)
def test_orientation_and_order(case, backend):
    """Softer than the issue's equality, reported apart: same faces, same orientation,
    same output order (the triangle order)."""
    for k, (got, want) in enumerate(zip(_rerun(case, backend),
                                        _golden.expected_results(case, backend))):
        if "error" in want or "error" in got:
            continue  # compared by test_faces_as_sorted_triples
        assert got["oriented_sha256"] == want["oriented_sha256"], (
            f"{case['id']} call {k} on {backend}: orientation or order of the faces changed")


@pytest.mark.parametrize("case, backend", PARAMS)
def test_reported_measures(case, backend):
    for k, (got, want) in enumerate(zip(_rerun(case, backend),
                                        _golden.expected_results(case, backend))):
        if "error" in want or "error" in got:
            continue
        where = f"{case['id']} call {k} on {backend}"
        for field in sorted(want["measures"]):
            assert got["measures"].get(field) == want["measures"][field], f"{where}: {field}"
        assert got["warnings"] == want["warnings"], where
