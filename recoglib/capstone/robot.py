"""What the robot knows before it meets the capstone's table (chapter 10): the parts the three
sources built, trained once, in the capstone's world (:attr:`recoglib.capstone.CapstoneSceneParams.world`,
chapter 8's sensed world: the v2 objects, every training view, validation look and silhouette
look taking its depth by the stereo head on the wood table).

- the integrated 2D-3D categoriser of chapter 8 (:func:`recoglib.cues.fit_categoriser`) with the
  cues and rule of chapter 8's best integration in that world
  (:func:`recoglib.capstone.chapter8_integration`: all four cues by eq. 2's weighted product),
  taught the task network's seven categories (:func:`recoglib.capstone.training_objects`) on views
  taken as chapter 8's sensed world takes them (:func:`recoglib.capstone.categoriser_params`) and,
  beside them, on the candidates of its training objects' own table looks
  (:func:`recoglib.capstone.training_scenes` of :data:`TRAINING_TABLE_SEEDS`, seen from the two
  look poses and segmented as the episodes' looks are, each named by its object's category: a
  deviation from chapter 8, which learns from single objects only, so that the categoriser
  learns from candidates cut out of clutter, as it is used). Its reject threshold
  is then chosen on a curve (:func:`reject_curve`, :func:`operating_point`): on the candidates of
  validation tables (:func:`recoglib.capstone.validation_scenes`, seeds apart from the episodes':
  the validation objects and all ten instances of four categories it is never taught, seen from
  the capstone's two look poses) the share of taught objects accepted and of untaught objects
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

**Stored, as paper-scale work is** (CONTRIBUTING.md, as chapter 8 stores its own first stage):
rendering, segmenting and describing the 46 database objects' views, the validation tables and
V4's silhouettes is beyond a chapter's budget, so ``python -m recoglib.capstone.reproduce --stage
knowledge`` stores them as text in ``data/results`` (:data:`KNOWLEDGE_TABLES`: the categoriser's
vocabularies and every view's word counts, the training and validation tables' candidates'
histograms and categories,
the silhouettes' curvedness; floats ``%.17g``, read back bit for bit). :func:`robot_knowledge`
builds from them the categoriser, reject rule and V4 it would train live -- the same threshold,
fusion weights and answers -- and chapter 10 recomputes a seeded subset (:func:`live_knowledge`)
and checks it against the stored rows.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, field

import numpy as np
import pandas as pd

from recoglib import rng, tabletop
from recoglib import scenes as table_scenes
from recoglib.cache import cached, save_npz
from recoglib.capstone.scene import (
    CapstoneSceneParams,
    capstone_views,
    categoriser_params,
    scene_camera,
    training_objects,
    training_scenes,
    validation_scenes,
)
from recoglib.cues import (
    CueCategoriser,
    Encodings,
    bow,
    descriptors,
    encode_database,
    encodings_from_tables,
    encodings_tables,
    fit_categoriser,
)
from recoglib.cues import categoriser as categoriser_module
from recoglib.cues.categoriser import categoriser_encodings, categoriser_from_encodings
from recoglib.cues.dataset import object_views
from recoglib.evaluation import UNKNOWN, rate_interval
from recoglib.paths import cache_dir
from recoglib.results import load_results_for
from recoglib.scenes import Placement, TableScene, candidates, capture, scene_key
from recoglib.tabletop import TabletopParams
from recoglib.tasknet import cases, load_grasps, selected_network
from recoglib.v4 import CurvednessClassifier, SegmentationError, curvedness_index, outer_contour
from recoglib.validation import finite_array, plain, positive
from recoglib.views import content_digest

__all__ = [
    "KNOWLEDGE_TABLES",
    "TRAINING_TABLE_SEEDS",
    "LIVE_KNOWLEDGE_OBJECTS",
    "SHAPE_OF",
    "RejectRule",
    "RobotKnowledge",
    "operating_point",
    "reject_curve",
    "score_curve",
    "TABLE_CURVE_NAME",
    "TABLE_CURVE_SEEDS",
    "TABLE_CURVE_SIZES",
    "table_look_ablation",
    "table_look_curve",
    "threshold_column",
    "knowledge_params",
    "knowledge_tables",
    "live_knowledge",
    "robot_knowledge",
    "silhouette_curvedness",
    "v4_fitted",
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

#: The stored tables of what the robot knows (``python -m recoglib.capstone.reproduce --stage
#: knowledge``), each with the columns that identify its rows: the categoriser's vocabularies and
#: the word counts of every database view (the form of :func:`recoglib.cues.encodings_tables`,
#: repetition 0), the validation tables' candidates (histogram and category) and V4's silhouettes.
KNOWLEDGE_TABLES = {
    "capstone_vocabularies": ("repetition", "descriptor", "word"),
    "capstone_encodings": ("repetition", "object", "view", "descriptor"),
    "capstone_validation": ("validation seed", "table", "look", "candidate"),
    "capstone_training_looks": ("training seed", "table", "look", "candidate"),
    "capstone_silhouettes": ("object", "cell", "pose"),
}
#: The seeds of the training tables (:func:`recoglib.capstone.training_scenes`) whose looks'
#: candidates join the categoriser's training views.
TRAINING_TABLE_SEEDS = (0, 1, 2)
#: The training-table seeds of the categoriser's learning curve over its table looks
#: (:func:`table_look_curve`): the robot's own (:data:`TRAINING_TABLE_SEEDS`) and six more.
TABLE_CURVE_SEEDS = tuple(range(9))
#: How many of :data:`TABLE_CURVE_SEEDS` (the first ones) each point of the curve learns from.
TABLE_CURVE_SIZES = (0, 1, 2, 3, 6, 9)
#: The stored curve (``python -m recoglib.capstone.reproduce --stage curve``).
TABLE_CURVE_NAME = "capstone_table_curve"
#: The database objects whose views chapter 10 renders, describes and encodes live (a training
#: object and an untaught one) to check them against the stored word counts.
LIVE_KNOWLEDGE_OBJECTS = ("mug_00", "tube_00")


@dataclass(frozen=True)
class RejectRule:
    """How the reject threshold is chosen on the curve (module docstring).

    - ``max_untaught_accepted``: the target, the largest share (%) of untaught validation objects
      the threshold may accept: 10 %, issue 25's target of at least 90 % of the untaught objects
      rejected. (It was 5 %, stricter than that target, when the validation tables held only two
      instances of each untaught category: on the twelve or so untaught candidates of a seed it
      accepts none of them, so the threshold sat at the very top of the untaught confidences and
      rejected about two thirds of the taught objects. They now hold all ten,
      :attr:`recoglib.capstone.CapstoneSceneParams.reject_validation_instances`.)
    - ``validation_seeds``: the seeds of the validation tables; the threshold is chosen on the
      first, and on each of the others to show how much it moves under regeneration
      (:func:`threshold_spread` draws the tables anew on :data:`SPREAD_SEEDS`).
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
    the first used), V4's silhouettes (``silhouettes``, :func:`v4_silhouettes`) and the validation
    candidates the curves are drawn on (``validation``, seed -> ``(X, y)``: histograms and categories)."""

    categoriser: CueCategoriser
    v4: CurvednessClassifier
    net: object
    disc: object
    grasps: pd.DataFrame
    reject_curves: dict = field(default_factory=dict, repr=False)
    operating_points: pd.DataFrame | None = field(default=None, repr=False)
    silhouettes: pd.DataFrame | None = field(default=None, repr=False)
    validation: dict = field(default_factory=dict, repr=False)


def silhouette_curvedness(mask) -> float:
    """V4's curvedness index (chapter 2) of the outer contour of a candidate's mask (H x W bool)."""
    return float(curvedness_index(outer_contour(np.asarray(mask, dtype=bool))))


def measured_curvedness(mask) -> tuple[float, str]:
    """``(curvedness, "")`` of ``mask`` (:func:`silhouette_curvedness`), or ``(NaN, code)`` for an
    outline V4 cannot trace (cut by the image border, too small, empty: the code of the
    :class:`recoglib.v4.SegmentationError`)."""
    try:
        return silhouette_curvedness(mask), ""
    except SegmentationError as err:
        return float("nan"), str(err.code)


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

    return cached(cache_dir("capstone") / f"v4_{name}.csv", key, build, sources=[__file__], load=_read_exact)


def _read_exact(path) -> pd.DataFrame:
    """A table written with ``%.17g`` floats read back to the same floats (pandas' parser rounds
    correctly; ``tests/test_capstone_knowledge.py`` checks it), empty cells as empty strings."""
    return pd.read_csv(path, keep_default_na=False)


def _v4_pools(params: CapstoneSceneParams) -> dict:
    """The primitive-shaped objects of V4's silhouettes by role: ``"train"`` the categoriser's
    training instances, ``"test"`` its validation ones."""
    roles = training_objects(params)
    return {
        "train": [o for o in roles["train"] if o.category in _V4_TRAIN],
        "test": [o for o in roles["val_single"] + roles["val_integration"] if o.category in _V4_TRAIN],
    }


def _v4_tables(params: CapstoneSceneParams, only: tuple[str, int, int] | None = None, roles=("train", "test")):
    """V4's tables (module docstring): for each role of ``roles``, group of three objects (``g0``
    its first object's index in the role's list) and turn, yield ``(role, g0, turn, group, cells,
    scene)`` -- the objects, their spots' indices in :data:`_V4_SPOTS` and the
    :class:`~recoglib.scenes.TableScene`; ``only = (role, g0, turn)`` keeps one."""
    for role, objs in _v4_pools(params).items():
        if role not in roles:
            continue
        for g0 in range(0, len(objs), 3):
            group = objs[g0 : g0 + 3]
            cells = _V4_CELL_SETS[(g0 // 3) % len(_V4_CELL_SETS)]
            for turn in range(3):
                if only is not None and only != (role, g0, turn):
                    continue
                at = [cells[(k + turn) % 3] for k in range(len(group))]
                g = rng(np.random.SeedSequence([g0, turn, 0 if role == "train" else 1]))
                yaw = tuple(float(g.uniform(0.0, 2.0 * np.pi)) for _ in group)
                places = tuple(Placement(_V4_SPOTS[c], float(np.degrees(y))) for c, y in zip(at, yaw))
                yield role, g0, turn, group, at, TableScene(tuple(o.spec for o in group), places, 0)


def _silhouette_rows(params: CapstoneSceneParams, only: tuple[str, int, int] | None = None) -> pd.DataFrame:
    """:func:`v4_silhouettes`' rows; ``only = (role, group, turn)`` keeps one look of one group of
    three objects (``group`` its first object's index in the role's list), as the chapter checks."""
    rows = []
    for role, _, _, group, at, scene in _v4_tables(params, only):
        for p_i in range(2):
            seen = capture(scene, scene_camera(params, p_i), seed=0, cache_name="capstone", table=params.table)
            for body, o, cell in zip(seen.bodies, group, at):
                c, failed = measured_curvedness(seen.image.mask_of(body))
                if failed:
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


def v4_fitted(silhouettes: pd.DataFrame) -> CurvednessClassifier:
    """V4 fitted as the robot fits it (:func:`recoglib.capstone.robot_knowledge`): on every
    ``"train"`` row of ``silhouettes`` (:func:`recoglib.capstone.v4_silhouettes`)."""
    train = silhouettes[silhouettes["role"] == "train"]
    if train.empty:
        raise ValueError("silhouettes must hold 'train' rows")
    return CurvednessClassifier().fit(train["curvedness"].to_numpy(), list(train["shape"]))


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


def _sparse_floats(x: np.ndarray) -> str:
    """A histogram as ``"index:value"`` pairs of its non-zero bins, each value ``%.17g`` (exact)."""
    return " ".join(f"{i}:{x[i]:.17g}" for i in np.flatnonzero(x))


def _dense_floats(text: str, n: int) -> np.ndarray:
    """The histogram of :func:`_sparse_floats` (``n`` bins), the same floats bit for bit."""
    out = np.zeros(n)
    for pair in str(text).split():
        i, v = pair.split(":")
        if not 0 <= int(i) < n:
            raise ValueError(f"histogram bin {i} outside [0, {n})")
        out[int(i)] = float(v)
    return out


def validation_looks(params: CapstoneSceneParams, seed: int = 0, tables=None):
    """Every look at the validation tables of ``seed`` (those numbered in ``tables``, all by
    default): ``(table index, table, pose, look, candidates)`` for each table and both look poses,
    the look taken by :func:`recoglib.scenes.capture` (cached, look seed the pose) and segmented
    and matched by :func:`recoglib.scenes.candidates` as in step 1 of the episodes."""
    yield from _table_looks(validation_scenes(params, seed=seed), params, tables)


def training_looks(params: CapstoneSceneParams, seed: int = 0, tables=None):
    """Every look at the training tables of ``seed`` (:func:`recoglib.capstone.training_scenes`),
    as :func:`validation_looks` takes them."""
    yield from _table_looks(training_scenes(params, seed=seed), params, tables)


def _table_looks(scenes, params: CapstoneSceneParams, tables):
    cams = [scene_camera(params, v) for v in range(2)]
    for t_i, table in enumerate(scenes):
        if tables is not None and t_i not in tables:
            continue
        for v, cam in enumerate(cams):
            seen = capture(table.scene, cam, seed=v, cache_name="capstone", table=params.table)
            yield t_i, table, v, seen, candidates(seen, params=TabletopParams(), seed=v)


def _validation_rows(
    categoriser: CueCategoriser, params: CapstoneSceneParams, seed: int = 0, tables=None
) -> pd.DataFrame:
    """The candidates of the validation tables of ``seed`` (of those numbered in ``tables``, all by
    default) matched to their object (:func:`recoglib.scenes.candidates`), from both look poses
    (:func:`recoglib.scenes.capture`): one row per candidate (``validation seed``, ``table``,
    ``look``, ``candidate`` -- its index among the look's matched candidates --, ``object``,
    ``category`` -- :data:`~recoglib.evaluation.UNKNOWN` for an untaught one -- and ``histogram``,
    the categoriser's bags of words as :func:`_sparse_floats`)."""
    return _look_rows(categoriser, validation_looks(params, seed, tables), params, "validation seed", seed)


def _training_rows(categoriser: CueCategoriser, params: CapstoneSceneParams, seed: int = 0, tables=None):
    """The candidates of the training tables of ``seed`` (:func:`training_looks`), as
    :func:`_validation_rows` gives the validation tables' (``training seed`` for ``validation seed``)."""
    return _look_rows(categoriser, training_looks(params, seed, tables), params, "training seed", seed)


def _look_rows(categoriser: CueCategoriser, looks, params: CapstoneSceneParams, seed_column: str, seed: int):
    rows = []
    for t_i, table, v, seen, found in looks:
        at = seen.image.T_world_cam[:3, 3]
        for c_i, cand in enumerate(found.matched):
            obj = table.objects[cand.object]
            x, _ = categoriser.histograms(seen.image.rgb, cand.mask, cand.points, at)
            rows.append(
                {
                    seed_column: int(seed),
                    "table": t_i,
                    "look": v,
                    "candidate": c_i,
                    "object": obj.name,
                    "category": obj.category if obj.category in params.taught else UNKNOWN,
                    "histogram": _sparse_floats(x[0]),
                }
            )
    return pd.DataFrame(rows)


def _training_arrays(rows: pd.DataFrame, n_features: int) -> tuple[np.ndarray, np.ndarray]:
    """``(X, y)`` of :func:`_training_rows`' rows of every training seed, in seed, table, look and
    candidate order: the categoriser's extra training rows."""
    parts = [_validation_arrays(g, n_features) for _, g in rows.groupby("training seed", sort=True)]
    return np.vstack([X for X, _ in parts]), np.concatenate([y for _, y in parts])


def _validation_arrays(rows: pd.DataFrame, n_features: int) -> tuple[np.ndarray, np.ndarray]:
    """``(X, y)`` of :func:`_validation_rows`' rows, in table, look and candidate order."""
    rows = rows.sort_values(["table", "look", "candidate"])
    X = np.array([_dense_floats(h, n_features) for h in rows["histogram"]], dtype=float).reshape(len(rows), n_features)
    return X, np.array([str(v) for v in rows["category"]], dtype=object)


def _scene_validation(
    categoriser: CueCategoriser, params: CapstoneSceneParams, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """Histograms and categories (UNKNOWN for untaught ones) of :func:`_validation_rows`. Cached
    (``cache_dir("capstone")``), keyed by content: every look's :func:`recoglib.scenes.scene_key`,
    the table-top parameters, the categoriser's histogram digest (cues, descriptors, vocabularies'
    bytes), the taught categories, and the bytes of the code that segments and describes."""
    tables = validation_scenes(params, seed=seed)
    cams = [scene_camera(params, v) for v in range(2)]
    key = content_digest(
        {
            "capstone_validation": 1,
            "looks": [scene_key(t.scene, cams[v], v, table=params.table) for t in tables for v in range(2)],
            "tabletop": TabletopParams(),
            "histograms": _histogram_digest(categoriser),
            "taught": list(params.taught),
        }
    )
    sources = [__file__, *(m.__file__ for m in (table_scenes, tabletop, bow, categoriser_module, descriptors))]
    n_features = sum(v.length for v in categoriser.vocabularies)

    def build(tmp) -> None:
        X, y = _validation_arrays(_validation_rows(categoriser, params, seed), n_features)
        save_npz(tmp, {"X": X, "y": np.array(y, dtype=str)}, compress=False)

    def load(path) -> tuple[np.ndarray, np.ndarray]:
        with np.load(path, allow_pickle=False) as z:
            return z["X"], np.array([str(v) for v in z["y"]], dtype=object)

    return cached(cache_dir("capstone") / f"validation_{key}.npz", {"validation": key}, build, sources, load=load)


def score_curve(score, best, y, unit: str = "nats", floor: float = -np.inf, step: float = 1e-9) -> pd.DataFrame:
    """The trade-off of a reject rule that accepts a candidate when its ``score`` (higher: surer)
    is at least a threshold and then names it ``best``, on candidates of categories ``y``
    (:data:`~recoglib.evaluation.UNKNOWN` for untaught ones): one row per threshold at which an
    answer changes (``floor``, every score and the score plus ``step``), with the share (%) of
    taught candidates accepted (``taught accepted %``), accepted and named right (``taught named
    right %``) and of untaught candidates accepted (``untaught accepted %``). The threshold's
    column is ``threshold (<unit>)``; :func:`operating_point` reads any such curve."""
    score = finite_array("score", score, ndim=1)
    best = np.asarray(best, dtype=object)
    y = np.asarray(y, dtype=object)
    if best.shape != score.shape or y.shape != score.shape:
        raise ValueError(
            f"score, best and y must be one value per candidate, got shapes {score.shape}, {best.shape}, {y.shape}"
        )
    if isinstance(floor, (bool, np.bool_)) or not isinstance(floor, (int, float, np.integer, np.floating)):
        raise ValueError(f"floor must be a number below every score (-inf allowed), got {plain(floor)!r}")
    if math.isnan(float(floor)) or float(floor) == np.inf:
        raise ValueError(f"floor must be a number below every score (-inf allowed), got {float(floor)}")
    step = positive("step", step)
    unknown = np.array([str(v) == UNKNOWN for v in y])
    if unknown.all() or not unknown.any():
        raise ValueError("a reject curve needs taught and untaught (UNKNOWN) candidates")
    right = (best == y) & ~unknown
    ts = np.unique(np.concatenate([[float(floor)], score, score + float(step)]))
    accept = score[None, :] >= ts[:, None]
    return pd.DataFrame(
        {
            f"threshold ({unit})": ts,
            "taught accepted %": 100.0 * accept[:, ~unknown].mean(1),
            "taught named right %": 100.0 * (accept & right[None, :])[:, ~unknown].mean(1),
            "untaught accepted %": 100.0 * accept[:, unknown].mean(1),
        }
    )


def reject_curve(categoriser: CueCategoriser, X, y) -> pd.DataFrame:
    """The reject rule's trade-off on validation candidates ``X`` (histograms) of categories ``y``
    (:data:`~recoglib.evaluation.UNKNOWN` for untaught ones): :func:`score_curve` of the
    categoriser's confidence (eq. 1's margin, nats; thresholds from 0) with its best category. A
    candidate is accepted when its confidence is at least the threshold."""
    conf = categoriser.confidence(X)
    best = categoriser.classes_[categoriser.predict_proba(X).argmax(1)]
    return score_curve(conf, best, y, unit="nats", floor=0.0)


def operating_point(curve: pd.DataFrame, max_untaught_accepted: float = 5.0) -> pd.Series:
    """The row of ``curve`` (:func:`reject_curve`, :func:`score_curve`) of the lowest threshold at
    which at most ``max_untaught_accepted`` per cent of the untaught candidates are accepted."""
    column = threshold_column(curve)
    ok = curve[curve["untaught accepted %"] <= float(max_untaught_accepted) + 1e-12]
    if ok.empty:
        raise ValueError(f"no threshold accepts at most {max_untaught_accepted} % of the untaught candidates")
    return ok.sort_values(column).iloc[0]


#: The validation seeds whose operating points show how far the threshold moves when the validation
#: tables are drawn anew (:func:`threshold_spread`): the robot's two and four more.
SPREAD_SEEDS = tuple(range(6))
#: The stored spread (``python -m recoglib.capstone.reproduce --stage spread``).
SPREAD_NAME = "capstone_threshold_spread"


def threshold_spread(
    knowledge: RobotKnowledge,
    params: CapstoneSceneParams | None = None,
    reject: RejectRule | None = None,
    seeds=SPREAD_SEEDS,
) -> pd.DataFrame:
    """How far the reject rule's operating point moves when the validation tables are drawn anew.
    For each of ``seeds``, the validation tables of that seed (:func:`validation_scenes`: the same
    objects, placed anew) are scored by the robot's categoriser; one row per seed (``validation``:
    ``"seed 0"``, ...) and, for two seeds or more, one for their candidates pooled (``"all
    seeds"``) gives the operating point the rule chooses on them (:func:`operating_point` at
    ``reject.max_untaught_accepted``: the threshold, the shares of taught candidates accepted and
    named right and of untaught ones accepted; ``taught``, ``untaught``) and, at the robot's own
    threshold (``knowledge.categoriser.threshold_``, chosen on the first seed of ``knowledge``),
    the shares of taught candidates named right (eq. 1's margin at least the threshold and the best
    category right) and of untaught candidates accepted, with their count (``at the robot's
    threshold: taught named right %``, ``... untaught accepted``, ``... untaught accepted %``).
    A seed of ``knowledge.validation`` is read from it (the stored candidates); any other is
    rendered, segmented and described (:func:`_scene_validation`, cached); the operating points are
    :func:`robot_knowledge`'s own computation of them."""
    if not isinstance(knowledge, RobotKnowledge) or not knowledge.validation:
        raise ValueError("knowledge must be a RobotKnowledge with its validation candidates (robot_knowledge)")
    params = params or CapstoneSceneParams()
    reject = reject or RejectRule()
    seeds = [int(s) for s in seeds]
    if not seeds or len(set(seeds)) != len(seeds) or min(seeds) < 0:
        raise ValueError(f"seeds must be distinct validation seeds (ints >= 0), got {seeds}")
    cat = knowledge.categoriser
    groups = {}
    for s in seeds:
        X, y = knowledge.validation[s] if s in knowledge.validation else _scene_validation(cat, params, seed=s)
        groups[f"seed {s}"] = (np.asarray(X), np.asarray([str(v) for v in y], dtype=object))
    if len(seeds) > 1:
        groups["all seeds"] = (
            np.vstack([X for X, _ in groups.values()]),
            np.concatenate([y for _, y in groups.values()]),
        )
    _, points = _operating_points(cat, dict(enumerate(groups.values())), reject)
    rows = []
    for name, (X, y), point in zip(groups, groups.values(), points, strict=True):
        unknown = y == UNKNOWN
        accept = cat.confidence(X) >= cat.threshold_
        named = accept & (cat.classes_[cat.predict_proba(X).argmax(1)] == y)
        point.pop("validation seed")
        rows.append(
            {
                "validation": name,
                **point,
                "at the robot's threshold: taught named right %": 100.0 * float(np.mean(named[~unknown])),
                "at the robot's threshold: untaught accepted": int(np.count_nonzero(accept[unknown])),
                "at the robot's threshold: untaught accepted %": 100.0 * float(np.mean(accept[unknown])),
            }
        )
    return pd.DataFrame(rows)


def untaught_accepted(knowledge: RobotKnowledge, level: float = 0.95) -> pd.DataFrame:
    """How far the validation tables vouch for the operating point: for each validation seed of
    ``knowledge`` and for all of them pooled (``validation``: ``"seed 0"``, ..., ``"all seeds"``),
    the ``untaught candidates``, how many of them the robot's threshold accepts (``accepted``: eq.
    1's margin at least ``knowledge.categoriser.threshold_``, chosen on the first seed), the rate
    (``accepted %``) and its exact interval at ``level`` (``low %``, ``high %``:
    :func:`recoglib.evaluation.rate_interval`)."""
    if not isinstance(knowledge, RobotKnowledge) or not knowledge.validation:
        raise ValueError("knowledge must be a RobotKnowledge with its validation candidates (robot_knowledge)")
    # the counts at the robot's threshold are threshold_spread's, on the knowledge's own seeds
    spread = threshold_spread(knowledge, seeds=sorted(knowledge.validation))
    counts = list(
        spread[["validation", "untaught", "at the robot's threshold: untaught accepted"]].itertuples(index=False)
    )
    if len(counts) == 1:  # one seed: its rows are all the seeds'
        counts.append(("all seeds", *counts[0][1:]))
    rows = []
    for name, n, k in counts:
        low, high = rate_interval(k, n, level)
        row = {"validation": name, "untaught candidates": n, "accepted": k, "accepted %": 100.0 * k / n}
        rows.append({**row, "low %": low, "high %": high})
    return pd.DataFrame(rows)


def threshold_column(curve: pd.DataFrame) -> str:
    """The name of the threshold's column of a :func:`score_curve` (``threshold (<unit>)``)."""
    names = [c for c in curve.columns if str(c).startswith("threshold (")]
    if len(names) != 1:
        raise ValueError(f"curve must have one 'threshold (<unit>)' column, got columns {list(curve.columns)}")
    return names[0]


def knowledge_params(params: CapstoneSceneParams | None = None, reject: RejectRule | None = None) -> dict:
    """What the stored knowledge tables depend on, as their manifests record it: the scene
    parameters (which objects play which role; not ``outline``, V4's colour cut in the scene
    looks, since V4 is fitted on the simulator's silhouettes and the validation candidates keep
    the depth masks), the categoriser's parameters and the validation seeds."""
    params = params or CapstoneSceneParams()
    reject = reject or RejectRule()
    scene = asdict(params)
    scene.pop("outline")
    out = {
        "scene": scene,
        "categoriser": asdict(categoriser_params(params)),
        "validation_seeds": [int(s) for s in reject.validation_seeds],
        "training_table_seeds": [int(s) for s in TRAINING_TABLE_SEEDS],
    }
    return json.loads(json.dumps(out, default=repr))


def knowledge_tables(params: CapstoneSceneParams | None = None, reject: RejectRule | None = None) -> dict:
    """The tables of :data:`KNOWLEDGE_TABLES`, computed live (what ``python -m
    recoglib.capstone.reproduce --stage knowledge`` stores): the categoriser's first stage
    (:func:`recoglib.cues.categoriser.categoriser_encodings`: vocabularies and every database
    view's word counts), the candidates of the validation tables of every validation seed
    (histograms as ``%.17g`` text, categories) and V4's silhouettes (:func:`v4_silhouettes`,
    curvedness ``%.17g``)."""
    params = params or CapstoneSceneParams()
    reject = reject or RejectRule()
    groups = _categoriser_groups(params)
    cat_params = categoriser_params(params)
    enc = categoriser_encodings(*groups, params=cat_params)
    counts, vocabularies = encodings_tables(enc)
    categoriser = categoriser_from_encodings(enc, *groups, params=cat_params)
    validation = pd.concat(
        [_validation_rows(categoriser, params, int(s)) for s in reject.validation_seeds], ignore_index=True
    )
    training = pd.concat([_training_rows(categoriser, params, int(s)) for s in TRAINING_TABLE_SEEDS], ignore_index=True)
    silhouettes = v4_silhouettes(params)
    silhouettes = silhouettes.assign(curvedness=[f"{c:.17g}" for c in silhouettes["curvedness"]])
    return {
        "capstone_vocabularies": vocabularies,
        "capstone_encodings": counts,
        "capstone_validation": validation,
        "capstone_training_looks": training,
        "capstone_silhouettes": silhouettes,
    }


def _stored_tables(params: CapstoneSceneParams, reject: RejectRule, required: bool) -> dict | None:
    """The stored knowledge tables (each checked against its manifest, floats read back exactly),
    or None when one is missing or was stored for other parameters (an error then if ``required``:
    :func:`recoglib.results.load_results_for`)."""
    command = "python -m recoglib.capstone.reproduce --stage knowledge"
    return load_results_for(KNOWLEDGE_TABLES, knowledge_params(params, reject), command, required)


def live_knowledge(knowledge: RobotKnowledge, params: CapstoneSceneParams | None = None) -> dict:
    """A seeded subset of :func:`knowledge_tables` computed live, to be checked against the stored
    rows (:func:`recoglib.results.assert_matches_stored` with the keys of :data:`KNOWLEDGE_TABLES`):
    the word counts of the views of :data:`LIVE_KNOWLEDGE_OBJECTS` (rendered, segmented and
    described now, encoded with ``knowledge``'s vocabularies), the candidates of the first
    validation table of the first validation seed (``knowledge.operating_points``' first row) and
    the silhouettes of one look of V4's first group of training objects."""
    params = params or CapstoneSceneParams()
    roles = training_objects(params)
    by_name = {o.name: o for objs in roles.values() for o in objs}
    missing = [n for n in LIVE_KNOWLEDGE_OBJECTS if n not in by_name]
    if missing:
        raise ValueError(f"LIVE_KNOWLEDGE_OBJECTS {missing} are not objects of the categoriser's roles")
    cat = knowledge.categoriser
    vocabs = dict(zip(cat.cues, cat.vocabularies))
    views = capstone_views(params)
    database = {n: object_views(by_name[n], views) for n in LIVE_KNOWLEDGE_OBJECTS}
    counts, _ = encodings_tables(encode_database(database, vocabs, 0))
    seed = int(knowledge.operating_points["validation seed"].iloc[0])
    silhouettes = _silhouette_rows(params, only=("train", 0, 0))
    return {
        "capstone_encodings": counts,
        "capstone_validation": _validation_rows(cat, params, seed, tables=(0,)),
        "capstone_training_looks": _training_rows(cat, params, TRAINING_TABLE_SEEDS[0], tables=(0,)),
        "capstone_silhouettes": silhouettes,
    }


def _categoriser_groups(params: CapstoneSceneParams) -> tuple[list, list, list, list]:
    """The categoriser's objects in :func:`recoglib.cues.fit_categoriser`'s order of roles:
    train, val_single, val_integration, unknown (:func:`recoglib.capstone.training_objects`)."""
    roles = training_objects(params)
    return roles["train"], roles["val_single"], roles["val_integration"], roles["unknown"]


def _stored_encodings(tables: dict, groups) -> Encodings:
    """The categoriser's first stage (:class:`recoglib.cues.Encodings`) read back from the stored
    knowledge ``tables`` for the objects of ``groups``."""
    objects = [o for objs in groups for o in objs]
    return encodings_from_tables(tables["capstone_encodings"], tables["capstone_vocabularies"], objects)


def table_look_ablation(
    knowledge: RobotKnowledge, params: CapstoneSceneParams | None = None, reject: RejectRule | None = None
) -> pd.DataFrame:
    """What the training tables' looks give the categoriser: the operating point of every
    validation seed for the categoriser fitted on the database views alone and for ``knowledge``'s
    (the views and the training tables' candidates), from the stored tables. One row per
    ``training`` (``"database views"``, ``"views and table looks"``) and ``validation seed``: the
    operating point's columns (:func:`operating_point`) and ``best category right %`` of the taught
    candidates."""
    params = params or CapstoneSceneParams()
    reject = reject or RejectRule()
    groups = _categoriser_groups(params)
    enc = _stored_encodings(_stored_tables(params, reject, required=True), groups)
    alone = categoriser_from_encodings(enc, *groups, params=categoriser_params(params))
    rows = []
    for name, cat in (("database views", alone), ("views and table looks", knowledge.categoriser)):
        _, points = _operating_points(cat, knowledge.validation, reject)
        for point in points:
            right = _best_right(cat, *knowledge.validation[int(point["validation seed"])])
            rows.append({"training": name, **point, "best category right %": right})
    return pd.DataFrame(rows)


def table_look_curve(
    knowledge: RobotKnowledge,
    params: CapstoneSceneParams | None = None,
    reject: RejectRule | None = None,
    sizes=TABLE_CURVE_SIZES,
) -> pd.DataFrame:
    """The categoriser's learning curve over its training tables: for each ``n`` of ``sizes``, the
    categoriser fitted (from the stored first stage, as :func:`robot_knowledge` fits it) on the
    database views and the candidates of the training tables of the first ``n`` seeds of
    :data:`TABLE_CURVE_SEEDS`, scored on every validation seed at its own operating point. ``n =
    0`` is the database views alone (:func:`table_look_ablation`'s first rows), ``n =
    len(TRAINING_TABLE_SEEDS)`` the robot's own categoriser. The candidates of the robot's own
    training seeds are read from the stored ``capstone_training_looks``; those of the other
    seeds are computed (:func:`training_looks`: rendered, segmented and described, cached).

    One row per ``n`` and validation seed: ``training tables`` (``n``), ``table-look candidates``
    (learnt from), ``validation seed``, the operating point's columns (:func:`operating_point`,
    ``taught``, ``untaught``) and ``best category right %`` of the taught validation candidates."""
    params = params or CapstoneSceneParams()
    reject = reject or RejectRule()
    sizes = [int(n) for n in sizes]
    if not sizes or any(n < 0 or n > len(TABLE_CURVE_SEEDS) for n in sizes):
        raise ValueError(f"sizes must be numbers of seeds in 0..{len(TABLE_CURVE_SEEDS)}, got {sizes}")
    groups = _categoriser_groups(params)
    tables = _stored_tables(params, reject, required=True)
    enc = _stored_encodings(tables, groups)
    n_features = sum(enc.vocabularies[c].length for c in categoriser_params(params).cues)
    stored = tables["capstone_training_looks"]
    looks = {}
    for s in TABLE_CURVE_SEEDS[: max(sizes)]:
        if s in TRAINING_TABLE_SEEDS:
            looks[s] = stored[stored["training seed"] == s]
        else:
            looks[s] = _training_rows(knowledge.categoriser, params, int(s))
    rows = []
    for n in sizes:
        chosen = [looks[s] for s in TABLE_CURVE_SEEDS[:n]]
        extra = _training_arrays(pd.concat(chosen, ignore_index=True), n_features) if n else None
        cat = categoriser_from_encodings(enc, *groups, params=categoriser_params(params), extra_train=extra)
        _, points = _operating_points(cat, knowledge.validation, reject)
        for point in points:
            rows.append(
                {
                    "training tables": n,
                    "table-look candidates": 0 if extra is None else len(extra[1]),
                    **point,
                    "best category right %": _best_right(cat, *knowledge.validation[int(point["validation seed"])]),
                }
            )
    return pd.DataFrame(rows)


def _best_right(categoriser: CueCategoriser, X, y) -> float:
    """The share (%) of the taught candidates among ``(X, y)`` whose best category is right."""
    taught = np.array([str(v) != UNKNOWN for v in y])
    best = categoriser.classes_[categoriser.predict_proba(X).argmax(1)]
    return 100 * float(np.mean(best[taught] == np.asarray(y)[taught]))


def _operating_points(categoriser: CueCategoriser, validation: dict, reject: RejectRule) -> tuple[dict, list]:
    """The reject curve and operating point of every validation seed (``seed -> (X, y)``)."""
    curves, points = {}, []
    for s, (X, y) in validation.items():
        curves[int(s)] = reject_curve(categoriser, X, y)
        point = operating_point(curves[int(s)], reject.max_untaught_accepted)
        n_unknown = int(sum(str(v) == UNKNOWN for v in y))
        points.append(
            {"validation seed": int(s), **point.to_dict(), "taught": len(y) - n_unknown, "untaught": n_unknown}
        )
    return curves, points


def robot_knowledge(
    params: CapstoneSceneParams | None = None, reject: RejectRule | None = None, stored: bool | None = None
) -> RobotKnowledge:
    """Everything the robot knows (module docstring), built from the stored tables of
    :data:`KNOWLEDGE_TABLES` (``stored=True``; ``None``, the default: when they are stored for
    these parameters, :func:`knowledge_params`) or trained live from the rendered views
    (``stored=False``, or ``None`` without them; the caches hold what it computes). The two are
    bit for bit the same: the stored word counts give the live histograms' floats, the stored
    histograms and curvedness indices are exact (``%.17g``)."""
    params = params or CapstoneSceneParams()
    reject = reject or RejectRule()
    if stored not in (None, True, False):
        raise ValueError(f"stored must be True, False or None, got {stored!r}")
    groups = _categoriser_groups(params)
    tables = None if stored is False else _stored_tables(params, reject, required=stored is True)
    if tables is None:
        # the histograms of the training tables' candidates need only the vocabularies, which the
        # database views alone fit; the categoriser is then fitted on both
        database_only = fit_categoriser(*groups, params=categoriser_params(params))
        n_features = sum(v.length for v in database_only.vocabularies)
        looks = pd.concat([_training_rows(database_only, params, int(s)) for s in TRAINING_TABLE_SEEDS])
        extra = _training_arrays(looks, n_features)
        categoriser = fit_categoriser(*groups, params=categoriser_params(params), extra_train=extra)
        validation = {int(s): _scene_validation(categoriser, params, seed=int(s)) for s in reject.validation_seeds}
        silhouettes = v4_silhouettes(params)
    else:
        enc = _stored_encodings(tables, groups)
        n_features = sum(enc.vocabularies[c].length for c in categoriser_params(params).cues)
        extra = _training_arrays(tables["capstone_training_looks"], n_features)
        categoriser = categoriser_from_encodings(enc, *groups, params=categoriser_params(params), extra_train=extra)
        rows = tables["capstone_validation"]
        validation = {
            int(s): _validation_arrays(rows[rows["validation seed"] == int(s)], n_features)
            for s in reject.validation_seeds
        }
        silhouettes = tables["capstone_silhouettes"]
    curves, points = _operating_points(categoriser, validation, reject)
    # The categoriser's own rule (the balanced one of chapter 8) is replaced by the operating point
    # chosen on the curve of the first validation seed.
    categoriser.threshold_ = float(points[0]["threshold (nats)"])
    v4 = v4_fitted(silhouettes)
    grasps, _ = load_grasps()
    net, disc = selected_network(cases(grasps), seed=0)
    return RobotKnowledge(categoriser, v4, net, disc, grasps, curves, pd.DataFrame(points), silhouettes, validation)
