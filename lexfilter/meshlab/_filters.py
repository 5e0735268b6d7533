"""The PyMeshLab filters: MeshSet in, arrays to the pipelines, a new layer out.

This is the only place that turns a ``pymeshlab.Mesh`` into arrays and back.
"""

import numpy as np

from .._errors import BoundaryError, InvalidInputError, SeedError
from ..io._pickpoints import default_pp_path, read_pickpoints, split_seeds
from ._manifest import coerce_parameters, filter_spec

__all__ = ["apply_closed", "apply_open", "FILTERS"]


# a selection survives in a file only as PLY vertex flags; most "no selection" reports
# are a file saved without them
_SELECTION_HINT = (" (a file keeps the selection only as PLY vertex flags: tick Vert > Flags in "
                   "MeshLab's PLY export dialog, use meshlabserver -m vf, or "
                   "save_current_mesh(path, save_vertex_flag=True) in PyMeshLab)")


def _bbox_diagonal(points):
    return float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))


def resolve_length(value, points, auto):
    """An absperc parameter as an absolute length (0 means `auto`)."""
    kind, x = value
    if x < 0:
        raise BoundaryError(f"lengths must be non-negative, got {x}")
    if x == 0:
        return auto
    return x * _bbox_diagonal(points) / 100.0 if kind == "percentage" else x


def _pp_file(params, ms, loaded_from):
    path = params["ppfile"]
    if not path:
        if not loaded_from:
            raise SeedError("`ppfile` is empty: give the path of the PickPoints file (the "
                            "command line defaults to '<scan>_picked_points.pp')")
        path = default_pp_path(loaded_from)
    return read_pickpoints(path)


def _current_mesh(ms, filter_name):
    """The current layer of `ms`, or a clear error when the MeshSet is empty."""
    if ms.mesh_number() == 0:
        raise InvalidInputError(
            f"{filter_name}: the MeshSet has no layer; load a point cloud first "
            f"(ms.load_new_mesh(path))")
    return ms.current_mesh()


def _new_layer(ms, points, faces, name):
    import pymeshlab

    mesh = pymeshlab.Mesh(vertex_matrix=np.ascontiguousarray(points, dtype=np.float64),
                          face_matrix=np.ascontiguousarray(faces, dtype=np.int32))
    ms.add_mesh(mesh, mesh_name=name, set_as_current=True)


def apply_closed(ms, params, *, loaded_from=None, progress=None):
    """Run the closed reconstruction on the current mesh of `ms`; add a layer.

    `progress(stage, seconds)`: see :class:`~lexfilter.Reconstructor`.
    """
    from ..reconstruction._reconstructor import Reconstructor

    m = _current_mesh(ms, "Lexicographic closed reconstruction")
    label = m.label()
    points = np.asarray(m.vertex_matrix(), dtype=np.float64)
    source = params["seedsource"]
    kwargs = dict(min_persistence=params["minpersistence"], make_manifold=params["makemanifold"],
                  insert_skipped_points=params["insertskippedpoints"],
                  min_point_share=params["minpointshare"])
    cloud = points
    keep = None
    if source == "selection":
        sel = np.asarray(m.vertex_selection_array(), dtype=bool)
        if not sel.any():
            raise SeedError(f"seedsource='selection' but layer {label!r} has no selected vertex; "
                            f"select the seed markers first{_SELECTION_HINT}")
        keep = np.flatnonzero(~sel)
        cloud = points[keep]
        side = {params["selectionside"]: points[sel]}
        kwargs.update(inside=side.get("inside"), outside=side.get("outside"))
    elif source == "selectedpart":
        from ..reconstruction._selection import selected_part_seed

        sel = np.asarray(m.vertex_selection_array(), dtype=bool)
        if not sel.any():
            raise SeedError(f"seedsource='selectedpart' but layer {label!r} has no selected "
                            f"vertex; select a part of the object first{_SELECTION_HINT}")
        seed = selected_part_seed(points, sel)[None, :]
        if params["selectionside"] == "inside":
            kwargs.update(inside=seed)
        else:
            kwargs.update(outside=seed)
    elif source == "pickpoints":
        inside, outside = split_seeds(_pp_file(params, ms, loaded_from))
        if inside.shape[0] == 0:
            raise SeedError("the PickPoints file has no inside point (every name starts with "
                            "'out'); name at least one point otherwise")
        kwargs.update(inside=inside, outside=outside)
    elif source == "normals":
        nrm = np.asarray(m.vertex_normal_matrix(), dtype=np.float64)
        if nrm.shape != points.shape or not np.any(np.abs(nrm) > 0):
            raise SeedError(f"seedsource='normals' but layer {label!r} has no vertex normals; "
                            f"compute them (compute_normal_for_point_clouds) first")
        kwargs.update(normals=nrm, seeds="normals")
    elif source == "persistence":
        kwargs.update(seeds="persistence")
    # else automatic: seeds="auto", the labelling with its fallbacks (as with outside
    # markers only)
    rec = Reconstructor(cloud, backend=params["backend"], reuse=False,  # one reconstruction
                        progress=progress)
    result = rec.closed(**kwargs)
    faces = result.faces if keep is None else keep[result.faces]
    _new_layer(ms, points, faces, f"{label} lexicographic closed")
    out = result.measures()
    # the new layer also holds the seed markers left out of the triangulation
    out.update(vertices_number=int(points.shape[0]),
               unreferenced_vertices=int(points.shape[0]) - int(np.unique(faces).size))
    return out


def apply_open(ms, params, *, loaded_from=None, progress=None):
    """Run the open patch on the current mesh of `ms`; add a layer (`progress`: as for
    :func:`apply_closed`)."""
    from scipy.spatial import cKDTree

    from ..reconstruction._open import reconstruct_open

    m = _current_mesh(ms, "Lexicographic open patch")
    label = m.label()
    points = np.asarray(m.vertex_matrix(), dtype=np.float64)
    source = params["boundarysource"]
    snap = resolve_length(params["snapdistance"], points, 0.01 * _bbox_diagonal(points))

    def snapped(xyz, what):
        dist, idx = cKDTree(points).query(xyz)
        far = np.flatnonzero(dist > snap)
        if far.size:
            i = int(far[0])
            raise BoundaryError(
                f"{what} point {i} at {xyz[i].tolist()} is {dist[i]:.4g} from the nearest cloud "
                f"vertex, farther than snapdistance={snap:.4g}; pick points on the cloud or "
                f"raise snapdistance")
        return idx

    if source == "selection":
        sel = np.flatnonzero(np.asarray(m.vertex_selection_array(), dtype=bool))
        if sel.size == 0:
            raise BoundaryError(f"boundarysource='selection' but layer {label!r} has no "
                                f"selected vertex; select the boundary vertices first"
                                f"{_SELECTION_HINT}")
        boundary = dict(boundary_vertices=sel)
    elif source == "selectedregion":
        region = np.asarray(m.vertex_selection_array(), dtype=bool)
        if not region.any():
            raise BoundaryError(f"boundarysource='selectedregion' but layer {label!r} has no "
                                f"selected vertex; select the patch region first"
                                f"{_SELECTION_HINT}")
        boundary = dict(region=region)
    elif source == "pickpoints":
        picked = _pp_file(params, ms, loaded_from)
        idx = snapped(picked.points, "PickPoints")
        boundary = dict(boundary=np.r_[idx, idx[:1]])  # picked in order, closed implicitly
    else:
        mid = params["boundarymesh"]
        if mid < 0 or not ms.mesh_id_exists(mid):
            raise BoundaryError(f"boundarysource='edgelayer' needs 'boundarymesh', the id of an "
                                f"existing layer (got {mid})")
        em = ms.mesh(mid)
        edges = np.asarray(em.edge_matrix(), dtype=np.int64)
        if edges.size == 0:
            raise BoundaryError(f"layer {mid} ({em.label()!r}) has no edges to use as boundary")
        idx = snapped(np.asarray(em.vertex_matrix(), dtype=np.float64), f"layer {mid}")
        boundary = dict(boundary_edges=idx[edges])
    radius = None
    if params["complex"] == "cech":
        radius = resolve_length(params["radius"], points, None)
    result = reconstruct_open(points, complex=params["complex"], radius=radius,
                              backend=params["backend"], progress=progress, **boundary)
    _new_layer(ms, points, result.faces, f"{label} lexicographic open")
    return result.measures()


FILTERS = {
    "generate_surface_reconstruction_lexicographic_closed": apply_closed,
    "generate_surface_reconstruction_lexicographic_open": apply_open,
}


def make_method(python_name):
    """A MeshSet method running one of our filters, like PyMeshLab's bound filters."""
    impl = FILTERS[python_name]
    spec = filter_spec(python_name)

    def method(self, **kwargs):
        params = coerce_parameters(spec, kwargs)
        return impl(self, params)

    method.__name__ = python_name
    method.__qualname__ = f"MeshSet.{python_name}"
    method.__doc__ = _docstring(spec)
    method._lexfilter = True
    return method


def _docstring(spec):
    lines = [spec["display_name"], "", spec["description"], "", "Parameters", "----------"]
    for p in spec["parameters"]:
        kind = p["type"] if p["type"] != "enum" else " | ".join(repr(v) for v in p["values"])
        lines += [f"{p['name']} : {kind}, default {p['default']!r}", f"    {p['description']}"]
    lines += ["", "Returns", "-------", "dict", f"    {spec['returns']}", "",
              f"Adds: {spec['adds']}", "", "References", "----------", "Cohen-Steiner, Lieutier, "
              "Vuillamy, Lexicographic optimal homologous chains and applications to point "
              "cloud triangulations, SoCG 2020."]
    return "\n".join(lines)
