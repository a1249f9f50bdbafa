"""Probe of bad inputs over the public API (issue 20): counts what each bad input gets.

Run as ``python tests/probe_bad_inputs.py`` (not collected by pytest: its name does not start with
``test_``). Every case calls one public function with one bad argument and sorts the outcome:

- **clear error**: ``ValueError``, ``TypeError`` or ``MeasurementError`` whose message names the
  argument (or, for a physically impossible set-up, a registered failure code in the result);
- **silent wrong answer**: the call returned as if nothing were wrong;
- **unhelpful traceback**: another exception type, or an error that does not name the argument.

The last line prints the counts; ``--verbose`` lists every case that is not a clear error. The
probe exits with status 1 if any case is not a clear error.
"""

from __future__ import annotations

import math
import sys
import tempfile
from pathlib import Path

import numpy as np

from recoglib.catalogue import Field
from recoglib.cues.descriptors import DescriptorParams, fpfh
from recoglib.failures import MeasurementError
from recoglib.loc.recall import EpisodicMemory
from recoglib.openended.spin_image import (
    SpinImageParams,
    describe_view,
    estimate_normals,
    spin_images,
    voxel_keypoints,
)
from recoglib.sim import ObjectSpec, Rig, viewpoint_pose
from recoglib.sim.grasp import ObjectGeometry, check_graspable, plan_grasp
from recoglib.sim.mesh import Mesh
from recoglib.tabletop import TabletopParams, fit_plane_ransac
from recoglib.validation import as_cloud, count, label, real
from recoglib.views import ViewSource

#: bad scalars: wrong types, non-finite, and magnitudes no table-top robot has (wrong units)
BAD_TYPES = ["a", None, [1.0, 2.0], {"x": 1}, 1 + 2j, b"0.1"]
NON_FINITE = [math.nan, math.inf, -math.inf]
HUGE = [1e6, 1e12, -1e12]


def _cube(n_missing: int = 0) -> Mesh:
    """A unit-centred 6 cm cube, with its last ``n_missing`` faces left out."""
    v = np.array([[x, y, z] for x in (-0.03, 0.03) for y in (-0.03, 0.03) for z in (0.0, 0.06)])
    f = np.array(
        [[0, 2, 3], [0, 3, 1], [4, 5, 7], [4, 7, 6], [0, 1, 5], [0, 5, 4]]
        + [[2, 6, 7], [2, 7, 3], [0, 4, 6], [0, 6, 2], [1, 3, 7], [1, 7, 5]]
    )
    return Mesh(v, f[: len(f) - n_missing])


def _cloud(n: int = 400, seed: int = 0, scale: float = 1.0) -> np.ndarray:
    """Points on a 10 cm sphere's upper half (m), times ``scale``."""
    g = np.random.default_rng(seed)
    d = g.normal(size=(n, 3))
    d[:, 2] = np.abs(d[:, 2])
    return 0.05 * d / np.linalg.norm(d, axis=1, keepdims=True) * scale


def _geometry() -> ObjectGeometry:
    T = np.eye(4)
    T[:3, 3] = (0.62, 0.0, 0.75)
    return ObjectGeometry("box", (0.05, 0.08, 0.1), T)


def cases(rig: Rig, closed: Rig, tmp: Path):
    """``(what, argument names, call)`` for every bad input; ``call()`` runs it."""
    out = []

    def add(what, names, fn):
        out.append((what, (names,) if isinstance(names, str) else tuple(names), fn))

    scalars = BAD_TYPES + NON_FINITE + HUGE
    box = ObjectSpec("box", "box", (0.06, 0.08, 0.1), mass=0.4)
    # -- the rig -------------------------------------------------------------------------------
    for v in scalars + [-1.0, 0.0, 1000.0]:
        add(f"Rig.hang_mass({v!r})", "mass", lambda v=v: rig.hang_mass(v))
    for v in BAD_TYPES + NON_FINITE:
        add(f"Rig.add_object(yaw_rad={v!r})", "yaw_rad", lambda v=v: rig.add_object(box, (0.62, 0.0), yaw_rad=v))
    for v in BAD_TYPES + NON_FINITE + [(1e3, 0.0), (0.62,), (0.62, 0.0, 0.0)]:
        add(f"Rig.add_object(xy={v!r})", "xy", lambda v=v: rig.add_object(box, v))
    for dy in (0.0, 0.02, 0.05):
        add(f"Rig.add_object: a box {dy} m from another", ("box", "mm into"), lambda dy=dy: _overlap(rig, box, dy))
    add("grasp_lift_weigh of a box glued to another", "second_body_lifted", lambda: _glued(rig))
    add("Rig.capture() after close()", "Rig is closed", lambda: closed.capture())
    add("Rig.hang_mass() after close()", "Rig is closed", lambda: closed.hang_mass(0.3))
    add("Rig.add_object() after close()", "Rig is closed", lambda: closed.add_object(box, (0.62, 0.0)))
    for name in ("lift", "settle", "window", "max_settle"):
        for v in ["a", math.nan, -1.0]:
            add(
                f"Rig.grasp_lift_weigh({name}={v!r})",
                name,
                lambda name=name, v=v: rig.grasp_lift_weigh((0.6, 0, 0.8), **{name: v}),
            )
    for name in ("azimuth_deg", "elevation_deg", "distance", "roll_deg"):
        for v in BAD_TYPES + NON_FINITE:
            kw = {"azimuth_deg": 0.0, "elevation_deg": 30.0, "distance": 0.5, "roll_deg": 0.0, name: v}
            add(f"viewpoint_pose({name}={v!r})", name, lambda kw=kw: viewpoint_pose((0.6, 0.0, 0.8), **kw))
    # -- grasp planning ---------------------------------------------------------------------------
    g = _geometry()
    for v in BAD_TYPES + NON_FINITE + HUGE:
        add(f"plan_grasp(table_top_z={v!r})", "table_top_z", lambda v=v: plan_grasp(g, v))
    for name in ("mass", "friction"):
        for v in [b for b in BAD_TYPES if b is not None] + NON_FINITE + [-1.0, -0.5]:  # None: unknown
            kw = {"mass": 0.4, "friction": 0.8, name: v}
            add(f"plan_grasp({name}={v!r})", name, lambda kw=kw: plan_grasp(g, 0.7, **kw))
            add(f"check_graspable({name}={v!r})", name, lambda kw=kw: check_graspable(g, (0, 1, 0), **kw))
    for v in ["a", math.nan, math.inf]:
        add(f"plan_grasp(spread={v!r})", "spread", lambda v=v: plan_grasp(g, 0.7, spread=v))
        add(
            f"plan_grasp(pregrasp_distance={v!r})",
            "pregrasp_distance",
            lambda v=v: plan_grasp(g, 0.7, pregrasp_distance=v),
        )
    for v in [1, "yes", None, np.True_]:
        add(f"plan_grasp(turned={v!r})", "turned", lambda v=v: plan_grasp(g, 0.7, turned=v))
    add(
        "ObjectGeometry(NaN pose)",
        "T_world_obj",
        lambda: ObjectGeometry("box", (0.05, 0.05, 0.05), np.full((4, 4), np.nan)),
    )
    add("ObjectGeometry(string extents)", "extents", lambda: ObjectGeometry("box", ("a", 0.05, 0.05), np.eye(4)))
    # -- object specs and meshes -------------------------------------------------------------------
    for v in [
        (True, True, True),
        (1, True, 0.1),
        ("a", 0.1, 0.1),
        (0.1, math.nan, 0.1),
        (60.0, 80.0, 100.0),
        (0.1, 0.1),
    ]:
        add(f"ObjectSpec(size={v!r})", "size", lambda v=v: ObjectSpec("b", "box", v, mass=0.4))
    for name in ("mass", "density", "friction", "restitution", "rolling_friction"):
        for v in ["a", True, math.nan, -1.0]:
            add(
                f"ObjectSpec({name}={v!r})",
                name,
                lambda name=name, v=v: ObjectSpec("b", "box", (0.06, 0.06, 0.06), **{name: v}),
            )
    add(
        "ObjectSpec(mass=400.0) for a 6 cm box (grams as kg)",
        "mass",
        lambda: ObjectSpec("b", "box", (0.06, 0.06, 0.06), mass=400.0),
    )
    for n in (1, 2, 4):
        add(f"Mesh with {n} faces missing: inertia", "boundary edges", lambda n=n: _cube(n).inertia(0.3))
        add(f"Mesh with {n} faces missing: centroid", "boundary edges", lambda n=n: _cube(n).centroid)
        add(f"mesh file with {n} faces missing", "boundary edges", lambda n=n: _open_mesh_spec(tmp, n))
    # -- catalogue fields ---------------------------------------------------------------------------
    f = Field("weight", float, minimum=0.0)
    for v in [math.nan, math.inf, -math.inf, -1.0, "a", True]:
        add(f"Field(minimum=0).read({v!r})", "weight", lambda v=v: f.read({"weight": v}, "cat.toml"))
    for v in ["a", math.nan, [0]]:
        add(f"Field(minimum={v!r})", "minimum", lambda v=v: Field("w", float, minimum=v))
    # -- table-top segmentation ---------------------------------------------------------------------
    for name in ("voxel_size", "plane_distance", "max_height", "cluster_tolerance", "min_height", "max_tilt_deg"):
        for v in ["a", [0.01], math.nan, math.inf, -1.0]:
            add(f"TabletopParams({name}={v!r})", name, lambda name=name, v=v: TabletopParams(**{name: v}))
    for name in ("plane_iterations", "min_cluster_size", "max_cluster_size"):
        for v in ([10**9] if name == "plane_iterations" else []) + [2.5, "a", True, 0, -3]:
            add(f"TabletopParams({name}={v!r})", name, lambda name=name, v=v: TabletopParams(**{name: v}))
    plane = np.c_[np.random.default_rng(1).random((200, 2)), np.zeros(200)]
    for v in [10**9, "a", 0]:
        add(f"fit_plane_ransac(iterations={v!r})", "iterations", lambda v=v: fit_plane_ransac(plane, 0.02, v))
    for v in ["a", math.nan, -0.02]:
        add(f"fit_plane_ransac(distance={v!r})", "distance", lambda v=v: fit_plane_ransac(plane, v, 200))
    # -- spin images ----------------------------------------------------------------------------------
    cloud = _cloud()
    normals = estimate_normals(cloud, 10, (0, 0, 1))
    kp = voxel_keypoints(cloud, 0.02)
    bad_clouds = {
        "in millimetres": _cloud(scale=1000.0),
        "empty": np.zeros((0, 3)),
        "(N, 2)": np.zeros((10, 2)),
        "NaN": np.full((10, 3), np.nan),
        "strings": np.array([["a", "b", "c"]] * 10),
        "objects": np.array([[None, 1, 2]] * 10, dtype=object),
        "a string": "cloud",
        "booleans": np.ones((10, 3), dtype=bool),
    }
    for what, c in bad_clouds.items():
        add(f"describe_view(cloud {what})", ("object view", "cloud"), lambda c=c: describe_view(c))
        add(f"voxel_keypoints(cloud {what})", "cloud", lambda c=c: voxel_keypoints(c, 0.02))
        add(f"estimate_normals(cloud {what})", "cloud", lambda c=c: estimate_normals(c))
        add(f"fpfh(cloud {what})", ("points", "fpfh"), lambda c=c: fpfh(c))
    for v in [10**4, 10**6, 0, -1, 2.5, "a", True]:
        add(
            f"spin_images(image_width={v!r})", "image_width", lambda v=v: spin_images(cloud, normals, kp, image_width=v)
        )
        add(f"SpinImageParams(image_width={v!r})", "image_width", lambda v=v: SpinImageParams(image_width=v))
    for name in ("voxel_size", "support_length", "support_angle"):
        for v in ["a", math.nan, math.inf, -1.0, 1e6]:
            add(f"SpinImageParams({name}={v!r})", name, lambda name=name, v=v: SpinImageParams(**{name: v}))
    for v in ["a", math.nan, -0.1, 0.0]:
        add(f"voxel_keypoints(voxel_size={v!r})", "voxel_size", lambda v=v: voxel_keypoints(cloud, v))
    for v in ["a", [1, 2], (np.nan, 0, 0)]:
        add(f"estimate_normals(viewpoint={v!r})", "viewpoint", lambda v=v: estimate_normals(cloud, 10, v))
    for v in ["a", 2.5, 1]:
        add(f"estimate_normals(k={v!r})", "k", lambda v=v: estimate_normals(cloud, v))
    for v in ["a", np.zeros((5, 3)), np.full(normals.shape, np.nan)]:
        add("spin_images(normals=bad)", "normals", lambda v=v: spin_images(cloud, v, kp))
    for v in [np.array([0.5]), np.array([10**9]), np.array(["a"]), np.array([], dtype=int)]:
        add(f"spin_images(keypoints={v!r})", "keypoints", lambda v=v: spin_images(cloud, normals, v))
    # -- FPFH parameters ------------------------------------------------------------------------------
    for name in ("voxel_size", "normal_radius", "fpfh_radius", "outlier_std"):
        for v in ["a", math.nan, -1.0]:
            add(f"DescriptorParams({name}={v!r})", name, lambda name=name, v=v: DescriptorParams(**{name: v}))
    for name in ("grid_step", "min_points", "patch_size"):
        for v in ["a", 2.5, 0]:
            add(f"DescriptorParams({name}={v!r})", name, lambda name=name, v=v: DescriptorParams(**{name: v}))
    for v in ["a", [1, 2], (np.nan, 0, 0)]:
        add(f"fpfh(viewpoint={v!r})", "viewpoint", lambda v=v: fpfh(cloud, viewpoint=v))
    add("fpfh(params='a')", "params", lambda: fpfh(cloud, params="a"))
    # -- episodic memory ------------------------------------------------------------------------------
    mem = EpisodicMemory(":memory:")
    for v in [350.0, 1e6, -0.3, 0.0, "a", math.nan, math.inf, None]:
        add(f"EpisodicMemory.remember(weight={v!r})", "weight", lambda v=v: mem.remember("mug", [1.0], (0.6, 0.0), v))
    for v in [(600.0, 0.0), (0.6, 1e4), (math.nan, 0.0), ("a", "b"), (0.6,), "here", None]:
        add(f"EpisodicMemory.remember(where={v!r})", "where", lambda v=v: mem.remember("mug", [1.0], v, 0.3))
        add(f"EpisodicMemory.recall(where={v!r})", "where", lambda v=v: mem.recall("mug", v))
    for v in ["", "  ", 3, None, ["mug"], b"mug"]:
        add(f"EpisodicMemory.remember(label={v!r})", "label", lambda v=v: mem.remember(v, [1.0], (0.6, 0.0), 0.3))
        add(f"EpisodicMemory.recall(label={v!r})", "label", lambda v=v: mem.recall(v, (0.6, 0.0)))
    for v in [["a"], [], [math.nan], "abc", None]:
        add(f"EpisodicMemory.remember(features={v!r})", "features", lambda v=v: mem.remember("mug", v, (0.6, 0.0), 0.3))
    for v in ["a", math.nan, -1.0, 0.0]:
        add(f"EpisodicMemory.recall(radius={v!r})", "radius", lambda v=v: mem.recall("mug", (0.6, 0.0), radius=v))
    # -- views ----------------------------------------------------------------------------------------
    for v in [300, 255, -2, 20.5, "a", True, None]:
        add(f"ViewSource(crop_level={v!r})", "crop_level", lambda v=v: ViewSource(crop_level=v))
    # -- the validators themselves ------------------------------------------------------------------
    for v in scalars + [True]:
        add(f"real('x', {v!r}, [-1e3, 1e3])", "x", lambda v=v: real("x", v, unit="m", low=-1e3, high=1e3))
        add(f"count('n', {v!r}, maximum=1e5)", "n", lambda v=v: count("n", v, maximum=100_000))
        if not isinstance(v, str):
            add(f"label('name', {v!r})", "name", lambda v=v: label("name", v))
    for what, c in bad_clouds.items():
        add(f"as_cloud({what})", "pts", lambda c=c: as_cloud(c, "pts"))
    return out


def _overlap(rig: Rig, spec: ObjectSpec, dy: float):
    """Two boxes ``dy`` apart (centre to centre, m): refused when they share space."""
    rig.reset()
    rig.add_object(spec, (0.62, 0.0))
    rig.add_object(ObjectSpec("box_b", "box", (0.06, 0.08, 0.1), mass=0.4), (0.62, dy))


def _glued(rig: Rig):
    """Weigh a 0.4 kg box glued to a 0.3 kg one: the result must carry ``second_body_lifted``."""
    import pybullet as p

    rig.reset()
    a = rig.add_object(ObjectSpec("box_a", "box", (0.05, 0.08, 0.1), mass=0.4), (0.62, 0.0))
    b = rig.add_object(ObjectSpec("box_b", "box", (0.05, 0.05, 0.05), mass=0.3), (0.62, 0.07))
    cid = p.createConstraint(
        a.body, -1, b.body, -1, p.JOINT_FIXED, (0, 0, 0), (0, 0.07, -0.025), (0, 0, 0), physicsClientId=rig.client
    )
    try:
        return rig.grasp_lift_weigh(a)
    finally:
        p.removeConstraint(cid, physicsClientId=rig.client)
        rig.reset()


def _open_mesh_spec(tmp: Path, n_missing: int):
    path = tmp / f"open_{n_missing}.obj"
    _cube(n_missing).to_obj(path)
    return ObjectSpec.from_mesh_file(path, mass=0.3)


def classify(names, fn) -> tuple[str, str]:
    """``("clear" | "silent" | "unhelpful", detail)`` of one call."""
    try:
        result = fn()
    except (ValueError, TypeError, RuntimeError, MeasurementError) as exc:
        message = str(exc)
        named = any(n.lower() in message.lower() for n in names)
        if named and (not isinstance(exc, RuntimeError) or "closed" in message):
            return "clear", f"{type(exc).__name__}: {message}"
        return "unhelpful", f"{type(exc).__name__}: {message}"
    except Exception as exc:  # noqa: BLE001 -- what the probe counts
        return "unhelpful", f"{type(exc).__name__}: {exc}"
    failure = getattr(result, "failure", None)
    if failure is not None and failure.code in names:  # a registered failure code is the clear answer
        return "clear", f"failure {failure.code}: {failure.message}"
    return "silent", f"returned {type(result).__name__}"


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    verbose = "--verbose" in argv
    counts = {"clear": 0, "silent": 0, "unhelpful": 0}
    with tempfile.TemporaryDirectory() as tmp, Rig() as rig:
        closed = Rig()
        closed.close()
        all_cases = cases(rig, closed, Path(tmp))
        for what, names, fn in all_cases:
            kind, detail = classify(names, fn)
            counts[kind] += 1
            if verbose and kind != "clear":
                print(f"{kind:9s} {what}: {detail[:200]}")
    total = sum(counts.values())
    print(
        f"{total} bad inputs: {counts['clear']} clear errors, {counts['silent']} silent wrong answers, "
        f"{counts['unhelpful']} unhelpful tracebacks"
    )
    return 0 if counts["clear"] == total else 1


if __name__ == "__main__":
    sys.exit(main())
