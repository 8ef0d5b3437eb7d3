"""The dense check's peaks between the samples (``util.peaks``): exact for a parabola,
third order for a smooth bump, and on optimal profiles, with the scheme's samples an
interval (``Collocation.dense_per_interval``), closer to the peak found with 401
samples an interval than 21 plain samples are."""

import math
import shutil
from functools import cache

import numpy as np
import pytest

from twr_opt import Layout, RobotParams
from twr_opt.ocp import PathDynamics, VelocityProfileProblem
from twr_opt.ocp.conic_min_time import ConicMinTime
from twr_opt.path.geometry import paper_path
from twr_opt.path.tracking import PathTracking
from twr_opt.util import c_library
from twr_opt.util.c_library import native_allowed
from twr_opt.util.peaks import abs_peak, interval_peaks, numpy_peak, peak, peak_rows
from twr_opt.util.peaks_c import native_peak


def sampled(f, edges, m):
    """``f`` at ``m`` evenly spaced times in each interval of ``edges``, ends included."""
    t = edges[:-1, None] + np.diff(edges)[:, None] * np.linspace(0.0, 1.0, m)[None, :]
    return t.ravel(), f(t.ravel())


def test_a_parabola_peaks_exactly_at_its_vertex():
    edges = np.array([0.0, 1.0, 2.0])
    _, y = sampled(lambda t: 3.0 - 40.0 * (t - 0.537) ** 2, edges, 11)
    peaks, index = interval_peaks(y, 11)
    assert peaks[0] == pytest.approx(3.0, abs=1e-12)
    assert index[0] == 5  # the largest sample, t = 0.5
    assert peaks[1] == pytest.approx(y[11], abs=0)  # falling all through: its first sample


def test_a_smooth_bump_wherever_it_lies():
    """The worst miss over 400 placements of a sine's peak in one interval (next to
    either end too) falls faster than the spacing cubed; the plain sample's as its square."""
    phases = np.linspace(0.0, 2.0 * np.pi, 400, endpoint=False)
    placed = ((np.pi / 2 - phases) % (2.0 * np.pi)) / 7.0 < 1.0  # the peak inside [0, 1]
    refined, plain = [], []
    for m in (11, 21, 41, 81):
        t = np.linspace(0.0, 1.0, m)
        y = np.sin(7.0 * t[None, :] + phases[placed, None])
        refined.append(np.max(np.abs(1.0 - peak(y, m)[0])))
        plain.append(np.max(1.0 - y.max(axis=1)))
    refined, plain = np.array(refined), np.array(plain)
    assert np.all(refined < 0.1 * plain), refined / plain  # measured: 0.09, 0.02, 0.006, 0.001
    assert np.all(np.log2(refined[:-1] / refined[1:]) > 3.0), refined  # measured: 3.9, 4.0, 4.0
    assert np.all(np.log2(plain[:-1] / plain[1:]) < 2.2)


def test_masked_samples_and_several_series():
    edges = np.linspace(0.0, 1.0, 5)
    _, y = sampled(lambda t: np.cos(9.0 * t), edges, 11)
    masked = np.where(np.arange(y.size) % 3 == 0, -np.inf, y)
    both = np.stack([y, masked, np.full(y.size, -np.inf)])
    top, index = peak(both, 11)
    assert top[0] == pytest.approx(1.0, abs=1e-12) and np.isfinite(top[1]) and top[2] == -np.inf
    assert top[1] <= 1.0 + 1e-12 and masked[index[1]] > -np.inf
    assert abs_peak(-y, 11) == pytest.approx(1.0, abs=1e-12)
    with pytest.raises(ValueError, match="per_interval"):
        interval_peaks(y, 2)


@cache
def profiles():
    out = []
    for layout in (Layout.DRAGGING, Layout.PROPELLING):
        dynamics = PathDynamics(PathTracking(paper_path(), RobotParams.paper(), layout))
        out.append(ConicMinTime(dynamics, intervals=100).solve(gamma=math.pi / 24, torque_limit=2.0,
                                                               wheel_speed_limit=15.0))
        out.append(VelocityProfileProblem(dynamics, "min-time", intervals=60, scheme="hermite-simpson")
                   .solve(gamma=math.pi / 24, torque_limit=2.0, wheel_speed_limit=15.0))
        out.append(VelocityProfileProblem(dynamics, "min-torque", intervals=200)
                   .solve(gamma=math.pi / 24, duration=20.0))
    assert all(r.success for r in out), [r.message for r in out]
    return out


def _worst(profile, m, refine):
    edges = np.asarray(profile.node_times)
    _, h = sampled(lambda t: profile.sample(t), edges, m)
    series = np.stack([h["M1"], -h["M1"], h["M2"], -h["M2"], h["dalpha1"], h["dalpha2"], h["mu1"], h["mu2"]])
    if refine:
        return peak(series, m)[0]
    return np.max(series.reshape(series.shape[0], -1, m), axis=(1, 2))


@pytest.mark.parametrize("k", range(6))
def test_on_optimal_profiles_closer_than_21_plain_samples(k):
    profile = profiles()[k]
    truth = _worst(profile, 401, refine=False)
    ours = _worst(profile, profile.dense_per_interval, refine=True)
    plain = _worst(profile, 21, refine=False)
    scale = np.abs(truth)
    # Measured (conic N = 100 and trapezoidal min-torque N = 200 with 7 samples, hermite-simpson
    # with 11): within 3.7e-5 of each peak; 21 plain within 8.5e-4 (below the truth).
    assert profile.dense_per_interval == (11 if profile.scheme == "hermite-simpson" else 7)
    assert np.all(np.abs(ours - truth) <= 4e-5 * scale), (ours - truth) / scale
    assert np.max(np.abs(ours - truth) / scale) <= np.max(np.abs(plain - truth) / scale) + 1e-9


def _series(rng, kind, rows, n, m):
    """Test series of several kinds: noise, smooth, tied values, flat, masked, sparse."""
    t = np.linspace(0.0, 1.0, n)
    if kind == "noise":
        return rng.normal(size=(rows, n))
    if kind == "smooth":
        return np.sin(rng.uniform(1, 30, (rows, 1)) * t + rng.uniform(0, 6, (rows, 1)))
    if kind == "tied":
        return np.round(rng.normal(size=(rows, n)), 1)
    if kind == "flat":
        return np.ones((rows, n)) * rng.normal(size=(rows, 1))
    if kind == "masked":
        q = np.sin(rng.uniform(1, 30, (rows, 1)) * t)
        q[rng.random(q.shape) < 0.2] = -np.inf
        return q
    q = np.full((rows, n), -np.inf)  # sparse: mostly masked
    q[rng.random(q.shape) < 0.05] = 1.0
    return q


@pytest.mark.parametrize("kind", ["noise", "smooth", "tied", "flat", "masked", "sparse"])
def test_native_peaks_equal_numpys_bit_for_bit(kind):
    rng = np.random.default_rng(len(kind))
    for _ in range(300):
        m, intervals, rows = int(rng.integers(3, 13)), int(rng.integers(1, 40)), int(rng.integers(1, 6))
        q = _series(rng, kind, rows, m * intervals, m)
        for samples in (q, q[0], np.stack([q, -q])):  # 1-D and 3-D too
            fast, slow = peak(samples, m), numpy_peak(samples, m)
            assert fast[0].shape == slow[0].shape
            np.testing.assert_array_equal(fast[0], slow[0])
            np.testing.assert_array_equal(fast[1], slow[1])


@pytest.mark.skipif(shutil.which("cc") is None or not native_allowed(),
                    reason="no C compiler, or TWR_OPT_NATIVE=0")
def test_native_peaks_are_in_use_and_leave_nan_and_inf_to_numpy():
    q = np.sin(np.linspace(0.0, 9.0, 77))
    assert native_peak(q, 7) is not None
    for bad in (np.nan, np.inf):
        odd = q.copy()
        odd[30] = bad
        assert native_peak(odd, 7) is None
        top, index = peak(odd, 7)
        expected = numpy_peak(odd, 7)
        np.testing.assert_array_equal(top, expected[0])
        assert index == expected[1]


def test_peaks_without_a_compiler(monkeypatch, tmp_path):
    monkeypatch.setenv("CC", "/nonexistent/cc")
    monkeypatch.setenv("TWR_OPT_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(c_library, "_FUNCTIONS", {})  # asked again: it cannot compile
    q = np.cos(np.linspace(0.0, 9.0, 77))
    assert native_peak(q, 7) is None
    assert peak(q, 7)[0] == numpy_peak(q, 7)[0] == pytest.approx(1.0, abs=1e-12)


def test_rows_read_in_place_equal_the_peaks_of_their_series():
    """``peak_rows`` (signs and masks, nothing copied) against ``peak`` of the series built."""
    rng = np.random.default_rng(9)
    for m in (3, 7, 11):
        x, y, load = (np.sin(rng.uniform(1, 30) * np.linspace(0.0, 1.0, 40 * m) + rng.uniform(0, 6))
                      for _ in range(3))
        rows = [(x, 1.0, None), (x, -1.0, None), (y, 1.0, load), (y, -1.0, load > 0)]
        built = np.stack([x, -x, np.where(load > 0, y, -np.inf), np.where(load > 0, -y, -np.inf)])
        fast, slow = peak_rows(rows, m), numpy_peak(built, m)
        np.testing.assert_array_equal(fast[0], slow[0])
        np.testing.assert_array_equal(fast[1], slow[1])
    with pytest.raises(ValueError, match="one length"):
        peak_rows([(x, 1.0, None), (x[:-1], 1.0, None)], 3)
    with pytest.raises(ValueError, match="1 or -1"):
        peak_rows([(x, 2.0, None)], 3)
