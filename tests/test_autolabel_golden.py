"""Frozen outputs of the engine's inside/outside labelling (engine autolabel.hpp).

``tests/golden/autolabel.npz`` (written by ``tests/golden/make_autolabel_golden.py``
before the labelling was made faster) holds, for a few clouds of
``benchmarks/shapes.py`` and ``sample_data`` and a few non-default options,
the labels, seeds and confidences of every Delaunay tetrahedron. A faster
labelling must reproduce them bit for bit, on one thread and on two.
"""

import json
import os
import sys

import numpy as np
import pytest

from lexfilter import _engine

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "golden"))
import make_autolabel_golden as golden  # noqa: E402

DATA = np.load(golden.OUT)
CASES = json.loads(DATA["cases.json"].tobytes().decode())


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("case", CASES, ids=[c["id"] for c in CASES])
def test_labelling_reproduces_the_frozen_labels(case, threads):
    cid = case["id"]
    points = DATA[f"clouds/{case['cloud']}"]
    normals = DATA[f"{cid}/normals"].astype(np.float64) if case["normals"] else None
    tets, nbrs, lab = golden.run_case(_engine, points, normals, case["options"], threads)
    # a changed Delaunay makes the frozen labels meaningless: say so rather than compare
    assert golden.triangulation_sha256(tets, nbrs) == case["triangulation_sha256"], (
        f"{cid}: the engine's Delaunay triangulation of this cloud changed")
    assert np.array_equal(lab["labels"], DATA[f"{cid}/labels"])
    assert np.array_equal(lab["seed"], DATA[f"{cid}/seed"])
    confidence = DATA[f"{cid}/confidence"]
    assert lab["confidence"].dtype == confidence.dtype
    changed = np.flatnonzero(lab["confidence"].view(np.uint32) != confidence.view(np.uint32))
    assert changed.size == 0, (
        f"{changed.size} confidences differ, e.g. tetrahedron {changed[0]}: "
        f"{lab['confidence'][changed[0]]!r} against {confidence[changed[0]]!r}")
    assert {k: lab[k] for k in golden.STATS} == case["stats"]
