"""The triangle mesh of the scene objects: the data structure, its physics and mesh files.

A :class:`Mesh` is a closed triangle surface in metres: ``vertices`` (N, 3), ``faces`` (M, 3)
counter-clockwise seen from outside, optional per-vertex texture coordinates ``uv`` (N, 2) and
normals. Texture seams are made by duplicating vertices, so the index topology of a textured
mesh is open along its seams; :attr:`Mesh.is_watertight` therefore welds coincident positions
before it checks that every edge is shared by exactly two consistently oriented faces.

Physics of the enclosed solid (uniform density) come from the divergence theorem: each face and
the origin span a signed tetrahedron, and the volume, first and second moments are sums over
these tetrahedra (:meth:`Mesh.inertia`). A mesh whose winding is reversed (:meth:`Mesh.flipped`)
counts as negative material, so ``compose([outer, inner.flipped()])`` is a hollow shell whose
volume is the wall's.

Collision geometry is a list of convex pieces, ``Mesh.hulls``: point sets whose convex hulls
together cover the solid. ``None`` means one hull around all vertices, which is exact for convex
objects. The generators of :mod:`recoglib.sim.generators` fill it for concave solids.

Files: :meth:`Mesh.to_obj` / :meth:`Mesh.from_obj` write and read Wavefront OBJ;
:func:`read_mesh_file` reads a user's mesh files -- OBJ with its MTL and texture images, STL, PLY,
glTF/GLB (trimesh reads all but plain OBJ and STL) -- with a scale to metres (one factor or three),
joins several files or a file's several parts into one object, and gives errors that name the file
(and the line). **Textures of a user's file** reach the rendered images through one **atlas**:
each part (an OBJ material, a glTF node, a file of several) gets one padded cell of one image
(:func:`mesh_file_atlas`), its image in it (tiled up to :data:`MAX_UV_REPEATS` times when its
texture coordinates repeat) or its colour filling it, and the mesh's uv are moved into the cells.
So the object stays one pybullet visual shape with one texture (TinyRenderer draws one texture per
shape), and the atlas's cell borders replicate their edges so that no part samples its neighbour.
A material's colour is used only for a part without an image (an image is drawn as it is), and a
PLY's vertex or face colours are averaged per part. Converted files and atlases are
:mod:`recoglib.cache` entries keyed by the bytes of the files (:func:`mesh_file_digest`).
"""

from __future__ import annotations

import base64
import functools
import hashlib
import itertools
import json
import logging
import math
import os
import tempfile
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import ConvexHull, QhullError

from recoglib.cache import cached, save_npz
from recoglib.paths import cache_dir, inside
from recoglib.validation import ArgumentTypeError, positive

__all__ = [
    "atomic_write_bytes",
    "vertex_normals",
    "Mesh",
    "read_mesh_file",
    "ATLAS_MAX_SIZE",
    "MAX_UV_REPEATS",
    "MESH_FILE_TYPES",
    "MeshFileContent",
    "load_mesh_file",
    "mesh_file_atlas",
    "mesh_file_digest",
    "mesh_file_sources",
    "png_bytes",
    "compose",
    "rotation_matrix",
    "convex_hull_mesh",
]

_EPS = 1e-12

# ----------------------------------------------------------------------------------------------
# small helpers
# ----------------------------------------------------------------------------------------------


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically: a temporary file in the same folder, then a rename.

    Two processes writing the same cached file never see a half-written one; the last rename
    wins, and since cached files are deterministic both write the same bytes.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def _positive(name: str, value: float) -> float:
    """``value`` as a positive finite float (:func:`recoglib.validation.positive`; numpy arrays of one
    number accepted)."""
    return positive(name, float(value) if np.ndim(value) == 0 and not isinstance(value, (bool, str)) else value)


def _count(name: str, value: int, minimum: int) -> int:
    if isinstance(value, bool) or int(value) != value or int(value) < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _size3(name: str, size: Sequence[float]) -> np.ndarray:
    arr = np.asarray(size, dtype=float)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError(f"{name} must be three positive extents (x, y, z) in metres, got {tuple(np.ravel(size))}")
    return arr


def _normalize_rows(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > _EPS, n, 1.0)


def _weld_ids(vertices: np.ndarray, tol: float) -> np.ndarray:
    """Return, for each vertex, the id of its position class (positions equal within ``tol``)."""
    if len(vertices) == 0:
        return np.zeros(0, dtype=np.int64)
    scale = max(float(np.abs(vertices).max()), 1.0)
    keys = np.round(vertices / (tol * scale)).astype(np.int64)
    _, ids = np.unique(keys, axis=0, return_inverse=True)
    return ids.ravel()


def _face_normals_area(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unnormalised face normals; their length is twice the face area."""
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    return np.cross(b - a, c - a)


def vertex_normals(vertices: np.ndarray, faces: np.ndarray, weld: bool = False) -> np.ndarray:
    """Area-weighted vertex normals (N, 3), unit length.

    With ``weld=False`` only faces using the same vertex index contribute, so duplicated
    vertices keep sharp creases; with ``weld=True`` faces touching the same *position*
    contribute, which smooths across texture seams.
    """
    fn = _face_normals_area(vertices, faces)
    if weld:
        ids = _weld_ids(vertices, 1e-9)
        acc = np.zeros((ids.max() + 1 if len(ids) else 0, 3))
        np.add.at(acc, ids[faces].ravel(), np.repeat(fn, 3, axis=0))
        out = acc[ids]
    else:
        out = np.zeros_like(vertices)
        np.add.at(out, faces.ravel(), np.repeat(fn, 3, axis=0))
    return _normalize_rows(out)


# ----------------------------------------------------------------------------------------------
# the Mesh
# ----------------------------------------------------------------------------------------------


def _readonly(a: np.ndarray | None) -> np.ndarray | None:
    if a is None:
        return None
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Mesh:
    """A closed triangle surface with optional texture coordinates and collision pieces.

    Parameters
    ----------
    vertices : (N, 3) float array, metres.
    faces : (M, 3) int array of vertex indices, counter-clockwise seen from outside.
    uv : optional (N, 2) texture coordinates in [0, 1] (v up), one per vertex.
    normals : optional (N, 3) unit vertex normals; computed from the faces when absent.
    parts : optional (M,) int label of the part each face belongs to (see :func:`compose`).
    hulls : optional tuple of (K, 3) point arrays whose convex hulls cover the solid; ``None``
        means the convex hull of all vertices.

    The arrays are stored as read-only copies, so a mesh can be cached and shared safely.
    """

    vertices: np.ndarray
    faces: np.ndarray
    uv: np.ndarray | None = None
    normals: np.ndarray | None = None
    parts: np.ndarray | None = None
    hulls: tuple[np.ndarray, ...] | None = field(default=None)

    def __post_init__(self) -> None:
        v = np.asarray(self.vertices, dtype=np.float64)
        f = np.asarray(self.faces)
        if v.ndim != 2 or v.shape[1] != 3 or len(v) == 0:
            raise ValueError(f"mesh vertices must be a non-empty (N, 3) array, got shape {v.shape}")
        if not np.all(np.isfinite(v)):
            raise ValueError(f"mesh vertices must be finite, got {int((~np.isfinite(v)).sum())} non-finite values")
        if f.ndim != 2 or f.shape[1] != 3 or len(f) == 0:
            raise ValueError(f"mesh faces must be a non-empty (M, 3) array, got shape {f.shape}")
        if not np.issubdtype(f.dtype, np.integer):
            if not np.all(np.equal(np.mod(f, 1), 0)):
                raise ValueError("mesh faces must hold integer vertex indices")
        f = f.astype(np.int64)
        if f.min() < 0 or f.max() >= len(v):
            raise ValueError(f"mesh face indices must lie in [0, {len(v) - 1}], got range [{f.min()}, {f.max()}]")
        object.__setattr__(self, "vertices", _readonly(v))
        object.__setattr__(self, "faces", _readonly(f))
        self._check_attributes(len(v), len(f))

    def _check_attributes(self, n_vertices: int, n_faces: int) -> None:
        """The optional per-vertex (uv, normals), per-face (parts) and collision (hulls) arrays:
        shapes and finiteness checked, stored read-only."""
        if self.uv is not None:
            uv = np.asarray(self.uv, dtype=np.float64)
            if uv.shape != (n_vertices, 2) or not np.all(np.isfinite(uv)):
                raise ValueError(f"mesh uv must be a finite ({n_vertices}, 2) array, got shape {uv.shape}")
            object.__setattr__(self, "uv", _readonly(uv))
        if self.normals is not None:
            n = np.asarray(self.normals, dtype=np.float64)
            if n.shape != (n_vertices, 3) or not np.all(np.isfinite(n)):
                raise ValueError(f"mesh normals must be a finite ({n_vertices}, 3) array, got shape {n.shape}")
            object.__setattr__(self, "normals", _readonly(_normalize_rows(n)))
        if self.parts is not None:
            p = np.asarray(self.parts)
            if p.shape != (n_faces,) or not np.issubdtype(p.dtype, np.integer) or p.min() < 0:
                raise ValueError(f"mesh parts must be ({n_faces},) non-negative ints, got shape {p.shape}")
            object.__setattr__(self, "parts", _readonly(p.astype(np.int64)))
        if self.hulls is not None:
            hulls = []
            for k, h in enumerate(self.hulls):
                h = np.asarray(h, dtype=np.float64)
                if h.ndim != 2 or h.shape[1] != 3 or len(h) < 4 or not np.all(np.isfinite(h)):
                    raise ValueError(f"mesh hull {k} must be a finite (K>=4, 3) point array, got shape {h.shape}")
                hulls.append(_readonly(h))
            object.__setattr__(self, "hulls", tuple(hulls))

    # -- sizes -------------------------------------------------------------------------------

    @property
    def n_vertices(self) -> int:
        """Number of vertices."""
        return len(self.vertices)

    @property
    def n_faces(self) -> int:
        """Number of triangles."""
        return len(self.faces)

    @property
    def n_parts(self) -> int:
        """Number of parts (1 unless the mesh came from :func:`compose`)."""
        return 1 if self.parts is None else int(self.parts.max()) + 1

    @functools.cached_property
    def bounds(self) -> np.ndarray:
        """(2, 3) array: the minimum and maximum corner of the axis-aligned bounding box."""
        b = np.stack([self.vertices.min(axis=0), self.vertices.max(axis=0)])
        b.setflags(write=False)
        return b

    @property
    def extents(self) -> np.ndarray:
        """Full axis-aligned extents (x, y, z) in metres."""
        return self.bounds[1] - self.bounds[0]

    @functools.cached_property
    def area(self) -> float:
        """Surface area in square metres."""
        return float(0.5 * np.linalg.norm(_face_normals_area(self.vertices, self.faces), axis=1).sum())

    # -- solid moments -----------------------------------------------------------------------

    @functools.cached_property
    def _moments(self) -> tuple[float, np.ndarray, np.ndarray]:
        """Volume, first moment (3,) and second moment matrix (3, 3) of the enclosed solid.

        Computed about the bounding-box centre (for numerical conditioning) and shifted back
        by the caller. Each face (a, b, c) with the reference point spans a tetrahedron of
        signed volume det[a b c] / 6; its second moment is det / 120 * (sum p p^T + s s^T)
        with s = a + b + c.
        """
        o = 0.5 * (self.bounds[0] + self.bounds[1])
        v = self.vertices - o
        a, b, c = (v[self.faces[:, k]] for k in range(3))
        det = np.einsum("ij,ij->i", a, np.cross(b, c))
        vol = det.sum() / 6.0
        s = a + b + c
        first = (det[:, None] * s).sum(axis=0) / 24.0
        second = (
            np.einsum("i,ij,ik->jk", det, a, a)
            + np.einsum("i,ij,ik->jk", det, b, b)
            + np.einsum("i,ij,ik->jk", det, c, c)
            + np.einsum("i,ij,ik->jk", det, s, s)
        ) / 120.0
        return float(vol), first, second

    @property
    def volume(self) -> float:
        """Signed volume of the enclosed solid in cubic metres (positive for outward winding)."""
        return self._moments[0]

    @functools.cached_property
    def boundary_edges(self) -> int:
        """Number of open edges: after welding coincident positions (texture seams), the edges not
        closed by a face running the other way.

        An edge ``a -> b`` used ``k`` times and ``b -> a`` used ``l`` times leaves ``|k - l|`` open
        sides; their sum is 0 for every closed, consistently oriented surface, also for meshes
        joined from several closed parts that touch (:func:`compose`). A mesh with a face
        missing has the three edges of that hole open (fewer if its neighbours are missing too).
        """
        ids = _weld_ids(self.vertices, 1e-9)
        f = ids[self.faces]
        src, dst = f.ravel(), np.roll(f, -1, axis=1).ravel()
        keep = src != dst
        src, dst = src[keep], dst[keep]
        lo, hi = np.minimum(src, dst), np.maximum(src, dst)
        n = int(ids.max()) + 1
        code = lo * n + hi
        sign = np.where(src < dst, 1, -1)
        uniq, inverse = np.unique(code, return_inverse=True)
        balance = np.bincount(inverse.ravel(), weights=sign, minlength=len(uniq))
        return int(np.abs(balance).sum())

    def require_closed(self, what: str = "mesh") -> None:
        """ValueError when the surface is open (:attr:`boundary_edges` > 0): the volume, mass,
        centre of mass and inertia of an open surface are those of the solid with its holes
        covered by the origin's cones, not the object's. ``what`` names the mesh in the message."""
        open_edges = self.boundary_edges
        if open_edges:
            raise ValueError(
                f"{what} is not a closed surface: {open_edges} boundary edges (faces missing), so it "
                "has no volume, mass or inertia; close its holes (or export it as a closed solid)"
            )

    def _require_volume(self) -> float:
        self.require_closed()
        vol = self.volume
        if not vol > 0:
            raise ValueError(f"mesh encloses no positive volume (got {vol:.3e} m^3): it is open, flat or inside out")
        return vol

    @property
    def centroid(self) -> np.ndarray:
        """Centre of mass of the enclosed solid (uniform density), metres."""
        vol = self._require_volume()
        o = 0.5 * (self.bounds[0] + self.bounds[1])
        return o + self._moments[1] / vol

    def inertia(self, mass: float) -> np.ndarray:
        """Inertia tensor (3, 3), kg m^2, of the solid of ``mass`` kg about its centroid.

        The axes are the mesh's own axes; see :meth:`principal_inertia` for the diagonal form.
        """
        mass = _positive("mass", mass)
        vol = self._require_volume()
        _, first, second = self._moments
        c = first / vol
        cov = second - vol * np.outer(c, c)
        tensor = (mass / vol) * (np.trace(cov) * np.eye(3) - cov)
        return 0.5 * (tensor + tensor.T)

    def principal_inertia(self, mass: float) -> tuple[np.ndarray, np.ndarray]:
        """Principal moments (3,) and axes (3, 3 rotation, columns) of :meth:`inertia`.

        The axes are ordered and signed to stay as close as possible to the mesh's own axes, so
        a tensor that is already diagonal gives the identity rotation exactly.
        """
        tensor = self.inertia(mass)
        scale = np.abs(tensor).max()
        off = np.abs(tensor - np.diag(np.diag(tensor))).max()
        if off <= 1e-9 * scale:
            return np.diag(tensor).copy(), np.eye(3)
        w, vecs = np.linalg.eigh(tensor)
        # order the eigenvectors so that each stays closest to one of the mesh's own axes
        best = max(itertools.permutations(range(3)), key=lambda pm: sum(abs(vecs[i, pm[i]]) for i in range(3)))
        order = np.asarray(best)
        rot = vecs[:, order]
        rot = rot * np.where(np.diag(rot) < 0, -1.0, 1.0)
        if np.linalg.det(rot) < 0:
            k = int(np.argmin(np.abs(np.diag(rot))))
            rot[:, k] = -rot[:, k]
        return w[order], rot

    # -- topology ----------------------------------------------------------------------------

    @functools.cached_property
    def is_watertight(self) -> bool:
        """True when, after welding coincident positions, every directed edge appears once and
        its reverse appears once (a closed, consistently oriented surface)."""
        ids = _weld_ids(self.vertices, 1e-9)
        f = ids[self.faces]
        if np.any((f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 0] == f[:, 2])):
            return False
        n = int(ids.max()) + 1
        src = f.ravel()
        dst = np.roll(f, -1, axis=1).ravel()
        code = src * n + dst
        uniq, counts = np.unique(code, return_counts=True)
        if np.any(counts != 1):
            return False
        rev = dst * n + src
        return bool(np.all(np.isin(rev, uniq, assume_unique=False)))

    @functools.cached_property
    def vertex_normals(self) -> np.ndarray:
        """The stored normals, or area-weighted normals over faces sharing each vertex index."""
        if self.normals is not None:
            return self.normals
        return vertex_normals(self.vertices, self.faces)

    # -- transforms --------------------------------------------------------------------------

    def transformed(self, T: np.ndarray) -> Mesh:
        """The mesh moved by a 4 x 4 homogeneous transform (rotation, translation, scaling).

        A transform that mirrors (negative determinant) also reverses the winding so the
        surface stays outward facing. Normals follow the inverse transpose.
        """
        T = np.asarray(T, dtype=float)
        if T.shape == (3, 4):
            T = np.vstack([T, [0.0, 0.0, 0.0, 1.0]])
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise ValueError(f"transform must be a finite 4 x 4 (or 3 x 4) matrix, got shape {T.shape}")
        if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0]):
            raise ValueError(f"transform must be affine (last row 0 0 0 1), got {T[3].tolist()}")
        A, t = T[:3, :3], T[:3, 3]
        det = float(np.linalg.det(A))
        if abs(det) < 1e-15:
            raise ValueError(f"transform must be invertible, got determinant {det:.3e}")
        verts = self.vertices @ A.T + t
        faces = self.faces[:, ::-1] if det < 0 else self.faces
        normals = None
        if self.normals is not None:
            normals = self.normals @ np.linalg.inv(A)  # (A^-T n) as rows
        hulls = None if self.hulls is None else tuple(h @ A.T + t for h in self.hulls)
        return Mesh(verts, faces, self.uv, normals, self.parts, hulls)

    def translated(self, offset: Sequence[float]) -> Mesh:
        """The mesh shifted by ``offset`` (metres)."""
        T = np.eye(4)
        T[:3, 3] = np.asarray(offset, dtype=float)
        return self.transformed(T)

    def scaled(self, factors: float | Sequence[float]) -> Mesh:
        """The mesh scaled about the origin by one factor or three (x, y, z)."""
        f = np.broadcast_to(np.asarray(factors, dtype=float), (3,))
        if np.any(f == 0) or not np.all(np.isfinite(f)):
            raise ValueError(f"scale factors must be finite and non-zero, got {tuple(f)}")
        return self.transformed(np.diag([*f, 1.0]))

    def rotated(self, axis: Sequence[float], angle_rad: float) -> Mesh:
        """The mesh rotated by ``angle_rad`` radians about ``axis`` through the origin."""
        T = np.eye(4)
        T[:3, :3] = rotation_matrix(axis, angle_rad)
        return self.transformed(T)

    def flipped(self) -> Mesh:
        """The same surface with reversed winding: it encloses negative volume (a cavity)."""
        normals = None if self.normals is None else -self.normals
        return Mesh(self.vertices, self.faces[:, ::-1], self.uv, normals, self.parts, self.hulls)

    # -- collision pieces --------------------------------------------------------------------

    def hull_points(self) -> tuple[np.ndarray, ...]:
        """The point sets of the convex collision pieces (all vertices when ``hulls`` is None)."""
        return self.hulls if self.hulls is not None else (self.vertices,)

    def hull_meshes(self) -> list[Mesh]:
        """The convex collision pieces as closed meshes (convex hulls of :meth:`hull_points`)."""
        return [convex_hull_mesh(h, flat=False) for h in self.hull_points()]

    # -- files -------------------------------------------------------------------------------

    def content_digest(self) -> str:
        """A hash (hex, 24 characters) of the mesh's arrays: vertices, faces, texture coordinates
        and collision pieces, so that a cached file made from an edited generator is not served."""
        h = hashlib.sha256()
        for arr in (self.vertices, self.faces, self.uv, *(self.hulls or ())):
            if arr is not None:
                h.update(str(arr.shape).encode())
                h.update(np.ascontiguousarray(arr).tobytes())
        return h.hexdigest()[:24]

    def obj_text(self, parts: bool = False, name: str | None = None) -> str:
        """The mesh as Wavefront OBJ text (v, vt, vn, f v/vt/vn; 1-based indices).

        Numbers are printed with fixed formats, so the same mesh always gives the same text.
        With ``parts=True`` each part gets an ``o part_<k>`` group (faces only; the vertex list
        is shared).
        """
        n = self.n_vertices
        out = [f"# recoglib mesh: {n} vertices, {self.n_faces} faces\n"]
        if name:
            out.append(f"# name: {name}\n")
        out.append(("v %.10g %.10g %.10g\n" * n) % tuple(self.vertices.ravel()))
        has_uv = self.uv is not None
        if has_uv:
            out.append(("vt %.8g %.8g\n" * n) % tuple(self.uv.ravel()))
        normals = self.vertex_normals
        out.append(("vn %.7g %.7g %.7g\n" * n) % tuple(normals.ravel()))
        fi = self.faces + 1
        if has_uv:
            fmt = "f %d/%d/%d %d/%d/%d %d/%d/%d\n"
            corners = np.repeat(fi, 3, axis=1)
        else:
            fmt = "f %d//%d %d//%d %d//%d\n"
            corners = np.repeat(fi, 2, axis=1)
        if parts and self.parts is not None:
            for k in range(self.n_parts):
                sel = corners[self.parts == k]
                out.append(f"o part_{k}\n")
                out.append((fmt * len(sel)) % tuple(sel.ravel()))
        else:
            out.append((fmt * len(corners)) % tuple(corners.ravel()))
        return "".join(out)

    def to_obj(self, path: str | os.PathLike, parts: bool = False, name: str | None = None) -> Path:
        """Write the mesh as an OBJ file (atomically) and return its path; see :meth:`obj_text`."""
        return atomic_write_bytes(path, self.obj_text(parts=parts, name=name).encode("ascii"))

    @classmethod
    def from_obj(cls, path: str | os.PathLike) -> Mesh:
        """Read a Wavefront OBJ file (v, vt, vn, f with any of v, v/vt, v//vn, v/vt/vn corners).

        Polygons are fan-triangulated. Each distinct (v, vt, vn) corner becomes one vertex, so a
        file written by :meth:`to_obj` reads back with the same vertex order. ``o``/``g``
        groups become parts.
        """
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"OBJ file not found: {path}")
        lines = path.read_text(encoding="ascii", errors="replace").splitlines()
        numbered = [(i + 1, ln.split()) for i, ln in enumerate(lines)]
        numbered = [(i, t) for i, t in numbered if t and not t[0].startswith("#")]
        tokens = [t for _, t in numbered]
        v = _obj_records(path, numbered, "v", 3)
        vt = _obj_records(path, numbered, "vt", 2)
        vn = _obj_records(path, numbered, "vn", 3)
        if len(v) == 0:
            raise ValueError(f"OBJ file {path} has no vertices")
        # parts: a new part starts at each o/g line that follows some faces
        kinds = [t[0] for t in tokens]
        is_face = np.array([k == "f" for k in kinds])
        is_group = np.array([k in ("o", "g") for k in kinds])
        if not is_face.any():
            raise ValueError(f"OBJ file {path} has no faces")
        faces_before = np.cumsum(is_face)
        group_starts = is_group & (faces_before > 0)
        part_of_line = np.cumsum(group_starts)
        face_tokens = [t[1:] for t in tokens if t[0] == "f"]
        ncorner = np.array([len(t) for t in face_tokens])
        if np.any(ncorner < 3):
            line = [i for i, t in numbered if t[0] == "f"][int(np.flatnonzero(ncorner < 3)[0])]
            raise ValueError(f"OBJ file {path}, line {line}: a face has fewer than 3 corners")
        flat = [c for t in face_tokens for c in t]
        nfield = flat[0].replace("//", "/0/").count("/") + 1
        text = " ".join(flat).replace("//", "/0/").replace("/", " ")
        try:
            cor = np.array(text.split(), dtype=np.int64)
        except ValueError:
            line = next(i for i, t in numbered if t[0] == "f" and not _int_corners(t[1:]))
            raise ValueError(
                f"OBJ file {path}, line {line}: face indices are not integers: {lines[line - 1]!r}"
            ) from None
        if cor.size != len(flat) * nfield:
            line = next(
                i
                for i, t in numbered
                if t[0] == "f" and any(c.replace("//", "/0/").count("/") + 1 != nfield for c in t[1:])
            )
            raise ValueError(
                f"OBJ file {path}, line {line}: face corners mix formats (v, v/vt, v//vn, v/vt/vn): {lines[line - 1]!r}"
            )
        cor = cor.reshape(-1, nfield)
        cor = np.hstack([cor, np.zeros((len(cor), 3 - nfield), dtype=np.int64)])
        # fan-triangulate polygons: (k - 2) triangles (0, j, j + 1) per face of k corners
        ntri = ncorner - 2
        base = np.repeat(np.cumsum(ncorner) - ncorner, ntri)
        j = np.arange(ntri.sum()) - np.repeat(np.cumsum(ntri) - ntri, ntri) + 1
        tri_src = np.stack([base, base + j, base + j + 1], 1).ravel()
        face_part = np.repeat(part_of_line[is_face], ntri)
        sizes = np.array([len(v), len(vt), len(vn)])
        # 1-based, negative counts from the end, 0 = absent
        cor = np.where(cor > 0, cor - 1, np.where(cor < 0, sizes[None, :] + cor, -1))
        bad = np.flatnonzero(np.any(cor[:, :1] < 0, axis=1) | np.any(cor >= sizes[None, :], axis=1))
        if bad.size:
            corner_line = np.repeat([i for i, t in numbered if t[0] == "f"], ncorner)
            line = int(corner_line[bad[0]])
            raise ValueError(
                f"OBJ file {path}, line {line}: face index out of range ({len(v)} vertices, "
                f"{len(vt)} texture coordinates, {len(vn)} normals): {lines[line - 1]!r}"
            )
        uniq, inverse = np.unique(cor, axis=0, return_inverse=True)
        inverse = inverse.ravel()
        # unique corners sort by vertex index first, so files written by to_obj keep their numbering
        faces = inverse[tri_src].reshape(-1, 3)
        verts = v[uniq[:, 0]]
        uv = vt[uniq[:, 1]] if len(vt) and np.all(uniq[:, 1] >= 0) else None
        normals = vn[uniq[:, 2]] if len(vn) and np.all(uniq[:, 2] >= 0) else None
        parts = None
        if face_part.max() > face_part.min():
            _, parts = np.unique(face_part, return_inverse=True)
            parts = parts.ravel()
        return cls(verts, faces, uv, normals, parts)


def _obj_records(path: Path, numbered, kind: str, n: int) -> np.ndarray:
    """The ``kind`` records (``v``, ``vt``, ``vn``) of an OBJ file as an (K, n) float array; a
    malformed record raises ValueError naming the file and the line."""
    rows = [(i, t[1:]) for i, t in numbered if t[0] == kind]
    try:
        arr = np.array([r[:n] for _, r in rows], dtype=float).reshape(-1, n)
        if any(len(r) < n for _, r in rows) or not np.all(np.isfinite(arr)):
            raise ValueError
    except ValueError:
        for i, r in rows:
            try:
                ok = len(r) >= n and all(math.isfinite(float(x)) for x in r[:n])
            except ValueError:
                ok = False
            if not ok:
                raise ValueError(
                    f"OBJ file {path}, line {i}: a {kind!r} record needs {n} finite numbers, "
                    f"got {' '.join([kind, *r])!r}"
                ) from None
        raise
    return arr


def _int_corners(corners) -> bool:
    """Whether every face corner (``v``, ``v/vt``, ``v//vn``, ``v/vt/vn``) is made of integers."""
    try:
        [int(x) for c in corners for x in c.replace("//", "/0/").split("/")]
    except ValueError:
        return False
    return True


def _read_stl(path: Path) -> Mesh:
    """Triangles of an STL file (binary or ASCII), coincident corners welded into shared vertices."""
    data = path.read_bytes()
    n = int.from_bytes(data[80:84], "little") if len(data) >= 84 else -1
    if n >= 0 and len(data) == 84 + 50 * n:
        rec = np.frombuffer(
            data, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]), count=n, offset=84
        )
        tri = rec["v"].astype(np.float64)
    else:
        text = data.decode("ascii", errors="replace").splitlines()
        if not text or not text[0].lstrip().lower().startswith("solid"):
            raise ValueError(
                f"STL file {path} is neither binary STL (size {len(data)} bytes does not match its "
                f"triangle count) nor ASCII STL (it does not start with 'solid')"
            )
        pts = []
        for i, line in enumerate(text, 1):
            t = line.split()
            if t and t[0].lower() == "vertex":
                try:
                    pts.append([float(x) for x in t[1:4]])
                    if len(t) < 4:
                        raise ValueError
                except ValueError:
                    raise ValueError(
                        f"STL file {path}, line {i}: a vertex needs 3 numbers, got {line.strip()!r}"
                    ) from None
        if len(pts) % 3:
            raise ValueError(f"STL file {path}: {len(pts)} vertices do not make whole triangles")
        tri = np.asarray(pts, dtype=np.float64).reshape(-1, 3, 3)
    if len(tri) == 0:
        raise ValueError(f"STL file {path} has no triangles")
    if not np.all(np.isfinite(tri)):
        raise ValueError(f"STL file {path} has vertices that are not finite numbers")
    flat = tri.reshape(-1, 3)
    ids = _weld_ids(flat, 1e-9 * max(1.0, float(np.abs(flat).max())))
    first = np.zeros(ids.max() + 1, dtype=np.int64)
    first[ids[::-1]] = np.arange(len(ids))[::-1]
    return Mesh(flat[first], ids.reshape(-1, 3))


# ----------------------------------------------------------------------------------------------
# composition
# ----------------------------------------------------------------------------------------------


def compose(meshes: Iterable[Mesh]) -> Mesh:
    """Join meshes into one multi-part mesh (face labels in ``parts``, collision pieces joined).

    The parts are concatenated, not fused: volume, centroid and inertia sum the parts' signed
    integrals, which is exact for parts that do not overlap (and for cavities added as
    :meth:`Mesh.flipped` surfaces inside a solid) and counts an overlap twice otherwise.
    Generators keep overlaps to thin embedded joints (a handle's ends inside a cup wall), so the
    excess is a fraction of a percent. Texture coordinates are kept only if every part has them;
    a part that has none is mapped to u = v = 0.
    """
    meshes = list(meshes)
    if not meshes:
        raise ValueError("compose needs at least one mesh, got none")
    for k, m in enumerate(meshes):
        if not isinstance(m, Mesh):
            raise ValueError(f"compose takes Mesh objects, item {k} is {type(m).__name__}")
    offsets = np.cumsum([0] + [m.n_vertices for m in meshes])
    verts = np.concatenate([m.vertices for m in meshes])
    faces = np.concatenate([m.faces + o for m, o in zip(meshes, offsets)])
    any_uv = any(m.uv is not None for m in meshes)
    uv = None
    if any_uv:
        uv = np.concatenate([m.uv if m.uv is not None else np.zeros((m.n_vertices, 2)) for m in meshes])
    normals = np.concatenate([m.vertex_normals for m in meshes])
    labels, next_label = [], 0
    for m in meshes:
        p = np.zeros(m.n_faces, dtype=np.int64) if m.parts is None else m.parts
        labels.append(p + next_label)
        next_label += int(p.max()) + 1
    hulls: list[np.ndarray] = []
    for m in meshes:
        if m.volume < 0:
            continue  # a cavity adds no collision material
        hulls.extend(m.hull_points())
    return Mesh(verts, faces, uv, normals, np.concatenate(labels), tuple(hulls) if hulls else None)


# ----------------------------------------------------------------------------------------------
# rotations
# ----------------------------------------------------------------------------------------------


def rotation_matrix(axis: Sequence[float], angle_rad: float) -> np.ndarray:
    """Rotation matrix (3, 3) for ``angle_rad`` radians about ``axis`` (Rodrigues' formula)."""
    a = np.asarray(axis, dtype=float)
    n = np.linalg.norm(a)
    if a.shape != (3,) or not n > 0:
        raise ValueError(f"rotation axis must be a non-zero 3-vector, got {tuple(np.ravel(axis))}")
    a = a / n
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle_rad) * K + (1 - math.cos(angle_rad)) * (K @ K)


# ----------------------------------------------------------------------------------------------
# convex hulls
# ----------------------------------------------------------------------------------------------


def convex_hull_mesh(points: np.ndarray, flat: bool = True) -> Mesh:
    """The convex hull of ``points`` (K, 3) as an outward-wound mesh.

    With ``flat=True`` the vertices are duplicated per planar facet (sharp edges, flat shading)
    and given box-projected texture coordinates; otherwise vertices are shared.
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 4:
        raise ValueError(f"convex hull needs at least 4 points in 3-D, got shape {pts.shape}")
    try:
        hull = ConvexHull(pts)
    except QhullError as exc:
        raise ValueError(f"points span no volume (coplanar or coincident): {str(exc).splitlines()[0]}") from exc
    simp = hull.simplices.copy()
    a, b, c = (pts[simp[:, k]] for k in range(3))
    n = np.cross(b - a, c - a)
    outward = np.einsum("ij,ij->i", n, hull.equations[:, :3]) >= 0
    simp[~outward] = simp[~outward][:, ::-1]
    if not flat:
        used, inv = np.unique(simp, return_inverse=True)
        return Mesh(pts[used], inv.reshape(-1, 3))
    # group coplanar simplices into facets and give each facet its own vertices
    eq = np.round(hull.equations / np.array([1, 1, 1, max(np.abs(pts).max(), 1e-9)]), 9)
    _, facet = np.unique(eq, axis=0, return_inverse=True)
    facet = facet.ravel()
    key = facet[:, None] * len(pts) + simp
    uniq, inv = np.unique(key.ravel(), return_inverse=True)
    verts = pts[uniq % len(pts)]
    faces = inv.reshape(-1, 3)
    fnorm = hull.equations[:, :3]
    vnorm = np.zeros((len(uniq), 3))
    vnorm[faces.ravel()] = np.repeat(fnorm, 3, axis=0)
    return Mesh(verts, faces, _box_uv(verts, vnorm), vnorm)


def _box_uv(verts: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Box-projected texture coordinates: each vertex is projected along its dominant normal
    axis and placed in one cell of a 3 x 2 atlas (+x, -x, +y / -y, +z, -z)."""
    lo, hi = verts.min(axis=0), verts.max(axis=0)
    span = np.where(hi - lo > _EPS, hi - lo, 1.0)
    q = (verts - lo) / span
    axis = np.argmax(np.abs(normals), axis=1)
    sign = np.take_along_axis(normals, axis[:, None], axis=1)[:, 0] >= 0
    cell = 2 * axis + (~sign)
    # in-plane coordinates: for x faces (y, z), y faces (x, z), z faces (x, y)
    u_axis = np.array([1, 0, 0])[axis]
    v_axis = np.array([2, 2, 1])[axis]
    u = np.take_along_axis(q, u_axis[:, None], axis=1)[:, 0]
    v = np.take_along_axis(q, v_axis[:, None], axis=1)[:, 0]
    col, row = cell % 3, cell // 3
    return np.stack([(col + u) / 3.0, (1 - row) * 0.5 + v * 0.5], axis=1)


# ----------------------------------------------------------------------------------------------
# a user's mesh files: formats, materials, textures, parts
# ----------------------------------------------------------------------------------------------

MESH_FILE_TYPES = (".obj", ".stl", ".ply", ".gltf", ".glb")
"""The mesh file types :func:`read_mesh_file` reads."""
MAX_UV_REPEATS = 4
"""Most times a part's texture coordinates may repeat its image along u or v (the atlas tiles it)."""
ATLAS_MAX_SIZE = 2048
"""Largest side (pixels) of the texture atlas of a mesh file's parts."""
_MESH_FILE_VERSION = "meshfile-1"
_MTL_FILE_KEYS = ("bump", "disp", "decal", "refl", "norm")


@dataclass(frozen=True, eq=False)
class MeshFileContent:
    """What one mesh file holds, in the file's own units (no scale applied).

    Parameters
    ----------
    mesh : the surface, faces labelled by part (``parts``; 0 .. K-1), with the parts' own texture
        coordinates (``uv``) where the file has them.
    colors : (K, 3) float RGB in [0, 1], each part's colour (an OBJ material's ``Kd``, a glTF
        ``baseColorFactor``, the mean of a PLY's vertex or face colours).
    images : per part an RGB ``uint8`` texture image, or None.
    has_materials : whether the file gives its parts any colour or texture (an STL or an OBJ
        without ``mtllib`` does not: such an object is drawn in its ``ObjectSpec.color``).
    """

    mesh: Mesh
    colors: np.ndarray
    images: tuple[np.ndarray | None, ...]
    has_materials: bool


def _mesh_file_paths(path) -> list[Path]:
    """``path`` (one path or a sequence of them) as a list of Paths, each an existing file."""
    if not isinstance(path, (str, os.PathLike, Sequence)):
        raise ArgumentTypeError(f"mesh file path must be a str or Path (or a list of them), got {type(path).__name__}")
    items = [path] if isinstance(path, (str, os.PathLike)) else list(path)
    if not items:
        raise ValueError("mesh file path must be a file or a non-empty list of files, got an empty list")
    out = []
    for p in items:
        if not isinstance(p, (str, os.PathLike)):
            raise ArgumentTypeError(f"mesh file path must be a str or Path, got {type(p).__name__} {p!r:.80}")
        p = Path(p)
        if not p.is_file():
            raise ValueError(f"mesh file not found: {p}")
        if p.suffix.lower() not in MESH_FILE_TYPES:
            raise ValueError(
                f"mesh file {p}: unknown type {p.suffix!r}; recoglib reads {', '.join(MESH_FILE_TYPES)} files"
            )
        out.append(p)
    return out


def _check_image(image: Path, where: str) -> None:
    """ValueError naming ``where`` when ``image`` is missing or is no image cv2 can decode."""
    if not image.is_file():
        raise ValueError(f"{where}: texture image {image.name!r} is missing ({image} not found)")
    data = np.frombuffer(image.read_bytes(), dtype=np.uint8)
    if data.size == 0 or cv2.imdecode(data, cv2.IMREAD_COLOR) is None:
        raise ValueError(f"{where}: texture image {image} cannot be read as an image (damaged or not an image)")


def _sidecar(folder: Path, name: str, where: str) -> Path:
    """A file a mesh file names (a material library, a texture image, a buffer), inside its folder."""
    return inside(folder, name.strip(), what=f"{where}: file")


def _obj_sources(path: Path) -> list[Path]:
    """The material libraries an OBJ names (``mtllib``) and the images they name (``map_*``)."""
    out = []
    folder = path.parent
    for i, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
        t = line.split(maxsplit=1)
        if len(t) == 2 and t[0] == "mtllib":
            lib = _sidecar(folder, t[1], f"mesh file {path}, line {i}")
            if not lib.is_file():
                raise ValueError(f"mesh file {path}, line {i}: material library {t[1].strip()!r} is missing ({lib})")
            out.append(lib)
            for j, mline in enumerate(lib.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
                m = mline.split()
                if not m or not (m[0].lower().startswith("map_") or m[0].lower() in _MTL_FILE_KEYS):
                    continue
                where = f"mesh file {path}: material library {lib.name}, line {j}"
                if len(m) < 2:
                    raise ValueError(f"{where}: {m[0]} names no image")
                image = _sidecar(folder, m[-1], where)  # every file a material names stays in the folder
                if m[0].lower() in ("map_kd", "map_ka"):  # the colour images drawn; others are not read
                    _check_image(image, where)
                    out.append(image)
    return out


def _gltf_json(path: Path) -> tuple[dict, bytes]:
    """The JSON of a glTF (``.gltf``) or binary glTF (``.glb``) file and, for ``.glb``, its binary chunk."""
    data = path.read_bytes()
    if path.suffix.lower() == ".gltf":
        try:
            return json.loads(data.decode("utf-8")), b""
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ValueError(f"mesh file {path} is not glTF JSON: {exc}") from None
    if len(data) < 20 or data[:4] != b"glTF":
        raise ValueError(f"mesh file {path} is not a binary glTF file (no 'glTF' header)")
    n = int.from_bytes(data[12:16], "little")
    try:
        doc = json.loads(data[20 : 20 + n].decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"mesh file {path}: its JSON chunk cannot be read: {exc}") from None
    rest = data[20 + n :]
    binary = rest[8 : 8 + int.from_bytes(rest[:4], "little")] if len(rest) >= 8 else b""
    return doc, binary


def _gltf_sources(path: Path) -> list[Path]:
    """The external buffers and images a glTF file names (inside its folder); images kept in a
    buffer are decoded to check that they are images."""
    doc, binary = _gltf_json(path)
    out, buffers = [], []
    for kind in ("buffers", "images"):
        for k, item in enumerate(doc.get(kind, [])):
            uri = item.get("uri") if isinstance(item, dict) else None
            where = f"mesh file {path}: {kind[:-1]} {k}"
            data = binary if kind == "buffers" else None
            if isinstance(uri, str) and uri.startswith("data:"):
                try:
                    data = base64.b64decode(uri.split(",", 1)[1])
                except (IndexError, ValueError):
                    raise ValueError(f"{where}: its data URI is not base64") from None
            elif isinstance(uri, str):
                f = _sidecar(path.parent, uri, where)
                if kind == "images":
                    _check_image(f, where)
                elif not f.is_file():
                    raise ValueError(f"{where}: file {uri!r} is missing ({f})")
                out.append(f)
                data = f.read_bytes() if kind == "buffers" else None
            if kind == "buffers":
                buffers.append(data or b"")
            elif isinstance(item, dict) and "bufferView" in item:
                try:
                    view = doc["bufferViews"][item["bufferView"]]
                    start = int(view.get("byteOffset", 0))
                    blob = buffers[int(view.get("buffer", 0))][start : start + int(view["byteLength"])]
                except (KeyError, IndexError, TypeError, ValueError):
                    raise ValueError(f"{where}: its bufferView or buffer does not exist") from None
                if not blob or cv2.imdecode(np.frombuffer(blob, np.uint8), cv2.IMREAD_COLOR) is None:
                    raise ValueError(f"{where}: the texture image in its buffer cannot be read as an image")
    return out


def mesh_file_sources(path: str | os.PathLike) -> list[Path]:
    """The files a mesh file is read from: itself, then the material libraries and texture images
    (OBJ) or buffers and images (glTF) it names. Every named file must lie inside the mesh file's
    folder (:func:`recoglib.paths.inside`) and exist, and every texture image must be readable:
    otherwise ValueError naming the mesh file and the file it names."""
    (p,) = _mesh_file_paths(path)
    suffix = p.suffix.lower()
    if suffix == ".obj":
        return [p, *_obj_sources(p)]
    if suffix in (".gltf", ".glb"):
        return [p, *_gltf_sources(p)]
    return [p]


def mesh_file_digest(path) -> str:
    """A hash (24 hex digits) of the bytes of one mesh file or several and of everything they name
    (:func:`mesh_file_sources`); a file without such files hashes as its own bytes."""
    paths = _mesh_file_paths(path)
    if len(paths) == 1:
        sources = mesh_file_sources(paths[0])
        if len(sources) == 1:
            return hashlib.sha256(paths[0].read_bytes()).hexdigest()[:24]
    h = hashlib.sha256(_MESH_FILE_VERSION.encode())
    for p in paths:
        for s in mesh_file_sources(p):
            h.update(
                f"{s.resolve().relative_to(p.parent.resolve()).as_posix()}:{hashlib.sha256(s.read_bytes()).hexdigest()};".encode()
            )
    return h.hexdigest()[:24]


def _rgb(color, default=(1.0, 1.0, 1.0)) -> np.ndarray:
    if color is None:
        return np.asarray(default, dtype=float)
    c = np.asarray(color, dtype=float).ravel()[:3]
    return np.clip(c / 255.0 if c.max() > 1.0 or np.issubdtype(np.asarray(color).dtype, np.integer) else c, 0, 1)


def _trimesh_parts(path: Path) -> list[tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray, Any, bool]]:
    """The parts of a mesh file read by trimesh: (vertices, faces, uv, colour, image, has material)."""
    logging.getLogger("trimesh").setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings():  # trimesh's own numeric warnings on odd files; errors still raise
            warnings.simplefilter("ignore", RuntimeWarning)
            scene = trimesh.load(str(path), force="scene", process=False, maintain_order=True)
    except Exception as exc:  # noqa: BLE001 - any parser failure of a user's file is wrong input
        raise ValueError(f"mesh file {path} cannot be read: {type(exc).__name__}: {exc}") from None
    parts = []
    for node in sorted(scene.graph.nodes_geometry):
        T, name = scene.graph[node]
        g = scene.geometry[name]
        if not isinstance(g, trimesh.Trimesh) or len(g.faces) == 0:
            continue
        T = np.asarray(T, dtype=float)
        verts = np.asarray(g.vertices, dtype=float) @ T[:3, :3].T + T[:3, 3]
        faces = np.asarray(g.faces, dtype=np.int64)
        if np.linalg.det(T[:3, :3]) < 0:
            faces = faces[:, ::-1]
        visual = g.visual
        uv, image, colour, has_material = None, None, np.full(3, 0.7), False
        if visual.kind == "texture" or isinstance(visual, trimesh.visual.TextureVisuals):
            mat = visual.material
            has_material = mat is not None
            if visual.uv is not None and len(visual.uv) == len(verts):
                uv = np.asarray(visual.uv, dtype=float)
            if isinstance(mat, trimesh.visual.material.PBRMaterial):
                image, colour = mat.baseColorTexture, _rgb(mat.baseColorFactor)
            elif mat is not None:
                image, colour = getattr(mat, "image", None), _rgb(getattr(mat, "diffuse", None))
        elif visual.kind == "vertex":
            colour, has_material = _rgb(np.asarray(visual.vertex_colors)[:, :3].mean(axis=0)), True
        elif visual.kind == "face":
            colour, has_material = _rgb(np.asarray(visual.face_colors)[:, :3].mean(axis=0)), True
        if image is not None:
            image = np.ascontiguousarray(np.asarray(image.convert("RGB"), dtype=np.uint8))
        parts.append((verts, faces, uv, colour, image, has_material))
    return parts


def _degenerate_uv(uv: np.ndarray, faces: np.ndarray) -> bool:
    """Whether the faces cover no area of the texture (every face maps to a line or a point)."""
    a, b, c = (uv[faces[:, k]] for k in range(3))
    cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    return not float(np.abs(cross).sum()) > 1e-10


def _convert_mesh_file(path: Path) -> MeshFileContent:
    """Read one mesh file (uncached): plain OBJ and STL with recoglib's own readers (errors name the
    line), OBJ with materials, PLY and glTF with trimesh."""
    suffix = path.suffix.lower()
    if suffix == ".stl" or (suffix == ".obj" and len(mesh_file_sources(path)) == 1):
        mesh = _read_stl(path) if suffix == ".stl" else Mesh.from_obj(path)
        k = mesh.n_parts
        return MeshFileContent(mesh, np.full((k, 3), 0.7), (None,) * k, False)
    parts = _trimesh_parts(path)
    if not parts:
        raise ValueError(f"mesh file {path} has no faces (no triangle surface in it)")
    offsets = np.cumsum([0] + [len(p[0]) for p in parts])
    any_uv = any(p[2] is not None for p in parts)
    uvs = []
    for k, (verts, faces, uv, _colour, image, _m) in enumerate(parts):
        if image is not None and uv is None:
            raise ValueError(f"mesh file {path}: part {k} has a texture image but no texture coordinates")
        if image is not None and (not np.all(np.isfinite(uv)) or _degenerate_uv(uv, faces)):
            raise ValueError(
                f"mesh file {path}: part {k} has degenerate texture coordinates (non-finite, or every face maps "
                "to a line or a point of its texture image)"
            )
        uvs.append(uv if uv is not None else np.zeros((len(verts), 2)))
    mesh = Mesh(
        np.concatenate([p[0] for p in parts]),
        np.concatenate([p[1] + o for p, o in zip(parts, offsets)]),
        np.concatenate(uvs) if any_uv else None,
        None,
        np.concatenate([np.full(len(p[1]), k) for k, p in enumerate(parts)]),
    )
    return MeshFileContent(mesh, np.stack([p[3] for p in parts]), tuple(p[4] for p in parts), any(p[5] for p in parts))


def load_mesh_file(path: str | os.PathLike) -> MeshFileContent:
    """The content of one mesh file (:class:`MeshFileContent`), converted once and cached.

    The conversion is a :func:`recoglib.cache.cached` entry ``cache_dir("mesh_files")/<digest>.npz``
    keyed by :func:`mesh_file_digest` (the bytes of the file and of the files it names, which are
    its sources), read back with ``allow_pickle=False``. Raises ValueError naming the file for a
    missing or unreadable file, material library or texture image, a file with no faces, a
    texture image without texture coordinates and degenerate texture coordinates.
    """
    (p,) = _mesh_file_paths(path)
    sources = mesh_file_sources(p)
    digest = mesh_file_digest(p)

    def build(tmp: Path) -> None:
        c = _convert_mesh_file(p)
        arrays = {
            "vertices": c.mesh.vertices,
            "faces": c.mesh.faces,
            "parts": c.mesh.parts if c.mesh.parts is not None else np.zeros(c.mesh.n_faces, np.int64),
            "colors": c.colors,
            "has_materials": np.array(c.has_materials),
        }
        if c.mesh.uv is not None:
            arrays["uv"] = c.mesh.uv
        if c.mesh.normals is not None:
            arrays["normals"] = c.mesh.normals
        for k, image in enumerate(c.images):
            if image is not None:
                arrays[f"image_{k}"] = image
        save_npz(tmp, arrays)

    def load(entry: Path) -> MeshFileContent:
        with np.load(entry, allow_pickle=False) as z:
            parts = z["parts"]
            k = int(parts.max()) + 1
            mesh = Mesh(
                z["vertices"],
                z["faces"],
                z["uv"] if "uv" in z else None,
                z["normals"] if "normals" in z else None,
                parts if k > 1 else None,
            )
            images = tuple(z[f"image_{i}"] if f"image_{i}" in z else None for i in range(k))
            return MeshFileContent(mesh, z["colors"], images, bool(z["has_materials"]))

    return cached(
        cache_dir("mesh_files") / f"{digest}.npz",
        {"mesh_file": digest, "version": _MESH_FILE_VERSION},
        build,
        sources=sources,
        load=load,
    )


def _part_scales(scale, paths: list[Path]) -> list[np.ndarray]:
    """One (3,) scale per file: ``scale`` is one factor, (x, y, z), or an (n_files, 3) array."""
    if isinstance(scale, (bool, str)):
        raise ValueError(f"mesh file scale must be a number or (x, y, z), got {scale!r}")
    try:
        s = np.asarray(scale, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"mesh file scale must be a number or (x, y, z), got {scale!r}") from None
    if s.ndim == 0 or s.shape == (1,):
        s = np.full((len(paths), 3), float(s.ravel()[0]))
    elif s.shape == (3,):
        s = np.tile(s, (len(paths), 1))
    elif s.shape != (len(paths), 3):
        raise ValueError(
            f"mesh file scale must be one factor, (x, y, z) or one (x, y, z) per file ({len(paths)} files), "
            f"got shape {s.shape}"
        )
    for p, f in zip(paths, s):
        if not np.all(np.isfinite(f)):
            raise ValueError(f"mesh file {p}: scale must be finite, got {tuple(float(x) for x in f)}")
        if np.any(f == 0):
            raise ValueError(f"mesh file {p} is scaled to zero (scale {tuple(float(x) for x in f)}): it would be flat")
        if np.any(f < 0):
            raise ValueError(f"mesh file {p}: scale factors must be positive, got {tuple(float(x) for x in f)}")
    return list(s)


def _atlas_layout(contents: Sequence[MeshFileContent], where: str):
    """Cells of the texture atlas of all parts of ``contents``: (tile, columns, rows, per part
    (image tiled for its uv repeats or None, colour, uv origin, repeats))."""
    entries = []
    for c in contents:
        for k in range(len(c.colors)):
            image = c.images[k]
            if image is None:
                entries.append((None, c.colors[k], np.zeros(2), np.ones(2, dtype=int)))
                continue
            uv = c.mesh.uv[np.unique(c.mesh.faces[(c.mesh.parts if c.mesh.parts is not None else 0) == k])]
            lo = np.floor(uv.min(axis=0) + 1e-6)
            reps = np.maximum(1, np.ceil(uv.max(axis=0) - lo - 1e-6)).astype(int)
            if np.any(reps > MAX_UV_REPEATS):
                raise ValueError(
                    f"{where}: part {k}'s texture coordinates repeat its image {int(reps.max())} times; at most "
                    f"{MAX_UV_REPEATS} (the parts' images are packed into one atlas)"
                )
            entries.append((np.tile(image, (int(reps[1]), int(reps[0]), 1)), c.colors[k], lo, reps))
    sides = [max(e[0].shape[:2]) for e in entries if e[0] is not None]
    tile = int(np.clip(2 ** math.ceil(math.log2(max(sides))), 16, 1024)) if sides else 8
    cols = math.ceil(math.sqrt(len(entries)))
    rows = math.ceil(len(entries) / cols)
    while cols * tile > ATLAS_MAX_SIZE:
        tile //= 2
    return tile, cols, rows, entries


def _atlas_uv(contents: Sequence[MeshFileContent], where: str) -> list[np.ndarray]:
    """Each file's texture coordinates moved into its parts' atlas cells (:func:`_atlas_layout`)."""
    tile, cols, rows, entries = _atlas_layout(contents, where)
    width, height, pad = cols * tile, rows * tile, max(1, tile // 32)
    inner = tile - 2 * pad
    out, k0 = [], 0
    for c in contents:
        parts = c.mesh.parts if c.mesh.parts is not None else np.zeros(c.mesh.n_faces, np.int64)
        vertex_part = np.zeros(c.mesh.n_vertices, np.int64)
        vertex_part[c.mesh.faces.ravel()] = np.repeat(parts, 3)
        uv = np.zeros((c.mesh.n_vertices, 2))
        for k in range(len(c.colors)):
            image, _, lo, reps = entries[k0 + k]
            row, col = divmod(k0 + k, cols)
            sel = vertex_part == k
            if image is None:
                uv[sel] = [(col * tile + tile / 2) / width, 1 - (row * tile + tile / 2) / height]
            else:
                local = (c.mesh.uv[sel] - lo) / reps
                uv[sel, 0] = (col * tile + pad + local[:, 0] * inner) / width
                uv[sel, 1] = 1 - (row * tile + pad + (1 - local[:, 1]) * inner) / height
        out.append(uv)
        k0 += len(c.colors)
    return out


def _atlas_image(contents: Sequence[MeshFileContent], where: str) -> np.ndarray:
    """The RGB atlas of the parts' images and colours, one padded cell per part (edges replicated,
    so a renderer sampling at a cell's border never reads the neighbouring cell)."""
    tile, cols, rows, entries = _atlas_layout(contents, where)
    pad = max(1, tile // 32)
    atlas = np.zeros((rows * tile, cols * tile, 3), np.uint8)
    for k, (image, colour, _, _) in enumerate(entries):
        row, col = divmod(k, cols)
        if image is None:
            cell = np.empty((tile, tile, 3), np.uint8)
            cell[:] = np.round(np.asarray(colour) * 255).astype(np.uint8)
        else:
            small = cv2.resize(image, (tile - 2 * pad, tile - 2 * pad), interpolation=cv2.INTER_AREA)
            cell = cv2.copyMakeBorder(small, pad, pad, pad, pad, cv2.BORDER_REPLICATE)
        atlas[row * tile : (row + 1) * tile, col * tile : (col + 1) * tile] = cell
    return atlas


def png_bytes(image: np.ndarray, what: str = "image", compression: int = 6) -> bytes:
    """An RGB ``uint8`` image as PNG bytes (cv2, the same bytes on every run); ``what`` names it in
    the error should cv2 fail.

    Keep ``compression`` (zlib's level) at 6 for the textures: their bytes are part of
    :func:`recoglib.views.object_digest`, which seeds the views' sensor noise through their cache
    keys, so another level (the same pixels) would move every stored result of a textured object."""
    ok, buf = cv2.imencode(".png", cv2.cvtColor(image, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_PNG_COMPRESSION, compression])
    if not ok:  # pragma: no cover - cv2 failure
        raise RuntimeError(f"could not encode {what} as PNG")
    return buf.tobytes()


def mesh_file_atlas(path) -> Path | None:
    """The texture atlas of one mesh file or several (the parts' images and colours, as the uv of
    :func:`read_mesh_file` map them), cached as a PNG (:func:`recoglib.cache.cached`, keyed by
    :func:`mesh_file_digest`); None when the files have no materials (an STL, an OBJ without MTL)."""
    paths = _mesh_file_paths(path)
    contents = [load_mesh_file(p) for p in paths]
    if not any(c.has_materials for c in contents):
        return None
    digest = mesh_file_digest(paths)
    where = f"mesh file {paths[0]}" if len(paths) == 1 else f"mesh files {[str(p) for p in paths]}"

    def build(tmp: Path) -> None:
        tmp.write_bytes(png_bytes(_atlas_image(contents, where), f"the texture atlas of {where}"))

    sources = [s for p in paths for s in mesh_file_sources(p)]
    return cached(cache_dir("mesh_files") / f"atlas_{digest}.png", {"atlas": digest}, build, sources=sources)


def _component_hulls(mesh: Mesh) -> list[np.ndarray]:
    """The vertices of each connected piece of ``mesh`` (coincident positions welded)."""
    ids = _weld_ids(mesh.vertices, 1e-9)
    f = ids[mesh.faces]
    n = int(ids.max()) + 1
    edges = np.concatenate([f[:, [0, 1]], f[:, [1, 2]]])
    graph = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    count, label = connected_components(graph, directed=False)
    vertex_label = label[ids]
    return [mesh.vertices[vertex_label == k] for k in range(count)]


def read_mesh_file(path, scale: float | Sequence[float] = 1.0) -> Mesh:
    """Read a user's mesh file, or several joined as the parts of one object, scaled to metres.

    Parameters
    ----------
    path : one file or a sequence of files, each Wavefront OBJ (``.obj``, with its MTL material
        library and texture images), STL (``.stl``, binary or ASCII), PLY (``.ply``) or glTF
        (``.gltf``, ``.glb``). OBJ files without ``mtllib`` and STL files are read by recoglib's
        own readers (errors name the line), the others by trimesh.
    scale : one factor to metres (1 for a file in metres, 0.001 for millimetres), three (x, y, z),
        or for several files an (n_files, 3) array of per-file factors.

    Returns
    -------
    Mesh
        The joined surface: faces labelled by part (the files' groups, materials or nodes, file by
        file); when any file has materials, texture coordinates into the atlas of
        :func:`mesh_file_atlas`, so each part keeps its own colour or texture. Collision pieces:
        the convex hull of each connected piece (one hull around everything for a one-piece file).

    Raises
    ------
    ValueError
        Naming the file (and the line, for a malformed OBJ or STL record) when it is missing, of
        another type or malformed; when a material library or texture image it names is missing,
        unreadable or outside its folder; when it has no faces or degenerate texture coordinates;
        when a part is scaled to zero; or when the joined surface is not closed with a positive
        volume (check the faces' winding: counter-clockwise seen from outside).
    """
    paths = _mesh_file_paths(path)
    scales = _part_scales(scale, paths)
    contents = [load_mesh_file(p) for p in paths]
    where = f"mesh file {paths[0]}" if len(paths) == 1 else f"mesh files {[str(p) for p in paths]}"
    textured = any(c.has_materials for c in contents)
    uvs = _atlas_uv(contents, where) if textured else [c.mesh.uv for c in contents]
    meshes = []
    for c, s, uv in zip(contents, scales, uvs):
        m = Mesh(c.mesh.vertices, c.mesh.faces, uv, c.mesh.normals, c.mesh.parts)
        meshes.append(m.scaled(s) if np.any(s != 1.0) else m)
    if len(meshes) == 1 and not textured:
        mesh = meshes[0]
    else:
        joined = compose(meshes) if len(meshes) > 1 else meshes[0]
        if not textured and any(m.uv is None for m in meshes):
            joined = Mesh(joined.vertices, joined.faces, None, joined.normals, joined.parts)
        mesh = joined
    pieces = _component_hulls(mesh)
    solid = all(len(h) >= 4 and np.linalg.matrix_rank(h - h.mean(axis=0), tol=1e-9) == 3 for h in pieces)
    if len(pieces) > 1 and solid:
        mesh = Mesh(mesh.vertices, mesh.faces, mesh.uv, mesh.normals, mesh.parts, tuple(pieces))
    elif mesh.hulls is not None:
        mesh = Mesh(mesh.vertices, mesh.faces, mesh.uv, mesh.normals, mesh.parts)
    mesh.require_closed(where)
    if not mesh.volume > 0:
        raise ValueError(
            f"{where} encloses no positive volume ({mesh.volume:.3g} m^3 after scale "
            f"{tuple(float(x) for x in scales[0]) if len(scales) == 1 else 'per file'}): "
            "is it a closed surface with faces counter-clockwise seen from outside?"
        )
    return mesh
