"""peaks.column_peaks: the phase peaks of many scalar columns at once.

Outside truths: on quadratic pieces both of its corrections are exact (the parabola
through three samples of a parabola is that parabola, and so is the extrapolation to a
piece's end), so the peaks are the pieces' analytic maxima however coarse the samples;
and column by column it is :func:`sim_backend.peaks.phase_peaks` of that column.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from sim_backend import peaks


def test_quadratic_pieces_give_their_analytic_peaks_between_samples_and_at_the_corners():
    t = np.arange(0.0, 1.0 + 1e-12, 0.05)
    corner = 0.4321  # falls between samples, as a ramp's corner does
    # column 0: a parabola with its top inside the first piece, between samples;
    # column 1: rising into the corner, then falling: its peak is the corner's one-sided value;
    # column 2: negative values whose largest magnitude is a trough inside the second piece
    first = np.column_stack([2.0 - 30.0 * (t - 0.2113) ** 2, 1.0 + 3.0 * t ** 2, -0.5 - 0.1 * t])
    second = np.column_stack([0.5 + 0.0 * t, 1.2 - 2.0 * (t - corner), -1.0 + 8.0 * (t - 0.7777) ** 2])
    f = np.where((t < corner)[:, None], first, second)
    got = peaks.column_peaks(t, f, [corner], [0, 1])
    want = np.array([[2.0, 1.0 + 3.0 * corner ** 2, 0.5 + 0.1 * corner],
                     [abs(0.5), 1.2, 1.0]])
    np.testing.assert_allclose(got, want, rtol=1e-12)
    # as one phase: the larger of the two
    np.testing.assert_allclose(peaks.column_peaks(t, f, [corner], [0, 0])[0], want.max(axis=0), rtol=1e-12)


@st.composite
def sampled(draw):
    n = draw(st.integers(4, 40))
    steps = draw(hnp.arrays(float, n - 1, elements=st.floats(0.01, 1.0)))
    t = np.concatenate([[0.0], np.cumsum(steps)])
    d = draw(st.integers(1, 5))
    f = draw(hnp.arrays(float, (n, d), elements=st.floats(-50.0, 50.0)))
    cuts = sorted(draw(st.lists(st.floats(0.0, float(t[-1])), max_size=3)))
    phases = draw(st.lists(st.integers(0, 2), min_size=len(cuts) + 1, max_size=len(cuts) + 1))
    end = draw(st.one_of(st.none(), st.floats(float(t[-1]), float(t[-1]) + 0.5)))
    return t, f, cuts, phases, end


@settings(max_examples=200, deadline=None)
@given(sampled())
def test_each_column_is_phase_peaks_of_that_column(case):
    t, f, cuts, phases, end = case
    got = peaks.column_peaks(t, f, cuts, phases, end=end)
    assert got.shape == (max(phases) + 1, f.shape[1])
    for k in range(f.shape[1]):
        want = np.array(peaks.phase_peaks(t, f[:, k], cuts, phases, end=end))
        np.testing.assert_allclose(got[:, k], want, rtol=1e-12, atol=1e-12, equal_nan=True)


def test_a_phase_without_samples_is_nan():
    t = np.linspace(0.0, 1.0, 11)
    f = np.column_stack([np.sin(t), np.cos(t)])
    out = peaks.column_peaks(t, f, [0.51, 0.53], [0, 1, 0])  # no sample in [0.51, 0.53)
    assert np.isnan(out[1]).all() and np.isfinite(out[0]).all()
    assert out[0] == pytest.approx(np.abs(f).max(axis=0), rel=0.05)
