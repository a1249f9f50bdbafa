"""recoglib.scenes: a three-object table of known truth, layouts that never interpenetrate, one look,
one matching rule, selection policies, the content-keyed cache and bad input."""

import numpy as np
import pytest

from recoglib import rng
from recoglib import scenes as S
from recoglib.sim import ObjectSpec, Rig
from recoglib.sim.objects import object_pose
from recoglib.tabletop import TabletopParams

BOX = ObjectSpec("box", "box", (0.08, 0.06, 0.10), color=(0.8, 0.2, 0.2, 1.0))
CAN = ObjectSpec("can", "cylinder", (0.035, 0.12), color=(0.2, 0.7, 0.2, 1.0))
BALL = ObjectSpec("ball", "sphere", (0.04,), color=(0.2, 0.3, 0.9, 1.0))
TALL = ObjectSpec("wall", "box", (0.04, 0.30, 0.25), color=(0.6, 0.6, 0.6, 1.0))
SMALL = ObjectSpec("pebble", "box", (0.03, 0.03, 0.03), color=(0.9, 0.9, 0.2, 1.0))

THREE = S.TableScene(
    (BOX, CAN, BALL), (S.Placement((0.6, -0.12), 0.0), S.Placement((0.6, 0.0), 30.0), S.Placement((0.6, 0.12))), seed=0
)
CAMERA = S.SceneCamera((0.6, 0.0), 0.0, 50.0, 0.7)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("RECOGLIB_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


@pytest.fixture(scope="module")
def three_look(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setenv("RECOGLIB_CACHE", str(tmp_path_factory.mktemp("scenes-cache")))
    try:
        yield S.capture(THREE, CAMERA, seed=1)
    finally:
        mp.undo()


def test_every_object_of_a_known_table_is_found_with_a_high_iou(three_look):
    assert three_look.source == "arm" and three_look.failure is None and len(three_look.bodies) == 3
    found = S.candidates(three_look)
    assert found.failure is None and len(found.candidates) == 3
    for i in range(3):
        c = found.of_object(i)
        assert c is not None and c.matched and c.iou > 0.9 and c.objects_per_candidate == 1
        assert np.hypot(*(c.centroid[:2] - np.array(THREE.placements[i].xy))) < 0.04
    assert found.scores() == pytest.approx(
        {"recall": 1.0, "precision": 1.0, "iou": np.mean([c.iou for c in found.matched]), "objects_per_candidate": 1.0}
    )
    for row in found.objects:  # the one vocabulary, and one rule: a match reaches MIN_IOU
        assert set(row) >= {"object", "true_pixels", "candidate", "precision", "recall", "iou", "matched"}
        assert row["matched"] == (row["iou"] >= S.MIN_IOU)


def test_a_hidden_object_is_unmatched_and_an_iou_threshold_decides_a_match(cache):
    behind = S.TableScene((TALL, SMALL), (S.Placement((0.55, 0.0)), S.Placement((0.68, 0.0))), seed=0)
    low = S.SceneCamera((0.6, 0.0), 0.0, 15.0, 0.7)
    found = S.candidates(S.capture(behind, low, seed=0))
    wall, pebble = found.objects
    assert wall["matched"] and pebble["true_pixels"] == 0 and not pebble["matched"] and pebble["candidate"] == -1
    assert found.of_object(1) is None and found.scores()["recall"] == 0.5
    strict = S.candidates(S.capture(behind, low, seed=0), min_iou=0.999)
    assert not strict.objects[0]["matched"] and strict.candidates[0].object == 0  # assigned, not a match


def test_a_missing_table_is_the_registered_failure(three_look):
    above = TabletopParams(roi_lower=(0.3, -0.5, 0.6), roi_upper=(1.1, 0.5, 1.0))  # nothing of the table in it
    found = S.candidates(three_look, params=above)
    assert found.failure is not None and found.failure.code == "no_table_plane"
    assert found.candidates == () and [r["matched"] for r in found.objects] == [False] * 3
    assert all(r["true_pixels"] > 0 for r in found.objects)


def test_an_unreachable_viewpoint_falls_back_to_the_free_camera_with_out_of_reach(cache):
    far = S.SceneCamera((0.6, 0.0), 0.0, 60.0, 2.5)
    got = S.capture(THREE, far, seed=0)
    assert got.source == "free camera" and got.failure.code == "out_of_reach"
    again = S.capture(THREE, far, seed=0)  # from the cache: the same look, failure and all
    assert again.failure.code == "out_of_reach" and np.array_equal(again.image.rgb, got.image.rgb)


def test_placements_never_interpenetrate_and_stay_in_the_region_over_many_seeds():
    region = S.TableRegion((0.45, 0.8), (-0.25, 0.25))
    pool = [BOX, CAN, BALL, TALL, SMALL] * 2
    for seed in range(12):
        for clutter in (1.0, 0.5):
            idx, placements = S.draw_placements(pool, region, seed, clutter=clutter, largest_first=seed % 2 == 1)
            assert len(idx) == len(placements) >= 4 and list(idx) == sorted(idx)
            scene = S.TableScene(tuple(pool[i] for i in idx), placements, seed)
            with S.scene_rig(scene, CAMERA, settle_s=0.0) as (rig, bodies):  # add_object refuses interpenetration
                pb = S._pybullet()
                for a, b in zip(bodies, bodies[1:]):
                    lo, hi = pb.getAABB(a, physicsClientId=rig.client)
                    assert (
                        region.x[0] <= lo[0] and hi[0] <= region.x[1] and region.y[0] <= lo[1] and hi[1] <= region.y[1]
                    )
                    gap = min((p[8] for p in pb.getClosestPoints(a, b, 1.0, physicsClientId=rig.client)), default=1.0)
                    assert gap >= (1 - clutter) * S.CLUTTER_GAP - 0.001
    assert S.draw_placements(pool, region, 3) == S.draw_placements(pool, region, 3)  # same seed, same scene
    assert S.draw_placements(pool, region, 3) != S.draw_placements(pool, region, 4)
    assert len(S.draw_placements(pool, region, 3, n=2)[0]) == 2
    crowded = S.TableRegion((0.5, 0.64), (-0.07, 0.07))  # room for one or two of them
    one_try = S.draw_placements([BOX, CAN, BALL], crowded, 0, clutter=0.0, attempts=50)
    many = S.draw_placements([BOX, CAN, BALL], crowded, 0, clutter=0.0, attempts=50, restarts=30)
    assert 1 <= len(one_try[0]) <= len(many[0]) < 3  # restarts fill the table at least as well, never overfill it


def test_placements_are_cached_by_content_and_equal_a_fresh_draw(cache):
    region = S.TableRegion((0.45, 0.8), (-0.25, 0.25))
    pool = [BOX, CAN, BALL]
    fresh = S.draw_placements(pool, region, rng(7))  # a Generator: drawn afresh, never cached
    assert not (cache / "placements").exists()
    first = S.draw_placements(pool, region, 7)
    assert first == fresh and len(list((cache / "placements").glob("*.json"))) == 1
    assert S.draw_placements(pool, region, 7) == first  # read back from the entry
    assert S.draw_placements(pool, region, np.random.SeedSequence(7)) == first  # the same seed, the same entry
    assert len(list((cache / "placements").glob("*.json"))) == 1
    S.draw_placements(pool, region, 7, clutter=0.9)
    assert len(list((cache / "placements").glob("*.json"))) == 2


def test_placements_neither_make_nor_hash_the_objects_textures(cache):
    """A placement is simulated, never rendered: drawing one makes no texture, the entry's key holds
    no texture image, and the placements are those of the same objects without their textures."""
    from dataclasses import replace

    from recoglib.sim.textures import TextureSpec

    region = S.TableRegion((0.45, 0.8), (-0.25, 0.25))
    marble = TextureSpec("marble", ((0.8, 0.8, 0.75), (0.3, 0.3, 0.35)), size=64)
    pool = [replace(BOX, texture=marble), CAN, replace(BALL, texture=marble)]
    drawn = S.draw_placements(pool, region, 7)
    assert not list((cache / "textures").glob("*.png"))
    assert drawn == S.draw_placements([BOX, CAN, BALL], region, 7)
    assert len(list((cache / "placements").glob("*.json"))) == 2  # another spec, another entry


def test_a_moved_body_stands_where_a_spawned_one_would():
    with Rig() as rig:
        a = rig.add_object(CAN, (0.6, 0.1), yaw_rad=0.0, check_penetration=False).body
        S._move(rig, a, CAN, (0.7, -0.1), np.radians(40.0))
        b = rig.add_object(CAN, (0.7, -0.1), yaw_rad=np.radians(40.0), check_penetration=False).body
        for u, v in zip(object_pose(rig.client, a), object_pose(rig.client, b)):
            np.testing.assert_allclose(u, v, atol=1e-12)


def test_selection_policies_pick_over_the_matched_list(three_look):
    found = S.candidates(three_look)
    assert S.select(found, "nearest_optical_axis").object == 1  # the camera looks at the middle object
    assert S.select(found, "nearest_point", point=(0.6, 0.12), max_offset=0.08).object == 2
    assert S.select(found, "nearest_point", point=(0.75, 0.2), max_offset=0.02) is None
    k = len(found.candidates)
    scores = [0.0] * k
    scores[k - 1] = scores[k - 2] = 1.0  # a tie goes to the first
    assert S.select(found, "highest_score", scores=scores).index == k - 2
    with pytest.raises(ValueError, match="one finite number per candidate"):
        S.select(found, "highest_score", scores=[1.0] * (k + 1))
    with pytest.raises(ValueError, match="policy must be one of"):
        S.select(found, "nearest_to_the_hand")
    with pytest.raises(ValueError, match="takes other options"):
        S.select(found, "nearest_optical_axis", point=(0.6, 0.0))


def test_the_cache_is_keyed_by_mesh_content_not_by_the_spec_alone(tmp_path, cache):
    obj = tmp_path / "block.obj"

    def write(height):
        v = [(x, y, z) for z in (0.0, height) for y in (-0.03, 0.03) for x in (-0.03, 0.03)]
        faces = [(1, 3, 4, 2), (5, 6, 8, 7), (1, 2, 6, 5), (3, 7, 8, 4), (1, 5, 7, 3), (2, 4, 8, 6)]
        obj.write_text(
            "".join(f"v {x} {y} {z}\n" for x, y, z in v)
            + "".join(f"f {a} {b} {c}\nf {a} {c} {d}\n" for a, b, c, d in faces)
        )

    write(0.06)
    spec = ObjectSpec.from_mesh_file(obj)
    scene = S.TableScene((spec,), (S.Placement((0.6, 0.0)),))
    before, d = S.scene_key(scene, CAMERA), spec.to_dict()
    write(0.09)
    # the same file name and scale (the spec's parameters), other bytes: the scene's key sees the edit
    assert ObjectSpec.from_mesh_file(obj).to_dict()["mesh"]["params"] == d["mesh"]["params"]
    assert S.scene_key(scene, CAMERA) != before
    assert S.scene_key(scene, CAMERA, seed=1) != S.scene_key(scene, CAMERA)
    moved = S.TableScene((spec,), (S.Placement((0.6, 0.01)),))
    assert S.scene_key(moved, CAMERA) != S.scene_key(scene, CAMERA)


def test_bad_input_is_refused_with_a_clear_error(cache):
    through = S.TableScene((BOX, CAN), (S.Placement((0.6, 0.0)), S.Placement((0.6, 0.02))))
    with pytest.raises(ValueError, match=r"placement 1 \('can'.*would reach .* mm into 'box'"):
        S.capture(through, CAMERA)
    with pytest.raises(ValueError, match="millimetres"):
        S.Placement((600.0, 0.0))
    with pytest.raises(ValueError, match="off the table top"):
        S.Placement((2.0, 0.0))
    with pytest.raises(ValueError, match="millimetres"):
        S.TableRegion((450.0, 800.0), (-250.0, 250.0))
    with pytest.raises(ValueError, match="x\\[0\\] < x\\[1\\]"):
        S.TableRegion((0.8, 0.45), (-0.2, 0.2))
    with pytest.raises(TypeError, match="yaw_deg must be a real number in degrees"):
        S.Placement((0.6, 0.0), "north")
    with pytest.raises(ValueError, match="one placement per object"):
        S.TableScene((BOX, CAN), (S.Placement((0.6, 0.0)),))
    with pytest.raises(ValueError, match="objects\\[0\\] must be an ObjectSpec"):
        S.TableScene(("box",), (S.Placement((0.6, 0.0)),))
    with pytest.raises(ValueError, match="clutter must lie in"):
        S.draw_placements([BOX], S.TableRegion((0.45, 0.8), (-0.2, 0.2)), 0, clutter=1.5)
    with pytest.raises(ValueError, match="elevation_deg must lie in"):
        S.SceneCamera((0.6, 0.0), 0.0, 120.0, 0.7)
    with pytest.raises(ValueError, match="distance must lie in"):
        S.SceneCamera((0.6, 0.0), 0.0, 50.0, 700.0)
    with pytest.raises(ValueError, match="source must be a SceneLook or a CameraImage"):
        S.candidates(np.zeros((4, 4)))
    with pytest.raises(ValueError, match="mask and truth must have one shape"):
        S.mask_scores(np.zeros((2, 2), bool), np.zeros((3, 3), bool))


def test_a_candidates_majority_object_is_the_one_holding_more_than_half_its_pixels():
    """``Candidate.majority``: the scene object holding more than half of a candidate's valid
    pixels, matched or not; -1 where the table or an even split holds the rest."""
    from types import SimpleNamespace

    from recoglib.tabletop import pixel_overlaps

    # four candidates over valid pixels: 0 all body 7; 1 six of ten body 8 (a fragment); 2 half
    # body 7, half body 8; 3 the table (body 1)
    labels = np.array([0] * 5 + [1] * 10 + [2] * 4 + [3] * 3)
    truth = np.array([7] * 5 + [8] * 6 + [1] * 4 + [7, 7, 8, 8] + [1] * 3)
    valid = np.ones(len(labels), bool)
    seg = SimpleNamespace(objects=[None] * 4, labels=labels, valid_mask=valid, image_shape=valid.shape)
    overlaps = pixel_overlaps(seg, SimpleNamespace(segmentation=truth, valid=valid), [7, 8])
    assert overlaps.majority().tolist() == [0, 1, -1, -1]
    assert overlaps.objects_per_candidate(S.OBJECT_SHARE).tolist() == [1, 1, 2, 0]
