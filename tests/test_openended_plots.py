"""recoglib.openended.plot_session_frames: replayed frames at the book's column width."""

from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from recoglib.openended import plot_session_frames  # noqa: E402
from recoglib.plotting import COLUMN_WIDTH_IN  # noqa: E402


def _frame(note: str):
    return SimpleNamespace(
        rgb=np.zeros((48, 64, 3), dtype=np.uint8),
        tids=[1],
        boxes=[(5, 5, 20, 20)],
        answers=["Mug"],
        instructor=[],
        arm_pixels=None,
        note=note,
    )


def test_frames_two_to_a_row_at_the_column_width():
    session = [_frame(f"({c})") for c in "abcde"]
    fig = plot_session_frames(session, [0, 2, 4])
    assert fig.get_size_inches()[0] == pytest.approx(COLUMN_WIDTH_IN)
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert titles == ["frame 1 (a)", "frame 3 (c)", "frame 5 (e)"]
    assert len(fig.axes) == 4 and not fig.axes[3].axison  # the fourth panel is left empty
    plt.close(fig)


@pytest.mark.parametrize(
    "frames, ncols, message",
    [([], 2, "at least one frame"), ([7], 2, "between 0 and 1"), ([0], 0, "ncols must be")],
)
def test_bad_arguments_are_refused(frames, ncols, message):
    with pytest.raises(ValueError, match=message):
        plot_session_frames([_frame("(a)"), _frame("(b)")], frames, ncols=ncols)
