"""Seeded free-form deformation of meshes: a trivariate Bernstein lattice (Sederberg and Parry 1986).

A lattice of ``(l + 1) x (m + 1) x (n + 1)`` control points spans a box around the mesh; moving
the control points by displacements :math:`\\mathbf d_{ijk}` moves every point :math:`\\mathbf x`
of the box, with local coordinates :math:`(s, t, u) \\in [0, 1]^3`, to

.. math::

    F(\\mathbf x) = \\mathbf x + D(\\mathbf x), \\qquad
    D(\\mathbf x) = \\sum_{i=0}^{l} \\sum_{j=0}^{m} \\sum_{k=0}^{n}
        B_{i,l}(s)\\, B_{j,m}(t)\\, B_{k,n}(u)\\, \\mathbf d_{ijk},
    \\qquad B_{i,l}(s) = \\binom{l}{i} s^i (1 - s)^{l - i}

(Sederberg and Parry 1986, eq. 1, written as a displacement of the undeformed lattice). The
mesh's vertices, its collision pieces' points and its normals (by the inverse transpose of the
Jacobian of :math:`F`) are moved; faces, texture coordinates and parts are kept.

**No self-intersection, by construction.** The Bernstein weights are non-negative and sum to
one, so :math:`|D(\\mathbf x)| \\le \\delta = \\max |\\mathbf d_{ijk}|` (the stated maximum
displacement) and the deformed mesh lies within ``delta`` of the original's bounds. The derivative
of a Bernstein polynomial is a Bernstein polynomial of the control differences,
:math:`\\partial D / \\partial s = l \\sum_i (\\mathbf d_{i+1,jk} - \\mathbf d_{ijk}) B_{i,l-1}(s) \\ldots`,
so each column of the Jacobian of :math:`D` has norm at most :math:`2 \\delta\\, l_a / S_a` (``S_a``
the lattice's size along axis ``a``) and its spectral norm at most

.. math::

    L = 2 \\delta \\sqrt{(l / S_x)^2 + (m / S_y)^2 + (n / S_z)^2}.

:func:`max_displacement` gives the ``delta`` for which ``L`` equals a chosen ``lipschitz`` < 1.
Then :math:`|F(\\mathbf x) - F(\\mathbf y)| \\ge (1 - L) |\\mathbf x - \\mathbf y|`: ``F`` is
one-to-one and keeps orientation (:math:`\\det(I + J_D) > 0`), so a mesh that does not intersect
itself still does not, distinct parts stay apart, and a closed surface stays closed and
outward-facing (the faces are unchanged). The lattice box is the mesh's bounds padded so that no
side is shorter than ``min_side`` times the longest extent: a thin knife blade can then bend out of its
plane a little (as real cutlery does) instead of not at all.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import comb

from recoglib import rng
from recoglib.sim.mesh import Mesh
from recoglib.validation import count, real

__all__ = ["Lattice", "deform_mesh", "max_displacement", "random_lattice"]


@dataclass(frozen=True, eq=False)
class Lattice:
    """A Bernstein lattice: its box (``origin``, ``size``, metres) and the control displacements
    ``displacements`` of shape ``(l + 1, m + 1, n + 1, 3)`` in metres."""

    origin: np.ndarray
    size: np.ndarray
    displacements: np.ndarray

    def __post_init__(self) -> None:
        o = np.asarray(self.origin, dtype=float)
        s = np.asarray(self.size, dtype=float)
        d = np.asarray(self.displacements, dtype=float)
        if o.shape != (3,) or not np.all(np.isfinite(o)):
            raise ValueError(f"lattice origin must be 3 finite numbers, got shape {o.shape}")
        if s.shape != (3,) or not np.all(np.isfinite(s)) or np.any(s <= 0):
            raise ValueError(f"lattice size must be 3 positive numbers (m), got {[float(x) for x in s.ravel()]}")
        if d.ndim != 4 or d.shape[3] != 3 or min(d.shape[:3]) < 2 or not np.all(np.isfinite(d)):
            raise ValueError(
                f"lattice displacements must be a finite (l+1, m+1, n+1, 3) array, l, m, n >= 1, got {d.shape}"
            )
        object.__setattr__(self, "origin", o)
        object.__setattr__(self, "size", s)
        object.__setattr__(self, "displacements", d)

    @property
    def degrees(self) -> tuple[int, int, int]:
        """The Bernstein degrees ``(l, m, n)``."""
        return tuple(int(k) - 1 for k in self.displacements.shape[:3])  # type: ignore[return-value]

    @property
    def delta(self) -> float:
        """The largest control displacement (m): no point moves further."""
        return float(np.linalg.norm(self.displacements, axis=-1).max())

    @property
    def lipschitz(self) -> float:
        """The bound ``L`` on the spectral norm of the Jacobian of the displacement (module docstring)."""
        return 2.0 * self.delta * float(np.linalg.norm(np.asarray(self.degrees) / self.size))

    def local(self, points: np.ndarray) -> np.ndarray:
        """Lattice coordinates ``(s, t, u)`` of ``points`` (N, 3); ValueError if any lies outside the box."""
        stu = (np.asarray(points, dtype=float) - self.origin) / self.size
        if stu.size and (stu.min() < -1e-9 or stu.max() > 1 + 1e-9):
            raise ValueError("points lie outside the deformation lattice's box")
        return np.clip(stu, 0.0, 1.0)

    def displacement(self, points: np.ndarray) -> np.ndarray:
        """:math:`D(\\mathbf x)` at ``points`` (N, 3), metres."""
        stu = self.local(points)
        bs, bt, bu = (_bernstein(stu[:, a], self.degrees[a]) for a in range(3))
        return np.einsum("ni,nj,nk,ijkc->nc", bs, bt, bu, self.displacements)

    def jacobian(self, points: np.ndarray) -> np.ndarray:
        """The Jacobian of :math:`F` at ``points``: (N, 3, 3), ``J[n, c, a] = dF_c / dx_a``."""
        stu = self.local(points)
        dl, dm, dn = self.degrees
        d = self.displacements
        b = [_bernstein(stu[:, a], self.degrees[a]) for a in range(3)]
        db = [_bernstein(stu[:, a], self.degrees[a] - 1) for a in range(3)]
        cols = [
            np.einsum("ni,nj,nk,ijkc->nc", db[0], b[1], b[2], dl * np.diff(d, axis=0)) / self.size[0],
            np.einsum("ni,nj,nk,ijkc->nc", b[0], db[1], b[2], dm * np.diff(d, axis=1)) / self.size[1],
            np.einsum("ni,nj,nk,ijkc->nc", b[0], b[1], db[2], dn * np.diff(d, axis=2)) / self.size[2],
        ]
        return np.eye(3)[None] + np.stack(cols, axis=-1)

    def apply(self, points: np.ndarray) -> np.ndarray:
        """:math:`F(\\mathbf x)` at ``points`` (N, 3)."""
        p = np.asarray(points, dtype=float)
        return p + self.displacement(p)


def _bernstein(s: np.ndarray, degree: int) -> np.ndarray:
    """The Bernstein basis of ``degree`` at ``s`` (N,): (N, degree + 1)."""
    i = np.arange(degree + 1)
    return comb(degree, i)[None, :] * s[:, None] ** i[None, :] * (1.0 - s[:, None]) ** (degree - i)[None, :]


def _box(mesh: Mesh, min_side: float) -> tuple[np.ndarray, np.ndarray]:
    """The lattice box: the bounds of the mesh and its collision points, each side at least
    ``min_side`` times the longest extent (and 2 % more than the mesh's)."""
    pts = np.concatenate([mesh.vertices, *mesh.hull_points()])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    ext = hi - lo
    side = np.maximum(ext * 1.02, min_side * float(ext.max()))
    centre = 0.5 * (lo + hi)
    return centre - 0.5 * side, side


def max_displacement(size, degrees, lipschitz: float) -> float:
    """The control displacement ``delta`` (m) for which the Jacobian bound ``L`` (module docstring)
    equals ``lipschitz``: :math:`\\delta = L / (2 \\sqrt{\\sum_a (l_a / S_a)^2})`."""
    lipschitz = real("lipschitz", lipschitz, low=0.0, high=0.9)
    if np.shape(size) != (3,) or np.shape(degrees) != (3,):
        raise ValueError(f"size and degrees must each be 3 numbers, got {size!r} and {degrees!r}")
    s = np.asarray(size, dtype=float)
    k = np.asarray(degrees, dtype=float)
    return float(lipschitz / (2.0 * np.linalg.norm(k / s)))


def random_lattice(
    mesh: Mesh,
    seed: int,
    degrees: tuple[int, int, int] = (3, 3, 3),
    lipschitz: float = 0.35,
    max_fraction: float = 0.06,
    min_side: float = 0.4,
) -> Lattice:
    """A seeded lattice around ``mesh`` whose control points move by uniform random vectors in a ball.

    The maximum displacement is the smaller of :func:`max_displacement` for ``lipschitz`` (so the
    deformation is one-to-one) and ``max_fraction`` of the mesh's longest extent (so instances
    differ in proportion and profile without turning into another category).

    Raises
    ------
    ValueError
        for degrees outside 1-6, ``lipschitz`` outside [0, 0.9], ``max_fraction`` outside [0, 0.25]
        or ``min_side`` outside (0, 1].
    """
    if not isinstance(mesh, Mesh):
        raise ValueError(f"random_lattice takes a Mesh, got {type(mesh).__name__}")
    degrees = tuple(count(f"degrees[{a}]", d, minimum=1, maximum=6) for a, d in enumerate(degrees))
    max_fraction = real("max_fraction", max_fraction, low=0.0, high=0.25)
    min_side = real("min_side", min_side, low=1e-3, high=1.0)
    origin, size = _box(mesh, min_side)
    delta = min(max_displacement(size, degrees, lipschitz), max_fraction * float(mesh.extents.max()))
    g = rng(seed)
    shape = (degrees[0] + 1, degrees[1] + 1, degrees[2] + 1)
    direction = g.normal(size=shape + (3,))
    direction /= np.maximum(np.linalg.norm(direction, axis=-1, keepdims=True), 1e-12)
    radius = delta * g.random(shape)[..., None] ** (1.0 / 3.0)
    return Lattice(origin, size, direction * radius)


def deform_mesh(mesh: Mesh, lattice: Lattice, rest_on_table: bool = True) -> Mesh:
    """``mesh`` moved by ``lattice`` (vertices, collision points, normals); with ``rest_on_table``
    shifted back so its lowest point is at z = 0 (the category shapes' convention).

    Raises
    ------
    ValueError
        if the lattice's Jacobian bound is not below 1 (the map might fold the mesh onto itself)
        or the mesh is not inside the lattice's box.
    """
    if not isinstance(mesh, Mesh):
        raise ValueError(f"deform_mesh takes a Mesh, got {type(mesh).__name__}")
    if not isinstance(lattice, Lattice):
        raise ValueError(f"deform_mesh takes a Lattice, got {type(lattice).__name__}")
    if not lattice.lipschitz < 1.0:
        raise ValueError(
            f"lattice displacements too large: Jacobian bound {lattice.lipschitz:.3f} >= 1, "
            "the deformation could fold the mesh onto itself"
        )
    verts = lattice.apply(mesh.vertices)
    normals = None
    if mesh.normals is not None:
        jac = lattice.jacobian(mesh.vertices)
        normals = np.einsum("nac,na->nc", np.linalg.inv(jac), mesh.normals)  # rows of J^-T n
    hulls = None if mesh.hulls is None else tuple(lattice.apply(h) for h in mesh.hulls)
    out = Mesh(verts, mesh.faces, mesh.uv, normals, mesh.parts, hulls)
    if rest_on_table:
        out = out.translated((0.0, 0.0, -float(out.bounds[0, 2])))
    return out
