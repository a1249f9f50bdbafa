"""Reason codes of the open-ended data set's segmentation failures (recoglib.openended.views)."""

import pytest

from recoglib.failures import FAILURE_CODES, failure_table
from recoglib.openended import OPENENDED_SEGMENTATION_FAILURES, placement_failure
from recoglib.scenes import MIN_IOU


def _row(**kw):
    """A score row; its IoU follows from precision and recall (IoU = 1 / (1/p + 1/r - 1)) and a match
    is the one rule of recoglib.scenes, IoU >= MIN_IOU, unless the change says otherwise."""
    row = {"scene": 3, "object": "fork_0", "true_pixels": 600, "candidate": 0, "precision": 0.9, "recall": 0.8}
    row.update(kw)
    p, r = row["precision"], row["recall"]
    row.setdefault("iou", 1.0 / (1.0 / p + 1.0 / r - 1.0) if p > 0 and r > 0 else 0.0)
    row.setdefault("matched", row["candidate"] >= 0 and row["iou"] >= MIN_IOU)
    return row


@pytest.mark.parametrize(
    ("changes", "code"),
    [
        ({}, None),
        ({"no_table": True, "candidate": -1}, "no_table_plane"),
        ({"true_pixels": 12, "candidate": -1}, "hidden_or_out_of_view"),
        ({"candidate": -1, "precision": 0.0, "recall": 0.0}, "no_candidate"),
        ({"precision": 0.09, "recall": 1.0}, "merged_candidate"),
        ({"precision": 0.45, "recall": 0.9}, "merged_candidate"),  # IoU 0.43: no match, mostly something else
        ({"precision": 1.0, "recall": 0.2}, "partial_candidate"),
        ({"precision": 1.0, "recall": 0.49}, "partial_candidate"),  # IoU 0.49 < MIN_IOU
        ({"precision": 1.0, "recall": 0.5}, None),  # IoU 0.5: the limit is inclusive
        ({"true_pixels": 30}, None),  # a small but matched object has its view
    ],
)
def test_each_branch_of_placement_failure(changes, code):
    f = placement_failure(_row(**changes))
    assert (f.code if f else None) == code
    if f:
        assert "scene 3, fork_0" in f.message


def test_codes_are_registered_and_counted():
    assert set(OPENENDED_SEGMENTATION_FAILURES) <= set(FAILURE_CODES)
    # the scene without a table is the table-top pipeline's own code, reused (not registered again)
    assert OPENENDED_SEGMENTATION_FAILURES[0] == "no_table_plane" and FAILURE_CODES["no_table_plane"][0] == "tabletop"
    assert {FAILURE_CODES[c][0] for c in OPENENDED_SEGMENTATION_FAILURES[1:]} == {"openended_segmentation"}
    rows = [_row(), _row(candidate=-1, precision=0.0, recall=0.0), _row(precision=0.1), _row(precision=0.2)]
    table = failure_table([placement_failure(r) for r in rows])
    assert table["count"].to_dict() == {"merged_candidate": 2, "no_candidate": 1}
    assert table.loc["merged_candidate", "share %"] == pytest.approx(50.0)
