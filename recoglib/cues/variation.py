"""How much the instances of a category vary, against how much the categories differ (issue 24).

For an object world (:class:`recoglib.sim.ObjectWorld`) and a small seeded subset of chapter 8's
database (``instances`` instances of each of the 14 categories, the views ``views`` of
:mod:`recoglib.cues.dataset`, segmented as the database is), every view is described by a global
bag of words per descriptor: its local descriptors (opponentSIFT for colour and texture, FPFH for
shape, by default; any of :data:`recoglib.cues.DESCRIPTORS`) assigned to a vocabulary of
``n_words`` words fitted (seeded k-means, :class:`recoglib.cues.Vocabulary`) on the subset's own
descriptors, one histogram per view (pyramid level 0). Between two views the distance is the
chi-square distance of their histograms (:func:`recoglib.cues.chi_square_distance`), the
chapter's kernel distance. Per category ``c``:

.. math::

    r_c = \\frac{\\operatorname{mean}\\{d(a, b) : a, b \\in c,\\ \\text{different objects}\\}}
               {\\operatorname{mean}\\{d(a, b) : a \\in c,\\ b \\notin c\\}}

(:func:`variation_ratios`, :func:`distance_ratios`): the mean within-category distance (views of different instances, so
a view's own object does not count) over the mean distance to the other categories' views. A
ratio near 1 means the descriptor sees instances of the category as no closer to each other than
to other categories; a small ratio, a category whose instances look alike. Real categories have
ratios between: instances differ, yet less than categories do.

:func:`transfer_accuracy` is the held-out test in small: nearest class mean (chi-square, the
descriptors' distances summed) trained on one world's instances and tested on other instances of
that world and on the held-out generator family.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from recoglib.cues.bow import Vocabulary
from recoglib.cues.catalogue import CUE_CATEGORIES, CueObject, cue_objects
from recoglib.cues.dataset import DESCRIPTORS, ViewParams, view_segmentation
from recoglib.cues.descriptors import DescriptorError, LocalDescriptors, dense_sift, fpfh, hog, opponent_sift
from recoglib.cues.kernels import chi_square_distance
from recoglib.sim.appearance import WORLDS, ObjectWorld
from recoglib.validation import count

__all__ = [
    "VariationParams",
    "distance_ratios",
    "transfer_accuracy",
    "variation_ratios",
    "variation_table",
    "view_histograms",
]


@dataclass(frozen=True)
class VariationParams:
    """The subset and the descriptors of the measurement.

    - ``instances``: instances per category (the first ones of the catalogue, 1-10; the ratios need 2).
    - ``views``: the view indices of each object (of the database's 16).
    - ``descriptors``: which of :data:`recoglib.cues.DESCRIPTORS`.
    - ``n_words``: words of each descriptor's vocabulary.
    - ``seed``: the vocabularies' k-means seed.
    """

    instances: int = 3
    views: tuple[int, ...] = (2, 10)
    descriptors: tuple[str, ...] = ("opponentSIFT", "FPFH")
    n_words: int = 32
    seed: int = 0

    def __post_init__(self) -> None:
        count("instances", self.instances, minimum=1, maximum=10)
        views = tuple(self.views)
        if not views or len(set(views)) != len(views):
            raise ValueError(f"views must be distinct view indices, got {self.views!r}")
        for v in views:
            count("view index", v, minimum=0, maximum=15)
        object.__setattr__(self, "views", views)
        descs = tuple(self.descriptors)
        if not descs or any(d not in DESCRIPTORS for d in descs):
            raise ValueError(f"descriptors must be among {list(DESCRIPTORS)}, got {self.descriptors!r}")
        object.__setattr__(self, "descriptors", descs)
        count("n_words", self.n_words, minimum=2, maximum=1000)
        count("seed", self.seed, minimum=0)


_FNS = {"SIFT": dense_sift, "opponentSIFT": opponent_sift, "HoG": hog}


def _local(obj: CueObject, k: int, descriptors, view_params: ViewParams) -> dict[str, LocalDescriptors | None]:
    """The local descriptors of view ``k`` of ``obj`` (None where the view gives none)."""
    view, seg, _truth, _quality = view_segmentation(obj, k, view_params)
    out: dict[str, LocalDescriptors | None] = {}
    img = view.camera_image()
    for name in descriptors:
        desc = None
        if not seg.empty:
            try:
                if name == "FPFH":
                    desc = fpfh(seg.points, img.T_world_cam[:3, 3], view_params.descriptors)
                else:
                    desc = _FNS[name](img.rgb, seg.mask, view_params.descriptors)
            except DescriptorError:
                desc = None
        out[name] = desc if desc is not None and len(desc) else None
    return out


def _objects(world: ObjectWorld | str, instances: int, first: int = 0) -> list[CueObject]:
    return [o for o in cue_objects(world, min(10, first + instances)) if o.instance >= first]


def view_histograms(
    world: ObjectWorld | str,
    params: VariationParams = VariationParams(),
    view_params: ViewParams | None = None,
    vocabularies: dict[str, Vocabulary] | None = None,
    first_instance: int = 0,
) -> tuple[dict[str, np.ndarray], pd.DataFrame, dict[str, Vocabulary]]:
    """Per descriptor, the bag-of-words histogram of every view of the subset of ``world``.

    Returns ``(histograms, rows, vocabularies)``: descriptor -> (n_views x n_words) array;
    a table of the views (``object``, ``category``, ``instance``, ``view``, and per descriptor
    whether it was computed: a view without it has a row of NaN); the vocabularies, fitted on the
    subset unless given. ``first_instance``: the subset's first instance number; ``view_params``:
    the database's :class:`~recoglib.cues.ViewParams` when None.
    """
    world = world if isinstance(world, ObjectWorld) else ObjectWorld(world)
    view_params = view_params or ViewParams()
    if not isinstance(params, VariationParams):
        raise ValueError(f"params must be a VariationParams, got {type(params).__name__}")
    objs = _objects(world, params.instances, count("first_instance", first_instance, minimum=0, maximum=8))
    rows, local = [], []
    for obj in objs:
        for k in params.views:
            d = _local(obj, k, params.descriptors, view_params)
            local.append(d)
            rows.append({"object": obj.name, "category": obj.category, "instance": obj.instance, "view": k})
    vocabularies = dict(vocabularies or {})
    hists = {}
    for name in params.descriptors:
        if name not in vocabularies:
            vocabularies[name] = Vocabulary.fit(
                [d[name] for d in local if d[name] is not None], params.n_words, seed=params.seed
            )
        voc = vocabularies[name]
        hists[name] = np.array(
            [voc.encode(d[name]) if d[name] is not None else np.full(voc.length, np.nan) for d in local]
        )
        for r, d in zip(rows, local):
            r[name] = d[name] is not None
    return hists, pd.DataFrame(rows), vocabularies


def distance_ratios(histograms, categories, objects, order=CUE_CATEGORIES) -> pd.DataFrame:
    """Per category of ``order``: the mean within-category chi-square distance (views of different
    objects), the mean between-category distance and their ratio :math:`r_c` (module docstring).

    ``histograms`` (n x bins, rows summing to one; a row with NaN, a view without the descriptor,
    is left out), ``categories`` and ``objects`` (n labels each). A category with fewer than two
    objects has no within distance (NaN).
    """
    h = np.asarray(histograms, dtype=float)
    cats, objs = np.asarray(categories), np.asarray(objects)
    if h.ndim != 2 or len(cats) != len(h) or len(objs) != len(h):
        raise ValueError(
            f"histograms must be n x bins with n categories and objects, got {h.shape}, {len(cats)} and {len(objs)}"
        )
    ok = ~np.isnan(h).any(axis=1)
    D = chi_square_distance(h[ok])
    cats, objs = cats[ok], objs[ok]
    out = []
    for c in order:
        a = cats == c
        within = a[:, None] & a[None, :] & (objs[:, None] != objs[None, :])
        between = a[:, None] & ~a[None, :]
        w = float(D[within].mean()) if within.any() else float("nan")
        b = float(D[between].mean()) if between.any() else float("nan")
        out.append({"category": c, "within": w, "between": b, "ratio": w / b if b > 0 else float("nan")})
    return pd.DataFrame(out)


def variation_ratios(
    worlds=("v1", "v2"),
    params: VariationParams = VariationParams(),
    view_params: ViewParams | None = None,
) -> pd.DataFrame:
    """Per world, descriptor and category: the mean within- and between-category chi-square
    distances and their ratio :math:`r_c` (module docstring), on the seeded subset of ``params``.

    Columns ``world``, ``descriptor``, ``category``, ``within``, ``between``, ``ratio``.
    Each world's vocabularies are fitted on its own subset.
    """
    if isinstance(worlds, (str, ObjectWorld)):
        worlds = (worlds,)
    if params.instances < 2:
        raise ValueError(
            f"the within-category distance needs at least 2 instances per category, got {params.instances}"
        )
    frames = []
    for w in worlds:
        world = w if isinstance(w, ObjectWorld) else ObjectWorld(w)
        hists, rows, _ = view_histograms(world, params, view_params)
        for name, h in hists.items():
            t = distance_ratios(h, rows["category"], rows["object"])
            t.insert(0, "descriptor", name)
            t.insert(0, "world", world.version)
            frames.append(t)
    return pd.concat(frames, ignore_index=True)


def variation_table(ratios: pd.DataFrame) -> pd.DataFrame:
    """:func:`variation_ratios` as a table for a reader: one row per category, one column per
    descriptor and world (the ratio, 3 decimals)."""
    missing = {"world", "descriptor", "category", "ratio"} - set(ratios.columns)
    if missing:
        raise ValueError(f"ratios must be a table of variation_ratios, missing columns {sorted(missing)}")
    t = ratios.pivot_table(index="category", columns=["descriptor", "world"], values="ratio", sort=False)
    t = t.reindex([c for c in CUE_CATEGORIES if c in t.index])
    return t.round(3)


def transfer_accuracy(
    train_world: ObjectWorld | str = "v2",
    test_worlds=("v2", "heldout"),
    params: VariationParams = VariationParams(),
    view_params: ViewParams | None = None,
    test_instances: int = 2,
) -> pd.DataFrame:
    """Nearest class mean trained on ``params.instances`` instances of each category of
    ``train_world`` and tested on ``test_instances`` instances of each test world: the training
    world's next instances (never trained on) and, for another world, its first ones.

    The class means are the mean histograms of each category's training views per descriptor; a
    test view gets the category whose mean is nearest in the sum over descriptors of the
    chi-square distance. Returns per test world the views tested and the share answered right.
    """
    for w in (train_world, *test_worlds):
        if not isinstance(w, ObjectWorld) and w not in WORLDS:
            raise ValueError(f"worlds must be ObjectWorlds or among {list(WORLDS)}, got {w!r}")
    test_instances = count("test_instances", test_instances, minimum=1, maximum=5)
    train_name = train_world.version if isinstance(train_world, ObjectWorld) else train_world
    hists, rows, vocs = view_histograms(train_world, params, view_params)
    means = {
        name: np.array([np.nanmean(h[rows["category"].to_numpy() == c], axis=0) for c in CUE_CATEGORIES])
        for name, h in hists.items()
    }
    out = []
    for w in test_worlds:
        name = w.version if isinstance(w, ObjectWorld) else w
        first = params.instances if name == train_name else 0
        tparams = VariationParams(test_instances, params.views, params.descriptors, params.n_words, params.seed)
        th, trows, _ = view_histograms(w, tparams, view_params, vocabularies=vocs, first_instance=first)
        keep = trows["instance"].to_numpy() < first + test_instances
        total = np.zeros((len(trows), len(CUE_CATEGORIES)))
        for d, h in th.items():
            dist = chi_square_distance(np.nan_to_num(h, nan=0.0), means[d])
            total += np.where(np.isnan(h).any(axis=1)[:, None], 0.0, dist)
        answer = np.array(CUE_CATEGORIES)[np.argmin(total, axis=1)]
        right = (answer == trows["category"].to_numpy())[keep]
        out.append({"train": train_name, "test": name, "views": int(keep.sum()), "accuracy": float(right.mean())})
    return pd.DataFrame(out)
