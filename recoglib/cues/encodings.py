"""The bag-of-words stage of one repetition of chapter 8's protocol, kept as data (Madry et al.
2012, section IV-B): the repetition's vocabularies and the word counts of every database view.

A repetition (:func:`recoglib.cues.run_repetition`) has two stages. The first,
:func:`recoglib.cues.encode_repetition`, needs every view's local descriptors -- the database
of 2240 rendered, segmented and described views, beyond a chapter's time budget -- to fit one
vocabulary per descriptor on the training objects and to encode every view. The second,
:func:`recoglib.cues.classify_repetition`, needs only those encodings: it trains the single-cue
SVMs, fits the evidences' temperatures and every integration, and scores every setup. The
paper-scale run stores repetition 0's first stage (:func:`encodings_tables`, written as
``cues_encodings`` and ``cues_vocabularies``; for the v2 objects ``cues_encodings_v2`` and
``cues_vocabularies_v2``, :func:`table2_name`), so that the chapter can run the second stage
live (:func:`load_encodings`) and check each of its rows against the stored ones.

**Stored form.** A view is kept as its :func:`~recoglib.cues.bow.word_counts` (integers per
cell of the pyramid's finest level), from which :func:`~recoglib.cues.bow.pyramid_histogram`
rebuilds the histogram bit for bit. In the CSV the counts are sparse, ``"index:count"`` pairs
over the flattened ``cells x words`` array, separated by spaces; a view whose descriptor failed
has its failure code (:data:`recoglib.cues.DESCRIPTOR_FAILURES`) and no counts. A vocabulary's
centres are written one word per row, each float32 in its shortest form that reads back to the
same float32.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from recoglib.cues.bow import Vocabulary, pyramid_histogram
from recoglib.cues.catalogue import CueObject, cue_objects
from recoglib.cues.dataset import SENSED_VIEWS, ViewParams
from recoglib.results import load_results

__all__ = [
    "TABLE2_RESULTS",
    "TABLE2_WORLDS",
    "Encodings",
    "encode_database",
    "encodings_from_tables",
    "encodings_tables",
    "load_encodings",
    "table2_name",
    "table2_setup",
    "SENSED_WORLD",
]

#: the stored results of the paper-scale protocol (steps 1-2 of :mod:`recoglib.cues.reproduce`),
#: one set per object world of :data:`TABLE2_WORLDS` (:func:`table2_name`)
TABLE2_RESULTS = ("cues_segmentation", "cues_rates", "cues_predictions", "cues_encodings", "cues_vocabularies")
#: the worlds the paper-scale protocol is stored for (:func:`table2_setup`): v1, the committed
#: catalogue, and v2, the category-typical objects (:func:`recoglib.cues.cue_objects`), both seen
#: with the Gaussian depth of ``ViewParams.disparity_std_px`` on a flat-coloured table; and
#: ``v2_stereo``, the v2 objects seen as the paper's robot saw them (:data:`recoglib.cues.SENSED_VIEWS`:
#: depth by stereo matching, a wood table top), chapter 8's own setting
TABLE2_WORLDS = ("v1", "v2", "v2_stereo")

#: The world of chapter 8's Table II; the other two are its ablations (depth, objects).
SENSED_WORLD = "v2_stereo"

_SETUPS = {"v1": ("v1", ViewParams()), "v2": ("v2", ViewParams()), "v2_stereo": ("v2", SENSED_VIEWS)}


def table2_setup(world: str) -> tuple[str, ViewParams]:
    """``(object world, view parameters)`` of a world of :data:`TABLE2_WORLDS`: which objects
    (:func:`recoglib.cues.cue_objects`) and how their views are taken."""
    if world not in TABLE2_WORLDS:
        raise ValueError(f"world must be one of {TABLE2_WORLDS}, got {world!r}")
    return _SETUPS[world]


@dataclass(frozen=True)
class Encodings:
    """The first stage of one repetition.

    - ``repetition``: the repetition's index (its seeds).
    - ``objects``: the database objects, in the database's order.
    - ``vocabularies``: one :class:`~recoglib.cues.Vocabulary` per descriptor.
    - ``counts``: ``descriptor -> (object name, view) -> word counts`` (finest pyramid level;
      None for a view without descriptors).
    - ``failures``: ``descriptor -> (object name, view) -> failure code`` ("" when computed).
    """

    repetition: int
    objects: tuple[CueObject, ...]
    vocabularies: dict[str, Vocabulary]
    counts: dict[str, dict[tuple[str, int], np.ndarray | None]]
    failures: dict[str, dict[tuple[str, int], str]]

    def histograms(self, descriptor: str, samples) -> np.ndarray:
        """The bags of words of ``samples`` (``(object name, view)`` pairs), one row each; an
        all-zero row for a view whose descriptor failed or found nothing."""
        vocab = self.vocabularies[descriptor]
        counts, fails = self.counts[descriptor], self.failures[descriptor]
        rows = []
        for x in samples:
            if x not in fails:
                raise KeyError(f"view {x} is not in the encodings of {descriptor}")
            c = counts[x]
            rows.append(
                pyramid_histogram(c, vocab.levels) if fails[x] == "" and c is not None else np.zeros(vocab.length)
            )
        return np.array(rows).reshape(len(rows), vocab.length)


def encode_database(database: dict, vocabularies: dict[str, Vocabulary], repetition: int) -> Encodings:
    """Every view of every object of ``database`` (``name -> ObjectViews``) encoded with
    ``vocabularies`` (one per descriptor), as :class:`Encodings` of ``repetition``."""
    counts: dict = {d: {} for d in vocabularies}
    failures: dict = {d: {} for d in vocabularies}
    for desc, vocab in vocabularies.items():
        for name, views in database.items():
            for k, d in enumerate(views.descriptors[desc]):
                fail = views.failures[desc][k]
                counts[desc][(name, k)] = vocab.counts(d) if fail == "" and len(d) else None
                failures[desc][(name, k)] = fail
    return Encodings(repetition, tuple(v.obj for v in database.values()), dict(vocabularies), counts, failures)


def _sparse(c: np.ndarray | None) -> str:
    if c is None:
        return ""
    flat = c.ravel()
    nz = np.flatnonzero(flat)
    return " ".join(f"{i}:{flat[i]}" for i in nz)


def _dense(text: str, shape: tuple[int, int]) -> np.ndarray:
    pairs = np.array(text.replace(":", " ").split(), dtype=np.int64).reshape(-1, 2)
    flat = np.zeros(shape[0] * shape[1], dtype=np.int64)
    if len(pairs) and (pairs[:, 0].max() >= flat.size or pairs[:, 1].min() <= 0):
        raise ValueError(f"counts {text[:40]!r}...: indices must lie in [0, {flat.size}) with positive counts")
    flat[pairs[:, 0]] = pairs[:, 1]
    return flat.reshape(shape)


def encodings_tables(enc: Encodings) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``(counts, vocabularies)`` tables of ``enc`` (the stored form in the module docstring):
    counts with columns ``repetition, object, view, descriptor, failure, counts``; vocabularies
    with ``repetition, descriptor, levels, word, centre``."""
    rows = []
    for desc, counts in enc.counts.items():
        for (name, k), c in counts.items():
            rows.append(
                {
                    "repetition": enc.repetition,
                    "object": name,
                    "view": k,
                    "descriptor": desc,
                    "failure": enc.failures[desc][(name, k)],
                    "counts": _sparse(c),
                }
            )
    vocab_rows = [
        {
            "repetition": enc.repetition,
            "descriptor": desc,
            "levels": v.levels,
            "word": i,
            "centre": " ".join(np.format_float_scientific(x, unique=True, trim="-") for x in centre),
        }
        for desc, v in enc.vocabularies.items()
        for i, centre in enumerate(v.centres)
    ]
    return pd.DataFrame(rows), pd.DataFrame(vocab_rows)


def encodings_from_tables(counts: pd.DataFrame, vocabularies: pd.DataFrame, objects) -> Encodings:
    """The :class:`Encodings` written by :func:`encodings_tables` (one repetition); ``objects``
    the database objects (the catalogue), of which those named in ``counts`` are kept."""
    reps = set(counts["repetition"]) | set(vocabularies["repetition"])
    if len(reps) != 1:
        raise ValueError(f"the tables must hold one repetition, got {sorted(reps)}")
    by_name = {o.name: o for o in objects}
    names = list(dict.fromkeys(counts["object"]))
    unknown = [n for n in names if n not in by_name]
    if unknown:
        raise ValueError(f"objects {unknown[:5]} of the encodings are not in the catalogue")
    vocabs = {}
    for desc, g in vocabularies.groupby("descriptor", sort=False):
        g = g.sort_values("word")
        if list(g["word"]) != list(range(len(g))):
            raise ValueError(f"vocabulary {desc!r}: words must be numbered 0..{len(g) - 1}")
        centres = np.array([np.array(c.split(), dtype=np.float32) for c in g["centre"]], dtype=np.float32)
        vocabs[desc] = Vocabulary(centres, int(g["levels"].iloc[0]))
    enc_counts: dict = {d: {} for d in vocabs}
    enc_fails: dict = {d: {} for d in vocabs}
    columns = (counts[c] for c in ("descriptor", "object", "view", "failure", "counts"))
    for desc, name, k, fail, t in zip(*columns):
        if desc not in vocabs:
            raise ValueError(f"descriptor {desc!r} of the encodings has no vocabulary")
        v = vocabs[desc]
        enc_counts[desc][(name, int(k))] = _dense(t, (4 ** (v.levels - 1), v.n_words)) if t else None
        enc_fails[desc][(name, int(k))] = fail
    return Encodings(int(reps.pop()), tuple(by_name[n] for n in names), vocabs, enc_counts, enc_fails)


def table2_name(name: str, world: str = "v1") -> str:
    """The stored result ``name`` (one of Table II's: ``cues_segmentation``, ``cues_rates``,
    ``cues_predictions``, ``cues_encodings``, ``cues_vocabularies``) of the object world ``world``:
    the name itself for v1, the committed catalogue, and ``<name>_<world>`` for another world
    (``cues_rates_v2``)."""
    if name not in TABLE2_RESULTS:
        raise ValueError(f"name must be one of Table II's stored results {TABLE2_RESULTS}, got {name!r}")
    if world not in TABLE2_WORLDS:
        raise ValueError(f"world must be one of {TABLE2_WORLDS}, got {world!r}")
    return name if world == "v1" else f"{name}_{world}"


def load_encodings(objects=None, world: str = "v1") -> Encodings:
    """The stored first stage of repetition 0 of the object world ``world`` (``cues_encodings`` and
    ``cues_vocabularies`` in ``data/results`` for v1, ``cues_encodings_v2`` and
    ``cues_vocabularies_v2`` for v2; :func:`table2_name`), written by
    ``python -m recoglib.cues.reproduce``; ``objects`` defaults to that world's
    (:func:`recoglib.cues.cue_objects`)."""
    if objects is None:
        objects = cue_objects(table2_setup(world)[0])
    counts = load_results(table2_name("cues_encodings", world))
    return encodings_from_tables(counts, load_results(table2_name("cues_vocabularies", world)), objects)
