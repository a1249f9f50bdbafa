"""Input checks shared by the whole package: one home for "is this argument what it should be".

Each function returns the value in its canonical form (a ``float``, an ``int``, a float64 array)
or raises ``ValueError`` at once with a message that names the argument, says what it must be
and shows what it got, printing plain numbers (``0.5``, not ``np.float64(0.5)``). This is the
"wrong input" half of the failure convention (:mod:`recoglib.failures`).

>>> positive("radius", 0.02)
0.02
>>> positive("radius", np.float64(-1.0))
Traceback (most recent call last):
...
ValueError: radius must be positive, got -1.0
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = [
    "ArgumentTypeError",
    "CLOUD_MAX_EXTENT",
    "plain",
    "described",
    "number",
    "real",
    "count",
    "label",
    "as_cloud",
    "positive",
    "non_negative",
    "in_range",
    "fraction",
    "integer",
    "as_vector",
    "as_point",
    "finite_array",
    "choice",
]


class ArgumentTypeError(TypeError, ValueError):
    """An argument of the wrong type (a string for a length, a float for a count).

    Both a ``TypeError`` (what Python raises for a wrong type) and a ``ValueError`` (what the
    package's failure convention promises for wrong input), so either ``except`` catches it."""


CLOUD_MAX_EXTENT = 5.0
"""Largest extent (m, the diagonal of the bounding box) a point cloud of the table-top world may
have: the rig's table, the objects on it and the camera fit well within it. A cloud larger than
this is taken to be in millimetres (a 10 cm object is 100 units across)."""

_UNIT_WORDS = {"m": "metres", "rad": "radians", "deg": "degrees", "kg": "kilograms", "s": "seconds"}


def _unit_phrase(unit: str) -> str:
    """`` in metres`` for ``"m"``, `` in kg/m^3`` for another unit, nothing for none."""
    if not unit:
        return ""
    return f" in {_UNIT_WORDS.get(unit, unit)}"


def described(value: Any) -> str:
    """``value`` for an error message with its type: ``'a' (str)``, ``nan (float)``, ``array of shape (2, 3)``."""
    if isinstance(value, np.ndarray):
        return f"an array of shape {value.shape} and dtype {value.dtype}"
    text = repr(plain(value))
    if len(text) > 80:
        text = text[:77] + "..."
    return f"{text} ({type(value).__name__})"


def plain(value: Any) -> Any:
    """``value`` for an error message: numpy scalars become Python numbers, arrays nested lists.

    >>> plain(np.float64(0.25)), plain(np.array([1.0, 2.0]))
    (0.25, [1.0, 2.0])
    """
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, tuple):
        return tuple(plain(v) for v in value)
    if isinstance(value, list):
        return [plain(v) for v in value]
    return value


def _is_real(value: Any) -> bool:
    """Whether ``value`` is a real number (Python or numpy int or float; not a bool, not complex)."""
    return not isinstance(value, (bool, np.bool_)) and isinstance(value, (int, float, np.integer, np.floating))


def number(name: str, value: Any) -> float:
    """``value`` as a finite float; booleans, strings and NaN/inf are refused.

    A value of another type raises :class:`ArgumentTypeError` (a ``TypeError`` and a ``ValueError``).
    """
    if not _is_real(value):
        raise ArgumentTypeError(f"{name} must be a number, got {described(value)}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v}")
    return v


def real(
    name: str,
    value: Any,
    *,
    unit: str = "",
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
) -> float:
    """``value`` as a finite float of ``unit``, within ``[low, high]`` (``(low, high]`` with ``low_open``).

    The one check for a real scalar argument: a wrong type raises :class:`ArgumentTypeError`,
    NaN, infinity or a value out of range a ``ValueError``; each message names the argument, the
    unit and the range (``yaw must be a real number in radians, got 'a' (str)``).

    >>> real("lift", 0.1, unit="m", low=0.02, high=0.3)
    0.1
    >>> real("mass", 1000.0, unit="kg", low=0.0, high=20.0, low_open=True)
    Traceback (most recent call last):
    ...
    ValueError: mass must lie in (0, 20] kg, got 1000.0 kg
    """
    u = _unit_phrase(unit)
    if not _is_real(value):
        raise ArgumentTypeError(f"{name} must be a real number{u}, got {described(value)}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be a finite number{u}, got {v}")
    lo, hi = (None if b is None else f"{float(b):g}" for b in (low, high))
    below = low is not None and (v <= low if low_open else v < low)
    above = high is not None and v > high
    if below or above:
        sym = f" {unit}" if unit else ""
        if high is None:
            bound = f"greater than {lo}" if low_open else f"at least {lo}"
            raise ValueError(f"{name} must be {bound}{sym}, got {v}{sym}")
        if low is None:
            raise ValueError(f"{name} must be at most {hi}{sym}, got {v}{sym}")
        left = "(" if low_open else "["
        raise ValueError(f"{name} must lie in {left}{lo}, {hi}]{sym}, got {v}{sym}")
    return v


def count(name: str, value: Any, *, minimum: int = 0, maximum: int | None = None, what: str = "") -> int:
    """``value`` as an int in ``[minimum, maximum]``: a number of things (``what``: of what).

    Python and numpy integers are accepted, booleans, floats and strings refused
    (:class:`ArgumentTypeError`); ``maximum`` bounds what a caller may allocate or loop over.

    >>> count("plane_iterations", 200, minimum=1, maximum=100_000)
    200
    """
    of = f" (a number of {what})" if what else ""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ArgumentTypeError(f"{name} must be an integer{of}, got {described(value)}")
    v = int(value)
    if v < minimum or (maximum is not None and v > maximum):
        if maximum is None:
            raise ValueError(f"{name} must be at least {minimum}{of}, got {v}")
        raise ValueError(f"{name} must lie in [{minimum}, {maximum}]{of}, got {v}")
    return v


def label(name: str, value: Any) -> str:
    """``value`` as a non-empty string without surrounding blanks counting (a category or object label).

    >>> label("label", "mug")
    'mug'
    """
    if not isinstance(value, str):
        raise ArgumentTypeError(f"{name} must be a non-empty string, got {described(value)}")
    if not value.strip():
        raise ValueError(f"{name} must be a non-empty string, got {value!r}")
    return value


def as_cloud(
    value: Any, name: str = "cloud", *, min_points: int = 1, max_extent: float = CLOUD_MAX_EXTENT
) -> np.ndarray:
    """``value`` as a finite float64 (N, 3) point cloud in metres, N >= ``min_points``.

    Refuses other shapes and dtypes (strings, objects), NaN or infinite coordinates and a cloud
    whose bounding box is more than ``max_extent`` m across (a cloud in millimetres, see
    :data:`CLOUD_MAX_EXTENT`), each with a ``ValueError`` naming ``name``.
    """
    arr = np.asarray(value)
    if arr.dtype.kind not in "biuf" or arr.dtype.kind == "b":
        raise ArgumentTypeError(f"{name} must be an N x 3 array of points (m), got {described(value)}")
    arr = arr.astype(np.float64, copy=False)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must be an N x 3 array of points (m), got shape {arr.shape}")
    if len(arr) == 0:
        raise ValueError(f"{name} is empty (0 points)")
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        raise ValueError(f"{name} has {int(bad.sum())} points with NaN or infinite coordinates")
    if len(arr) < min_points:
        raise ValueError(f"{name} has {len(arr)} points; at least {min_points} are needed")
    extent = float(np.linalg.norm(arr.max(axis=0) - arr.min(axis=0)))
    if extent > max_extent:
        raise ValueError(
            f"{name} is {extent:.4g} m across, more than the {plain(max_extent)} m of the table-top world: "
            "points are in metres (divide a cloud in millimetres by 1000)"
        )
    return arr


def positive(name: str, value: Any) -> float:
    """``value`` as a finite float > 0."""
    v = number(name, value)
    if v <= 0:
        raise ValueError(f"{name} must be positive, got {v}")
    return v


def non_negative(name: str, value: Any) -> float:
    """``value`` as a finite float >= 0."""
    v = number(name, value)
    if v < 0:
        raise ValueError(f"{name} must be non-negative, got {v}")
    return v


def in_range(name: str, value: Any, low: float, high: float, *, unit: str = "") -> float:
    """``value`` as a finite float in the closed interval ``[low, high]``; ``unit`` goes into the message."""
    v = number(name, value)
    if not (low <= v <= high):
        u = f" {unit}" if unit else ""
        raise ValueError(f"{name} must lie in [{plain(low)}, {plain(high)}]{u}, got {v}{u}")
    return v


def fraction(name: str, value: Any, upper: float = 1.0) -> float:
    """``value`` as a float in ``(0, upper]`` (a share of something)."""
    v = number(name, value)
    if not (0.0 < v <= upper):
        raise ValueError(f"{name} must lie in (0, {plain(upper)}], got {v}")
    return v


def integer(name: str, value: Any, minimum: int | None = None) -> int:
    """``value`` as an int (numpy integers accepted, booleans and floats refused), at least ``minimum``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ArgumentTypeError(f"{name} must be an integer, got {described(value)}")
    v = int(value)
    if minimum is not None and v < minimum:
        raise ValueError(f"{name} must be at least {minimum}, got {v}")
    return v


def as_vector(value: Any, size: int, name: str) -> np.ndarray:
    """``value`` as a finite float64 vector of length ``size``, or a ValueError naming it."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {size} finite numbers, got {plain(value)!r}") from None
    if arr.shape != (size,):
        raise ValueError(f"{name} must be {size} finite numbers, got shape {arr.shape}: {plain(value)!r}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be {size} finite numbers, got {tuple(arr.tolist())}")
    return arr


def finite_array(name: str, value: Any, ndim: int) -> np.ndarray:
    """``value`` as a float64 array of ``ndim`` dimensions of finite numbers, or a ValueError
    naming the argument ``name``."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be finite real numbers, got {plain(value)!r}") from None
    if arr.ndim != ndim:
        raise ValueError(f"{name} must be an array of {ndim} dimension(s), got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite numbers (no NaN or infinity)")
    return arr


def as_point(value: Any, name: str = "point") -> np.ndarray:
    """``value`` as a world point: 3 finite numbers (x, y, z in metres)."""
    try:
        return as_vector(value, 3, name)
    except ValueError:
        raise ValueError(f"{name} must be 3 finite numbers (x, y, z in m), got {plain(value)!r}") from None


def choice(name: str, value: Any, options: Sequence[Any]) -> Any:
    """``value`` if it is one of ``options``, else a ValueError listing them."""
    if value not in options:
        raise ValueError(f"{name} must be one of {list(options)}, got {plain(value)!r}")
    return value
