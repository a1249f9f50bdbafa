"""The chapter's object database: the 14 household categories of Madry et al. (2012, section
IV-A), 10 instances each, drawn from the rig's seeded generators (:mod:`recoglib.sim.shapes`,
:func:`recoglib.sim.objects.category_instance`) and kept in the shared TOML catalogue format
(``data/catalogues/cues_household.toml``), read by the shared loader.

Each table holds :class:`~recoglib.sim.ObjectSpec` fields plus the chapter's own ``instance``
(0-9) field; the ``category`` field is the paper's category. :func:`write_catalogue` builds the
file from the generators (``python -m recoglib.cues.catalogue``), :func:`load_cue_catalogue`
reads it back. :func:`cue_objects` gives the database of an object world
(:class:`recoglib.sim.ObjectWorld`): v1, the default, is this file; v2 and the held-out family
are drawn from :func:`recoglib.sim.world_instance` with the same seed, categories and instances.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from recoglib.catalogue import Field, load_catalogue
from recoglib.paths import DATA_DIR
from recoglib.sim import ObjectSpec
from recoglib.sim.appearance import WORLD_V1, ObjectWorld, world_instance
from recoglib.sim.objects import category_instance

__all__ = [
    "CATALOGUE_PATH",
    "CUE_CATEGORIES",
    "INSTANCES",
    "CueObject",
    "cue_objects",
    "load_cue_catalogue",
    "write_catalogue",
]

#: The 14 categories of the paper, in its order, as the rig's ``household`` set labels them.
CUE_CATEGORIES = (
    "ball",
    "bottle",
    "box",
    "can",
    "car",
    "citrus",
    "mug",
    "animal",
    "mobile",
    "screwdriver",
    "tissue",
    "toilet_paper",
    "tube",
    "root_vegetable",
)
#: Instances per category.
INSTANCES = 10
CATALOGUE_PATH = DATA_DIR / "catalogues" / "cues_household.toml"
_SEED = 12


@dataclass(frozen=True)
class CueObject:
    """One database object: its spec, category and instance number."""

    spec: ObjectSpec
    category: str
    instance: int

    @property
    def name(self) -> str:
        """The object's name (its spec's ``name``)."""
        return self.spec.name


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(round(value, 4))
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + " }"
    raise ValueError(f"cannot write {type(value).__name__} to TOML: {value!r}")


def write_catalogue(path: str | Path = CATALOGUE_PATH, seed: int = _SEED) -> Path:
    """Write the 14 x 10 objects drawn with ``category_instance("household", ...)`` (seed ``seed``)."""
    lines = [
        "# Objects of the 2D-3D cue-integration chapter (notebooks/08_cue_integration.ipynb): the 14",
        "# household categories of Madry et al. (2012, section IV-A), 10 instances each, drawn from the rig's",
        f"# seeded generators by recoglib.sim.objects.category_instance('household', category, instance, seed={seed}).",
        "# Written by `python -m recoglib.cues.catalogue`; read by recoglib.cues.load_cue_catalogue.",
        "# Fields: ObjectSpec fields (see data/catalogues/rig_demo.toml) plus this chapter's `instance` (0-9).",
        "",
    ]
    for cat in CUE_CATEGORIES:
        for k in range(INSTANCES):
            spec = category_instance("household", cat, k, seed=seed)
            lines.append(f"[{spec.name}]")
            lines.append(f"instance = {k}")
            for key, value in spec.to_dict().items():
                lines.append(f"{key} = {_toml(value)}")
            lines.append("")
    p = Path(path)
    p.write_text("\n".join(lines), encoding="utf-8")
    return p


#: The chapter field of the catalogue.
CUE_FIELDS = (Field("instance", int, minimum=0, doc="instance number within the category (0-9)"),)


def load_cue_catalogue(path: str | Path = CATALOGUE_PATH) -> list[CueObject]:
    """The database objects, category by category, instance by instance (the shared loader,
    :func:`recoglib.catalogue.load_catalogue`, with the chapter's ``instance`` field)."""
    out = []
    for entry in load_catalogue(path, CUE_FIELDS):
        if entry.spec.category not in CUE_CATEGORIES:
            raise ValueError(
                f"catalogue {Path(path).name}: object {entry.name!r} has unknown category "
                f"{entry.spec.category!r}; expected one of {list(CUE_CATEGORIES)}"
            )
        out.append(CueObject(entry.spec, entry.spec.category, entry["instance"]))
    return out


def cue_objects(world: ObjectWorld | str = WORLD_V1, instances: int = INSTANCES) -> list[CueObject]:
    """The database objects of ``world``, category by category: v1 is :func:`load_cue_catalogue`
    (the committed file, unchanged); another world's objects are
    ``world_instance(world, "household", category, k, seed)`` for ``k < instances`` with the
    catalogue's seed, named like v1's (``ball_00``), so each stands at the same place."""
    world = world if isinstance(world, ObjectWorld) else ObjectWorld(world)
    if isinstance(instances, bool) or not isinstance(instances, int) or not 1 <= instances <= INSTANCES:
        raise ValueError(f"instances must be an int from 1 to {INSTANCES}, got {instances!r}")
    if world.version == "v1":
        return [o for o in load_cue_catalogue() if o.instance < instances]
    return [
        CueObject(world_instance(world, "household", cat, k, seed=_SEED), cat, k)
        for cat in CUE_CATEGORIES
        for k in range(instances)
    ]


if __name__ == "__main__":
    print(write_catalogue())
