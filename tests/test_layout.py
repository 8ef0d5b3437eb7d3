"""Tests of ``twr_opt.model.layout.Layout``: parsing and the geometric signs.

References
----------
MODEL.md: the dragging system has ``D`` and ``S`` behind the axle and wheel 1
on the right; the propelling system has them ahead and wheel 1 on the left.
The signs are checked against these statements, and every public entry point
that takes a layout accepts the enum and its name and rejects anything else
with a ``ValueError``.
"""

from __future__ import annotations

import pytest

from twr_opt.model.dynamics import build_dynamics
from twr_opt.model.kinematics import build_kinematics
from twr_opt.model.layout import Layout
from twr_opt.model.params import RobotParams
from twr_opt.model.robot import Robot


@pytest.mark.parametrize("value, expected", [
    ("dragging", Layout.DRAGGING), ("propelling", Layout.PROPELLING),
    ("Dragging", Layout.DRAGGING), (" PROPELLING ", Layout.PROPELLING),
    (Layout.DRAGGING, Layout.DRAGGING), (Layout.PROPELLING, Layout.PROPELLING),
])
def test_parse_accepts(value, expected):
    assert Layout.parse(value) is expected


def test_enum_values():
    assert Layout("dragging") is Layout.DRAGGING
    assert Layout("propelling") is Layout.PROPELLING
    assert Layout.DRAGGING.value == "dragging"
    assert {layout.value for layout in Layout} == {"dragging", "propelling"}


@pytest.mark.parametrize("value", ["drag", "", "pushing", "dragging-system", 1, None, 0.5])
def test_parse_rejects(value):
    with pytest.raises(ValueError, match="layout"):
        Layout.parse(value)


def test_signs_follow_model_md():
    # S and D behind the axle for dragging, ahead for propelling.
    assert Layout.DRAGGING.sign == -1 and Layout.PROPELLING.sign == 1
    # Wheel 1 on the right for dragging, on the left for propelling.
    assert Layout.DRAGGING.wheel1_side == -1 and Layout.PROPELLING.wheel1_side == 1


@pytest.mark.parametrize("value", ["dragging", Layout.PROPELLING])
def test_entry_points_accept_names_and_enums(value):
    robot = Robot(RobotParams.paper(), value)
    assert robot.layout is Layout.parse(value)
    assert set(build_kinematics(value)) == {"points", "rates"}
    assert "inverse_dynamics" in build_dynamics(value)


@pytest.mark.parametrize("builder", [build_kinematics, build_dynamics,
                                     lambda v: Robot(RobotParams.paper(), v)])
def test_entry_points_reject_unknown(builder):
    with pytest.raises(ValueError, match="layout"):
        builder("tricycle")
