"""The thesis robot's stereo head as chapter 3 measures with it: matched depth, recorded images.

The thesis's robot saw through a Videre Design stereo head (section 8.4.1), whose depth is
disparity found by matching the rectified pair, and whose images are recorded by a real camera.
Chapter 3 therefore measures every box on the pair as that head records it
(:data:`DEPTH_SENSOR`, :data:`IMAGE_NOISE`, the models of :mod:`recoglib.sim.sensors` at their
documented defaults), and keeps the renderer's exact images and depth only as the ablation beside
it. :func:`record_pair` turns one rendered pair into the recorded one, so that a survey renders
each view once and measures both the recorded pair and the ideal one.
"""

from __future__ import annotations

import dataclasses

from recoglib import rng
from recoglib.sim.camera import StereoCapture
from recoglib.sim.sensors import IdealDepth, ImageNoise, StereoMatching

__all__ = ["DEPTH_SENSOR", "IMAGE_NOISE", "record_pair"]

#: The head's depth: semi-global matching of the recorded pair (:class:`~recoglib.sim.sensors.StereoMatching`
#: at its defaults, not tuned to a result of the chapter).
DEPTH_SENSOR = StereoMatching()
#: How the head's cameras record the colour images (:class:`~recoglib.sim.sensors.ImageNoise`, EMVA 1288).
IMAGE_NOISE = ImageNoise()


def _no_render(T_world_cam):
    raise ValueError("record_pair renders nothing: a sensor that needs another view cannot record a rendered pair")


def record_pair(capture: StereoCapture, seed, depth_sensor=DEPTH_SENSOR, image_noise=IMAGE_NOISE) -> StereoCapture:
    """The rendered pair ``capture`` as the stereo head records it: noisy images, matched depth.

    ``capture`` is a pair rendered without sensors (both images, exact depth, as
    ``Rig.capture`` or ``Rig.free_camera_capture`` give it from a camera with no ``noise``,
    ``depth_sensor`` or ``image_noise``). From one generator made from ``seed`` the left and then
    the right image are recorded through ``image_noise`` (None: as rendered), and the left image's
    depth is measured from the recorded pair by ``depth_sensor`` (None or
    :class:`~recoglib.sim.sensors.IdealDepth`: the exact depth); the exact depth stays as
    ``left.ideal_depth``. That is the order of :meth:`recoglib.sim.camera.StereoCamera.capture`, so
    the result equals, bit for bit, the capture of the same view with the same ``seed`` by a
    camera given ``depth_sensor=`` and ``image_noise=`` (``tests/test_dorsal_head.py``), without
    rendering the pair again.

    Raises ``ValueError`` for a capture without a right image, one already recorded by a sensor,
    or a ``depth_sensor`` other than stereo matching (a projector's view needs a render).
    """
    if not isinstance(capture, StereoCapture) or capture.right is None:
        raise ValueError("capture must be a StereoCapture with both images (render it with right=True)")
    if capture.left.ideal_depth is not None:
        raise ValueError("capture's depth was already measured by a sensor: give the rendered pair")
    if depth_sensor is not None and not isinstance(depth_sensor, (StereoMatching, IdealDepth)):
        raise ValueError(f"depth_sensor must be StereoMatching, IdealDepth or None, got {type(depth_sensor).__name__}")
    if image_noise is not None and not isinstance(image_noise, ImageNoise):
        raise ValueError(f"image_noise must be an ImageNoise or None, got {type(image_noise).__name__}")
    g = rng(seed)
    left, right = capture.left, capture.right
    if image_noise is not None:
        left = dataclasses.replace(left, rgb=image_noise.apply(left.rgb, g))
        right = dataclasses.replace(right, rgb=image_noise.apply(right.rgb, g))
    if depth_sensor is not None and not depth_sensor.ideal:
        left = left.with_depth(depth_sensor.measure(left, right, capture.baseline, g, _no_render))
    return StereoCapture(left, right, capture.baseline)
