"""Reconstruction methods of the report, each run in a fresh child process.

Parent side: :func:`run_in_child` writes the cloud to a job directory, starts
``python3 benchmarks/_methods.py JOBDIR``, waits with ``os.wait4`` (so the
child's own ``ru_maxrss`` and CPU time are known even when it segfaults) and
kills it at the time cap. Child side: :func:`_child_main` imports only what
its method needs, records ``VmHWM`` after loading the input (the baseline of
an interpreter with that method's modules), runs the method and writes
``out.npz`` (vertices, faces) and ``result.json``.

Outcomes: ``ok``, ``no_faces`` (ran, returned an empty mesh), ``error``
(Python exception, message kept), ``crash`` (killed by a signal, e.g.
SIGSEGV), ``timeout`` (killed at the cap).
"""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

# name -> (label, family, needs normals, interpolating, one-line description)
METHODS = {
    "lexfilter": ("lexfilter closed", "lexfilter", False, True,
                  "reconstruct_closed, seeds='auto' (the engine's inside/outside labelling since "
                  "issue 19), backend='auto' (CGAL Delaunay)"),
    "lexfilter_open": ("lexfilter open patch", "lexfilter", False, True,
                       "reconstruct_open with an automatic loop (36 sectors, 85th radius "
                       "percentile); open scans only"),
    "lexfilter_labelled": ("lexfilter closed, prototype labelling", "lexfilter", False, True,
                           "reconstruct_closed with explicit seeds from the prototype "
                           "inside/outside labelling (benchmarks/_autoseeds_proto.py, issue 19)"),
    "ml_poisson": ("MeshLab Screened Poisson", "PyMeshLab", True, False,
                   "generate_surface_reconstruction_screened_poisson, defaults (depth 8)"),
    "ml_bpa": ("MeshLab Ball Pivoting", "PyMeshLab", False, True,
               "generate_surface_reconstruction_ball_pivoting, defaults (auto radius)"),
    "ml_alpha_wrap": ("MeshLab Alpha Wrap", "PyMeshLab", False, False,
                      "generate_alpha_wrap, defaults (alpha 2%, offset 0.1% of diagonal)"),
    "ml_vcg": ("MeshLab VCG", "PyMeshLab", True, False,
               "generate_surface_reconstruction_vcg, defaults (voxel 1%)"),
    "cgal_afsr": ("CGAL Advancing Front", "cgal", False, True,
                  "advancing_front_surface_reconstruction, defaults (radius_ratio_bound 5, "
                  "beta 0.52)"),
    "cgal_alpha_wrap": ("CGAL alpha_wrap_3", "cgal", False, False,
                        "alpha_wrap_3 on the points, alpha 2% and offset 0.1% of the bounding-box "
                        "diagonal (MeshLab's defaults)"),
}


# --------------------------------------------------------------------------- child side

def _vm_hwm_kb():
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def _diag(p):
    return float(np.linalg.norm(p.max(axis=0) - p.min(axis=0)))


def auto_loop(points, sectors=36, q=0.85):
    """Closed boundary loop for an open scan: in `sectors` angular sectors around
    the centroid (in the PCA plane), the vertex at radius percentile `q`."""
    c = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - c, full_matrices=False)
    uv = (points - c) @ vt[:2].T
    ang = np.arctan2(uv[:, 1], uv[:, 0])
    rad = np.linalg.norm(uv, axis=1)
    sector = ((ang + np.pi) / (2 * np.pi) * sectors).astype(int) % sectors
    loop = []
    for s in range(sectors):
        members = np.flatnonzero(sector == s)
        if members.size == 0:
            continue
        r = np.quantile(rad[members], q)
        loop.append(int(members[np.argmin(np.abs(rad[members] - r))]))
    return np.r_[loop, loop[0]].astype(np.int64)


def _m_lexfilter(p, params, job):
    import lexfilter
    r = lexfilter.reconstruct_closed(p, **params)
    return p, r.faces, dict(r.info.timings), {
        "backend": r.info.backend, "seeds": r.seeds.message, "seed_source": r.seeds.source,
        "n_tetrahedra": r.info.n_tetrahedra}


def _m_lexfilter_open(p, params, job):
    import lexfilter
    loop = auto_loop(p)
    r = lexfilter.reconstruct_open(p, loop, **params)
    return p, r.faces, dict(r.info.timings), {
        "backend": r.info.backend, "loop_vertices": int(loop.size - 1),
        "routed_segments": len(r.routed_segments)}


def _m_lexfilter_labelled(p, params, job):
    from _autoseeds_proto import reconstruct_labelled
    r, report = reconstruct_labelled(p, **params)
    return p, r.faces, dict(r.info.timings, labelling=report["seconds"]), {
        "backend": r.info.backend, "seeds": r.seeds.message, "labelling": report}


def _meshset(p):
    import pymeshlab
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=np.ascontiguousarray(p, dtype=np.float64)))
    return ms


def _ml_generic(filter_name, normals):
    def run(p, params, job):
        stages = {}
        ms = _meshset(p)
        if normals:
            t0 = time.perf_counter()
            ms.compute_normal_for_point_clouds()
            stages["normals"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        getattr(ms, filter_name)(**params)
        stages["reconstruction"] = time.perf_counter() - t0
        m = ms.current_mesh()
        return (np.array(m.vertex_matrix(), dtype=np.float64),
                np.array(m.face_matrix(), dtype=np.int64).reshape(-1, 3), stages,
                {"meshes_in_set": ms.mesh_number()})
    return run


def _m_cgal_afsr(p, params, job):
    from CGAL.CGAL_Advancing_front_surface_reconstruction import \
        advancing_front_surface_reconstruction
    from CGAL.CGAL_Kernel import Point_3
    from CGAL.CGAL_Point_set_3 import Point_set_3
    stages = {}
    t0 = time.perf_counter()
    ps = Point_set_3()
    ps.reserve(p.shape[0])
    for x, y, z in p.tolist():
        ps.insert(Point_3(x, y, z))
    stages["convert"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    out = []
    args = [params[k] for k in ("radius_ratio_bound", "beta") if k in params]
    advancing_front_surface_reconstruction(ps, out, *args)
    stages["reconstruction"] = time.perf_counter() - t0
    return p, np.asarray(out, dtype=np.int64).reshape(-1, 3), stages, {}


def read_off(path):
    with open(path) as fh:
        tokens = []
        for line in fh:
            line = line.split("#", 1)[0].strip()
            if line:
                tokens.append(line)
    head = tokens[0].split()
    if head[0] != "OFF":
        raise ValueError(f"not an OFF file: {path}")
    rest = head[1:] if len(head) > 1 else tokens[1].split()
    start = 1 if len(head) > 1 else 2
    nv, nf = int(rest[0]), int(rest[1])
    v = np.array([list(map(float, t.split()[:3])) for t in tokens[start:start + nv]]).reshape(-1, 3)
    faces = []
    for t in tokens[start + nv:start + nv + nf]:
        ids = list(map(int, t.split()))
        k = ids[0]
        poly = ids[1:1 + k]
        for i in range(1, k - 1):  # fan-triangulate polygons (the wrap is triangular)
            faces.append((poly[0], poly[i], poly[i + 1]))
    return v, np.asarray(faces, dtype=np.int64).reshape(-1, 3)


def _m_cgal_alpha_wrap(p, params, job):
    from CGAL import CGAL_Alpha_wrap_3
    from CGAL.CGAL_Kernel import Point_3
    from CGAL.CGAL_Polyhedron_3 import Polyhedron_3
    stages = {}
    d = _diag(p)
    alpha = params.get("relative_alpha", 0.02) * d
    offset = params.get("relative_offset", 0.001) * d
    t0 = time.perf_counter()
    pts = CGAL_Alpha_wrap_3.Point_3_Vector()
    pts.reserve(p.shape[0])
    for x, y, z in p.tolist():
        pts.append(Point_3(x, y, z))
    stages["convert"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    q = Polyhedron_3()
    CGAL_Alpha_wrap_3.alpha_wrap_3(pts, alpha, offset, q)
    stages["reconstruction"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    path = os.path.join(job, "wrap.off")
    q.write_to_file(path)
    v, f = read_off(path)
    os.remove(path)
    stages["export"] = time.perf_counter() - t0
    return v, f, stages, {"alpha": alpha, "offset": offset}


RUNNERS = {
    "lexfilter": _m_lexfilter,
    "lexfilter_open": _m_lexfilter_open,
    "lexfilter_labelled": _m_lexfilter_labelled,
    "ml_poisson": _ml_generic("generate_surface_reconstruction_screened_poisson", True),
    "ml_bpa": _ml_generic("generate_surface_reconstruction_ball_pivoting", False),
    "ml_alpha_wrap": _ml_generic("generate_alpha_wrap", False),
    "ml_vcg": _ml_generic("generate_surface_reconstruction_vcg", True),
    "cgal_afsr": _m_cgal_afsr,
    "cgal_alpha_wrap": _m_cgal_alpha_wrap,
}

_PRELOAD = {"lexfilter": ["lexfilter"], "PyMeshLab": ["pymeshlab"],
            "cgal": ["CGAL.CGAL_Kernel", "CGAL.CGAL_Point_set_3", "CGAL.CGAL_Polyhedron_3",
                     "CGAL.CGAL_Advancing_front_surface_reconstruction",
                     "CGAL.CGAL_Alpha_wrap_3"]}


def _child_main(job):
    import importlib
    import traceback
    with open(os.path.join(job, "job.json")) as fh:
        spec = json.load(fh)
    method = spec["method"]
    for mod in _PRELOAD[METHODS[method][1]]:
        importlib.import_module(mod)
    p = np.load(os.path.join(job, "input.npy"))
    res = {}
    res["baseline_rss_kb"] = _vm_hwm_kb()
    t0 = time.perf_counter()
    try:
        v, f, stages, notes = RUNNERS[method](p, spec.get("params", {}), job)
    except Exception as exc:  # the error is a row of the report
        res.update(ok=False, seconds=time.perf_counter() - t0,
                   error=f"{type(exc).__name__}: {str(exc).splitlines()[0][:300] if str(exc) else ''}",
                   traceback=traceback.format_exc()[-2000:])
        with open(os.path.join(job, "result.json"), "w") as fh:
            json.dump(res, fh)
        return 3
    res.update(ok=True, seconds=time.perf_counter() - t0, stages=stages, notes=notes,
               peak_rss_kb_self=_vm_hwm_kb())
    np.savez(os.path.join(job, "out.npz"), vertices=np.asarray(v, dtype=np.float64),
             faces=np.asarray(f, dtype=np.int64))
    with open(os.path.join(job, "result.json"), "w") as fh:
        json.dump(res, fh)
    return 0


# --------------------------------------------------------------------------- parent side

def run_in_child(method, points, jobdir, params=None, timeout=300.0):
    """Run `method` on `points` in a fresh interpreter. Returns a dict with
    status, seconds (method only, measured in the child), wall (child lifetime,
    with interpreter start and imports), cpu (user+sys of the child),
    peak_rss_mb (the child's ru_maxrss), baseline_rss_mb, and on success
    vertices/faces."""
    os.makedirs(jobdir, exist_ok=True)
    for name in ("out.npz", "result.json"):
        try:
            os.remove(os.path.join(jobdir, name))
        except FileNotFoundError:
            pass
    np.save(os.path.join(jobdir, "input.npy"), np.ascontiguousarray(points, dtype=np.float64))
    with open(os.path.join(jobdir, "job.json"), "w") as fh:
        json.dump({"method": method, "params": params or {}}, fh)
    env = dict(os.environ)
    env["PYTHONPATH"] = ROOT + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env.setdefault("PYTHONFAULTHANDLER", "1")
    # passive OpenMP waits: with the default spin-wait, PyMeshLab's Poisson (threads=2)
    # ran 5x slower on this shared, oversubscribed 2-core machine
    env.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    out = open(os.path.join(jobdir, "stdout.txt"), "wb")
    err = open(os.path.join(jobdir, "stderr.txt"), "wb")
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, os.path.abspath(__file__), jobdir],
                            stdout=out, stderr=err, cwd=jobdir, env=env,
                            start_new_session=True)
    timed_out = False
    hwm = 0  # VmHWM polled from /proc: ru_maxrss of a child starts at the parent's RSS
    status_path = f"/proc/{proc.pid}/status"
    while True:
        hwm = max(hwm, _hwm_of(status_path))
        pid, status, ru = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            break
        if time.perf_counter() - t0 > timeout:
            timed_out = True
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            pid, status, ru = os.wait4(proc.pid, 0)
            break
        time.sleep(0.02)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)  # reaped by wait4
    out.close()
    err.close()
    res = {}
    rp = os.path.join(jobdir, "result.json")
    if os.path.exists(rp):
        with open(rp) as fh:
            res = json.load(fh)
    hwm = max(hwm, res.get("peak_rss_kb_self") or 0)
    r = {"method": method, "wall": wall, "cpu": ru.ru_utime + ru.ru_stime,
         "peak_rss_mb": hwm / 1024.0, "ru_maxrss_mb": ru.ru_maxrss / 1024.0,
         "returncode": proc.returncode}
    if res.get("baseline_rss_kb"):
        r["baseline_rss_mb"] = res["baseline_rss_kb"] / 1024.0
    r["seconds"] = res.get("seconds")
    r["stages"] = res.get("stages", {})
    r["notes"] = res.get("notes", {})
    if timed_out:
        r.update(status="timeout", reason=f"killed after {timeout:.0f} s", seconds=None)
    elif proc.returncode < 0:
        sig = -proc.returncode
        try:
            name = signal.Signals(sig).name
        except ValueError:
            name = str(sig)
        r.update(status="crash", reason=f"killed by {name}", seconds=None)
    elif not res.get("ok"):
        r.update(status="error", reason=res.get("error") or
                 f"exit code {proc.returncode}: " + _tail(os.path.join(jobdir, "stderr.txt")))
    else:
        with np.load(os.path.join(jobdir, "out.npz")) as z:
            r["vertices"], r["faces"] = z["vertices"], z["faces"]
        if r["faces"].shape[0] == 0:
            r.update(status="no_faces", reason="returned a mesh with 0 faces"
                     + (f" ({r['vertices'].shape[0]} vertices)" if r["vertices"].size else ""))
        else:
            r["status"] = "ok"
    return r


def _hwm_of(path):
    try:
        with open(path) as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return 0


def _tail(path, n=200):
    try:
        with open(path, "rb") as fh:
            return fh.read()[-n:].decode("utf-8", "replace").strip().replace("\n", " | ")
    except OSError:
        return ""


if __name__ == "__main__":
    sys.exit(_child_main(sys.argv[1]))
