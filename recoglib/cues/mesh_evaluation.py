"""A fitted categoriser tried on a user's own meshes: one row per object (chapter 8).

:func:`evaluate_meshes` takes a fitted :class:`~recoglib.cues.CueCategoriser` (from
:func:`~recoglib.cues.fit_categoriser` or :func:`world_categoriser`) and meshes nobody generated
-- a catalogue of mesh files (:mod:`recoglib.catalogue`, such as the shipped
``data/catalogues/user_meshes/user_meshes.toml``), a folder of mesh files, or ObjectSpecs --
takes each object's database views exactly as the training objects' were taken in an object
world of chapter 8 (:func:`recoglib.cues.table2_setup`; by default the chapter's sensed world
:data:`~recoglib.cues.SENSED_WORLD`: the same arm, ring of views, lighting, stereo head, wood
table, segmentation and descriptors, through :func:`recoglib.cues.object_views`, cached),
encodes them with the categoriser's vocabularies and answers every view (eq. 2's integrated
decision, with the reject option). The table says per object how many views it named right and
what it answered most often.

:func:`world_categoriser` is the categoriser a world's Table II protocol fitted in its
repetition 0, rebuilt from that world's stored encodings (:func:`world_encodings`) without
rendering a view: a user's meshes are then judged by the categoriser of the chapter's own
protocol and sensing. :func:`user_mesh_evaluation` puts the two together and answers, beside the
meshes, the world's own test objects of that repetition from their stored views.

The sensed world's categoriser on objects it never saw is stored (``python -m
recoglib.cues.reproduce --meshes-only``, :func:`mesh_transfer_tables`): :data:`USER_MESHES_NAME`,
the shipped user meshes' table, and :data:`HELDOUT_NAME`, the held-out family's
(:func:`heldout_evaluation`). Chapter 8 recomputes the seeded subsets :data:`LIVE_USER_MESHES`
and :data:`LIVE_HELDOUT` live (``only``) and checks them against the stored rows.

A folder's files are taken in name order; a file in a sub-folder has that sub-folder's name as
its true category (``folder/mug/my_mug.glb``), a file directly in the folder none (its views are
answered but not scored) unless ``categories`` names one.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from recoglib.catalogue import load_specs
from recoglib.cues.catalogue import CueObject, cue_objects
from recoglib.cues.categoriser import CueCategoriser
from recoglib.cues.classifiers import RULES
from recoglib.cues.dataset import DESCRIPTORS, ObjectViews, ViewParams, object_views
from recoglib.cues.encodings import SENSED_WORLD, Encodings, load_encodings, table2_name, table2_setup
from recoglib.cues.experiments import database
from recoglib.cues.protocol import ProtocolParams, _sets, encode_repetition, split_objects
from recoglib.results import result_paths
from recoglib.sim import ObjectSpec
from recoglib.sim.mesh import MESH_FILE_TYPES
from recoglib.sim.user_meshes import USER_MESH_CATALOGUE
from recoglib.validation import ArgumentTypeError

__all__ = [
    "HELDOUT_NAME",
    "LIVE_HELDOUT",
    "LIVE_USER_MESHES",
    "MESH_EVALUATION_COLUMNS",
    "USER_MESHES_NAME",
    "evaluate_meshes",
    "heldout_evaluation",
    "mesh_objects",
    "mesh_transfer_tables",
    "user_mesh_evaluation",
    "world_categoriser",
    "world_encodings",
]

MESH_EVALUATION_COLUMNS = (
    "object",
    "file",
    "true category",
    "predicted",
    "views right",
    "views",
    "share right",
)
"""The columns of :func:`evaluate_meshes`'s table: the object's name, its mesh file(s), its true
category ("-" when none is known), the answer given to most of its views (the categoriser's reject
answer, ``unclassified``, included; ties to the first in alphabetical order), the views answered with the true
category, the views taken and their share right (a dash without a true category)."""


def _mesh_file_names(spec: ObjectSpec) -> str:
    """The mesh file names of ``spec`` ("-" for a primitive or a generated mesh)."""
    if spec.mesh is None or spec.mesh.generator != "file":
        return "-"
    path = dict(spec.mesh.params)["path"]
    return " + ".join(Path(p).name for p in ([path] if isinstance(path, str) else path))


def mesh_objects(
    source: str | Path | Mapping[str, ObjectSpec] | Sequence[ObjectSpec],
    categories: Mapping[str, str] | None = None,
    scale: float | Sequence[float] = 1.0,
) -> list[CueObject]:
    """The objects of ``source`` as :class:`~recoglib.cues.CueObject`: a catalogue (TOML file), a
    folder of mesh files (module docstring; read with ``scale`` to metres), a mapping of name ->
    ObjectSpec or a list of ObjectSpecs. ``categories`` (name -> category) overrides or gives the
    true categories. Raises ValueError for a missing source, a folder with no mesh file, a name
    given twice, or (naming the file) a bad mesh file."""
    categories = dict(categories or {})
    if isinstance(source, (str, Path)):
        path = Path(source)
        if path.is_dir():
            files = sorted(
                p for p in [*path.glob("*"), *path.glob("*/*")] if p.is_file() and p.suffix.lower() in MESH_FILE_TYPES
            )
            if not files:
                raise ValueError(
                    f"folder {path} holds no mesh file ({', '.join(MESH_FILE_TYPES)}) nor sub-folders of them"
                )
            specs = {}
            for f in files:
                category = f.parent.name if f.parent != path else None
                spec = ObjectSpec.from_mesh_file(f, scale=scale, category=categories.get(f.stem, category))
                if spec.name in specs:
                    raise ValueError(f"folder {path}: two mesh files are named {f.stem!r}; rename one")
                specs[spec.name] = spec
        elif path.is_file():
            specs = load_specs(path)
        else:
            raise ValueError(f"source {path} is neither a catalogue file nor a folder of mesh files")
    elif isinstance(source, Mapping):
        specs = dict(source)
    elif isinstance(source, Sequence):
        specs = {}
        for spec in source:
            if getattr(spec, "name", None) in specs:
                raise ValueError(f"two objects are named {spec.name!r}")
            specs[getattr(spec, "name", repr(spec))] = spec
    else:
        raise ArgumentTypeError(
            "source must be a catalogue path, a folder, a mapping or a list of ObjectSpecs, "
            f"got {type(source).__name__}"
        )
    out = []
    for name, spec in specs.items():
        if not isinstance(spec, ObjectSpec):
            raise ArgumentTypeError(f"object {name!r} must be an ObjectSpec, got {type(spec).__name__}")
        out.append(CueObject(spec, categories.get(name, spec.category), 0))
    if not out:
        raise ValueError("source holds no objects")
    return out


def _view_rows(views: ObjectViews, categoriser: CueCategoriser) -> np.ndarray:
    """Each view's row of ``X``: the bags of words of the categoriser's cues, side by side (a cue
    that failed on a view is all zeros, as in the training database)."""
    blocks = []
    for cue, vocab in zip(categoriser.cues, categoriser.vocabularies, strict=True):
        failures = views.failures[cue]
        blocks.append(
            np.stack(
                [
                    vocab.encode(local) if not failures[k] and len(local) else np.zeros(vocab.length)
                    for k, local in enumerate(views.descriptors[cue])
                ]
            )
        )
    return np.hstack(blocks)


#: The stored table of the sensed world's categoriser on the shipped user meshes (:func:`mesh_transfer_tables`).
USER_MESHES_NAME = "cues_user_meshes"
#: The stored table of the sensed world's categoriser on the held-out family (:func:`heldout_evaluation`).
HELDOUT_NAME = "cues_sensed_heldout"
#: The user meshes chapter 8 renders and answers live: two of the shipped six, drawn with seed 0
#: (``sorted(rng(0).choice(names, 2, replace=False))``; ``tests/test_cues_mesh_evaluation.py``
#: checks the draw).
LIVE_USER_MESHES = ("ball", "screwdriver")
#: The held-out objects chapter 8 renders and answers live: four of the 28, drawn so.
LIVE_HELDOUT = ("can_01", "mobile_00", "mug_01", "tissue_01")
#: The held-out family's views (:func:`heldout_evaluation`): the first two of the sensed world's
#: ring at two views, 0 and 180 deg.
HELDOUT_VIEWS = 2


def _answer_row(obj: CueObject, answers: np.ndarray, file: str) -> dict:
    """The table row of ``obj`` whose views were answered ``answers`` (module docstring)."""
    answers = np.asarray(answers, dtype=str)
    labels, counts = np.unique(answers, return_counts=True)
    right = int(np.sum(answers == obj.category)) if obj.category else None
    return {
        "object": obj.name,
        "file": file,
        "true category": obj.category or "-",
        "predicted": str(labels[int(np.argmax(counts))]),
        "views right": right if right is not None else "-",
        "views": len(answers),
        "share right": round(right / len(answers), 3) if right is not None else "-",
    }


def _world_views(views: ViewParams | None, world: str | None) -> ViewParams:
    """The view parameters of ``views``, else of ``world`` (default :data:`~recoglib.cues.SENSED_WORLD`)."""
    if views is not None and world is not None:
        raise ValueError(f"give views or world, not both (got views and world={world!r})")
    if views is None:
        return table2_setup(SENSED_WORLD if world is None else world)[1]
    if not isinstance(views, ViewParams):
        raise ArgumentTypeError(f"views must be a recoglib.cues.ViewParams, got {type(views).__name__}")
    return views


def evaluate_meshes(
    categoriser: CueCategoriser,
    source: str | Path | Mapping[str, ObjectSpec] | Sequence[ObjectSpec],
    views: ViewParams | None = None,
    categories: Mapping[str, str] | None = None,
    scale: float | Sequence[float] = 1.0,
    world: str | None = None,
) -> pd.DataFrame:
    """Answer every view of every object of ``source`` with a fitted categoriser: one row per object.

    Parameters
    ----------
    categoriser : a :class:`~recoglib.cues.CueCategoriser` fitted by
        :func:`~recoglib.cues.fit_categoriser` or :func:`world_categoriser` (it holds the
        vocabularies the views are encoded with).
    source : a catalogue of mesh files (TOML), a folder of mesh files, a mapping name -> ObjectSpec
        or a list of ObjectSpecs (:func:`mesh_objects`).
    views : how each object's views are taken (:class:`~recoglib.cues.ViewParams`): those the
        categoriser was trained on. None: those of ``world``.
    categories : name -> true category, overriding the objects' own ``category``.
    scale : a folder's mesh files' scale to metres (one factor or three).
    world : an object world of :data:`~recoglib.cues.TABLE2_WORLDS` whose views are taken
        (:func:`~recoglib.cues.table2_setup`: its sensor, table and 16 views 22.5 deg apart); None,
        with ``views`` None, is chapter 8's sensed world :data:`~recoglib.cues.SENSED_WORLD` (the
        stereo head :data:`~recoglib.cues.STEREO_HEAD` on the wood table). Give ``views`` or
        ``world``, not both.

    Returns
    -------
    pandas.DataFrame
        One row per object in source order, with the columns of :data:`MESH_EVALUATION_COLUMNS`.

    Raises
    ------
    ValueError
        When the categoriser is not fitted by :func:`~recoglib.cues.fit_categoriser` (no
        vocabularies), for a world that is not one of :data:`~recoglib.cues.TABLE2_WORLDS`, for
        both ``views`` and ``world`` given, or for a bad source (:func:`mesh_objects`: a missing
        file or folder, a catalogue whose mesh path climbs out of its folder, a bad mesh file).
    """
    if not isinstance(categoriser, CueCategoriser):
        raise ArgumentTypeError(f"categoriser must be a fitted CueCategoriser, got {type(categoriser).__name__}")
    if getattr(categoriser, "vocabularies", None) is None or not hasattr(categoriser, "classes_"):
        raise ValueError("categoriser must be fitted by recoglib.cues.fit_categoriser (it needs its vocabularies)")
    params = _world_views(views, world)
    rows = []
    for obj in mesh_objects(source, categories, scale):
        answers = categoriser.predict(_view_rows(object_views(obj, params), categoriser))
        rows.append(_answer_row(obj, answers, _mesh_file_names(obj.spec)))
    return pd.DataFrame(rows, columns=list(MESH_EVALUATION_COLUMNS))


def _only(objects: list, only: Sequence[str] | None, what: str) -> list:
    """The ``objects`` named in ``only`` (all for None), in their order; ``ValueError`` saying that
    ``only`` must name ``what`` for an empty ``only`` or a name not among them."""
    if only is None:
        return objects
    names = {o.name for o in objects}
    if not len(only) or any(n not in names for n in only):
        raise ValueError(f"only must name {what}, got {list(only)!r}")
    return [o for o in objects if o.name in set(only)]


def heldout_evaluation(
    categoriser: CueCategoriser, world: str = SENSED_WORLD, only: Sequence[str] | None = None
) -> pd.DataFrame:
    """``categoriser`` on the held-out family (``cue_objects("heldout", instances=2)``: the 14
    categories drawn by other generators, never in any database), each object seen from
    :data:`HELDOUT_VIEWS` views of ``world``'s ring (0 and 180 deg) as ``world``'s database views
    are taken: :func:`evaluate_meshes`' table, one row per object. ``only`` names the objects to
    take (the live subset :data:`LIVE_HELDOUT`); None takes all 28."""
    objects = cue_objects("heldout", instances=2)
    objects = _only(objects, only, f"held-out objects ({objects[0].name}, ...)")
    views = replace(table2_setup(world)[1], n_views=HELDOUT_VIEWS)
    categories = {o.name: o.category for o in objects}
    return evaluate_meshes(categoriser, [o.spec for o in objects], views=views, categories=categories)


def mesh_transfer_tables(world: str = SENSED_WORLD, encodings: Encodings | None = None) -> dict[str, pd.DataFrame]:
    """The stored tables (``python -m recoglib.cues.reproduce --meshes-only``): ``world``'s
    categoriser (:func:`world_categoriser`, its Table II integration of repetition 0 from the stored
    encodings) on the shipped user meshes (:data:`USER_MESHES_NAME`, :func:`user_mesh_evaluation`'s
    first table) and on the held-out family (:data:`HELDOUT_NAME`, :func:`heldout_evaluation`)."""
    enc = _checked_encodings(encodings, world)
    model = world_categoriser(world, encodings=enc)
    user, _ = user_mesh_evaluation(
        USER_MESH_CATALOGUE, world, tuple(model.cues), model.rule, encodings=enc, categoriser=model
    )
    return {USER_MESHES_NAME: user, HELDOUT_NAME: heldout_evaluation(model, world)}


def world_encodings(world: str = SENSED_WORLD) -> Encodings:
    """The first stage of repetition 0 of ``world``'s Table II protocol (:class:`~recoglib.cues.Encodings`:
    the vocabularies fitted on the repetition's training views and every database view's word counts).

    Read from the stored results (:func:`~recoglib.cues.load_encodings`: ``cues_encodings`` and
    ``cues_vocabularies`` of the world, :func:`~recoglib.cues.table2_name`) when both are there;
    without them computed as ``python -m recoglib.cues.reproduce`` computes them
    (:func:`~recoglib.cues.encode_repetition` on the world's whole database, 2240 views rendered,
    segmented and described: half an hour and more on one core, once; the views are cached).

    Raises
    ------
    ValueError
        For a world that is not one of :data:`~recoglib.cues.TABLE2_WORLDS`.
    """
    table2_setup(world)
    names = [table2_name(n, world) for n in ("cues_encodings", "cues_vocabularies")]
    if all(path.is_file() for name in names for path in result_paths(name)):
        return load_encodings(world=world)
    return encode_repetition(database(world=world), 0, ProtocolParams())


def _check_cues(cues, rule: str) -> tuple[str, ...]:
    if isinstance(cues, str) or not isinstance(cues, Sequence):
        raise ArgumentTypeError(f"cues must be a sequence of descriptor names, got {cues!r}")
    cues = tuple(cues)
    if not cues or not set(cues) <= set(DESCRIPTORS) or len(set(cues)) != len(cues):
        raise ValueError(f"cues must be distinct names of {DESCRIPTORS}, got {cues!r}")
    if rule not in RULES:
        raise ValueError(f"rule must be one of {RULES}, got {rule!r}")
    return cues


def _checked_encodings(encodings: Encodings | None, world: str) -> Encodings:
    """``encodings`` (default :func:`world_encodings`), checked to hold ``world``'s objects."""
    if encodings is None:
        return world_encodings(world)
    if not isinstance(encodings, Encodings):
        raise ArgumentTypeError(f"encodings must be a recoglib.cues.Encodings, got {type(encodings).__name__}")
    own = {o.name: o.spec for o in cue_objects(table2_setup(world)[0])}
    if {o.name for o in encodings.objects} != set(own) or any(o.spec != own[o.name] for o in encodings.objects):
        raise ValueError(f"encodings must be those of world {world!r}'s objects (recoglib.cues.load_encodings)")
    return encodings


def world_categoriser(
    world: str = SENSED_WORLD,
    cues: Sequence[str] = DESCRIPTORS,
    rule: str = "product",
    encodings: Encodings | None = None,
) -> CueCategoriser:
    """The integration ``cues`` under ``rule`` of repetition 0 of ``world``'s Table II protocol, as a
    :class:`~recoglib.cues.CueCategoriser` fitted on the stored encodings, without rendering a view.

    The repetition's split (:func:`~recoglib.cues.split_objects`, 4:1:1:4 per category), its
    vocabularies, its views (the training objects' 8 even views, the validation objects' Setup-50
    views) and its choices (``C`` on the single-cue validation views, the evidences' temperatures,
    eq. 2's weights on the integration validation views); every view is named (threshold 0: the
    protocol has no unknown objects). One difference from the protocol's own fit
    (:func:`~recoglib.cues.classify_repetition`): a training view on which one of the cues failed
    is left out of every cue's training, not only that cue's (:class:`~recoglib.cues.CueCategoriser`
    trains its cues on the same rows).

    Parameters
    ----------
    world : an object world of :data:`~recoglib.cues.TABLE2_WORLDS` (default chapter 8's
        :data:`~recoglib.cues.SENSED_WORLD`).
    cues : the descriptors integrated (default all four: the sensed world's best integration).
    rule : eq. 2's rule (``"sum"``, ``"product"`` or ``"max"``).
    encodings : the world's encodings when already loaded (:func:`~recoglib.cues.load_encodings`);
        None reads them (:func:`world_encodings`).

    Raises
    ------
    ValueError
        For an unknown world, cue or rule, or encodings that are not of the world's objects.
    """
    cues = _check_cues(cues, rule)
    return _fit_world(_checked_encodings(encodings, world), world, cues, rule)


def _fit_world(enc: Encodings, world: str, cues: tuple[str, ...], rule: str) -> CueCategoriser:
    """:func:`world_categoriser` on checked arguments."""
    protocol = ProtocolParams()
    _, sets, _ = _sets(list(enc.objects), enc.repetition, protocol)
    category = {o.name: o.category for o in enc.objects}
    X, y, role = [], [], []
    for r in ("train", "val_single", "val_integration"):
        samples = sets[r]
        if r == "train":
            samples = [x for x in samples if all(enc.failures[c][x] == "" for c in cues)]
        X.append(np.hstack([enc.histograms(c, samples) for c in cues]))
        y += [category[n] for n, _ in samples]
        role += [r] * len(samples)
    model = CueCategoriser(
        cues=cues,
        vocabularies=tuple(enc.vocabularies[c] for c in cues),
        rule=rule,
        C_grid=tuple(protocol.C_grid),
        weight_step=protocol.weight_step,
        threshold=0.0,
        descriptors=table2_setup(world)[1].descriptors,
    )
    return model.fit(np.vstack(X), np.array(y, dtype=object), role=np.array(role, dtype=object))


def user_mesh_evaluation(
    source: str | Path | Mapping[str, ObjectSpec] | Sequence[ObjectSpec],
    world: str = SENSED_WORLD,
    cues: Sequence[str] = DESCRIPTORS,
    rule: str = "product",
    encodings: Encodings | None = None,
    categoriser: CueCategoriser | None = None,
    only: Sequence[str] | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The categoriser of ``world``'s protocol (:func:`world_categoriser`) tried on the mesh files
    of ``source``, and, as a yardstick, on the world's own test objects.

    The meshes' views are taken as the world's database views are (:func:`evaluate_meshes` with
    ``world``: for chapter 8's sensed world the stereo head on the wood table, 16 views 22.5 deg
    apart, of which the categoriser was trained on the 8 even viewpoints); the test objects of the
    categoriser's repetition (4 per category, never trained on) of the categories the meshes are
    of (all 14 if no mesh has a category) are answered on their 16 stored views, from the
    encodings, so nothing of theirs is rendered.

    Parameters
    ----------
    source : a catalogue or folder of mesh files, or ObjectSpecs (:func:`mesh_objects`).
    world, cues, rule, encodings : as for :func:`world_categoriser`.
    categoriser : that categoriser, ``world_categoriser(world, cues, rule, encodings)``, when
        already fitted; None fits it.
    only : the names of the meshes to render and answer (chapter 8's live subset
        :data:`LIVE_USER_MESHES`); the test objects are still those of every mesh's category. None:
        all of them.

    Returns
    -------
    (pandas.DataFrame, pandas.DataFrame)
        The per-object tables (columns :data:`MESH_EVALUATION_COLUMNS`) of the mesh files and of
        the world's test objects of their categories (file ``-``), in the split's order.

    Raises
    ------
    ValueError
        For a bad source (checked first, before any encoding is read), an unknown world, cue or
        rule (:func:`world_categoriser`), or a ``categoriser`` of other cues or another rule.
    """
    views = table2_setup(world)[1]
    cues = _check_cues(cues, rule)
    objects = mesh_objects(source)  # a bad source fails before the encodings are read
    if categoriser is not None:
        if not isinstance(categoriser, CueCategoriser) or not hasattr(categoriser, "classes_"):
            raise ArgumentTypeError(f"categoriser must be a fitted CueCategoriser, got {type(categoriser).__name__}")
        if tuple(categoriser.cues) != cues or categoriser.rule != rule:
            raise ValueError(
                f"categoriser integrates {tuple(categoriser.cues)} by the {categoriser.rule} rule, "
                f"not cues {cues} by the {rule} rule"
            )
    enc = _checked_encodings(encodings, world)
    model = _fit_world(enc, world, cues, rule) if categoriser is None else categoriser
    shown = _only(objects, only, f"meshes of the source ({', '.join(o.name for o in objects)})")
    user = evaluate_meshes(
        model, [o.spec for o in shown], categories={o.name: o.category for o in shown if o.category}, world=world
    )
    by_name = {o.name: o for o in enc.objects}
    taught = {o.category for o in objects if o.category}
    tests = [
        n for n in split_objects(list(enc.objects), enc.repetition).test if not taught or by_name[n].category in taught
    ]
    samples = [(n, k) for n in tests for k in range(views.n_views)]
    answers = model.predict(np.hstack([enc.histograms(c, samples) for c in cues])).reshape(len(tests), views.n_views)
    rows = [_answer_row(by_name[n], a, "-") for n, a in zip(tests, answers)]
    return user, pd.DataFrame(rows, columns=list(MESH_EVALUATION_COLUMNS))
