"""Paper-scale run of the open-ended chapter: the 96-run sweep of Table 1 (Kasaei et al. 2015, section 6.1).

``python -m recoglib.openended.reproduce [--jobs N] [--scheduler ADDRESS]`` (or ``make reproduce``;
the options are :func:`recoglib.results.reproduce_parser`'s) renders, or reads from the
cache, the restaurant data set, runs Algorithm 1 for every (VS, IW, SL, CT) of
:data:`~recoglib.openended.evaluation.SWEEP_GRID` through :func:`recoglib.results.run_parallel`
and writes ``data/results/openended_sweep.csv`` with its manifest through
:func:`recoglib.results.write_results` (parameters, seeds, package versions, elapsed seconds).
The chapter reads them (:func:`recoglib.openended.evaluation.load_sweep`) and recomputes three of
the settings live.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import pandas as pd

from recoglib.openended.evaluation import SWEEP_GRID, SWEEP_NAME, sweep
from recoglib.openended.views import restaurant_views, select_dataset
from recoglib.results import reproduce, reproduce_parser, write_results

__all__ = ["NAME", "SEED", "main", "parser", "run"]

NAME = SWEEP_NAME
SEED = 0


def run(seed: int = SEED, n_jobs: int = -1) -> tuple[pd.DataFrame, dict]:
    """The sweep on the seeded data set; returns (rows, parameters for the manifest)."""
    viewset = restaurant_views(seed=seed)
    views, labels = select_dataset(viewset, seed=seed)
    results = sweep(views, labels, SWEEP_GRID, cache_key=f"{viewset.key}-{len(views)}", n_jobs=n_jobs)
    params = {
        "source": "Kasaei et al. 2015, Table 1 (section 6.1)",
        "grid": {k: list(v) for k, v in SWEEP_GRID.items()},
        "views": len(views),
        "view_counts": {str(k): int((labels == k).sum()) for k in sorted(set(labels.tolist()))},
        "viewset_key": viewset.key,
    }
    return results, params


def parser() -> argparse.ArgumentParser:
    """The command line: :func:`recoglib.results.reproduce_parser`'s ``--jobs`` and ``--scheduler``."""
    return reproduce_parser(__doc__)


def _run(args: argparse.Namespace) -> list[Path]:
    t0 = time.time()
    results, params = run(n_jobs=args.jobs)
    path = write_results(NAME, results, params, seeds={"views": SEED, "unknown_draw": SEED}, elapsed=time.time() - t0)
    print(f"{len(results)} runs, {time.time() - t0:.0f} s")
    return [path]


def main(argv=None) -> list[Path]:
    """Run the sweep and store it; returns the CSV path written."""
    return reproduce(parser(), argv, _run)


if __name__ == "__main__":
    main()
