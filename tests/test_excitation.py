"""Asperity excitation q(t) from the FRA PSD (docs/model.md §8, Table 2)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import scipy.integrate
import scipy.signal

from solver import InputError
from solver.excitation import ExcitationSpec, asperity_excitation, band_variance, fra_psd

# Issue requirement: the sample variance of q matches the represented band variance within 5 %.
VARIANCE_RTOL = 0.05
# The lines sit on the record's DFT grid, so by Parseval the sample variance equals Σ a_k²/2 =
# the closed-form band variance up to round-off of a 20000-point FFT (observed ~2e-16).
PARSEVAL_RTOL = 1e-12
# Closed form vs adaptive quadrature of S (quad asked for 1e-13 relative).
CLOSED_FORM_RTOL = 1e-11
# Line amplitudes recovered from the FFT of the record: round-off only.
AMPLITUDE_RTOL = 1e-9

# Welch (Hann window, 50 % overlap, one-sided, per Hz), band-averaged ratio Welch/S in log-spaced
# bands. The tolerances come from the estimator's scatter over seeds (measured when the test was
# written, 100–200 seeds each), not from this seed's result:
# * Table 2 record (2 s), nperseg 4096 (2.44 Hz bins, 8 segments), 6 bands 20 Hz–4 kHz: the
#   lowest band (11 bins) scatters with a 6.3 % standard deviation; 20 % is ≈ 3σ (the worst of
#   200 seeds was 18.7 %). Below 20 Hz a 2 s record has too few averages (5–11 Hz: 18 % std,
#   plus +10 % bias from the Hann main lobe smearing the convex 1/Ω² slope), hence
# * a 20 s record, nperseg 8192 (1.22 Hz bins, 47 segments), 8 bands 5 Hz–4 kHz: the lowest band
#   scatters 2.8 % (std) with a +2.4 % smearing bias; 15 % is > 4σ (the worst of 100 seeds 9.1 %).
WELCH_RTOL_TABLE2 = 0.20
WELCH_RTOL_LONG = 0.15
F_TOP = 4000.0  # Hz, upper edge of the Welch bands (below the 5 kHz Nyquist frequency)


def _welch_band_ratios(spec: ExcitationSpec, nperseg: int, f_lo: float, bands: int) -> np.ndarray:
    exc = asperity_excitation(spec)
    f, P = scipy.signal.welch(exc.q, fs=spec.rate, window="hann", nperseg=nperseg,
                              return_onesided=True, scaling="density")
    edges = np.geomspace(f_lo, F_TOP, bands + 1)
    ratios = []
    for a, b in itertools.pairwise(edges):
        m = (f >= a) & (f < b)
        assert m.sum() >= 2, "each band must hold several Welch bins"
        ratios.append(np.mean(P[m] / fra_psd(f[m], spec)))
    return np.array(ratios)


def test_psd_formula_at_table2_values():
    spec = ExcitationSpec()
    assert spec.samples == 20000
    # S(Ω_c) = γ1 A_v / (2 Ω_c²)
    assert fra_psd(5000.0, spec) == pytest.approx(0.25 * 5e-14 / (2 * 5000.0**2), rel=1e-15)
    # low-frequency asymptote γ1 A_v / Ω²
    assert fra_psd(1e-3, spec) == pytest.approx(0.25 * 5e-14 / 1e-6, rel=1e-12)


@pytest.mark.parametrize(("lo", "hi"), [(0.25, 1.0), (1.0, 100.0), (100.0, 5000.0), (4000.0, 4000.5),
                                        (10.0, 1e5), (0.25, 4999.75)])
def test_band_variance_closed_form_matches_quadrature(lo, hi):
    ref, _ = scipy.integrate.quad(fra_psd, lo, hi, epsabs=0.0, epsrel=1e-13, limit=200)
    assert band_variance(lo, hi) == pytest.approx(ref, rel=CLOSED_FORM_RTOL)


def test_band_variance_to_infinity_and_vectorised():
    spec = ExcitationSpec()
    ga = spec.gamma1 * spec.roughness_coefficient
    wc = spec.cutoff
    f1 = 3.0
    assert band_variance(f1, math.inf) == pytest.approx(ga * (1 / f1 - math.atan(wc / f1) / wc), rel=1e-14)
    v = band_variance([1.0, 2.0], [2.0, 4.0])
    assert v == pytest.approx([band_variance(1.0, 2.0), band_variance(2.0, 4.0)], rel=1e-15)
    assert band_variance(7.0, 7.0) == 0.0


def test_sample_variance_matches_band_variance():
    """Issue requirement (5 %); by construction it holds to round-off (Parseval), tested too."""
    exc = asperity_excitation()
    T = exc.spec.duration
    lo, hi = exc.band
    assert lo == pytest.approx(0.5 / T)
    assert hi == pytest.approx(exc.spec.rate / 2 - 0.5 / T)
    reference = band_variance(lo, hi, exc.spec)  # closed form
    assert exc.variance_target == pytest.approx(reference, rel=1e-15)
    var = float(np.mean(exc.q**2))
    assert var == pytest.approx(reference, rel=VARIANCE_RTOL)
    assert var == pytest.approx(reference, rel=PARSEVAL_RTOL)
    assert exc.rms == pytest.approx(math.sqrt(var), rel=1e-15)
    assert abs(np.mean(exc.q)) < 1e-12 * exc.rms  # no DC line
    # The record holds exactly the designed lines: amplitudes from its FFT.
    X = np.fft.rfft(exc.q)
    n = exc.spec.samples
    np.testing.assert_allclose(2 * np.abs(X[1:exc.frequencies.size + 1]) / n, exc.amplitudes,
                               rtol=AMPLITUDE_RTOL)
    np.testing.assert_allclose(exc.frequencies, np.arange(1, exc.frequencies.size + 1) / T, rtol=1e-15)


def test_cell_integral_differs_from_point_sampling_at_low_end():
    """Why the exact cell integral: S(Ω_1)/T is 25 % below the first cell's integral (1/Ω² end)."""
    exc = asperity_excitation()
    T = exc.spec.duration
    point = fra_psd(1.0 / T, exc.spec) / T
    assert 0.5 * exc.amplitudes[0] ** 2 == pytest.approx(point / 0.75, rel=1e-6)


def test_welch_follows_psd_table2_record():
    r = _welch_band_ratios(ExcitationSpec(), nperseg=4096, f_lo=20.0, bands=6)
    np.testing.assert_allclose(r, 1.0, rtol=0, atol=WELCH_RTOL_TABLE2)


def test_welch_follows_psd_long_record_from_5_hz():
    r = _welch_band_ratios(ExcitationSpec(duration=20.0), nperseg=8192, f_lo=5.0, bands=8)
    np.testing.assert_allclose(r, 1.0, rtol=0, atol=WELCH_RTOL_LONG)


def test_seed_reproduces_and_changes_the_record():
    a = asperity_excitation(ExcitationSpec(seed=7))
    b = asperity_excitation(ExcitationSpec(seed=7))
    c = asperity_excitation(ExcitationSpec(seed=8))
    np.testing.assert_array_equal(a.q, b.q)
    assert not np.array_equal(a.q, c.q)
    assert np.max(np.abs(a.q - c.q)) > 0.1 * a.rms
    # Same spectrum, other phases: the variance does not depend on the seed.
    assert np.var(c.q) == pytest.approx(np.var(a.q), rel=PARSEVAL_RTOL)


def test_q_at_interpolates_linearly_and_is_periodic():
    exc = asperity_excitation()
    dt = 1.0 / exc.spec.rate
    np.testing.assert_array_equal(exc.q_at(exc.t[:50]), exc.q[:50])
    mid = exc.q_at(exc.t[10] + 0.25 * dt)
    assert mid == pytest.approx(0.75 * exc.q[10] + 0.25 * exc.q[11], rel=1e-12)
    np.testing.assert_allclose(exc.q_at(exc.t[:100] + 3 * exc.period), exc.q[:100], rtol=0,
                               atol=1e-12 * exc.rms)
    closed = exc.q_closed
    assert closed.size == exc.spec.samples + 1
    assert closed[-1] == closed[0]


@pytest.mark.parametrize(("field", "value"), [
    ("gamma1", -0.25), ("roughness_coefficient", 0.0), ("roughness_coefficient", math.nan),
    ("cutoff", -1.0), ("rate", 0.0), ("duration", -2.0), ("duration", math.inf), ("seed", -1),
    ("seed", 1.5),
])
def test_bad_spec_raises_input_error_naming_parameter(field, value):
    with pytest.raises(InputError) as err:
        ExcitationSpec(**{field: value})
    assert err.value.name == f"excitation.{field}"


def test_fractional_sample_count_rejected():
    with pytest.raises(InputError, match=r"rate·duration"):
        ExcitationSpec(rate=10e3, duration=1.23456789e-2)


@pytest.mark.parametrize(("call", "name"), [
    (lambda: fra_psd(0.0), "frequency"),
    (lambda: fra_psd([1.0, math.nan]), "frequency"),
    (lambda: band_variance(-1.0, 2.0), "f_lo"),
    (lambda: band_variance(3.0, 2.0), "f_hi"),
    (lambda: band_variance(1.0, math.nan), "f_hi"),
    (lambda: asperity_excitation().q_at(math.nan), "t"),
    (lambda: asperity_excitation().q_at("later"), "t"),
    (lambda: fra_psd("x"), "frequency"),
])
def test_bad_arguments_raise_input_error(call, name):
    with pytest.raises(InputError) as err:
        call()
    assert err.value.name == name
