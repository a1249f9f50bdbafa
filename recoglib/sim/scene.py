"""The rig's surroundings: floor, the table in front of the robot, and the backdrop.

World frame: ``z`` up, the robot base at the origin, the table in front of the robot along +x.
The table is a solid block whose top is ``height`` above the floor (0.15 m by default: the
PA10-7C stands on the floor here, so that height puts the table top about 0.17 m below the
shoulder, where the arm reaches it from above with the hand pointing down and from the side
with the hand horizontal). Its near edge is 0.35 m in front of the base axis, clear of the
shoulder column; the default object place is ``TABLE.centre``.

Backgrounds. ``"black"``: black table top, floor and a black backdrop standing behind the
table -- the thesis chapter presents light objects on a black background to make segmentation
easy (section 8.5.1). ``"lab"``: a light wooden table top, grey floor, a pale wall behind.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as p

__all__ = ["BACKGROUNDS", "SKY", "SceneBodies", "TABLE", "TableSpec", "build_scene"]

BACKGROUNDS = {
    # name: (table top, table sides, floor, backdrop), RGBA; see also SKY
    "black": ((0.02, 0.02, 0.02, 1.0), (0.05, 0.05, 0.05, 1.0), (0.03, 0.03, 0.03, 1.0), (0.0, 0.0, 0.0, 1.0)),
    "lab": ((0.72, 0.58, 0.42, 1.0), (0.55, 0.43, 0.30, 1.0), (0.55, 0.56, 0.58, 1.0), (0.86, 0.86, 0.84, 1.0)),
}


@dataclass(frozen=True)
class TableSpec:
    """A table: centre of its top in the world xy-plane (m), top size along x and y (m), top height (m).

    ``friction`` is the top's Coulomb coefficient; the backdrop stands ``backdrop_gap`` (m) behind
    the far edge and is ``backdrop_height`` (m) tall.
    """

    centre: tuple[float, float] = (0.70, 0.0)
    size: tuple[float, float] = (0.70, 0.90)
    height: float = 0.15
    friction: float = 0.6
    backdrop_gap: float = 0.30
    backdrop_height: float = 1.5

    def __post_init__(self):
        c = np.asarray(self.centre, dtype=float)
        s = np.asarray(self.size, dtype=float)
        if c.shape != (2,) or not np.all(np.isfinite(c)):
            raise ValueError(f"table centre must be two finite numbers (x, y), got {self.centre!r}")
        if s.shape != (2,) or not np.all(s > 0):
            raise ValueError(f"table size must be two positive numbers (m), got {self.size!r}")
        for name in ("height", "friction", "backdrop_height"):
            if not np.isfinite(getattr(self, name)) or getattr(self, name) <= 0:
                raise ValueError(f"table {name} must be positive, got {getattr(self, name)!r}")
        if c[0] - s[0] / 2 < 0.15:
            raise ValueError(
                f"the table's near edge must be at least 0.15 m in front of the robot base, "
                f"got x = {c[0] - s[0] / 2:.3f} m"
            )

    @property
    def top_z(self) -> float:
        """World z of the table top (m): its ``height``."""
        return float(self.height)

    @property
    def x_range(self) -> tuple[float, float]:
        """``(min, max)`` world x of the top (m)."""
        return (self.centre[0] - self.size[0] / 2, self.centre[0] + self.size[0] / 2)

    @property
    def y_range(self) -> tuple[float, float]:
        """``(min, max)`` world y of the top (m)."""
        return (self.centre[1] - self.size[1] / 2, self.centre[1] + self.size[1] / 2)

    def contains(self, xy, margin: float = 0.0) -> bool:
        """Whether the point ``xy`` lies on the table top, at least ``margin`` (m) from its edges."""
        x, y = float(xy[0]), float(xy[1])
        (x0, x1), (y0, y1) = self.x_range, self.y_range
        return x0 + margin <= x <= x1 - margin and y0 + margin <= y <= y1 - margin


SKY = {"black": (0, 0, 0), "lab": (205, 210, 215)}
"""What a camera sees where its ray hits nothing (8-bit RGB), per background."""

TABLE = TableSpec()


@dataclass(frozen=True)
class SceneBodies:
    """Pybullet body ids of the static scene."""

    floor: int
    table: int
    backdrop: int
    table_spec: TableSpec
    background: str


def _box_body(client: int, half, position, rgba, friction: float) -> int:
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=client)
    body = p.createMultiBody(0.0, col, vis, basePosition=position, physicsClientId=client)
    p.changeDynamics(body, -1, lateralFriction=friction, physicsClientId=client)
    return body


def build_scene(client_id: int, background: str = "black", table: TableSpec = TABLE) -> SceneBodies:
    """Create floor, table and backdrop in ``client_id``; ``background`` is ``"black"`` or ``"lab"``."""
    if background not in BACKGROUNDS:
        raise ValueError(f"background must be one of {sorted(BACKGROUNDS)}, got {background!r}")
    if not isinstance(table, TableSpec):
        raise ValueError(f"table must be a TableSpec, got {type(table).__name__}")
    top_rgba, side_rgba, floor_rgba, back_rgba = BACKGROUNDS[background]
    c = client_id
    floor = _box_body(c, (3.0, 3.0, 0.01), (0.0, 0.0, -0.01), floor_rgba, 0.8)
    cx, cy = table.centre
    sx, sy = table.size
    # the table: a block to the floor, drawn as its sides plus a thin top plate in the top colour
    # (one body, so the camera's segmentation labels both "table")
    plate = 0.01
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=(sx / 2, sy / 2, table.height / 2), physicsClientId=c)
    vis = p.createVisualShapeArray(
        shapeTypes=[p.GEOM_BOX, p.GEOM_BOX],
        halfExtents=[(sx / 2, sy / 2, (table.height - plate) / 2), (sx / 2, sy / 2, plate / 2)],
        rgbaColors=[side_rgba, top_rgba],
        visualFramePositions=[(0, 0, -plate / 2), (0, 0, (table.height - plate) / 2)],
        physicsClientId=c,
    )
    body = p.createMultiBody(0.0, col, vis, basePosition=(cx, cy, table.height / 2), physicsClientId=c)
    p.changeDynamics(body, -1, lateralFriction=table.friction, physicsClientId=c)
    x_back = cx + sx / 2 + table.backdrop_gap
    backdrop = _box_body(
        c, (0.01, 1.5, table.backdrop_height / 2), (x_back, cy, table.backdrop_height / 2), back_rgba, 0.5
    )
    return SceneBodies(floor=floor, table=body, backdrop=backdrop, table_spec=table, background=background)
