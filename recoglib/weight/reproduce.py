"""Chapter 4's weighing trials: ``python -m recoglib.weight.reproduce [--jobs N] [--scheduler ADDRESS]``.

Also run by ``make reproduce``; ``--jobs`` and ``--scheduler`` are :func:`recoglib.results.reproduce_parser`'s.

Runs the chapter's five sweeps (:func:`recoglib.weight.stored.chapter_trials` on the LOC
catalogue: 61 grasp-lift-weigh trials, each a look, a stereo measurement and a weighing in a
fresh seeded rig) and writes ``data/results/weight_trials.csv`` with its manifest (parameters,
seeds, package versions, elapsed seconds). The chapter re-simulates
:data:`~recoglib.weight.stored.LIVE_TRIALS` and asserts that it equals the stored rows.

Layer: this script reads the LOC catalogue (:mod:`recoglib.loc`), so it sits in the learning layer
(``tests/test_layering.py``); the rest of :mod:`recoglib.weight` does not import it.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

from recoglib.loc.objects import load_loc_catalogue, loc_catalogue_digest
from recoglib.results import reproduce, reproduce_parser, write_results
from recoglib.weight.experiments import CANONICAL_VIEWPOINTS
from recoglib.weight.stored import MASSES, SWEEPS, WEIGHT_TRIALS_RESULTS, chapter_trials, sweep_table

__all__ = ["main", "parser"]


def parser() -> argparse.ArgumentParser:
    """The command line: ``--jobs`` and ``--scheduler`` (:func:`recoglib.results.reproduce_parser`)."""
    return reproduce_parser(__doc__)


def _run(args: argparse.Namespace) -> list[Path]:
    t0 = time.time()
    trials = chapter_trials(load_loc_catalogue())
    df = sweep_table(trials, n_jobs=args.jobs)
    params = {
        "sweeps": {s: len(trials[s]) for s in SWEEPS},
        "masses": list(MASSES),
        "catalogue": loc_catalogue_digest(),
        "viewpoints": [dataclasses.asdict(v) for v in CANONICAL_VIEWPOINTS],
    }
    seeds = {
        "repeat": "100 + k",
        "nine": "200 + 10 * i + k (yaws from default_rng(7))",
        "by_mass": "300 + i",
        "true_pose": "200 + 10 * i",
        "motion": 400,
    }
    path = write_results(WEIGHT_TRIALS_RESULTS, df, params, seeds=seeds, elapsed=time.time() - t0)
    print(f"{len(df)} trials")
    return [path]


def main(argv=None) -> list[Path]:
    """Run every sweep and store the table; returns the CSV path written."""
    return reproduce(parser(), argv, _run)


if __name__ == "__main__":
    main()
