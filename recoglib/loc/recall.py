"""Recall, the third stage of the thesis's recognition scheme: remembering individual objects.

Recognition names what kind of object this is; *recall* identifies the very object met before
(the thesis's example: not just a wine bottle, but the one bought yesterday), and with it the
exact value of what was measured then, above all its weight, before the object is lifted again
{cite}`thesis_ch8`. The thesis describes the stage and leaves it unbuilt.

:class:`EpisodicMemory` keeps one record per *encounter* in the embedded SQLite store of
:class:`recoglib.memory.MemoryStore` (collection ``"loc_encounters"``): the recognised label, the
visual features seen, where on the table the object stood (m, world x and y) and the weight
measured. :meth:`EpisodicMemory.recall` answers, for a recognised object seen at a place, the
stored encounter of that label nearest to the place, if one lies within ``radius``.
:func:`grip_force` turns a weight into the squeeze a two-sided grip needs to hold it, so the hand
can be set before lifting.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from recoglib.memory import MemoryStore
from recoglib.sim.ft_sensor import GRAVITY
from recoglib.validation import ArgumentTypeError, real
from recoglib.validation import label as _label

__all__ = ["COLLECTION", "MAX_WEIGHT", "PLACE_RANGE", "Encounter", "EpisodicMemory", "grip_force"]

COLLECTION = "loc_encounters"
"""The store's collection of LOC encounters."""

MAX_WEIGHT = 20.0
"""Heaviest weight (kg) an encounter may record: twice the arm's payload. More is a unit mistake
(grams given as kilograms)."""

PLACE_RANGE = 3.0
"""Largest distance (m) from the robot's base along x or y of a place on the table: the arm reaches
about 1 m. More is a unit mistake (millimetres given as metres)."""


@dataclass(frozen=True)
class Encounter:
    """One stored encounter: store ``id``, ``label``, visual ``features``, ``where`` (x, y in m), ``weight`` (kg)."""

    id: int
    label: str
    features: np.ndarray
    where: tuple[float, float]
    weight: float


def _where(value) -> tuple[float, float]:
    try:
        w = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ArgumentTypeError(f"where must be two finite numbers (x, y in m), got {value!r}") from None
    if w.shape != (2,) or not np.all(np.isfinite(w)):
        raise ValueError(f"where must be two finite numbers (x, y in m), got {value!r}")
    if np.abs(w).max() > PLACE_RANGE:
        raise ValueError(
            f"where must lie within {PLACE_RANGE:g} m of the robot along x and y (a place on the table, in "
            f"metres), got {tuple(float(v) for v in w)}: millimetres given as metres?"
        )
    return float(w[0]), float(w[1])


class EpisodicMemory:
    """Encounters with individual objects, kept in a :class:`~recoglib.memory.MemoryStore`.

    ``store`` is a MemoryStore, or a path (``":memory:"`` for a store in memory only) to open one.
    """

    def __init__(self, store: MemoryStore | str | Path = ":memory:"):
        self.store = store if isinstance(store, MemoryStore) else MemoryStore(store)
        self._places: dict[str, tuple[np.ndarray, np.ndarray]] = {}

    def _places_of(self, label: str) -> tuple[np.ndarray, np.ndarray]:
        """``(ids, where)`` of the label's encounters, read from the store once and kept while the
        store holds as many encounters of the label (another writer's additions are seen)."""
        cached = self._places.get(label)
        if cached is None or len(cached[0]) != self.store.count(COLLECTION, label):
            found = self.store.records(COLLECTION, label=label)
            ids = np.array([r.id for r in found], dtype=np.int64)
            where = np.array([r.meta["where"] for r in found], dtype=float).reshape(-1, 2)
            cached = self._places[label] = (ids, where)
        return cached

    def _encounter(self, record) -> Encounter:
        return Encounter(
            record.id, record.label, np.asarray(record.array), tuple(record.meta["where"]), float(record.meta["weight"])
        )

    def remember(self, label: str, features, where, weight: float) -> int:
        """Store an encounter; returns its id."""
        _label("label", label)
        try:
            f = np.asarray(features, dtype=float)
        except (TypeError, ValueError):
            raise ArgumentTypeError(
                f"features must be a non-empty 1-D array of finite numbers, got {features!r}"
            ) from None
        if f.ndim != 1 or f.size == 0 or not np.all(np.isfinite(f)):
            raise ValueError(f"features must be a non-empty 1-D array of finite numbers, got shape {f.shape}")
        weight = real("weight", weight, unit="kg")
        if not weight > 0:
            raise ValueError(f"weight must be positive (kg), got {weight}")
        if weight > MAX_WEIGHT:
            raise ValueError(
                f"weight must be at most {MAX_WEIGHT:g} kg (a table-top object), got {weight} kg: grams given as kg?"
            )
        x, y = _where(where)
        self._places.pop(label, None)
        return self.store.add(COLLECTION, label, f, meta={"where": [x, y], "weight": float(weight)})

    def encounters(self, label: str | None = None) -> list[Encounter]:
        """Stored encounters (of ``label``, or all), oldest first."""
        return [self._encounter(r) for r in self.store.records(COLLECTION, label=label)]

    def recall(self, label: str, where, radius: float = 0.05) -> Encounter | None:
        """The encounter of ``label`` stored nearest to ``where`` within ``radius`` (m), or None.

        The places of the label's encounters are read from the store once (through its index on
        collection and label) and kept; the distances to ``where`` are computed at once and only
        the nearest encounter is read back. Of equally near encounters the latest wins.
        """
        _label("label", label)
        radius = real("radius", radius, unit="m")
        if not radius > 0:
            raise ValueError(f"radius must be positive (m), got {radius}")
        p = np.asarray(_where(where))
        ids, places = self._places_of(label)
        if not len(ids):
            return None
        d = np.hypot(*(places - p).T)
        last = len(d) - 1 - int(np.argmin(d[::-1]))  # of equally near encounters, the latest
        return self._encounter(self.store.get(int(ids[last]))) if d[last] <= float(radius) else None

    def close(self) -> None:
        """Close the memory's store."""
        self.store.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def grip_force(mass: float, friction: float = 0.8, safety: float = 2.0, g: float = GRAVITY) -> float:
    """Squeeze (N) a grip with two opposing contact sides needs to hold ``mass`` (kg) by friction.

    Each side's friction carries up to ``friction`` times the squeeze, so holding the weight
    ``m g`` needs ``m g / (2 friction)``; ``safety`` multiplies that for swings and slips.
    """
    for name, v in (("mass", mass), ("friction", friction), ("safety", safety)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be positive, got {float(v)}")
    return float(safety * mass * g / (2.0 * friction))
