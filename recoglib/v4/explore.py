"""Exploratory movements: look again from another viewpoint when V4 cannot decide (thesis section 8.5.2).

When no class reaches the 70 % confidence of thesis section 8.5.2, the thesis asks for "an
exploratory movement" that gives the robot images from a different viewpoint, without saying
which. Here the sequence is fixed and stated (:class:`ExplorationPolicy`):

* every move brings the camera elevation ``elevation_step_deg`` (20 deg) closer to the training
  elevation ``target_elevation_deg`` (40 deg) -- the kind of view the classifier was trained on,
  akin to the "canonical" views people prefer when they explore objects -- and
* it swings the azimuth around the object alternately to one side and the other of the
  starting azimuth, by growing multiples of ``azimuth_step_deg`` (+20, -20, +40, -40 deg ...);
* at most ``max_moves`` (3) moves are made; an object still unclassified then stays so.

Elevation matters most: a cylinder seen from the side (its outline a rectangle) or from above
(a circle) looks the same from every azimuth, and only a change of elevation shows its
elliptical rim. The azimuth swing helps boxes seen face-on and moves off a viewpoint that the
arm could not reach. A view that fails -- unreachable pose, object cut by the image border,
contour too small -- counts as unclassified and the next move is tried.

:func:`explore_viewpoints` runs the loop with any ``observe(viewpoint)`` function (the simulated rig in the
chapter, synthetic images in the tests) and any fitted classifier of curvedness indices.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from recoglib.failures import Failure, MeasurementError
from recoglib.v4.chain_code import REJECT_LABEL
from recoglib.v4.curvedness import curvedness_index
from recoglib.v4.segmentation import segment
from recoglib.views import Viewpoint

__all__ = [
    "Viewpoint",
    "Observation",
    "ExplorationPolicy",
    "ExplorationStep",
    "ExplorationResult",
    "explore_viewpoints",
]


@dataclass(frozen=True)
class Observation:
    """An image taken from a viewpoint, and how it was taken (``"arm"`` or ``"free camera"``)."""

    rgb: np.ndarray
    source: str = "arm"


@dataclass(frozen=True)
class ExplorationPolicy:
    """The stated sequence of exploratory moves (see the module docstring)."""

    target_elevation_deg: float = 40.0
    elevation_step_deg: float = 20.0
    azimuth_step_deg: float = 20.0
    max_moves: int = 3

    def __post_init__(self):
        if not (0.0 <= self.target_elevation_deg <= 90.0):
            raise ValueError(f"target_elevation_deg must lie in [0, 90], got {self.target_elevation_deg}")
        if not self.elevation_step_deg >= 0 or not self.azimuth_step_deg >= 0:
            raise ValueError(
                "elevation_step_deg and azimuth_step_deg must be non-negative, got "
                f"{self.elevation_step_deg}, {self.azimuth_step_deg}"
            )
        if self.elevation_step_deg == 0 and self.azimuth_step_deg == 0:
            raise ValueError("a policy whose moves change neither elevation nor azimuth never sees anything new")
        if int(self.max_moves) != self.max_moves or self.max_moves < 0:
            raise ValueError(f"max_moves must be a non-negative integer, got {self.max_moves}")

    def viewpoints(self, start: Viewpoint) -> list[Viewpoint]:
        """The start and the ``max_moves`` viewpoints that follow it, in order."""
        views = [start]
        elevation = start.elevation_deg
        for k in range(1, int(self.max_moves) + 1):
            gap = self.target_elevation_deg - elevation
            elevation = elevation + float(np.clip(gap, -self.elevation_step_deg, self.elevation_step_deg))
            swing = self.azimuth_step_deg * ((k + 1) // 2) * (1 if k % 2 else -1)
            views.append(Viewpoint(start.azimuth_deg + swing, elevation))
        return views


@dataclass(frozen=True)
class ExplorationStep:
    """One look: where from, what V4 answered, and why a view failed if it did (``failure``: a
    :class:`~recoglib.failures.Failure`, e.g. ``out_of_reach`` or ``border_contact``)."""

    viewpoint: Viewpoint
    answer: str
    proba: np.ndarray | None
    curvedness: float | None
    source: str | None
    failure: Failure | None = None

    @property
    def error(self) -> str | None:
        """``"<code>: <message>"`` of the failure, None for a view that was classified."""
        return None if self.failure is None else str(self.failure)


@dataclass(frozen=True)
class ExplorationResult:
    """All looks of one exploration; ``answer`` is the last one's."""

    steps: list[ExplorationStep] = field(default_factory=list)

    @property
    def answer(self) -> str:
        """What V4 answered at the last look."""
        return self.steps[-1].answer

    @property
    def n_moves(self) -> int:
        """Moves made after the first look."""
        return len(self.steps) - 1


def explore_viewpoints(
    observe: Callable[[Viewpoint], Observation],
    classifier,
    start: Viewpoint,
    policy: ExplorationPolicy | None = None,
    **curvedness_params,
) -> ExplorationResult:
    """Classify from ``start``; while the answer is ``"unclassified"``, move by ``policy`` and look again.

    ``observe(viewpoint)`` returns an :class:`Observation` (or raises a
    :class:`~recoglib.failures.MeasurementError`, such as :class:`~recoglib.sim.kinematics.ReachError`,
    if the viewpoint cannot be reached); such a view, and one whose silhouette is unusable
    (:class:`~recoglib.v4.segmentation.SegmentationError`), is skipped, while wrong input
    propagates. ``classifier`` is a fitted :class:`~recoglib.v4.classifier.CurvednessClassifier`
    (anything with ``predict_proba`` and ``predict`` on curvedness indices). Keyword arguments go to
    :func:`~recoglib.v4.curvedness.curvedness_index`. Stops at the first answer that is not
    ``"unclassified"`` or after ``policy.max_moves`` moves.
    """
    if not isinstance(start, Viewpoint):
        raise ValueError(f"start must be a Viewpoint, got {start!r}")
    policy = ExplorationPolicy() if policy is None else policy
    steps: list[ExplorationStep] = []
    for view in policy.viewpoints(start):
        try:
            obs = observe(view)
            sil = segment(obs.rgb)
            c = curvedness_index(sil.contour, **curvedness_params)
        except MeasurementError as err:  # unreachable pose or unusable silhouette: look elsewhere
            steps.append(ExplorationStep(view, REJECT_LABEL, None, None, None, err.failure))
            continue
        proba = np.asarray(classifier.predict_proba([c]))[0]
        answer = str(classifier.predict([c])[0])
        steps.append(ExplorationStep(view, answer, proba, float(c), obs.source))
        if answer != REJECT_LABEL:
            break
    return ExplorationResult(steps)
