"""The paper's case (Noga §6): physics checks on the written CSV columns.

Each check uses its own numpy transcription of the paper's equations, not
the package's functions: kinematics eqs. (1)-(5)/(7)-(10), the path of §6,
the printed dynamics eqs. (19)/(25), the power balance of eqs. (15)-(17).
"""

import math

import numpy as np
import pytest

from twr_opt import Layout, RobotParams
from twr_opt.output.paper_files import case_csv_name, write_results
from twr_opt.paper.case import (
    CSV_COLUMNS,
    ClaimCheck,
    PaperSettings,
    check_propelling_claim,
    run_case,
    run_paper,
)
from twr_opt.paper.equations import build_paper_residuals
from twr_opt.paper.round_trip import RoundTrip, distance_to_path
from twr_opt.path.tracking import PathTracking
from twr_opt.util.quadrature import integrate

PARAMS = RobotParams.paper()
SETTINGS = PaperSettings()  # the paper's case: both layouts, gamma = pi/24 and 0, 2001 samples
A0, L, LEAD = 1.0, 2.45, 0.5
OMEGA = 2 * math.pi / L
HEADING = math.atan(A0 * OMEGA)  # of both tangent lines


@pytest.fixture(scope="module")
def results():
    return run_paper(PARAMS, SETTINGS)


@pytest.fixture(scope="module")
def csv(results, tmp_path_factory):
    """The CSV files as written, read back: {(layout, gamma): {column: array}}."""
    out = tmp_path_factory.mktemp("paper")
    write_results(results, out, figures=False)
    tables = {}
    for case in results.cases:
        path = out / case_csv_name(case)
        header = path.read_text().splitlines()[0].split(",")
        assert tuple(header) == CSV_COLUMNS
        data = np.loadtxt(path, delimiter=",", skiprows=1)
        tables[(case.layout, case.gamma)] = dict(zip(header, data.T, strict=True))
    return tables


CASES = [(layout, gamma) for layout in Layout for gamma in SETTINGS.gammas]
case_ids = [f"{lay.value}-gamma{g:.4f}" for lay, g in CASES]


@pytest.fixture(params=CASES, ids=case_ids)
def case(request, csv):
    layout, gamma = request.param
    return layout, gamma, csv[(layout, gamma)]


def e(theta):
    return np.array([np.cos(theta), np.sin(theta)])


def e_perp(theta):
    return np.array([-np.sin(theta), np.cos(theta)])


# ----------------------------------------------------------------- straight lines
def test_lead_in_line_rates_vanish(case):
    """On the lead-in line (H before the sine, x_H < 0): dbeta = dpsi = 0, psi = 0."""
    _, _, c = case
    on_line = c["x_H"] < 0
    assert on_line.sum() > 100
    assert np.max(np.abs(c["dbeta"][on_line])) < 1e-9
    assert np.max(np.abs(c["dpsi"][on_line])) < 1e-9
    assert np.max(np.abs(c["psi"][on_line])) < 1e-9
    assert np.max(np.abs(c["beta"][on_line] - HEADING)) < 1e-9


def test_lead_out_heading_converges(case):
    """On the lead-out line the heading is still converging to the line's
    (with d = 0.27 m, beta lags the path through the last crest), so dbeta
    is not zero there; it decays: |theta - beta| never grows and shrinks overall.

    From dbeta/dp = P'.e(beta + pi/2)/d = |P'| sin(theta - beta)/d on a line.
    """
    _, _, c = case
    on_line = c["x_H"] > L
    assert on_line.sum() > 100
    gap = np.abs(HEADING - c["beta"][on_line])
    assert np.all(np.diff(gap) <= 1e-15)
    assert gap[-1] < 0.5 * gap[0]
    assert np.max(np.abs(c["dbeta"][on_line])) > 1e-6  # not zero: stated, not hidden


# ----------------------------------------------------------------- kinematics
def test_kinematic_equations_hold(case):
    """Eqs. (4)-(5) (dragging) and (9)-(10) (propelling) at every sample."""
    layout, _, c = case
    P = PARAMS
    v, db, psi = c["v_A"], c["dbeta"], c["psi"]
    if layout is Layout.DRAGGING:
        dpsi = (db * (P.l * np.cos(psi) + P.l4) - v * np.sin(psi)) / P.l4           # eq. (4)
        da1, da2 = v / P.r + db * P.l1 / P.r, v / P.r - db * P.l1 / P.r           # eq. (5)
    else:
        dpsi = (db * (P.l * np.cos(psi) - P.l4) - v * np.sin(psi)) / P.l4           # eq. (9)
        da1, da2 = v / P.r - db * P.l1 / P.r, v / P.r + db * P.l1 / P.r           # eq. (10)
    da3 = v / P.r3 * np.cos(psi) + db * P.l / P.r3 * np.sin(psi)
    for name, expected in (("dpsi", dpsi), ("dalpha1", da1), ("dalpha2", da2), ("dalpha3", da3)):
        np.testing.assert_allclose(c[name], expected, rtol=0, atol=1e-10, err_msg=name)
    # The formative wheel, eq. (6): (dalpha1 + dalpha2)/2 = v_A/r.
    np.testing.assert_allclose(0.5 * (c["dalpha1"] + c["dalpha2"]), v / P.r, atol=1e-12)


def test_caster_has_no_lateral_velocity(case):
    """Eqs. (2)-(3) / (7)-(8) themselves: F = A -+ l e(beta) - l4 e(beta -+ psi) moves along
    the bracket, its velocity from the CSV rates has no component across it."""
    layout, _, c = case
    P = PARAMS
    s = -1.0 if layout is Layout.DRAGGING else 1.0
    b, psi, db, dpsi, v = c["beta"], c["psi"], c["dbeta"], c["dpsi"], c["v_A"]
    bracket = b + s * psi
    dF = v * e(b) + s * P.l * db * e_perp(b) - P.l4 * (db + s * dpsi) * e_perp(bracket)
    lateral = np.sum(dF * e_perp(bracket), axis=0)
    assert np.max(np.abs(lateral)) < 1e-10


def cumulative_simpson(y, t):
    """Integral from t[0] to t[2k], k = 0, 1, ... (uniform grid)."""
    h = t[1] - t[0]
    pieces = h / 3 * (y[0:-2:2] + 4 * y[1:-1:2] + y[2::2])
    return np.concatenate([[0.0], np.cumsum(pieces)])


def test_axle_moves_along_heading(case):
    """Eq. (1): x_A, y_A are the integrals of v_A cos(beta), v_A sin(beta) (Simpson)."""
    _, _, c = case
    t = c["t"]
    for name, f in (("x_A", np.cos), ("y_A", np.sin)):
        integral = cumulative_simpson(c["v_A"] * f(c["beta"]), t)
        np.testing.assert_allclose(c[name][::2] - c[name][0], integral, atol=2e-7, err_msg=name)


def paper_path_distance(x, y):
    """Distance bound from the path of §6: lines of slope A0*omega through (0, 0)
    and (L, 0), y = A0 sin(omega x) between (vertical offset, >= the distance)."""
    k = A0 * OMEGA
    d = np.abs(y - A0 * np.sin(OMEGA * x))
    d = np.where(x < 0, np.abs(y - k * x) / math.hypot(1, k), d)
    return np.where(x > L, np.abs(y - k * (x - L)) / math.hypot(1, k), d)


def test_tracked_point_on_path(case):
    _, _, c = case
    assert np.max(paper_path_distance(c["x_H"], c["y_H"])) < 1e-8
    d = PARAMS.l5
    np.testing.assert_allclose(c["x_H"] - c["x_A"], d * np.cos(c["beta"]), atol=1e-12)
    np.testing.assert_allclose(c["y_H"] - c["y_A"], d * np.sin(c["beta"]), atol=1e-12)


def test_starts_and_ends_at_rest(case):
    _, _, c = case
    for k in (0, -1):
        for name in ("v_A", "dv_A", "dbeta", "dpsi", "dalpha1", "dalpha2", "dalpha3"):
            assert abs(c[name][k]) < 1e-12, (name, k)
    end = np.array([L + LEAD * math.cos(HEADING), LEAD * math.sin(HEADING)])
    start = -end + np.array([L, 0.0])
    assert math.hypot(c["x_H"][0] - start[0], c["y_H"][0] - start[1]) < 1e-12
    assert math.hypot(c["x_H"][-1] - end[0], c["y_H"][-1] - end[1]) < 1e-3


# ----------------------------------------------------------------- dynamics
def test_inverse_dynamics_matches_printed_equations(case):
    """The CSV's torques and multipliers satisfy eqs. (19)/(25) as printed (1e-9 relative)."""
    layout, gamma, c = case
    n = c["t"].size
    residual = build_paper_residuals(layout).map(n)
    args = [c["beta"], c["dbeta"], c["ddbeta"], c["v_A"] / PARAMS.r, c["dv_A"] / PARAMS.r,
            np.full(n, gamma), c["M1"], c["M2"], c["lam1"], c["lam2"]]
    res = np.asarray(residual(*[a[None] for a in args], np.tile(PARAMS.vector()[:, None], (1, n))))
    scale = np.maximum(1.0, np.max(np.abs([c["M1"], c["M2"], c["lam1"], c["lam2"]]), axis=0))
    assert np.max(np.abs(res) / scale) < 1e-9


def test_wheel_loads_are_eq_18(case):
    """N1, N2 against eqs. (18)/(24) as printed."""
    layout, gamma, c = case
    P = PARAMS
    s = -1.0 if layout is Layout.DRAGGING else 1.0
    b = c["beta"]
    base = (1 - P.l2 / P.l) * math.cos(gamma)
    N1 = P.N0 * (base + s * P.hS * math.sin(gamma) * (np.sin(b) / P.l1 + np.cos(b) / P.l))
    N2 = P.N0 * (base - s * P.hS * math.sin(gamma) * (np.sin(b) / P.l1 - np.cos(b) / P.l))
    np.testing.assert_allclose(c["N1"], N1, rtol=1e-12)
    np.testing.assert_allclose(c["N2"], N2, rtol=1e-12)


def test_energy_is_the_power_balance(results, case):
    """int (M1 dalpha1 + M2 dalpha2) dt = dV + int f (N1 dalpha1 + N2 dalpha2) dt:
    the kinetic energy is zero at both ends, the constraints do no work
    (eqs. 15-17). V from eq. (16)/(22); the dissipation by the trapezoid rule,
    independent of the package's Simpson quadrature."""
    layout, gamma, c = case
    P = PARAMS
    s = -1.0 if layout is Layout.DRAGGING else 1.0
    mass = P.m1 + P.m2 + P.m4
    V = mass * P.g * math.sin(gamma) * c["x_A"] + s * P.m4 * P.g * P.l2 * math.sin(gamma) * np.cos(c["beta"])
    dissipation = np.trapezoid(P.f1 * c["N1"] * c["dalpha1"] + P.f2 * c["N2"] * c["dalpha2"], c["t"])
    expected = V[-1] - V[0] + dissipation
    energy = results.case(layout, gamma).energy
    assert energy == pytest.approx(expected, rel=1e-6)
    assert energy == pytest.approx(np.trapezoid(c["M1"] * c["dalpha1"] + c["M2"] * c["dalpha2"], c["t"]),
                                   rel=1e-6)
    if gamma == 0:  # level ground: N constant, energy = 2 f N alpha(T), the same for both layouts
        N = P.N0 * (1 - P.l2 / P.l)
        alpha_end = 0.5 * (c["alpha1"][-1] + c["alpha2"][-1])
        assert energy == pytest.approx(2 * P.f1 * N * alpha_end, rel=1e-7)  # Simpson across the ramp kinks


def test_summary_figures(results, case):
    layout, gamma, c = case
    r = results.case(layout, gamma)
    for q in ("M1", "M2", "lam1", "lam2"):
        assert r.peaks[q] == np.max(np.abs(c[q]))
    for q in ("M1", "M2"):
        assert r.rms[q] == pytest.approx(np.sqrt(np.mean(c[q] ** 2)), rel=1e-3)
    assert r.duration == pytest.approx(c["t"][-1])


# ----------------------------------------------------------------- round trip
def test_round_trip_within_a_millimetre(results):
    for c in results.cases:
        rt = c.round_trip
        assert rt.max_path_distance < 1e-3, (c.layout, c.gamma, rt.max_path_distance)
        assert rt.reference_mismatch < 1e-8
        assert rt.dbeta[0] == 0 and rt.dalpha[0] == 0
        # The simulated point ends where the path ends.
        end = results.path.end
        assert math.hypot(rt.x_H[-1] - end[0], rt.y_H[-1] - end[1]) < 1e-3


def test_round_trip_has_teeth():
    """Simulating a robot 10 % heavier than the torques were computed for
    leaves the path by far more than a millimetre."""
    settings = PaperSettings(samples=201)
    case = run_case(PARAMS, "dragging", 0.0, settings, round_trip=False)
    tracking = PathTracking(case.path, PARAMS, "dragging")
    heavy = PARAMS.replace(m4=1.1 * PARAMS.m4)
    check = RoundTrip(tracking, case.profile, case.trajectory.t, plant=heavy).run(0.0)
    assert check.max_path_distance > 1e-2


def test_distance_to_path_recovers_normal_offsets(results):
    path = results.path
    p = np.linspace(0.05, path.p_end - 0.05, 200)
    g = path.sample(p)
    tangent = g["dP"] / np.linalg.norm(g["dP"], axis=1)[:, None]
    normal = np.column_stack([-tangent[:, 1], tangent[:, 0]])
    offset = np.linspace(-0.01, 0.01, p.size)  # well inside the 0.152 m radius of curvature
    distance, foot = distance_to_path(path, g["P"] + offset[:, None] * normal, p + 0.01)
    np.testing.assert_allclose(distance, np.abs(offset), atol=1e-12)
    np.testing.assert_allclose(foot, p, atol=1e-9)


# ----------------------------------------------------------------- claim and settings
def test_claim_reports_what_is_found(results):
    claim = results.claim()
    for q, rows in claim.comparisons.items():
        assert len(rows) == 2
        for gamma, drag, prop in rows:
            assert drag == results.case("dragging", gamma).peaks[q]
            assert prop == results.case("propelling", gamma).peaks[q]
        assert claim.holds(q) == all(prop > drag * (1 + 1e-9) for _, drag, prop in rows)
    line = claim.line()
    assert line.startswith("paper's claim")
    for q in ("M1", "M2", "lam1", "lam2"):
        assert (f"{q} holds" in line) == claim.holds(q)


def test_claim_wording():
    holds = ClaimCheck({"M1": [(0.0, 1.0, 2.0)]})
    assert "holds for these settings: M1 holds" in holds.line()
    mixed = ClaimCheck({"M1": [(0.1, 1.0, 2.0), (0.0, 3.0, 2.0)]})
    assert "does not hold in full" in mixed.line() and "M1 does not hold (lower at gamma = 0)" in mixed.line()
    # Peaks equal to rounding (the extremum on a straight stretch) are not "higher".
    tie = ClaimCheck({"lam1": [(0.0, 2.8346558308115890, 2.8346558308115917)]})
    assert not tie.holds("lam1") and "lam1 does not hold (equal at gamma = 0)" in tie.line()
    assert "not checked" in check_propelling_claim([]).line()


@pytest.mark.parametrize("field, value", [
    ("amplitude", 0.0), ("period", -1.0), ("speed", 0.0), ("track_offset", 0.0),
    ("track_offset", -0.2), ("lead_in", -0.1), ("amplitude", math.nan), ("speed", math.inf),
    ("samples", 2), ("gammas", (math.pi / 2,)), ("gammas", (0.0, 0.0)), ("layouts", ("sideways",)),
])
def test_settings_are_validated(field, value):
    with pytest.raises(ValueError):
        PaperSettings(**{field: value})


def test_phase_longer_than_run():
    with pytest.raises(ValueError, match="longer than the run"):
        run_case(PARAMS, "dragging", 0.0, PaperSettings(take_off=60.0, samples=101), round_trip=False)


def test_integrate_simpson():
    t = np.linspace(0.0, 2.0, 11)
    assert integrate(t**3, t) == pytest.approx(4.0, rel=1e-14)
    t = np.linspace(0.0, 2.0, 12)  # even count: trapezoid on the last interval
    assert integrate(t**2, t) == pytest.approx(8 / 3, rel=1e-3)
