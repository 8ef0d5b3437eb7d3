"""The checks of the paper's statements (``twr_opt.paper.claims``) on the paper's case."""

import math

import pytest

from twr_opt import Layout, RobotParams
from twr_opt.paper.case import PaperSettings, run_paper
from twr_opt.paper.claims import crest_changes, straight_line_rates


@pytest.fixture(scope="module")
def results():
    return run_paper(RobotParams.paper(), PaperSettings(samples=1001, gammas=(0.0,)), round_trip=False)


def test_straight_lines(results):
    """Aligned at the start: zero on the lead-in. H reaches the lead-out with the
    axle still turning: not zero there with d = l5."""
    for layout in Layout:
        lead_in, lead_out = straight_line_rates(results.case(layout, 0.0))
        assert (lead_in.segment, lead_out.segment) == ("lead-in", "lead-out")
        assert lead_in.holds and lead_in.max_dbeta == 0.0 and lead_in.max_dpsi == 0.0
        assert not lead_out.holds and lead_out.max_dbeta > 1e-2
        assert 0 < lead_out.end_heading_offset < 0.05
        assert lead_in.t_end < lead_out.t_start


def test_shorter_offset_settles_faster(results):
    short = run_paper(RobotParams.paper(), PaperSettings(samples=1001, gammas=(0.0,), track_offset=0.133),
                      round_trip=False)
    for layout in Layout:
        far = straight_line_rates(results.case(layout, 0.0))[1]
        near = straight_line_rates(short.case(layout, 0.0))[1]
        assert near.end_heading_offset < far.end_heading_offset / 10


def test_rates_change_most_at_the_crests(results):
    for layout in Layout:
        for c in crest_changes(results.case(layout, 0.0)):
            assert 0 < c.share_of_time < c.share_of_change <= 1
            assert c.concentration > 2
            assert c.peak_crest_distance < c.window
            assert c.window == pytest.approx(0.1 * 2.45)


def test_crest_positions():
    from twr_opt.paper.claims import crest_positions
    case = run_paper(RobotParams.paper(), PaperSettings(samples=201, gammas=(0.0,),
                                                        layouts=("dragging",)), round_trip=False).cases[0]
    assert crest_positions(case) == pytest.approx([2.45 / 4, 3 * 2.45 / 4])
    assert math.isclose(case.gamma, 0.0)
