"""The tip responses' distribution from the Monte Carlo records
(jaxblade/analysis/distribution.py): on the linear blade in a steady stream (mu = 0, a
stationary, nearly Gaussian response) the counted zero up-crossing rate is Rice's
formula from the same records' sigma_x and sigma_xdot, and the mean standardized maximum
is Rice's alpha sqrt(pi/2) for the counted irregularity factor alpha."""

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy import integrate

from jaxblade.analysis.distribution import distribution_of_records, rice_peak_pdf, tip_distribution
from jaxblade.errors import InputError
from jaxblade.params import Case, Sizes
from jaxblade.structure.calibrate import default_blade

SIZES = Sizes(n_flap=2, n_torsion=1, n_elements=2)


@pytest.mark.parametrize("alpha", [0.3, 0.79, 0.999, 1.0])
def test_rices_peak_density_is_a_density_with_mean_alpha_sqrt_pi_over_2(alpha):
    """Cartwright & Longuet-Higgins (1956): the density of the maxima integrates to 1 and
    has mean alpha sqrt(pi/2) (Rayleigh's sqrt(pi/2) at alpha = 1), by quadrature."""
    area = integrate.quad(lambda e: rice_peak_pdf(e, alpha), -12, 12, limit=200)[0]
    mean = integrate.quad(lambda e: e * rice_peak_pdf(e, alpha), -12, 12, limit=200)[0]
    assert area == pytest.approx(1.0, abs=1e-8) and mean == pytest.approx(alpha * math.sqrt(math.pi / 2), abs=1e-8)


def test_a_sine_crosses_its_mean_once_a_period_and_has_one_maximum():
    """Counting, on records whose counts are known: z = sqrt(2) sin(2 pi f t + phase_r),
    f = 5 Hz over 2 s, 8 realizations: 5 up-crossings of 0 and 5 maxima a second, all
    at z = sqrt(2) (alpha = 1), kurtosis 1.5 (a sine's)."""
    dt, P, f = 1e-3, 100, 5.0
    t = np.arange(2000) * dt
    ph = 0.3 + 2 * np.pi * np.arange(8) / 8  # equally spaced: the ensemble sigma is 1 at every sample
    y = np.sqrt(2.0) * np.sin(2 * np.pi * f * t[:, None] + ph[None, :])
    rec = np.stack([y, y, np.gradient(y, dt, axis=0), np.gradient(y, dt, axis=0)], axis=1)
    d = distribution_of_records(rec, P, dt)
    i0 = list(d.levels).index(0.0)
    assert d.crossing_rate_hz[0, i0] == pytest.approx(f, rel=0.01) and d.peak_rate_hz[0] == pytest.approx(f, rel=0.01)
    assert d.mean_peak[0] == pytest.approx(math.sqrt(2.0), rel=1e-3) and d.kurtosis[0] == pytest.approx(1.5, rel=0.01)
    assert d.crossing_rate_hz[0, list(d.levels).index(2.0)] == 0.0  # never above sqrt(2) sigma
    with pytest.raises(InputError, match="realizations"):
        distribution_of_records(rec[..., :1], P, dt)


@pytest.mark.slow
def test_the_linear_blades_crossings_and_maxima_follow_rice():
    """128 realizations of the smallest blade at mu = 0, 1.5 s of statistics after 1.5 s
    at 1/800 s (seen at 256 realizations and 2 s: zero up-crossing rate 8.47 +- 0.04 Hz
    flap against Rice's 8.43, mean maximum 1.009 +- 0.008 against 0.994). Both within
    three standard errors; the skewness zero within three, the kurtosis below 3 (a finite
    sum of cosines; 2.84 +- 0.04 seen). Slow (about 60 s on the shared 2 cores): one RK4
    program compiled and 128 x 2400 steps; fewer realizations or a shorter record leave
    errors too coarse for the comparisons."""
    c = Case(blade=default_blade(sizes=SIZES), sizes=SIZES)
    c = replace(c, flow=replace(c.flow, mu=0.0))
    d = tip_distribution(c, dt=1 / 800, duration=3.0, settle_time=1.5, realizations=128, seed=1)
    i0 = list(d.levels).index(0.0)
    for k in range(2):  # flap w, twist phi
        nu, se, rice = d.crossing_rate_hz[k, i0], d.crossing_rate_se_hz[k, i0], d.rice_rate_hz[k, i0]
        assert abs(nu - rice) < 3 * se, (k, nu, se, rice)
        assert 0.5 < d.irregularity[k] < 1.0  # not narrow band: Rice's density, not Rayleigh's
        assert abs(d.mean_peak[k] - d.rice_mean_peak[k]) < 3 * d.mean_peak_se[k], k
        assert abs(d.skewness[k]) < 3 * d.skewness_se[k] and 2.5 < d.kurtosis[k] < 3.0, (k, d.skewness, d.kurtosis)


def _spectral_moments(case):
    """(sigma_w m, sigma_wdot m/s) of the linear ONERA blade's tip flap at mu = 0 from
    the PSD moments, independent of the records: the constant-coefficient system
    qdot = A q + B u (``OneraSystem.AB(u0, 0)``), H(i omega) = c (i omega - A)^-1 B for the
    tip rows c, and the gust's Shinozuka bins (centres f_i, flat one-sided PSD G, width
    df): m0 = sum |H_w|^2 G df, m2 = sum |H_wdot|^2 G df (wdot's row is i omega H_w)."""
    from jaxblade.systems.build import onera_system

    s = onera_system(case)
    A, B = (np.asarray(x) for x in s.AB(case.flow.u0, 0.0))
    C = np.asarray(s.outputs)
    f = np.asarray(case.gust.bin_centres_hz())
    df = (case.gust.f_hi_hz - case.gust.f_lo_hz) / case.gust.n_bins
    G = float(case.gust.alpha_psd)
    n = A.shape[0]
    H = np.array([np.linalg.solve(2j * math.pi * fi * np.eye(n) - A, B) for fi in f])  # (bins, n)
    hw, hwd = H @ C[0], H @ C[2]
    return math.sqrt(float(np.sum(np.abs(hw) ** 2) * G * df)), math.sqrt(float(np.sum(np.abs(hwd) ** 2) * G * df))


@pytest.mark.slow
def test_the_linear_blades_crossing_rates_are_rices_from_the_psd_moments():
    """Rice's formula against the Monte Carlo with Rice's rate computed here from the
    spectral moments of the linear blade (``_spectral_moments``: the transfer function
    over the gust bins, no records): at mu = 0 the tip flap is a stationary (sum-of-
    cosines, nearly Gaussian) process, and its measured up-crossing rates of the levels
    a = -2 .. 2 sigma are nu0 exp(-a^2/2), nu0 = sigma_wdot / (2 pi sigma_w), within
    three standard errors each, its sigma_w within 3 % (the ensemble's over 128
    realizations; seen: sigma_w 1.2031e-3 m against 1.2068e-3, nu0 8.429 Hz, z of the five
    levels -0.00, 1.16, 0.35, 1.93, -0.65). Slow (about 60 s on the shared 2 cores): one RK4 program compiled and
    128 x 2400 steps (the smallest blade at 1/800 s; fewer leave errors too coarse)."""
    c = Case(blade=default_blade(sizes=SIZES), sizes=SIZES)
    c = replace(c, flow=replace(c.flow, mu=0.0))
    sw, swd = _spectral_moments(c)
    levels = (-2.0, -1.0, 0.0, 1.0, 2.0)
    d = tip_distribution(c, dt=1 / 800, duration=3.0, settle_time=1.5, realizations=128, seed=2, levels=levels)
    nu0 = swd / (2.0 * math.pi * sw)
    rice = nu0 * np.exp(-0.5 * np.asarray(levels) ** 2)
    z = (d.crossing_rate_hz[0] - rice) / d.crossing_rate_se_hz[0]
    print(f"sigma_w {d.sigma[0]:.4e} m (PSD {sw:.4e}); nu0 {nu0:.4f} Hz; crossings {d.crossing_rate_hz[0]} Hz, "
          f"Rice {rice} Hz, z {z}")
    assert abs(d.sigma[0] / sw - 1.0) < 0.03
    assert np.all(np.abs(z) < 3.0), z
