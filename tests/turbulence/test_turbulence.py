"""Turbulence: spectra, Shinozuka synthesis (direct and FFT), batches, the sweep."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.integrate
import scipy.signal
import scipy.special
import scipy.stats

from jaxblade import units
from jaxblade.errors import InputError
from jaxblade.params import Gust
from jaxblade.turbulence import spectra, sweep
from jaxblade.turbulence.fft import fft_period, shinozuka_fft
from jaxblade.turbulence.spectra import PsdBins
from jaxblade.turbulence.synthesis import (
    STREAM_U_ETA,
    TimeGrid,
    bin_centres_hz,
    choose_method,
    realization_phases,
    shinozuka_amplitudes,
    shinozuka_sum,
    synthesize_records,
)

EPS = np.finfo(float).eps
KEY = jax.random.PRNGKey(20260101)
PAPER_GRID = TimeGrid.from_duration(15.0, 1.0 / 800.0)


# --- the convention and the paper's bands -----------------------------------------

def test_paper_grid_is_12000_points():
    assert PAPER_GRID.n_t == 12000 and PAPER_GRID.nyquist_hz == 400.0


def test_paper_alpha_g_band_and_variance():
    b = spectra.paper_alpha_g()
    np.testing.assert_allclose(b.f_hz, bin_centres_hz(0.0, 40.0, 40), rtol=0, atol=0)
    assert b.df_hz == 1.0 and b.units == "rad"
    np.testing.assert_allclose(b.variance(), 0.0027 * 40 * (math.pi / 180) ** 2, rtol=1e-14)
    np.testing.assert_allclose(spectra.paper_alpha_g(in_degrees=True).variance(), 0.108, rtol=1e-14)


def test_paper_u_eta_band():
    """100 components on 0-80 Hz, flat on 0-40 Hz: half the bins carry the variance."""
    b = spectra.paper_u_eta(0.02, 23.0)
    assert b.n_bins == 100 and b.df_hz == pytest.approx(0.8)
    psd = np.asarray(b.psd)
    assert np.count_nonzero(psd) == 50 and np.all(psd[50:] == 0)
    np.testing.assert_allclose(b.variance(), (0.02 * 23.0) ** 2, rtol=1e-13)


def test_flat_band_partial_edge_bins_keep_the_band_variance():
    b = spectra.flat_band(2.0, (0.3, 7.45), f_lo_hz=0.0, f_hi_hz=10.0, n_bins=13)
    np.testing.assert_allclose(b.variance(), 2.0 * (7.45 - 0.3), rtol=1e-13)


def test_bins_from_gust_match_gust_defaults():
    g = Gust(u_eta_rms_ratio=0.02)
    a, u = spectra.bins_from_gust(g, u0=23.0)
    np.testing.assert_allclose(a.f_hz, g.bin_centres_hz(), rtol=0, atol=1e-15)
    np.testing.assert_allclose(a.psd, g.alpha_psd, rtol=1e-15)
    np.testing.assert_allclose(u.variance(), (0.02 * 23.0) ** 2, rtol=1e-13)


def test_two_sided_conversion_round_trip_and_eq5():
    """G(f) = 4 pi S(omega): Eq. 5 written with S and d omega is the same record and
    the same variance 2 sum S d omega = sum G df."""
    b = spectra.gust_spectrum_bins("dryden", 1.3, 2.0, 23.0, f_hi_hz=60.0, n_bins=60)
    w, S = spectra.two_sided_from_one_sided(b.f_hz, b.psd)
    f2, G2 = spectra.one_sided_from_two_sided(w, S)
    np.testing.assert_allclose(f2, b.f_hz, rtol=1e-15)
    np.testing.assert_allclose(G2, b.psd, rtol=1e-15)
    dw = 2 * np.pi * b.df_hz
    np.testing.assert_allclose(w, (2 * np.arange(1, 61) - 1) * dw / 2, rtol=1e-14)  # omega_i of Eq. 5
    np.testing.assert_allclose(2 * np.sum(S) * dw, b.variance(), rtol=1e-14)
    ph = realization_phases(KEY, 3, 60)
    t = jnp.linspace(0, 2, 301)
    eq5 = jnp.sum(2 * jnp.sqrt(S * dw) * jnp.cos(w * t[:, None] + ph), axis=-1)
    ours = shinozuka_sum(t, b.f_hz, shinozuka_amplitudes(b.psd, b.df_hz), ph)
    np.testing.assert_allclose(eq5, ours, rtol=0, atol=1e-13 * float(jnp.max(jnp.abs(ours))))


# --- gust-engineering spectra --------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("fn", [spectra.dryden, spectra.von_karman])
@pytest.mark.parametrize("component", ["longitudinal", "lateral"])
def test_gust_spectra_integrate_to_sigma_squared(fn, component):
    sigma, L, V = 1.7, 5.0, 23.0
    g = lambda f: float(fn(f, sigma, L, V, component))  # noqa: E731
    fc = V / (2 * np.pi * L)  # corner frequency: split the range there for quad
    val = sum(scipy.integrate.quad(g, a, b, limit=200, epsabs=0, epsrel=1e-12)[0]
              for a, b in ((0, fc), (fc, 100 * fc), (100 * fc, np.inf)))
    np.testing.assert_allclose(val, sigma**2, rtol=1e-9)


def test_gust_spectra_limits():
    """G(0) = 4 sigma^2 L / V (longitudinal), 2 sigma^2 L / V (lateral); high-f slopes
    -2 (Dryden) and -5/3 (von Karman); Dryden lateral peaks at L Omega = 1/sqrt(3)."""
    s, L, V = 2.0, 3.0, 20.0
    for fn in (spectra.dryden, spectra.von_karman):
        np.testing.assert_allclose(fn(0.0, s, L, V), 4 * s**2 * L / V, rtol=1e-14)
        np.testing.assert_allclose(fn(0.0, s, L, V, "lateral"), 2 * s**2 * L / V, rtol=1e-14)
    f = np.array([1e4, 2e4])
    for fn, slope in ((spectra.dryden, -2.0), (spectra.von_karman, -5.0 / 3.0)):
        for c in ("longitudinal", "lateral"):
            g = np.asarray(fn(f, s, L, V, c))
            np.testing.assert_allclose(np.log(g[1] / g[0]) / np.log(2.0), slope, atol=1e-5)
    f_peak = V / (2 * np.pi * L * np.sqrt(3))
    d = jax.grad(lambda f: spectra.dryden(f, s, L, V, "lateral"))(f_peak)
    assert abs(float(d)) < 1e-12 * float(spectra.dryden(f_peak, s, L, V, "lateral"))
    # the exact constant against the specifications' printed 1.339
    assert spectra.VON_KARMAN_A == pytest.approx(1.339, abs=5e-4)


def test_gust_spectra_gradients():
    """G is proportional to sigma^2; its f-integral does not depend on L or V."""
    f = jnp.linspace(0.0, 2000.0, 400001)
    for fn in (spectra.dryden, spectra.von_karman):
        dG = jax.grad(lambda s: fn(3.0, s, 2.0, 23.0))(1.5)
        np.testing.assert_allclose(dG, 2 * fn(3.0, 1.5, 2.0, 23.0) / 1.5, rtol=1e-13)
    # Dryden longitudinal: the integral to F is sigma^2 (2/pi) atan(2 pi F L / V), whose
    # L-derivative the trapezoid sum reproduces
    F, s, L, V = 2000.0, 1.0, 2.0, 23.0
    dI = jax.grad(lambda L: jnp.trapezoid(spectra.dryden(f, s, L, V), f))(L)
    x = 2 * np.pi * F * L / V
    np.testing.assert_allclose(dI, s**2 * (2 / np.pi) * (x / L) / (1 + x**2), rtol=1e-6)


# --- the user's table -----------------------------------------------------------------

def test_table_interpolation_is_exact_for_linear_tables():
    f = np.array([0.0, 10.0, 25.0, 50.0])
    g = 3.0 + 0.1 * f
    b = spectra.table_psd(f, g, f_lo_hz=0.0, f_hi_hz=50.0, n_bins=25)
    np.testing.assert_allclose(b.psd, 3.0 + 0.1 * b.f_hz, rtol=1e-14)
    flat = spectra.flat_band(4.0, (0.0, 50.0), n_bins=25)
    np.testing.assert_allclose(spectra.table_psd([0, 50], [4.0, 4.0], f_lo_hz=0, f_hi_hz=50, n_bins=25).psd,
                               flat.psd, rtol=0)


@pytest.mark.parametrize("f, g, what", [
    ([0.0, 5.0, 3.0, 50.0], [1, 1, 1, 1], "f_table_hz"),
    ([0.0, 5.0, 5.0, 50.0], [1, 1, 1, 1], "f_table_hz"),
    ([0.0, 5.0, 50.0], [1, -1e-9, 1], "psd_table"),
    ([0.0, 5.0, 50.0], [1, float("nan"), 1], "psd_table"),
    ([1.0, 50.0], [1, 1], "f_table_hz"),  # does not cover the first centre 0.5 Hz
    ([0.0], [1], "f_table_hz"),
])
def test_bad_tables(f, g, what):
    with pytest.raises(InputError) as e:
        spectra.table_psd(f, g, f_lo_hz=0.0, f_hi_hz=40.0, n_bins=40)
    assert e.value.name == what


def test_bad_psd_inputs():
    with pytest.raises(InputError, match="psd"):
        PsdBins(jnp.array([1.0, -2.0]), df_hz=1.0, n_bins=2)
    with pytest.raises(InputError, match="level"):
        spectra.flat_band(-1.0, (0, 40), n_bins=40)
    with pytest.raises(InputError, match="band_hz"):
        spectra.flat_band(1.0, (40, 10), n_bins=40)
    with pytest.raises(InputError, match="sigma"):
        spectra.dryden(1.0, -1.0, 1.0, 1.0)
    with pytest.raises(InputError, match="component"):
        spectra.von_karman(1.0, 1.0, 1.0, 1.0, "vertical-ish")
    with pytest.raises(InputError, match="spectrum"):
        spectra.gust_spectrum_bins("kaimal", 1, 1, 1, f_hi_hz=1, n_bins=1)


@pytest.mark.parametrize("fn, args, name", [
    (spectra.flat_band, (jnp.array([1.0, 2.0]), (0, 40)), "level"),
    (spectra.paper_u_eta, (float("nan"), 23.0), "rms_ratio"),
    (spectra.paper_u_eta, (0.02, "fast"), "u0"),
    (sweep.sweep_amplitude, (None, (0, 40)), "level"),
    (sweep.linear_sweep, (np.zeros(3), 0.0, 40.0, 15.0, np.ones(2)), "variance")])
def test_scalar_inputs_are_checked_by_the_one_check(fn, args, name):
    # checks.scalar: a leaf (finite, in range; a tracer passes) that is a scalar
    kw = dict(n_bins=40) if fn is spectra.flat_band else {}
    with pytest.raises(InputError) as e:
        fn(*args, **kw)
    assert e.value.name == name
    assert float(jax.jit(lambda v: sweep.sweep_amplitude(v, (0.0, 40.0)))(0.5)) == pytest.approx(math.sqrt(40.0))


# --- the time grid and the batch helper: validation before tracing --------------------

@pytest.mark.parametrize("dur, dt, name", [(0.0, 0.01, "duration"), (-1.0, 0.01, "duration"),
                                           (1.0, 0.0, "dt"), (1.0, -0.1, "dt"), (1.0, float("nan"), "dt")])
def test_bad_time_grid(dur, dt, name):
    with pytest.raises(InputError) as e:
        TimeGrid.from_duration(dur, dt)
    assert e.value.name == name


def test_batch_helper_validates():
    b = spectra.paper_alpha_g()
    with pytest.raises(InputError, match="Nyquist"):
        synthesize_records(KEY, [0], TimeGrid(n_t=10, dt_s=0.02), b)  # 40 Hz > 25 Hz
    for bad in ([], [-1], [0.5], [[0, 1]]):
        with pytest.raises(InputError, match="realizations"):
            synthesize_records(KEY, bad, PAPER_GRID, b)
    with pytest.raises(InputError, match="method"):
        synthesize_records(KEY, [0], PAPER_GRID, b, method="fast")
    with pytest.raises(InputError, match="method"):  # df dt irrational: no short period
        synthesize_records(KEY, [0], TimeGrid(n_t=10, dt_s=1 / (800 * math.pi)), b, method="fft")
    with pytest.raises(InputError, match="uniform"):
        shinozuka_fft(10, 0.01, np.array([0.5, 1.5, 3.0]), jnp.ones(3), jnp.zeros(3))


def test_auto_method_follows_the_cost_model():
    assert choose_method(spectra.paper_alpha_g(), PAPER_GRID) == "fft"  # p = 800
    # df = 1 mHz: p = 800,000; 40 bins are cheaper summed directly, 4000 by FFT
    assert choose_method(spectra.flat_band(1.0, (0, 0.04), n_bins=40), PAPER_GRID) == "direct"
    assert choose_method(spectra.flat_band(1.0, (0, 4.0), n_bins=4000), PAPER_GRID) == "fft"
    irr = TimeGrid(n_t=100, dt_s=1 / (800 * math.pi))
    assert choose_method(spectra.paper_alpha_g(), irr) == "direct"


# --- FFT = direct sum -----------------------------------------------------------------

def _tol(f_hz, t_max, amp, p):
    """Rounding bound: each cosine's argument 2 pi f t carries ~eps |arg|; the FFT
    adds ~eps log2(p) per component; a few eps of slack on the sum of amplitudes."""
    return 8 * EPS * (2 * np.pi * np.max(f_hz) * t_max + np.log2(p) + 1) * float(np.sum(amp))


@pytest.mark.slow
@pytest.mark.parametrize("f_lo, f_hi, n_bins, dt, n_t, t0", [
    (0.0, 40.0, 40, 1 / 800, 12000, 0.0),      # the paper's alpha_G
    (0.0, 80.0, 100, 1 / 800, 12000, 0.0),     # the paper's u_eta components
    (2.5, 31.0, 57, 1 / 640, 3001, 0.37),      # offset band, t0 != 0, n_t not a period
    (0.0, 100.0, 3000, 1 / 1000, 5000, 0.0),   # many bins: n_t shorter than the period
])
def test_fft_equals_direct_sum(f_lo, f_hi, n_bins, dt, n_t, t0):
    f = bin_centres_hz(f_lo, f_hi, n_bins)
    amp = jax.random.uniform(jax.random.PRNGKey(1), (n_bins,), minval=0.1, maxval=1.0)
    ph = realization_phases(KEY, 7, n_bins)
    t = t0 + np.arange(n_t) * dt
    x_d = shinozuka_sum(jnp.asarray(t), f, amp, ph)
    x_f = shinozuka_fft(n_t, dt, f, amp, ph, t0)
    p, _ = fft_period((f_hi - f_lo) / n_bins, dt)
    np.testing.assert_allclose(x_f, x_d, rtol=0, atol=_tol(f, t[-1], amp, p))
    # and it is ~1e-12 relative to the largest possible value
    assert float(jnp.max(jnp.abs(x_f - x_d))) < 1e-12 * float(jnp.sum(amp))


@pytest.mark.slow
def test_fft_and_direct_batches_agree_with_gradients():
    b = spectra.paper_u_eta(0.02, 23.0)
    grid = TimeGrid.from_duration(2.0, 1 / 800)
    r = np.arange(4)

    def msq(ratio, method):
        bb = spectra.paper_u_eta(ratio, 23.0)
        return jnp.mean(synthesize_records(KEY, r, grid, bb, stream=STREAM_U_ETA, method=method) ** 2)

    xd = synthesize_records(KEY, r, grid, b, stream=STREAM_U_ETA, method="direct")
    xf = synthesize_records(KEY, r, grid, b, stream=STREAM_U_ETA, method="fft")
    np.testing.assert_allclose(xf, xd, rtol=0, atol=1e-12 * float(jnp.sum(b.amplitudes())))
    gd, gf = (jax.grad(msq)(0.02, m) for m in ("direct", "fft"))
    # the mean square is proportional to ratio^2 (half the bins are zero: no NaN)
    np.testing.assert_allclose(gd, 2 * msq(0.02, "direct") / 0.02, rtol=1e-12)
    np.testing.assert_allclose(gf, gd, rtol=1e-11)


@pytest.mark.slow
def test_records_differentiate_through_the_spectrum():
    """d(mean square)/dL of von Karman records, by FFT and by the direct sum, against a
    central difference (step 1e-5 L: truncation ~1e-10, rounding ~1e-11 relative)."""
    grid = TimeGrid.from_duration(2.0, 1 / 800)

    def msq(L, m):
        b = spectra.gust_spectrum_bins("von-karman", 1.0, L, 23.0, f_hi_hz=100.0, n_bins=400)
        return jnp.mean(synthesize_records(KEY, np.arange(3), grid, b, method=m) ** 2)

    h = 2e-5
    fd = (msq(2.0 + h, "fft") - msq(2.0 - h, "fft")) / (2 * h)
    for m in ("fft", "direct"):
        np.testing.assert_allclose(jax.grad(msq)(2.0, m), fd, rtol=1e-7)


# --- batches: bit for bit --------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("method", ["direct", "fft"])
def test_same_key_same_record_whatever_the_batch(method):
    b = spectra.paper_alpha_g()
    alone = synthesize_records(KEY, np.array([5]), PAPER_GRID, b, method=method)
    batch = synthesize_records(KEY, np.arange(17), PAPER_GRID, b, method=method)
    other = synthesize_records(KEY, np.arange(3, 9), PAPER_GRID, b, method=method)
    assert np.array_equal(np.asarray(alone[0]), np.asarray(batch[5]))
    assert np.array_equal(np.asarray(other[2]), np.asarray(batch[5]))
    # and it is the record of realization_phases(KEY, 5) through the public sum
    one = shinozuka_sum(jnp.asarray(PAPER_GRID.t()), b.f_hz, b.amplitudes(), realization_phases(KEY, 5, 40))
    np.testing.assert_allclose(alone[0], one, rtol=0, atol=1e-12 * float(jnp.sum(b.amplitudes())))
    # another stream of the same realization is another record
    ueta = synthesize_records(KEY, np.array([5]), PAPER_GRID, b, stream=STREAM_U_ETA, method=method)
    assert not np.allclose(ueta, alone)


# --- statistics ------------------------------------------------------------------------

N_ENSEMBLE = 4000


@pytest.fixture(scope="module")
def ensemble():
    """N_ENSEMBLE realizations of the paper's alpha_G on a short grid (rad)."""
    b = spectra.paper_alpha_g()
    grid = TimeGrid(n_t=64, dt_s=1 / 800, t0_s=0.0)
    return b, synthesize_records(KEY, np.arange(N_ENSEMBLE), grid, b, method="direct")


@pytest.mark.parametrize("it", [0, 37])
def test_ensemble_mean_zero_and_variance_within_standard_error(ensemble, it):
    """At a fixed time, the realizations are independent draws: the sample mean is
    0 and the mean of x^2 is sum G df, each within 4 standard errors."""
    b, x = ensemble
    xi = np.asarray(x[:, it])
    n = xi.size
    se_mean = xi.std(ddof=1) / np.sqrt(n)
    assert abs(xi.mean()) < 4 * se_mean
    x2 = xi**2
    se_var = x2.std(ddof=1) / np.sqrt(n)
    assert abs(x2.mean() - float(b.variance())) < 4 * se_var


def test_realizations_are_uncorrelated():
    """Over one full period 2/df, the time correlation of two records is
    rho = sum A_i^2 cos(Phi_i - Phi'_i) / sum A_i^2: zero mean and standard deviation
    s = sqrt(sum A^4 / 2) / sum A^2 over independent phases. The alpha_G and u_eta
    streams of one realization are likewise uncorrelated."""
    b = spectra.flat_band(1.0, (0.0, 40.0), n_bins=40)
    grid = TimeGrid(n_t=1600, dt_s=1 / 800)  # 2 s = 2/df: the record's period
    R = 48
    x = np.asarray(synthesize_records(KEY, np.arange(R), grid, b, method="fft"))
    y = np.asarray(synthesize_records(KEY, np.arange(R), grid, b, stream=STREAM_U_ETA, method="fft"))
    a2 = np.asarray(b.amplitudes()) ** 2
    s = np.sqrt(np.sum(a2**2) / 2) / np.sum(a2)
    c = np.corrcoef(np.vstack([x, y]))
    # full-period time means are exact: the diagonal is 1 and the mean square is sum G df
    np.testing.assert_allclose(np.mean(x**2, axis=1), float(b.variance()), rtol=1e-12)
    off = c[np.triu_indices(2 * R, 1)]
    m = off.size
    # rho_ij and rho_ik are independent (given Phi_i, Phi_i - Phi_j is uniform whatever
    # Phi_i), so the m pairs are pairwise independent: plain standard errors apply
    assert abs(off.mean()) < 4 * s / np.sqrt(m)
    q = off**2 / s**2
    assert abs(q.mean() - 1) < 4 * q.std(ddof=1) / np.sqrt(m)
    cross = c[:R, R:][np.arange(R), np.arange(R)]  # alpha_G vs u_eta of the same r
    assert abs(cross.mean()) < 4 * s / np.sqrt(R)


def _welch_dof(n_seg):
    """Equivalent chi-square degrees of freedom of Welch's estimate with a Hann
    window and 50 % overlap (Welch 1967): nu = 2 K / (1 + 2 c^2), c = 0.1667."""
    return 2 * n_seg / (1 + 2 * 0.1667**2)


def _expected_welch(f, bins, window, fs):
    """E[Welch PSD] of a Shinozuka record, exactly: each component A cos(2 pi f_i t + Phi)
    contributes (A^2/4)(|W(f - f_i)|^2 + |W(f + f_i)|^2), one-sided density scaling
    2 / (fs sum w^2). |W|^2 is taken from one zero-padded FFT whose resolution divides
    every f - f_i (the bins and Welch's frequencies are multiples of 1/(2 n_res) Hz)."""
    n_res = int(round(1 / bins.df_hz)) * 2  # f_i * n_res is an integer
    npad = int(round(fs * n_res))
    W2 = np.abs(np.fft.fft(window, npad)) ** 2
    a2 = np.asarray(bins.amplitudes()) ** 2 / 4
    ji = np.rint(bins.f_hz * n_res).astype(int)
    jk = np.rint(np.asarray(f) * n_res).astype(int)
    E = np.array([np.sum(a2 * (W2[(j - ji) % npad] + W2[(j + ji) % npad])) for j in jk])
    return E * 2 / (fs * np.sum(window**2))


def test_welch_psd_matches_target_within_confidence_band():
    """A Dryden record with fine bins (df = 1/128 Hz, period 256 s) synthesized by FFT
    over 102.4 s: Welch's PSD (1.5625 Hz resolution, ~200 components per Welch bin)
    lies inside the chi-square band of G at every tested frequency, and its mean over
    the frequencies equals the exact expected Welch estimate within its standard error."""
    dt, n_t = 1 / 800, 81920
    grid = TimeGrid(n_t=n_t, dt_s=dt)
    s, L, V = 1.0, 1.0, 23.0
    b = spectra.gust_spectrum_bins("dryden", s, L, V, f_hi_hz=120.0, n_bins=120 * 128)
    R = 2
    x = np.asarray(synthesize_records(KEY, np.arange(R), grid, b, method="fft"))
    nper = 512
    f, P = scipy.signal.welch(x, fs=1 / dt, window="hann", nperseg=nper, noverlap=nper // 2, axis=-1)
    P = P.mean(axis=0)
    k = (n_t - nper) // (nper // 2) + 1
    nu = _welch_dof(k * R)
    sel = (f >= 5.0) & (f <= 100.0)
    m = int(sel.sum())
    # Bonferroni over the m frequencies, total false alarm 1e-3
    lo, hi = scipy.stats.chi2.ppf([5e-4 / m, 1 - 5e-4 / m], nu) / nu
    ratio = P[sel] / np.asarray(spectra.dryden(f[sel], s, L, V))
    assert np.all((ratio > lo) & (ratio < hi)), (ratio.min(), ratio.max(), lo, hi)
    # against the exact expectation (window bias included, up to 3 % at 5 Hz): the
    # mean ratio is 1 within 4 standard errors; adjacent Hann bins correlate (~0.44 in
    # power), which at most doubles the variance of the mean
    E = _expected_welch(f, b, scipy.signal.get_window("hann", nper), 1 / dt)
    r = P[sel] / E[sel]
    assert abs(r.mean() - 1) < 4 * np.sqrt(2 * 2 / nu / m)
    # above the band there is (nearly) nothing: window leakage only
    assert np.all(P[f > 160.0] < 1e-3 * float(spectra.dryden(100.0, s, L, V)))


# --- the sweep -------------------------------------------------------------------------

def _sweep_mean_cos2theta(f0, f1, T, phase):
    """(1/T) int_0^T cos(2 theta + 2 phase) dt by Fresnel integrals (exact)."""
    k = (f1 - f0) / T  # theta = 2 pi (f0 t + k t^2 / 2)
    # 2 theta = 2 pi k (t + f0/k)^2 - 2 pi f0^2 / k; with s = 2 sqrt(k) (t + f0/k),
    # 2 pi k u^2 = pi s^2 / 2
    beta = -2 * np.pi * f0**2 / k + 2 * phase
    s0, s1 = 2 * np.sqrt(k) * f0 / k, 2 * np.sqrt(k) * (T + f0 / k)
    S0, C0 = scipy.special.fresnel(s0)
    S1, C1 = scipy.special.fresnel(s1)
    return (np.cos(beta) * (C1 - C0) - np.sin(beta) * (S1 - S0)) / (2 * np.sqrt(k)) / T


@pytest.mark.parametrize("band, T, phase", [((0.0, 40.0), 15.0, 0.0), ((5.0, 40.0), 3.0, 0.7)])
def test_sweep_mean_square_is_the_band_variance(band, T, phase):
    level = units.deg2_per_hz_to_rad2_per_hz(0.0027)
    dt = 1 / 8000
    t = np.arange(int(round(T / dt))) * dt
    x = np.asarray(sweep.sweep_for_band(t, level, band, T, phase))
    target = level * (band[1] - band[0])
    exact = target * (1 + _sweep_mean_cos2theta(band[0], band[1], T, phase))
    # rectangle rule over one sweep of a smooth signal: error O(1/n)
    np.testing.assert_allclose(np.mean(x**2), exact, rtol=4 / t.size)
    # the Fresnel term is O(1/sqrt(B T)): the mean square is the band variance to that order
    assert abs(exact / target - 1) < 1 / np.sqrt((band[1] - band[0]) * T)


def test_sweep_psd_approximates_the_flat_band():
    level = units.deg2_per_hz_to_rad2_per_hz(0.0027)
    dt, T = 1 / 800, 15.0
    t = np.arange(12000) * dt
    x = np.asarray(sweep.sweep_for_band(t, level, (0.0, 40.0), T))
    f, P = scipy.signal.welch(x, fs=1 / dt, nperseg=800)
    inband = (f > 3) & (f < 37)
    # a sweep is not random: its Welch PSD ripples (Fresnel) around the level by a few %
    assert abs(P[inband].mean() / level - 1) < 0.05
    assert np.trapezoid(P[f > 45], f[f > 45]) < 0.01 * level * 40
    # it repeats every T
    np.testing.assert_allclose(sweep.linear_sweep(t[:100] + T, 0.0, 40.0, T, 1.0),
                               sweep.linear_sweep(t[:100], 0.0, 40.0, T, 1.0), atol=1e-9)
    # the three spellings are one signal: variance = level B = A^2 / 2
    A = float(sweep.sweep_amplitude(level, (0.0, 40.0)))
    np.testing.assert_allclose(sweep.linear_sweep(t, 0.0, 40.0, T, level * 40), x, rtol=1e-14, atol=1e-16)
    np.testing.assert_allclose(sweep.chirp(t, A, 0.0, 40.0, T), x, rtol=1e-14, atol=1e-16)
    np.testing.assert_allclose(A**2 / 2, level * 40, rtol=1e-14)
