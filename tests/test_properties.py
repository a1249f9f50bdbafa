"""Property-based tests of the public input checks (issue 20), with Hypothesis.

For generated inputs -- NaN, infinities, empty and wrongly shaped arrays, other dtypes, huge
values, wrong units, strings, booleans -- each public function either returns a valid answer or
raises ``ValueError``/``TypeError`` (``MeasurementError`` is a ``ValueError``) whose message names
the argument; never another exception type. Few examples, no deadline, derandomized: the run is
the same on every machine and takes seconds.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from recoglib.catalogue import Field
from recoglib.cues.descriptors import fpfh
from recoglib.loc.recall import MAX_WEIGHT, PLACE_RANGE, EpisodicMemory
from recoglib.openended.spin_image import (
    MAX_IMAGE_WIDTH,
    SpinImageParams,
    describe_view,
    estimate_normals,
    spin_images,
    voxel_keypoints,
)
from recoglib.sim import GRAVITY, ObjectSpec, Rig, viewpoint_pose
from recoglib.sim.grasp import GraspPlan, ObjectGeometry, plan_grasp
from recoglib.sim.rig import HANG_MASS_MAX
from recoglib.tabletop import MAX_PLANE_ITERATIONS, TabletopParams
from recoglib.validation import CLOUD_MAX_EXTENT, ArgumentTypeError, as_cloud, count, label, real
from recoglib.views import ViewSource

FEW = settings(
    max_examples=25,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)

#: anything a careless caller may pass for a number
scalars = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**15), 10**15),
    st.text(max_size=4),
    st.none(),
    st.booleans(),
    st.lists(st.floats(allow_nan=False), max_size=3),
    st.complex_numbers(max_magnitude=10, allow_nan=False, allow_infinity=False),
    st.sampled_from([1000.0, 1e6, -1e-9, 0.0, 1e-300, np.float32(0.5), np.int64(3)]),
)

#: anything a careless caller may pass for a point cloud
clouds = st.one_of(
    hnp.arrays(
        dtype=st.sampled_from([np.float64, np.float32, np.int32, np.bool_, np.uint8]),
        shape=hnp.array_shapes(min_dims=1, max_dims=3, min_side=0, max_side=40),
        elements=None,
    ),
    hnp.arrays(
        dtype=np.float64,
        shape=st.tuples(st.integers(0, 120), st.just(3)),
        elements=st.floats(-0.2, 0.2) | st.sampled_from([np.nan, np.inf, 150.0]),
    ),
    st.just(np.array([["a", "b", "c"]] * 5)),
    st.text(max_size=3),
    st.none(),
)


def refused_or_valid(name: str, fn, valid=lambda result: True):
    """Call ``fn``: a ValueError/TypeError must name ``name``; an answer must pass ``valid``."""
    try:
        result = fn()
    except (ValueError, TypeError) as exc:
        assert name.lower() in str(exc).lower(), f"the error does not name {name!r}: {exc}"
        return None
    assert valid(result), f"an invalid answer for {name}: {result!r}"
    return result


def _finite(x) -> bool:
    return isinstance(x, float) and math.isfinite(x)


# ---------------------------------------------------------------------------- the validators
@FEW
@given(scalars)
def test_real_returns_a_finite_float_in_range_or_names_the_argument(v):
    refused_or_valid(
        "lift", lambda: real("lift", v, unit="m", low=0.02, high=0.3), lambda r: _finite(r) and 0.02 <= r <= 0.3
    )


@FEW
@given(scalars)
def test_count_returns_a_bounded_int_or_names_the_argument(v):
    refused_or_valid("n", lambda: count("n", v, minimum=1, maximum=1000), lambda r: type(r) is int and 1 <= r <= 1000)


@FEW
@given(scalars)
def test_label_returns_a_non_empty_string_or_names_the_argument(v):
    refused_or_valid("category", lambda: label("category", v), lambda r: isinstance(r, str) and r.strip())


@FEW
@given(clouds)
def test_as_cloud_returns_a_finite_cloud_in_metres_or_names_it(c):
    def valid(r):
        extent = np.linalg.norm(r.max(axis=0) - r.min(axis=0))
        return (
            r.dtype == np.float64
            and r.ndim == 2
            and r.shape[1] == 3
            and np.isfinite(r).all()
            and extent <= CLOUD_MAX_EXTENT
        )

    refused_or_valid("cloud", lambda: as_cloud(c, "cloud"), valid)


def test_a_wrong_type_is_both_a_type_error_and_a_value_error():
    with pytest.raises(TypeError, match=r"yaw must be a real number in radians, got 'a' \(str\)"):
        real("yaw", "a", unit="rad")
    with pytest.raises(ValueError):
        real("yaw", "a", unit="rad")
    assert issubclass(ArgumentTypeError, TypeError) and issubclass(ArgumentTypeError, ValueError)


# ---------------------------------------------------------------------------- parameters
TABLETOP_FIELDS = ["voxel_size", "plane_distance", "plane_iterations", "max_tilt_deg", "min_height", "max_height"]


@FEW
@given(st.sampled_from(TABLETOP_FIELDS), scalars)
def test_tabletop_params(name, v):
    p = refused_or_valid(name, lambda: TabletopParams(**{name: v}))
    if p is not None and name == "plane_iterations":
        assert 1 <= p.plane_iterations <= MAX_PLANE_ITERATIONS


@FEW
@given(st.sampled_from(["voxel_size", "image_width", "support_length", "support_angle", "min_neighbours"]), scalars)
def test_spin_image_params(name, v):
    p = refused_or_valid(name, lambda: SpinImageParams(**{name: v}))
    if p is not None:
        assert 1 <= p.image_width <= MAX_IMAGE_WIDTH and 0 < p.voxel_size <= CLOUD_MAX_EXTENT


@FEW
@given(scalars)
def test_view_source_crop_level(v):
    src = refused_or_valid("crop_level", lambda: ViewSource(crop_level=v))
    if src is not None:
        assert -1 <= src.crop_level <= 254
        src.close()


@FEW
@given(scalars)
def test_catalogue_field_lets_no_nan_or_infinity_through(v):
    f = Field("weight", float, minimum=0.0)
    refused_or_valid("weight", lambda: f.read({"weight": v}, "cat.toml"), lambda r: _finite(r) and r >= 0)


# ---------------------------------------------------------------------------- clouds
def _sphere_cloud(n=300):
    g = np.random.default_rng(0)
    d = g.normal(size=(n, 3))
    return 0.05 * d / np.linalg.norm(d, axis=1, keepdims=True)


CLOUD = _sphere_cloud()
NORMALS = estimate_normals(CLOUD, 10, (0.0, 0.0, 1.0))
KEYPOINTS = voxel_keypoints(CLOUD, 0.03)


@FEW
@given(clouds)
def test_describe_view_on_any_cloud(c):
    def valid(d):
        sums = d.images.sum(axis=1)
        return np.isfinite(d.images).all() and np.all(np.isclose(sums, 1.0) | (sums == 0))

    refused_or_valid("object view", lambda: describe_view(c, SpinImageParams(voxel_size=0.02)), valid)


@FEW
@given(clouds)
def test_fpfh_on_any_cloud(c):
    def valid(d):
        return d.features.ndim == 2 and d.features.shape[1] == 33 and np.isfinite(d.features).all()

    refused_or_valid("points", lambda: fpfh(c), valid)


@FEW
@given(scalars, st.sampled_from(["image_width", "support_length"]))
def test_spin_images_bound_their_allocation(v, name):
    kw = {name: v}
    refused_or_valid(name, lambda: spin_images(CLOUD, NORMALS, KEYPOINTS, **kw), lambda r: r.shape[0] == len(KEYPOINTS))


def test_a_cloud_in_millimetres_is_refused():
    with pytest.raises(ValueError, match="millimetres"):
        describe_view(CLOUD * 1000)
    with pytest.raises(ValueError, match="millimetres"):
        fpfh(CLOUD * 1000)
    with pytest.raises(ValueError, match="image_width"):
        spin_images(CLOUD, NORMALS, KEYPOINTS, image_width=10**4)


# ---------------------------------------------------------------------------- grasp planning and objects
def _geometry():
    T = np.eye(4)
    T[:3, 3] = (0.62, 0.0, 0.75)
    return ObjectGeometry("box", (0.05, 0.08, 0.1), T)


GEOMETRY = _geometry()


@FEW
@given(st.sampled_from(["table_top_z", "mass", "friction", "spread"]), scalars)
def test_plan_grasp(name, v):
    kw = {"table_top_z": 0.7, "mass": 0.4, "friction": 0.8, name: v}
    table = kw.pop("table_top_z")

    def call():
        try:
            return plan_grasp(GEOMETRY, table, **kw)
        except ValueError as exc:  # a refusal of a valid object (GraspRefused) is an answer
            if getattr(exc, "code", None) in ("too_wide", "too_heavy"):
                return exc
            raise

    def valid(r):
        return not isinstance(r, GraspPlan) or (np.isfinite(r.T_world_palm).all() and np.isfinite(r.standoff))

    if name == "table_top_z":
        refused_or_valid(name, lambda: plan_grasp(GEOMETRY, v, mass=0.4, friction=0.8), valid)
    elif v is None and name in ("mass", "friction", "spread"):
        call()  # None: not known, the check is skipped
    else:
        refused_or_valid(name, call, valid)


def test_plan_grasp_refuses_nan_table_negative_mass_and_friction():
    with pytest.raises(ValueError, match="table_top_z"):
        plan_grasp(GEOMETRY, float("nan"))
    with pytest.raises(ValueError, match="mass"):
        plan_grasp(GEOMETRY, 0.7, mass=-1.0, friction=0.8)
    with pytest.raises(ValueError, match="friction"):
        plan_grasp(GEOMETRY, 0.7, mass=0.4, friction=-0.5)


@FEW
@given(st.lists(scalars, min_size=0, max_size=4))
def test_object_spec_size(size):
    def valid(spec):
        return all(type(s) is float and 0 < s <= 1.0 for s in spec.size)

    refused_or_valid("size", lambda: ObjectSpec("b", "box", tuple(size), mass=0.4), valid)


def test_object_spec_refuses_booleans_as_a_size():
    with pytest.raises(ValueError, match="size"):
        ObjectSpec("b", "box", (True, True, True), mass=0.4)


# ---------------------------------------------------------------------------- episodic memory
@pytest.fixture(scope="module")
def memory():
    with EpisodicMemory(":memory:") as mem:
        yield mem


@FEW
@given(scalars)
@example(0.35)
def test_remember_weight(memory, w):
    refused_or_valid("weight", lambda: memory.remember("mug", [1.0, 2.0], (0.6, 0.0), w), lambda r: isinstance(r, int))


@FEW
@given(st.one_of(st.tuples(scalars, scalars), scalars))
def test_remember_where(memory, where):
    refused_or_valid("where", lambda: memory.remember("mug", [1.0, 2.0], where, 0.3), lambda r: isinstance(r, int))


@FEW
@given(scalars)
def test_remember_label(memory, name):
    refused_or_valid("label", lambda: memory.remember(name, [1.0], (0.6, 0.0), 0.3), lambda r: isinstance(r, int))


def test_remember_refuses_grams_and_millimetres(memory):
    with pytest.raises(ValueError, match=f"at most {MAX_WEIGHT:g} kg"):
        memory.remember("mug", [1.0], (0.6, 0.0), 350.0)
    with pytest.raises(ValueError, match=f"within {PLACE_RANGE:g} m"):
        memory.remember("mug", [1.0], (600.0, 0.0), 0.35)


# ---------------------------------------------------------------------------- the rig
@pytest.fixture(scope="module")
def rig():
    with Rig() as r:
        yield r


@settings(max_examples=12, deadline=None, derandomize=True, database=None, suppress_health_check=list(HealthCheck))
@given(scalars)
@example(0.3)
def test_hang_mass(rig, m):
    def valid(result):
        wrench, g = result
        return 0 < m <= HANG_MASS_MAX and abs(wrench[:3] @ g / GRAVITY - m) <= 0.05 * m + 0.005

    refused_or_valid("mass", lambda: rig.hang_mass(m, settle=0.5, window=0.2), valid)


@FEW
@given(scalars)
@example(0.5)
def test_add_object_yaw(rig, yaw):
    box = ObjectSpec("box", "box", (0.06, 0.08, 0.1), mass=0.4)

    def call():
        rig.reset()
        return rig.add_object(box, (0.62, 0.0), yaw_rad=yaw)

    refused_or_valid("yaw_rad", call, lambda obj: math.isfinite(obj.yaw_rad))


@FEW
@given(scalars, scalars, scalars)
def test_viewpoint_pose(az, el, d):
    def valid(T):
        return T.shape == (4, 4) and np.isfinite(T).all()

    try:
        T = viewpoint_pose((0.6, 0.0, 0.8), az, el, d)
    except (ValueError, TypeError) as exc:
        assert any(n in str(exc) for n in ("azimuth_deg", "elevation_deg", "distance")), str(exc)
    else:
        assert valid(T)
