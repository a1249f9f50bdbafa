"""Scene objects: what an object is (:class:`ObjectSpec`), and putting it in a pybullet world.

An :class:`ObjectSpec` is a frozen, hashable description: a primitive (``box``, ``cylinder``,
``sphere``) with its size, or a ``mesh`` given by a :class:`MeshSpec` (a generator name from
:data:`recoglib.sim.generators.GENERATORS`, its parameters and a seed), plus colour or texture,
mass (or density), friction and labels. Everything else follows from it: volume, mass,
extents, centre of mass and inertia (closed forms for primitives, the mesh's solid integrals
otherwise).

**Object frame.** Primitives are centred on their own origin (pybullet's convention; the
cylinder's axis is z). Meshes keep the generator's coordinates: category shapes
(:mod:`recoglib.sim.shapes`) stand with their lowest point at z = 0. :func:`spawn` places the
object frame; the body's inertial frame sits at the centre of mass along the principal axes,
which is what ``pybullet.getBasePositionAndOrientation`` reports. :func:`object_pose` converts
back to the object frame.

**Collision.** Primitives collide as pybullet primitives. Meshes collide as a compound of
convex hulls written to a cached OBJ (one ``o`` group per hull): a single hull for convex
shapes, and for concave ones the decomposition the generator made (cup walls cut into wedges,
handles into tube segments, a fork's stock into short lengths), so a mug keeps its opening and
the hole of its handle. No V-HACD run is needed, and the pieces are exact up to the profile
simplification tolerance (1 mm by default).

**Visuals.** Every object is drawn from a cached OBJ with normals and texture coordinates
(primitives too, finely tessellated so that silhouettes of spheres and cylinders are smooth).
Cached files are named by a hash of what they are made from and written atomically.

Catalogues are TOML files with one table per object (format and loader: :mod:`recoglib.catalogue`);
:func:`category_instance` draws instances of the source papers' categories with materials,
colours and textures.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import zlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, fields
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import pybullet as pb

from recoglib import rng
from recoglib.cache import cached
from recoglib.geometry import quaternion_from_matrix
from recoglib.paths import cache_dir, inside, read_toml
from recoglib.sim import shapes as _shapes  # registers the category generators
from recoglib.sim.generators import GENERATORS, box_mesh, cylinder_mesh, uv_sphere
from recoglib.sim.mesh import Mesh, load_mesh_file, mesh_file_digest
from recoglib.sim.textures import FileTexture, TextureSpec, renderer_texture, texture_path
from recoglib.validation import ArgumentTypeError, as_vector, non_negative, positive

__all__ = [
    "INERTIA_AXIS_TOLERANCE",
    "MATERIALS",
    "MESH_COLLISION_MARGIN",
    "MeshSpec",
    "ObjectSpec",
    "SHAPES",
    "SpecFieldError",
    "category_instance",
    "category_instances",
    "file_mesh_spec",
    "check_body",
    "collision_obj_path",
    "OBJECT_FIELDS",
    "catalogue_objects",
    "load_object_catalogue",
    "mesh_entry_key",
    "object_pose",
    "spawn",
    "spawn_on",
    "spec_from_dict",
    "visual_obj_path",
]

SHAPES = ("box", "cylinder", "sphere", "mesh")
_SIZE_ARITY = {"box": 3, "cylinder": 2, "sphere": 1}
_CACHE_VERSION = "obj-1"
INERTIA_AXIS_TOLERANCE = 0.02
"""Products of inertia up to this fraction of the largest moment are dropped, so nearly
symmetric objects (mugs, fruit, cans) keep an inertial frame aligned with their own axes
instead of a principal frame that tilts arbitrarily when two moments are almost equal."""
MESH_COLLISION_MARGIN = 0.0002
"""Collision margin (m) of mesh bodies. Bullet's default for convex hulls lets them float
about 1 mm above what they rest on; 0.2 mm keeps contacts robust and heights true."""

MATERIALS: dict[str, float] = {
    # solid materials, kg/m^3
    "foam": 30.0,
    "cork": 240.0,
    "pine": 500.0,
    "wood": 600.0,
    "oak": 750.0,
    "polypropylene": 900.0,
    "plastic": 1050.0,
    "rubber": 1100.0,
    "pvc": 1400.0,
    "ceramic": 2300.0,
    "porcelain": 2400.0,
    "glass": 2500.0,
    "aluminium": 2700.0,
    "steel": 7850.0,
    "stainless_steel": 8000.0,
    # effective densities of things modelled as solids but not solid inside
    "hollow_ball": 150.0,
    "tissue_box": 80.0,
    "paper_roll": 170.0,
    "packed_box": 200.0,
    "fruit": 900.0,
    "vegetable": 1050.0,
    "filled_can": 1050.0,
    "toothpaste": 1100.0,
    "electronics": 1500.0,
    "tool": 1300.0,
}
"""Densities (kg/m^3) by material name; catalogues may give ``material`` instead of
``density``. The second group are effective densities of objects modelled as solid meshes
(a packed cereal box, a full can, a phone)."""


# ----------------------------------------------------------------------------------------------
# mesh specs
# ----------------------------------------------------------------------------------------------


def _freeze(value: Any, where: str) -> Any:
    """Turn a parameter value into hashable plain data (lists become tuples)."""
    if isinstance(value, (bool, str)) or value is None:
        return value
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if not math.isfinite(v):
            raise ValueError(f"{where} must be finite, got {value!r}")
        return v
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return tuple(_freeze(v, where) for v in value)
    raise ValueError(f"{where} must be a number, string, boolean or list of them, got {type(value).__name__}")


def _thaw(value: Any) -> Any:
    if isinstance(value, tuple):
        if value and all(isinstance(v, tuple) for v in value):
            return (
                np.asarray(value, dtype=float)
                if all(isinstance(x, (int, float)) for v in value for x in v)
                else [_thaw(v) for v in value]
            )
        return value
    return value


@dataclass(frozen=True)
class MeshSpec:
    """A mesh by recipe: ``generator`` (a name in ``GENERATORS``), its keyword ``params``
    (a mapping, stored as a sorted tuple of pairs so the spec is hashable) and a ``seed``
    (used by generators that draw anything). :meth:`resolve` builds the mesh (memoised)."""

    generator: str
    params: tuple[tuple[str, Any], ...] | Mapping[str, Any] = ()
    seed: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.generator, str) or self.generator not in GENERATORS:
            raise ValueError(f"unknown mesh generator {self.generator!r}; known: {sorted(GENERATORS)}")
        raw = self.params
        items = list(raw.items()) if isinstance(raw, Mapping) else list(raw)
        try:
            pairs = [(str(k), v) for k, v in items]
        except (TypeError, ValueError) as exc:
            raise ValueError(f"mesh params must be a mapping of name -> value, got {raw!r}") from exc
        if len({k for k, _ in pairs}) != len(pairs):
            raise ValueError(f"mesh params repeat a name: {[k for k, _ in pairs]}")
        if any(k == "seed" for k, _ in pairs):
            raise ValueError("give a mesh's seed as MeshSpec.seed, not among its params")
        frozen = tuple(sorted((k, _freeze(v, f"mesh parameter {k!r}")) for k, v in pairs))
        object.__setattr__(self, "params", frozen)
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ValueError(f"mesh seed must be a non-negative int, got {self.seed!r}")
        object.__setattr__(self, "seed", int(self.seed))

    @classmethod
    def of(cls, generator: str, seed: int = 0, **params: Any) -> MeshSpec:
        """``MeshSpec.of("mug", seed=3, height=0.1)``."""
        return cls(generator, params, seed)

    @property
    def takes_seed(self) -> bool:
        """Whether the generator takes a seed (only then does ``seed`` change the mesh and :meth:`key`)."""
        return bool(getattr(GENERATORS[self.generator], "takes_seed", False))

    def content(self) -> str:
        """A hash of the input files the recipe reads (a mesh file's bytes), "" for pure generators;
        an edited file gives a new hash, so nothing cached from its old content is used."""
        if self.generator != "file":
            return ""
        return mesh_file_digest(_file_paths(self))

    def key(self) -> str:
        """A hash of the recipe and of the files it reads (the seed counts only for generators that take one)."""
        payload = json.dumps(
            [
                _CACHE_VERSION,
                self.generator,
                self.portable_params(),
                self.seed if self.takes_seed else 0,
                self.content(),
            ],
            separators=(",", ":"),
        )
        return hashlib.sha1(payload.encode()).hexdigest()[:16]

    def portable_params(self) -> tuple:
        """``params`` with a mesh file's path reduced to its file name: what a key may hash, so that the
        same files give the same keys (and the same seeded renders) wherever the checkout lies; the
        files' bytes are hashed apart (:meth:`content`)."""
        if self.generator != "file":
            return self.params

        def name(p):
            return Path(p).name if isinstance(p, str) else [Path(q).name for q in p]

        return tuple((k, name(v)) if k == "path" else (k, v) for k, v in self.params)

    def resolve(self) -> Mesh:
        """The mesh this spec describes (built once per process and file content, then shared read-only)."""
        return _resolve(self, self.content())

    def to_dict(self) -> dict:
        """The recipe as a plain dict: ``generator``, and ``params`` and ``seed`` when set (and, for
        mesh files, their ``content`` digest)."""
        d: dict[str, Any] = {"generator": self.generator}
        if self.params:
            d["params"] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.params}
        if self.seed:
            d["seed"] = self.seed
        if self.generator == "file":  # the files' content: keys made from this dict see an edited file
            d["content"] = self.content()
        return d


def _file_paths(spec: MeshSpec) -> list[str]:
    """The mesh files of a ``file`` recipe (its ``path``: one file or a tuple of them)."""
    path = dict(spec.params).get("path")
    return [path] if isinstance(path, str) else list(path or ())


@lru_cache(maxsize=512)
def _resolve(spec: MeshSpec, content: str) -> Mesh:
    """The mesh of ``spec``; ``content`` (the hash of its files) is part of the memo key."""
    fn = GENERATORS[spec.generator]
    kwargs = {k: _thaw(v) for k, v in spec.params}
    if spec.takes_seed:
        kwargs["seed"] = spec.seed
    try:
        mesh = fn(**kwargs)
    except TypeError as exc:
        raise ValueError(
            f"mesh generator {spec.generator!r} rejected its parameters {dict(spec.params)}: {exc}"
        ) from exc
    if not isinstance(mesh, Mesh):
        raise ValueError(f"mesh generator {spec.generator!r} returned {type(mesh).__name__}, not a Mesh")
    if not mesh.volume > 0:
        raise ValueError(
            f"mesh generator {spec.generator!r} gave a mesh with no positive volume ({mesh.volume:.3e} m^3)"
        )
    return mesh


# ----------------------------------------------------------------------------------------------
# object specs
# ----------------------------------------------------------------------------------------------


class SpecFieldError(ValueError):
    """A ValueError about one field of an :class:`ObjectSpec` (its name in ``field``)."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(message)
        self.field = field


def _positive_float(name: str, value: Any) -> float:
    """:func:`recoglib.validation.positive`, as a :class:`SpecFieldError` naming the field."""
    try:
        return positive(name, value)
    except ValueError as exc:
        raise SpecFieldError(name, str(exc)) from None


def _nonneg_float(name: str, value: Any) -> float:
    """:func:`recoglib.validation.non_negative`, as a :class:`SpecFieldError` naming the field."""
    try:
        return non_negative(name, value)
    except ValueError as exc:
        raise SpecFieldError(name, str(exc)) from None


PLAUSIBLE_EXTENT = (0.0005, 1.0)
"""Smallest and largest extent (m) of a table-top object: a size outside it is refused as a unit
mistake (millimetres given as metres, or a mesh file in millimetres read without ``scale``)."""
PLAUSIBLE_DENSITY = (5.0, 25000.0)
"""Effective densities (kg/m^3) an object may have: from foam-filled packaging to beyond osmium
(22,590); a mass outside it for the object's volume (5 t for a 6 cm cube) is refused."""


def _check_plausible(spec: ObjectSpec) -> None:
    """SpecFieldError for a size or mass (or density) no table-top object has."""
    lo, hi = PLAUSIBLE_EXTENT
    ext = spec.extents
    field = "mesh" if spec.shape == "mesh" else "size"
    if ext.max() > hi:
        hint = (
            "give the mesh file's scale to metres (0.001 for millimetres)"
            if spec.shape == "mesh"
            else "sizes are in metres (a 60 mm box is 0.06)"
        )
        raise SpecFieldError(
            field,
            f"{spec.name!r} is {float(ext.max()):.4g} m across, more than the {hi} m a "
            f"table-top object may have: {hint}",
        )
    if ext.min() < lo:
        raise SpecFieldError(
            field,
            f"{spec.name!r} is only {float(ext.min()) * 1000:.3g} mm thick, less than "
            f"{lo * 1000} mm: sizes are in metres",
        )


def _check_density(spec: ObjectSpec) -> None:
    """SpecFieldError when the object's mass over its volume is no material's density."""
    rho = spec.true_mass / spec.volume
    lo, hi = PLAUSIBLE_DENSITY
    if not (lo <= rho <= hi):
        what = "mass" if spec.mass is not None else "density"
        raise SpecFieldError(
            what,
            f"{spec.name!r} would weigh {spec.true_mass:.4g} kg in {spec.volume * 1e6:.4g} cm^3, "
            f"an effective density of {rho:.4g} kg/m^3 outside [{lo:g}, {hi:g}]: check the {what} "
            "(kg, or kg/m^3) and the size (m)",
        )


@dataclass(frozen=True)
class ObjectSpec:
    """A scene object.

    Parameters
    ----------
    name : identifier (catalogue key).
    shape : ``"box"``, ``"cylinder"``, ``"sphere"`` or ``"mesh"``.
    size : box (x, y, z) full extents; cylinder (radius, height); sphere (radius,); metres.
        ``None`` for meshes.
    mesh : the :class:`MeshSpec` of a ``"mesh"`` object (``None`` otherwise).
    color : RGBA (or RGB) floats in [0, 1]; the nominal colour (drawn unless textured).
    mass : kg; ``None`` means ``volume * density``.
    density : kg/m^3 (default 600, wood).
    friction, rolling_friction, spinning_friction : pybullet's lateral (coefficient),
        rolling and spinning (metres) friction.
    restitution : bounciness in [0, 1].
    texture : optional :class:`TextureSpec`, mapped with the visual mesh's uv.
    category, material : optional labels (``material`` may also set the density, see
        :data:`MATERIALS` and :func:`load_object_catalogue`).
    """

    name: str
    shape: str
    size: tuple[float, ...] | None = None
    mesh: MeshSpec | None = None
    color: tuple[float, float, float, float] = (0.7, 0.7, 0.7, 1.0)
    mass: float | None = None
    density: float = 600.0
    friction: float = 1.0
    rolling_friction: float = 0.0005
    spinning_friction: float = 0.001
    restitution: float = 0.0
    texture: TextureSpec | None = None
    category: str | None = None
    material: str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise SpecFieldError("name", f"name must be a non-empty string, got {self.name!r}")
        if self.shape not in SHAPES:
            raise SpecFieldError("shape", f"shape must be one of {list(SHAPES)}, got {self.shape!r}")
        if self.shape == "mesh":
            self._check_mesh()
        else:
            self._check_primitive_size()
        _check_plausible(self)
        self._check_color()
        self._check_physics()
        if self.texture is not None and not isinstance(self.texture, (TextureSpec, FileTexture)):
            raise SpecFieldError("texture", f"texture must be a TextureSpec or None, got {self.texture!r}")
        for label in ("category", "material"):
            value = getattr(self, label)
            if value is not None and (not isinstance(value, str) or not value):
                raise SpecFieldError(label, f"{label} must be a non-empty string or None, got {value!r}")

    def _check_mesh(self) -> None:
        """A mesh object: no size, a MeshSpec whose generator runs and whose surface is closed."""
        if self.size is not None:
            raise SpecFieldError(
                "size", f"size must be None for a mesh object (its size comes from the mesh), got {self.size!r}"
            )
        if not isinstance(self.mesh, MeshSpec):
            raise SpecFieldError("mesh", f"a mesh object needs a MeshSpec, got {self.mesh!r}")
        try:
            # surfaces bad generator parameters now, and an open surface (no volume or inertia)
            self.mesh.resolve().require_closed(f"the mesh of {self.name!r}")
            if self.texture is None and self.mesh.generator == "file":
                # a mesh file with materials is drawn with its own colours and textures (their atlas)
                files = _file_paths(self.mesh)
                if any(load_mesh_file(f).has_materials for f in files):
                    object.__setattr__(self, "texture", FileTexture(tuple(files), self.mesh.content()))
        except ValueError as exc:
            raise SpecFieldError("mesh", str(exc)) from exc

    def _check_primitive_size(self) -> None:
        """A primitive: no mesh, and its size the right number of finite positive metres (stored as floats)."""
        if self.mesh is not None:
            raise SpecFieldError("mesh", f"mesh must be None for a {self.shape!r} object, got {self.mesh!r}")
        arity = _SIZE_ARITY[self.shape]
        what = {"box": "(x, y, z) full extents", "cylinder": "(radius, height)", "sphere": "(radius,)"}[self.shape]
        try:
            ndim = np.ndim(self.size)
        except ValueError:  # a ragged nesting
            ndim = -1
        if (
            self.size is None
            or isinstance(self.size, (str, bytes))
            or ndim != 1
            or len(self.size) != arity
            or any(isinstance(s, (bool, np.bool_, str, bytes)) for s in self.size)
        ):
            raise SpecFieldError("size", f"size of a {self.shape} must be {what}, got {self.size!r}")
        try:
            size = tuple(float(s) for s in self.size)
        except (TypeError, ValueError) as exc:
            raise SpecFieldError("size", f"size of a {self.shape} must be numbers, got {self.size!r}") from exc
        if not all(math.isfinite(s) for s in size):
            raise SpecFieldError("size", f"size of a {self.shape} must be finite numbers (m), got {size}")
        if not all(s > 0 for s in size):
            raise SpecFieldError("size", f"{self.shape} dimensions must be positive, got {size}")
        object.__setattr__(self, "size", size)

    def _check_color(self) -> None:
        """RGBA (or RGB, made opaque) floats in [0, 1]."""
        try:
            col = tuple(float(c) for c in self.color)
        except (TypeError, ValueError) as exc:
            raise SpecFieldError("color", f"color must be RGBA floats in [0, 1], got {self.color!r}") from exc
        if len(col) == 3:
            col = col + (1.0,)
        if len(col) != 4 or not all(math.isfinite(c) and 0.0 <= c <= 1.0 for c in col):
            raise SpecFieldError("color", f"color must be RGBA floats in [0, 1], got {self.color!r}")
        object.__setattr__(self, "color", col)

    def _check_physics(self) -> None:
        """Mass, density, the three frictions and the restitution, stored as plain floats."""
        if self.mass is not None:
            object.__setattr__(self, "mass", _positive_float("mass", self.mass))
        object.__setattr__(self, "density", _positive_float("density", self.density))
        _check_density(self)
        object.__setattr__(self, "friction", _nonneg_float("friction", self.friction))
        object.__setattr__(self, "rolling_friction", _nonneg_float("rolling_friction", self.rolling_friction))
        object.__setattr__(self, "spinning_friction", _nonneg_float("spinning_friction", self.spinning_friction))
        rest = _nonneg_float("restitution", self.restitution)
        if rest > 1:
            raise SpecFieldError("restitution", f"restitution must be in [0, 1], got {self.restitution!r}")
        object.__setattr__(self, "restitution", rest)

    # -- geometry ----------------------------------------------------------------------------

    @property
    def geometry(self) -> Mesh:
        """The visual mesh in the object frame (primitives finely tessellated)."""
        return _geometry(self.shape, self.size, self.mesh, "" if self.mesh is None else self.mesh.content())

    @property
    def volume(self) -> float:
        """Volume in m^3 (closed forms for primitives)."""
        if self.shape == "box":
            return float(np.prod(self.size))
        if self.shape == "cylinder":
            r, h = self.size
            return math.pi * r * r * h
        if self.shape == "sphere":
            return 4.0 / 3.0 * math.pi * self.size[0] ** 3
        return self.geometry.volume

    @property
    def true_mass(self) -> float:
        """The mass in kg: ``mass`` if given, else ``volume * density``."""
        return self.mass if self.mass is not None else self.volume * self.density

    @property
    def extents(self) -> np.ndarray:
        """Axis-aligned full extents (x, y, z) in the object frame, metres."""
        if self.shape == "box":
            return np.asarray(self.size)
        if self.shape == "cylinder":
            r, h = self.size
            return np.array([2 * r, 2 * r, h])
        if self.shape == "sphere":
            return np.full(3, 2 * self.size[0])
        return self.geometry.extents

    @property
    def local_bounds(self) -> np.ndarray:
        """(2, 3) minimum and maximum corners of the bounding box in the object frame."""
        if self.shape == "mesh":
            return np.array(self.geometry.bounds)
        e = self.extents / 2
        return np.stack([-e, e])

    @property
    def center_of_mass(self) -> np.ndarray:
        """Centre of mass in the object frame (uniform density), metres."""
        if self.shape == "mesh":
            return self.geometry.centroid
        return np.zeros(3)

    @property
    def inertia_tensor(self) -> np.ndarray:
        """Inertia tensor (3, 3) about the centre of mass in object axes, kg m^2."""
        m = self.true_mass
        if self.shape == "box":
            x, y, z = self.size
            return np.diag([m * (y * y + z * z), m * (x * x + z * z), m * (x * x + y * y)]) / 12.0
        if self.shape == "cylinder":
            r, h = self.size
            side = m * (3 * r * r + h * h) / 12.0
            return np.diag([side, side, m * r * r / 2.0])
        if self.shape == "sphere":
            return np.eye(3) * 0.4 * m * self.size[0] ** 2
        return self.geometry.inertia(m)

    @property
    def _principal(self) -> tuple[np.ndarray, np.ndarray]:
        tensor = self.inertia_tensor
        diag = np.diag(tensor).copy()
        off = np.abs(tensor - np.diag(diag)).max()
        if self.shape != "mesh" or off <= INERTIA_AXIS_TOLERANCE * diag.max():
            return diag, np.eye(3)
        return self.geometry.principal_inertia(self.true_mass)

    @property
    def inertia_diagonal(self) -> np.ndarray:
        """The moments of inertia (kg m^2) passed to pybullet: the diagonal of
        :attr:`inertia_tensor` when its products of inertia are at most
        :data:`INERTIA_AXIS_TOLERANCE` of the largest moment (then the inertial frame keeps the
        object's axes), else the principal moments, ordered to match the object's axes."""
        return self._principal[0]

    @property
    def inertia_orientation(self) -> tuple[float, float, float, float]:
        """Quaternion (x, y, z, w) of the inertial axes in the object frame (identity for
        primitives and nearly symmetric meshes, see :attr:`inertia_diagonal`)."""
        return quaternion_from_matrix(self._principal[1])

    def key(self) -> str:
        """A hash of the geometry (shape, size, mesh recipe and file content): names the cached OBJ files."""
        payload = json.dumps(
            [_CACHE_VERSION, self.shape, self.size, None if self.mesh is None else self.mesh.key()],
            separators=(",", ":"),
        )
        return hashlib.sha1(payload.encode()).hexdigest()[:16]

    @classmethod
    def from_mesh_file(
        cls, path: str | Path | Sequence, name: str | None = None, scale: float | Sequence[float] = 1.0, **fields: Any
    ) -> ObjectSpec:
        """An object from a user's mesh file: ``ObjectSpec.from_mesh_file("cup.stl", scale=0.001, mass=0.3)``.

        Parameters
        ----------
        path : a Wavefront OBJ (with its MTL and texture images), STL, PLY, glTF or GLB file
            (:func:`recoglib.sim.mesh.read_mesh_file`), or a list of them joined as the parts of
            one object, each item a file or a ``(file, scale)`` pair.
        name : the object's name (default: the first file's stem).
        scale : to metres: one factor (0.001 for millimetres) or three (x, y, z); it applies to
            every file given without its own.
        fields : other ObjectSpec fields (``mass``, ``density`` or ``material``, ``color``,
            ``friction`` ...). Without ``texture``, a file with materials is drawn with its own
            colours and textures (:class:`recoglib.sim.textures.FileTexture`); a file without
            (STL, OBJ without MTL) in ``color``.

        The object keeps the files' coordinates (put its base at z = 0 to stand it on the table).
        Caches follow the files' content (and that of their materials and images): an edited file
        gives a new object geometry and texture.

        Raises
        ------
        ValueError
            Naming the file (and the line) for a missing, malformed or unreadable file, material
            library or texture image, a file with no faces, degenerate texture coordinates or a
            part scaled to zero; and for a size no table-top object has (e.g. a file in millimetres
            read as metres).
        """
        if not isinstance(path, (str, Path, Sequence)):
            raise ArgumentTypeError(f"path must be a mesh file or a list of them, got {type(path).__name__}")
        items = [path] if isinstance(path, (str, Path)) else list(path)
        files = []
        for item in items:
            own = None
            if isinstance(item, (tuple, list)) and len(item) == 2 and isinstance(item[0], (str, Path)):
                item, own = item
            if not isinstance(item, (str, Path)):
                raise ArgumentTypeError(
                    f"path: each mesh file must be a str or Path (or a (path, scale) pair), got {item!r:.80}"
                )
            files.append((Path(item).expanduser().resolve(), scale if own is None else own))
        if not files:
            raise ValueError("from_mesh_file needs a mesh file, got an empty list")
        if "material" in fields and "density" not in fields and fields["material"] in MATERIALS:
            fields["density"] = MATERIALS[fields["material"]]
        mesh = file_mesh_spec(files)
        return cls(name=name if name is not None else files[0][0].stem, shape="mesh", mesh=mesh, **fields)

    def to_dict(self) -> dict:
        """The spec as plain data, the inverse of a catalogue entry."""
        d: dict[str, Any] = {"shape": self.shape}
        if self.size is not None:
            d["size"] = list(self.size)
        if self.mesh is not None:
            d["mesh"] = self.mesh.to_dict()
        d["color"] = list(self.color)
        if self.mass is not None:
            d["mass"] = self.mass
        for f in ("density", "friction", "rolling_friction", "spinning_friction", "restitution"):
            d[f] = getattr(self, f)
        if isinstance(self.texture, TextureSpec):  # a FileTexture follows from the mesh files
            d["texture"] = self.texture.to_dict()
        for f in ("category", "material"):
            if getattr(self, f) is not None:
                d[f] = getattr(self, f)
        return d


def _scale3(scale: Any, where: str) -> tuple[float, float, float]:
    """A mesh file's scale as (x, y, z) floats; one factor is used for all three."""
    if isinstance(scale, (bool, str, bytes)):
        raise ValueError(f"{where}: scale must be a number or (x, y, z), got {scale!r}")
    try:
        arr = np.asarray(scale, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{where}: scale must be a number or (x, y, z), got {scale!r}") from None
    if arr.ndim == 0:
        arr = np.full(3, float(arr))
    if arr.shape != (3,):
        raise ValueError(f"{where}: scale must be a number or (x, y, z), got {scale!r}")
    return tuple(float(x) for x in arr)  # type: ignore[return-value]


def file_mesh_spec(files: Sequence[tuple[str | Path, Any]]) -> MeshSpec:
    """The :class:`MeshSpec` of the ``file`` generator for ``(path, scale)`` pairs (one pair: one
    file, whose scale is kept as one factor when its three are equal; several: the parts of one
    object, each with its (x, y, z)). The files are checked when the spec is resolved."""
    if len(files) == 1:
        p, sc = files[0]
        s3 = _scale3(sc, f"mesh file {p}")
        return MeshSpec("file", {"path": str(p), "scale": s3[0] if len(set(s3)) == 1 else s3})
    return MeshSpec(
        "file",
        {"path": tuple(str(p) for p, _ in files), "scale": tuple(_scale3(sc, f"mesh file {p}") for p, sc in files)},
    )


@lru_cache(maxsize=512)
def _geometry(shape: str, size: tuple[float, ...] | None, mesh: MeshSpec | None, content: str) -> Mesh:
    if shape == "box":
        return box_mesh(size)
    if shape == "cylinder":
        return cylinder_mesh(size[0], size[1], segments=96)
    if shape == "sphere":
        return uv_sphere(size[0], rings=48, segments=96)
    return mesh.resolve()


# ----------------------------------------------------------------------------------------------
# cached files
# ----------------------------------------------------------------------------------------------


def _cache_name(spec: ObjectSpec) -> str:
    stem = spec.mesh.generator if spec.mesh is not None else spec.shape
    return f"{stem}_{spec.key()}"


def _mesh_entry(spec: ObjectSpec, kind: str, build) -> Path:
    """The cache entry ``meshes/<name><kind>.obj`` of ``spec``, checked or built
    (:func:`recoglib.cache.cached`; a mesh file's bytes are in ``spec.key()``). The entry's key
    holds the mesh's content (:meth:`~recoglib.sim.mesh.Mesh.content_digest`), not only its
    recipe: a generator edited without a new recipe rebuilds the file instead of serving the old
    shape."""
    name = f"{_cache_name(spec)}{kind}"
    return cached(cache_dir("meshes") / f"{name}.obj", mesh_entry_key(spec, kind), build)


def mesh_entry_key(spec: ObjectSpec, kind: str = "") -> dict:
    """The cache key of ``spec``'s mesh file (``kind``: ``""`` for the visual OBJ, ``"_collision"``
    for the collision pieces): its name and the mesh's content digest."""
    return {"mesh": f"{_cache_name(spec)}{kind}", "content": spec.geometry.content_digest()}


def visual_obj_path(spec: ObjectSpec) -> Path:
    """The cached visual OBJ of ``spec`` (vertices, uv, normals), checked and written if missing or
    damaged (:mod:`recoglib.cache`)."""
    return _mesh_entry(spec, "", lambda tmp: spec.geometry.to_obj(tmp, name=_cache_name(spec)))


def _hulls_obj_text(hulls: Sequence[Mesh]) -> str:
    out = [f"# recoglib collision: {len(hulls)} convex pieces\n"]
    offset = 1
    for k, h in enumerate(hulls):
        out.append(f"o hull_{k}\n")
        out.append(("v %.10g %.10g %.10g\n" * h.n_vertices) % tuple(h.vertices.ravel()))
        f = h.faces + offset
        out.append(("f %d %d %d\n" * h.n_faces) % tuple(f.ravel()))
        offset += h.n_vertices
    return "".join(out)


def collision_obj_path(spec: ObjectSpec) -> Path:
    """The cached collision OBJ of a mesh object: one ``o`` group per convex piece (pybullet
    makes a compound of their convex hulls). Checked, and written if missing or damaged
    (:mod:`recoglib.cache`)."""
    if spec.shape != "mesh":
        raise ValueError(f"only mesh objects have a collision OBJ; {spec.name!r} is a {spec.shape}")
    return _mesh_entry(
        spec, "_collision", lambda tmp: tmp.write_bytes(_hulls_obj_text(spec.geometry.hull_meshes()).encode("ascii"))
    )


# ----------------------------------------------------------------------------------------------
# pybullet
# ----------------------------------------------------------------------------------------------

# texture ids per physics client: path -> (texture id, probe body, token). pybullet ids
# restart with every server and after resetSimulation, and DIRECT servers do not report a
# body's texture id, so a cached id is trusted only while the body that first used it still
# carries the token we attached to it as user data.
_TEXTURES: dict[int, dict[str, tuple[int, int, str]]] = {}
_TOKEN_KEY = "recoglib_texture"
_token_counter = itertools.count()


def _cached_texture(client_id: int, path: Path) -> int | None:
    entry = _TEXTURES.get(client_id, {}).get(str(path))
    if entry is None:
        return None
    tid, probe, token = entry
    try:
        uid = pb.getUserDataId(probe, _TOKEN_KEY, physicsClientId=client_id)
        if uid >= 0:
            value = pb.getUserData(uid, physicsClientId=client_id)
            if (value.decode() if isinstance(value, bytes) else value) == token:
                return tid
    except pb.error:
        pass
    return None


def _apply_texture(client_id: int, body: int, path: Path) -> None:
    tid = _cached_texture(client_id, path)
    if tid is None:
        tid = pb.loadTexture(str(renderer_texture(path)), physicsClientId=client_id)
        if tid < 0:  # pragma: no cover - pybullet failure
            raise RuntimeError(f"pybullet could not load texture {path}")
        token = f"{path.name}:{next(_token_counter)}"
        pb.addUserData(body, _TOKEN_KEY, token, physicsClientId=client_id)
        _TEXTURES.setdefault(client_id, {})[str(path)] = (tid, body, token)
    pb.changeVisualShape(body, -1, textureUniqueId=tid, physicsClientId=client_id)


def spawn(
    client_id: int,
    spec: ObjectSpec,
    position: Sequence[float],
    orientation: Sequence[float] = (0.0, 0.0, 0.0, 1.0),
    seed: int = 0,
    *,
    textured: bool = True,
) -> int:
    """Create ``spec`` as a pybullet body with its object frame at ``position`` (metres) and
    ``orientation`` (quaternion x, y, z, w) in the world; return the body id.

    Mass, the inertial frame (centre of mass, principal axes) and the principal moments are
    set explicitly (pybullet's own estimate for meshes is a bounding box). ``seed`` renders
    the texture when the texture spec has no seed of its own; ``textured=False`` leaves the texture
    off (a body only simulated, never rendered: its texture is then neither made nor loaded).
    """
    if not isinstance(spec, ObjectSpec):
        raise ValueError(f"spawn takes an ObjectSpec, got {type(spec).__name__}")
    pos = as_vector(position, 3, "position")
    q = as_vector(orientation, 4, "orientation")
    if not np.linalg.norm(q) > 1e-9:
        raise ValueError(f"orientation must be a non-zero quaternion, got {tuple(orientation)}")
    q = q / np.linalg.norm(q)
    cid = int(client_id)
    if spec.shape == "box":
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[s / 2 for s in spec.size], physicsClientId=cid)
    elif spec.shape == "cylinder":
        col = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=spec.size[0], height=spec.size[1], physicsClientId=cid)
    elif spec.shape == "sphere":
        col = pb.createCollisionShape(pb.GEOM_SPHERE, radius=spec.size[0], physicsClientId=cid)
    else:
        col = pb.createCollisionShape(pb.GEOM_MESH, fileName=str(collision_obj_path(spec)), physicsClientId=cid)
    rgba = [1.0, 1.0, 1.0, spec.color[3]] if spec.texture is not None else list(spec.color)
    vis = pb.createVisualShape(pb.GEOM_MESH, fileName=str(visual_obj_path(spec)), rgbaColor=rgba, physicsClientId=cid)
    if col < 0 or vis < 0:  # pragma: no cover - pybullet failure
        raise RuntimeError(f"pybullet could not create the shapes of {spec.name!r}")
    body = pb.createMultiBody(
        baseMass=spec.true_mass,
        baseCollisionShapeIndex=col,
        baseVisualShapeIndex=vis,
        basePosition=pos.tolist(),
        baseOrientation=q.tolist(),
        baseInertialFramePosition=spec.center_of_mass.tolist(),
        baseInertialFrameOrientation=list(spec.inertia_orientation),
        physicsClientId=cid,
    )
    pb.changeDynamics(
        body,
        -1,
        lateralFriction=spec.friction,
        rollingFriction=spec.rolling_friction,
        spinningFriction=spec.spinning_friction,
        restitution=spec.restitution,
        localInertiaDiagonal=spec.inertia_diagonal.tolist(),
        physicsClientId=cid,
    )
    if spec.shape == "mesh":
        pb.changeDynamics(body, -1, collisionMargin=MESH_COLLISION_MARGIN, physicsClientId=cid)
    if spec.texture is not None and textured:
        _apply_texture(cid, body, texture_path(spec.texture, seed))
    return body


def spawn_on(
    client_id: int,
    spec: ObjectSpec,
    support_top_z: float,
    xy: Sequence[float],
    yaw_rad: float = 0.0,
    seed: int = 0,
    *,
    textured: bool = True,
) -> int:
    """Spawn ``spec`` upright (its own z up) at ``xy`` (metres), turned by ``yaw_rad`` radians
    about z, with its lowest point on the surface at height ``support_top_z``."""
    xy_ = as_vector(xy, 2, "xy")
    z = float(support_top_z)
    yaw_rad = float(yaw_rad)
    if not (math.isfinite(z) and math.isfinite(yaw_rad)):
        raise ValueError(f"support_top_z and yaw must be finite, got {support_top_z!r}, {yaw_rad!r}")
    if not isinstance(spec, ObjectSpec):
        raise ValueError(f"spawn_on takes an ObjectSpec, got {type(spec).__name__}")
    bottom = float(spec.local_bounds[0, 2])
    q = (0.0, 0.0, math.sin(yaw_rad / 2), math.cos(yaw_rad / 2))
    return spawn(client_id, spec, (xy_[0], xy_[1], z - bottom), q, seed=seed, textured=textured)


def check_body(client_id: int, body_id: int) -> int:
    """``body_id`` if it names a body of the pybullet world ``client_id``, else a ValueError saying
    that it does not exist (and which bodies do)."""
    if isinstance(body_id, bool) or not isinstance(body_id, (int, np.integer)):
        raise ValueError(f"body id must be an integer, got {body_id!r}")
    ids = [pb.getBodyUniqueId(i, physicsClientId=client_id) for i in range(pb.getNumBodies(physicsClientId=client_id))]
    if int(body_id) not in ids:
        raise ValueError(f"body {int(body_id)} does not exist in this world (its bodies are {sorted(ids)})")
    return int(body_id)


def object_pose(client_id: int, body_id: int) -> tuple[np.ndarray, np.ndarray]:
    """World position (3,) and quaternion (x, y, z, w) of a spawned body's *object frame*
    (``getBasePositionAndOrientation`` gives the inertial frame instead)."""
    check_body(client_id, body_id)
    pos, orn = pb.getBasePositionAndOrientation(body_id, physicsClientId=client_id)
    info = pb.getDynamicsInfo(body_id, -1, physicsClientId=client_id)
    inv_p, inv_q = pb.invertTransform(info[3], info[4])
    p, q = pb.multiplyTransforms(pos, orn, inv_p, inv_q)
    return np.asarray(p), np.asarray(q)


# ----------------------------------------------------------------------------------------------
# catalogues
# ----------------------------------------------------------------------------------------------

_FIELDS = {f.name for f in fields(ObjectSpec)} - {"name"}
#: The keys of a catalogue table that are ObjectSpec fields (the rest are a chapter's own).
OBJECT_FIELDS = frozenset(_FIELDS | {"name"})


def _mesh_file_from_dict(name: str, m: Mapping, base_dir, allow_outside: bool) -> MeshSpec:
    """The MeshSpec of ``mesh = {file = ..., scale = ...}`` (``file`` one path or a list of them,
    sharing ``scale``) or ``mesh = {parts = [{file = ..., scale = ...}, ...]}`` (a scale per part),
    every path resolved inside ``base_dir``."""
    where = f"object {name!r}: field 'mesh'"
    if "parts" in m:
        extra = set(m) - {"parts"}
        if extra:
            raise ValueError(f"{where} has unknown key(s) {sorted(extra)} beside 'parts'")
        parts = m["parts"]
        if not isinstance(parts, list) or not parts or not all(isinstance(p, Mapping) for p in parts):
            raise ValueError(f"{where}: 'parts' must be a non-empty list of tables {{file = ..., scale = ...}}")
        items = []
        for k, part in enumerate(parts):
            if "file" not in part or set(part) - {"file", "scale"}:
                raise ValueError(f"{where}: part {k} must hold 'file' (and 'scale'), got keys {sorted(part)}")
            items.append((part["file"], part.get("scale", 1.0)))
    else:
        extra = set(m) - {"file", "scale"}
        if extra:
            raise ValueError(f"{where} has unknown key(s) {sorted(extra)}; a mesh file takes 'file' and 'scale'")
        files = m["file"] if isinstance(m["file"], list) else [m["file"]]
        items = [(f, m.get("scale", 1.0)) for f in files]
    resolved = []
    for f, sc in items:
        if not isinstance(f, str):
            raise ValueError(f"{where}: 'file' must be a path string (or a list of them), got {f!r}")
        path = inside(base_dir or ".", f, what=f"object {name!r}: mesh file", allow_outside=allow_outside)
        resolved.append((path, sc))
    try:
        return file_mesh_spec(resolved)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"{where}: {exc}") from exc


def _mesh_from_dict(name: str, m, base_dir, allow_outside: bool) -> MeshSpec:
    """The :class:`MeshSpec` of a catalogue entry's ``mesh`` table (:func:`spec_from_dict`): mesh
    files (``file`` and ``scale``, or ``parts``) resolved inside ``base_dir``, or a generator (``generator``,
    ``params``, ``seed``), whose ``file`` generator's ``path`` is confined the same way."""
    if isinstance(m, Mapping) and ("file" in m or "parts" in m):
        return _mesh_file_from_dict(name, m, base_dir, allow_outside)
    if not isinstance(m, Mapping) or "generator" not in m:
        raise ValueError(
            f"object {name!r}: field 'mesh' must be a table with 'generator' (and 'params', 'seed') "
            "or with 'file' (and 'scale')"
        )
    extra = set(m) - {"generator", "params", "seed"} - ({"content"} if m["generator"] == "file" else set())
    if extra:  # a file recipe's "content" (MeshSpec.to_dict) is informational: the files are hashed again
        raise ValueError(f"object {name!r}: field 'mesh' has unknown key(s) {sorted(extra)}")
    params = m.get("params", {})
    if m["generator"] == "file" and isinstance(params, Mapping) and "path" in params:
        where = f"object {name!r}: mesh file"  # the same confinement as for mesh = {file = ...}
        given = params["path"]
        if isinstance(given, str):
            params = {**params, "path": str(inside(base_dir or ".", given, what=where, allow_outside=allow_outside))}
        elif isinstance(given, list) and all(isinstance(g, str) for g in given):
            params = {
                **params,
                "path": [str(inside(base_dir or ".", g, what=where, allow_outside=allow_outside)) for g in given],
            }
        else:
            raise ValueError(f"{where}: 'path' must be a path string or a list of them, got {given!r}")
    try:
        return MeshSpec(m["generator"], params, m.get("seed", 0))
    except ValueError as exc:
        raise ValueError(f"object {name!r}: field 'mesh': {exc}") from exc


def spec_from_dict(
    name: str, entry: Mapping[str, Any], base_dir: str | Path | None = None, allow_outside: bool = False
) -> ObjectSpec:
    """Build an ObjectSpec from a catalogue table; errors name the object and the field.

    ``base_dir`` (default: the working folder) is the folder a mesh file path (``mesh = {file =
    ...}``, or ``path`` of ``mesh = {generator = "file", params = {...}}``) is relative to; the
    path is resolved inside it (:func:`recoglib.paths.inside`), and an absolute path or one that
    climbs out of it with ``..`` raises ``ValueError`` unless ``allow_outside=True``.
    """
    if not isinstance(entry, Mapping):
        raise ValueError(f"object {name!r}: an entry must be a table of fields, got {entry!r}")
    unknown = set(entry) - _FIELDS - {"name"}
    if unknown:
        raise ValueError(f"object {name!r}: unknown field(s) {sorted(unknown)}; allowed: {sorted(_FIELDS)}")
    if "name" in entry and entry["name"] != name:
        raise ValueError(f"object {name!r}: field 'name' says {entry['name']!r}; leave it out or match the table name")
    if "shape" not in entry:
        raise ValueError(f"object {name!r}: field 'shape' is missing (one of {list(SHAPES)})")
    kw: dict[str, Any] = {k: v for k, v in entry.items() if k != "name"}
    if "mesh" in kw:
        kw["mesh"] = _mesh_from_dict(name, kw["mesh"], base_dir, allow_outside)
    if "texture" in kw:
        try:
            kw["texture"] = TextureSpec.from_dict(kw["texture"])
        except (ValueError, TypeError) as exc:
            raise ValueError(f"object {name!r}: field 'texture': {exc}") from exc
    if "material" in kw and "density" not in kw and kw["material"] in MATERIALS:
        kw["density"] = MATERIALS[kw["material"]]
    if "material" in kw and "density" not in kw and "mass" not in kw:
        raise ValueError(
            f"object {name!r}: field 'material' {kw['material']!r} has no known density; give 'density' or 'mass' "
            f"(known: {sorted(MATERIALS)})"
        )
    for k in ("size", "color"):
        if k in kw and isinstance(kw[k], list):
            kw[k] = tuple(kw[k])
    try:
        return ObjectSpec(name=name, **kw)
    except SpecFieldError as exc:
        raise ValueError(f"object {name!r}: field {exc.field!r}: {exc}") from exc


def catalogue_objects(
    path: str | Path,
    own_fields: Callable[[Mapping[str, Any], dict[str, Any], str], dict] | None = None,
    allow_outside: bool = False,
) -> list[tuple[str, ObjectSpec, dict]]:
    """Read the objects of a TOML catalogue (format: :mod:`recoglib.catalogue`) in file order.

    Each is ``(name, spec, fields)``: the :class:`ObjectSpec` of its ObjectSpec keys, and its
    other keys.

    ``own_fields(entry, extra, where)`` turns an entry's keys that are not ObjectSpec fields
    (``extra``) into its chapter fields, raising ``ValueError`` for a bad one (``where`` names the
    file and the object); None: any such key raises ``ValueError``. An empty catalogue, a table
    that is not a table, or a bad field raises ``ValueError`` naming the file, the object and the field.
    Mesh files are resolved inside the catalogue's folder unless ``allow_outside``.
    """
    p = Path(path)
    objects = []
    for name, entry in read_toml(p, "catalogue").items():
        where = f"catalogue {p.name}: object {name!r}"
        if not isinstance(entry, dict):
            raise ValueError(f"catalogue {p.name}: {name!r} must be a table of fields, got {entry!r}")
        extra = {k: v for k, v in entry.items() if k not in OBJECT_FIELDS}
        if own_fields is None and extra:
            raise ValueError(
                f"{where}: unknown field(s) {sorted(extra)}; ObjectSpec fields are {sorted(OBJECT_FIELDS)}"
            )
        own = own_fields(entry, extra, where) if own_fields is not None else {}
        try:
            spec = spec_from_dict(
                name,
                {k: v for k, v in entry.items() if k in OBJECT_FIELDS},
                base_dir=p.parent,
                allow_outside=allow_outside,
            )
        except ValueError as exc:
            raise ValueError(f"catalogue {p.name}: {exc}") from exc
        objects.append((name, spec, own))
    if not objects:
        raise ValueError(f"catalogue {p.name} has no objects")
    return objects


def load_object_catalogue(path: str | Path, allow_outside: bool = False) -> dict[str, ObjectSpec]:
    """Read a TOML catalogue (format: :mod:`recoglib.catalogue`) with ObjectSpec fields only;
    returns name -> spec in file order. A bad entry or an unknown field raises ValueError naming
    the file, the object and the field; ``allow_outside`` lets mesh files lie outside the
    catalogue's folder. Chapters with fields of their own use :func:`recoglib.catalogue.load_catalogue`."""
    return {name: spec for name, spec, _ in catalogue_objects(path, allow_outside=allow_outside)}


# ----------------------------------------------------------------------------------------------
# category instances
# ----------------------------------------------------------------------------------------------

_SETS = {"restaurant": _shapes.RESTAURANT, "household": _shapes.HOUSEHOLD}
_OPEN_CONTAINERS = {"mug", "bowl", "plate", "vase"}


def _derived_seed(seed: int, *labels: str | int) -> int:
    words = [int(seed)] + [zlib.crc32(str(x).encode()) for x in labels]
    return int(np.random.SeedSequence(words).generate_state(1)[0])


def category_instance(category_set: str, category: str, instance: int, seed: int = 0) -> ObjectSpec:
    """Instance ``instance`` of ``category`` in a category set (``"restaurant"``: Kasaei et
    al.; ``"household"``: Madry et al.), with its shape, material density, colour and
    texture drawn from a seed derived from (``seed``, category, instance)."""
    if category_set not in _SETS:
        raise ValueError(f"unknown category set {category_set!r}; expected one of {sorted(_SETS)}")
    cats = _SETS[category_set]
    if category not in cats:
        raise ValueError(f"unknown category {category!r} in set {category_set!r}; expected one of {list(cats)}")
    if isinstance(instance, bool) or not isinstance(instance, (int, np.integer)) or instance < 0:
        raise ValueError(f"instance must be a non-negative int, got {instance!r}")
    generator = cats[category]
    s = _derived_seed(seed, category_set, category, int(instance))
    g = rng(s)
    material, palette_name, kinds = _shapes.STYLES[generator]
    palette = _shapes.PALETTES[palette_name]
    pick = g.permutation(len(palette))
    base = tuple(float(c) for c in palette[pick[0]])
    other = tuple(float(c) for c in palette[pick[1 % len(palette)]])
    # small colour variation between instances
    base = tuple(float(np.clip(c + g.normal(0, 0.03), 0, 1)) for c in base)
    kind = kinds[int(g.integers(len(kinds)))]
    tex_seed = int(g.integers(2**31))
    texture = None
    if kind == "label":
        ink = (0.05, 0.05, 0.05) if np.mean(other) > 0.5 else (0.97, 0.97, 0.97)
        accent = tuple(float(c) for c in _shapes.PALETTES["bright"][int(g.integers(len(_shapes.PALETTES["bright"])))])
        # texture v follows the profile's arc length; on open containers the outside wall is
        # roughly the first half of it, so their prints stay low
        lo, hi = ((0.1, 0.2), (0.12, 0.22)) if generator in _OPEN_CONTAINERS else ((0.25, 0.45), (0.2, 0.35))
        v0 = float(g.uniform(*lo))
        texture = TextureSpec(
            "label",
            (base, other, ink, accent),
            scale=float(g.integers(4, 9)),
            band=(v0, v0 + float(g.uniform(*hi))),
            seed=tex_seed,
            size=512,
        )
    elif kind == "stripes":
        texture = TextureSpec(
            "stripes",
            (base, other),
            scale=float(g.integers(4, 17)),
            angle_deg=float(g.choice([0.0, 90.0, 30.0])),
            seed=tex_seed,
        )
    elif kind == "checker":
        texture = TextureSpec("checker", (base, other), scale=float(g.integers(4, 10)), seed=tex_seed)
    elif kind == "dots":
        texture = TextureSpec(
            "dots",
            (base, other, tuple(float(c) for c in palette[pick[2 % len(palette)]])),
            scale=float(g.integers(4, 9)),
            seed=tex_seed,
        )
    elif kind == "noise":
        darker = tuple(float(c * 0.8) for c in base)
        texture = TextureSpec(
            "noise", (base, darker, tuple(float(c * 0.65) for c in base)), scale=float(g.integers(4, 12)), seed=tex_seed
        )
    elif kind == "marble":
        texture = TextureSpec("marble", (base, other), scale=float(g.integers(2, 6)), seed=tex_seed)
    return ObjectSpec(
        name=f"{category}_{int(instance):02d}",
        shape="mesh",
        mesh=MeshSpec(generator, {}, s),
        color=base + (1.0,),
        density=MATERIALS[material],
        texture=texture,
        category=category,
        material=material,
    )


def category_instances(category_set: str, n_per_category: int, seed: int = 0) -> list[ObjectSpec]:
    """``n_per_category`` instances of every category of a set, category by category."""
    if isinstance(n_per_category, bool) or not isinstance(n_per_category, (int, np.integer)) or n_per_category < 1:
        raise ValueError(f"n_per_category must be a positive int, got {n_per_category!r}")
    if category_set not in _SETS:
        raise ValueError(f"unknown category set {category_set!r}; expected one of {sorted(_SETS)}")
    return [category_instance(category_set, c, k, seed) for c in _SETS[category_set] for k in range(n_per_category)]
