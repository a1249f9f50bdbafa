"""The stored LOC sample set: its name, size, the live-checked subset and its loader.

``python -m recoglib.loc.reproduce`` (:mod:`recoglib.loc.reproduce`) writes the set; the chapter
reads it with :func:`load_samples` and re-simulates :data:`LIVE_SUBSET` live. Kept apart from the
reproduce module so that importing the package does not import the script that ``python -m``
runs.
"""

from __future__ import annotations

import pandas as pd

from recoglib.results import load_manifest, load_results

__all__ = [
    "LIVE_SUBSET",
    "LOC_SAMPLES_RESULTS",
    "SAMPLES_PER_OBJECT",
    "load_samples",
    "load_samples_manifest",
]

SAMPLES_PER_OBJECT = 40
"""Samples per object in the stored set (360 in all). Sample ``k``'s seed depends on ``k`` and the
object alone, so a larger set keeps the rows of a smaller one unchanged."""

LIVE_SUBSET = {"first": 0, "per_object": 1}
"""The subset the chapter recomputes live: sample 0 of every object (the arguments of
:func:`recoglib.loc.samples.collect_samples`)."""

LOC_SAMPLES_RESULTS = "loc_samples"
"""Name of the stored table under ``data/results``."""


def load_samples() -> pd.DataFrame:
    """The stored sample set (:func:`recoglib.results.load_results`; it says how to make it if missing)."""
    return load_results(LOC_SAMPLES_RESULTS)


def load_samples_manifest() -> dict:
    """The stored set's manifest: parameters, seeds, versions, elapsed seconds, rows reused and simulated."""
    return load_manifest(LOC_SAMPLES_RESULTS)
