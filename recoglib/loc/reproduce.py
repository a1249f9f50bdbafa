"""Paper-scale LOC sample set: ``python -m recoglib.loc.reproduce [--jobs N] [--scheduler ADDRESS] [--fresh]``.

Also run by ``make reproduce``; ``--jobs`` and ``--scheduler`` are :func:`recoglib.results.reproduce_parser`'s.

Takes :data:`~recoglib.loc.stored.SAMPLES_PER_OBJECT` samples of each of the nine objects by the
protocol of :mod:`recoglib.loc.samples` (every sample a look, a stereo measurement and a
grasp-lift-weigh with sensor noise, in a fresh rig) and writes ``data/results/loc_samples.csv``
with ``loc_samples.manifest.json`` (parameters, seeds, package versions, elapsed seconds).

Sample ``k`` of an object is seeded by ``base_seed + 1000 * number + k`` alone, so the rows of a
stored set taken with the same protocol and catalogue are what a new run would give: they are
kept as stored (read back exactly) and only the missing samples are simulated (``--fresh``
simulates all). The chapter re-simulates the subset :data:`~recoglib.loc.stored.LIVE_SUBSET`
and asserts that it equals the stored rows, so a stale file fails the chapter.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import pandas as pd

from recoglib.loc.objects import load_loc_catalogue, loc_catalogue_digest
from recoglib.loc.samples import SampleProtocol, sample_jobs, take_samples
from recoglib.loc.stored import LOC_SAMPLES_RESULTS, SAMPLES_PER_OBJECT
from recoglib.results import load_results, reproduce, reproduce_parser, result_paths, write_results

__all__ = ["main", "parser", "reusable_rows"]


def reusable_rows(params: dict, per_object: int) -> pd.DataFrame | None:
    """The stored rows that a run with ``params`` (protocol and catalogue) can keep: samples below
    ``per_object`` of a stored set with the same protocol and catalogue, read back (pandas reads floats exactly);
    None if there is no stored set or it was taken otherwise."""
    csv, manifest = result_paths(LOC_SAMPLES_RESULTS)
    if not (csv.is_file() and manifest.is_file()):
        return None
    meta = json.loads(manifest.read_text(encoding="utf-8"))
    old = meta["params"]
    same = json.loads(json.dumps({k: params[k] for k in ("protocol", "catalogue")})) == {
        k: old.get(k) for k in ("protocol", "catalogue")
    }
    if not same:
        return None
    # a manifest with a digest is checked (a damaged set is refused, not kept); older ones are read as they are
    rows = load_results(LOC_SAMPLES_RESULTS) if "digest" in meta else pd.read_csv(csv)
    return rows[rows["sample"] < int(per_object)]


def parser() -> argparse.ArgumentParser:
    """The command line: ``--jobs``, ``--scheduler`` (:func:`recoglib.results.reproduce_parser`),
    ``--per-object`` and ``--fresh``."""
    ap = reproduce_parser(__doc__)
    ap.add_argument("--per-object", type=int, default=SAMPLES_PER_OBJECT, help="samples of each object")
    ap.add_argument("--fresh", action="store_true", help="simulate every sample, keep no stored row")
    return ap


def _run(args: argparse.Namespace) -> list[Path]:
    protocol = SampleProtocol()
    objects = load_loc_catalogue()
    params = {
        "per_object": args.per_object,
        "protocol": dataclasses.asdict(protocol),
        "catalogue": loc_catalogue_digest(),
    }
    t0 = time.time()
    kept = None if args.fresh else reusable_rows(params, args.per_object)
    have = set() if kept is None else set(zip(kept["object"], kept["sample"]))
    jobs = [(o, k) for o, k in sample_jobs(objects, args.per_object) if (o.label, k) not in have]
    print(f"keeping {len(have)} stored samples, simulating {len(jobs)}", flush=True)
    new = take_samples(jobs, protocol, n_jobs=args.jobs)
    df = pd.concat([d for d in (kept, new) if d is not None and len(d)], ignore_index=True)
    df = df.sort_values(["number", "sample"], kind="stable").reset_index(drop=True)
    params.update({"kept_rows": len(have), "simulated_rows": len(jobs)})
    path = write_results(
        LOC_SAMPLES_RESULTS,
        df,
        params,
        seeds={"sample": "base_seed + 1000 * number + k", "base_seed": protocol.base_seed},
        elapsed=time.time() - t0,
    )
    print(f"{len(df)} samples")
    return [path]


def main(argv=None) -> list[Path]:
    """Take the missing samples (all with ``--fresh``) and store the set; returns the CSV path written."""
    return reproduce(parser(), argv, _run)


if __name__ == "__main__":
    main()
