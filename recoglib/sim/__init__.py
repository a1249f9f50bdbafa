"""The simulated rig: PA10-7C arm, wrist force-torque sensor, BarrettHand, eye-in-hand stereo
camera, table and the scene object factory (chapter 1).

The public API in one place::

    from recoglib.sim import Rig, ObjectSpec
    with Rig() as rig:
        box = rig.add_object(ObjectSpec("box", "box", (0.06, 0.08, 0.1), mass=0.5), (0.65, 0.0))
        view = rig.look_at(box.position, azimuth_deg=-30, elevation_deg=40, distance=0.45)
        pair = rig.capture()
        weight = rig.grasp_lift_weigh(box)

Modules: :mod:`~recoglib.sim.kinematics` (PA10-7C DH chain and inverse kinematics),
:mod:`~recoglib.sim.urdf` (the robot's URDF), :mod:`~recoglib.sim.hand` (BH8-282),
:mod:`~recoglib.sim.ft_sensor` (wrist sensor), :mod:`~recoglib.sim.grasp` (grasp planning and
weighing), :mod:`~recoglib.sim.scene` (floor, table, backdrop), :mod:`~recoglib.sim.rig` (all
of it together), :mod:`~recoglib.sim.camera` (rendering), :mod:`~recoglib.sim.sensors` (depth
and image sensors modelled on the real ones: stereo matching, structured light, image noise,
lighting draws), :mod:`~recoglib.sim.objects` (the object factory), :mod:`~recoglib.sim.appearance`
(the object worlds: v1, and v2's category-typical appearance, wider shapes and
:mod:`~recoglib.sim.deform`'s free-form deformation).
"""

import ctypes
import os
import sys


def _import_pybullet_quietly() -> None:
    """Import pybullet with its build-time banner sent to /dev/null.

    The extension prints the banner with C stdio on import; in a Jupyter kernel that text is
    block-buffered and surfaces in whichever later cell happens to flush it, which makes stored
    notebook outputs differ from run to run. Importing it here, with both output descriptors
    pointed at /dev/null and the C buffers flushed before they are restored, keeps every
    recoglib notebook's outputs reproducible.
    """
    if "pybullet" in sys.modules:
        return
    try:
        sys.stdout.flush()
        sys.stderr.flush()
        saved = (os.dup(1), os.dup(2))
    except (OSError, ValueError, AttributeError):  # no real descriptors: import normally
        import pybullet  # noqa: F401

        return
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        os.dup2(null, 2)
        import pybullet  # noqa: F401

        try:
            ctypes.CDLL(None).fflush(None)
        except (OSError, AttributeError):
            pass
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, null):
            os.close(fd)


_import_pybullet_quietly()

# the rest of the package is imported after pybullet, on purpose
from recoglib.sim.appearance import WORLD_HELDOUT, WORLD_V1, WORLD_V2, ObjectWorld, world_instance  # noqa: E402
from recoglib.sim.camera import (  # noqa: E402
    CameraImage,
    CameraIntrinsics,
    SensorNoise,
    StereoCamera,
    StereoCapture,
    look_at_pose,
    render,
)
from recoglib.sim.ft_sensor import GRAVITY, WRIST_FT, ForceTorqueSensor, FTSensorSpec  # noqa: E402
from recoglib.sim.grasp import (  # noqa: E402
    GRASP_FAILURES,
    ForceTrace,
    GraspPlan,
    ObjectGeometry,
    WeighResult,
    WeighTiming,
    estimate_mass,
    plan_grasp,
    random_graspable_specs,
)
from recoglib.sim.hand import BH8_282, BarrettHand, BarrettHandSpec  # noqa: E402
from recoglib.sim.kinematics import PA10, DHChain, IKResult, ReachError, pose_error, reach_limits, transform  # noqa: E402
from recoglib.sim.objects import MeshSpec, ObjectSpec, load_object_catalogue  # noqa: E402
from recoglib.sim.rig import HOME_DEG, T_FLANGE_CAM, T_FLANGE_PALM, Rig, SceneObject, ViewPose, viewpoint_pose  # noqa: E402
from recoglib.sim.scene import TABLE, TableSpec  # noqa: E402
from recoglib.sim.sensors import (  # noqa: E402
    SENSING_FAILURES,
    IdealDepth,
    ImageNoise,
    LightingDraw,
    StereoMatching,
    StructuredLight,
    check_depth_image,
    check_stereo_geometry,
    require_depth,
)
from recoglib.sim.urdf import CAMERA_MOUNT, CameraMount  # noqa: E402

__all__ = [
    "BH8_282",
    "CAMERA_MOUNT",
    "GRASP_FAILURES",
    "GRAVITY",
    "T_FLANGE_CAM",
    "T_FLANGE_PALM",
    "HOME_DEG",
    "SENSING_FAILURES",
    "PA10",
    "TABLE",
    "WRIST_FT",
    "WORLD_HELDOUT",
    "WORLD_V1",
    "WORLD_V2",
    "ObjectWorld",
    "world_instance",
    "BarrettHand",
    "BarrettHandSpec",
    "CameraImage",
    "CameraIntrinsics",
    "CameraMount",
    "DHChain",
    "FTSensorSpec",
    "ForceTorqueSensor",
    "ForceTrace",
    "GraspPlan",
    "IKResult",
    "IdealDepth",
    "ImageNoise",
    "LightingDraw",
    "MeshSpec",
    "ObjectGeometry",
    "ObjectSpec",
    "ReachError",
    "Rig",
    "SceneObject",
    "SensorNoise",
    "StereoCamera",
    "StereoCapture",
    "StereoMatching",
    "StructuredLight",
    "TableSpec",
    "ViewPose",
    "WeighResult",
    "WeighTiming",
    "check_depth_image",
    "check_stereo_geometry",
    "estimate_mass",
    "load_object_catalogue",
    "look_at_pose",
    "plan_grasp",
    "pose_error",
    "reach_limits",
    "require_depth",
    "transform",
    "random_graspable_specs",
    "render",
    "viewpoint_pose",
]
