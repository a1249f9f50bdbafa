"""recoglib.tasknet.execution_summary and the chapter-9 figures drawn at the book's column width."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

from recoglib.plotting import COLUMN_WIDTH_IN  # noqa: E402
from recoglib.tasknet import CHOICES, TASKS, draw_execution_rates, execution_summary  # noqa: E402


def _trials() -> pd.DataFrame:
    """Two scenes, pouring only: scene 1's mug poured by every choice, scene 2's bottle by none but the
    tie-break; the order puts the mug first in scene 1, the bottle (rank 1 by the vector only) in scene 2."""
    rows = []
    for scene, obj, ok, rank, rank_vector in [(1, "mug", True, 1, 1), (2, "bottle", False, 2, 1)]:
        for choice in CHOICES:
            success = ok or choice == "task-aware, label tie-break"
            grasp = "g1" if choice != "task-aware, label tie-break" else "g2"
            rows.append(
                dict(
                    scene=scene,
                    task="pouring",
                    object=obj,
                    choice=choice,
                    success=success,
                    grasp=grasp,
                    rank=rank,
                    rank_vector=rank_vector,
                )
            )
    return pd.DataFrame(rows)


def test_rates_end_to_end_and_shared_grasps():
    s = execution_summary(_trials())
    assert list(s.rates.index) == list(TASKS)
    assert list(s.rates.columns) == [*CHOICES, "end to end"]
    assert s.rates.loc["pouring", "task-aware"] == 0.5
    assert s.rates.loc["pouring", "task-aware, label tie-break"] == 1.0
    # end to end by rank: scene 1's first object is served, scene 2 puts no trial's object first
    assert s.rates.loc["pouring", "end to end"] == 0.5
    assert s.end_to_end[("task-aware, label tie-break", "rank_vector")].tolist() == [True, True]
    assert list(s.requests) == [(1, "pouring"), (2, "pouring")]
    assert s.same_grasp == 1.0
    assert s.overall["task-blind"] == 0.5


@pytest.mark.parametrize(
    "bad, message",
    [
        (pd.DataFrame(), "non-empty DataFrame"),
        ("trials", "non-empty DataFrame"),
        (_trials().drop(columns="rank"), "lacks the columns \\['rank'\\]"),
        (_trials()[lambda t: t.choice != "task-blind"], "no rows of the choices \\['task-blind'\\]"),
    ],
)
def test_bad_trials_are_refused(bad, message):
    with pytest.raises(ValueError, match=message):
        execution_summary(bad)


def test_rates_figure_is_the_column_wide():
    ax = draw_execution_rates(execution_summary(_trials()).rates)
    assert ax.figure.get_size_inches()[0] == pytest.approx(COLUMN_WIDTH_IN)
    plt.close(ax.figure)
    with pytest.raises(ValueError, match="lacks the columns"):
        draw_execution_rates(pd.DataFrame({"task-aware": [0.5]}))
