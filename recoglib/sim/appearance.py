"""Category-typical appearance and the switch between object worlds (issue 24).

**The worlds.** An :class:`ObjectWorld` says how the source papers' category instances are made:

- ``"v1"`` (the default, :data:`WORLD_V1`): today's objects, exactly
  :func:`recoglib.sim.objects.category_instance` (shared palettes and texture kinds, the v1 shape
  ranges of :data:`recoglib.sim.shapes.CATEGORY_RANGES`). Every stored result and cache key is v1's.
- ``"v2"`` (:data:`WORLD_V2`): each category's own appearance model (``data/catalogues/appearance.toml``,
  :data:`APPEARANCE`), shape ranges widened to what real objects span
  (``data/catalogues/shape_ranges.toml``, :data:`recoglib.sim.shapes.V2_RANGES`) and a seeded
  free-form deformation of every instance (:mod:`recoglib.sim.deform`).
- ``"heldout"`` (:data:`WORLD_HELDOUT`): a generator family held out of training for transfer tests:
  the held-out proportions of the shape-range file, a stronger deformation, and each category's
  ``heldout`` looks (real looks of the category that v2 never draws), seeded apart from v2.

**Appearance models.** Per category generator, a model lists ``looks`` (a surface kind with a
material and a weight), body colours ``base`` with a per-channel ``jitter``, ``ink`` colours (print,
decoration, patches) and ``parts`` colours by part role (:data:`recoglib.sim.shapes.PART_ROLES`).
Each entry carries its one-sentence ``reason``. :func:`draw_look` draws one instance's look.

**Surfaces** (:data:`SURFACES`) are procedural, seeded texture kinds registered with
:func:`recoglib.sim.textures.register_kind`, so a v2 object's texture is an ordinary
:class:`~recoglib.sim.textures.TextureSpec` (cached PNG, keyed by its parameters). A v2 texture's
``colors`` are the five part colours (:data:`recoglib.sim.shapes.PART_ROLES_ORDER`), then the body
colour, then the inks; its image holds the body in ``v >= BODY_V0`` and one solid tile per part
role in the strip below (the v2 meshes' texture coordinates are laid out to match,
:func:`recoglib.sim.shapes.atlas_uv`).

**Resolution.** The camera resolves :math:`f / Z` pixels per metre on a surface facing it at
distance :math:`Z` (:func:`camera_pixels_per_mm`): with the Videre STH-MDCS intrinsics (640 x 480,
50 deg horizontal field, :math:`f_x` = 686 px) at the chapters' 0.45 m that is 1.5 px/mm (chapters 6
and 8 render at half that resolution, 0.76 px/mm). v2 textures are :data:`TEXTURE_SIZE` = 1024 px
square; :func:`texels_per_mm` gives the density they reach on a mesh's body (the median over its
faces: 2-25 px/mm over the categories, checked above 1.5 px/mm for each in
``tests/test_sim_appearance.py``; round the widest plates, along the circumference alone, 1.2 px/mm),
above what the chapters' camera resolves, so the texture's own pixels never show.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from recoglib import rng
from recoglib.paths import DATA_DIR, read_toml
from recoglib.sim import shapes as _shapes
from recoglib.sim.camera import VIDERE_STH_MDCS
from recoglib.sim.mesh import Mesh
from recoglib.sim.objects import MATERIALS, MeshSpec, ObjectSpec, category_instance
from recoglib.sim.textures import TextureSpec, register_kind, spectral_noise
from recoglib.validation import choice, count, real

__all__ = [
    "APPEARANCE",
    "APPEARANCE_PATH",
    "SURFACES",
    "SURFACE_VERSION",
    "TEXTURE_SIZE",
    "WORLDS",
    "WORLD_HELDOUT",
    "WORLD_V1",
    "WORLD_V2",
    "AppearanceModel",
    "Look",
    "ObjectWorld",
    "camera_pixels_per_mm",
    "draw_look",
    "load_appearance",
    "texels_per_mm",
    "world_instance",
]

APPEARANCE_PATH = DATA_DIR / "catalogues" / "appearance.toml"
TEXTURE_SIZE = 1024
"""Pixels per side of a v2 texture (module docstring: resolution)."""
WORLDS = ("v1", "v2", "heldout")
_N_PARTS = len(_shapes.PART_ROLES_ORDER)


# ----------------------------------------------------------------------------------------------
# the appearance models
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Look:
    """One look of a category: a ``surface`` of :data:`SURFACES`, a ``material`` of
    :data:`recoglib.sim.objects.MATERIALS` and the share ``weight`` of instances that get it."""

    surface: str
    material: str
    weight: float


@dataclass(frozen=True)
class AppearanceModel:
    """The appearance of one category generator (fields as in ``data/catalogues/appearance.toml``):
    ``reason``, ``looks``, ``base`` and ``ink`` colours (RGB in [0, 1]), ``jitter``, ``parts``
    (role -> colours) and the held-out family's ``heldout`` looks."""

    generator: str
    reason: str
    looks: tuple[Look, ...]
    base: tuple[tuple[float, float, float], ...]
    jitter: float
    ink: tuple[tuple[float, float, float], ...]
    parts: tuple[tuple[str, tuple[tuple[float, float, float], ...]], ...]
    heldout: tuple[Look, ...]


def _hex(value, where: str) -> tuple[float, float, float]:
    if not isinstance(value, str) or len(value) != 7 or value[0] != "#":
        raise ValueError(f"{where}: colours are '#rrggbb' strings, got {value!r}")
    try:
        return tuple(int(value[k : k + 2], 16) / 255.0 for k in (1, 3, 5))  # type: ignore[return-value]
    except ValueError:
        raise ValueError(f"{where}: colours are '#rrggbb' strings, got {value!r}") from None


def _colours(entry: dict, key: str, where: str, required: bool = True) -> tuple:
    values = entry.get(key, [])
    if not isinstance(values, list) or (required and not values):
        raise ValueError(f"{where}: `{key}` must be a non-empty list of '#rrggbb' colours, got {values!r}")
    return tuple(_hex(v, f"{where}.{key}") for v in values)


def _looks(values, where: str) -> tuple[Look, ...]:
    if not isinstance(values, list) or not values:
        raise ValueError(f"{where}: must be a non-empty list of {{surface, material, weight}}, got {values!r}")
    out = []
    for k, v in enumerate(values):
        w = f"{where}[{k}]"
        if not isinstance(v, dict) or set(v) != {"surface", "material", "weight"}:
            raise ValueError(f"{w}: must have exactly surface, material and weight, got {v!r}")
        if v["surface"] not in SURFACES:
            raise ValueError(f"{w}: unknown surface {v['surface']!r}; expected one of {list(SURFACES)}")
        if v["material"] not in MATERIALS:
            raise ValueError(f"{w}: unknown material {v['material']!r}; expected one of {sorted(MATERIALS)}")
        weight = v["weight"]
        if isinstance(weight, bool) or not isinstance(weight, (int, float)) or not weight > 0:
            raise ValueError(f"{w}: weight must be a positive number, got {weight!r}")
        out.append(Look(v["surface"], v["material"], float(weight)))
    return tuple(out)


def load_appearance(path: str | Path = APPEARANCE_PATH) -> dict[str, AppearanceModel]:
    """The appearance models of a data file in the format of ``data/catalogues/appearance.toml``:
    generator -> :class:`AppearanceModel`, one for every category generator.

    Raises
    ------
    ValueError
        naming the file and the entry: a missing file, bad TOML, an unknown generator, a missing
        generator or ``reason``, an unknown surface, material or part role, a bad colour or weight.
    """
    path = Path(path)
    raw = read_toml(path, "appearance file")
    known = set(_shapes.CATEGORY_RANGES)
    fields = {"reason", "looks", "base", "jitter", "ink", "parts", "heldout"}
    models = {}
    for gen, entry in raw.items():
        where = f"appearance file {path.name}: [{gen}]"
        if gen not in known:
            raise ValueError(f"{where}: unknown category generator; expected one of {sorted(known)}")
        if not isinstance(entry, dict):
            raise ValueError(f"{where}: must be a table")
        if set(entry) - fields:
            raise ValueError(f"{where}: unknown field(s) {sorted(set(entry) - fields)}; allowed: {sorted(fields)}")
        reason = entry.get("reason")
        if not isinstance(reason, str) or len(reason.split()) < 6 or not reason.rstrip().endswith("."):
            raise ValueError(f"{where}: needs a `reason`, one sentence on what such objects look like")
        jitter = entry.get("jitter", 0.03)
        if isinstance(jitter, bool) or not isinstance(jitter, (int, float)) or not 0 <= jitter <= 0.2:
            raise ValueError(f"{where}: jitter must be a number in [0, 0.2], got {jitter!r}")
        parts = entry.get("parts", {})
        if not isinstance(parts, dict) or set(parts) - set(_shapes.PART_ROLES_ORDER):
            raise ValueError(f"{where}: parts must be a table of roles {list(_shapes.PART_ROLES_ORDER)}, got {parts!r}")
        models[gen] = AppearanceModel(
            generator=gen,
            reason=reason.strip(),
            looks=_looks(entry.get("looks"), f"{where}.looks"),
            base=_colours(entry, "base", where),
            jitter=float(jitter),
            ink=_colours(entry, "ink", where),
            parts=tuple((role, _colours(parts, role, f"{where}.parts")) for role in parts),
            heldout=_looks(entry.get("heldout"), f"{where}.heldout"),
        )
    missing = known - set(models)
    if missing:
        raise ValueError(f"appearance file {path.name}: no model for {sorted(missing)}")
    return models


# ----------------------------------------------------------------------------------------------
# surfaces: procedural textures
# ----------------------------------------------------------------------------------------------


def _share(field: np.ndarray, share: float) -> np.ndarray:
    """The mask of the ``share`` of pixels where ``field`` is highest (spots, pores, patches)."""
    return field > np.quantile(field, 1.0 - share)


def _mix(t: np.ndarray, a, b) -> np.ndarray:
    return (1 - t)[..., None] * np.asarray(a) + t[..., None] * np.asarray(b)


def _bgr(c) -> tuple[int, int, int]:
    return tuple(int(round(255 * float(x))) for x in np.asarray(c)[::-1])  # type: ignore[return-value]


def _draw_wrapped(canvas: np.ndarray, draw) -> None:
    """Call ``draw(canvas, dx)`` for dx = -w, 0, w, so shapes near the u edge wrap round."""
    w = canvas.shape[1]
    for dx in (-w, 0, w):
        draw(canvas, dx)


_LETTERS = np.array(list("ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789"))


def _text_lines(canvas, g, box, ink, lines: int) -> None:
    """Lines of random words (text-like marks: strokes and corners) filling ``box`` = (x0, y0, x1, y1)."""
    x0, y0, _x1, y1 = box
    h = max(1, y1 - y0)
    line_h = h / (lines + 1)
    scale = float(np.clip(line_h / 30.0, 0.25, 3.0))
    for k in range(lines):
        y = int(y0 + (k + 1) * line_h)
        words = " ".join("".join(g.choice(_LETTERS, size=int(g.integers(2, 8)))) for _ in range(int(g.integers(2, 6))))
        font = (cv2.FONT_HERSHEY_SIMPLEX, cv2.FONT_HERSHEY_DUPLEX, cv2.FONT_HERSHEY_COMPLEX)[int(g.integers(3))]
        cv2.putText(canvas, words, (int(x0), y), font, scale, _bgr(ink), max(1, int(round(1.6 * scale))), cv2.LINE_AA)


def _logo(canvas, g, centre, radius: int, colour, inner) -> None:
    """A logo: a disc, a star or a rounded badge, with an initial letter in ``inner``."""
    cx, cy = centre
    kind = int(g.integers(3))
    if kind == 0:
        cv2.circle(canvas, (cx, cy), radius, _bgr(colour), -1, cv2.LINE_AA)
    elif kind == 1:
        a = np.linspace(0, 2 * np.pi, 11)[:-1] + float(g.uniform(0, np.pi))
        r = np.where(np.arange(10) % 2 == 0, radius, 0.45 * radius)
        pts = np.stack([cx + r * np.cos(a), cy + r * np.sin(a)], 1).astype(np.int32)
        cv2.fillPoly(canvas, [pts], _bgr(colour), cv2.LINE_AA)
    else:
        cv2.rectangle(canvas, (cx - radius, cy - radius // 2), (cx + radius, cy + radius // 2), _bgr(colour), -1)
    letter = str(g.choice(_LETTERS[:26]))
    s = radius / 22.0
    cv2.putText(
        canvas,
        letter,
        (cx - int(10 * s), cy + int(10 * s)),
        cv2.FONT_HERSHEY_DUPLEX,
        s,
        _bgr(inner),
        max(1, int(2 * s)),
    )


def _surface_print(body, spec, g, base, inks) -> np.ndarray:
    """A printed wrap or label: the body colour, a printed band (``spec.band`` of the body's v) in
    an ink (on a box, printed all over, the body colour itself) with a logo, lines of text-like
    marks, a stripe or swoosh and a barcode; shown twice round the body (front and back of a wrap)."""
    h, w = body.shape[:2]
    canvas = np.ascontiguousarray(np.round(body[..., ::-1] * 255).astype(np.uint8))
    v0, v1 = spec.band
    # a print all over (a box) is a field of the body colour; a band round a body is an ink's
    band_c = base if v1 - v0 >= 0.99 else inks[0]
    text_c, logo_c = inks[1 % len(inks)], inks[2 % len(inks)]
    top, bottom = int((1 - v1) * h), int((1 - v0) * h)
    cv2.rectangle(canvas, (0, top), (w - 1, bottom), _bgr(band_c), -1)
    bh = bottom - top
    if g.random() < 0.6:  # a swoosh: a sine band across the print
        xs = np.arange(0, w + 1, 8)
        phase, amp = float(g.uniform(0, 2 * np.pi)), float(g.uniform(0.05, 0.2)) * bh
        yc = top + bh * float(g.uniform(0.6, 0.9)) + amp * np.sin(2 * np.pi * 2 * xs / w + phase)
        thick = max(3, int(bh * float(g.uniform(0.05, 0.15))))
        pts = np.concatenate([np.stack([xs, yc - thick], 1), np.stack([xs[::-1], yc[::-1] + thick], 1)]).astype(
            np.int32
        )
        cv2.fillPoly(canvas, [pts], _bgr(logo_c), cv2.LINE_AA)
    for k in range(2):  # front and back
        x_off = k * w // 2
        r = max(6, int(min(0.3 * bh, w * float(g.uniform(0.05, 0.09)))))
        cx = x_off + int(w * float(g.uniform(0.08, 0.16)))
        _logo(canvas, g, (cx, top + bh // 2), r, logo_c, band_c)
        lines = int(g.integers(2, 6))
        _text_lines(canvas, g, (cx + r + w // 64, top, x_off + int(0.46 * w), bottom), text_c, lines)
        if g.random() < 0.5:  # a barcode
            bx = x_off + int(0.38 * w)
            by0, by1 = top + int(0.6 * bh), bottom - max(2, bh // 12)
            x = bx
            while x < bx + w // 20:
                bw = int(g.integers(1, 4))
                cv2.rectangle(canvas, (x, by0), (x + bw - 1, by1), (20, 20, 20), -1)
                x += bw + int(g.integers(1, 3))
    cv2.line(canvas, (0, top), (w - 1, top), _bgr(text_c), max(1, h // 200))
    return cv2.cvtColor(canvas, cv2.COLOR_BGR2RGB) / 255.0


def _surface_glass(body, spec, g, base, inks) -> np.ndarray:
    """Tinted glass: the tint with vertical highlight streaks, slightly darker embossed rings and,
    on some, a small neck label."""
    h, w = body.shape[:2]
    u = (np.arange(w) + 0.5) / w
    streak = np.zeros(w)
    for _ in range(int(g.integers(2, 5))):
        c, s = float(g.random()), float(g.uniform(0.004, 0.02))
        d = np.minimum(np.abs(u - c), 1 - np.abs(u - c))
        streak += np.exp(-0.5 * (d / s) ** 2)
    img = body + 0.35 * np.clip(streak, 0, 1)[None, :, None] * (1 - body)
    v = 1 - (np.arange(h) + 0.5) / h
    rings = np.zeros(h)
    for _ in range(int(g.integers(0, 4))):
        rings += np.exp(-0.5 * ((v - float(g.uniform(0.1, 0.6))) / 0.004) ** 2)
    img = img * (1 - 0.25 * np.clip(rings, 0, 1))[:, None, None]
    if g.random() < 0.35:
        top, bottom = int(h * (1 - float(g.uniform(0.75, 0.8)))), int(h * (1 - float(g.uniform(0.68, 0.72))))
        img[top:bottom] = inks[0]
    return img


def _surface_glaze(body, spec, g, base, inks) -> np.ndarray:
    """A ceramic glaze: the colour pooling a little (smooth noise), fine iron speckle on some and,
    on some, thin coloured rim lines."""
    h, w = body.shape[:2]
    pool = spectral_noise((h, w), g, 3.0)
    img = body * (0.93 + 0.1 * pool)[..., None]
    if g.random() < 0.5:
        speck = _share(spectral_noise((h, w), g, 0.3), 0.04)
        img[speck] = 0.55 * img[speck]
    if g.random() < 0.5:
        for _ in range(int(g.integers(1, 3))):
            y = int(h * float(g.uniform(0.45, 0.6)))
            img[y : y + max(2, h // 80)] = inks[0]
    return img


def _surface_decor(body, spec, g, base, inks) -> np.ndarray:
    """Decorated ceramic or card: a glaze with a band of repeated motifs (flowers, dots, chevrons
    or a checker) in the inks between the v's of ``spec.band``."""
    img = _surface_glaze(body, spec, g, base, inks)
    h, w = img.shape[:2]
    canvas = np.ascontiguousarray(np.round(img[..., ::-1] * 255).astype(np.uint8))
    v0, v1 = spec.band
    top, bottom = int((1 - v1) * h), int((1 - v0) * h)
    bh = max(4, bottom - top)
    motif = int(g.integers(4))
    repeats = int(g.integers(6, 16))
    step = w / repeats
    r = max(3, int(min(0.4 * bh, 0.35 * step)))
    for k in range(repeats):
        cx, cy = int((k + 0.5) * step), top + bh // 2
        col = inks[k % len(inks)]
        if motif == 0:  # flower
            for a in np.linspace(0, 2 * np.pi, 6)[:-1]:
                p = (int(cx + 0.55 * r * np.cos(a)), int(cy + 0.55 * r * np.sin(a)))
                cv2.circle(canvas, p, max(2, r // 2), _bgr(col), -1, cv2.LINE_AA)
            cv2.circle(canvas, (cx, cy), max(1, r // 3), _bgr(inks[-1]), -1, cv2.LINE_AA)
        elif motif == 1:  # dots
            cv2.circle(canvas, (cx, cy), r, _bgr(col), -1, cv2.LINE_AA)
        elif motif == 2:  # chevron
            pts = np.array([[cx - r, cy + r // 2], [cx, cy - r // 2], [cx + r, cy + r // 2]], np.int32)
            cv2.polylines(canvas, [pts], False, _bgr(col), max(2, r // 3), cv2.LINE_AA)
        else:  # checker squares
            cv2.rectangle(canvas, (cx - r, cy - r), (cx + r, cy + r), _bgr(col), -1)
    return cv2.cvtColor(canvas, cv2.COLOR_BGR2RGB) / 255.0


def _surface_metal(body, spec, g, base, inks) -> np.ndarray:
    """Brushed or polished metal: grey streaks elongated along u and soft highlight bands."""
    h, w = body.shape[:2]
    brush = spectral_noise((h, w), g, 1.2, stretch=float(g.uniform(6, 20)))
    img = body * (0.85 + 0.25 * brush)[..., None]
    u = (np.arange(w) + 0.5) / w
    c = float(g.random())
    d = np.minimum(np.abs(u - c), 1 - np.abs(u - c))
    img = img + 0.25 * np.exp(-0.5 * (d / 0.05) ** 2)[None, :, None] * (1 - img)
    return img


def _surface_plastic(body, spec, g, base, inks) -> np.ndarray:
    """Moulded plastic or paint: an even colour with a faint mottle, and on some two racing stripes
    along the body or a second-colour grip band."""
    h, w = body.shape[:2]
    img = body * (0.96 + 0.06 * spectral_noise((h, w), g, 2.5))[..., None]
    pattern = int(g.integers(3))
    if pattern == 1:
        y, t = int(h * float(g.uniform(0.2, 0.7))), max(3, h // 40)
        img[y : y + t] = inks[0]
        img[y + 2 * t : y + 3 * t] = inks[0]
    elif pattern == 2:
        y0 = int(h * float(g.uniform(0.0, 0.4)))
        img[y0 : y0 + int(h * float(g.uniform(0.2, 0.5)))] = inks[0]
    return img


def _surface_wood(body, spec, g, base, inks) -> np.ndarray:
    """Wood: growth rings bent by smooth noise, darker late wood in the first ink, fine pores."""
    h, w = body.shape[:2]
    warp = spectral_noise((h, w), g, 3.0)
    v = np.linspace(0, 1, h)[:, None]
    rings = 0.5 + 0.5 * np.sin(2 * np.pi * (float(g.uniform(8, 25)) * v + 3.0 * warp))
    img = _mix(rings**3 * 0.6, base, inks[0])
    pores = _share(spectral_noise((h, w), g, 0.5, stretch=8.0), 0.05)
    img[pores] *= 0.8
    return img


def _surface_paper(body, spec, g, base, inks) -> np.ndarray:
    """Soft paper or card: fine fibre noise, an embossed quilting lattice, and a faint print on some."""
    h, w = body.shape[:2]
    img = body * (0.95 + 0.07 * spectral_noise((h, w), g, 0.8))[..., None]
    period = int(g.integers(w // 48, w // 20))
    yy, xx = np.mgrid[0:h, 0:w]
    quilt = ((xx + yy) % period < 2) | ((xx - yy) % period < 2)
    img[quilt] *= 0.9
    if g.random() < 0.4:
        dots = _share(spectral_noise((h, w), g, 2.0), 0.1)
        img[dots] = 0.7 * img[dots] + 0.3 * np.asarray(inks[0])
    return img


def _surface_peel(body, spec, g, base, inks) -> np.ndarray:
    """Citrus peel: the fruit's colour with a faint mottle (first ink), dense small dark pores (the
    dimples' oil glands) and a few light specks."""
    h, w = body.shape[:2]
    mottle = spectral_noise((h, w), g, 3.0)
    img = _mix(0.35 * mottle, base, inks[0])
    pores = _share(spectral_noise((h, w), g, 0.2), 0.12)
    img[pores] *= 0.82
    light = _share(spectral_noise((h, w), g, 0.2), 0.02)
    img[light] = 0.6 * img[light] + 0.4
    return img


def _surface_earth(body, spec, g, base, inks) -> np.ndarray:
    """An earthy skin: strong blotchy colour changes, soil patches and eyes in the inks, and fine
    dark rings across the root."""
    h, w = body.shape[:2]
    blotch = spectral_noise((h, w), g, 2.2)
    img = _mix(0.5 * blotch, base, inks[0])
    soil = _share(spectral_noise((h, w), g, 2.8), float(g.uniform(0.05, 0.25)))
    img[soil] = 0.5 * img[soil] + 0.5 * np.asarray(inks[1 % len(inks)])
    eyes = _share(spectral_noise((h, w), g, 0.1), 0.01)
    img[eyes] *= 0.55
    for _ in range(int(g.integers(6, 20))):
        y = int(g.integers(0, h))
        img[y : y + max(1, h // 300)] *= 0.75
    return img


def _surface_felt(body, spec, g, base, inks) -> np.ndarray:
    """Felt (a tennis ball): fuzzy high-frequency noise over the colour and a white curved seam."""
    h, w = body.shape[:2]
    img = body * (0.85 + 0.25 * spectral_noise((h, w), g, 0.4))[..., None]
    u = (np.arange(w) + 0.5) / w
    yc = 0.5 * h + 0.28 * h * np.sin(4 * np.pi * u + float(g.uniform(0, 2 * np.pi)))
    yy = np.arange(h)[:, None]
    seam = np.abs(yy - yc[None, :]) < max(2, h // 60)
    img[seam] = 0.95
    return img


def _surface_panels(body, spec, g, base, inks) -> np.ndarray:
    """A ball of panels: coloured segments round it (a beach ball) or dark patches on the colour
    (a football)."""
    h, w = body.shape[:2]
    if g.random() < 0.5:
        k = int(g.integers(4, 9))
        cols = [base, *inks]
        idx = (np.arange(w) * k // w) % len(cols)
        return np.broadcast_to(np.asarray(cols)[idx][None], (h, w, 3)).copy()
    img = body.copy()
    canvas = np.ascontiguousarray(np.round(img[..., ::-1] * 255).astype(np.uint8))
    n_rows = int(g.integers(3, 6))
    for r in range(n_rows):
        y = int((r + 0.5) * h / n_rows)
        n = int(g.integers(4, 8))
        for c in range(n):
            x = int((c + 0.5 * (r % 2)) * w / n)
            rad = int(0.25 * min(h / n_rows, w / n))
            a = np.linspace(0, 2 * np.pi, 6)[:-1]
            pts = np.stack([x + rad * np.cos(a), y + rad * np.sin(a)], 1).astype(np.int32)
            _draw_wrapped(canvas, lambda cv, dx, p=pts: cv2.fillPoly(cv, [p + [dx, 0]], _bgr(inks[0]), cv2.LINE_AA))
    return cv2.cvtColor(canvas, cv2.COLOR_BGR2RGB) / 255.0


def _surface_hide(body, spec, g, base, inks) -> np.ndarray:
    """An animal's coat: the coat colour with large patches (a cow, a pony) or spots in the inks,
    and a fine hair grain."""
    h, w = body.shape[:2]
    img = body * (0.92 + 0.12 * spectral_noise((h, w), g, 0.6, stretch=3.0))[..., None]
    if g.random() < 0.6:
        patch = _share(spectral_noise((h, w), g, float(g.uniform(2.5, 3.5))), float(g.uniform(0.2, 0.45)))
        img[patch] = inks[0]
    else:
        spots = _share(spectral_noise((h, w), g, 1.2), 0.12)
        img[spots] = inks[0]
    return img


def _surface_device(body, spec, g, base, inks) -> np.ndarray:
    """A phone's back: the finish with a faint gradient, a camera module of two or three lenses and a
    small logo."""
    h, w = body.shape[:2]
    img = body * np.linspace(0.92, 1.05, h)[:, None, None]
    canvas = np.ascontiguousarray(np.round(np.clip(img, 0, 1)[..., ::-1] * 255).astype(np.uint8))
    cx, cy = int(w * float(g.uniform(0.15, 0.85))), int(h * float(g.uniform(0.2, 0.8)))
    r = max(4, w // 60)
    cv2.rectangle(canvas, (cx - 2 * r, cy - 3 * r), (cx + 2 * r, cy + 3 * r), _bgr(inks[0]), -1)
    for k in range(int(g.integers(2, 4))):
        cv2.circle(canvas, (cx, cy - 2 * r + 2 * k * r), int(0.8 * r), (10, 10, 10), -1, cv2.LINE_AA)
    _logo(
        canvas,
        g,
        (int(w * float(g.uniform(0.2, 0.8))), int(h * float(g.uniform(0.2, 0.8)))),
        2 * r,
        inks[1 % len(inks)],
        base,
    )
    return cv2.cvtColor(canvas, cv2.COLOR_BGR2RGB) / 255.0


SURFACES = {
    "print": _surface_print,
    "glass": _surface_glass,
    "glaze": _surface_glaze,
    "decor": _surface_decor,
    "metal": _surface_metal,
    "plastic": _surface_plastic,
    "wood": _surface_wood,
    "paper": _surface_paper,
    "peel": _surface_peel,
    "earth": _surface_earth,
    "felt": _surface_felt,
    "panels": _surface_panels,
    "hide": _surface_hide,
    "device": _surface_device,
}
"""The surface kinds of world v2 (registered texture kinds): name -> renderer (each documented)."""


def _render_surface(spec: TextureSpec, g: np.random.Generator) -> np.ndarray:
    """The image of a v2 texture: the body (``v >= BODY_V0``) drawn by its surface from the body
    colour and inks, and the part tiles in the strip below, each its part colour with a faint grain."""
    n = spec.size
    cols = np.asarray(spec.colors, dtype=float)
    parts, base, inks = cols[:_N_PARTS], cols[_N_PARTS], cols[_N_PARTS + 1 :]
    h_body = int(round(n * (1 - _shapes.BODY_V0)))
    body = np.broadcast_to(base, (h_body, n, 3)).copy()
    body = SURFACES[spec.kind](body, spec, g, base, inks)
    strip = np.empty((n - h_body, n, 3))
    edges = np.linspace(0, n, _N_PARTS + 1).astype(int)
    grain = 0.96 + 0.06 * spectral_noise((n - h_body, n), g, 1.0)
    for k in range(_N_PARTS):
        strip[:, edges[k] : edges[k + 1]] = parts[k]
    strip *= grain[..., None]
    img = np.concatenate([body, strip], axis=0)
    return np.clip(np.round(img * 255), 0, 255).astype(np.uint8)


SURFACE_VERSION = "surface-2"
"""The version of the surface renderers (part of every v2 texture's cache key): bumped when they change."""

for _kind in SURFACES:
    register_kind(_kind, _N_PARTS + 2, _render_surface, SURFACE_VERSION)


APPEARANCE: dict[str, AppearanceModel] = load_appearance()
"""The appearance model of every category generator (``data/catalogues/appearance.toml``)."""


# ----------------------------------------------------------------------------------------------
# drawing a look, and the worlds
# ----------------------------------------------------------------------------------------------

_OPEN = {"mug", "bowl", "plate", "vase", "teapot"}
_BOXES = {"carton", "tissue_box", "phone"}


def _band(generator: str, g: np.random.Generator) -> tuple[float, float]:
    """Where a print or decoration sits on the body (v of the body's texture coordinates, which
    follow the profile): low on open containers (their outer wall is about the first half), all
    over a box, the middle of a can's side, the body of a bottle or tube."""
    if generator in _OPEN:
        v0 = float(g.uniform(0.12, 0.25))
        return v0, v0 + float(g.uniform(0.08, 0.2))
    if generator in _BOXES:
        return 0.0, 1.0
    if generator == "can":
        v0 = float(g.uniform(0.1, 0.2))
        return v0, float(g.uniform(0.75, 0.9))
    v0 = float(g.uniform(0.2, 0.35))
    return v0, v0 + float(g.uniform(0.2, 0.35))


def draw_look(generator: str, seed: int, heldout: bool = False) -> tuple[TextureSpec, tuple[float, ...], str]:
    """One instance's look from the category's model: its texture, nominal RGB colour and material.

    The look is drawn by weight from the model's ``looks`` (``heldout``: its ``heldout`` looks), the
    body colour from ``base`` plus the jitter, three inks from ``ink``, one colour per part role
    from ``parts`` (the body colour for roles the category has no parts of), and the surface's
    numbers from the same seeded stream.
    """
    if generator not in APPEARANCE:
        raise ValueError(f"no appearance model for generator {generator!r}; known: {sorted(APPEARANCE)}")
    model = APPEARANCE[generator]
    g = rng(seed)
    looks = model.heldout if heldout else model.looks
    w = np.array([lk.weight for lk in looks])
    look = looks[int(g.choice(len(looks), p=w / w.sum()))]
    base = np.clip(np.asarray(model.base[int(g.integers(len(model.base)))]) + g.normal(0, model.jitter, 3), 0, 1)
    order = g.permutation(len(model.ink))
    inks = [model.ink[order[k % len(order)]] for k in range(3)]
    parts = dict(model.parts)
    part_cols = [
        parts[r][int(g.integers(len(parts[r])))] if r in parts else tuple(base) for r in _shapes.PART_ROLES_ORDER
    ]
    texture = TextureSpec(
        look.surface,
        tuple(tuple(float(x) for x in c) for c in (*part_cols, base, *inks)),
        scale=float(g.integers(4, 12)),
        band=_band(generator, g),
        seed=int(g.integers(2**31)),
        size=TEXTURE_SIZE,
    )
    return texture, tuple(float(x) for x in base), look.material


def _world_seed(seed: int, *labels) -> int:
    words = [int(seed)] + [zlib.crc32(str(x).encode()) for x in labels]
    return int(np.random.SeedSequence(words).generate_state(1)[0])


_SETS = {"restaurant": _shapes.RESTAURANT, "household": _shapes.HOUSEHOLD}


@dataclass(frozen=True)
class ObjectWorld:
    """Which objects the category sets are made of: ``version`` one of :data:`WORLDS` (module
    docstring). ``ObjectWorld()`` is today's world, v1."""

    version: str = "v1"

    def __post_init__(self) -> None:
        choice("world version", self.version, WORLDS)

    def instance(self, category_set: str, category: str, instance: int, seed: int = 0) -> ObjectSpec:
        """Instance ``instance`` of ``category`` of ``category_set`` in this world (:func:`world_instance`)."""
        return world_instance(self, category_set, category, instance, seed)

    def instances(self, category_set: str, n_per_category: int, seed: int = 0) -> list[ObjectSpec]:
        """``n_per_category`` instances of every category of the set, category by category."""
        n = count("n_per_category", n_per_category, minimum=1, maximum=1000)
        cats = _check_set(category_set)
        return [self.instance(category_set, c, k, seed) for c in cats for k in range(n)]


WORLD_V1 = ObjectWorld("v1")
WORLD_V2 = ObjectWorld("v2")
WORLD_HELDOUT = ObjectWorld("heldout")


def _check_set(category_set: str) -> dict[str, str]:
    if category_set not in _SETS:
        raise ValueError(f"unknown category set {category_set!r}; expected one of {sorted(_SETS)}")
    return _SETS[category_set]


def world_instance(
    world: ObjectWorld | str, category_set: str, category: str, instance: int, seed: int = 0
) -> ObjectSpec:
    """Instance ``instance`` of ``category`` (a label of ``category_set``: ``"restaurant"`` or
    ``"household"``) in ``world`` (an :class:`ObjectWorld` or its version string).

    v1 is :func:`recoglib.sim.objects.category_instance`, unchanged. v2 and the held-out family
    draw the shape from the world's generator (``v2_<generator>``, ``heldout_<generator>``: ranges,
    part layout and deformation of :mod:`recoglib.sim.shapes`) and the look from the category's
    appearance model (:func:`draw_look`), from a seed derived from (``seed``, world, set, category,
    instance); the name is ``<category>_<instance:02d>`` as in v1.

    Raises
    ------
    ValueError
        for an unknown world, category set or category, or a negative instance.
    """
    if isinstance(world, str):
        world = ObjectWorld(world)
    if not isinstance(world, ObjectWorld):
        raise ValueError(f"world must be an ObjectWorld or one of {list(WORLDS)}, got {world!r}")
    if world.version == "v1":
        return category_instance(category_set, category, instance, seed)
    cats = _check_set(category_set)
    if category not in cats:
        raise ValueError(f"unknown category {category!r} in set {category_set!r}; expected one of {list(cats)}")
    instance = count("instance", instance, minimum=0, maximum=10**6)
    seed = count("seed", seed, minimum=0)
    generator = cats[category]
    s = _world_seed(seed, world.version, category_set, category, instance)
    texture, colour, material = draw_look(generator, _world_seed(s, "look"), heldout=world.version == "heldout")
    return ObjectSpec(
        name=f"{category}_{instance:02d}",
        shape="mesh",
        mesh=MeshSpec(_shapes.WORLD_GENERATORS[world.version][generator], {}, s),
        color=(*colour, 1.0),
        density=MATERIALS[material],
        texture=texture,
        category=category,
        material=material,
    )


# ----------------------------------------------------------------------------------------------
# resolution
# ----------------------------------------------------------------------------------------------


def camera_pixels_per_mm(distance: float, fx: float | None = None) -> float:
    """Pixels per millimetre the camera puts on a surface facing it at ``distance`` m: :math:`f_x / Z`
    (pinhole model), with the Videre STH-MDCS focal length when ``fx`` is None."""
    distance = real("distance", distance, unit="m", low=0.05, high=5.0)
    f = VIDERE_STH_MDCS.fx if fx is None else real("fx", fx, unit="px", low=1.0, high=1e5)
    return float(f / (1000.0 * distance))


def texels_per_mm(mesh: Mesh, size: int = TEXTURE_SIZE) -> float:
    """The median, over the body faces of ``mesh`` (texture ``v`` above :data:`~recoglib.sim.shapes.BODY_V0`),
    of a face's texture pixels per millimetre: :math:`\\sqrt{A_{uv} s^2 / A_{3D}}` with ``A_uv`` its
    area in texture coordinates, ``s`` the texture size and ``A_3D`` its area in mm^2."""
    if not isinstance(mesh, Mesh) or mesh.uv is None:
        raise ValueError("texels_per_mm needs a Mesh with texture coordinates")
    size = count("size", size, minimum=1, maximum=8192)
    v, f, uv = mesh.vertices * 1000.0, mesh.faces, mesh.uv
    a3 = 0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1)
    d1, d2 = uv[f[:, 1]] - uv[f[:, 0]], uv[f[:, 2]] - uv[f[:, 0]]
    auv = 0.5 * np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    body = (uv[f].mean(axis=1)[:, 1] > _shapes.BODY_V0) & (a3 > 1e-6) & (auv > 0)
    if not body.any():
        raise ValueError("the mesh has no textured body faces")
    return float(np.median(np.sqrt(auv[body] * size**2 / a3[body])))
