"""Procedural, seeded textures for the scene objects, cached as PNG files.

A :class:`TextureSpec` names a pattern (``kind``), its colours and a few numbers; rendering it
(:func:`render_texture`) gives an RGB image, and :func:`texture_path` writes it once under
``cache_dir("textures")`` with a file name made from a hash of the parameters and the seed.
The patterns give 2-D descriptors (SIFT, HoG, colour histograms) something to describe:

- ``solid``: one colour.
- ``stripes``: bands of the colours in turn, ``scale`` bands across, tilted by ``angle_deg``.
- ``checker``: a ``scale`` x ``scale`` board of the first two colours.
- ``noise``: fractal value noise blending the first colour into the second (stone, peel,
  cardboard); ``scale`` is the coarsest feature count across.
- ``marble``: the first colour with veins of the second, bent by fractal noise.
- ``dots``: randomly placed discs of the other colours on the first.
- ``label``: a background (first colour) with a printed band (second colour) between heights
  ``band`` = (v0, v1) carrying lines of text-like marks and a logo (third colour), as on
  bottles, cans and boxes.
- ``veneer``: a flat-sawn wood surface (a table top): the grain runs along u; ``scale`` bands of
  darker late wood (second colour) across v on the early wood (first colour), bent by smooth
  noise into the arcs of flat-sawn figure, with fibre streaks along the grain and small dark
  ray flecks (:func:`_veneer`).

Images are in texture space: u runs left to right, v bottom to top (row 0 of the image is
v = 1), the convention of OBJ files and pybullet. Patterns that repeat along u are periodic in
u, so a texture wrapped round a revolved body has no seam.

A user's mesh file brings its own texture: :class:`FileTexture` names the files, and
:func:`texture_path` gives their atlas (:func:`recoglib.sim.mesh.mesh_file_atlas`).
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from recoglib import rng
from recoglib.cache import cached
from recoglib.paths import cache_dir
from recoglib.sim.mesh import mesh_file_atlas, png_bytes

__all__ = [
    "KINDS",
    "FileTexture",
    "TextureSpec",
    "register_kind",
    "render_texture",
    "renderer_texture",
    "spectral_noise",
    "texture_path",
]

KINDS = ("solid", "stripes", "checker", "noise", "marble", "dots", "label", "veneer")
_VERSION = "tex-1"
_MIN_COLOURS = {"solid": 1, "stripes": 2, "checker": 2, "noise": 2, "marble": 2, "dots": 2, "label": 3, "veneer": 2}
_REGISTERED: dict = {}  # kind -> renderer(spec, generator) -> uint8 RGB image, from register_kind


_KIND_VERSIONS: dict = {}  # kind -> the version of its renderer, part of the key


def register_kind(kind: str, min_colours: int, renderer, version: str) -> None:
    """Add a texture kind drawn by another module (:mod:`recoglib.sim.appearance`):
    ``renderer(spec, g)`` returns the (size, size, 3) uint8 image of ``spec`` from the generator
    ``g`` of its seed; ``version`` (bumped when the renderer changes its pixels) is part of the
    texture's :meth:`TextureSpec.key`, so no image cached from an older renderer is used. The kinds
    of :data:`KINDS` cannot be replaced."""
    if kind in KINDS or (kind in _REGISTERED and _REGISTERED[kind] is not renderer):
        raise ValueError(f"texture kind {kind!r} is already defined")
    _REGISTERED[kind] = renderer
    _MIN_COLOURS[kind] = int(min_colours)
    _KIND_VERSIONS[kind] = str(version)


def _colour_tuple(c: Sequence[float], where: str) -> tuple[float, float, float]:
    arr = np.asarray(c, dtype=float).ravel()
    if arr.shape not in ((3,), (4,)) or not np.all(np.isfinite(arr)) or np.any(arr < 0) or np.any(arr > 1):
        raise ValueError(f"{where} must be RGB (or RGBA) floats in [0, 1], got {tuple(float(x) for x in np.ravel(c))}")
    return tuple(float(x) for x in arr[:3])  # type: ignore[return-value]


@dataclass(frozen=True)
class TextureSpec:
    """A procedural texture: pattern ``kind`` (see :data:`KINDS`), ``colors`` (RGB floats in
    [0, 1]), ``scale`` (repeats or feature count across the image), ``angle_deg`` (stripes),
    ``band`` (label: the v range of the printed band), ``seed`` (``None``: the seed of the
    call that uses it) and ``size`` (pixels per side, a power of two from 32 to 2048)."""

    kind: str
    colors: tuple[tuple[float, float, float], ...]
    scale: float = 8.0
    angle_deg: float = 0.0
    band: tuple[float, float] = (0.3, 0.7)
    seed: int | None = None
    size: int = 256

    def __post_init__(self) -> None:
        if self.kind not in KINDS and self.kind not in _REGISTERED:
            raise ValueError(f"unknown texture kind {self.kind!r}; expected one of {list(KINDS) + list(_REGISTERED)}")
        if isinstance(self.colors, (str, bytes)) or not isinstance(self.colors, Sequence):
            raise ValueError(f"texture colors must be a sequence of RGB triples, got {self.colors!r}")
        cols = tuple(_colour_tuple(c, f"texture colour {k}") for k, c in enumerate(self.colors))
        need = _MIN_COLOURS[self.kind]
        if len(cols) < need:
            raise ValueError(f"a {self.kind!r} texture needs at least {need} colours, got {len(cols)}")
        object.__setattr__(self, "colors", cols)
        scale = float(self.scale)
        if not math.isfinite(scale) or scale <= 0 or scale > 512:
            raise ValueError(f"texture scale must be in (0, 512], got {self.scale!r}")
        object.__setattr__(self, "scale", scale)
        angle = float(self.angle_deg)
        if not math.isfinite(angle):
            raise ValueError(f"texture angle must be finite, got {self.angle_deg!r}")
        object.__setattr__(self, "angle_deg", angle)
        band = tuple(float(b) for b in self.band)
        if len(band) != 2 or not (0.0 <= band[0] < band[1] <= 1.0):
            raise ValueError(f"texture band must be (v0, v1) with 0 <= v0 < v1 <= 1, got {self.band!r}")
        object.__setattr__(self, "band", band)
        if self.seed is not None and (
            isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0
        ):
            raise ValueError(f"texture seed must be a non-negative int or None, got {self.seed!r}")
        if self.seed is not None:
            object.__setattr__(self, "seed", int(self.seed))
        size = self.size
        if (
            isinstance(size, bool)
            or not isinstance(size, (int, np.integer))
            or size < 32
            or size > 2048
            or (size & (size - 1))
        ):
            raise ValueError(f"texture size must be a power of two from 32 to 2048, got {self.size!r}")
        object.__setattr__(self, "size", int(size))

    def resolved_seed(self, seed: int = 0) -> int:
        """The seed this texture draws from: its own, or ``seed`` when it has none."""
        return self.seed if self.seed is not None else int(seed)

    def key(self, seed: int = 0) -> str:
        """A hash of every parameter and the resolved seed (names the cached PNG)."""
        payload = json.dumps(
            [
                _VERSION + _KIND_VERSIONS.get(self.kind, ""),
                self.kind,
                self.colors,
                self.scale,
                self.angle_deg,
                self.band,
                self.resolved_seed(seed),
                self.size,
            ],
            separators=(",", ":"),
        )
        return hashlib.sha1(payload.encode()).hexdigest()[:16]

    def to_dict(self) -> dict:
        """The spec as plain data (for catalogues and JSON)."""
        d = {
            "kind": self.kind,
            "colors": [list(c) for c in self.colors],
            "scale": self.scale,
            "angle_deg": self.angle_deg,
            "band": list(self.band),
            "size": self.size,
        }
        if self.seed is not None:
            d["seed"] = self.seed
        return d

    @classmethod
    def from_dict(cls, d: dict) -> TextureSpec:
        """Build a spec from plain data, as written by :meth:`to_dict` or a TOML catalogue."""
        if not isinstance(d, dict):
            raise ValueError(f"a texture must be a table of fields, got {d!r}")
        allowed = {"kind", "colors", "scale", "angle_deg", "band", "seed", "size"}
        unknown = set(d) - allowed
        if unknown:
            raise ValueError(f"unknown texture field(s) {sorted(unknown)}; allowed: {sorted(allowed)}")
        if "kind" not in d or "colors" not in d:
            raise ValueError("a texture needs 'kind' and 'colors'")
        kw = dict(d)
        kw["colors"] = tuple(tuple(c) for c in d["colors"])
        if "band" in kw:
            kw["band"] = tuple(kw["band"])
        return cls(**kw)


# ----------------------------------------------------------------------------------------------
# pattern helpers
# ----------------------------------------------------------------------------------------------


def _grid(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Texture coordinates (u, v) of pixel centres, each (n, n); row 0 is v near 1."""
    c = (np.arange(n) + 0.5) / n
    u, v = np.meshgrid(c, c[::-1])
    return u, v


def _value_noise(n: int, cells: int, g: np.random.Generator) -> np.ndarray:
    """Periodic value noise in [0, 1]: a random ``cells`` x ``cells`` lattice, smoothly
    (cubically) interpolated to n x n and wrapping at the borders."""
    cells = max(1, int(cells))
    lattice = g.random((cells, cells))
    pad = np.pad(lattice, 2, mode="wrap")
    up = cv2.resize(pad, ((cells + 4) * n // cells, (cells + 4) * n // cells), interpolation=cv2.INTER_CUBIC)
    off = 2 * n // cells
    return np.clip(up[off : off + n, off : off + n], 0.0, 1.0)


def _fractal(n: int, base: int, g: np.random.Generator, octaves: int = 4) -> np.ndarray:
    """Sum of value noise octaves (frequencies base, 2 base, ...; amplitudes halving), [0, 1]."""
    acc = np.zeros((n, n))
    amp, total = 1.0, 0.0
    for k in range(octaves):
        cells = min(base * 2**k, n // 2)
        acc += amp * _value_noise(n, cells, g)
        total += amp
        amp *= 0.5
    acc /= total
    lo, hi = acc.min(), acc.max()
    return (acc - lo) / (hi - lo) if hi > lo else np.zeros_like(acc)


def spectral_noise(shape: tuple[int, int], g: np.random.Generator, beta: float, stretch: float = 1.0) -> np.ndarray:
    """Periodic noise in [0, 1]: white noise shaped in the Fourier domain by a power spectrum
    :math:`1 / |k|^{\\beta}` (larger ``beta``: smoother); ``stretch`` > 1 elongates features along u
    (brushed metal, wood grain). Periodic in both directions, so it wraps round a revolved body."""
    h, w = shape
    ky = np.fft.fftfreq(h)[:, None] * h
    kx = np.fft.rfftfreq(w)[None, :] * w
    k = np.sqrt((kx / stretch) ** 2 + (ky * 1.0) ** 2)
    k[0, 0] = 1.0
    amp = k ** (-beta / 2.0)
    amp[0, 0] = 0.0
    spec = amp * (g.normal(size=amp.shape) + 1j * g.normal(size=amp.shape))
    field = np.fft.irfft2(spec, s=(h, w))
    lo, hi = field.min(), field.max()
    return (field - lo) / (hi - lo) if hi > lo else np.zeros(shape)


def _blend(t: np.ndarray, c0: np.ndarray, c1: np.ndarray) -> np.ndarray:
    return (1 - t)[..., None] * c0 + t[..., None] * c1


def render_texture(spec: TextureSpec, seed: int = 0) -> np.ndarray:
    """Render ``spec`` as an RGB uint8 image (size, size, 3); ``seed`` is used when the spec
    has none. The same spec and seed always give the same pixels."""
    if not isinstance(spec, TextureSpec):
        raise ValueError(f"render_texture takes a TextureSpec, got {type(spec).__name__}")
    n = spec.size
    g = rng(spec.resolved_seed(seed))
    cols = np.asarray(spec.colors, dtype=float)
    u, v = _grid(n)
    kind = spec.kind
    if kind in _REGISTERED:
        return np.ascontiguousarray(_REGISTERED[kind](spec, g), dtype=np.uint8)
    if kind == "solid":
        img = np.broadcast_to(cols[0], (n, n, 3)).copy()
    elif kind == "stripes":
        a = math.radians(spec.angle_deg)
        # across-stripe coordinate; with angle 0 the bands follow v (vertical stripes on a
        # revolved body) and an integer scale keeps the pattern periodic in u
        s = u * math.cos(a) + v * math.sin(a)
        idx = np.floor(s * spec.scale).astype(int) % len(cols)
        img = cols[idx]
    elif kind == "checker":
        k = max(1, int(round(spec.scale)))
        idx = (np.floor(u * k).astype(int) + np.floor(v * k).astype(int)) % 2
        img = cols[idx]
    elif kind == "noise":
        t = _fractal(n, max(1, int(round(spec.scale))), g)
        img = _blend(t, cols[0], cols[1])
        if len(cols) > 2:
            spots = _fractal(n, max(2, int(round(spec.scale * 4))), g) > 0.78
            img[spots] = cols[2]
    elif kind == "marble":
        t = _fractal(n, max(1, int(round(spec.scale / 2))), g)
        k = max(1, int(round(spec.scale)))
        vein = np.abs(np.sin(np.pi * (u * k + 4.0 * t)))
        img = _blend(1 - vein**0.25, cols[0], cols[1])
    elif kind == "dots":
        img = np.broadcast_to(cols[0], (n, n, 3)).copy()
        count = max(1, int(round(spec.scale**2)))
        centres = g.random((count, 2)) * n
        radii = (0.25 + 0.2 * g.random(count)) * n / max(spec.scale, 1.0)
        which = 1 + g.integers(len(cols) - 1, size=count)
        canvas = np.round(img[..., ::-1] * 255).astype(np.uint8)  # cv2 draws in BGR
        for (x, y), r, w in zip(centres, radii, which):  # a few dozen discs
            colour = tuple(int(round(255 * c)) for c in cols[w][::-1])
            for dx in (-n, 0, n):  # wrap in u
                cv2.circle(canvas, (int(round(x + dx)), int(round(y))), max(1, int(round(r))), colour, -1, cv2.LINE_AA)
        return cv2.cvtColor(canvas, cv2.COLOR_BGR2RGB)
    elif kind == "veneer":
        return _veneer(spec, g, cols, n)
    else:  # label
        return _label(spec, g, cols, n)
    return np.clip(np.round(img * 255), 0, 255).astype(np.uint8)


def _veneer(spec: TextureSpec, g: np.random.Generator, cols: np.ndarray, n: int) -> np.ndarray:
    """Flat-sawn wood veneer, grain along u (the figure a light hardwood table top shows).

    A board sawn tangentially to the growth rings shows each ring as a band of pale early wood
    and a narrower, darker band of late wood; where the cut meets the rings at a shallow angle
    the bands widen and bend into arcs. So: bands of phase ``scale * r(v) + warp`` (``r`` drifting
    by up to a third from v, as ring widths vary from year to year; ``warp`` a smooth field
    elongated along the grain, four bands in amplitude), late wood where the cubed
    sinusoid of the phase is high (narrow dark bands), 20 % of fibre streaks along the grain
    mixed in, and 4 % of the surface in ray flecks 15 % darker (the medullary rays of beech and
    oak, a few millimetres long)."""
    warp = spectral_noise((n, n), g, 3.0, stretch=4.0)
    # rings of varying width: the phase advances at a rate that drifts by up to a third (wet
    # and dry years), over a cumulative sum of smooth noise along v
    rate = 1.0 + 0.33 * (2.0 * spectral_noise((n, 1), g, 2.0)[:, 0] - 1.0)
    ring = np.cumsum(rate[::-1])[::-1][:, None] / n  # rows run top (v = 1) to bottom
    late = (0.5 + 0.5 * np.sin(2 * np.pi * (spec.scale * ring + 4.0 * warp))) ** 3
    fibre = spectral_noise((n, n), g, 1.0, stretch=12.0)
    img = _blend(0.8 * late + 0.2 * fibre, cols[0], cols[1])
    flecks = spectral_noise((n, n), g, 0.3, stretch=3.0)
    img[flecks > np.quantile(flecks, 0.96)] *= 0.85
    return np.clip(np.round(img * 255), 0, 255).astype(np.uint8)


_LETTERS = np.array(list("ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789"))


def _label(spec: TextureSpec, g: np.random.Generator, cols: np.ndarray, n: int) -> np.ndarray:
    """A label: background, a printed band with lines of random words and a logo."""
    bg = tuple(int(round(255 * c)) for c in cols[0][::-1])
    band_c = tuple(int(round(255 * c)) for c in cols[1][::-1])
    ink = tuple(int(round(255 * c)) for c in cols[2][::-1])
    accent = tuple(int(round(255 * c)) for c in (cols[3] if len(cols) > 3 else cols[2])[::-1])
    canvas = np.empty((n, n, 3), np.uint8)
    canvas[:] = bg
    v0, v1 = spec.band
    top, bottom = int(round((1 - v1) * n)), int(round((1 - v0) * n))
    canvas[top:bottom] = band_c
    h = bottom - top
    # a logo: a filled ellipse with a ring, at a random place in the band's left third
    cx = int(g.uniform(0.08, 0.3) * n)
    cy = top + int(0.5 * h)
    ax = max(3, int(g.uniform(0.05, 0.1) * n))
    ay = max(3, int(min(0.35 * h, g.uniform(0.05, 0.1) * n)))
    cv2.ellipse(canvas, (cx, cy), (ax, ay), 0, 0, 360, accent, -1, cv2.LINE_AA)
    cv2.ellipse(
        canvas,
        (cx, cy),
        (max(2, int(0.6 * ax)), max(2, int(0.6 * ay))),
        0,
        0,
        360,
        band_c,
        max(1, n // 128),
        cv2.LINE_AA,
    )
    # lines of words in Hershey fonts (text-like marks with corners and strokes)
    lines = max(1, int(round(spec.scale / 2)))
    line_h = h / (lines + 1)
    font_scale = max(0.2, min(2.5, 0.03 * line_h))
    x0 = cx + ax + n // 32
    for k in range(lines):
        y = int(top + (k + 1) * line_h + 0.3 * line_h)
        words = " ".join("".join(g.choice(_LETTERS, size=int(g.integers(2, 7)))) for _ in range(4))
        thickness = max(1, int(round(font_scale * 2)))
        font = (cv2.FONT_HERSHEY_SIMPLEX, cv2.FONT_HERSHEY_DUPLEX, cv2.FONT_HERSHEY_TRIPLEX)[int(g.integers(3))]
        cv2.putText(canvas, words, (x0, y), font, font_scale, ink, thickness, cv2.LINE_AA)
    # thin rules above and below the band
    cv2.line(canvas, (0, top), (n - 1, top), ink, max(1, n // 256))
    cv2.line(canvas, (0, bottom - 1), (n - 1, bottom - 1), ink, max(1, n // 256))
    return cv2.cvtColor(canvas, cv2.COLOR_BGR2RGB)


@dataclass(frozen=True)
class FileTexture:
    """The texture of a user's mesh file (or files): their parts' images and colours in one atlas.

    ``files`` are the mesh files' paths, ``content`` their :func:`recoglib.sim.mesh.mesh_file_digest`
    (so an edited image is a new texture). :class:`recoglib.sim.ObjectSpec` sets it for a mesh file
    with materials; :func:`texture_path` gives the atlas PNG.
    """

    files: tuple[str, ...]
    content: str

    def key(self, seed: int = 0) -> str:
        """The files' content digest (the seed changes nothing)."""
        return self.content


def texture_path(spec: TextureSpec | FileTexture, seed: int = 0) -> Path:
    """The cached PNG of ``spec`` (rendered with ``seed`` when the spec has none), checked and
    written atomically under ``cache_dir("textures")`` when missing or damaged (:mod:`recoglib.cache`);
    for a :class:`FileTexture`, the atlas of its mesh files."""
    if isinstance(spec, FileTexture):
        return mesh_file_atlas(list(spec.files))
    if not isinstance(spec, TextureSpec):
        raise ValueError(f"texture_path takes a TextureSpec, got {type(spec).__name__}")
    name = f"{spec.kind}_{spec.key(seed)}"

    def build(tmp: Path) -> None:
        tmp.write_bytes(png_bytes(render_texture(spec, seed), f"texture {name}.png"))

    return cached(cache_dir("textures") / f"{name}.png", {"texture": name}, build)


def renderer_texture(png: str | Path) -> Path:
    """The file pybullet loads for the texture PNG ``png`` (:func:`texture_path`): the same pixels
    as an uncompressed 24-bit BMP beside it, written once (:func:`recoglib.cache.cached`, made from
    the PNG's bytes, so an edited PNG gets a new copy).

    pybullet loads a 1024 x 1024 texture from the BMP in a quarter of the time it takes from the PNG
    (about 11 against 42 ms of CPU: ``benchmarks/bench_textures.py``), and every new rig loads its
    objects' textures again. The PNG stays the texture's
    file of record: its bytes are what :func:`recoglib.views.object_digest` and the caches' sources
    hash, so the copy changes no key, no seed and no rendered pixel."""
    png = Path(png)
    if png.suffix.lower() != ".png":
        raise ValueError(f"png must be a texture's .png file, got {str(png)!r}")

    def build(tmp: Path) -> None:
        image = cv2.imread(str(png), cv2.IMREAD_UNCHANGED)
        if image is None or image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
            raise ValueError(f"texture {png.name} is not an 8-bit RGB PNG, which the renderer's copy needs")
        ok, buf = cv2.imencode(".bmp", image)
        if not ok:  # pragma: no cover - cv2 failure
            raise RuntimeError(f"could not encode texture {png.name} as BMP")
        tmp.write_bytes(buf.tobytes())

    return cached(png.with_suffix(".bmp"), {"renderer_texture": png.name}, build, sources=[png])
