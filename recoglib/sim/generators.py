"""Mesh generators: boxes, solids of revolution, extrusions, lofts, sweeps, and their registry.

Geometric generators are centred on the origin (boxes, cylinders, spheres) or built where their
parameters say (profiles, outlines, paths). Generators of concave solids (:func:`revolve` of a
cup profile, :func:`extrude` of a fork outline, :func:`sweep_tube` of a handle) fill
:attr:`~recoglib.sim.mesh.Mesh.hulls` with a decomposition that keeps the concavity: the profile
or outline is cut into convex polygons (:mod:`recoglib.sim.polygons`: ear clipping, then
Hertel-Mehlhorn merging) and each polygon is revolved over angular wedges or extruded. The
registry :data:`GENERATORS` maps a name to a generator so that a hashable
:class:`recoglib.sim.objects.MeshSpec` can be resolved to a mesh.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Sequence

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from recoglib import rng
from recoglib.sim.mesh import (
    Mesh,
    _count,
    _face_normals_area,
    _normalize_rows,
    _positive,
    _size3,
    _weld_ids,
    convex_hull_mesh,
    read_mesh_file,
    rotation_matrix,
    vertex_normals,
)
from recoglib.sim.polygons import (
    _check_polygon,
    _is_convex,
    convex_pieces,
    polygon_area,
    simplify_polygon,
    triangulate_polygon,
)

__all__ = [
    "GENERATORS",
    "box_mesh",
    "rounded_box",
    "chamfered_box",
    "revolve",
    "cylinder_mesh",
    "uv_sphere",
    "ico_sphere",
    "bumpy_sphere",
    "seamed_ball",
    "torus",
    "extrude",
    "loft",
    "sweep_tube",
    "handle",
    "register_generator",
]

_EPS = 1e-12

# ----------------------------------------------------------------------------------------------
# boxes
# ----------------------------------------------------------------------------------------------

# the six faces of the unit cube: (normal axis, normal sign, u axis, v axis) with u x v = normal
_CUBE_FACES = [(0, 1, 1, 2), (0, -1, 2, 1), (1, 1, 2, 0), (1, -1, 0, 2), (2, 1, 0, 1), (2, -1, 1, 0)]


def _cube_grid(coords: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Grid the surface of a box whose per-axis sample coordinates are ``coords`` (ascending).

    Returns vertices, faces, uv (3 x 2 atlas, one cell per face) and the index of the face each
    vertex belongs to. Faces are outward wound; vertices along box edges are duplicated.
    """
    verts, faces, uvs, owner = [], [], [], []
    offset = 0
    for k, (ax, sign, ua, va) in enumerate(_CUBE_FACES):
        cu, cv = np.asarray(coords[ua]), np.asarray(coords[va])
        U, V = np.meshgrid(cu, cv, indexing="ij")
        P = np.zeros(U.shape + (3,))
        P[..., ax] = coords[ax][-1] if sign > 0 else coords[ax][0]
        P[..., ua] = U
        P[..., va] = V
        nu, nv = U.shape
        idx = np.arange(nu * nv).reshape(nu, nv) + offset
        a, b, c, d = idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]
        # u x v is the outward normal for every face in _CUBE_FACES, so one winding fits all
        tris = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
        su = (U - cu[0]) / (cu[-1] - cu[0])
        sv = (V - cv[0]) / (cv[-1] - cv[0])
        col, row = k % 3, k // 3
        uv = np.stack([(col + su) / 3.0, (1 - row) * 0.5 + 0.5 * sv], -1).reshape(-1, 2)
        verts.append(P.reshape(-1, 3))
        faces.append(tris)
        uvs.append(uv)
        owner.append(np.full(nu * nv, k))
        offset += nu * nv
    return np.concatenate(verts), np.concatenate(faces), np.concatenate(uvs), np.concatenate(owner)


def box_mesh(size: Sequence[float]) -> Mesh:
    """A box of full extents ``size`` = (x, y, z) metres centred on the origin.

    24 vertices (each face has its own, for flat shading) and 12 triangles; the texture
    coordinates put the six faces in a 3 x 2 atlas.
    """
    s = _size3("box size", size) / 2
    verts, faces, uv, owner = _cube_grid([np.array([-s[i], s[i]]) for i in range(3)])
    normals = np.zeros_like(verts)
    ax = np.array([f[0] for f in _CUBE_FACES])[owner]
    sg = np.array([f[1] for f in _CUBE_FACES])[owner]
    normals[np.arange(len(verts)), ax] = sg
    return Mesh(verts, faces, uv, normals)


def rounded_box(size: Sequence[float], radius: float, segments: int = 6) -> Mesh:
    """A box of full extents ``size`` (metres, centred) whose edges and corners are rounded
    with ``radius`` metres; each quarter round is cut in ``segments`` steps.

    Built by gridding the box surface and pushing every point outside the inner box (shrunk by
    ``radius``) onto the sphere of ``radius`` around its nearest inner point. Normals are exact.
    Volume: ``a b c + 2 r (a b + b c + c a) + pi r^2 (a + b + c) + 4/3 pi r^3`` with a, b, c
    the inner extents.
    """
    size = _size3("rounded box size", size)
    radius = float(radius)
    segments = _count("segments", segments, 1)
    if not (np.isfinite(radius) and 0 <= radius < size.min() / 2):
        raise ValueError(
            f"rounded box radius must be in [0, {size.min() / 2:g}) for size {tuple(size)}, got {radius!r}"
        )
    if radius == 0:
        return box_mesh(size)
    inner = size / 2 - radius
    t = np.sin(np.linspace(0, np.pi / 2, segments + 1))[1:]  # steps of the round, excluding 0
    coords = []
    for a in inner:
        coords.append(np.concatenate([-(a + radius * t[::-1]), [-a, a], a + radius * t]))
    verts, faces, uv, _ = _cube_grid(coords)
    c = np.clip(verts, -inner, inner)
    d = verts - c
    n = _normalize_rows(d)
    return Mesh(c + radius * n, faces, uv, n)


def chamfered_box(size: Sequence[float], chamfer: float) -> Mesh:
    """A box of full extents ``size`` (metres, centred) with all edges and corners cut flat by
    ``chamfer`` metres (the length cut off each face along an edge).

    The solid is the convex hull of the 24 points where the chamfers meet the faces. Volume:
    ``x y z - 2 c^2 ((x - 2c) + (y - 2c) + (z - 2c)) - 20/3 c^3``.
    """
    size = _size3("chamfered box size", size)
    chamfer = float(chamfer)
    if not (np.isfinite(chamfer) and 0 < chamfer < size.min() / 2):
        raise ValueError(f"chamfer must be in (0, {size.min() / 2:g}) for size {tuple(size)}, got {chamfer!r}")
    h = size / 2
    signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1], indexing="ij")).reshape(3, -1).T
    pts = []
    for ax in range(3):
        p = np.tile(h - chamfer, (8, 1))
        p[:, ax] = h[ax]
        pts.append(signs * p)
    return convex_hull_mesh(np.concatenate(pts), flat=True)


# ----------------------------------------------------------------------------------------------
# profiles of revolution
# ----------------------------------------------------------------------------------------------


def _strip_breaks(turn: np.ndarray, crease_deg: float) -> np.ndarray:
    """Boolean per interior point: True where the polyline turns by more than ``crease_deg``."""
    return np.degrees(np.abs(turn)) > crease_deg


def _turn_angles(p: np.ndarray) -> np.ndarray:
    """Signed turning angle at each interior point of a 2-D polyline (K,) -> (K - 2,)."""
    d = np.diff(p, axis=0)
    a = np.arctan2(d[:, 1], d[:, 0])
    return (np.diff(a) + np.pi) % (2 * np.pi) - np.pi


def _segment_normals_2d(p: np.ndarray) -> np.ndarray:
    """Outward (right-hand) unit normals of the segments of a CCW 2-D polyline."""
    d = np.diff(p, axis=0)
    return _normalize_rows(np.stack([d[:, 1], -d[:, 0]], axis=1))


def revolve(
    profile: np.ndarray,
    segments: int = 64,
    crease_deg: float = 35.0,
    closed: bool = False,
    collision_wedges: int = 16,
    collision_tolerance: float = 0.001,
    collision: str = "pieces",
) -> Mesh:
    """Revolve a profile polyline of (r, z) points (metres) about the z axis into a solid.

    Parameters
    ----------
    profile : (K, 2) points (r, z), r >= 0. An open profile is closed by flat caps: if the
        first (last) point has r > 0 a disc joins it to the axis. Only the two end points may
        lie on the axis (they become poles, as at the tip of a cone or a sphere). With
        ``closed=True`` the profile is a loop that stays off the axis (a ring, a roll).
    segments : number of angular steps around the axis.
    crease_deg : the surface is shaded smooth across profile corners turning by less than this
        and gets a sharp edge (split vertices) at sharper corners.
    collision_wedges : for a non-convex profile, the number of angular wedges each convex piece
        of the profile is revolved over for the collision pieces.
    collision_tolerance : the profile is simplified (Douglas-Peucker, metres) before it is cut
        into convex pieces, which keeps the number of collision pieces small.
    collision : ``"pieces"`` (the decomposition above, for cups, bowls, rings) or ``"hull"``
        (one convex hull, enough for nearly convex bodies such as cans).

    Either orientation of the profile is accepted. Texture u runs once around (0 to 1), v along
    the profile by arc length.
    """
    segments = _count("segments", segments, 3)
    collision_wedges = _count("collision_wedges", collision_wedges, 3)
    if collision not in ("pieces", "hull"):
        raise ValueError(f"revolve collision must be 'pieces' or 'hull', got {collision!r}")
    tol = float(collision_tolerance) if collision == "pieces" else -1.0
    p = np.asarray(profile, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2:
        raise ValueError(f"profile must be a (K >= 2, 2) array of (r, z) points, got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("profile has non-finite coordinates")
    if np.any(p[:, 0] < 0):
        raise ValueError(f"profile radii must be >= 0, got minimum {p[:, 0].min():g}")
    if closed:
        if len(p) < 3 or np.any(p[:, 0] <= 0):
            raise ValueError("a closed profile needs at least 3 points, all with r > 0")
        _check_polygon(p, "closed profile")
        if polygon_area(p) < 0:
            p = p[::-1]
        loop = np.vstack([p, p[:1]])
        return _revolve_polyline(loop, segments, crease_deg, collision_wedges, True, tol)
    if np.any(p[1:-1, 0] == 0):
        raise ValueError("only the end points of a profile may lie on the axis (r = 0)")
    full = p
    if p[0, 0] > 0:
        full = np.vstack([[0.0, p[0, 1]], full])
    if p[-1, 0] > 0:
        full = np.vstack([full, [0.0, p[-1, 1]]])
    if len(full) < 3:
        raise ValueError("profile encloses no area")
    _check_polygon(full, "profile (closed along the axis)")
    if polygon_area(full) < 0:
        full = full[::-1]
    return _revolve_polyline(full, segments, crease_deg, collision_wedges, False, tol)


def _revolve_polyline(
    full: np.ndarray, segments: int, crease_deg: float, wedges: int, loop_closed: bool, tolerance: float
) -> Mesh:
    """Revolve a CCW (r, z) polyline; for ``loop_closed`` the last point repeats the first."""
    K = len(full)
    seg_n = _segment_normals_2d(full)
    turns = _turn_angles(full)
    if loop_closed:
        # turning at the first/last (same) point
        d0 = full[1] - full[0]
        d1 = full[-1] - full[-2]
        t0 = (math.atan2(d0[1], d0[0]) - math.atan2(d1[1], d1[0]) + np.pi) % (2 * np.pi) - np.pi
        breaks_all = np.concatenate([[abs(math.degrees(t0)) > crease_deg], _strip_breaks(turns, crease_deg), [False]])
    else:
        breaks_all = np.concatenate([[False], _strip_breaks(turns, crease_deg), [False]])
    # arc length for texture v
    seglen = np.linalg.norm(np.diff(full, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seglen)]) / seglen.sum()
    theta = np.linspace(0, 2 * np.pi, segments + 1)
    cos, sin = np.cos(theta), np.sin(theta)
    mid = 0.5 * (theta[:-1] + theta[1:])

    verts, norms, uvs, faces = [], [], [], []
    count = 0

    def add_ring(i: int, n2: np.ndarray) -> np.ndarray:
        nonlocal count
        r, z = full[i]
        if r == 0.0:
            P = np.stack([np.zeros(segments), np.zeros(segments), np.full(segments, z)], 1)
            N = np.stack([n2[0] * np.cos(mid), n2[0] * np.sin(mid), np.full(segments, n2[1])], 1)
            UV = np.stack([mid / (2 * np.pi), np.full(segments, s[i])], 1)
        else:
            P = np.stack([r * cos, r * sin, np.full(segments + 1, z)], 1)
            N = np.stack([n2[0] * cos, n2[0] * sin, np.full(segments + 1, n2[1])], 1)
            UV = np.stack([theta / (2 * np.pi), np.full(segments + 1, s[i])], 1)
        ids = np.arange(len(P)) + count
        count += len(P)
        verts.append(P)
        norms.append(N)
        uvs.append(UV)
        return ids

    # split the polyline into strips at creases; each strip has its own rings
    starts = [0] + [i for i in range(1, K - 1) if breaks_all[i]]
    ends = starts[1:] + [K - 1]
    for a, b in zip(starts, ends):
        seg_idx = np.arange(a, b)
        n_seg = seg_n[seg_idx]
        rings = []
        for i in range(a, b + 1):
            if loop_closed and not breaks_all[0] and i in (0, K - 1):
                n2 = seg_n[0] + seg_n[-1]  # smooth across the loop's start
                n2 = n2 / max(np.linalg.norm(n2), _EPS)
            elif i == a:
                n2 = n_seg[0]
            elif i == b:
                n2 = n_seg[-1]
            else:
                n2 = n_seg[i - a - 1] + n_seg[i - a]
                n2 = n2 / max(np.linalg.norm(n2), _EPS)
            rings.append(add_ring(i, n2))
        for k in range(len(rings) - 1):
            r0, r1 = rings[k], rings[k + 1]
            p0, p1 = full[a + k, 0] == 0, full[a + k + 1, 0] == 0
            if p0 and p1:
                continue
            if p0:
                faces.append(np.stack([r0, r1[1:], r1[:-1]], 1))
            elif p1:
                faces.append(np.stack([r0[:-1], r0[1:], r1], 1))
            else:
                q00, q01, q10, q11 = r0[:-1], r0[1:], r1[:-1], r1[1:]
                faces.append(np.stack([q00, q11, q10], 1))
                faces.append(np.stack([q00, q01, q11], 1))
    # the winding above is outward because the profile was made counter-clockwise
    mesh = Mesh(np.concatenate(verts), np.concatenate(faces), np.concatenate(uvs), np.concatenate(norms))
    poly = full[:-1] if loop_closed else full
    if tolerance < 0 or (_is_convex(poly) and not loop_closed):
        return mesh  # one hull around all vertices
    poly = simplify_polygon(poly, tolerance, keep_ends=not loop_closed)
    return Mesh(mesh.vertices, mesh.faces, mesh.uv, mesh.normals, hulls=_revolve_pieces(poly, segments, wedges))


def _revolve_pieces(poly: np.ndarray, segments: int, wedges: int) -> tuple[np.ndarray, ...]:
    """Convex collision pieces of the solid of revolution of the polygon ``poly`` (r, z)."""
    hulls = []
    per = max(1, int(math.ceil(segments / wedges)))
    full_theta = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    for piece in convex_pieces(poly):
        q = poly[piece]
        on_axis = np.count_nonzero(q[:, 0] == 0) >= 2
        if on_axis:
            mirrored = np.vstack([q, q * [-1, 1]])
            try:
                if (
                    abs(ConvexHull(mirrored).volume - 2 * abs(polygon_area(q)))
                    <= 1e-9 * max(abs(polygon_area(q)), _EPS) + 1e-15
                ):
                    pts = _revolve_points(q, full_theta)
                    hulls.append(_dedupe(pts))
                    continue
            except QhullError:
                pass
        for w in range(wedges):
            th = np.linspace(2 * np.pi * w / wedges, 2 * np.pi * (w + 1) / wedges, per + 1)
            hulls.append(_dedupe(_revolve_points(q, th)))
    return tuple(h for h in hulls if len(h) >= 4)


def _revolve_points(q: np.ndarray, theta: np.ndarray) -> np.ndarray:
    r, z = q[:, 0][:, None], q[:, 1][:, None]
    return np.stack([r * np.cos(theta), r * np.sin(theta), np.broadcast_to(z, (len(q), len(theta)))], -1).reshape(-1, 3)


def _dedupe(pts: np.ndarray) -> np.ndarray:
    ids = _weld_ids(pts, 1e-9)
    first = np.zeros(ids.max() + 1, dtype=np.int64)
    first[ids[::-1]] = np.arange(len(ids))[::-1]
    return pts[np.sort(first)]


def cylinder_mesh(radius: float, height: float, segments: int = 64) -> Mesh:
    """A closed cylinder of ``radius`` and ``height`` metres, axis z, centred on the origin."""
    radius = _positive("cylinder radius", radius)
    height = _positive("cylinder height", height)
    return revolve(np.array([[radius, -height / 2], [radius, height / 2]]), segments=segments)


def uv_sphere(radius: float, rings: int = 32, segments: int = 64) -> Mesh:
    """A sphere of ``radius`` metres centred on the origin, with ``rings`` latitude steps and
    ``segments`` longitude steps (poles on the z axis; texture u = longitude, v = latitude)."""
    radius = _positive("sphere radius", radius)
    rings = _count("rings", rings, 2)
    phi = np.linspace(-np.pi / 2, np.pi / 2, rings + 1)
    prof = np.stack([radius * np.cos(phi), radius * np.sin(phi)], 1)
    prof[0, 0] = prof[-1, 0] = 0.0
    m = revolve(prof, segments=segments, crease_deg=90.0)
    return Mesh(m.vertices, m.faces, m.uv, _normalize_rows(m.vertices), hulls=None)


_ICO_CACHE: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _icosphere_unit(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit icosphere vertices and faces after ``subdivisions`` midpoint splits."""
    if subdivisions in _ICO_CACHE:
        return _ICO_CACHE[subdivisions]
    t = (1 + 5**0.5) / 2
    v = np.array(
        [
            [-1, t, 0],
            [1, t, 0],
            [-1, -t, 0],
            [1, -t, 0],
            [0, -1, t],
            [0, 1, t],
            [0, -1, -t],
            [0, 1, -t],
            [t, 0, -1],
            [t, 0, 1],
            [-t, 0, -1],
            [-t, 0, 1],
        ],
        dtype=float,
    )
    f = np.array(
        [
            [0, 11, 5],
            [0, 5, 1],
            [0, 1, 7],
            [0, 7, 10],
            [0, 10, 11],
            [1, 5, 9],
            [5, 11, 4],
            [11, 10, 2],
            [10, 7, 6],
            [7, 1, 8],
            [3, 9, 4],
            [3, 4, 2],
            [3, 2, 6],
            [3, 6, 8],
            [3, 8, 9],
            [4, 9, 5],
            [2, 4, 11],
            [6, 2, 10],
            [8, 6, 7],
            [9, 8, 1],
        ],
        dtype=np.int64,
    )
    v = _normalize_rows(v)
    for _ in range(subdivisions):
        edges = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
        key = np.sort(edges, axis=1)
        uniq, inv = np.unique(key, axis=0, return_inverse=True)
        inv = inv.ravel()
        mids = _normalize_rows(0.5 * (v[uniq[:, 0]] + v[uniq[:, 1]]))
        m = inv.reshape(3, -1).T + len(v)  # midpoints of edges (01, 12, 20) per face
        a, b, c = f[:, 0], f[:, 1], f[:, 2]
        m01, m12, m20 = m[:, 0], m[:, 1], m[:, 2]
        f = np.concatenate(
            [
                np.stack([a, m01, m20], 1),
                np.stack([b, m12, m01], 1),
                np.stack([c, m20, m12], 1),
                np.stack([m01, m12, m20], 1),
            ]
        )
        v = np.concatenate([v, mids])
    _ICO_CACHE[subdivisions] = (v, f)
    return v, f


def _spherical_uv(unit: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Longitude/latitude texture coordinates for points on the unit sphere, splitting the
    vertices of faces that straddle the u = 0 / 1 seam. Returns (index map, uv, faces)."""
    u = (np.arctan2(unit[:, 1], unit[:, 0]) / (2 * np.pi)) % 1.0
    v = np.arcsin(np.clip(unit[:, 2], -1, 1)) / np.pi + 0.5
    fu = u[faces]
    wrap = (fu.max(axis=1) - fu.min(axis=1)) > 0.5
    src = np.arange(len(unit))
    uv = np.stack([u, v], 1)
    faces = faces.copy()
    if wrap.any():
        fw = faces[wrap]
        low = u[fw] < 0.5
        dup_src, dup_inv = np.unique(fw[low], return_inverse=True)
        new_ids = len(unit) + np.arange(len(dup_src))
        fw_new = fw.copy()
        fw_new[low] = new_ids[dup_inv.ravel()]
        faces[wrap] = fw_new
        src = np.concatenate([src, dup_src])
        uv = np.concatenate([uv, np.stack([u[dup_src] + 1.0, v[dup_src]], 1)])
    # at the poles u is arbitrary: each pole corner gets its own vertex with its face's mean u
    pole = np.abs(unit[src][:, 2]) > 1 - 1e-12
    pole_corner = pole[faces]
    if pole_corner.any():
        other = np.where(pole_corner, np.nan, uv[faces, 0])
        mean_u = np.nanmean(np.where(pole_corner.all(axis=1, keepdims=True), 0.0, other), axis=1)
        rows, cols = np.nonzero(pole_corner)
        old = faces[rows, cols]
        new_ids = len(src) + np.arange(len(rows))
        faces[rows, cols] = new_ids
        src = np.concatenate([src, src[old]])
        uv = np.concatenate([uv, np.stack([mean_u[rows], uv[old, 1]], 1)])
    return src, uv, faces


def ico_sphere(radius: float, subdivisions: int = 3) -> Mesh:
    """A geodesic sphere of ``radius`` metres centred on the origin: an icosahedron whose faces
    are split ``subdivisions`` times (20 * 4^s triangles), with longitude/latitude uv."""
    radius = _positive("sphere radius", radius)
    subdivisions = _count("subdivisions", subdivisions, 0)
    if subdivisions > 7:
        raise ValueError(f"subdivisions above 7 give over 300 000 triangles, got {subdivisions}")
    unit, faces = _icosphere_unit(subdivisions)
    src, uv, faces = _spherical_uv(unit, faces)
    n = unit[src]
    return Mesh(radius * n, faces, uv, n)


def _displaced_sphere(radius: float, subdivisions: int, offset: Callable[[np.ndarray], np.ndarray]) -> Mesh:
    """A sphere whose surface is moved radially by ``offset(unit_directions)`` metres."""
    unit, faces = _icosphere_unit(subdivisions)
    r = radius + offset(unit)
    if np.any(r <= 0.05 * radius):
        raise ValueError("displacement pushes the surface through the centre; reduce the amplitude")
    pts = unit * r[:, None]
    normals = vertex_normals(pts, faces)
    src, uv, faces2 = _spherical_uv(unit, faces)
    return Mesh(pts[src], faces2, uv, normals[src])


def bumpy_sphere(
    radius: float,
    amplitude: float,
    n_bumps: int,
    seed: int = 0,
    bump_width_deg: float | None = None,
    subdivisions: int = 4,
) -> Mesh:
    """A sphere of ``radius`` metres with ``n_bumps`` smooth bumps (or dimples, for a negative
    ``amplitude`` in metres) centred at directions drawn uniformly on the sphere from ``seed``.

    Each bump is a Gaussian in the angle from its centre with standard deviation
    ``bump_width_deg`` (default: a third of the mean spacing between bumps).
    """
    radius = _positive("sphere radius", radius)
    amplitude = float(amplitude)
    if not np.isfinite(amplitude) or abs(amplitude) >= 0.5 * radius:
        raise ValueError(
            f"bump amplitude must be finite with |amplitude| < radius / 2 = {radius / 2:g}, got {amplitude!r}"
        )
    n_bumps = _count("n_bumps", n_bumps, 0)
    subdivisions = _count("subdivisions", subdivisions, 1)
    if bump_width_deg is None:
        width = math.sqrt(4 * math.pi / max(n_bumps, 1)) / 3
    else:
        width = math.radians(_positive("bump width", bump_width_deg))
    g = rng(seed)
    centres = _normalize_rows(g.normal(size=(n_bumps, 3)))

    def offset(u: np.ndarray) -> np.ndarray:
        if n_bumps == 0:
            return np.zeros(len(u))
        ang = np.arccos(np.clip(u @ centres.T, -1, 1))
        return amplitude * np.exp(-0.5 * (ang / width) ** 2).sum(axis=1)

    return _displaced_sphere(radius, subdivisions, offset)


def _tennis_curve(n: int) -> np.ndarray:
    """Points on the classic tennis-ball seam (a closed curve splitting the sphere in two
    congruent halves), unit sphere."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    a, b = 0.75, 0.25  # the standard parametrisation with a + b = 1
    x = a * np.cos(t) + b * np.cos(3 * t)
    y = a * np.sin(t) - b * np.sin(3 * t)
    z = 2 * np.sqrt(a * b) * np.sin(2 * t)
    return _normalize_rows(np.stack([x, y, z], 1))


def seamed_ball(
    radius: float,
    groove_depth: float,
    groove_width: float,
    style: str = "tennis",
    n_seams: int = 3,
    subdivisions: int = 5,
) -> Mesh:
    """A ball of ``radius`` metres with grooved seams ``groove_depth`` deep and ``groove_width``
    wide (metres, the full width of the groove's cosine profile).

    ``style="tennis"``: one closed seam curve winding over the ball; ``style="meridians"``:
    ``n_seams`` great circles (the equator and meridians evenly spaced), as on a basketball
    or a beach ball.
    """
    radius = _positive("ball radius", radius)
    groove_depth = _positive("groove depth", groove_depth)
    groove_width = _positive("groove width", groove_width)
    if groove_depth >= 0.3 * radius:
        raise ValueError(f"groove depth must be below 0.3 * radius = {0.3 * radius:g}, got {groove_depth!r}")
    if groove_width >= radius:
        raise ValueError(f"groove width must be below the radius {radius:g}, got {groove_width!r}")
    if style not in ("tennis", "meridians"):
        raise ValueError(f"seam style must be 'tennis' or 'meridians', got {style!r}")
    n_seams = _count("n_seams", n_seams, 1)
    half = groove_width / radius / 2  # half width as an angle

    def offset(u: np.ndarray) -> np.ndarray:
        if style == "tennis":
            curve = _tennis_curve(480)
            ang = np.arccos(np.clip(u @ curve.T, -1, 1)).min(axis=1)
        else:
            normals = [np.array([0.0, 0.0, 1.0])]
            for k in range(n_seams - 1):
                phi = np.pi * k / max(n_seams - 1, 1)
                normals.append(np.array([np.cos(phi), np.sin(phi), 0.0]))
            N = np.stack(normals)
            ang = np.abs(np.arcsin(np.clip(u @ N.T, -1, 1))).min(axis=1)
        x = np.clip(ang / half, 0, 1)
        return -groove_depth * 0.5 * (1 + np.cos(np.pi * x))

    return _displaced_sphere(radius, subdivisions, offset)


def torus(major_radius: float, minor_radius: float, segments: int = 64, tube_segments: int = 24) -> Mesh:
    """A ring torus about the z axis centred on the origin (radii in metres)."""
    major_radius = _positive("torus major radius", major_radius)
    minor_radius = _positive("torus minor radius", minor_radius)
    if minor_radius >= major_radius:
        raise ValueError(f"torus minor radius must be below the major radius {major_radius:g}, got {minor_radius!r}")
    tube_segments = _count("tube_segments", tube_segments, 3)
    a = np.linspace(0, 2 * np.pi, tube_segments, endpoint=False)
    loop = np.stack([major_radius + minor_radius * np.cos(a), minor_radius * np.sin(a)], 1)
    return revolve(loop, segments=segments, closed=True, crease_deg=90.0)


# ----------------------------------------------------------------------------------------------
# extrusions, lofts and sweeps
# ----------------------------------------------------------------------------------------------


def extrude(polygon: np.ndarray, height: float, crease_deg: float = 35.0) -> Mesh:
    """Extrude a simple polygon (K, 2) in the xy plane (metres) from z = 0 to z = ``height``.

    The polygon may be convex or not and wound either way. The caps are ear-clipped; side
    walls are smooth across outline corners turning by less than ``crease_deg`` and sharp at
    the others. Collision pieces are the extruded convex parts of the outline.
    Texture coordinates map the caps by their x, y span and the walls by arc length.
    """
    p = _check_polygon(polygon, "extrusion outline")
    height = _positive("extrusion height", height)
    if polygon_area(p) < 0:
        p = p[::-1]
    K = len(p)
    tris = triangulate_polygon(p)
    lo, hi = p.min(axis=0), p.max(axis=0)
    span = np.where(hi - lo > _EPS, hi - lo, 1.0)
    cap_uv = (p - lo) / span
    bottom = np.column_stack([p, np.zeros(K)])
    top = np.column_stack([p, np.full(K, height)])
    verts = [bottom, top]
    normals = [np.tile([0.0, 0.0, -1.0], (K, 1)), np.tile([0.0, 0.0, 1.0], (K, 1))]
    uvs = [cap_uv * [0.5, 0.5], cap_uv * [0.5, 0.5] + [0.5, 0.0]]
    faces = [tris[:, ::-1], tris + K]
    count = 2 * K
    # side walls, split at creases
    loop = np.vstack([p, p[:1]])
    seg_n = _segment_normals_2d(loop)
    d_in = p - np.roll(p, 1, axis=0)
    d_out = np.roll(p, -1, axis=0) - p
    turn = np.arctan2(d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0], np.einsum("ij,ij->i", d_in, d_out))
    crease = np.degrees(np.abs(turn)) > crease_deg
    seglen = np.linalg.norm(d_out, axis=1)
    s = np.concatenate([[0.0], np.cumsum(seglen)]) / seglen.sum()
    # each vertex gets a normal per side: at a crease, the adjoining segment's own normal
    n_prev = np.roll(seg_n, 1, axis=0)  # segment ending at vertex i
    n_next = seg_n  # segment starting at vertex i
    smooth = _normalize_rows(n_prev + n_next)
    start_n = np.where(crease[:, None], n_next, smooth)  # normal used by the segment leaving i
    end_n = np.where(crease[:, None], n_prev, smooth)  # normal used by the segment arriving at i
    i0 = np.arange(K)
    i1 = (i0 + 1) % K
    # one quad per segment with its own four vertices
    A = np.column_stack([p[i0], np.zeros(K)])
    B = np.column_stack([p[i1], np.zeros(K)])
    C = np.column_stack([p[i1], np.full(K, height)])
    D = np.column_stack([p[i0], np.full(K, height)])
    verts.append(np.concatenate([A, B, C, D]))
    normals.append(
        np.concatenate(
            [
                np.column_stack([start_n[i0], np.zeros(K)]),
                np.column_stack([end_n[i1], np.zeros(K)]),
                np.column_stack([end_n[i1], np.zeros(K)]),
                np.column_stack([start_n[i0], np.zeros(K)]),
            ]
        )
    )
    su0, su1 = s[:-1], s[1:]
    uvs.append(
        np.concatenate(
            [
                np.column_stack([su0, np.full(K, 0.5)]),
                np.column_stack([su1, np.full(K, 0.5)]),
                np.column_stack([su1, np.ones(K)]),
                np.column_stack([su0, np.ones(K)]),
            ]
        )
    )
    a, b, c, d = (count + k * K + i0 for k in range(4))
    faces.append(np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)]))
    mesh = Mesh(np.concatenate(verts), np.concatenate(faces), np.concatenate(uvs), np.concatenate(normals))
    pieces = convex_pieces(p, tris)
    if len(pieces) == 1:
        return mesh
    hulls = tuple(
        np.concatenate([np.column_stack([p[q], np.zeros(len(q))]), np.column_stack([p[q], np.full(len(q), height)])])
        for q in pieces
    )
    return Mesh(mesh.vertices, mesh.faces, mesh.uv, mesh.normals, hulls=hulls)


def loft(rings: np.ndarray, caps: bool = True, hull_every: int = 2, closed: bool = False) -> Mesh:
    """A surface through a sequence of closed cross-section loops.

    Parameters
    ----------
    rings : (L, S, 3) array: L loops of S points each (metres). Corresponding points of
        consecutive loops are joined by quads. Either winding is accepted (the result is made
        outward facing); all loops must wind the same way.
    caps : close both ends with a flat fan from each end loop's centroid (the end loops should
        be star-shaped about it); cap vertices are separate, so the cap edge stays sharp.
    hull_every : number of consecutive loop gaps grouped into one convex collision piece.
    closed : join the last loop back to the first (a ring); ``caps`` is then ignored.

    Texture u runs around each loop (0 to 1, seam duplicated), v along the loops by index.
    Side normals are smooth (averaged across the u seam).
    """
    R = np.asarray(rings, dtype=float)
    if R.ndim != 3 or R.shape[2] != 3 or R.shape[0] < 2 or R.shape[1] < 3:
        raise ValueError(f"loft rings must be an (L >= 2, S >= 3, 3) array, got shape {R.shape}")
    if not np.all(np.isfinite(R)):
        raise ValueError("loft rings have non-finite coordinates")
    hull_every = _count("hull_every", hull_every, 1)
    if closed:
        R = np.concatenate([R, R[:1]])
    L, S, _ = R.shape
    grid = np.concatenate([R, R[:, :1]], axis=1)  # the u seam column
    side_v = grid.reshape(-1, 3)
    idx = np.arange(L * (S + 1)).reshape(L, S + 1)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, 1:], idx[1:, :-1]
    side_f = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    u = np.linspace(0, 1, S + 1)
    v = np.linspace(0, 1, L)
    side_uv = np.stack(np.meshgrid(u, v), -1).reshape(-1, 2)
    side_n = vertex_normals(side_v, side_f, weld=True)
    verts, faces, uvs, normals = [side_v], [side_f], [side_uv], [side_n]
    count = len(side_v)
    if caps and not closed:
        for end, sign in ((0, -1.0), (L - 1, 1.0)):
            loop = R[end]
            centre = loop.mean(axis=0)
            ids = count + np.arange(S)
            fan = np.stack([np.full(S, count + S), ids, np.roll(ids, -1)], 1)
            if sign < 0:
                fan = fan[:, ::-1]
            n = _face_normals_area(np.vstack([loop, centre]), fan - count).sum(axis=0)
            n = n / max(np.linalg.norm(n), _EPS)
            ang = np.linspace(0, 2 * np.pi, S, endpoint=False)
            verts.append(np.vstack([loop, centre]))
            faces.append(fan)
            uvs.append(np.vstack([np.stack([0.5 + 0.5 * np.cos(ang), 0.5 + 0.5 * np.sin(ang)], 1), [[0.5, 0.5]]]))
            normals.append(np.tile(n, (S + 1, 1)))
            count += S + 1
    allv = np.concatenate(verts)
    f = np.concatenate(faces)
    # drop triangles collapsed by loops of zero size (poles)
    ids = _weld_ids(allv, 1e-9)
    wf = ids[f]
    f = f[(wf[:, 0] != wf[:, 1]) & (wf[:, 1] != wf[:, 2]) & (wf[:, 0] != wf[:, 2])]
    mesh = Mesh(allv, f, np.concatenate(uvs), np.concatenate(normals))
    if mesh.volume < 0:
        mesh = mesh.flipped()
    hulls = []
    for k in range(0, L - 1, hull_every):
        pts = R[k : min(k + hull_every, L - 1) + 1].reshape(-1, 3)
        hulls.append(_dedupe(pts))
    hulls = [h for h in hulls if len(h) >= 4 and _spans_volume(h)]
    return Mesh(mesh.vertices, mesh.faces, mesh.uv, mesh.normals, hulls=tuple(hulls) if len(hulls) > 1 else None)


def _spans_volume(pts: np.ndarray) -> bool:
    c = pts - pts.mean(axis=0)
    sv = np.linalg.svd(c, compute_uv=False)
    return bool(sv[-1] > 1e-9 * max(sv[0], _EPS))


def _transport_frames(path: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tangents and rotation-minimising normal/binormal frames along a 3-D path (parallel
    transport of an initial normal; the loop runs over path samples, not mesh vertices)."""
    d = np.gradient(path, axis=0)
    T = _normalize_rows(d)
    ref = np.array([0.0, 0.0, 1.0]) if abs(T[0, 2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    N = np.zeros_like(T)
    N[0] = _normalize_rows((ref - T[0] * (ref @ T[0]))[None])[0]
    for i in range(1, len(T)):
        axis = np.cross(T[i - 1], T[i])
        sa = np.linalg.norm(axis)
        if sa < 1e-12:
            N[i] = N[i - 1]
        else:
            ang = math.atan2(sa, float(T[i - 1] @ T[i]))
            N[i] = rotation_matrix(axis, ang) @ N[i - 1]
        N[i] = _normalize_rows((N[i] - T[i] * (N[i] @ T[i]))[None])[0]
    B = np.cross(T, N)
    return T, N, B


def sweep_tube(
    path: np.ndarray,
    radius: float | np.ndarray,
    segments: int = 24,
    aspect: float | np.ndarray = 1.0,
    caps: bool = True,
    hull_every: int = 2,
    up: Sequence[float] | None = None,
) -> Mesh:
    """A tube swept along a 3-D ``path`` (P, 3), metres, with elliptical cross-sections.

    ``radius`` (scalar or (P,)) is the section's semi-axis along the frame normal and
    ``radius * aspect`` the one along the binormal. Frames are rotation minimising; ``up``
    fixes the first normal (default: the direction of world z away from the tangent).
    Both ends are closed with flat caps when ``caps``.
    """
    P = np.asarray(path, dtype=float)
    if P.ndim != 2 or P.shape[1] != 3 or len(P) < 2:
        raise ValueError(f"sweep path must be a (P >= 2, 3) array, got shape {P.shape}")
    if np.any(np.linalg.norm(np.diff(P, axis=0), axis=1) <= 1e-12):
        raise ValueError("sweep path has repeated consecutive points")
    segments = _count("segments", segments, 3)
    r = np.broadcast_to(np.asarray(radius, dtype=float), (len(P),))
    asp = np.broadcast_to(np.asarray(aspect, dtype=float), (len(P),))
    if np.any(r <= 0) or not np.all(np.isfinite(r)):
        raise ValueError(f"sweep radius must be positive, got minimum {r.min():g}")
    if np.any(asp <= 0) or not np.all(np.isfinite(asp)):
        raise ValueError(f"sweep aspect must be positive, got minimum {asp.min():g}")
    T, N, B = _transport_frames(P)
    if up is not None:
        upv = np.asarray(up, dtype=float)
        n0 = upv - T[0] * (upv @ T[0])
        if np.linalg.norm(n0) < 1e-9:
            raise ValueError(f"sweep 'up' must not be parallel to the path start, got {tuple(upv)}")
        n0 = n0 / np.linalg.norm(n0)
        ang = math.atan2(float(np.cross(N[0], n0) @ T[0]), float(N[0] @ n0))
        c, s = math.cos(ang), math.sin(ang)
        N, B = c * N + s * B, -s * N + c * B
    a = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    ring = np.cos(a)[None, :, None] * (r[:, None, None] * N[:, None, :]) + np.sin(a)[None, :, None] * (
        (r * asp)[:, None, None] * B[:, None, :]
    )
    return loft(P[:, None, :] + ring, caps=caps, hull_every=hull_every)


def handle(
    radius: float,
    tube_radius: float,
    span_deg: float = 180.0,
    aspect: float = 1.0,
    segments: int = 24,
    steps: int = 24,
) -> Mesh:
    """A torus segment: a tube of ``tube_radius`` (metres; ``aspect`` scales its width along y)
    bent on an arc of ``radius`` metres in the xz plane around the origin, spanning
    ``span_deg`` degrees symmetrically about +x. The ends are capped; mug and teapot handles
    are placed by moving it so its ends sink into the body wall.
    """
    radius = _positive("handle radius", radius)
    tube_radius = _positive("handle tube radius", tube_radius)
    if tube_radius >= radius:
        raise ValueError(f"handle tube radius must be below the arc radius {radius:g}, got {tube_radius!r}")
    if not 0 < span_deg <= 340:
        raise ValueError(f"handle span must be in (0, 340] degrees, got {span_deg!r}")
    steps = _count("steps", steps, 2)
    phi = np.radians(np.linspace(-span_deg / 2, span_deg / 2, steps + 1))
    path = np.stack([radius * np.cos(phi), np.zeros_like(phi), radius * np.sin(phi)], 1)
    # the first section's normal points away from the arc centre (in the xz plane), so the
    # binormal, which carries ``aspect``, is along y all the way
    up = (math.cos(phi[0]), 0.0, math.sin(phi[0]))
    return sweep_tube(path, tube_radius, segments=segments, aspect=aspect, up=up)


# ----------------------------------------------------------------------------------------------
# registry
# ----------------------------------------------------------------------------------------------

GENERATORS: dict[str, Callable[..., Mesh]] = {}
"""Mesh generators by name; :class:`recoglib.sim.objects.MeshSpec` resolves through it."""


def register_generator(name: str) -> Callable[[Callable[..., Mesh]], Callable[..., Mesh]]:
    """Decorator: register a Mesh generator under ``name`` (names are unique)."""

    def deco(fn: Callable[..., Mesh]) -> Callable[..., Mesh]:
        if name in GENERATORS and GENERATORS[name] is not fn:
            raise ValueError(f"a mesh generator named {name!r} is already registered")
        GENERATORS[name] = fn
        fn.takes_seed = "seed" in inspect.signature(fn).parameters  # type: ignore[attr-defined]
        return fn

    return deco


for _name, _fn in [
    ("box", box_mesh),
    ("rounded_box", rounded_box),
    ("chamfered_box", chamfered_box),
    ("cylinder", cylinder_mesh),
    ("uv_sphere", uv_sphere),
    ("ico_sphere", ico_sphere),
    ("bumpy_sphere", bumpy_sphere),
    ("seamed_ball", seamed_ball),
    ("torus", torus),
    ("revolve", revolve),
    ("extrude", extrude),
    ("sweep", sweep_tube),
    ("handle", handle),
    ("file", read_mesh_file),
]:
    register_generator(_name)(_fn)
