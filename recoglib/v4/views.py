"""Views of the chapter's objects from the eye-in-hand camera: the protocol of thesis section 8.5.2.

**Training views.** 19 viewpoints spread over 90 deg of azimuth (-45 to +45 deg in 5 deg steps,
azimuth 0 facing the robot) at 40 deg elevation, each reached by moving the arm
(:meth:`recoglib.sim.Rig.look_at`).

**Test views: the slants of Table 8.1.** The thesis tests every object at 0, 30, 60 and 90 deg
"slant" without defining the word. Its text says that at 0 deg a cylinder's contour carries
little curvature and that at the extreme angles a cylinder's silhouette is a rectangle or a
circle; so we take the slant as the camera's elevation over the table plane, with the optical
axis through the object's centre: 0 deg is a side view (a cylinder's outline is a rectangle),
90 deg a top view (a circle). Test views are taken at azimuth :data:`TEST_AZIMUTH_DEG` (30 deg,
so that boxes show two side faces). A sphere looks the same from everywhere; like the thesis, its
row of the table has one view (slant 0).

**Distance.** The camera stands ``R / tan(11 deg)`` from the object's centre, ``R`` being half the
diagonal of the object's bounding box, clipped to 0.30-0.60 m: every object then spans about the
same share of the image (which V4 must not care about, but a pixel contour too small loses its
shape) and none is cut by the border.

**Arm or free camera.** For every view the object is placed afresh on the table and the arm put
at its rest posture, so that a view depends on nothing rendered before it. The view is first
asked of the arm;
when the arm cannot reach it (the inverse kinematics raises ``ValueError``: out of reach, or the
hand would touch the table) or settles more than 3 mm / 0.5 deg away from the requested camera
pose, the same viewpoint is rendered from a free camera
(:meth:`recoglib.sim.Rig.free_camera_capture`).
Every :class:`V4View` records which (``source``), so the chapter can say which views used it.

**Camera.** The rig's Videre-like head (640 x 480 pixels, 50 deg horizontal field of view), left
image only, with Gaussian pixel noise of 2 grey levels drawn from a seed made from the view, and
pixels where nothing is hit painted black (the thesis's black background).

**Cache.** Views come from :class:`recoglib.views.ViewSource` (the package's cached view
source, keyed by the content of what is rendered: object, scene, camera, pose and seed) under
``cache_dir("v4_views")``; a run whose views are all cached never starts the simulator.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from recoglib import views as _views
from recoglib.v4.catalogue import V4Object
from recoglib.v4.explore import Observation
from recoglib.views import Viewpoint, framing_distance

__all__ = [
    "TRAINING_AZIMUTHS_DEG",
    "TRAINING_ELEVATION_DEG",
    "TEST_SLANTS_DEG",
    "TEST_AZIMUTH_DEG",
    "OBJECT_XY",
    "PIXEL_NOISE",
    "V4View",
    "camera_distance",
    "training_viewpoints",
    "slant_viewpoints",
    "V4ViewSource",
]

#: Azimuths of the 19 training viewpoints (deg): 90 deg in 5 deg steps, centred on the robot.
TRAINING_AZIMUTHS_DEG = tuple(float(a) for a in np.linspace(-45.0, 45.0, 19))
#: Elevation of the training viewpoints (deg), "about 40 deg" in thesis section 8.5.2.
TRAINING_ELEVATION_DEG = 40.0
#: The slants of Table 8.1, read as camera elevations (deg).
TEST_SLANTS_DEG = (0.0, 30.0, 60.0, 90.0)
#: Azimuth of the test views (deg).
TEST_AZIMUTH_DEG = 30.0
#: Where every object is placed on the table (m, world frame).
OBJECT_XY = (0.62, 0.0)
#: Standard deviation of the camera's pixel noise (grey levels).
PIXEL_NOISE = 2.0
#: Largest camera pose error (m, deg) accepted from the arm; beyond it the free camera is used.
MAX_POSITION_ERROR = 0.003
MAX_ANGLE_ERROR_DEG = 0.5


@dataclass(frozen=True)
class V4View:
    """One rendered left image of an object: where from, how (``"arm"``/``"free camera"``), the image."""

    number: int
    viewpoint: Viewpoint
    distance: float
    source: str
    rgb: np.ndarray

    @property
    def observation(self) -> Observation:
        """The image as an :class:`~recoglib.v4.explore.Observation` (``rgb`` and ``source``)."""
        return Observation(self.rgb, self.source)


def camera_distance(obj: V4Object) -> float:
    """Camera distance (m) for ``obj``: ``R / tan(11 deg)`` clipped to [0.30, 0.60] (module docstring)."""
    return framing_distance(obj.spec)


def training_viewpoints() -> list[Viewpoint]:
    """The 19 training viewpoints of thesis section 8.5.2."""
    return [Viewpoint(a, TRAINING_ELEVATION_DEG) for a in TRAINING_AZIMUTHS_DEG]


def slant_viewpoints(obj: V4Object) -> list[Viewpoint]:
    """The test viewpoints of ``obj``: the four slants, or one view (slant 0) for a sphere."""
    slants = TEST_SLANTS_DEG[:1] if obj.shape_class == "sphere" else TEST_SLANTS_DEG
    return [Viewpoint(TEST_AZIMUTH_DEG, s) for s in slants]


class V4ViewSource:
    """The chapter's views of catalogue objects: :class:`recoglib.views.ViewSource` with the
    protocol of the module docstring (black background, :data:`PIXEL_NOISE`, :data:`OBJECT_XY`,
    each object turned by its ``yaw_deg``). Use as a context manager, or call :meth:`close`."""

    def __init__(self, seed: int = 0):
        self.source = _views.ViewSource(
            seed,
            pixel_noise=PIXEL_NOISE,
            background="black",
            xy=OBJECT_XY,
            cache_name="v4_views",
            max_position_error=MAX_POSITION_ERROR,
            max_angle_error_deg=MAX_ANGLE_ERROR_DEG,
        )
        self.seed = self.source.seed

    @property
    def rendered(self) -> int:
        """Views rendered (not found in the cache) so far."""
        return self.source.rendered

    @property
    def from_cache(self) -> int:
        """Views read from the cache so far."""
        return self.source.from_cache

    @property
    def rig(self):
        """The wrapped source's rig, started on first use."""
        return self.source.rig

    def close(self) -> None:
        """Close the wrapped source (and its rig, if one was started)."""
        self.source.close()

    def __enter__(self) -> V4ViewSource:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def target(self, obj: V4Object) -> np.ndarray:
        """The point the camera looks at: the centre of the object's bounding box as it stands."""
        return self.source.target(obj.spec)

    def view(self, obj: V4Object, vp: Viewpoint) -> V4View:
        """The left image of ``obj`` from ``vp``: from the cache, or rendered (arm first, else free camera)."""
        v = self.source.view(obj.spec, vp, yaw_deg=obj.yaw_deg)
        return V4View(obj.number, vp, v.distance, v.source, v.rgb)

    def views(self, obj: V4Object, viewpoints: Iterable[Viewpoint]) -> list[V4View]:
        """The :meth:`view` of ``obj`` from each of ``viewpoints``, in order."""
        return [self.view(obj, vp) for vp in viewpoints]

    def observer(self, obj: V4Object) -> Callable[[Viewpoint], Observation]:
        """``observe(viewpoint)`` for :func:`recoglib.v4.explore.explore_viewpoints` on ``obj``."""
        return lambda vp: self.view(obj, vp).observation
