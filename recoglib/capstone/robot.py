"""What the robot knows before it meets the capstone's table (chapter 10): the parts the three
sources built, trained once.

- the integrated 2D-3D categoriser of chapter 8 (:func:`recoglib.cues.fit_categoriser`), taught the
  task network's seven categories (:func:`recoglib.capstone.training_objects`). Its reject threshold
  is then chosen on a curve (:func:`reject_curve`, :func:`operating_point`): on the candidates of
  validation tables (:func:`recoglib.capstone.validation_scenes`, seeds apart from the episodes':
  the validation objects and objects of four categories it is never taught, seen from the
  capstone's two look poses) the share of taught objects accepted and of untaught objects
  accepted are traced over the threshold, and the operating point is the lowest threshold at
  which at most :attr:`RejectRule.max_untaught_accepted` per cent of the untaught objects are
  accepted. It is chosen on the first of :attr:`RejectRule.validation_seeds` and, to show how
  much it moves, on the others as well (:attr:`RobotKnowledge.operating_points`);
- V4's curvedness classifier of chapter 2 (:class:`recoglib.v4.CurvednessClassifier`), fitted on
  the silhouettes (:func:`v4_silhouettes`) of the categoriser's training objects of the three
  primitive shapes (ball: sphere, box: box, toilet roll: cylinder) standing on spots of the table
  at seeded turns, each seen from the two look poses of the capstone's camera (the simulator's
  mask gives the silhouette, as the black background does in chapter 2); the silhouettes of the
  validation instances are held out for its learning curve (:func:`v4_learning_curve`);
- the task network of chapter 9 (:mod:`recoglib.tasknet`), the one that chapter selects
  (:func:`recoglib.tasknet.selected_network`: the structure of
  :data:`recoglib.tasknet.SELECTED_STRUCTURE`, hill climbing with BDeu and the links of
  :data:`recoglib.tasknet.network.GRASP_QUESTION_EDGES` kept), discretiser, structure and
  parameters learnt on the stored grasp database ``data/results/tasknet_grasps.csv``.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field

import numpy as np
import pandas as pd

from recoglib import rng, tabletop
from recoglib import scenes as table_scenes
from recoglib.cache import cached
from recoglib.capstone.scene import (
    CapstoneSceneParams,
    scene_camera,
    training_objects,
    validation_scenes,
)
from recoglib.cues import CueCategoriser, bow, descriptors, fit_categoriser
from recoglib.cues import categoriser as categoriser_module
from recoglib.evaluation import UNKNOWN
from recoglib.paths import cache_dir
from recoglib.scenes import Placement, TableScene, candidates, capture, scene_key
from recoglib.tabletop import TabletopParams
from recoglib.tasknet import cases, load_grasps, selected_network
from recoglib.v4 import CurvednessClassifier, SegmentationError, curvedness_index, outer_contour
from recoglib.views import content_digest

__all__ = [
    "SHAPE_OF",
    "RejectRule",
    "RobotKnowledge",
    "operating_point",
    "reject_curve",
    "robot_knowledge",
    "silhouette_curvedness",
    "v4_learning_curve",
    "v4_silhouettes",
]

#: The V4 shape class of the categories whose objects are a primitive shape (others have none).
SHAPE_OF = {"ball": "sphere", "citrus": "sphere", "box": "box", "toilet_paper": "cylinder", "can": "cylinder"}
_V4_TRAIN = ("ball", "box", "toilet_paper")
# Six spots of the table (m, world x and y), and two sets of three far enough apart that objects on
# them do not hide one another from the look poses.
_V4_SPOTS = ((0.45, -0.22), (0.45, 0.0), (0.45, 0.22), (0.7, -0.22), (0.7, 0.0), (0.7, 0.22))
_V4_CELL_SETS = ((0, 4, 2), (3, 1, 5))


@dataclass(frozen=True)
class RejectRule:
    """How the reject threshold is chosen on the curve (module docstring).

    - ``max_untaught_accepted``: the target, the largest share (%) of untaught validation objects
      the threshold may accept: 10 %, issue 25's target of at least 90 % of the untaught objects
      rejected. (It was 5 %, stricter than that target: on the twelve or so untaught validation
      candidates a table pair holds, it accepts none of them, so the threshold sat at the very top
      of the untaught confidences and rejected about two thirds of the taught objects.)
    - ``validation_seeds``: the seeds of the validation tables; the threshold is chosen on the
      first, and on each of the others to show how much it moves under regeneration.
    """

    max_untaught_accepted: float = 10.0
    validation_seeds: tuple[int, ...] = (0, 1)

    def __post_init__(self):
        if not 0.0 <= float(self.max_untaught_accepted) <= 100.0:
            raise ValueError(f"max_untaught_accepted must be a share in [0, 100] %, got {self.max_untaught_accepted}")
        if not self.validation_seeds:
            raise ValueError("validation_seeds must name at least one seed")


@dataclass(frozen=True)
class RobotKnowledge:
    """The trained parts: ``categoriser`` (chapter 8), ``v4`` (chapter 2), the task network
    ``net`` with its discretiser ``disc`` and the stored ``grasps`` (chapter 9); and how two of
    them were chosen: the reject curve of every validation seed (``reject_curves``, seed ->
    :func:`reject_curve`), the operating point on each (``operating_points``, one row per seed,
    the first used) and V4's silhouettes (``silhouettes``, :func:`v4_silhouettes`)."""

    categoriser: CueCategoriser
    v4: CurvednessClassifier
    net: object
    disc: object
    grasps: pd.DataFrame
    reject_curves: dict = field(default_factory=dict, repr=False)
    operating_points: pd.DataFrame | None = field(default=None, repr=False)
    silhouettes: pd.DataFrame | None = field(default=None, repr=False)


def silhouette_curvedness(mask) -> float:
    """V4's curvedness index (chapter 2) of the outer contour of a candidate's mask (H x W bool)."""
    return float(curvedness_index(outer_contour(np.asarray(mask, dtype=bool))))


def v4_silhouettes(params: CapstoneSceneParams | None = None) -> pd.DataFrame:
    """V4's silhouettes: every catalogue object of the categories ball, box and toilet roll among
    the categoriser's training and validation instances, standing on three spots of the table in
    turn (seeded turn), seen from the two look poses as the episodes see (:func:`recoglib.scenes.capture`:
    the arm's camera, the free camera where it cannot reach); one row
    per silhouette (``object``, ``category``, ``instance``, ``role`` -- ``"train"`` for the training
    instances, ``"test"`` for the validation ones --, ``cell``, ``pose``, ``curvedness``,
    ``shape``). An outline V4 cannot trace (cut by the image border, too small) is left out.
    Cached on disk (``cache_dir("capstone")``)."""
    params = params or CapstoneSceneParams()
    key = {"v4_silhouettes": 1, "params": json.loads(json.dumps(asdict(params), default=list))}
    name = hashlib.sha1(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]

    def build(tmp) -> None:
        _silhouette_rows(params).to_csv(tmp, index=False, float_format="%.17g")

    return cached(cache_dir("capstone") / f"v4_{name}.csv", key, build, sources=[__file__], load=pd.read_csv)


def _silhouette_rows(params: CapstoneSceneParams) -> pd.DataFrame:
    roles = training_objects(params)
    pools = {
        "train": [o for o in roles["train"] if o.category in _V4_TRAIN],
        "test": [o for o in roles["val_single"] + roles["val_integration"] if o.category in _V4_TRAIN],
    }
    rows = []
    for role, objs in pools.items():
        for g0 in range(0, len(objs), 3):
            group = objs[g0 : g0 + 3]
            cells = _V4_CELL_SETS[(g0 // 3) % len(_V4_CELL_SETS)]
            for turn in range(3):
                at = [cells[(k + turn) % 3] for k in range(len(group))]
                g = rng(np.random.SeedSequence([g0, turn, 0 if role == "train" else 1]))
                yaw = tuple(float(g.uniform(0.0, 2.0 * np.pi)) for _ in group)
                places = tuple(Placement(_V4_SPOTS[c], float(np.degrees(y))) for c, y in zip(at, yaw))
                scene = TableScene(tuple(o.spec for o in group), places, 0)
                for p_i in range(2):
                    seen = capture(scene, scene_camera(params, p_i), seed=0, cache_name="capstone")
                    for body, o, cell in zip(seen.bodies, group, at):
                        try:
                            c = silhouette_curvedness(seen.image.mask_of(body))
                        except SegmentationError:
                            continue
                        rows.append(
                            {
                                "object": o.name,
                                "category": o.category,
                                "instance": int(o.instance),
                                "role": role,
                                "cell": int(cell),
                                "pose": p_i + 1,
                                "curvedness": c,
                                "shape": SHAPE_OF[o.category],
                            }
                        )
    return pd.DataFrame(rows)


def v4_learning_curve(silhouettes: pd.DataFrame, sizes, repeats: int = 20, seed: int = 0) -> pd.DataFrame:
    """V4's learning curve: for each number ``n`` of ``sizes``, ``repeats`` seeded draws of ``n``
    training silhouettes (rows of :func:`v4_silhouettes` with ``role == "train"``, at least two
    of each shape, the fewest V4 fits a class on), each fitted and scored on the held-out
    ``"test"`` silhouettes; one row per ``n`` with the mean, lowest and highest share (%) of test
    silhouettes named right."""
    train = silhouettes[silhouettes["role"] == "train"]
    test = silhouettes[silhouettes["role"] == "test"]
    shapes = sorted(set(train["shape"]))
    if train.empty or test.empty:
        raise ValueError("silhouettes must hold 'train' and 'test' rows")
    sizes = [int(n) for n in sizes]
    if any(n < 2 * len(shapes) or n > len(train) for n in sizes):
        raise ValueError(f"sizes must lie in [{2 * len(shapes)}, {len(train)}] (two per shape to all), got {sizes}")
    g = rng(seed)
    rows = []
    for n in sizes:
        acc = []
        for _ in range(int(repeats)):
            first = [int(k) for s in shapes for k in g.choice(np.flatnonzero(train["shape"].to_numpy() == s), 2, False)]
            rest = g.permutation(np.setdiff1d(np.arange(len(train)), first))[: n - len(first)]
            pick = train.iloc[np.concatenate([first, rest]).astype(int)]
            v4 = CurvednessClassifier().fit(pick["curvedness"].to_numpy(), list(pick["shape"]))
            acc.append(100.0 * float(np.mean(v4.predict(test["curvedness"].to_numpy()) == test["shape"].to_numpy())))
        rows.append(
            {"training silhouettes": n, "test right %": np.mean(acc), "lowest %": min(acc), "highest %": max(acc)}
        )
    return pd.DataFrame(rows)


def _histogram_digest(categoriser: CueCategoriser) -> str:
    """A hash of what a categoriser's histograms of a candidate depend on: its cues, its
    descriptors' parameters and the bytes of its vocabularies (not its classifiers)."""
    vocab = [
        {"levels": int(v.levels), "centres": hashlib.sha256(np.ascontiguousarray(v.centres).tobytes()).hexdigest()}
        for v in categoriser.vocabularies
    ]
    return content_digest(list(categoriser.cues), categoriser.descriptors, vocab)


def _scene_validation(
    categoriser: CueCategoriser, params: CapstoneSceneParams, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """Histograms and categories (UNKNOWN for untaught ones) of the candidates of the validation
    tables of ``seed`` matched to their object (:func:`recoglib.scenes.candidates`), from both look
    poses (:func:`recoglib.scenes.capture`). Cached (``cache_dir("capstone")``), keyed by content:
    every look's :func:`recoglib.scenes.scene_key`, the table-top parameters, the categoriser's
    histogram digest (cues, descriptors, vocabularies' bytes), the taught categories, and the
    bytes of the code that segments and describes."""
    tables = validation_scenes(params, seed=seed)
    cams = [scene_camera(params, v) for v in range(2)]
    key = content_digest(
        {
            "capstone_validation": 1,
            "looks": [scene_key(t.scene, cams[v], v) for t in tables for v in range(2)],
            "tabletop": TabletopParams(),
            "histograms": _histogram_digest(categoriser),
            "taught": list(params.taught),
        }
    )
    sources = [__file__, *(m.__file__ for m in (table_scenes, tabletop, bow, categoriser_module, descriptors))]

    def build(tmp) -> None:
        X, y = [], []
        for table in tables:
            for v, cam in enumerate(cams):
                seen = capture(table.scene, cam, seed=v, cache_name="capstone")
                found = candidates(seen, params=TabletopParams(), seed=v)
                at = seen.image.T_world_cam[:3, 3]
                for cand in found.matched:
                    obj = table.objects[cand.object]
                    x, _ = categoriser.histograms(seen.image.rgb, cand.mask, cand.points, at)
                    X.append(x[0])
                    y.append(obj.category if obj.category in params.taught else UNKNOWN)
        np.savez(tmp, X=np.array(X, dtype=float), y=np.array(y, dtype=str))

    def load(path) -> tuple[np.ndarray, np.ndarray]:
        with np.load(path, allow_pickle=False) as z:
            return z["X"], np.array([str(v) for v in z["y"]], dtype=object)

    return cached(cache_dir("capstone") / f"validation_{key}.npz", {"validation": key}, build, sources, load=load)


def reject_curve(categoriser: CueCategoriser, X, y) -> pd.DataFrame:
    """The reject rule's trade-off on validation candidates ``X`` (histograms) of categories ``y``
    (:data:`~recoglib.evaluation.UNKNOWN` for untaught ones): one row per threshold at which an
    answer changes (every candidate's confidence, just above it, and 0), with the share (%) of
    taught candidates accepted (``taught accepted %``), accepted and named right (``taught named
    right %``) and of untaught candidates accepted (``untaught accepted %``). A candidate is
    accepted when its confidence (eq. 1's margin, nats) is at least the threshold."""
    y = np.asarray(y, dtype=object)
    unknown = np.array([str(v) == UNKNOWN for v in y])
    if unknown.all() or not unknown.any():
        raise ValueError("a reject curve needs taught and untaught (UNKNOWN) candidates")
    conf = categoriser.confidence(X)
    best = categoriser.classes_[categoriser.predict_proba(X).argmax(1)]
    right = (best == y) & ~unknown
    ts = np.unique(np.concatenate([[0.0], conf, conf + 1e-9]))
    accept = conf[None, :] >= ts[:, None]
    return pd.DataFrame(
        {
            "threshold (nats)": ts,
            "taught accepted %": 100.0 * accept[:, ~unknown].mean(1),
            "taught named right %": 100.0 * (accept & right[None, :])[:, ~unknown].mean(1),
            "untaught accepted %": 100.0 * accept[:, unknown].mean(1),
        }
    )


def operating_point(curve: pd.DataFrame, max_untaught_accepted: float = 5.0) -> pd.Series:
    """The row of ``curve`` (:func:`reject_curve`) of the lowest threshold at which at most
    ``max_untaught_accepted`` per cent of the untaught candidates are accepted."""
    ok = curve[curve["untaught accepted %"] <= float(max_untaught_accepted) + 1e-12]
    if ok.empty:
        raise ValueError(f"no threshold accepts at most {max_untaught_accepted} % of the untaught candidates")
    return ok.sort_values("threshold (nats)").iloc[0]


def robot_knowledge(params: CapstoneSceneParams | None = None, reject: RejectRule | None = None) -> RobotKnowledge:
    """Train (or load from the caches) everything the robot knows (module docstring)."""
    params = params or CapstoneSceneParams()
    reject = reject or RejectRule()
    roles = training_objects(params)
    categoriser = fit_categoriser(roles["train"], roles["val_single"], roles["val_integration"], roles["unknown"])
    curves, points = {}, []
    for s in reject.validation_seeds:
        X, y = _scene_validation(categoriser, params, seed=int(s))
        curves[int(s)] = reject_curve(categoriser, X, y)
        point = operating_point(curves[int(s)], reject.max_untaught_accepted)
        n_unknown = int(sum(str(v) == UNKNOWN for v in y))
        points.append(
            {"validation seed": int(s), **point.to_dict(), "taught": len(y) - n_unknown, "untaught": n_unknown}
        )
    # The categoriser's own rule (the balanced one of chapter 8) is replaced by the operating point
    # chosen on the curve of the first validation seed.
    categoriser.threshold_ = float(points[0]["threshold (nats)"])
    silhouettes = v4_silhouettes(params)
    train = silhouettes[silhouettes["role"] == "train"]
    v4 = CurvednessClassifier().fit(train["curvedness"].to_numpy(), list(train["shape"]))
    grasps, _ = load_grasps()
    net, disc = selected_network(cases(grasps), seed=0)
    return RobotKnowledge(categoriser, v4, net, disc, grasps, curves, pd.DataFrame(points), silhouettes)
