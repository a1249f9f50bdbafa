"""The pixels each scene object and each candidate share, timed side by side.

``recoglib.tabletop.pixel_overlaps`` counts, for a look's segmentation, the valid pixels every
object shares with every candidate in one ``bincount`` over the pixels; the match
(``score_segmentation``), the objects per candidate and the majority object
(``recoglib.scenes.Candidate``) are all read from it. The code it replaced (kept below) looped
over the objects twice, once in ``score_segmentation`` and once more for the objects per
candidate and the majority, each pass comparing every pixel with one object (the pairing and
the rows read from the counts are unchanged, and shared). Both run on the
capstone's episode looks (seeds 0-3, both look poses; ``recoglib.scenes.capture``, cached) and
must give the same rows, counts and majorities. Timed in CPU seconds (``time.process_time``).
"""

import numpy as np
from cpu_timing import best_cpu_of

from recoglib import capstone, scenes
from recoglib.capstone.scene import make_scene, scene_camera
from recoglib.tabletop import PixelOverlaps, pixel_overlaps


def before(seg, image, bodies, share=scenes.OBJECT_SHARE):
    """The two loops over the objects it replaced: score_segmentation's counts (its pairing and
    rows, unchanged, are read as now) and the per-candidate counts'."""
    truth, found = image.segmentation[seg.valid_mask], seg.labels
    K = len(seg.objects)
    inter = np.zeros((len(bodies), K))
    true_n = np.array([np.count_nonzero(truth == b) for b in bodies], dtype=float)
    found_n = np.bincount(found[found >= 0], minlength=K).astype(float)
    for i, b in enumerate(bodies):
        inter[i] = np.bincount(found[(truth == b) & (found >= 0)], minlength=K)
    rows = PixelOverlaps(tuple(bodies), inter, true_n, found_n).scores()
    per, majority = np.zeros(K, dtype=np.int64), np.full(K, -1, dtype=np.int64)
    for i, b in enumerate(bodies):
        hit = np.bincount(found[(truth == b) & (found >= 0)], minlength=K)
        per += hit >= share * found_n
        majority[(found_n > 0) & (hit > 0.5 * found_n)] = i
    return rows, (per * (found_n > 0)).tolist(), majority.tolist()


def after(seg, image, bodies, share=scenes.OBJECT_SHARE):
    o = pixel_overlaps(seg, image, bodies)
    return o.scores(), o.objects_per_candidate(share).tolist(), o.majority().tolist()


def looks():
    params = capstone.CapstoneSceneParams()
    out = []
    for seed in range(4):
        table = make_scene(seed, params)
        for view in range(2):
            camera = scene_camera(params, view)
            look = scenes.capture(table.scene, camera, seed + view, cache_name="capstone", table=params.table)
            found = scenes.candidates(look, [])
            out.append((found.segmentation, look.image, list(look.bodies)))
    return out


def main():
    cases = looks()
    for seg, image, bodies in cases:
        assert before(seg, image, bodies) == after(seg, image, bodies), "the two give other counts"
    reps = 20
    t_old, _ = best_cpu_of(lambda: [before(*c) for _ in range(reps) for c in cases], 3)
    t_new, _ = best_cpu_of(lambda: [after(*c) for _ in range(reps) for c in cases], 3)
    n = reps * len(cases)
    print(
        f"pixel overlaps of {len(cases)} capstone looks ({sum(len(c[2]) for c in cases)} objects): "
        f"one bincount {1000 * t_new / n:.2f} ms a look, two loops over the objects "
        f"{1000 * t_old / n:.2f} ms a look, ratio {t_new / t_old:.2f}"
    )


if __name__ == "__main__":
    main()
