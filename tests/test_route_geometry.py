"""Route segments against closed forms: clothoids against Fresnel integrals, arcs
against the circle, lines, the turned sine; the paper's route file against
``paper_path()``.

The Fresnel reference is a power series summed in 60-digit decimal
arithmetic (independent of the Gauss-Legendre quadrature of the segment);
``scipy.special.fresnel`` is a second reference where scipy is installed.
"""

import cmath
import math
from decimal import Decimal, getcontext
from pathlib import Path as FilePath

import numpy as np
import pytest

from twr_opt.path import Clothoid, Path, Route, paper_path
from twr_opt.path.clothoid import MAX_CLOTHOID_TURN

ROUTES = FilePath(__file__).resolve().parents[1] / "examples" / "routes"


def _series(x: float, a: float) -> complex:
    """``int_0^x exp(i a v^2 / 2) dv = sum_n (i a/2)^n x^(2n+1) / (n! (2n+1))``, 60 digits."""
    getcontext().prec = 60
    X, half = Decimal(x), Decimal(a) / 2
    re, im = Decimal(0), Decimal(0)
    term = X  # (a/2)^n x^(2n+1) / n!
    for n in range(400):
        value = term / (2 * n + 1)
        if n % 4 == 0:
            re += value
        elif n % 4 == 1:
            im += value
        elif n % 4 == 2:
            re -= value
        else:
            im -= value
        term = term * half * X * X / (n + 1)
        if n > 10 and abs(term) < Decimal(10) ** -50:
            break
    return complex(float(re), float(im))


def clothoid_reference(start, heading, k0, k1, length, s) -> np.ndarray:
    """Points (n, 2) at arc lengths ``s`` by completing the square in the phase:
    ``theta(u) = heading - k0^2/(2a) + a (u + k0/a)^2 / 2`` with ``a = (k1 - k0)/L``."""
    a = (k1 - k0) / length
    shift = k0 / a
    rot = cmath.exp(1j * (heading - k0**2 / (2 * a)))
    base = _series(shift, a)
    z = np.array([complex(*start) + rot * (_series(si + shift, a) - base) for si in np.atleast_1d(s)])
    return np.column_stack([z.real, z.imag])


CLOTHOIDS = [  # start, heading, k0, k1, length
    ((0.0, 0.0), 0.0, 0.0, 1.25, 0.6),
    ((1.0, -2.0), 0.7, 0.5, -1.5, 1.3),
    ((-0.3, 0.4), -2.0, -2.0, 3.0, 2.0),
    ((0.0, 0.0), 1.0, 0.0, 6.0, 3.0),   # a spiral turning 9 rad
]


@pytest.mark.parametrize("start, heading, k0, k1, length", CLOTHOIDS)
def test_clothoid_positions_match_fresnel_integrals(start, heading, k0, k1, length):
    seg = Clothoid(start, heading, length, k0, k1)
    s = np.linspace(0.0, length, 7)
    ref = clothoid_reference(start, heading, k0, k1, length, s)
    path = Path([seg])
    assert np.max(np.abs(path.sample(s)["P"] - ref)) < 5e-14 * max(1.0, length)
    assert np.max(np.abs(seg.points(s) - ref)) < 5e-14 * max(1.0, length)


@pytest.mark.parametrize("start, heading, k0, k1, length", CLOTHOIDS)
def test_clothoid_tangent_and_curvature_by_ad_are_the_closed_forms(start, heading, k0, k1, length):
    path = Path([Clothoid(start, heading, length, k0, k1)])
    s = np.linspace(0.0, length, 11)
    g = path.sample(s)
    theta = heading + k0 * s + 0.5 * (k1 - k0) / length * s**2
    assert np.max(np.abs(np.remainder(g["theta"] - theta + np.pi, 2 * np.pi) - np.pi)) < 1e-13
    assert np.max(np.abs(np.linalg.norm(g["dP"], axis=1) - 1.0)) < 1e-13
    assert np.max(np.abs(g["kappa"] - (k0 + (k1 - k0) * s / length))) < 1e-11 * max(1.0, abs(k1))


def test_clothoid_against_scipy_fresnel():
    special = pytest.importorskip("scipy.special")
    a, length = 2.5, 1.7  # from zero curvature: x = sqrt(pi/a) C(s sqrt(a/pi)), y likewise with S
    s = np.linspace(0.0, length, 9)
    S, C = special.fresnel(s * math.sqrt(a / math.pi))
    ref = math.sqrt(math.pi / a) * np.column_stack([C, S])
    got = Path([Clothoid((0.0, 0.0), 0.0, length, 0.0, a * length)]).sample(s)["P"]
    assert np.max(np.abs(got - ref)) < 1e-14


def test_clothoid_refuses_bad_input():
    for kwargs, field in (({"length": 0.0}, "length"), ({"length": -1.0}, "length"),
                          ({"curvature_end": math.nan}, "curvature_end"),
                          ({"curvature_end": MAX_CLOTHOID_TURN + 1.0}, "split")):
        args = {"start": (0.0, 0.0), "heading": 0.0, "length": 1.0, "curvature_start": 0.0,
                "curvature_end": 1.0} | kwargs
        with pytest.raises(ValueError, match=field):
            Clothoid(**args)


def test_line_arc_line_against_the_circle():
    route = Route.from_dict({"start": [0.5, -1.0], "heading": "pi/6", "segment": [
        {"type": "line", "length": 1.2}, {"type": "arc", "radius": 0.8, "angle": "-2*pi/3"},
        {"type": "line", "length": 0.4}]}, track_offset=None)
    h = math.pi / 6
    e = np.array([math.cos(h), math.sin(h)])
    s = np.linspace(0.0, 1.2, 5)
    assert np.max(np.abs(route.sample(s)["P"] - (np.array([0.5, -1.0]) + s[:, None] * e))) < 1e-14
    corner = np.array([0.5, -1.0]) + 1.2 * e
    centre = corner + 0.8 * np.array([math.sin(h), -math.cos(h)])  # right of the heading
    u = np.linspace(0.0, 0.8 * 2 * math.pi / 3, 9)
    g = route.sample(1.2 + u)
    assert np.max(np.abs(np.linalg.norm(g["P"] - centre, axis=1) - 0.8)) < 1e-14
    assert np.max(np.abs(g["theta"][:-1] - (h - u[:-1] / 0.8))) < 1e-13
    assert np.max(np.abs(g["kappa"][:-1] + 1 / 0.8)) < 1e-12
    assert route.length == pytest.approx(1.2 + 0.8 * 2 * math.pi / 3 + 0.4, rel=1e-15)
    # The line after it leaves with the arc's end heading, from its end point.
    end = centre + 0.8 * np.array([math.cos(h + math.pi / 2 - 2 * math.pi / 3),
                                   math.sin(h + math.pi / 2 - 2 * math.pi / 3)])
    h_end = h - 2 * math.pi / 3
    assert np.max(np.abs(route.end - (end + 0.4 * np.array([math.cos(h_end), math.sin(h_end)])))) < 1e-14
    # A line joined to an arc is a curvature jump: allowed and reported.
    jumps = [x for j in route.curvature_jumps for x in (j.p, j.before, j.after)]
    assert jumps == pytest.approx([1.2, 0.0, -1 / 0.8, 1.2 + 0.8 * 2 * math.pi / 3, -1 / 0.8, 0.0])


@pytest.mark.parametrize("amplitude, heading, cycles", [(1.0, 0.3, 1.0), (-0.4, -2.0, 1.5), (0.7, 2.5, 0.5)])
def test_turned_sine_is_the_sine_in_its_own_frame(amplitude, heading, cycles):
    period = 2.0
    route = Route.from_dict({"start": [1.0, 2.0], "heading": heading, "segment": [
        {"type": "sine", "amplitude": amplitude, "period": period, "cycles": cycles}]}, track_offset=None)
    slope = amplitude * 2 * math.pi / period
    axis = heading - math.atan(slope)
    P = route.sample(np.linspace(0.0, route.p_end, 101))["P"] - [1.0, 2.0]
    x = P @ [math.cos(axis), math.sin(axis)]
    y = P @ [-math.sin(axis), math.cos(axis)]
    assert np.max(np.abs(y - amplitude * np.sin(2 * math.pi * x / period))) < 1e-14
    assert x[-1] == pytest.approx(cycles * period, abs=1e-14)
    g = route.sample([0.0, route.p_end])  # |dP/dp| = 1 at the inflections, the tangent as given
    assert np.linalg.norm(g["dP"], axis=1) == pytest.approx([1.0, 1.0], abs=1e-15)
    assert g["theta"][0] == pytest.approx(heading, abs=1e-14)
    # Arc length: Simpson on 20001 points of sqrt(1 + y'^2) over x (an independent route to it).
    xs = np.linspace(0.0, cycles * period, 20001)
    f = np.sqrt(1 + (slope * np.cos(2 * math.pi * xs / period)) ** 2)
    simpson = (xs[1] - xs[0]) / 3 * (f[0] + f[-1] + 4 * f[1:-1:2].sum() + 2 * f[2:-1:2].sum())
    assert route.length == pytest.approx(simpson, rel=1e-12)
    assert route.curvature_max == pytest.approx(abs(amplitude) * (2 * math.pi / period) ** 2, rel=1e-9)


def test_paper_route_file_is_paper_path():
    route = Route.from_toml(ROUTES / "paper.toml")
    paper = paper_path()
    c = math.hypot(1.0, 2 * math.pi / 2.45)  # route p = c * paper p (the paper's p is x)
    assert route.breakpoints == pytest.approx(c * paper.breakpoints, rel=1e-14, abs=1e-15)
    p = np.linspace(0.0, paper.p_end, 2001)
    a, b = route.sample(c * p), paper.sample(p)
    assert np.max(np.abs(a["P"] - b["P"])) < 1e-13
    assert np.max(np.abs(a["theta"] - b["theta"])) < 1e-13
    assert np.max(np.abs(a["kappa"] - b["kappa"])) < 1e-10
    assert not route.curvature_jumps
    # The conventions' numbers: one period 4.85 m of arc, min radius 0.152 m at the crests.
    assert route.length - 1.0 == pytest.approx(4.85, abs=0.005)
    assert 1 / route.curvature_max == pytest.approx(0.152, abs=0.0005)
    assert route.gammas == pytest.approx((math.pi / 24,) * 3)
