"""Tests of ``twr_opt.model.params``: the paper's table, validation and N0 modes.

References
----------
- The paper's table (Noga, §6) and docs/conventions.md, typed here again: each value is
  compared with the table, not with ``RobotParams.paper``'s own dictionary.
- The validation rules stated in docs/conventions.md and the project style: every mass, inertia,
  length and radius is positive (zero allowed only where docs/conventions.md gives it a
  meaning: ``f1, f2, l2, hS``), every value finite, unknown fields rejected,
  ``l2 < l``; each error is a ``ValueError`` whose message names the field.
- ``N0 = 0.5 (m1 + m2 + m4) g`` (eq. 18), computed here by hand; the
  table's 43.35 N is this with g = 10, and follows the masses so unless set.
"""

from __future__ import annotations

import dataclasses
import math

import pytest

from twr_opt.model.params import PARAM_NAMES, RobotParams

# The table (Noga, §6), with g = 9.81 for the gravity terms (docs/conventions.md).
TABLE = dict(m1=1.5, m4=5.67, Ix1=0.00255, Iz1=0.0051, Iz4=0.154, N0=43.35, f1=0.01,
             l=0.217, l1=0.163, l2=0.07, l3=0.133, l4=0.025, l5=0.27, r=0.0825,
             r3=0.035, hS=0.1, g=9.81)
TWINS = {"m2": "m1", "Ix2": "Ix1", "Iz2": "Iz1", "f2": "f1"}

# Where zero has a meaning (docs/conventions.md): ideal rolling, S on the axle, S on the
# plane, a massless caster.
NON_NEGATIVE = ("f1", "f2", "l2", "hS", "m3")
POSITIVE = ("m1", "m2", "m4", "Ix1", "Ix2", "Iz1", "Iz2", "Iz4", "N0",
            "l", "l1", "l3", "l4", "l5", "r", "r3", "g")


def test_every_field_is_classified():
    # A new field must be added to one of the lists above, so that it is tested.
    assert sorted(POSITIVE + NON_NEGATIVE) == sorted(PARAM_NAMES)


def test_paper_table_values():
    p = RobotParams.paper()
    for name, value in TABLE.items():
        assert getattr(p, name) == value, name
    for twin, name in TWINS.items():
        assert getattr(p, twin) == TABLE[name], twin
    assert not p.n0_derived and p.n0_mode == "table" and not p.n0_pinned and not p.n0_stale
    assert p.m3 == 0.0


def test_derived_quantities():
    p = RobotParams.paper()
    assert p.mass == pytest.approx(1.5 + 1.5 + 5.67, rel=1e-15)
    assert p.h1 == pytest.approx(0.163 / 0.0825, rel=1e-15)
    assert p.static_wheel_load == pytest.approx(43.35 * (1 - 0.07 / 0.217), rel=1e-15)


def test_n0_derived_from_masses_and_g():
    p = RobotParams.paper(n0="derived")
    assert p.n0_derived
    assert p.N0 == pytest.approx(0.5 * (1.5 + 1.5 + 5.67) * 9.81, rel=1e-15)
    # The table's N0 = 43.35 N is this formula with g = 10 (docs/conventions.md).
    assert RobotParams.paper(n0="derived", g=10.0).N0 == pytest.approx(43.35, rel=1e-14)
    # An asymmetric robot: m2 enters, not 2*m1.
    q = RobotParams.paper(n0="derived", m2=2.5, m4=6.0)
    assert q.N0 == pytest.approx(0.5 * (1.5 + 2.5 + 6.0) * 9.81, rel=1e-15)


def test_twins_default_and_override():
    p = RobotParams.paper(m2=2.0, Iz2=0.006, Ix2=0.003, f2=0.02)
    assert (p.m2, p.Iz2, p.Ix2, p.f2) == (2.0, 0.006, 0.003, 0.02)
    assert (p.m1, p.Iz1, p.Ix1, p.f1) == (1.5, 0.0051, 0.00255, 0.01)
    assert p.mass == pytest.approx(1.5 + 2.0 + 5.67, rel=1e-15)


def test_frozen():
    p = RobotParams.paper()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.m1 = 2.0


def test_vector_order_and_units():
    p = RobotParams.paper(m2=1.7)
    v = p.vector()
    assert v.shape == (len(PARAM_NAMES),)
    for i, name in enumerate(PARAM_NAMES):
        assert v[i] == getattr(p, name)
        assert RobotParams.doc(name)
    units = {"m1": "kg", "m4": "kg", "Ix1": "kg m^2", "Iz4": "kg m^2", "N0": "N",
             "f1": "m", "l": "m", "r3": "m", "hS": "m", "g": "m/s^2"}
    for name, unit in units.items():
        assert RobotParams.unit(name) == unit


@pytest.mark.parametrize("name", POSITIVE)
@pytest.mark.parametrize("value", [0.0, -1.0])
def test_non_positive_rejected(name, value):
    with pytest.raises(ValueError, match=f"'{name}'"):
        RobotParams.paper(**{name: value})


@pytest.mark.parametrize("name", NON_NEGATIVE)
def test_negative_rejected_zero_accepted(name):
    with pytest.raises(ValueError, match=f"'{name}'"):
        RobotParams.paper(**{name: -1e-3})
    assert getattr(RobotParams.paper(**{name: 0.0}), name) == 0.0


@pytest.mark.parametrize("name", PARAM_NAMES)
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_rejected(name, value):
    with pytest.raises(ValueError, match=f"'{name}'"):
        RobotParams.paper(**{name: value})


@pytest.mark.parametrize("value", ["1.5", None, True, [1.5]])
def test_non_number_rejected(value):
    with pytest.raises(ValueError, match="'m4'"):
        RobotParams.paper(m4=value)


def test_non_number_rejected_in_derived_mode():
    # N0 is computed from m1 before validation: the error must still name m1.
    with pytest.raises(ValueError, match="'m1'"):
        RobotParams.paper(n0="derived", m1="heavy")


@pytest.mark.parametrize("changes", [dict(l2=0.217), dict(l2=0.3), dict(l=0.05)])
def test_l2_not_smaller_than_l(changes):
    with pytest.raises(ValueError, match="'l2'"):
        RobotParams.paper(**changes)


def test_unknown_field_from_mapping():
    with pytest.raises(ValueError, match="mass_1"):
        RobotParams.from_mapping(TABLE | {"mass_1": 1.0})
    with pytest.raises(ValueError, match="Iz3"):
        RobotParams.paper(Iz3=0.1)


def test_missing_field_from_mapping():
    values = dict(TABLE)
    del values["l4"]
    with pytest.raises(ValueError, match="l4"):
        RobotParams.from_mapping(values)


def test_bad_n0_mode():
    with pytest.raises(ValueError, match="n0"):
        RobotParams.paper(n0="measured")


def test_from_toml(tmp_path):
    path = tmp_path / "robot.toml"
    path.write_text('m4 = 6.5\nhS = 0.12\nn0 = "derived"\n')
    p = RobotParams.from_toml(path)
    assert (p.m4, p.hS, p.l) == (6.5, 0.12, 0.217)
    assert p.n0_derived
    assert p.N0 == pytest.approx(0.5 * (1.5 + 1.5 + 6.5) * 9.81, rel=1e-15)


@pytest.mark.parametrize("text, field", [
    ("mass4 = 6.5\n", "mass4"),           # unknown field
    ("m4 = -6.5\n", "m4"),                # invalid value
    ("r = 0\n", "'r'"),
    ('l1 = "wide"\n', "'l1'"),            # not a number
    ("l2 = 0.5\n", "'l2'"),               # l2 >= l
    ('n0 = "guessed"\n', "n0"),
    ("[robot]\nm1 = 1.0\n", "robot"),     # a table is an unknown field
])
def test_from_toml_invalid(tmp_path, text, field):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ValueError, match=field):
        RobotParams.from_toml(path)


def test_from_toml_unreadable(tmp_path):
    with pytest.raises(ValueError, match="not found"):
        RobotParams.from_toml(tmp_path / "missing.toml")
    path = tmp_path / "broken.toml"
    path.write_text("m1 = = 1\n")
    with pytest.raises(ValueError, match="TOML"):
        RobotParams.from_toml(path)


def test_replace_validates_again():
    p = RobotParams.paper()
    assert p.replace(hS=0.2).hS == 0.2
    with pytest.raises(ValueError, match="'m4'"):
        p.replace(m4=-1.0)
    with pytest.raises(ValueError, match="hs"):
        p.replace(hs=0.2)  # misspelt field: a ValueError, not silently ignored


def test_replace_keeps_n0_mode_consistent():
    derived = RobotParams.paper(n0="derived")
    heavier = derived.replace(m4=10.0)
    assert heavier.n0_derived
    assert heavier.N0 == pytest.approx(0.5 * (1.5 + 1.5 + 10.0) * 9.81, rel=1e-15)
    fixed = derived.replace(N0=40.0)
    assert fixed.N0 == 40.0 and not fixed.n0_derived and fixed.n0_pinned
    assert fixed.replace(m4=10.0).N0 == 40.0
    # The table's N0 follows the masses with the table's g = 10.
    table = RobotParams.paper()
    assert table.replace(m4=10.0).N0 == pytest.approx(0.5 * (1.5 + 1.5 + 10.0) * 10.0, rel=1e-15)
    assert table.replace(m4=10.0).n0_mode == "table"
    assert table.replace(m4=10.0).replace(m4=5.67).N0 == 43.35


def test_table_n0_follows_the_masses():
    assert RobotParams.paper(m4=12.0).N0 == pytest.approx(0.5 * (3.0 + 12.0) * 10.0, rel=1e-15)
    assert RobotParams.paper(m2=2.0).N0 == pytest.approx(0.5 * (1.5 + 2.0 + 5.67) * 10.0, rel=1e-15)
    # The caster's mass is not in the paper's N0 (its model has a massless caster).
    assert RobotParams.paper(m3=0.5).N0 == 43.35
    assert RobotParams.paper(m3=0.5).total_mass == pytest.approx(8.67 + 0.5, rel=1e-15)


def test_pinned_n0_with_changed_masses_is_stale():
    pinned = RobotParams.paper(N0=43.35, m4=12.0)
    assert pinned.n0_pinned and pinned.n0_stale and pinned.N0 == 43.35
    assert not RobotParams.paper(N0=43.35).n0_stale           # table masses
    assert not RobotParams.paper(m4=12.0).n0_stale            # N0 follows
    assert not RobotParams.paper(n0="derived", m4=12.0).n0_stale


def test_n0_given_with_derived_mode_rejected(tmp_path):
    with pytest.raises(ValueError, match="N0"):
        RobotParams.paper(n0="derived", N0=40.0)
    path = tmp_path / "robot.toml"
    path.write_text('m4 = 6.5\nN0 = 45.0\n')
    p = RobotParams.from_toml(path)
    assert p.N0 == 45.0 and p.n0_pinned and p.n0_stale


def test_n0_mode_checked_on_construction():
    values = {n: getattr(RobotParams.paper(), n) for n in PARAM_NAMES}
    with pytest.raises(ValueError, match="n0_mode"):
        RobotParams(**values, n0_mode="guessed")
    with pytest.raises(ValueError, match="'N0'"):
        RobotParams(**(values | {"N0": 40.0}), n0_mode="table")
    assert RobotParams(**(values | {"N0": 40.0})).n0_mode == "set"
