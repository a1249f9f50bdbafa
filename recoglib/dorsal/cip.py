"""CIP orientation-selective populations: the SOS and AOS transfer functions.

The caudal intraparietal area (CIP) holds two populations that code the 3D orientation of an
object: surface-orientation-selective (SOS) neurons, which respond best to flat, plate-like
objects (Shikata et al., 1996), and axis-orientation-selective (AOS) neurons, which respond best
to long, thin objects (Sakata et al., 1998). The thesis chapter "Object perception and
recognition" (section 8.4.3, eqs. 8.1 and 8.2) models the two responses as functions of the
principal dimensions of the object's bounding box, :math:`D_1 \\ge D_2 \\ge D_3` in millimetres,
and of the comfortable hand opening :math:`H = 150` mm; the transfer functions come from
Chinellato and del Pobil (2008).

Functions
---------
``sos_activation``            eq. 8.1 exactly as printed.
``aos_activation``            eq. 8.2 exactly as printed (the reference implementation).
``aos_activation_corrected``  eq. 8.2 with its dimension indices permuted (see below).
``cip_activations``           both responses at once, for a chosen AOS form.

Which AOS form to use
---------------------
Eq. 8.2 as printed contradicts the text that introduces it. Its three penalty terms all grow
with elongation: ``(D1-D2)/(D1+D2)`` and ``0.37 D1/D3`` are zero or minimal for a cube and grow
as the object stretches, and the sigmoid on ``D1`` penalises any object longer than the hand.
The printed function therefore peaks for a cube (at most ``1 - 0.37 = 0.63``) and falls without
bound for bars and plates alike: a 200 x 30 x 30 mm bar scores -2.65 against a 50 mm cube's
0.62. That is the opposite of the selectivity of AOS cells, which fire more for elongated than
for square stimuli (Sakata et al., 1998), and of the chapter's own description of AOS-dominant
objects.

``aos_activation_corrected`` applies the single relabelling ``D1 -> D2, D2 -> D3, D3 -> D1`` to
the printed expression, keeping every constant::

    R_AOS = 1 - (D2 - D3)/(D2 + D3) - 0.37 D2/D1 - 0.5 / (1 + exp(-0.04 (D2 - H)))

The evidence for this particular change, rather than some other repair:

1. It makes eq. 8.2 the term-by-term mirror of eq. 8.1. SOS penalises a non-square large face
   (``D1`` vs ``D2``), thickness relative to that face (``D3/(D1+D2)``) and a thickness beyond the
   hand opening (sigmoid on ``D3``, the dimension the hand closes across on a plate). The
   corrected AOS penalises a non-square cross-section (``D2`` vs ``D3``), cross-section width
   relative to length (``D2/D1``) and a cross-section wider than the hand (sigmoid on ``D2``, the
   dimension the hand closes around on a bar).
2. It is bounded like eq. 8.1: ``R_SOS`` lies in (-0.515, 1] and the corrected ``R_AOS`` in
   (-0.87, 1], whereas the printed ``0.37 D1/D3`` term is unbounded (a 200 x 200 x 5 mm plate
   gives -14.2), which no firing-rate model would produce.
3. It gives the orderings the neurophysiology asks for on every grid we test (see
   ``tests/test_dorsal_cip.py``): bar > cube > plate for AOS, plate > cube > bar for SOS, and AOS
   rising monotonically with ``D1`` at a fixed cross-section.
4. It is the smallest change that does: swapping only ``D1/D3`` for ``D3/D1`` still leaves the
   cube above the bar (the ``(D1-D2)/(D1+D2)`` term still punishes elongation), and reading the
   dimensions in ascending order instead makes a thin plate the most AOS-like object of all.

What remains uncertain: the primary derivation (Chinellato and del Pobil, 2008, and chapter 6.1
of their later book) could not be consulted, so the exact original expression is not confirmed;
the constants were tuned on neural data we do not have, so the corrected form's absolute values
carry no calibration of their own; whether the hand-size sigmoid acts on ``D2`` (as here) or on
``D3`` cannot be decided from the printed text.

Later chapters (the LOC recognition features) should use the corrected form
(``aos="corrected"`` in :func:`cip_activations`, the default): a feature that is meant to signal
elongation must increase with elongation, and the printed form would hand LOC a second, noisier
"cubeness" score strongly correlated with SOS. The printed form stays available as
``aos_activation`` so that the chapter can show both.

Eq. 8.1 (SOS) passes the same check as printed: it is largest for a square plate, falls as the
object thickens (``dR/dD3 < 0`` everywhere) and as the large face becomes oblong, and needs no
correction; its thickness term is weak (0.03), so a cube still scores 0.976 against a thin square
plate's 0.997, and most of SOS's discrimination comes from the squareness term.

Inputs are dimensions in millimetres, any order; each triple is sorted into
``D1 >= D2 >= D3`` before the formula is applied, so the functions are invariant to the order of
their arguments. They broadcast over numpy arrays.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import pandas as pd

from recoglib import rng
from recoglib.dorsal.survey import load_boxes

__all__ = [
    "cip_table",
    "HAND_OPENING_MM",
    "sort_dimensions",
    "sos_activation",
    "aos_activation",
    "aos_activation_corrected",
    "cip_activations",
    "activation_spread",
    "spread_table",
    "grid_differences",
]

#: Comfortable hand opening H of eqs. 8.1-8.2, in millimetres (thesis section 8.4.3).
HAND_OPENING_MM = 150.0


def _sigmoid(x: np.ndarray) -> np.ndarray:
    """Logistic function 1 / (1 + exp(-x)), overflow-free for large |x|."""
    return 0.5 * (1.0 + np.tanh(0.5 * x))


def sort_dimensions(d1, d2=None, d3=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return box dimensions as arrays sorted so that ``D1 >= D2 >= D3`` elementwise.

    Accepts either three broadcastable arrays ``(d1, d2, d3)`` or a single array whose last axis
    has length 3. Raises ``ValueError`` for non-finite or non-positive dimensions, naming the
    offending values. Units are whatever the caller uses (millimetres for eqs. 8.1-8.2).
    """
    if d2 is None and d3 is None:
        dims = np.asarray(d1, dtype=float)
        if dims.ndim == 0 or dims.shape[-1] != 3:
            raise ValueError(f"box dimensions must be three values (D1, D2, D3), got shape {dims.shape}")
    elif d2 is None or d3 is None:
        raise ValueError("box dimensions must be given as three values (D1, D2, D3) or one (..., 3) array")
    else:
        try:
            dims = np.stack(np.broadcast_arrays(*(np.asarray(d, dtype=float) for d in (d1, d2, d3))), axis=-1)
        except ValueError as exc:
            raise ValueError(f"box dimensions do not broadcast together: {exc}") from None
    bad = ~np.isfinite(dims) | (dims <= 0)
    if bad.any():
        rows = np.atleast_2d(dims)[np.atleast_2d(bad).any(axis=-1)]
        extra = f" (and {len(rows) - 1} more triples)" if len(rows) > 1 else ""
        raise ValueError(f"box dimensions must be positive and finite, got {tuple(rows[0].tolist())}{extra}")
    dims = -np.sort(-dims, axis=-1)
    return dims[..., 0], dims[..., 1], dims[..., 2]


#: Smallest largest dimension D1 (mm) :func:`cip_activations` accepts: below it the sizes are
#: taken to be metres given where millimetres are expected.
MIN_D1_MM = 5.0


def _check_millimetres(d1, d2=None, d3=None) -> None:
    """ValueError when the largest box dimension is below :data:`MIN_D1_MM` (a size in metres?)."""
    D1, _, _ = sort_dimensions(d1, d2, d3)
    small = np.asarray(D1) < MIN_D1_MM
    if np.any(small):
        d = float(np.asarray(D1)[small].flat[0]) if np.ndim(D1) else float(D1)
        raise ValueError(
            f"box dimensions are in millimetres, but the largest is {d:g} mm (below {MIN_D1_MM:g} mm): "
            f"is it a size in metres? {d:g} m is {d * 1000:g} mm"
        )


def _check_hand(hand_opening_mm: float) -> float:
    h = float(hand_opening_mm)
    if not np.isfinite(h) or h <= 0:
        raise ValueError(f"hand opening H must be positive and finite (mm), got {hand_opening_mm!r}")
    return h


def _as_output(x: np.ndarray):
    return float(x) if np.ndim(x) == 0 else x


def sos_activation(d1, d2=None, d3=None, hand_opening_mm: float = HAND_OPENING_MM):
    """SOS response to a box, thesis eq. 8.1 (section 8.4.3), from Chinellato and del Pobil (2008).

    .. math::
        R_{SOS} = 1 - \\left(\\frac{D_1 - D_2}{D_1 + D_2}\\right)^2 - 0.03\\,\\frac{D_3}{D_1 + D_2}
                  - \\frac{0.5}{1 + e^{-0.04 (D_3 - H)}}

    ``d1, d2, d3`` are the box dimensions in millimetres, in any order (they are sorted into
    ``D1 >= D2 >= D3`` first), scalars or broadcastable arrays; alternatively one ``(..., 3)``
    array. ``hand_opening_mm`` is H (150 mm). Returns a float for scalar input, else an array.
    Raises ``ValueError`` for non-positive or non-finite dimensions.
    """
    D1, D2, D3 = sort_dimensions(d1, d2, d3)
    h = _check_hand(hand_opening_mm)
    r = 1.0 - ((D1 - D2) / (D1 + D2)) ** 2 - 0.03 * D3 / (D1 + D2) - 0.5 * _sigmoid(0.04 * (D3 - h))
    return _as_output(r)


def aos_activation(d1, d2=None, d3=None, hand_opening_mm: float = HAND_OPENING_MM):
    """AOS response to a box, thesis eq. 8.2 exactly as printed (section 8.4.3).

    .. math::
        R_{AOS} = 1 - \\frac{D_1 - D_2}{D_1 + D_2} - 0.37\\,\\frac{D_1}{D_3}
                  - \\frac{0.5}{1 + e^{-0.04 (D_1 - H)}}

    This is the reference implementation of the printed equation. As printed it is largest for a
    cube and decreases with elongation, contrary to the AOS selectivity the chapter describes;
    see the module docstring and :func:`aos_activation_corrected`. Arguments as in
    :func:`sos_activation` (millimetres, any order, sorted descending first).
    """
    D1, D2, D3 = sort_dimensions(d1, d2, d3)
    h = _check_hand(hand_opening_mm)
    r = 1.0 - (D1 - D2) / (D1 + D2) - 0.37 * D1 / D3 - 0.5 * _sigmoid(0.04 * (D1 - h))
    return _as_output(r)


def aos_activation_corrected(d1, d2=None, d3=None, hand_opening_mm: float = HAND_OPENING_MM):
    """AOS response with the dimension indices of thesis eq. 8.2 permuted (D1->D2, D2->D3, D3->D1).

    .. math::
        R_{AOS}^{corr} = 1 - \\frac{D_2 - D_3}{D_2 + D_3} - 0.37\\,\\frac{D_2}{D_1}
                         - \\frac{0.5}{1 + e^{-0.04 (D_2 - H)}}

    The constants are those of eq. 8.2 (section 8.4.3). The response is largest for a long bar
    with a square cross-section narrower than the hand, and is bounded in (-0.87, 1], like eq. 8.1.
    The module docstring gives the evidence for this change and what remains uncertain. This is
    the form later chapters use. Arguments as in :func:`sos_activation`.
    """
    D1, D2, D3 = sort_dimensions(d1, d2, d3)
    h = _check_hand(hand_opening_mm)
    r = 1.0 - (D2 - D3) / (D2 + D3) - 0.37 * D2 / D1 - 0.5 * _sigmoid(0.04 * (D2 - h))
    return _as_output(r)


def cip_activations(
    d1,
    d2=None,
    d3=None,
    aos: Literal["corrected", "printed"] = "corrected",
    hand_opening_mm: float = HAND_OPENING_MM,
):
    """Return ``(R_SOS, R_AOS)`` for box dimensions in millimetres (thesis eqs. 8.1-8.2).

    ``aos="corrected"`` (default, the form later chapters use) or ``aos="printed"`` picks the AOS
    transfer function; see the module docstring for why. Unit check: a box whose largest
    dimension is below :data:`MIN_D1_MM` (5 mm) is refused with a ValueError, since that is almost
    always a size in metres (a 0.21 m book passed as ``0.21``); the activations of such input
    would look plausible and be wrong.
    """
    _check_millimetres(d1, d2, d3)
    if aos == "corrected":
        aos_fn = aos_activation_corrected
    elif aos == "printed":
        aos_fn = aos_activation
    else:
        raise ValueError(f"aos must be 'corrected' or 'printed', got {aos!r}")
    return (
        sos_activation(d1, d2, d3, hand_opening_mm=hand_opening_mm),
        aos_fn(d1, d2, d3, hand_opening_mm=hand_opening_mm),
    )


def activation_spread(
    dims_mm,
    rel_sigma,
    n: int = 2000,
    seed=0,
    aos: Literal["corrected", "printed"] = "corrected",
    hand_opening_mm: float = HAND_OPENING_MM,
):
    """Monte Carlo spread of (R_SOS, R_AOS) under relative errors in the measured dimensions.

    Each of ``n`` seeded draws multiplies the true dimensions ``dims_mm`` (three values, any
    order) by ``1 + rel_sigma * N(0, 1)``, independently per dimension (``rel_sigma`` a scalar or
    three values, matched to ``dims_mm`` sorted descending, e.g. the per-dimension spread of the
    stereo errors), re-sorts each draw and evaluates eqs. 8.1-8.2. Draws with a non-positive
    dimension are rejected (an error), so keep ``rel_sigma`` well below 1. Returns two (n,) arrays.
    """
    D = -np.sort(-np.asarray(dims_mm, dtype=float))
    sort_dimensions(D)  # validates
    sig = np.broadcast_to(np.asarray(rel_sigma, dtype=float), (3,))
    if not np.all(np.isfinite(sig)) or np.any(sig < 0) or np.any(sig >= 0.3):
        raise ValueError(f"rel_sigma must be in [0, 0.3), got {np.asarray(rel_sigma).tolist()}")
    if int(n) <= 0:
        raise ValueError(f"n must be positive, got {n}")

    draws = D * (1.0 + sig * rng(seed).standard_normal((int(n), 3)))
    return cip_activations(draws, aos=aos, hand_opening_mm=hand_opening_mm)


def spread_table(
    named_dims, rel_sigma, n: int = 400, seed: int = 0, aos: Literal["corrected", "printed"] = "corrected"
) -> pd.DataFrame:
    """Noise-free and Monte Carlo activations of several boxes in the SOS/AOS plane (thesis Fig. 8.6).

    ``named_dims`` maps a name to three dimensions (mm); box ``i`` (in that order) is drawn with
    :func:`activation_spread` and seed ``seed + i``. One row per box: ``SOS``, ``AOS`` (noise
    free), ``SOS mean``, ``AOS mean``, ``SOS std``, ``AOS std`` of the draws, and ``nearest``,
    ``distance`` -- the other box closest to it in the plane (noise free) and how far it is.
    """
    names = list(named_dims)
    if len(names) < 2:
        raise ValueError(f"need at least two boxes, got {len(names)}")
    rows = []
    for i, name in enumerate(names):
        s0, a0 = cip_activations(named_dims[name], aos=aos)
        s, a = activation_spread(named_dims[name], rel_sigma, n=n, seed=seed + i, aos=aos)
        rows.append(
            {
                "SOS": float(s0),
                "AOS": float(a0),
                "SOS mean": float(np.mean(s)),
                "AOS mean": float(np.mean(a)),
                "SOS std": float(np.std(s)),
                "AOS std": float(np.std(a)),
            }
        )
    out = pd.DataFrame(rows, index=pd.Index(names, name="box"))
    xy = out[["SOS", "AOS"]].to_numpy()
    d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    np.fill_diagonal(d, np.inf)
    out["nearest"] = [names[j] for j in d.argmin(axis=1)]
    out["distance"] = d.min(axis=1)
    return out


def cip_table(boxes=None) -> pd.DataFrame:
    """Each catalogue box: ``box``, ``kind``, true ``D1``-``D3`` (mm), ``SOS``, ``AOS`` (corrected), ``AOS_printed``."""
    rows = []
    for b in boxes if boxes is not None else load_boxes():
        sos, aos = cip_activations(b.dims_mm)
        d1, d2, d3 = (float(v) for v in b.dims_mm)
        rows.append(
            {
                "box": b.name,
                "kind": b.kind,
                "D1": d1,
                "D2": d2,
                "D3": d3,
                "SOS": float(sos),
                "AOS": float(aos),
                "AOS_printed": float(aos_activation(b.dims_mm)),
            }
        )
    return pd.DataFrame(rows)


def grid_differences(response, d_mm, axis: int) -> np.ndarray:
    """Finite differences of ``response(D1, D2, D3)`` along one dimension over a grid of ordered boxes.

    The grid is every triple of the values ``d_mm`` (mm, increasing); a triple counts only when
    it is ordered, :math:`D_1 \\ge D_2 \\ge D_3`, and so is its neighbour one step further along
    ``axis`` (0: :math:`D_1`, 1: :math:`D_2`, 2: :math:`D_3`). Returns the 1-D array of
    :math:`R(\\ldots, D_k^{(j+1)}, \\ldots) - R(\\ldots, D_k^{(j)}, \\ldots)` over those pairs: all
    negative along :math:`D_3` for a response that rises as a box gets thinner, all positive along
    :math:`D_1` for one that rises as it gets longer (chapter 3's check of eqs. 8.1-8.2).
    """
    d = np.asarray(d_mm, dtype=float)
    if d.ndim != 1 or d.size < 2 or not np.all(np.diff(d) > 0):
        raise ValueError(f"d_mm must be at least two increasing values in mm, got {d_mm!r}")
    if axis not in (0, 1, 2):
        raise ValueError(f"axis must be 0, 1 or 2 (D1, D2, D3), got {axis!r}")
    D1, D2, D3 = np.meshgrid(d, d, d, indexing="ij")
    ordered = (D1 >= D2) & (D2 >= D3)
    diff = np.diff(np.where(ordered, response(D1, D2, D3), np.nan), axis=axis)
    return diff[np.isfinite(diff)]
