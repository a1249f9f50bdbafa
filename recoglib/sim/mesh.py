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
:func:`read_mesh_file` reads a user's OBJ or STL (ASCII or binary) with a scale to metres, with
errors that name the file and the line.
"""

from __future__ import annotations

import functools
import itertools
import math
import os
import tempfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from recoglib.validation import positive

__all__ = [
    "atomic_write_bytes",
    "vertex_normals",
    "Mesh",
    "read_mesh_file",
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

    def rotated(self, axis: Sequence[float], angle: float) -> Mesh:
        """The mesh rotated by ``angle`` radians about ``axis`` through the origin."""
        T = np.eye(4)
        T[:3, :3] = rotation_matrix(axis, angle)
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


def read_mesh_file(path: str | os.PathLike, scale: float = 1.0) -> Mesh:
    """Read a user's mesh file -- Wavefront OBJ (``.obj``) or STL (``.stl``, binary or ASCII) -- and
    scale its coordinates by ``scale`` to metres (1 for a file in metres, 0.001 for millimetres).

    Raises ValueError naming the file (and the line, for a malformed record) when it is missing,
    of another type, malformed, or not a closed surface with a positive volume (check the faces'
    winding: counter-clockwise seen from outside).
    """
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"mesh file not found: {p}")
    scale = _positive("scale", scale)
    suffix = p.suffix.lower()
    if suffix == ".obj":
        mesh = Mesh.from_obj(p)
    elif suffix == ".stl":
        mesh = _read_stl(p)
    else:
        raise ValueError(f"mesh file {p}: unknown type {p.suffix!r}; recoglib reads .obj and .stl files")
    mesh = mesh.scaled(scale) if scale != 1.0 else mesh
    mesh.require_closed(f"mesh file {p}")
    if not mesh.volume > 0:
        raise ValueError(
            f"mesh file {p} encloses no positive volume ({mesh.volume:.3g} m^3 after scale {scale}): "
            "is it a closed surface with faces counter-clockwise seen from outside?"
        )
    return mesh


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


def rotation_matrix(axis: Sequence[float], angle: float) -> np.ndarray:
    """Rotation matrix (3, 3) for ``angle`` radians about ``axis`` (Rodrigues' formula)."""
    a = np.asarray(axis, dtype=float)
    n = np.linalg.norm(a)
    if a.shape != (3,) or not n > 0:
        raise ValueError(f"rotation axis must be a non-zero 3-vector, got {tuple(np.ravel(axis))}")
    a = a / n
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * (K @ K)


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
