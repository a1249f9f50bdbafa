"""Reason codes of the open-ended data set's segmentation failures (recoglib.openended.views)."""

import pytest

from recoglib.failures import FAILURE_CODES, failure_table
from recoglib.openended import SEGMENTATION_FAILURES, placement_failure


def _row(**kw):
    row = {"scene": 3, "object": "fork_0", "true_pixels": 600, "candidate": 0, "precision": 0.9, "recall": 0.8}
    row.update(kw)
    return row


@pytest.mark.parametrize(
    ("changes", "code"),
    [
        ({}, None),
        ({"no_table": True, "candidate": -1}, "no_table_plane"),
        ({"true_pixels": 12, "candidate": -1}, "hidden_or_out_of_view"),
        ({"candidate": -1, "precision": 0.0, "recall": 0.0}, "no_candidate"),
        ({"precision": 0.09, "recall": 1.0}, "merged_candidate"),
        ({"precision": 1.0, "recall": 0.2}, "partial_candidate"),
        ({"precision": 0.5, "recall": 0.25}, None),  # both limits are inclusive
    ],
)
def test_each_branch_of_placement_failure(changes, code):
    f = placement_failure(_row(**changes))
    assert (f.code if f else None) == code
    if f:
        assert "scene 3, fork_0" in f.message


def test_codes_are_registered_and_counted():
    assert set(SEGMENTATION_FAILURES) <= set(FAILURE_CODES)
    # the scene without a table is the table-top pipeline's own code, reused (not registered again)
    assert SEGMENTATION_FAILURES[0] == "no_table_plane" and FAILURE_CODES["no_table_plane"][0] == "tabletop"
    assert {FAILURE_CODES[c][0] for c in SEGMENTATION_FAILURES[1:]} == {"openended_segmentation"}
    rows = [_row(), _row(candidate=-1, precision=0.0, recall=0.0), _row(precision=0.1), _row(precision=0.2)]
    table = failure_table([placement_failure(r) for r in rows])
    assert table["count"].to_dict() == {"merged_candidate": 2, "no_candidate": 1}
    assert table.loc["merged_candidate", "share %"] == pytest.approx(50.0)
