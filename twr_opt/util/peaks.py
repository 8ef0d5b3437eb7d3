"""The largest value of a smooth function sampled evenly on each interval.

A sampled maximum misses the peak between two samples by up to about
``|f''| dt^2 / 8``; the parabola through three neighbouring samples around it
(its vertex: sub-sample peak interpolation) misses it by a term of third order
in ``dt``. Every three neighbours of an interval are tried, so a peak is found
wherever it lies, next to an interval's end from the end and the two samples
before it: a node may be a kink (the controls' polynomials change there), so
no parabola spans one. On the dense check of optimal
profiles, 11 samples an interval refined this way (7 on the trapezoidal grid)
find the peaks within 4e-5 of 401 samples, where 21 plain samples miss them by
up to 8.5e-4 (``tests/test_util_peaks.py``).

``peak`` and ``peak_rows`` (series read where they lie, with a sign and a mask) run
as native code where a C compiler is (``util.peaks_c``: the same numbers), numpy
(``numpy_peak``) elsewhere.
"""

from __future__ import annotations

import numpy as np

from .peaks_c import native_peak, native_peak_rows

__all__ = ["interval_peaks", "peak", "peak_rows", "stacked", "numpy_peak", "abs_peak"]


def interval_peaks(samples, per_interval: int) -> tuple[np.ndarray, np.ndarray]:
    """Each interval's largest value, refined between the samples.

    Parameters
    ----------
    samples : array (..., N * per_interval)
        ``per_interval`` samples of each interval in turn, evenly spaced in
        time, its ends included (smooth inside an interval; a kink at a node
        is harmless); leading axes are separate series. ``-inf`` marks a
        sample that does not count.
    per_interval : int
        Samples an interval, at least 3.

    Returns
    -------
    peaks : array (..., N)
        The largest of the samples and of the vertices of the parabolas through
        every three neighbouring samples that bend down and peak between
        the outer two.
    index : array of int (..., N)
        The largest sample of each interval (an index along the last axis of ``samples``).
    """
    q = np.asarray(samples, dtype=float)
    if per_interval < 3:
        raise ValueError(f"per_interval must be at least 3, got {per_interval}")
    lead, n = q.shape[:-1], q.shape[-1]
    rows = q.reshape(-1, per_interval)  # one row per interval of every series
    j = np.argmax(rows, axis=1)
    cols = np.ascontiguousarray(rows.T)  # one column per interval: the reductions run across them
    # The parabola through every three neighbouring samples of an interval: its vertex,
    # where it bends down and the vertex lies within the three (no parabola spans a node).
    before, at, after = cols[:-2], cols[1:-1], cols[2:]
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):  # masked (-inf) samples
        down = 2.0 * at - before - after  # minus the second difference: > 0 where it bends down
        rise = after - before
        gain = rise * rise / (8.0 * down)  # the vertex over the middle sample
        # |offset| <= 1 (rise^2 <= 4 down^2); NaN and infinite (masked) gains fail the test
        gain[~((down > 0.0) & (gain <= 0.5 * down))] = -np.inf
        peaks = np.maximum(cols.max(axis=0), (at + gain).max(axis=0))
    shape = (*lead, n // per_interval)
    return peaks.reshape(shape), (np.arange(rows.shape[0]) % shape[-1] * per_interval + j).reshape(shape)


def peak(samples, per_interval: int) -> tuple[np.ndarray, np.ndarray]:
    """The largest value of each series over all its intervals (``interval_peaks``)
    and the index of the largest sample of that interval: arrays of the leading shape
    (as native code where it can be: ``util.peaks_c``, the same numbers)."""
    q = np.asarray(samples, dtype=float)
    if per_interval >= 3 and q.ndim and q.shape[-1] and q.shape[-1] % per_interval == 0:
        found = native_peak(q, per_interval)
        if found is not None:
            return found
    return numpy_peak(q, per_interval)


def peak_rows(rows, per_interval: int) -> tuple[np.ndarray, np.ndarray]:
    """``peak`` of the series ``sign * x``, ``-inf`` where ``mask`` (if not None) is not
    positive, of each ``(x, sign, mask)`` of ``rows`` (1-D arrays of one length, ``sign``
    1 or -1): read where they lie, not copied into one array first (natively where it can be)."""
    rows = [(np.ascontiguousarray(x, dtype=float), float(sign),
             None if mask is None else np.ascontiguousarray(mask, dtype=float)) for x, sign, mask in rows]
    n = rows[0][0].size if rows else 0
    if not rows or any(x.ndim != 1 or x.size != n or (mask is not None and mask.shape != x.shape)
                       or sign not in (1.0, -1.0) for x, sign, mask in rows):
        raise ValueError("rows must be (x, 1 or -1, mask or None) of 1-D arrays of one length")
    if per_interval >= 3 and n and n % per_interval == 0:
        found = native_peak_rows(rows, per_interval)
        if found is not None:
            return found
    return numpy_peak(stacked(rows), per_interval)


def stacked(rows) -> np.ndarray:
    """The series of ``rows`` (``peak_rows``) as one array, a row each."""
    return np.stack([sign * np.asarray(x, dtype=float) if mask is None
                     else np.where(np.asarray(mask) > 0, sign * np.asarray(x, dtype=float), -np.inf)
                     for x, sign, mask in rows])


def numpy_peak(samples, per_interval: int) -> tuple[np.ndarray, np.ndarray]:
    """``peak`` in numpy alone (its reference, and where native code is unavailable)."""
    peaks, index = interval_peaks(samples, per_interval)
    lead = peaks.shape[:-1]
    peaks, index = peaks.reshape(-1, peaks.shape[-1]), index.reshape(-1, peaks.shape[-1])
    rows, worst = np.arange(peaks.shape[0]), np.argmax(peaks, axis=1)
    return peaks[rows, worst].reshape(lead), index[rows, worst].reshape(lead)


def abs_peak(samples, per_interval: int) -> float:
    """The largest ``|value|`` over every series and interval (the peaks of the
    values and of their negatives: each is smooth where ``|value|`` is large)."""
    q = np.asarray(samples, dtype=float)
    return float(np.max(peak(np.stack([q, -q]), per_interval)[0]))
