"""Frozen outputs of the reconstruction pipelines: how a golden case is run and compared.

Shared by the generator (``tests/golden/make_golden.py``, which froze the
answers of the numba pipeline) and ``tests/test_golden_outputs.py`` (which
reruns every case on the current code). Only the public API is used, so the
comparison keeps working whatever implementation sits behind it.

Data (``tests/golden/``):

- ``clouds-*.npz``: every input array (points, seed points, normals,
  boundaries) as stored float64 / int64, under the keys the cases name. The
  clouds themselves are stored, not RNG seeds, so a new NumPy cannot change
  the inputs.
- ``faces.npz``: the expected faces of every successful call as sorted
  triples (vertices sorted within a face, rows sorted lexicographically),
  keyed by the SHA-256 of that canonical array, delta-encoded (see
  :func:`encode_sorted_faces`).
- ``cases.json``: the cases. Each has an ``id``, a ``family``, the ``api``
  (``reconstruct_closed``, ``reconstruct_open`` or ``Reconstructor``), the
  constructor arguments ``init`` and a list of ``calls`` (one for the two
  functions; several ``closed`` / ``open`` calls on one Reconstructor), the
  ``backends`` it was run on, and the expected result of each call, under
  ``expected["all"]`` when both backends agreed, else per backend (degenerate
  inputs, whose Delaunay complex is not unique; ``backends_differ`` lists
  the fields that differ). A result is an
  error (class name and message) or the face count, the SHA-256 of the
  sorted triples, the SHA-256 of the faces as returned (orientation and
  order) and a few reported measures.

Arguments are JSON values except arrays, written ``{"$array": key}`` (a key
of the ``clouds-*.npz`` files) and lists of arrays ``{"$arrays": [key, ...]}``.
"""

import hashlib
import json
import os
import re
import warnings

import numpy as np

import lexfilter

GOLDEN_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "golden")


def sorted_triples(faces):
    """(m, 3) int64: vertices sorted within each face, then rows lexicographically."""
    f = np.sort(np.asarray(faces, dtype=np.int64).reshape(-1, 3), axis=1)
    return np.ascontiguousarray(f[np.lexsort((f[:, 2], f[:, 1], f[:, 0]))])


def sha256_of(array):
    """SHA-256 of an integer array's canonical bytes (little-endian int64, C order)."""
    a = np.ascontiguousarray(np.asarray(array, dtype="<i8"))
    return hashlib.sha256(a.tobytes()).hexdigest()


def encode_sorted_faces(triples):
    """Sorted triples as small non-negative integers that compress well.

    Row ``i`` becomes ``(a_i - a_{i-1}, b_i - a_i, c_i - b_i)`` (``a_{-1} = 0``):
    all non-negative because rows are sorted, and small on surfaces.
    """
    t = np.asarray(triples, dtype=np.int64)
    if t.shape[0] == 0:
        return np.zeros((0, 3), dtype=np.int32)
    enc = np.stack([np.diff(t[:, 0], prepend=0), t[:, 1] - t[:, 0], t[:, 2] - t[:, 1]], axis=1)
    assert enc.min() >= 0 and enc.max() < 2 ** 31  # generator-side sanity, not user input
    dtype = np.uint8 if enc.max() < 256 else (np.uint16 if enc.max() < 65536 else np.int32)
    return enc.astype(dtype)


def decode_sorted_faces(enc):
    """Inverse of :func:`encode_sorted_faces`."""
    e = np.asarray(enc, dtype=np.int64).reshape(-1, 3)
    a = np.cumsum(e[:, 0])
    b = a + e[:, 1]
    return np.stack([a, b, b + e[:, 2]], axis=1)


def comparable_message(message):
    """An error message with internal tetrahedron and vertex numbers masked.

    The seed-clash message names the tetrahedron by its index in the
    backend's own numbering, which another implementation need not share.
    The open patch's odd-degree message ("first: vertex N") named, before
    the engine, the vertex in the Reconstructor's internal (space-filling
    curve) numbering; the engine names the input row
    (tests/test_open_engine.py checks which).
    """
    message = re.sub(r"\(first: vertex \d+,", "(first: vertex <index>,", message)
    return re.sub(r"tetrahedron \d+", "tetrahedron <index>", message)


def decode_arguments(value, arrays):
    """JSON arguments with ``{"$array": key}`` / ``{"$arrays": [...]}`` replaced by arrays."""
    if isinstance(value, dict):
        if set(value) == {"$array"}:
            return arrays[value["$array"]]
        if set(value) == {"$arrays"}:
            return [arrays[k] for k in value["$arrays"]]
        return {k: decode_arguments(v, arrays) for k, v in value.items()}
    if isinstance(value, list):
        return [decode_arguments(v, arrays) for v in value]
    return value


def _measures(result):
    """The reported numbers a later implementation should also reproduce."""
    m = {"topology": _plain(result.topology.as_dict()),
         "points_used": int(result.info.points_used),
         "dropped_points_sha256": sha256_of(result.info.dropped_points),
         "n_dropped_points": int(result.info.dropped_points.size)}
    if isinstance(result, lexfilter.ClosedReconstruction):
        m["seed_source"] = result.seeds.source
        m["n_seed_tetrahedra"] = int(result.seeds.tetrahedra.size)
        for key in ("repair", "insertion"):
            d = getattr(result.info, key)
            # counts of what changed; the number of rounds or passes is how, not what
            m[key] = None if d is None else {k: _plain(v) for k, v in sorted(d.items())
                                             if k not in ("rounds", "passes")}
    else:
        m["boundary_edges_sha256"] = sha256_of(result.boundary_edges)
        m["routed_segments"] = [[int(a), int(b), [int(v) for v in path]]
                                for a, b, path in result.routed_segments]
    return m


def _plain(v):
    """JSON-friendly copy of a report value (numbers, strings, short arrays)."""
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v)
    if v is None:
        return None
    if isinstance(v, np.ndarray):
        return sha256_of(v) if v.dtype.kind in "iub" else [float(x) for x in v.ravel()]
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in sorted(v.items())}
    return str(v)


def pinned_seed_source(kwargs):
    """The closed call's arguments with ``seeds="auto"`` spelled out as what it meant
    when the goldens were frozen.

    ``"auto"`` became the inside/outside labelling (issue 19); the frozen faces are
    those of the old meaning: `inside` given -> ``"explicit"``, else `normals` given
    -> ``"normals"``, else ``"persistence"`` (the same faces, not regenerated).
    """
    if kwargs.get("seeds", "auto") != "auto" or kwargs.get("regions") is not None:
        return kwargs
    if kwargs.get("inside") is not None:
        return dict(kwargs, seeds="explicit")
    return dict(kwargs, seeds="normals" if kwargs.get("normals") is not None else "persistence")


def run_case(case, arrays, backend):
    """Run every call of `case` on `backend`.

    Returns
    -------
    list of dict
        Per call either ``{"error": {"class", "message"}}`` or ``{"n_faces",
        "sorted_sha256", "oriented_sha256", "measures", "warnings"}`` plus the
        sorted triples under ``"triples"`` (not stored in the JSON).
    """
    init = decode_arguments(case.get("init", {}), arrays)
    points = arrays[case["cloud"]]
    out = []
    rec = None
    for call in case["calls"]:
        kwargs = decode_arguments(call.get("kwargs", {}), arrays)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", lexfilter.LexfilterWarning)
            try:
                if case["api"] == "reconstruct_closed":
                    r = lexfilter.reconstruct_closed(points, backend=backend, **init,
                                                     **pinned_seed_source(kwargs))
                elif case["api"] == "reconstruct_open":
                    r = lexfilter.reconstruct_open(points, backend=backend, **init, **kwargs)
                else:
                    if rec is None:
                        rec = lexfilter.Reconstructor(points, backend=backend, **init)
                    if call["method"] == "closed":
                        kwargs = pinned_seed_source(kwargs)
                    r = getattr(rec, call["method"])(**kwargs)
            except lexfilter.LexfilterError as exc:
                out.append({"error": {"class": type(exc).__name__, "message": str(exc)}})
                continue
        triples = sorted_triples(r.faces)
        out.append({"n_faces": int(r.faces.shape[0]), "sorted_sha256": sha256_of(triples),
                    "oriented_sha256": sha256_of(r.faces), "measures": _measures(r),
                    "warnings": sorted({str(w.message) for w in caught
                                        if issubclass(w.category, lexfilter.LexfilterWarning)}),
                    "triples": triples})
    return out


def load_golden():
    """``(cases, clouds, faces)``: the case list and the two array stores (dicts)."""
    with open(os.path.join(GOLDEN_DIR, "cases.json")) as fh:
        cases = json.load(fh)["cases"]
    clouds = {}
    for name in sorted(os.listdir(GOLDEN_DIR)):
        if name.startswith("clouds-") and name.endswith(".npz"):
            with np.load(os.path.join(GOLDEN_DIR, name)) as shard:
                clouds.update({k: shard[k] for k in shard.files})
    with np.load(os.path.join(GOLDEN_DIR, "faces.npz")) as store:
        faces = {k: store[k] for k in store.files}
    return cases, clouds, faces


def expected_results(case, backend):
    """The frozen per-call results of `case` on `backend`."""
    exp = case["expected"]
    return exp[backend] if backend in exp else exp["all"]
