"""Asperity excitation q(t) from the US FRA irregularity PSD (docs/model.md §8, Table 2).

One-sided PSD, **[A]** Ω a *temporal* frequency in Hz (Table 2 labels Ω_c in Hz)::

    S(Ω) = γ1 A_v Ω_c² / (Ω² (Ω² + Ω_c²))      [m²/Hz],   Ω [Hz]

so that the variance of q in a band is ∫ S dΩ [m²] (A_v is then in m²·Hz). Since
S = γ1 A_v (1/Ω² − 1/(Ω² + Ω_c²)), the band variance has the closed form
γ1 A_v [−1/Ω − atan(Ω/Ω_c)/Ω_c] between the band edges (:func:`band_variance`).

The time signal is a sum of cosines on the DFT grid of the record, Ω_k = k/T (T the duration),
with random phases ϕ_k and amplitudes a_k = sqrt(2 ∫_cell S dΩ) over the cell
[(k − ½)/T, (k + ½)/T]: the exact cell integral, not S(Ω_k) ΔΩ, because the 1/Ω² low end makes
the point-sampled estimate a poor one (on the first cell, k = 1, S(Ω_1)/T is 25 % below the
integral, and the lowest cells carry most of the variance). The sum is evaluated by one inverse
FFT (``numpy.fft.irfft``). Because the lines sit on the DFT grid, the record's sample variance
equals the represented band variance to round-off (Parseval), whatever the phases.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

from .errors import InputError, check_finite

__all__ = ["MAX_DURATION_S", "Excitation", "ExcitationSpec", "asperity_excitation", "band_variance",
           "fra_psd"]

#: Largest record accepted (samples): 2**27 float64 samples are 1 GiB, well beyond a 2 s run.
MAX_SAMPLES = 2**27
#: Longest record [s] (the check of a duration before its samples are counted).
MAX_DURATION_S = 1e6


@dataclass(frozen=True)
class ExcitationSpec:
    """Parameters of the asperity excitation (docs/model.md §8, Table 2).

    Parameters
    ----------
    gamma1 : float
        γ1, dimensionless PSD factor.
    roughness_coefficient : float
        A_v [m²·Hz] (so that S is in m²/Hz with Ω in Hz).
    cutoff : float
        Ω_c, corner frequency [Hz] **[A]** (temporal frequency).
    rate : float
        Sampling rate of q [Hz].
    duration : float
        Record length T [s]; ``rate · duration`` must be a whole number N ≥ 4 of samples.
    seed : int
        Seed of ``numpy.random.default_rng`` for the phases; one seed reproduces a run exactly.
    """

    gamma1: float = 0.25
    roughness_coefficient: float = 5.0e-14
    cutoff: float = 5000.0
    rate: float = 10e3
    duration: float = 2.0
    seed: int = 0

    def __post_init__(self) -> None:
        check_finite("excitation.gamma1", self.gamma1, 0.0, 1e6, lo_open=True)
        check_finite("excitation.roughness_coefficient", self.roughness_coefficient, 0.0, 1.0,
                     lo_open=True, unit="m²·Hz")
        check_finite("excitation.cutoff", self.cutoff, 0.0, 1e9, lo_open=True, unit="Hz")
        rate = check_finite("excitation.rate", self.rate, 0.0, 1e9, lo_open=True, unit="Hz")
        duration = check_finite("excitation.duration", self.duration, 0.0, MAX_DURATION_S, lo_open=True,
                                unit="s")
        n = rate * duration
        if abs(n - round(n)) > 1e-9 * max(n, 1.0) or not 4 <= round(n) <= MAX_SAMPLES:
            raise InputError("excitation.rate·duration", n,
                             f"a whole number of samples in [4, {MAX_SAMPLES}]")
        seed = self.seed
        if not isinstance(seed, numbers.Integral) or isinstance(seed, bool) or seed < 0:
            raise InputError("excitation.seed", seed, "an integer ≥ 0")

    @property
    def samples(self) -> int:
        """N = rate · duration, the number of samples of one record."""
        return round(self.rate * self.duration)


def fra_psd(frequency, spec: ExcitationSpec | None = None) -> np.ndarray:
    """One-sided FRA PSD S(Ω) = γ1 A_v Ω_c² / (Ω² (Ω² + Ω_c²)).

    Parameters
    ----------
    frequency : array_like
        Ω [Hz], > 0 (S is singular at 0).
    spec : ExcitationSpec, optional
        PSD parameters (defaults: Table 2).

    Returns
    -------
    ndarray
        S [m²/Hz], same shape as ``frequency``.
    """
    spec = ExcitationSpec() if spec is None else spec
    f = _positive_frequencies("frequency", frequency)
    wc2 = spec.cutoff**2
    return spec.gamma1 * spec.roughness_coefficient * wc2 / (f * f * (f * f + wc2))


def band_variance(f_lo, f_hi, spec: ExcitationSpec | None = None):
    """Closed-form ∫_{f_lo}^{f_hi} S(Ω) dΩ, the variance of q in a band.

    Evaluated as γ1 A_v [(f_hi − f_lo)/(f_lo f_hi) − atan2(Ω_c (f_hi − f_lo), Ω_c² + f_lo f_hi)/Ω_c],
    the difference of the antiderivative rearranged so that narrow bands lose no digits to
    cancellation.

    Parameters
    ----------
    f_lo, f_hi : array_like
        Band edges Ω [Hz], 0 < f_lo ≤ f_hi; ``f_hi`` may be ``inf``.
    spec : ExcitationSpec, optional
        PSD parameters (defaults: Table 2).

    Returns
    -------
    float or ndarray
        Variance [m²] (a float for scalar edges).
    """
    spec = ExcitationSpec() if spec is None else spec
    lo = _positive_frequencies("f_lo", f_lo)
    hi = _float_array("f_hi", f_hi)
    if np.any(np.isnan(hi)) or np.any(np.isneginf(hi)):
        raise InputError("f_hi", f_hi, "frequencies in (0, inf] Hz")
    lo, hi = np.broadcast_arrays(lo, hi)
    if np.any(hi < lo):
        raise InputError("f_hi", f_hi, "f_hi ≥ f_lo")
    wc = spec.cutoff
    inf = np.isinf(hi)
    with np.errstate(invalid="ignore", divide="ignore"):
        width = np.where(inf, 0.0, hi - lo)
        inv = np.where(inf, 1.0 / lo, width / (lo * np.where(inf, 1.0, hi)))
        ang = np.where(inf, np.arctan2(wc, lo), np.arctan2(wc * width, wc * wc + lo * hi))
    v = spec.gamma1 * spec.roughness_coefficient * (inv - ang / wc)
    return float(v) if v.ndim == 0 else v


@dataclass(frozen=True, eq=False)
class Excitation:
    """One record of the asperity excitation.

    The record is T-periodic by construction (all lines at multiples of 1/T); ``q`` holds one
    period sampled at ``spec.rate``. Between samples the signal is meant to be linearly
    interpolated (first-order hold), which :meth:`q_at` does.

    Attributes
    ----------
    t : ndarray (N,)
        Sample times k / rate, k = 0..N−1 [s].
    q : ndarray (N,)
        Asperity excitation [m], zero mean.
    rms : float
        Sample RMS of ``q`` [m].
    variance_target : float
        Band variance the lines represent, ∫ S over ``band`` [m²] (closed form).
    band : tuple of float
        (Ω_lo, Ω_hi) = (½/T, (K + ½)/T) [Hz], the union of the cells of the K lines.
    frequencies : ndarray (K,)
        Line frequencies Ω_k = k/T, k = 1..K, K = ⌈N/2⌉ − 1 [Hz].
    amplitudes : ndarray (K,)
        a_k = sqrt(2 ∫_cell S dΩ) [m].
    phases : ndarray (K,)
        ϕ_k [rad], uniform on [0, 2π) from ``default_rng(spec.seed)``.
    spec : ExcitationSpec
        The inputs.
    """

    t: np.ndarray
    q: np.ndarray
    rms: float
    variance_target: float
    band: tuple[float, float]
    frequencies: np.ndarray
    amplitudes: np.ndarray
    phases: np.ndarray
    spec: ExcitationSpec

    @property
    def period(self) -> float:
        """T = N / rate [s]: q(t + T) = q(t)."""
        return self.spec.samples / self.spec.rate

    @property
    def q_closed(self) -> np.ndarray:
        """``q`` with the periodic end sample q(T) = q(0) appended: N + 1 samples on [0, T] [m]."""
        return np.append(self.q, self.q[0])

    def q_at(self, t) -> np.ndarray:
        """q at arbitrary times by linear interpolation (first-order hold), T-periodic.

        Parameters
        ----------
        t : array_like
            Times [s], finite (any sign; wrapped into one period).

        Returns
        -------
        ndarray
            q(t) [m], same shape as ``t``.
        """
        tt = _float_array("t", t)
        if not np.all(np.isfinite(tt)):
            raise InputError("t", t, "finite times in s")
        return np.interp(tt, self.t, self.q, period=self.period)


def asperity_excitation(spec: ExcitationSpec | None = None) -> Excitation:
    """Synthesise q(t) from the FRA PSD by an inverse FFT (docs/model.md §8).

    q(t_n) = Σ_k a_k cos(2π Ω_k t_n + ϕ_k), Ω_k = k/T for k = 1..⌈N/2⌉ − 1. The Nyquist bin
    (k = N/2 for even N) is left empty: a cosine at the Nyquist frequency, sampled, is
    cos ϕ (−1)^n, whose variance depends on its phase (irfft drops the bin's imaginary part);
    the one half-cell it would represent holds ~1e-22 m² of the 5e-14 m² total at Table 2's values.

    Parameters
    ----------
    spec : ExcitationSpec, optional
        PSD, sampling and seed (defaults: Table 2, seed 0).

    Returns
    -------
    Excitation
    """
    spec = ExcitationSpec() if spec is None else spec
    n = spec.samples
    T = n / spec.rate
    n_lines = (n + 1) // 2 - 1
    k = np.arange(1, n_lines + 1, dtype=float)
    cell_variance = band_variance((k - 0.5) / T, (k + 0.5) / T, spec)
    amplitudes = np.sqrt(2.0 * cell_variance)
    phases = np.random.default_rng(spec.seed).uniform(0.0, 2.0 * math.pi, n_lines)
    # irfft(X)[m] = (1/N) Σ X_k e^{2πikm/N} + c.c.: a line a cos(·+ϕ) is X_k = (N/2) a e^{iϕ}.
    X = np.zeros(n // 2 + 1, dtype=complex)
    X[1:n_lines + 1] = 0.5 * n * amplitudes * np.exp(1j * phases)
    q = np.fft.irfft(X, n=n)
    band = (0.5 / T, (n_lines + 0.5) / T)
    return Excitation(
        t=np.arange(n) / spec.rate, q=q, rms=float(np.sqrt(np.mean(q * q))),
        variance_target=band_variance(band[0], band[1], spec), band=band,
        frequencies=k / T, amplitudes=amplitudes, phases=phases, spec=spec,
    )


def _float_array(name: str, value) -> np.ndarray:
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(name, value, "an array of numbers") from None


def _positive_frequencies(name: str, value) -> np.ndarray:
    f = _float_array(name, value)
    if not np.all(np.isfinite(f)) or np.any(f <= 0.0):
        raise InputError(name, value, "finite frequencies > 0 Hz")
    return f
