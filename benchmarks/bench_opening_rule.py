"""Chapter 9's opening rule over a category's candidate grasps, timed side by side.

``recoglib.tasknet.ranked_grasps`` with the opening rule asks
``recoglib.tasknet.opening.covers_opening_planned`` about every candidate grasp of the category
(for the capstone's mugs, some two hundred), and each asks for the candidate's database model.
``recoglib.tasknet.models.grasp_model`` now builds each model once per process (``lru_cache``);
before, every call built it again: the scaled mesh, the surface samples and the box
decomposition. The rule is run over every transferred mug candidate with the models shared and
with each built anew (the function the cache wraps, called by ``before`` below); the answers must
be the same. Timed in CPU seconds (``time.process_time``); about a minute.
"""

from cpu_timing import best_cpu_of

from recoglib.tasknet import opening, transfer_candidates
from recoglib.tasknet.database import load_grasps
from recoglib.tasknet.models import grasp_model

DIAMETER = 0.12  # m, a mug's or a small bottle's largest dimension


def rule_over(cands, model_of) -> list[bool]:
    """covers_opening_planned for every candidate, its database model given by ``model_of``."""
    saved = opening._database_model
    opening._database_model = model_of
    try:
        return [opening.covers_opening_planned(row, DIAMETER) for _, row in cands.iterrows()]
    finally:
        opening._database_model = saved


def before(candidate):
    """The model as it was got before: built again at every call."""
    return grasp_model.__wrapped__(str(candidate["category"]), int(candidate["shape"]), float(candidate["factor"]))


def main():
    grasps, _ = load_grasps()
    mugs = transfer_candidates(grasps, "mug")
    shared = opening._database_model
    rule_over(mugs, shared)  # the shared models built once, as a run builds them
    t_new, new = best_cpu_of(lambda: rule_over(mugs, shared), 2)
    t_old, old = best_cpu_of(lambda: rule_over(mugs, before), 1)
    assert new == old, "the answers differ"
    print(
        f"opening rule over {len(mugs)} mug candidates: models shared {t_new:.2f} s, "
        f"built at every call {t_old:.2f} s, ratio {t_new / t_old:.2f}"
    )


if __name__ == "__main__":
    main()
