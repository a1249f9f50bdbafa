"""Procedural object categories: a seed draws one instance of a bottle, a mug, a fork, a car...

Each generator builds a :class:`~recoglib.sim.mesh.Mesh` from a handful of shape parameters.
Every parameter has a range (:data:`CATEGORY_RANGES`); a parameter left as ``None`` is drawn
uniformly from its range with ``recoglib.rng(seed)``, always in the same order, so fixing one
parameter does not change the others. Instances of a category therefore vary the way real ones
do: proportions, wall thickness, handle size, number of tines.

Conventions: metres; the object stands (or lies) in its natural resting pose with its lowest
point at z = 0; revolved bodies have their axis on z. Open containers (mug, bowl, plate, vase)
are solid walls, so their volume is the material's and ``density`` can be the material's.
Closed containers (bottle, flask, teapot) are hollow: an outer surface plus an inner one with
reversed winding (:meth:`Mesh.flipped`), so they too weigh what their walls weigh when empty.
Collision pieces follow the concavities (see :mod:`recoglib.sim.mesh`).

Two category sets come from the source papers: :data:`RESTAURANT` (Kasaei et al. 2015:
Bottle, Bowl, Flask, Fork, Knife, Mug, Plate, Spoon, Teapot, Vase) and :data:`HOUSEHOLD`
(Madry et al. 2012: 14 everyday categories), each mapping a category label to its generator.

**Worlds** (issue 24; :mod:`recoglib.sim.appearance`). The ranges above are world v1's, today's
and the default. Every category generator also has a world v2 version, ``v2_<name>``: the same
shape function with the ranges of ``data/catalogues/shape_ranges.toml`` (:data:`V2_RANGES`, each
from the real objects its ``source`` names), texture coordinates laid out for the v2 textures
(:func:`atlas_uv`: body and part tiles, :data:`PART_ROLES`) and a seeded free-form deformation
(:mod:`recoglib.sim.deform`, :data:`DEFORMATION`); and a held-out version, ``heldout_<name>``
(:data:`HELDOUT_RANGES`, a stronger deformation) for transfer tests. :data:`WORLD_GENERATORS` names
them per world.
"""

from __future__ import annotations

import functools
import inspect
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from scipy.interpolate import PchipInterpolator

from recoglib import rng
from recoglib.paths import DATA_DIR, read_toml
from recoglib.sim.deform import deform_mesh, random_lattice
from recoglib.sim.generators import (
    bumpy_sphere,
    cylinder_mesh,
    extrude,
    loft,
    register_generator,
    revolve,
    rounded_box,
    seamed_ball,
    sweep_tube,
    uv_sphere,
)
from recoglib.sim.mesh import Mesh, compose, vertex_normals

__all__ = [
    "BODY_V0",
    "CATEGORY_RANGES",
    "DEFORMATION",
    "HELDOUT_RANGES",
    "PART_ROLES",
    "PART_ROLES_ORDER",
    "SHAPE_RANGES_PATH",
    "V2_RANGES",
    "WORLD_GENERATORS",
    "atlas_uv",
    "load_shape_ranges",
    "parse_shape_ranges",
    "PALETTES",
    "STYLES",
    "HOUSEHOLD",
    "RESTAURANT",
    "animal",
    "ball",
    "bottle",
    "bowl",
    "can",
    "car",
    "carton",
    "citrus",
    "draw_params",
    "flask",
    "fork",
    "knife",
    "mug",
    "phone",
    "plate",
    "root_vegetable",
    "screwdriver",
    "spoon",
    "teapot",
    "tissue_box",
    "toilet_roll",
    "tube",
    "vase",
]

CATEGORY_RANGES: dict[str, dict[str, tuple]] = {}
"""Per generator: parameter -> (low, high) for a uniform draw, or ("choice", options...)."""
_BUILDERS: dict[str, Callable[..., Mesh]] = {}  # generator -> its shape function (parameters drawn)


def draw_params(ranges: dict[str, tuple], seed: int, overrides: dict[str, Any]) -> dict[str, Any]:
    """Draw every parameter of ``ranges`` from ``rng(seed)`` in order; ``overrides`` win.

    A range is ``(low, high)`` (uniform float), ``("int", low, high)`` (inclusive integer) or
    ``("choice", a, b, ...)``. All draws are made even for overridden parameters, so the
    remaining ones do not depend on which were fixed. Returns the parameters and the
    generator, whose stream continues for any further randomness of the shape.
    """
    unknown = set(overrides) - set(ranges)
    if unknown:
        raise ValueError(f"unknown parameter(s) {sorted(unknown)}; this shape takes {sorted(ranges)}")
    g = rng(seed)
    out: dict[str, Any] = {}
    for name, spec in ranges.items():
        if spec[0] == "choice":
            value: Any = spec[1 + int(g.integers(len(spec) - 1))]
        elif spec[0] == "int":
            value = int(g.integers(spec[1], spec[2] + 1))
        else:
            value = float(g.uniform(spec[0], spec[1]))
        given = overrides.get(name)
        if given is not None:
            if spec[0] == "choice" and given not in spec[1:]:
                raise ValueError(f"parameter {name!r} must be one of {list(spec[1:])}, got {given!r}")
            if spec[0] != "choice":
                if isinstance(given, bool) or not isinstance(given, (int, float, np.integer, np.floating)):
                    raise ValueError(f"parameter {name!r} must be a number, got {given!r}")
                if spec[0] == "int" and int(given) != given:
                    raise ValueError(f"parameter {name!r} must be an integer, got {given!r}")
                if not math.isfinite(float(given)) or float(given) <= 0:
                    raise ValueError(f"parameter {name!r} must be positive, got {given!r}")
                given = int(given) if spec[0] == "int" else float(given)
            value = given
        out[name] = value
    out["_rng"] = g
    return out


def _category(name: str, **ranges: tuple) -> Callable[[Callable[..., Mesh]], Callable[..., Mesh]]:
    """Declare a category generator: parameters default to draws from ``ranges``."""

    def deco(build: Callable[..., Mesh]) -> Callable[..., Mesh]:
        @functools.wraps(build)
        def generator(seed: int = 0, **overrides: Any) -> Mesh:
            params = draw_params(ranges, seed, overrides)
            return build(**params)

        params = [inspect.Parameter(k, inspect.Parameter.KEYWORD_ONLY, default=None) for k in ranges]
        params.append(inspect.Parameter("seed", inspect.Parameter.KEYWORD_ONLY, default=0))
        generator.__signature__ = inspect.Signature(params)  # type: ignore[attr-defined]
        lines = [f"    {k}: {_range_text(v)}" for k, v in ranges.items()]
        generator.__doc__ = (
            (build.__doc__ or "") + "\n\n    Parameter ranges (drawn when None):\n" + "\n".join(lines) + "\n"
        )
        CATEGORY_RANGES[name] = dict(ranges)
        _BUILDERS[name] = build
        register_generator(name)(generator)
        return generator

    return deco


def _range_text(spec: tuple) -> str:
    if spec[0] == "choice":
        return "one of " + ", ".join(repr(s) for s in spec[1:])
    if spec[0] == "int":
        return f"integer {spec[1]} to {spec[2]}"
    return f"{spec[0]:g} to {spec[1]:g}"


# ----------------------------------------------------------------------------------------------
# profile helpers (2-D polylines of (r, z) points)
# ----------------------------------------------------------------------------------------------


def _arc(cx: float, cz: float, radius: float, a0: float, a1: float, n: int) -> np.ndarray:
    """Points on a circular arc in the (r, z) plane from angle a0 to a1 (radians), n points."""
    a = np.linspace(a0, a1, n)
    return np.stack([cx + radius * np.cos(a), cz + radius * np.sin(a)], 1)


def _join(*pieces: np.ndarray) -> np.ndarray:
    """Concatenate polyline pieces, dropping points that repeat the previous one."""
    p = np.concatenate([np.atleast_2d(np.asarray(q, dtype=float)) for q in pieces])
    keep = np.concatenate([[True], np.linalg.norm(np.diff(p, axis=0), axis=1) > 1e-9])
    return p[keep]


def _smooth_r(z_ctrl: np.ndarray, r_ctrl: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Radius as a shape-preserving (PCHIP) interpolant of control points, sampled at ``z``."""
    return PchipInterpolator(np.asarray(z_ctrl, float), np.asarray(r_ctrl, float))(z)


def _offset_left(poly: np.ndarray, t: float) -> np.ndarray:
    """Offset a polyline by ``t`` to its left (into the solid for a CCW profile), mitred."""
    d = np.diff(poly, axis=0)
    n = np.stack([-d[:, 1], d[:, 0]], 1) / np.linalg.norm(d, axis=1, keepdims=True)
    n_in = np.vstack([n[:1], n])  # normal of the segment arriving at each point
    n_out = np.vstack([n, n[-1:]])  # normal of the segment leaving it
    denom = np.maximum(1.0 + np.einsum("ij,ij->i", n_in, n_out), 0.25)
    return poly + t * (n_in + n_out) / denom[:, None]


def _open_shell(outer: np.ndarray, wall: float, rim_points: int = 7) -> np.ndarray:
    """Profile of an open container: the ``outer`` polyline from the axis at the bottom to the
    rim, a rounded rim of diameter ``wall``, and the inside surface back down to the axis."""
    inner = _offset_left(outer, wall)
    inner[0, 0] = 0.0
    P, Q = outer[-1], inner[-1]
    C = 0.5 * (P + Q)
    tangent = outer[-1] - outer[-2]
    tangent = tangent / np.linalg.norm(tangent)
    u = (P - C) / np.linalg.norm(P - C)
    phi = np.linspace(0, np.pi, rim_points)[1:-1]
    rim = C + 0.5 * wall * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * tangent)
    return _join(outer, rim, inner[::-1])


def _closed_shell(outer: np.ndarray, wall: float) -> Mesh:
    """A hollow closed body: the solid of revolution of ``outer`` (axis to axis) minus the
    cavity bounded by its inward offset by ``wall``."""
    inner = _offset_left(outer, wall)
    inner[0, 0] = 0.0
    inner[-1, 0] = 0.0
    return compose([revolve(outer), revolve(inner).flipped()])


def _base_fillet(radius: float, fillet: float, n: int = 6) -> np.ndarray:
    """Bottom of a flat-based body: from the axis to a rounded edge ending vertical at r=radius."""
    return _join([[0.0, 0.0]], _arc(radius - fillet, fillet, fillet, -np.pi / 2, 0.0, n))


def _c_handle(top: np.ndarray, bottom: np.ndarray, reach: float, tube: float, aspect: float, steps: int = 24) -> Mesh:
    """A C-shaped handle in the xz plane from ``top`` to ``bottom`` (3-D points inside a body
    wall), bulging ``reach`` metres towards +x: a tube (semi-axis ``tube`` in the plane,
    ``tube * aspect`` across it) on a cubic Bezier that leaves and re-enters the wall along x,
    so its end caps lie flat inside the wall."""
    top, bottom = np.asarray(top, float), np.asarray(bottom, float)
    gap = top[2] - bottom[2]
    p1 = top + np.array([1.33 * reach, 0.0, 0.2 * gap])
    p2 = bottom + np.array([1.33 * reach, 0.0, -0.2 * gap])
    t = np.linspace(0, 1, steps + 1)[:, None]
    path = (1 - t) ** 3 * top + 3 * (1 - t) ** 2 * t * p1 + 3 * (1 - t) * t**2 * p2 + t**3 * bottom
    return sweep_tube(path, tube, segments=24, aspect=aspect, up=(0.0, 0.0, 1.0))


# ----------------------------------------------------------------------------------------------
# containers (restaurant and household)
# ----------------------------------------------------------------------------------------------


@_category(
    "bottle",
    height=(0.18, 0.30),
    radius=(0.028, 0.042),
    neck_radius=(0.011, 0.015),
    neck_fraction=(0.16, 0.28),
    shoulder_fraction=(0.10, 0.22),
    bulge=(0.0, 0.12),
    wall=(0.0015, 0.0028),
    cap_height=(0.012, 0.02),
)
def bottle(*, height, radius, neck_radius, neck_fraction, shoulder_fraction, bulge, wall, cap_height, _rng) -> Mesh:
    """A capped bottle: flat base with a rounded edge, a body that may bulge, a smooth shoulder,
    a straight neck and a screw cap; hollow with walls ``wall`` thick."""
    f = max(0.18 * radius, 2 * wall)
    z_neck_top = height - cap_height + 0.005
    z_shoulder_end = height - cap_height - neck_fraction * height
    z_body_end = z_shoulder_end - shoulder_fraction * height
    s = np.linspace(0, 1, 12)[1:]
    zb = f + (z_body_end - f) * s
    body = np.stack([radius * (1 + bulge * np.sin(np.pi * s)), zb], 1)
    s2 = np.linspace(0, 1, 14)[1:]
    shoulder = np.stack(
        [
            neck_radius + (radius - neck_radius) * 0.5 * (1 + np.cos(np.pi * s2)),
            z_body_end + (z_shoulder_end - z_body_end) * s2,
        ],
        1,
    )
    outer = _join(_base_fillet(radius, f), body, shoulder, [[neck_radius, z_neck_top], [0.0, z_neck_top]])
    shell = _closed_shell(outer, wall)
    rc = neck_radius + 0.0015
    cap_f = 0.0015
    cap = revolve(
        _join([[rc, height - cap_height]], _arc(rc - cap_f, height - cap_f, cap_f, 0.0, np.pi / 2, 4), [[0.0, height]]),
        segments=48,
    )
    return compose([shell, cap])


@_category(
    "mug",
    height=(0.08, 0.11),
    radius=(0.036, 0.046),
    taper=(0.0, 0.006),
    wall=(0.003, 0.0055),
    handle_radius=(0.022, 0.032),
    handle_span_deg=(205.0, 245.0),
    handle_tube=(0.0045, 0.0065),
    handle_aspect=(1.0, 1.7),
)
def mug(*, height, radius, taper, wall, handle_radius, handle_span_deg, handle_tube, handle_aspect, _rng) -> Mesh:
    """A mug: a cup whose wall may widen upwards by ``taper`` metres, with a C-shaped handle on
    +x (``handle_radius`` and ``handle_span_deg`` set its height, as for a torus segment, and
    its reach) whose ends sit flat half a wall thickness inside the cup wall."""
    handle_radius = min(handle_radius, 0.42 * height)
    f = max(0.2 * radius, 1.8 * wall)
    z = np.linspace(f, height, 10)
    side = np.stack([radius + taper * (z - f) / (height - f), z], 1)
    outer = _join(_base_fillet(radius, f), side)
    cup = revolve(_open_shell(outer, wall))
    zc = 0.52 * height
    half = handle_radius * math.sin(math.radians(handle_span_deg / 2))
    z_top, z_bot = zc + half, zc - half

    def r_at(z: float) -> float:
        return radius + taper * (z - f) / (height - f)

    top = np.array([r_at(z_top) - 0.5 * wall, 0.0, z_top])
    bottom = np.array([r_at(z_bot) - 0.5 * wall, 0.0, z_bot])
    reach = handle_radius * (1 - math.cos(math.radians(handle_span_deg / 2))) * 0.75
    h = _c_handle(top, bottom, reach, handle_tube, handle_aspect)
    return compose([cup, h])


def _foot_ring(prof: np.ndarray, foot_radius: float, foot_height: float, foot_width: float) -> np.ndarray:
    """An open container's profile (:func:`_open_shell` of an outer line whose flat bottom lies at
    ``foot_height``) standing on a foot ring: the ring's outer edge at ``foot_radius``, ``foot_width``
    wide, its sloped sides reaching the table (z = 0) under the raised bottom."""
    c = min(0.3 * foot_height, 0.45 * foot_width)
    ring = [
        [0.0, foot_height],
        [foot_radius - foot_width, foot_height],
        [foot_radius - foot_width + c, 0.0],
        [foot_radius - c, 0.0],
        [foot_radius, foot_height],
    ]
    # the inside runs down from the rim (the outermost point) to the bottom's inner surface: a
    # point of it below that surface is an artefact of the offset at a steep wall's foot
    rim = int(np.argmax(prof[:, 0]))
    inside = prof[rim:]
    inside = inside[(inside[:, 1] >= prof[-1, 1] - 1e-9) | (np.arange(len(inside)) == len(inside) - 1)]
    return _join(ring, prof[1:rim], inside)


@_category(
    "bowl",
    radius=(0.06, 0.095),
    height=(0.05, 0.08),
    foot_ratio=(0.3, 0.5),
    wall=(0.003, 0.006),
    roundness=(1.2, 2.5),
    foot_height=(0.005, 0.01),
)
def bowl(*, radius, height, foot_ratio, wall, roundness, foot_height, _rng) -> Mesh:
    """A bowl on a foot ring: a flat bottom of ``foot_ratio * radius`` raised ``foot_height`` on
    the ring under its edge and a wall curving up to the rim ``height`` above the table; larger
    ``roundness`` gives a rounder, more hemispherical side.

    The shape follows the typical dimensions of tableware: cereal and soup bowls 120-190 mm across
    stand 50-80 mm high, on a foot ring 5-10 mm high."""
    rf = foot_ratio * radius
    s = np.linspace(0, 1, 16)[1:]
    r = rf + (radius - rf) * np.sin(0.5 * np.pi * s) ** (1.0 / roundness)
    z = foot_height + (height - foot_height) * (1 - np.cos(0.5 * np.pi * s))
    outer = _join([[0.0, foot_height], [rf, foot_height]], np.stack([r, z], 1))
    prof = _foot_ring(_open_shell(outer, wall), rf, foot_height, min(0.4 * rf, 0.008))
    return revolve(prof)


@_category(
    "plate",
    radius=(0.09, 0.135),
    height=(0.016, 0.025),
    well_ratio=(0.55, 0.75),
    wall=(0.0035, 0.0055),
    rim_angle_deg=(8.0, 20.0),
    foot_height=(0.004, 0.008),
)
def plate(*, radius, height, well_ratio, wall, rim_angle_deg, foot_height, _rng) -> Mesh:
    """A plate on a foot ring: a flat well of ``well_ratio * radius`` raised ``foot_height`` on the
    ring under its edge, a curved side up to ``height`` above the table (the rim's underside) and a
    flat rim tilted up by ``rim_angle_deg``.

    The shape follows the typical dimensions of tableware: side to dinner plates 180-270 mm
    across, their rims rising 20-30 mm above the table, their wells on a foot ring 4-8 mm high."""
    rw = well_ratio * radius
    r_rim0 = rw + 0.45 * (radius - rw)
    z_rim0 = height - (radius - r_rim0) * math.tan(math.radians(rim_angle_deg))
    z_rim0 = max(z_rim0, 0.45 * height, foot_height + 2 * wall)
    s = np.linspace(0, 1, 8)[1:]
    side = np.stack([rw + (r_rim0 - rw) * s, foot_height + (z_rim0 - foot_height) * (1 - np.cos(0.5 * np.pi * s))], 1)
    rim = np.stack([np.linspace(r_rim0, radius, 5)[1:], np.linspace(z_rim0, height, 5)[1:]], 1)
    outer = _join([[0.0, foot_height], [rw, foot_height]], side, rim)
    prof = _foot_ring(_open_shell(outer, wall), 0.85 * rw, foot_height, 0.006)
    return revolve(prof, segments=72)


@_category(
    "vase",
    height=(0.16, 0.30),
    base_radius=(0.03, 0.05),
    belly_radius=(0.045, 0.08),
    belly_height=(0.25, 0.5),
    neck_radius=(0.018, 0.035),
    neck_height=(0.7, 0.85),
    lip_radius=(0.025, 0.05),
    wall=(0.003, 0.005),
)
def vase(*, height, base_radius, belly_radius, belly_height, neck_radius, neck_height, lip_radius, wall, _rng) -> Mesh:
    """A vase: a smooth (PCHIP) outline through base, belly, neck and flared lip radii at
    fractions of ``height``; open at the top."""
    neck_radius = min(neck_radius, 0.85 * belly_radius)
    f = min(0.25 * base_radius, 0.012)
    f = max(f, 1.8 * wall)
    zc = np.array([f, belly_height * height, neck_height * height, height])
    rc = np.array([base_radius, belly_radius, neck_radius, max(lip_radius, neck_radius + 0.002)])
    z = np.linspace(f, height, 28)
    side = np.stack([_smooth_r(zc, rc, z), z], 1)
    outer = _join(_base_fillet(base_radius, f), side)
    return revolve(_open_shell(outer, wall), collision_tolerance=0.002, collision_wedges=12)


@_category(
    "flask",
    height=(0.2, 0.32),
    radius=(0.035, 0.05),
    shoulder=(0.012, 0.025),
    neck_ratio=(0.6, 0.85),
    cap_height=(0.03, 0.06),
    wall=(0.0005, 0.0009),
)
def flask(*, height, radius, shoulder, neck_ratio, cap_height, wall, _rng) -> Mesh:
    """A vacuum flask: a tall hollow cylinder (walls ``wall`` thick) with a rounded shoulder up
    to a neck of ``neck_ratio * radius``, closed by a hollow cap slightly wider than the neck."""
    f = max(0.15 * radius, 2 * wall)
    rn = neck_ratio * radius
    z_body = height - cap_height - shoulder - 0.004
    s = np.linspace(0, 1, 8)[1:]
    sh = np.stack([rn + (radius - rn) * np.cos(0.5 * np.pi * s), z_body + shoulder * np.sin(0.5 * np.pi * s)], 1)
    z_top = height - cap_height + 0.006
    outer = _join(_base_fillet(radius, f), [[radius, z_body]], sh, [[rn, z_top], [0.0, z_top]])
    shell = _closed_shell(outer, wall)
    rc = rn + 0.003
    cf = 0.004
    cap_outer = _join(
        [[0.0, height - cap_height], [rc, height - cap_height]],
        [[rc, height - cf]],
        _arc(rc - cf, height - cf, cf, 0.0, np.pi / 2, 5),
    )
    cap_outer[-1, 0] = 0.0
    cap = _closed_shell(cap_outer, wall)  # the cap is hollow too
    return compose([shell, cap])


@_category(
    "teapot",
    radius=(0.06, 0.085),
    height_ratio=(0.85, 1.2),
    foot_ratio=(0.55, 0.75),
    lid_ratio=(0.45, 0.6),
    spout_length=(0.045, 0.075),
    spout_rise=(0.3, 1.0),
    handle_radius=(0.03, 0.045),
    wall=(0.003, 0.005),
)
def teapot(*, radius, height_ratio, foot_ratio, lid_ratio, spout_length, spout_rise, handle_radius, wall, _rng) -> Mesh:
    """A teapot: a hollow pot-bellied body with a domed lid and knob (one surface of
    revolution), a tapered curved spout on +x and a C-shaped handle on -x."""
    body_h = height_ratio * radius * 1.1
    rf = foot_ratio * radius
    rl = lid_ratio * radius
    zc = np.array([0.0, 0.4 * body_h, 0.85 * body_h, body_h])
    rc = np.array([rf, radius, 0.75 * (radius + rl) / 1.5 + 0.25 * rl, rl])
    z = np.linspace(0.0, body_h, 20)[1:]
    belly = np.stack([_smooth_r(zc, rc, z), z], 1)
    lid_h = 0.28 * rl
    rlid = rl + 0.003
    stem = 0.006
    a = np.linspace(0, math.acos(stem / rlid), 8)[1:]
    lid = np.stack([rlid * np.cos(a), body_h + 0.004 + lid_h * np.sin(a)], 1)
    kz = float(lid[-1, 1])
    knob_r = 0.012
    knob = _join([[stem, kz + 0.004]], _arc(0.0, kz + 0.004 + 0.8 * knob_r, knob_r, -0.6, np.pi / 2, 6))
    knob[-1, 0] = 0.0
    outer = _join([[0.0, 0.0]], [[rf, 0.0]], belly, [[rlid, body_h], [rlid, body_h + 0.004]], lid, knob)
    solid = revolve(outer)
    inner = _offset_left(_join([[0.0, 0.0]], [[rf, 0.0]], belly), wall)
    inner[0, 0] = 0.0
    inner = _join(inner, [[0.0, inner[-1, 1]]])
    body = compose([solid, revolve(inner).flipped()])

    def r_at(z: float) -> float:
        return float(_smooth_r(zc, rc, np.array([z]))[0])

    # spout: a quadratic Bezier from the lower belly, rising steeply to about the lid's height
    zs = 0.38 * body_h
    p0 = np.array([r_at(zs) - wall, 0.0, zs])
    p1 = p0 + np.array([0.55 * spout_length, 0.0, 0.1 * body_h])
    p2 = p0 + np.array([spout_length, 0.0, (0.45 + 0.35 * spout_rise) * body_h])
    t = np.linspace(0, 1, 16)[:, None]
    path = (1 - t) ** 2 * p0 + 2 * (1 - t) * t * p1 + t**2 * p2
    spout = sweep_tube(path, np.linspace(0.014, 0.0075, 16), segments=24)
    # handle on -x: built on +x, then turned half a revolution about z
    half = min(handle_radius, 0.36 * body_h)
    z_top, z_bot = 0.58 * body_h + half, 0.58 * body_h - half
    z_top = min(z_top, 0.9 * body_h)
    top = np.array([r_at(z_top) - 0.5 * wall, 0.0, z_top])
    bottom = np.array([r_at(z_bot) - 0.5 * wall, 0.0, z_bot])
    reach = 0.9 * handle_radius + max(top[0], bottom[0]) - min(top[0], bottom[0])
    h = _c_handle(top, bottom, reach, 0.0065, 1.4).rotated((0, 0, 1), np.pi)
    return compose([body, spout, h])


# ----------------------------------------------------------------------------------------------
# cutlery (lying flat)
# ----------------------------------------------------------------------------------------------


@_category(
    "fork",
    length=(0.17, 0.21),
    handle_width=(0.014, 0.022),
    neck_width=(0.005, 0.008),
    head_width=(0.022, 0.028),
    tine_fraction=(0.17, 0.24),
    n_tines=("int", 3, 4),
    thickness=(0.0015, 0.0025),
    arch=(0.01, 0.02),
)
def fork(*, length, handle_width, neck_width, head_width, tine_fraction, n_tines, thickness, arch, _rng) -> Mesh:
    """A table fork lying on its back, along +x from the handle end to the tine tips: a tapered
    handle rounded at the end, a narrow neck, a head split into ``n_tines`` tines, its stock
    ``thickness`` thick and bent as real forks are, so that it rests on the end of its handle and
    the tips of its tines and its neck arches ``arch`` above the table.

    The shape follows the typical dimensions of table cutlery: dinner forks 170-210 mm long, of
    1.5-2.5 mm stainless stock, with heads 22-28 mm wide, and lying on a table their neck and
    handle stand 10-20 mm above it (a fork is bent, not flat)."""
    L = length
    x_neck0, x_neck1 = 0.52 * L, 0.64 * L
    x_tb = L * (1 - tine_fraction)  # tine base
    x_slot = x_tb + 0.15 * tine_fraction * L

    def lift(x):  # height of the stock's underside: 0 at both ends, ``arch`` at the neck
        s = np.clip(np.asarray(x, float) / L, 0.0, 1.0)
        peak = 0.5 * (x_neck0 + x_neck1) / L
        w = np.where(s < peak, 0.5 * s / peak, 0.5 + 0.5 * (s - peak) / (1.0 - peak))
        return arch * np.sin(np.pi * w)

    def half_width(x):
        x = np.asarray(x, float)
        r = 0.5 * handle_width
        end = r * np.sqrt(np.clip(1.0 - ((r - x) / r) ** 2, 0.0, 1.0))
        taper = r + (0.5 * neck_width - r) * (x - r) / (x_neck0 - r)
        head = 0.5 * neck_width + (0.5 * head_width - 0.5 * neck_width) * np.sin(
            0.5 * np.pi * np.clip((x - x_neck1) / (x_tb - x_neck1), 0.0, 1.0)
        )
        return np.select([x < r, x < x_neck0, x < x_neck1], [end, taper, 0.5 * neck_width], head)

    # the body (handle, neck, head up to the slots): rounded-rectangle sections along the arch
    x = np.concatenate([[0.0004], np.linspace(0.0, x_slot + 0.001, 60)[1:]])
    a = np.linspace(0, 2 * np.pi, 20, endpoint=False)
    cy = np.sign(np.cos(a)) * np.abs(np.cos(a)) ** 0.5
    cz = np.sign(np.sin(a)) * np.abs(np.sin(a)) ** 0.5
    hw = np.maximum(half_width(x), 0.0004)
    rings = np.stack(
        [
            np.broadcast_to(x[:, None], (len(x), len(a))),
            hw[:, None] * cy[None, :],
            (lift(x) + 0.5 * thickness)[:, None] + 0.5 * thickness * cz[None, :],
        ],
        -1,
    )
    parts = [loft(rings)]
    # the tines: flat tubes from inside the head to the tips, following the arch down to the table
    slot = max(0.0016, (head_width - n_tines * 0.0035) / (n_tines - 1) * 0.55)
    tine = (head_width - (n_tines - 1) * slot) / n_tines
    xt = np.linspace(x_slot - 0.002, L - 0.0005, 12)
    taper = 1.0 - 0.45 * ((xt - xt[0]) / (xt[-1] - xt[0])) ** 2
    for k in range(n_tines):
        y = 0.5 * head_width - 0.5 * tine - k * (tine + slot)
        path = np.stack([xt, np.full(len(xt), y), lift(xt) + 0.5 * thickness], 1)
        parts.append(sweep_tube(path, 0.5 * thickness, segments=12, aspect=tine * taper / thickness, up=(0, 0, 1)))
    m = compose(parts)
    return m.translated((0.0, 0.0, -m.bounds[0, 2]))


@_category(
    "knife",
    length=(0.2, 0.24),
    blade_fraction=(0.5, 0.6),
    blade_width=(0.016, 0.024),
    handle_width=(0.014, 0.02),
    handle_thickness=(0.009, 0.013),
    blade_thickness=(0.0012, 0.002),
    tip_round=(0.2, 1.0),
)
def knife(
    *, length, blade_fraction, blade_width, handle_width, handle_thickness, blade_thickness, tip_round, _rng
) -> Mesh:
    """A table knife lying flat along +x: a rounded handle of elliptical section, then a thin
    blade with a straight back and a cutting edge curving up to the tip (``tip_round`` from
    pointed 0 to round 1). The blade leaves the handle at its mid-height and slopes down to rest
    its tip on the table, as a knife lying on its handle's back does.

    The shape follows the typical dimensions of table cutlery: dinner knives 200-240 mm long,
    their blades 1.2-2 mm thick and 16-24 mm wide, their handles about 1 cm thick (9-13 mm)."""
    L = length
    Lb = blade_fraction * L
    Lh = L - Lb
    # handle: an elliptical sweep along x, thicker in the middle, bottom at z = 0
    n = 16
    x = np.linspace(0.0, Lh + 0.006, n)
    s = x / x[-1]
    rz = 0.5 * handle_thickness * (0.8 + 0.2 * np.sin(np.pi * np.clip(s, 0, 1))) + 1e-4
    ry = 0.5 * handle_width * (0.85 + 0.15 * np.sin(np.pi * np.clip(s, 0, 1)))
    path = np.stack([x, np.zeros(n), np.full(n, 0.5 * handle_thickness)], 1)
    h = sweep_tube(path, rz, segments=24, aspect=ry / rz, up=(0.0, 0.0, 1.0))
    # blade outline: the back falls slightly towards the tip; the cutting edge (from y = -w/2)
    # curves up to meet it, leaving a tip ``gap`` wide that a half ellipse closes
    gap = 0.3 * blade_width * tip_round
    rr = 0.5 * gap
    t = np.linspace(0, 1, 20)
    xb = Lh + (L - rr - Lh) * t
    back = np.stack([xb, 0.5 * blade_width - 0.3 * blade_width * t**4], 1)
    edge_y = -0.5 * blade_width + (0.7 * blade_width - gap) * np.clip((t - 0.5) / 0.5, 0, 1) ** 1.6
    edge = np.stack([xb, edge_y], 1)
    a = np.linspace(-np.pi / 2, np.pi / 2, 7)[1:-1]
    tip = np.stack([L - rr + rr * np.cos(a), 0.5 * (edge_y[-1] + back[-1, 1]) + rr * np.sin(a)], 1)
    poly = _join(edge, tip, back[::-1])
    z0 = 0.5 * (handle_thickness - blade_thickness)
    blade = extrude(poly, blade_thickness).translated((-Lh, 0.0, 0.0))
    tilt = math.atan2(z0, Lb)  # about the blade's lower edge where it leaves the handle: tip on the table
    blade = blade.rotated((0.0, 1.0, 0.0), tilt).translated((Lh, 0.0, z0))
    m = compose([h, blade])
    return m.translated((0.0, 0.0, -m.bounds[0, 2]))


@_category(
    "spoon",
    length=(0.15, 0.2),
    bowl_length=(0.045, 0.065),
    bowl_width=(0.03, 0.042),
    bowl_depth=(0.007, 0.012),
    handle_width=(0.009, 0.014),
    thickness=(0.0012, 0.0022),
    lift=(0.006, 0.014),
)
def spoon(*, length, bowl_length, bowl_width, bowl_depth, handle_width, thickness, lift, _rng) -> Mesh:
    """A spoon lying on its bowl: an elliptical shallow bowl (a thin shell) at +x and a flat
    handle rising gently from the bowl's rim towards the handle end at x = 0.

    The shape follows the typical dimensions of table cutlery: dessert and table spoons 150-200 mm
    long, their concave bowls 45-65 mm long and 7-12 mm deep, lying on the back of the bowl with
    the handle curving up to 15-22 mm above the table."""
    # bowl: a spherical-cap shell of unit radius scaled into an ellipse
    s = np.linspace(0, 1, 12)
    r = np.sin(0.5 * np.pi * s)
    z = bowl_depth * (1 - np.cos(0.5 * np.pi * s))
    outer = np.stack([r, z], 1)
    # offset in the scaled frame: do it in metres along z by using the mean horizontal scale
    scale = 0.5 * (0.5 * bowl_length + 0.5 * bowl_width)
    prof = _open_shell(outer * [scale, 1.0], thickness, rim_points=5)
    bowl_m = revolve(prof, segments=48).scaled((0.5 * bowl_length / scale, 0.5 * bowl_width / scale, 1.0))
    x_rim = length - bowl_length
    bowl_m = bowl_m.translated((length - 0.5 * bowl_length, 0.0, 0.0))
    # handle: a flat elliptical sweep from inside the rim back to x = 0
    n = 18
    u = np.linspace(0, 1, n)
    x = x_rim + 0.006 - (x_rim + 0.006 - 0.004) * u
    zc = bowl_depth - 0.5 * thickness + lift * np.sin(0.5 * np.pi * u)
    path = np.stack([x, np.zeros(n), zc], 1)
    width = handle_width * (0.45 + 0.55 * u**1.5)
    width[0] = 0.45 * handle_width
    hm = sweep_tube(path, 0.5 * thickness, segments=20, aspect=width / thickness, up=(0.0, 0.0, 1.0))
    return compose([bowl_m, hm])


# ----------------------------------------------------------------------------------------------
# household categories (Madry et al.)
# ----------------------------------------------------------------------------------------------


@_category(
    "ball",
    radius=(0.03, 0.1),
    style=("choice", "plain", "tennis", "meridians"),
    n_seams=("int", 2, 4),
    groove_ratio=(0.02, 0.05),
)
def ball(*, radius, style, n_seams, groove_ratio, _rng) -> Mesh:
    """A ball resting on z = 0: smooth, with a tennis-ball seam, or with meridian seams."""
    if style == "plain":
        m = uv_sphere(radius, rings=32, segments=64)
    else:
        m = seamed_ball(
            radius,
            groove_ratio * radius * 0.5,
            groove_ratio * radius * 2.5,
            style=style,
            n_seams=n_seams,
            subdivisions=5,
        )
    return m.translated((0.0, 0.0, -m.bounds[0, 2]))


@_category(
    "citrus",
    radius=(0.028, 0.048),
    kind=("choice", "orange", "lemon", "lime"),
    squash=(0.85, 1.0),
    elongation=(1.15, 1.4),
    dimples=("int", 120, 260),
)
def citrus(*, radius, kind, squash, elongation, dimples, _rng) -> Mesh:
    """A citrus fruit with a dimpled peel: an orange (slightly flattened), a lemon (elongated
    along x with pointed ends) or a lime (nearly round)."""
    seed = int(_rng.integers(2**31))
    m = bumpy_sphere(1.0, -0.006, dimples, seed=seed, bump_width_deg=3.0, subdivisions=4)
    if kind == "lemon":
        v = m.vertices
        # pointed ends: pull the poles along x out
        nub = 1 + 0.18 * np.exp(-(((1 - np.abs(v[:, 0])) / 0.08) ** 2))
        v = v * np.stack([nub, np.ones(len(v)), np.ones(len(v))], 1)
        m = Mesh(v, m.faces, m.uv, vertex_normals(v, m.faces, weld=True))
        m = m.scaled((radius * elongation, radius, radius * 0.95))
    elif kind == "orange":
        m = m.scaled((radius, radius, radius * squash))
    else:
        m = m.scaled((radius * 1.05, radius, radius))
    return m.translated((0.0, 0.0, -m.bounds[0, 2]))


@_category("carton", width=(0.05, 0.2), depth=(0.04, 0.08), height=(0.1, 0.3), corner=(0.001, 0.004))
def carton(*, width, depth, height, corner, _rng) -> Mesh:
    """A packaging box (cereal, tea, juice carton): a box with slightly rounded edges, standing
    on z = 0, width along x."""
    m = rounded_box((width, depth, height), min(corner, 0.2 * depth), segments=3)
    return m.translated((0.0, 0.0, 0.5 * height))


@_category("can", radius=(0.026, 0.05), height=(0.07, 0.16), rim=(0.002, 0.004), beads=("int", 0, 3))
def can(*, radius, height, rim, beads, _rng) -> Mesh:
    """A food or drink can: a cylinder with rolled rims at both ends, a recessed lid, a domed
    base and ``beads`` shallow ribs around the side."""
    n = 48
    z = np.linspace(2 * rim, height - 2 * rim, n)
    r = np.full(n, radius)
    if beads:
        centres = np.linspace(0.25, 0.75, beads) * height
        for c in centres:
            r -= 0.0012 * np.exp(-0.5 * ((z - c) / 0.002) ** 2)
    side = np.stack([r, z], 1)
    bottom = _join(
        [[0.0, 0.006]],
        [[radius - 2 * rim, 0.0015]],
        [[radius - rim, 0.0]],
        _arc(radius - rim, rim, rim, -np.pi / 2, 0.0, 4)[1:],
    )
    top = _join(
        _arc(radius - rim, height - rim, rim, 0.0, np.pi, 7)[1:],
        [[radius - 2 * rim - 0.002, height - 0.004]],
        [[0.0, height - 0.004]],
    )
    return revolve(_join(bottom, side, top), segments=64, collision="hull")


@_category(
    "car",
    length=(0.08, 0.16),
    width_ratio=(0.38, 0.5),
    body_height_ratio=(0.18, 0.28),
    cabin_ratio=(0.4, 0.6),
    cabin_height_ratio=(0.14, 0.22),
    wheel_ratio=(0.14, 0.2),
)
def car(*, length, width_ratio, body_height_ratio, cabin_ratio, cabin_height_ratio, wheel_ratio, _rng) -> Mesh:
    """A toy car statuette: a rounded body box, a cabin box on top and four wheels, along x."""
    W = width_ratio * length
    Hb = body_height_ratio * length
    rw = 0.5 * wheel_ratio * length
    clearance = 0.55 * rw
    body = rounded_box((length, W, Hb), 0.18 * Hb, segments=4).translated((0, 0, clearance + 0.5 * Hb))
    Lc = cabin_ratio * length
    Hc = cabin_height_ratio * length
    offset = float(_rng.uniform(-0.12, 0.05)) * length
    cabin = rounded_box((Lc, 0.88 * W, Hc + 0.2 * Hb), 0.25 * Hc, segments=4).translated(
        (offset, 0, clearance + Hb + 0.5 * Hc - 0.1 * Hb)
    )
    wheels = []
    wt = 0.18 * W
    for sx in (-1, 1):
        for sy in (-1, 1):
            wheel = cylinder_mesh(rw, wt, segments=32).rotated((1, 0, 0), np.pi / 2)
            wheels.append(wheel.translated((sx * 0.32 * length, sy * (0.5 * W - 0.35 * wt), rw)))
    return compose([body, cabin, *wheels])


@_category(
    "animal",
    length=(0.08, 0.16),
    body_ratio=(0.3, 0.42),
    leg_ratio=(0.25, 0.45),
    neck_ratio=(0.15, 0.35),
    head_ratio=(0.16, 0.24),
    tail_ratio=(0.1, 0.35),
)
def animal(*, length, body_ratio, leg_ratio, neck_ratio, head_ratio, tail_ratio, _rng) -> Mesh:
    """A four-legged animal statuette (dog, horse, cow...): an ellipsoid body on four tapered
    legs, a neck rising forward (+x) to an ellipsoid head, and a tail."""
    L = length
    bh = body_ratio * L  # body thickness
    legs_h = leg_ratio * L
    zb = legs_h + 0.45 * bh
    body = (
        uv_sphere(1.0, rings=20, segments=40).scaled((0.5 * L * 0.8, 0.5 * bh * 0.85, 0.5 * bh)).translated((0, 0, zb))
    )
    parts = [body]
    leg_r = 0.12 * bh
    for sx in (-1, 1):
        for sy in (-1, 1):
            x0 = sx * 0.28 * L
            y0 = sy * 0.22 * bh
            path = np.stack([np.full(6, x0), np.full(6, y0), np.linspace(zb, 0.0, 6)], 1)
            parts.append(sweep_tube(path, np.linspace(leg_r, 0.7 * leg_r, 6), segments=16))
    # neck from the front of the body up and forward
    nl = neck_ratio * L
    p0 = np.array([0.3 * L, 0.0, zb + 0.1 * bh])
    p1 = p0 + np.array([0.45 * nl, 0.0, 0.85 * nl])
    t = np.linspace(0, 1, 8)[:, None]
    neck_path = (1 - t) * p0 + t * p1
    parts.append(sweep_tube(neck_path, np.linspace(0.26 * bh, 0.16 * bh, 8), segments=20))
    hr = head_ratio * L
    head = (
        uv_sphere(1.0, rings=16, segments=32)
        .scaled((0.6 * hr, 0.33 * hr, 0.36 * hr))
        .translated(p1 + np.array([0.3 * hr, 0.0, 0.05 * hr]))
    )
    parts.append(head)
    tl = tail_ratio * L
    q0 = np.array([-0.36 * L, 0.0, zb + 0.15 * bh])
    tt = np.linspace(0, 1, 8)
    tail_path = np.stack([q0[0] - 0.6 * tl * tt, np.zeros(8), q0[2] - 0.8 * tl * tt**1.5 + 0.15 * tl * tt], 1)
    parts.append(sweep_tube(tail_path, np.linspace(0.06 * bh, 0.03 * bh, 8), segments=12))
    m = compose(parts)
    return m.translated((0.0, 0.0, -m.bounds[0, 2]))


@_category("phone", length=(0.1, 0.15), width_ratio=(0.42, 0.52), thickness=(0.008, 0.02), corner=(0.002, 0.004))
def phone(*, length, width_ratio, thickness, corner, _rng) -> Mesh:
    """A mobile phone lying on its back: a thin box with rounded edges, length along x."""
    r = min(corner, 0.45 * thickness)
    m = rounded_box((length, width_ratio * length, thickness), r, segments=4)
    return m.translated((0.0, 0.0, 0.5 * thickness))


@_category(
    "screwdriver",
    handle_length=(0.08, 0.12),
    handle_radius=(0.011, 0.017),
    shaft_length=(0.06, 0.15),
    shaft_radius=(0.002, 0.0035),
    flutes=("int", 4, 8),
    tip=("choice", "flat", "cross"),
)
def screwdriver(*, handle_length, handle_radius, shaft_length, shaft_radius, flutes, tip, _rng) -> Mesh:
    """A screwdriver lying along +x: a fluted handle (sections with ``flutes`` lobes), a round
    shaft and a flattened (or tapered cross-point) tip."""
    S = 48
    a = np.linspace(0, 2 * np.pi, S, endpoint=False)
    n = 14
    x = np.linspace(0.0, handle_length, n)
    s = x / handle_length
    radius = handle_radius * (0.82 + 0.18 * np.sin(np.pi * np.clip(1.1 * s, 0, 1)) ** 0.5)
    radius[-1] = 0.6 * handle_radius
    radius[0] = 0.85 * handle_radius
    lobes = 1 + 0.07 * np.cos(flutes * a)
    R = radius[:, None] * lobes[None, :]
    rings = np.stack([np.broadcast_to(x[:, None], R.shape), R * np.cos(a)[None, :], R * np.sin(a)[None, :]], -1)
    h = loft(rings, caps=True, hull_every=3)
    # shaft + tip: a loft whose last sections flatten (flat) or taper (cross)
    m = 10
    xs = handle_length - 0.01 + np.linspace(0, shaft_length + 0.01, m)
    ry = np.full(m, shaft_radius)
    rz = np.full(m, shaft_radius)
    if tip == "flat":
        ry[-3:] = shaft_radius * np.array([1.1, 1.25, 1.3])
        rz[-3:] = shaft_radius * np.array([0.7, 0.4, 0.2])
    else:
        ry[-3:] = rz[-3:] = shaft_radius * np.array([0.8, 0.5, 0.25])
    sh_rings = np.stack([np.broadcast_to(xs[:, None], (m, S)), ry[:, None] * np.cos(a), rz[:, None] * np.sin(a)], -1)
    shaft = loft(sh_rings, caps=True, hull_every=3)
    md = compose([h, shaft])
    return md.translated((0.0, 0.0, -md.bounds[0, 2]))


@_category("tissue_box", width=(0.11, 0.26), depth=(0.11, 0.13), height=(0.06, 0.14), tuft=(0.02, 0.035))
def tissue_box(*, width, depth, height, tuft, _rng) -> Mesh:
    """A box of tissues with a crumpled tissue tuft sticking out of the top."""
    box = rounded_box((width, depth, height), 0.004, segments=3).translated((0.0, 0.0, 0.5 * height))
    seed = int(_rng.integers(2**31))
    t = bumpy_sphere(1.0, 0.2, 14, seed=seed, subdivisions=3).scaled((1.6 * tuft, 0.7 * tuft, tuft))
    t = t.translated((0.0, 0.0, height - 0.2 * tuft))
    return compose([box, t])


@_category(
    "toilet_roll", outer_radius=(0.045, 0.06), core_radius=(0.019, 0.023), height=(0.09, 0.11), edge=(0.002, 0.005)
)
def toilet_roll(*, outer_radius, core_radius, height, edge, _rng) -> Mesh:
    """A toilet-paper roll standing on end: an annulus with softly rounded edges around an
    open cardboard core."""
    e = edge
    ro, ri = outer_radius, core_radius
    loop = _join(
        [[ri, e]],
        _arc(ri + e, e, e, np.pi, 1.5 * np.pi, 4)[1:],
        [[ro - e, 0.0]],
        _arc(ro - e, e, e, -0.5 * np.pi, 0.0, 4)[1:],
        [[ro, height - e]],
        _arc(ro - e, height - e, e, 0.0, 0.5 * np.pi, 4)[1:],
        [[ri + e, height]],
        _arc(ri + e, height - e, e, 0.5 * np.pi, np.pi, 4)[1:-1],
    )
    return revolve(loop, segments=64, closed=True)


@_category("tube", length=(0.12, 0.2), radius=(0.012, 0.02), crimp_ratio=(1.2, 1.5), cap_length=(0.012, 0.02))
def tube(*, length, radius, crimp_ratio, cap_length, _rng) -> Mesh:
    """A squeeze tube (toothpaste, cream) lying along +x: a round end with a screw cap, the body
    flattening into a crimped seam ``crimp_ratio * 2 * radius`` wide."""
    S = 40
    a = np.linspace(0, 2 * np.pi, S, endpoint=False)
    n = 16
    t = np.linspace(0, 1, n)
    x = cap_length - 0.004 + (length - cap_length + 0.004) * t
    half_w = radius * (1 + (crimp_ratio - 1) * t**1.2)
    half_h = radius * np.maximum((1 - t) ** 0.6, 0.0) + 0.0008
    zc = half_h  # bottom of each section on the table
    rings = np.stack(
        [np.broadcast_to(x[:, None], (n, S)), half_w[:, None] * np.cos(a), zc[:, None] + half_h[:, None] * np.sin(a)],
        -1,
    )
    body = loft(rings, caps=True, hull_every=2)
    rc = 0.75 * radius
    cap = (
        cylinder_mesh(rc, cap_length, segments=32)
        .rotated((0, 1, 0), np.pi / 2)
        .translated((0.5 * cap_length, 0, radius + 0.0008))
    )
    m = compose([body, cap])
    return m.translated((0.0, 0.0, -m.bounds[0, 2]))


@_category(
    "root_vegetable",
    kind=("choice", "carrot", "potato", "parsnip"),
    length=(0.09, 0.2),
    radius=(0.012, 0.03),
    bend=(0.0, 0.25),
    knobbliness=(0.0, 1.0),
)
def root_vegetable(*, kind, length, radius, bend, knobbliness, _rng) -> Mesh:
    """A root vegetable lying on the table: a carrot or parsnip (a tapering, slightly bent,
    ridged root) or a potato (a lumpy ellipsoid)."""
    if kind == "potato":
        seed = int(_rng.integers(2**31))
        m = bumpy_sphere(1.0, 0.06 + 0.06 * knobbliness, 9, seed=seed, subdivisions=4)
        m = m.scaled((0.5 * max(length * 0.6, 2.2 * radius), 1.6 * radius, 1.3 * radius))
        return m.translated((0.0, 0.0, -m.bounds[0, 2]))
    n = 24
    s = np.linspace(0, 1, n)
    taper = 1.0 if kind == "carrot" else 1.6
    r = radius * ((1 - s) ** taper * 0.96 + 0.04) * (1 + 0.15 * np.sin(np.pi * s) * (kind == "parsnip"))
    r[0] = radius * 0.92
    ridges = 1 + 0.04 * knobbliness * np.sin(2 * np.pi * 7 * s + float(_rng.uniform(0, 2 * np.pi)))
    r = np.maximum(r * ridges, 0.0008)
    path = np.stack([length * s, bend * length * 0.3 * (s**2 - s), np.zeros(n)], 1)
    m = sweep_tube(path, r, segments=28, hull_every=3)
    return m.translated((0.0, 0.0, -m.bounds[0, 2]))


# ----------------------------------------------------------------------------------------------
# category sets of the source papers
# ----------------------------------------------------------------------------------------------

RESTAURANT: dict[str, str] = {
    "Bottle": "bottle",
    "Bowl": "bowl",
    "Flask": "flask",
    "Fork": "fork",
    "Knife": "knife",
    "Mug": "mug",
    "Plate": "plate",
    "Spoon": "spoon",
    "Teapot": "teapot",
    "Vase": "vase",
}
"""The restaurant categories of Kasaei et al. (2015): category label -> generator name."""

HOUSEHOLD: dict[str, str] = {
    "ball": "ball",
    "bottle": "bottle",
    "box": "carton",
    "can": "can",
    "car": "car",
    "citrus": "citrus",
    "mug": "mug",
    "animal": "animal",
    "mobile": "phone",
    "screwdriver": "screwdriver",
    "tissue": "tissue_box",
    "toilet_paper": "toilet_roll",
    "tube": "tube",
    "root_vegetable": "root_vegetable",
}

#: Colour palettes (RGB in [0, 1]) the category instances draw from, by name.
PALETTES = {
    "glass": [(0.15, 0.45, 0.2), (0.45, 0.25, 0.08), (0.6, 0.75, 0.8), (0.2, 0.3, 0.6)],
    "ceramic": [
        (0.95, 0.95, 0.92),
        (0.85, 0.2, 0.15),
        (0.2, 0.35, 0.7),
        (0.95, 0.8, 0.2),
        (0.3, 0.6, 0.35),
        (0.15, 0.15, 0.15),
    ],
    "metal": [(0.75, 0.76, 0.78), (0.62, 0.63, 0.66), (0.82, 0.82, 0.8)],
    "bright": [
        (0.9, 0.15, 0.1),
        (0.1, 0.45, 0.85),
        (0.95, 0.75, 0.1),
        (0.15, 0.65, 0.25),
        (0.6, 0.2, 0.7),
        (0.95, 0.5, 0.1),
        (0.95, 0.95, 0.95),
    ],
    "citrus": [(0.98, 0.55, 0.08), (0.95, 0.85, 0.15), (0.45, 0.75, 0.15)],
    "roots": [(0.95, 0.45, 0.08), (0.75, 0.6, 0.4), (0.9, 0.85, 0.65)],
    "paper": [(0.97, 0.97, 0.95), (0.95, 0.93, 0.85), (0.85, 0.9, 0.97)],
    "dark": [(0.1, 0.1, 0.12), (0.25, 0.25, 0.28), (0.75, 0.75, 0.78), (0.6, 0.1, 0.1)],
}
#: Per generator: (material, palette name, texture kinds) of its instances
#: (:func:`recoglib.sim.objects.category_instance`).
STYLES: dict[str, tuple[str, str, tuple[str, ...]]] = {
    "bottle": ("glass", "glass", ("label", "solid")),
    "mug": ("ceramic", "ceramic", ("solid", "stripes", "dots", "label")),
    "bowl": ("ceramic", "ceramic", ("solid", "stripes", "marble")),
    "plate": ("porcelain", "ceramic", ("solid", "stripes")),
    "vase": ("ceramic", "ceramic", ("marble", "noise", "stripes", "solid")),
    "flask": ("stainless_steel", "metal", ("solid", "label")),
    "teapot": ("ceramic", "ceramic", ("solid", "dots", "marble")),
    "fork": ("stainless_steel", "metal", ("solid",)),
    "knife": ("stainless_steel", "metal", ("solid",)),
    "spoon": ("stainless_steel", "metal", ("solid",)),
    "ball": ("hollow_ball", "bright", ("solid", "stripes", "checker", "dots")),
    "citrus": ("fruit", "citrus", ("noise",)),
    "carton": ("packed_box", "bright", ("label", "noise")),
    "can": ("filled_can", "bright", ("label",)),
    "car": ("plastic", "bright", ("solid", "stripes")),
    "animal": ("plastic", "bright", ("solid", "noise", "dots")),
    "phone": ("electronics", "dark", ("solid", "label")),
    "screwdriver": ("tool", "bright", ("solid", "stripes")),
    "tissue_box": ("tissue_box", "paper", ("dots", "stripes", "label")),
    "toilet_roll": ("paper_roll", "paper", ("solid", "noise")),
    "tube": ("toothpaste", "bright", ("label", "stripes")),
    "root_vegetable": ("vegetable", "roots", ("noise",)),
}
"""The 14 household categories of Madry et al. (2012): category label -> generator name."""


# ----------------------------------------------------------------------------------------------
# the wider worlds: v2 ranges, part roles, free-form deformation (issue 24)
# ----------------------------------------------------------------------------------------------

SHAPE_RANGES_PATH = DATA_DIR / "catalogues" / "shape_ranges.toml"
"""The data file of the v2 and held-out parameter ranges, each with the real objects it comes from."""

BODY_V0 = 0.25
"""World v2 texture layout: the body's texture coordinates are mapped to ``v`` in ``[BODY_V0, 1]``
of the image; the strip below holds one tile per :data:`PART_ROLES_ORDER` role."""
PART_ROLES_ORDER = ("cap", "tyre", "window", "shaft", "tuft")
"""The part roles of world v2, in the order of their tiles (left to right) in the texture's
bottom strip: a cap, a tyre, a window, a bare-metal shaft or blade, a tissue's tuft."""
PART_ROLES: dict[str, dict[int, str]] = {
    "bottle": {2: "cap"},
    "flask": {2: "cap", 3: "cap"},
    "car": {1: "window", 2: "tyre", 3: "tyre", 4: "tyre", 5: "tyre"},
    "screwdriver": {1: "shaft"},
    "knife": {1: "shaft"},
    "tube": {1: "cap"},
    "tissue_box": {1: "tuft"},
}
"""Per generator: mesh part (the order of :func:`~recoglib.sim.mesh.compose` in the generator) ->
part role; unlisted parts are the body."""


def _range_entry(gen: str, name: str, value: Any, base: tuple, where: str) -> tuple:
    """One range of the shape-range file as a :func:`draw_params` spec, checked against ``base``."""
    if base[0] == "choice":
        opts = value.get("choice") if isinstance(value, dict) else None
        if not isinstance(opts, list) or not opts or any(o not in base[1:] for o in opts):
            raise ValueError(f"{where}: {gen}.{name} must be {{ choice = [...] }} of {list(base[1:])}, got {value!r}")
        return ("choice", *opts)
    if base[0] == "int":
        pair = value.get("int") if isinstance(value, dict) else None
        if (
            not isinstance(pair, list)
            or len(pair) != 2
            or not all(isinstance(x, int) and not isinstance(x, bool) for x in pair)
        ):
            raise ValueError(f"{where}: {gen}.{name} must be {{ int = [low, high] }}, got {value!r}")
        lo, hi = pair
        if lo < 0 or lo > hi:
            raise ValueError(f"{where}: {gen}.{name} must be a range 0 <= low <= high, got [{lo}, {hi}]")
        return ("int", lo, hi)
    if (
        not isinstance(value, list)
        or len(value) != 2
        or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in value)
    ):
        raise ValueError(f"{where}: {gen}.{name} must be [low, high] (numbers), got {value!r}")
    lo, hi = float(value[0]), float(value[1])
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo < 0 or lo > hi:
        raise ValueError(f"{where}: {gen}.{name} must be a range 0 <= low <= high, got [{lo:g}, {hi:g}]")
    if base[0] > 0 and lo == 0:
        raise ValueError(
            f"{where}: {gen}.{name} must stay positive (its v1 range is {_range_text(base)}), got [0, {hi:g}]"
        )
    return (lo, hi)


def parse_shape_ranges(table: dict, base: dict[str, dict[str, tuple]], where: str = "shape ranges") -> dict:
    """Per generator: ``base``'s ranges with those of ``table`` (generator -> parameter -> range, in
    the format of ``data/catalogues/shape_ranges.toml``) put in their place.

    Raises
    ------
    ValueError
        for an unknown generator or parameter, a range that is not ``[low, high]`` with
        ``0 <= low <= high`` (or the ``int``/``choice`` forms of integer and choice parameters),
        or one that reaches 0 where the generator needs a positive value.
    """
    if not isinstance(table, dict):
        raise ValueError(f"{where}: must be a table of generators, got {table!r}")
    out = {g: dict(r) for g, r in base.items()}
    for gen, entry in table.items():
        if gen not in base:
            raise ValueError(f"{where}: unknown category generator {gen!r}; expected one of {sorted(base)}")
        if not isinstance(entry, dict):
            raise ValueError(f"{where}: {gen!r} must be a table of ranges, got {entry!r}")
        for name, value in entry.items():
            if name == "source":
                continue
            if name not in base[gen]:
                raise ValueError(f"{where}: {gen} has no parameter {name!r}; it takes {sorted(base[gen])}")
            out[gen][name] = _range_entry(gen, name, value, base[gen][name], where)
    return out


def load_shape_ranges(path=SHAPE_RANGES_PATH) -> tuple[dict, dict, dict]:
    """The v2 ranges, the held-out ranges (both generator -> parameter -> range, complete) and the
    ``[deformation]`` settings of a shape-range file; every range of a listed generator must cite its
    ``source``. ValueError names the file and the entry that is wrong."""
    path = Path(path)
    raw = read_toml(path, "shape-range file")
    where = f"shape-range file {path.name}"
    deformation = dict(raw.pop("deformation", {}))
    heldout = raw.pop("heldout", {})
    for name, table in [*raw.items(), *((f"heldout.{k}", v) for k, v in heldout.items())]:
        if isinstance(table, dict) and not isinstance(table.get("source"), str):
            raise ValueError(f"{where}: [{name}] needs a `source` (the real objects its ranges come from)")
    v2 = parse_shape_ranges(raw, CATEGORY_RANGES, where)
    held = parse_shape_ranges(heldout, v2, f"{where} [heldout]")
    allowed = {"degrees", "lipschitz", "max_fraction", "heldout_lipschitz", "heldout_max_fraction"}
    if set(deformation) - allowed:
        raise ValueError(f"{where}: unknown [deformation] setting(s) {sorted(set(deformation) - allowed)}")
    return v2, held, deformation


V2_RANGES, HELDOUT_RANGES, DEFORMATION = load_shape_ranges()
"""World v2's parameter ranges per generator, the held-out family's, and the deformation settings
(``data/catalogues/shape_ranges.toml``)."""


def atlas_uv(mesh: Mesh, roles: dict[int, str]) -> Mesh:
    """``mesh`` with its texture coordinates moved into world v2's texture layout: the body's ``v``
    squeezed into ``[BODY_V0, 1]`` (``u`` kept), every vertex of a part with a role in ``roles``
    (part -> role of :data:`PART_ROLES_ORDER`) put at the centre of that role's tile."""
    if mesh.uv is None:
        raise ValueError("atlas_uv needs a mesh with texture coordinates")
    uv = np.array(mesh.uv, dtype=float)
    uv[:, 1] = BODY_V0 + (1.0 - BODY_V0) * np.clip(uv[:, 1], 0.0, 1.0)
    if roles and mesh.parts is not None:
        vertex_part = np.zeros(mesh.n_vertices, dtype=np.int64)
        vertex_part[mesh.faces.ravel()] = np.repeat(mesh.parts, 3)
        n = len(PART_ROLES_ORDER)
        for part, role in roles.items():
            if role not in PART_ROLES_ORDER:
                raise ValueError(f"unknown part role {role!r}; expected one of {list(PART_ROLES_ORDER)}")
            tile = PART_ROLES_ORDER.index(role)
            uv[vertex_part == part] = ((tile + 0.5) / n, 0.5 * BODY_V0)
    return Mesh(mesh.vertices, mesh.faces, uv, mesh.normals, mesh.parts, mesh.hulls)


def _deform_seed(seed: int) -> int:
    return int(np.random.SeedSequence([int(seed), 0xFFD]).generate_state(1)[0])


def _world_generator(name: str, family: str) -> Callable[..., Mesh]:
    """The ``family`` ("v2" or "heldout") generator of category generator ``name``: parameters drawn
    from the family's ranges, the v1 shape function, the v2 texture layout, a seeded deformation."""
    ranges = (V2_RANGES if family == "v2" else HELDOUT_RANGES)[name]
    build = _BUILDERS[name]
    roles = PART_ROLES.get(name, {})
    degrees = tuple(DEFORMATION.get("degrees", (3, 3, 3)))
    prefix = "" if family == "v2" else "heldout_"
    lipschitz = float(DEFORMATION.get(prefix + "lipschitz", 0.35))
    max_fraction = float(DEFORMATION.get(prefix + "max_fraction", 0.05))

    def generator(seed: int = 0, **overrides: Any) -> Mesh:
        params = draw_params(ranges, seed, overrides)
        mesh = atlas_uv(build(**params), roles)
        lattice = random_lattice(mesh, _deform_seed(seed), degrees, lipschitz, max_fraction)
        return deform_mesh(mesh, lattice)

    generator.__name__ = f"{family}_{name}"
    generator.__doc__ = (
        f"World {family} {name}: :func:`{name}`'s shape with the {family} ranges and a seeded "
        f"Bernstein deformation (L = {lipschitz:g}, at most {max_fraction:g} of the longest extent)."
    )
    params = [inspect.Parameter(k, inspect.Parameter.KEYWORD_ONLY, default=None) for k in ranges]
    params.append(inspect.Parameter("seed", inspect.Parameter.KEYWORD_ONLY, default=0))
    generator.__signature__ = inspect.Signature(params)  # type: ignore[attr-defined]
    register_generator(f"{family}_{name}")(generator)
    return generator


WORLD_GENERATORS: dict[str, dict[str, str]] = {
    "v1": {name: name for name in CATEGORY_RANGES},
    "v2": {name: _world_generator(name, "v2").__name__ for name in list(CATEGORY_RANGES)},
    "heldout": {name: _world_generator(name, "heldout").__name__ for name in list(CATEGORY_RANGES)},
}
"""Per world version: category generator -> the registered mesh generator of that world
(v1: the generator itself; ``v2_<name>``; ``heldout_<name>``)."""
