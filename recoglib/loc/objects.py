"""The nine box-class objects of the LOC recognition experiment (thesis section 8.5.3).

``data/catalogues/loc_objects.toml`` holds one table per object: the shapes of Table 8.1's
objects 1-4 and 10-13 plus the fifth training box (19), all solid painted pine of one colour,
their masses following from volume and density (the file's header says why). Besides the
:class:`~recoglib.sim.objects.ObjectSpec` fields each table carries ``number`` (the Table 8.1
number) and ``note``. :func:`load_loc_catalogue` reads it with
the project's one catalogue loader, :func:`recoglib.catalogue.load_catalogue`, which checks the two
chapter fields.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from recoglib.catalogue import REQUIRED, Field, load_catalogue
from recoglib.paths import DATA_DIR
from recoglib.sim.objects import ObjectSpec

__all__ = ["LOC_CATALOGUE", "LocObject", "load_loc_catalogue", "loc_catalogue_digest"]

#: The chapter's catalogue.
LOC_CATALOGUE = DATA_DIR / "catalogues" / "loc_objects.toml"

_FIELDS = (Field("number", int, REQUIRED), Field("note", str, ""))


@dataclass(frozen=True)
class LocObject:
    """One object to recognise: its Table 8.1 ``number``, a ``note`` and the simulator spec."""

    number: int
    note: str
    spec: ObjectSpec

    @property
    def name(self) -> str:
        """The object's name (its spec's ``name``)."""
        return self.spec.name

    @property
    def label(self) -> str:
        """The class label the classifiers use: ``"obj01"`` ... ``"obj19"``."""
        return f"obj{self.number:02d}"

    @property
    def mass(self) -> float:
        """True mass (kg): volume times the material's density."""
        return float(self.spec.true_mass)

    @property
    def dims_mm(self) -> np.ndarray:
        """True bounding-box dimensions D1 >= D2 >= D3 (mm)."""
        return -np.sort(-np.asarray(self.spec.extents, dtype=float) * 1000.0)


def loc_catalogue_digest(path: str | Path = LOC_CATALOGUE) -> str:
    """SHA-256 (first 16 hex digits) of the catalogue file, for cache keys."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def load_loc_catalogue(path: str | Path = LOC_CATALOGUE) -> list[LocObject]:
    """The catalogue's objects in file order; ValueError naming the object for a bad entry."""
    path = Path(path)
    out = []
    for entry in load_catalogue(path, _FIELDS):
        if entry["number"] <= 0:
            raise ValueError(
                f"catalogue {path.name}: object {entry.name!r} needs a positive 'number', got {entry['number']}"
            )
        out.append(LocObject(int(entry["number"]), str(entry["note"]), entry.spec))
    numbers = [o.number for o in out]
    if len(set(numbers)) != len(numbers):
        raise ValueError(f"catalogue {path.name}: object numbers repeat: {numbers}")
    return out
