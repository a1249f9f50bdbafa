"""recoglib: robot object perception rebuilt in simulation.

The package behind the book. One module per idea; the names follow the source papers:

- :mod:`recoglib.sim` -- the simulated rig (PA10-7C arm, wrist force-torque sensor, BarrettHand,
  eye-in-hand stereo camera, table and object factory), chapter 1.
- :mod:`recoglib.v4` -- ventral area V4: silhouette, chain code, curvedness index and the
  shape classifier of thesis section 8.4.2 (chapter 2).
- :mod:`recoglib.dorsal` -- dorsal stream: box dimensions from stereo and the CIP SOS/AOS
  activations of thesis eqs. 8.1-8.2 (chapter 3).
- :mod:`recoglib.tabletop` -- the table-top 3D pipeline (region of interest, voxel grid, RANSAC
  table plane, polygonal prism, Euclidean clustering) shared by the 3D chapters.
- :mod:`recoglib.memory` -- an embedded SQLite store of labelled arrays: the memory of what the
  robot was taught and of the objects it met.
- :mod:`recoglib.weight` -- weight from grasping: wrist-sensor noise, force trace, the weighing
  procedure with retries (chapter 4).
- :mod:`recoglib.loc` -- recognition of individual objects in LOC: eq. 8.5 and the classifiers
  of Tables 8.2-8.3, incremental learning, recall (chapter 5).
- :mod:`recoglib.openended` -- open-ended category learning with spin images and a simulated
  teacher (Kasaei et al. 2015), chapters 6 and 7.
- :mod:`recoglib.cues` -- 2D-3D cue integration for categorisation (Madry et al. 2012), chapter 8.
- :mod:`recoglib.tasknet` -- task-constrained grasping with a Bayesian network (Madry et al.
  2012), chapter 9.
- :mod:`recoglib.capstone` -- the whole robot on one request ("bring me something to pour
  with"): every chapter's part in one loop over seeded scenes, chapter 10.
- :mod:`recoglib.paper` -- the source papers' result tables, read from ``data/paper_tables``.

Shared parts every chapter uses:

- :mod:`recoglib.views` -- ``Viewpoint`` and ``ViewSource``: rendered views of any object,
  cached on disk by content;
- :mod:`recoglib.catalogue` -- the one TOML catalogue format and its loader;
- :mod:`recoglib.evaluation` -- the reject label ``UNKNOWN`` and score/summary tables;
- :mod:`recoglib.failures` -- the failure convention (reason codes, ``Failure``,
  ``MeasurementError``; wrong input is a ``ValueError``);
- :mod:`recoglib.geometry` -- transforms, pose checks, rotations, quaternions;
- :mod:`recoglib.validation` -- input checks with clear messages;
- :mod:`recoglib.results` -- ``run_parallel`` (joblib, Dask-ready), stored results for
  ``make reproduce`` and the stored-vs-live check;
- :mod:`recoglib.plotting` -- the shared figure style, grouped bars, image grids;
- :mod:`recoglib.plotting3d` -- interactive 3D point-cloud figures (plotly) for the book and JupyterLab;
- :mod:`recoglib.widgets` -- live explorers: a figure redrawn as the reader moves a slider;
- :mod:`recoglib.progress` -- progress bars for long loops, silent under test;
- :mod:`recoglib.paths` -- data and cache folders;
- :mod:`recoglib.cache` -- cache entries written atomically with digests, damaged ones rebuilt.
"""

from __future__ import annotations

import os

import numpy as np

# Open3D, imported by the 3D modules, turns its web visualiser on and prints a banner when it
# finds a Jupyter kernel; recoglib never uses that visualiser (its 3D figures are plotly), so
# the banner would only clutter every notebook that touches a point cloud.
os.environ.setdefault("OPEN3D_DISABLE_WEB_VISUALIZER", "true")

__version__ = "0.1.0"

__all__ = ["__version__", "rng"]


def rng(seed: int | np.random.SeedSequence | None = 0) -> np.random.Generator:
    """Return a numpy ``Generator`` for ``seed``; the one way the project makes randomness.

    Every stochastic function in recoglib takes a ``seed`` (an int, a ``SeedSequence`` or an
    existing ``Generator``) and calls this, so that the same call gives the same numbers.

    >>> float(rng(3).random()) == float(rng(3).random())
    True
    """
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None:
        raise ValueError("seed must be given (an int or a SeedSequence): recoglib runs are reproducible")
    if isinstance(seed, (bool, float)) or (not isinstance(seed, (int, np.integer, np.random.SeedSequence))):
        raise ValueError(f"seed must be an int, a numpy SeedSequence or Generator, got {seed!r}")
    if isinstance(seed, (int, np.integer)) and seed < 0:
        raise ValueError(f"seed must be non-negative, got {seed}")
    return np.random.default_rng(seed)
