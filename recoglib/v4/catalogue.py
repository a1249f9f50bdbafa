"""The chapter's objects: training shapes and test objects of thesis section 8.5.2 and Table 8.1.

``data/catalogues/v4_shapes.toml`` holds one table per object. Besides the
:class:`~recoglib.sim.objects.ObjectSpec` fields it carries this chapter's own:

* ``number`` -- the object's number in Table 8.1 (1-18), or 19-21 for objects the table does
  not print (see the file's header for how the thesis's "five boxes" and the table's four are
  reconciled);
* ``set`` -- ``"train"`` (pure shapes) or ``"test"`` (regular objects);
* ``shape_class`` -- ``"box"``, ``"cylinder"`` or ``"sphere"``, the answer V4 should give;
* ``yaw_deg`` (default 0) -- the object's turn about the vertical when placed on the table;
* ``in_thesis_table`` (default true) -- whether Table 8.1 has a row for it;
* ``note`` -- what the object is.

:func:`load_v4_catalogue` reads the file with the shared loader
(:func:`recoglib.catalogue.load_catalogue`, one format for every chapter), declaring those
fields in :data:`V4_FIELDS`.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from recoglib.catalogue import Field, load_catalogue
from recoglib.paths import DATA_DIR
from recoglib.sim.generators import GENERATORS, loft, register_generator
from recoglib.sim.mesh import Mesh
from recoglib.v4.classifier import CLASSES

__all__ = ["DEFAULT_CATALOGUE", "V4_FIELDS", "V4Object", "load_v4_catalogue", "catalogue_digest", "half_cylinder"]

#: The chapter's catalogue.
DEFAULT_CATALOGUE = DATA_DIR / "catalogues" / "v4_shapes.toml"


def half_cylinder(radius: float, length: float, wall_height: float = 0.0, segments: int = 48) -> Mesh:
    """A half-cylinder lying on its flat face, like a loaf: axis along x, flat face on z = 0.

    The cross-section (in the y-z plane) is a flat base ``2 radius`` wide, upright walls
    ``wall_height`` high and a half-circle arch of ``radius`` on top, cut in ``segments`` steps;
    the solid is ``length`` long and centred on x = 0. Test object 18 of the chapter: it fits
    none of the three V4 classes cleanly. Registered as the mesh generator ``"half_cylinder"``.
    """
    r, L, w = float(radius), float(length), float(wall_height)
    if not (np.isfinite(r) and r > 0 and np.isfinite(L) and L > 0 and np.isfinite(w) and w >= 0):
        raise ValueError(
            f"half_cylinder needs radius > 0, length > 0 and wall_height >= 0, got {radius}, {length}, {wall_height}"
        )
    if int(segments) < 3:
        raise ValueError(f"segments must be at least 3, got {segments}")
    a = np.linspace(0.0, np.pi, int(segments) + 1)
    section = np.vstack([[[r, 0.0]], np.column_stack([r * np.cos(a), w + r * np.sin(a)]), [[-r, 0.0]]])
    if w == 0:
        section = section[1:-1]
    rings = np.stack([np.column_stack([np.full(len(section), x), section]) for x in (-L / 2, L / 2)])
    return loft(rings, caps=True)


if GENERATORS.get("half_cylinder") is not half_cylinder:
    register_generator("half_cylinder")(half_cylinder)

#: The chapter's own catalogue fields (the rest of each table are ObjectSpec fields).
V4_FIELDS = (
    Field("number", int, minimum=1, doc="the object's number in Table 8.1 (19-21: objects the table does not print)"),
    Field("set", str, choices=("train", "test"), doc="pure training shape or regular test object"),
    Field("shape_class", str, choices=CLASSES, doc="the answer V4 should give"),
    Field("yaw_deg", float, 0.0, doc="turn about the vertical when placed on the table (deg)"),
    Field("in_thesis_table", bool, True, doc="whether Table 8.1 has a row for the object"),
    Field("note", str, "", doc="what the object is"),
)


@dataclass(frozen=True)
class V4Object:
    """One catalogue object: its number, set, true shape class and how to build it (``spec``)."""

    number: int
    name: str
    set: str
    shape_class: str
    yaw_deg: float
    in_thesis_table: bool
    note: str
    spec: object

    @property
    def label(self) -> str:
        """Short label for tables and plots, e.g. ``"14 bottle"``."""
        return f"{self.number} {self.name.split('_', 1)[-1]}"


def catalogue_digest(path: str | Path = DEFAULT_CATALOGUE) -> str:
    """SHA-256 of the catalogue file's bytes (part of the cache key of rendered views)."""
    p = Path(path)
    if not p.is_file():
        raise ValueError(f"catalogue not found: {p}")
    return hashlib.sha256(p.read_bytes()).hexdigest()


def load_v4_catalogue(path: str | Path = DEFAULT_CATALOGUE) -> list[V4Object]:
    """Read the chapter's catalogue (:func:`recoglib.catalogue.load_catalogue` with :data:`V4_FIELDS`);
    returns the objects sorted by number.

    Raises ``ValueError`` naming the object and field for a missing or bad chapter field, a
    repeated number, or any error of the object spec itself.
    """
    p = Path(path)
    objects = [
        V4Object(
            e["number"],
            e.name,
            e["set"],
            e["shape_class"],
            float(e["yaw_deg"]),
            e["in_thesis_table"],
            e["note"],
            e.spec,
        )
        for e in load_catalogue(p, V4_FIELDS)
    ]
    numbers = [o.number for o in objects]
    if len(set(numbers)) != len(numbers):
        dup = sorted({n for n in numbers if numbers.count(n) > 1})
        raise ValueError(f"catalogue {p.name}: object numbers repeat: {dup}")
    return sorted(objects, key=lambda o: o.number)
