"""LOC samples: D1-D3 from stereo, SOS and AOS from them, W from a grasp-lift (thesis section 8.5.3).

The protocol (:class:`SampleProtocol`). Sample ``k`` of an object places it on the table at
:data:`recoglib.weight.experiments.PLACE_XY`, turned by a yaw drawn uniformly in [0, 90) deg from
the seed ``base_seed + 1000 * number + k``; the arm starts at canonical viewpoint ``k mod 7`` of
:data:`~recoglib.weight.experiments.CANONICAL_VIEWPOINTS` (seven azimuths over 90 deg at 40 deg
elevation, then steeper views) and, when a view is refused (unreachable, or the box cannot be
measured in it), takes the next one, as the robot would; the box is measured by stereo
(:func:`recoglib.dorsal.measure_box_stereo`), grasped with the approach planned from that
measurement and weighed with the Robotiq FT 300 noise on
(:func:`recoglib.weight.experiments.weigh_trial`). The sample's features are the measured
``D1 >= D2 >= D3`` (mm), ``SOS`` and ``AOS`` from them (eqs. 8.1-8.2, the corrected eq. 8.2 by
default; ``AOS_printed`` holds the printed one) and ``W``, the weight read (kg). A sample whose
object could not be measured or weighed at all is kept with its failure code and no features.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd

import recoglib
from recoglib.dorsal import cip_activations
from recoglib.loc.objects import LocObject
from recoglib.results import run_parallel
from recoglib.weight.experiments import Trial, weigh_trial
from recoglib.weight.noise import ROBOTIQ_FT300, FTNoiseSpec

__all__ = [
    "FEATURES",
    "FEATURE_SETS",
    "SampleProtocol",
    "collect_samples",
    "sample_jobs",
    "sample_record",
    "sample_trial",
    "take_samples",
    "with_camera_error",
]

FEATURES = ("D1", "D2", "D3", "SOS", "AOS", "W")
"""The six features of an object sample (colour left out, as in the thesis)."""

FEATURE_SETS = {
    "SOS, AOS": ("SOS", "AOS"),
    "D1, D2, D3": ("D1", "D2", "D3"),
    "SOS, AOS, D1": ("SOS", "AOS", "D1"),
    "SOS, AOS, W": ("SOS", "AOS", "W"),
    "SOS, AOS, D1, D2, D3, W": ("SOS", "AOS", "D1", "D2", "D3", "W"),
}
"""The five feature sets of thesis Tables 8.2 and 8.3, by the tables' row names."""


@dataclasses.dataclass(frozen=True)
class SampleProtocol:
    """How LOC samples are taken (module docstring).

    Fields
    ------
    base_seed : seeds of the samples are ``base_seed + 1000 * number + k``.
    yaw_range_deg : range of the object's turn on the table (deg).
    noise : the wrist sensor's noise.
    aos : ``"corrected"`` (default) or ``"printed"`` eq. 8.2 for the ``AOS`` feature.
    """

    base_seed: int = 0
    yaw_range_deg: tuple[float, float] = (0.0, 90.0)
    noise: FTNoiseSpec = ROBOTIQ_FT300
    aos: str = "corrected"

    def __post_init__(self):
        if self.aos not in ("corrected", "printed"):
            raise ValueError(f"aos must be 'corrected' or 'printed', got {self.aos!r}")
        lo, hi = (float(v) for v in self.yaw_range_deg)
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise ValueError(f"yaw_range_deg must be (low, high) with low < high, got {self.yaw_range_deg!r}")


def sample_trial(obj: LocObject, k: int, protocol: SampleProtocol = SampleProtocol()) -> Trial:
    """The grasp-lift trial behind sample ``k`` of ``obj``."""
    if int(k) < 0:
        raise ValueError(f"sample index must be >= 0, got {k}")
    seed = int(protocol.base_seed) + 1000 * obj.number + int(k)
    yaw = float(recoglib.rng(seed).uniform(*protocol.yaw_range_deg))
    return Trial(
        obj.spec,
        yaw_deg=round(yaw, 3),
        seed=seed,
        noise=protocol.noise,
        first_view=int(k) % 7,
    )


def sample_record(obj: LocObject, k: int, protocol: SampleProtocol = SampleProtocol()) -> dict:
    """One sample's row: object label, sample index, features (NaN if not taken) and the trial's record."""
    rec = weigh_trial(sample_trial(obj, k, protocol))
    row = {
        "object": obj.label,
        "number": obj.number,
        "sample": int(k),
        "yaw_deg": rec["yaw_deg"],
        "seed": rec["seed"],
        "code": rec["code"],
        "attempts": rec["attempts"],
        "refused_views": rec["refused_views"],
        "true_mass": rec["true_mass"],
    }
    dims = [rec[f"D{i}"] for i in (1, 2, 3)]
    if rec["mass"] is None or any(d is None for d in dims):
        row.update({f: np.nan for f in FEATURES})
        row["AOS_printed"] = np.nan
        return row
    sos, aos = cip_activations(*dims, aos=protocol.aos)
    _, aos_printed = cip_activations(*dims, aos="printed")
    row.update(
        {
            "D1": dims[0],
            "D2": dims[1],
            "D3": dims[2],
            "SOS": float(sos),
            "AOS": float(aos),
            "W": float(rec["mass"]),
            "AOS_printed": float(aos_printed),
        }
    )
    return row


def sample_jobs(objects, per_object: int, first: int = 0) -> list[tuple[LocObject, int]]:
    """The ``(object, k)`` pairs of samples ``first`` to ``first + per_object - 1`` of every object."""
    objects = list(objects)
    if not objects or not all(isinstance(o, LocObject) for o in objects):
        raise ValueError("objects must be a non-empty sequence of LocObject")
    if int(per_object) < 1:
        raise ValueError(f"per_object must be at least 1, got {per_object}")
    if int(first) < 0:
        raise ValueError(f"first must be >= 0, got {first}")
    return [(o, k) for o in objects for k in range(int(first), int(first) + int(per_object))]


def take_samples(jobs, protocol: SampleProtocol = SampleProtocol(), n_jobs: int = 1) -> pd.DataFrame:
    """One row per ``(object, k)`` of ``jobs`` (:func:`sample_record`, cached trials), through
    :func:`recoglib.results.run_parallel`; an empty ``jobs`` gives an empty table."""
    jobs = list(jobs)
    rows = run_parallel(_sample_job, [(o, k, protocol) for o, k in jobs], n_jobs=n_jobs, desc="samples")
    return pd.DataFrame(rows)


def collect_samples(
    objects,
    per_object: int,
    protocol: SampleProtocol = SampleProtocol(),
    first: int = 0,
    n_jobs: int = 1,
) -> pd.DataFrame:
    """Samples ``first`` to ``first + per_object - 1`` of every object, one row each (cached trials)."""
    return take_samples(sample_jobs(objects, per_object, first), protocol, n_jobs=n_jobs)


def _sample_job(args) -> dict:
    obj, k, protocol = args
    return sample_record(obj, k, protocol)


def with_camera_error(
    samples: pd.DataFrame,
    rel_sigma: float,
    scale_sigma: float = 0.0,
    seed: int = 0,
    aos: str = "corrected",
) -> pd.DataFrame:
    """The samples as a less precise stereo head would have measured them.

    Each sample's ``D1, D2, D3`` are multiplied by ``1 + scale_sigma * N(0, 1)`` (one draw per
    sample, shared by its three dimensions: a range error of the stereo head scales the whole
    box) and by ``1 + rel_sigma * N(0, 1)`` (one draw per dimension: corner-localisation error),
    seeded; then re-sorted, and ``SOS``, ``AOS`` and ``AOS_printed`` recomputed from them; ``W`` is
    left as weighed. Both sigmas 0 return a copy. See the LOC chapter for why.
    """
    for name, v in (("rel_sigma", rel_sigma), ("scale_sigma", scale_sigma)):
        if not (np.isfinite(v) and 0 <= v < 0.3):
            raise ValueError(f"{name} must be in [0, 0.3), got {float(v)}")
    missing = [c for c in ("D1", "D2", "D3") if c not in samples.columns]
    if missing:
        raise ValueError(f"samples lack the columns {missing}")
    out = samples.copy()
    dims = out[["D1", "D2", "D3"]].to_numpy(float)
    g = recoglib.rng(seed)
    common, own = g.standard_normal((len(dims), 1)), g.standard_normal(dims.shape)
    dims = dims * (1.0 + scale_sigma * common) * (1.0 + rel_sigma * own)
    dims = -np.sort(-dims, axis=1)
    ok = np.all(np.isfinite(dims), axis=1)
    out.loc[:, ["D1", "D2", "D3"]] = dims
    for col, form in (("AOS", aos), ("AOS_printed", "printed")):
        sos, a = cip_activations(dims[ok], aos=form)
        out.loc[ok, col] = a
    out.loc[ok, "SOS"] = sos
    return out
