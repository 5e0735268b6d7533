"""Closed reconstruction on PyMeshLab's own sample meshes, with automatic seeds only.

Not a test. For each sample, the mesh's vertices (no faces, no normals) go to
``reconstruct_closed(points)`` with the default ``seeds="auto"``; printed:
points used, topology, the voids used as seeds, and what the optional
``make_manifold`` / ``insert_skipped_points`` clean-ups change. For the bunny, the
Hausdorff distance to the original ``bunny.obj`` both ways, through
PyMeshLab's ``get_hausdorff_distance`` (mean and max, as a fraction of the
bounding-box diagonal), and the share of our triangles that are triangles of
``bunny.obj``.

Usage::

    python benchmarks/quality_closed.py
"""

import os
import time
import warnings

import numpy as np
import pymeshlab

import lexfilter

SAMPLES = ["bunny.obj", "cow.obj", "bone.ply", "airplane.obj", os.path.join("rangemaps", "face000.ply")]


def sample_dir():
    return os.path.join(os.path.dirname(pymeshlab.__file__), "tests", "sample_meshes")


def main():
    print(f"PyMeshLab samples in {sample_dir()}; load average {os.getloadavg()}")
    for name in SAMPLES:
        ms = pymeshlab.MeshSet()
        ms.load_new_mesh(os.path.join(sample_dir(), name))
        m = ms.current_mesh()
        pts = np.array(m.vertex_matrix(), dtype=np.float64)
        t0 = time.perf_counter()
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                r = lexfilter.reconstruct_closed(pts)
        except lexfilter.LexfilterError as exc:
            print(f"{name}: {pts.shape[0]} points -> {type(exc).__name__}: {exc}")
            continue
        dt = time.perf_counter() - t0
        t = r.topology
        print(f"{name}: {pts.shape[0]} points, {dt:.1f} s, backend {r.info.backend}: "
              f"{t.n_faces} faces, points used {100 * r.info.point_share:.2f}%, "
              f"watertight={t.watertight}, manifold={t.manifold} (nm edges {t.nonmanifold_edges}, "
              f"nm vertices {t.nonmanifold_vertices}), components={t.components}, "
              f"genus={t.genus}, chi={t.euler_characteristic}")
        print(f"    seeds: {r.seeds.message}")
        for w in caught:
            print(f"    warning: {w.message}")
        if t.nonmanifold_edges or t.nonmanifold_vertices:
            rm = lexfilter.reconstruct_closed(pts, make_manifold=True)
            print(f"    make_manifold=True: manifold={rm.topology.manifold}, genus={rm.topology.genus}, "
                  f"points used {100 * rm.info.point_share:.2f}%, repair {rm.info.repair}")
        if r.info.point_share < 0.99:
            with warnings.catch_warnings():  # the same warnings as the first call, shown above
                warnings.simplefilter("ignore")
                ri = lexfilter.reconstruct_closed(pts, insert_skipped_points=True)
            ti = ri.topology
            print(f"    insert_skipped_points=True: points used {100 * ri.info.point_share:.2f}%, "
                  f"watertight={ti.watertight}, manifold={ti.manifold}, chi={ti.euler_characteristic}, "
                  f"{ri.info.insertion}")
        if name == "bunny.obj":
            orig = np.sort(np.array(m.face_matrix()), axis=1)
            ours = np.sort(r.faces, axis=1)
            same = len({tuple(f) for f in ours} & {tuple(f) for f in orig})
            print(f"    triangles identical to bunny.obj: {same} of {len(ours)} "
                  f"({100 * same / len(ours):.1f}%; bunny.obj has {len(orig)})")
            ms.add_mesh(pymeshlab.Mesh(vertex_matrix=pts, face_matrix=r.faces), "lexicographic")
            diag = ms.mesh(0).bounding_box().diagonal()
            for a, b, label in [(1, 0, "ours -> bunny.obj"), (0, 1, "bunny.obj -> ours")]:
                h = ms.get_hausdorff_distance(sampledmesh=a, targetmesh=b, samplevert=False,
                                              sampleface=True, samplenum=200000)
                print(f"    Hausdorff {label}: mean {h['mean'] / diag:.2e}, "
                      f"max {h['max'] / diag:.2e} of the bbox diagonal ({diag:.4g})")


if __name__ == "__main__":
    main()
