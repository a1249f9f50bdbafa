"""Object catalogues: one TOML format and one loader for every chapter.

**Format.** A catalogue is a TOML file with one table per object, keyed by the object's name::

    # units: metres, kilograms, kg/m^3, colours RGBA in [0, 1]
    [b01_box]
    shape = "box"                 # ObjectSpec fields ...
    size = [0.12, 0.08, 0.06]
    color = [0.92, 0.86, 0.72, 1.0]
    number = 1                    # ... and the chapter's own fields
    shape_class = "box"

The fields of :class:`recoglib.sim.ObjectSpec` keep its meaning and **its units, stated here once
for every catalogue: lengths in metres, mass in kg, density in kg/m^3, colours RGBA (or RGB)
floats in [0, 1], angles in degrees (fields ending in ``_deg``).** ``shape`` is ``box``
(``size`` = full x, y, z extents), ``cylinder`` (radius, height), ``sphere`` (radius,) or
``mesh`` (``mesh = {generator, params, seed}``; or ``mesh = {file, scale}`` for a user's mesh file
-- OBJ with its MTL and textures, STL, PLY, glTF/GLB, :func:`recoglib.sim.mesh.read_mesh_file` --
with ``scale`` one factor to metres or ``[x, y, z]``, ``file`` one path or a list of files joined as
one object's parts; or ``mesh = {parts = [{file, scale}, ...]}`` for a scale per part; every path
relative to the catalogue's folder and inside it: an absolute path or ``..`` needs
``allow_outside=True``; example: ``data/catalogues/user_meshes/user_meshes.toml``); ``texture`` is a table of
:class:`recoglib.sim.textures.TextureSpec` fields; ``material`` alone sets the density from
:data:`recoglib.sim.objects.MATERIALS`.

Every other key is a **chapter field**. A chapter declares its fields with :class:`Field` (type,
default or required, allowed values) and passes them to :func:`load_catalogue`; the loader
checks them and returns each object as a :class:`CatalogueEntry` (``name``, ``spec``,
``fields``). Without declarations every extra key is kept as it is. Errors name the file, the
object and the field; a file that is not TOML is reported with its line and column.

:func:`load_specs` is the same loader returning ``name -> ObjectSpec`` only (what
:func:`recoglib.sim.load_object_catalogue` returns).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

from recoglib.sim.objects import OBJECT_FIELDS, catalogue_objects
from recoglib.validation import number

__all__ = ["REQUIRED", "Field", "CatalogueEntry", "load_catalogue", "load_specs"]


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


#: Default of a chapter :class:`Field` that every object must give.
REQUIRED: Any = _Required()

_TYPES = {int: "an integer", float: "a number", str: "a string", bool: "true or false", list: "a list"}


@dataclass(frozen=True)
class Field:
    """A chapter field of a catalogue.

    name : the TOML key.
    type : ``int``, ``float`` (ints accepted and converted), ``str``, ``bool`` or ``list``.
    default : the value when the key is missing, or :data:`REQUIRED`.
    choices : allowed values (None: any value of the type).
    minimum : smallest allowed value of a number (None: no bound).
    doc : what the field means (for the chapter's documentation).
    """

    name: str
    type: type = str
    default: Any = REQUIRED
    choices: Sequence[Any] | None = None
    minimum: float | None = None
    doc: str = ""

    def __post_init__(self) -> None:
        if self.type not in _TYPES:
            raise ValueError(f"field {self.name!r}: type must be one of int, float, str, bool, list, got {self.type!r}")
        if self.minimum is not None:
            number(f"field {self.name!r}: minimum", self.minimum)

    def read(self, entry: Mapping[str, Any], where: str) -> Any:
        """The field's value in ``entry`` (checked and converted), or its default."""
        if self.name not in entry:
            if self.default is REQUIRED:
                raise ValueError(f"{where} lacks the field {self.name!r}")
            return self.default
        v = entry[self.name]
        ok = isinstance(v, self.type) and not (self.type is int and isinstance(v, bool))
        if self.type is float and isinstance(v, int) and not isinstance(v, bool):
            v, ok = float(v), True
        if not ok:
            raise ValueError(f"{where}: {self.name} must be {_TYPES[self.type]}, got {v!r}")
        if self.choices is not None and v not in self.choices:
            raise ValueError(f"{where}: {self.name} must be one of {list(self.choices)}, got {v!r}")
        if self.type is float and not math.isfinite(v):
            raise ValueError(f"{where}: {self.name} must be a finite number, got {v!r}")
        if self.minimum is not None and v < self.minimum:
            raise ValueError(f"{where}: {self.name} must be at least {self.minimum}, got {v!r}")
        return v


@dataclass(frozen=True)
class CatalogueEntry:
    """One catalogue object: its ``name``, its :class:`~recoglib.sim.ObjectSpec` and its chapter ``fields``."""

    name: str
    spec: Any
    fields: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "fields", MappingProxyType(dict(self.fields)))

    def __getitem__(self, key: str) -> Any:
        return self.fields[key]


def load_catalogue(
    path: str | Path, fields: Sequence[Field] | None = None, allow_outside: bool = False
) -> list[CatalogueEntry]:
    """Read a catalogue (module docstring) into entries in file order.

    ``fields`` declares the chapter's own keys; with it, a key that is neither an ObjectSpec field
    nor declared raises ``ValueError``. Without it, extra keys are kept unchecked. An empty
    catalogue, a table that is not a table, or a bad field raises ``ValueError`` naming the file,
    the object and the field. A mesh ``file`` is resolved inside the catalogue's folder; an
    absolute path or one climbing out with ``..`` raises ``ValueError`` unless ``allow_outside=True``.
    """
    declared = {f.name: f for f in (fields or ())}
    clash = set(declared) & OBJECT_FIELDS
    if clash:
        raise ValueError(f"chapter fields {sorted(clash)} clash with ObjectSpec fields")

    def own_fields(entry: Mapping[str, Any], extra: dict[str, Any], where: str) -> dict[str, Any]:
        if fields is None:
            return extra
        unknown = set(extra) - set(declared)
        if unknown:
            raise ValueError(
                f"{where}: unknown field(s) {sorted(unknown)}; ObjectSpec fields are "
                f"{sorted(OBJECT_FIELDS)} and this catalogue's own are {sorted(declared)}"
            )
        return {f.name: f.read(entry, where) for f in declared.values()}

    return [
        CatalogueEntry(name, spec, own)
        for name, spec, own in catalogue_objects(path, own_fields, allow_outside=allow_outside)
    ]


def load_specs(path: str | Path, fields: Sequence[Field] = (), allow_outside: bool = False) -> dict[str, Any]:
    """``name -> ObjectSpec`` of a catalogue, in file order; keys other than ObjectSpec fields and
    the declared ``fields`` raise ``ValueError`` (a misspelt ``colour`` is not silently dropped);
    ``allow_outside`` as for :func:`load_catalogue`."""
    return {e.name: e.spec for e in load_catalogue(path, fields, allow_outside)}
