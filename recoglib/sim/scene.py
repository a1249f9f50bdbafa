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

The table top is one flat colour unless its :class:`TableSpec` carries a ``top_texture``;
:data:`WOOD_TOP` is the texture of a real light hardwood top (:data:`WOOD_TABLE` the table
that wears it). A stereo head needs it: with a flat-coloured top it finds nothing to match
on the table, and the table-top pipeline segments a fifth of each object (chapter 8's sensor ablation).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pybullet as p

from recoglib.cache import cached
from recoglib.paths import cache_dir
from recoglib.sim.textures import TextureSpec, renderer_texture, texture_path

__all__ = ["BACKGROUNDS", "SKY", "SceneBodies", "TABLE", "TableSpec", "WOOD_TABLE", "WOOD_TOP", "build_scene"]

BACKGROUNDS = {
    # name: (table top, table sides, floor, backdrop), RGBA; see also SKY
    "black": ((0.02, 0.02, 0.02, 1.0), (0.05, 0.05, 0.05, 1.0), (0.03, 0.03, 0.03, 1.0), (0.0, 0.0, 0.0, 1.0)),
    "lab": ((0.72, 0.58, 0.42, 1.0), (0.55, 0.43, 0.30, 1.0), (0.55, 0.56, 0.58, 1.0), (0.86, 0.86, 0.84, 1.0)),
}


@dataclass(frozen=True)
class TableSpec:
    """A table: centre of its top in the world xy-plane (m), top size along x and y (m), top height (m).

    ``friction`` is the top's Coulomb coefficient; the backdrop stands ``backdrop_gap`` (m) behind
    the far edge and is ``backdrop_height`` (m) tall. ``top_texture`` (a
    :class:`~recoglib.sim.textures.TextureSpec` with its own seed, or None for the background's
    flat colour) is drawn over the top, its u axis along the table's y (its long side); it is
    left out of the cache keys while None, so the flat table keeps its keys.
    """

    centre: tuple[float, float] = (0.70, 0.0)
    size: tuple[float, float] = (0.70, 0.90)
    height: float = 0.15
    friction: float = 0.6
    backdrop_gap: float = 0.30
    backdrop_height: float = 1.5
    top_texture: TextureSpec | None = field(default=None, metadata={"cache_key": "omit_if_default"})

    def __post_init__(self):
        if self.top_texture is not None:
            if not isinstance(self.top_texture, TextureSpec):
                raise ValueError(f"top_texture must be a TextureSpec or None, got {type(self.top_texture).__name__}")
            if self.top_texture.seed is None:
                raise ValueError("top_texture needs its own seed (a table keeps one look from scene to scene)")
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

WOOD_TOP = TextureSpec(
    kind="veneer",
    colors=((0.78, 0.63, 0.46), (0.60, 0.45, 0.30)),
    scale=90.0,
    seed=0,
    size=1024,
)
"""A light hardwood (beech or oak) veneer table top, as real lab and kitchen tables have.

- Colours: early wood a light beech brown (0.78, 0.63, 0.46), late wood about a quarter darker
  (0.60, 0.45, 0.30): the contrast of a ring's late wood against its early wood in those woods;
  the ``"lab"`` background's flat top colour lies between them.
- Figure: 90 late-wood bands across the 0.9 m top (10 mm apart), bent into flat-sawn arcs, with
  fibre streaks and ray flecks (the ``veneer`` texture kind): growth rings are 2-5 mm wide in
  beech and oak, and a flat-sawn cut widens them where it meets them at a shallow angle.
- 1024 x 1024 texels over 0.9 x 0.7 m: 0.7-0.9 mm per texel, finer than a camera pixel at the
  chapters' distances (about 1.5 mm at 0.5 m for a 320-pixel image over 50 deg).
- Seed 0: one table, the same in every scene.

Not tuned to a result: the values are what such a top looks like."""

WOOD_TABLE = replace(TABLE, top_texture=WOOD_TOP)
"""The rig's table with the :data:`WOOD_TOP` texture."""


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


def _top_quad(sx: float, sy: float) -> Path:
    """An OBJ file (in the cache, :func:`recoglib.cache.cached`) of the table top's face: a quad of
    ``sx`` x ``sy`` m at z = 0, facing up, with texture coordinates u = (y + sy/2) / sy and
    v = (x + sx/2) / sx."""
    hx, hy = sx / 2, sy / 2
    text = (
        "# recoglib table top\n"
        f"v {-hx:.6f} {-hy:.6f} 0\nv {hx:.6f} {-hy:.6f} 0\nv {hx:.6f} {hy:.6f} 0\nv {-hx:.6f} {hy:.6f} 0\n"
        "vt 0 0\nvt 0 1\nvt 1 1\nvt 1 0\nvn 0 0 1\n"
        "f 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n"
    )
    name = f"table_top_{sx:.4f}_{sy:.4f}"
    return cached(cache_dir("scene") / f"{name}.obj", {"table_top": name}, lambda tmp: tmp.write_text(text))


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
    # (one body, so the camera's segmentation labels both "table"); a textured top is a quad mesh
    # whose texture coordinates span the top (u along y, v along x), over sides 0.5 mm lower
    plate = 0.01
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=(sx / 2, sy / 2, table.height / 2), physicsClientId=c)
    if table.top_texture is None:
        vis = p.createVisualShapeArray(
            shapeTypes=[p.GEOM_BOX, p.GEOM_BOX],
            halfExtents=[(sx / 2, sy / 2, (table.height - plate) / 2), (sx / 2, sy / 2, plate / 2)],
            rgbaColors=[side_rgba, top_rgba],
            visualFramePositions=[(0, 0, -plate / 2), (0, 0, (table.height - plate) / 2)],
            physicsClientId=c,
        )
    else:
        below = 0.0005
        vis = p.createVisualShapeArray(
            shapeTypes=[p.GEOM_BOX, p.GEOM_MESH],
            halfExtents=[(sx / 2, sy / 2, (table.height - below) / 2), (0, 0, 0)],
            fileNames=["", str(_top_quad(sx, sy))],
            rgbaColors=[side_rgba, (1, 1, 1, 1)],
            visualFramePositions=[(0, 0, -below / 2), (0, 0, table.height / 2)],
            physicsClientId=c,
        )
    body = p.createMultiBody(0.0, col, vis, basePosition=(cx, cy, table.height / 2), physicsClientId=c)
    p.changeDynamics(body, -1, lateralFriction=table.friction, physicsClientId=c)
    if table.top_texture is not None:
        tid = p.loadTexture(str(renderer_texture(texture_path(table.top_texture))), physicsClientId=c)
        p.changeVisualShape(body, -1, shapeIndex=1, textureUniqueId=tid, physicsClientId=c)
    x_back = cx + sx / 2 + table.backdrop_gap
    backdrop = _box_body(
        c, (0.01, 1.5, table.backdrop_height / 2), (x_back, cy, table.backdrop_height / 2), back_rgba, 0.5
    )
    return SceneBodies(floor=floor, table=body, backdrop=backdrop, table_spec=table, background=background)
