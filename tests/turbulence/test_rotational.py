"""Rotationally sampled turbulence (jaxblade.turbulence.rotational): the 2-D field, its
synthesis, the exact statistics, the hover lines, the forward-flight harmonics.

Sources of the closed forms checked against: the one-dimensional transverse (lateral)
von Karman and Dryden spectra of MIL-F-8785C (1980), section 3.7.2.2 (also Hoblit 1988,
Gust Loads on Aircraft, eqs. 2.21-2.22), already in jaxblade.turbulence.spectra; the
transverse correlation is their cosine transform (Hoblit 1988, eqs. 2.15-2.16)."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.integrate as si
import scipy.special as sp

from jaxblade.errors import InputError
from jaxblade.params import Rotor
from jaxblade.turbulence import rotational as R
from jaxblade.turbulence.spectra import VON_KARMAN_A, dryden, von_karman
from jaxblade.turbulence.synthesis import realization_phases

SPECTRA = ("von-karman", "dryden")
SIGMA, L = 1.3, 30.0  # m/s, m
OMEGA, R_TIP = 27.0, 8.0  # rad/s, m (a medium helicopter rotor)
LINE = {"von-karman": von_karman, "dryden": dryden}


def _phi(k, spectrum="von-karman"):
    """The docstring's Phi_ww(kappa) in NumPy (for scipy.quad; checked against the module's below)."""
    if spectrum == "von-karman":
        l = VON_KARMAN_A * L
        return (4 / (9 * np.pi)) * SIGMA**2 * l**2 * (l * k) ** 2 * (1 + (l * k) ** 2) ** (-7 / 3)
    return (3 / (4 * np.pi)) * SIGMA**2 * L**2 * (L * k) ** 2 * (1 + (L * k) ** 2) ** -2.5


def _line_one_sided(k, spectrum):
    """MIL-F-8785C transverse Phi(Omega), one-sided per rad/m: G(f) at V = 2 pi, f = k."""
    return float(LINE[spectrum](k, SIGMA, L, 2 * math.pi, "lateral"))


def test_bessel_k_quadrature_against_scipy():
    x = np.array([1e-12, 1e-6, 1e-3, 0.1, 1.0, 5.0, 30.0, 100.0])
    for nu, p in ((1 / 3, 1 / 3), (2 / 3, 4 / 3)):
        ours = np.asarray(R._xk(x, nu, p))
        ref = x**p * sp.kv(nu, x)
        small = x <= 5
        np.testing.assert_allclose(ours[small], ref[small], rtol=1e-13)
        assert np.all(np.abs(ours - ref) < 1e-14)  # for large x K is tiny: absolute error only


@pytest.mark.parametrize("spectrum", SPECTRA)
def test_2d_spectrum_integrates_to_variance_and_cdf(spectrum):
    k1, k2 = np.meshgrid(np.geomspace(1e-4, 10, 7), np.linspace(-3, 3, 5))
    np.testing.assert_allclose(np.asarray(R.field_spectrum_2d(k1, k2, SIGMA, L, spectrum)),
                               _phi(np.hypot(k1, k2), spectrum), rtol=1e-13)
    tot = si.quad(lambda k: 2 * np.pi * k * _phi(k, spectrum), 0, np.inf, limit=500, epsrel=1e-12)[0]
    assert tot == pytest.approx(SIGMA**2, rel=1e-9)
    for kap in (0.003, 0.05, 1.0):
        part = si.quad(lambda k: 2 * np.pi * k * _phi(k, spectrum), 0, kap, epsrel=1e-12)[0]
        assert float(R.radial_cdf(kap, L, spectrum)) * SIGMA**2 == pytest.approx(part, rel=1e-9)


@pytest.mark.parametrize("spectrum", SPECTRA)
def test_line_spectrum_is_the_mil_transverse_form(spectrum):
    # int Phi_ww(k1, k2) dk2 (two-sided) = half the one-sided transverse MIL-F-8785C form
    for k1 in (1e-3, 0.03, 0.3, 3.0):
        two = 2 * si.quad(lambda k2: _phi(math.hypot(k1, k2), spectrum), 0, np.inf, limit=500, epsrel=1e-12)[0]
        assert 2 * two == pytest.approx(_line_one_sided(k1, spectrum), rel=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize("spectrum", SPECTRA)
def test_transverse_correlation_is_the_spectrum_cosine_transform(spectrum):
    # g(s) = int_0^inf Phi_transverse(Omega) cos(Omega s) dOmega (QAWF for the infinite range)
    assert float(R.transverse_correlation(0.0, SIGMA, L, spectrum)) == pytest.approx(SIGMA**2, rel=1e-14)
    for s in (0.3, 5.0, 30.0, 90.0):
        ref = si.quad(lambda k: _line_one_sided(k, spectrum), 0, np.inf, weight="cos", wvar=s, limlst=200)[0]
        assert float(R.transverse_correlation(s, SIGMA, L, spectrum)) == pytest.approx(ref, abs=2e-8 * SIGMA**2)


@pytest.mark.slow
def test_correlation_is_differentiable():
    gL = jax.grad(lambda l: R.transverse_correlation(12.0, SIGMA, l))(L)
    h = 1e-4
    fd = (R.transverse_correlation(12.0, SIGMA, L + h) - R.transverse_correlation(12.0, SIGMA, L - h)) / (2 * h)
    assert float(gL) == pytest.approx(float(fd), rel=1e-6)
    grid = R.field_grid(SIGMA, L, max_separation=4.0, resolve_tol=0.2, tail_tol=0.1)
    dv = jax.grad(lambda s: R.field_grid(s, L, max_separation=4.0, resolve_tol=0.2, tail_tol=0.1).variance())(SIGMA)
    assert float(dv) == pytest.approx(2 * float(grid.variance()) / SIGMA, rel=1e-12)
    # through the synthesis: w is linear in sigma_w (the grid held fixed)
    t = np.arange(8) * 0.002

    def msq(s):
        g = R.field_grid(s, L, max_separation=4.0, resolve_tol=0.2, tail_tol=0.1)
        return jnp.mean(R.sample_gusts(jax.random.PRNGKey(0), np.arange(2), g, np.array([2.0]), t, OMEGA, 5.0) ** 2)

    assert float(jax.grad(msq)(SIGMA)) == pytest.approx(2 * float(msq(SIGMA)) / SIGMA, rel=1e-10)
    # the exact correlation at zero separation: finite gradients in omega and speed
    d = jax.grad(lambda v: R.gust_correlation(np.array([2.0, 3.0]), 0.1, 0.0, OMEGA, v, SIGMA, L).sum())(5.0)
    assert np.isfinite(float(d))


@pytest.mark.slow
@pytest.mark.parametrize("spectrum", SPECTRA)
def test_grid_variance_and_correlation(spectrum):
    grid = R.field_grid(SIGMA, L, spectrum, max_separation=2 * R_TIP)
    # exact cell weights: the variance is sigma^2 F(kappa_max) = sigma^2 (1 - tail_tol)
    assert float(grid.variance()) == pytest.approx(SIGMA**2 * (1 - 0.005), rel=1e-9)
    # the grid's correlation against g(s) on [0, s_max]: at most the tail left out plus twice
    # the variance of the coarse shells above kappa_res (resolve_tol - tail_tol)
    err = R.grid_error(grid, SIGMA, L)
    assert err <= 0.005 + 2 * (0.05 - 0.005)
    assert err <= 0.02  # what it is in practice (measured 0.009-0.015): the resolved part is exact


@pytest.mark.slow
def test_synthesized_field_correlation_within_standard_error():
    grid = R.field_grid(SIGMA, L, max_separation=20.0, kappa_max=2.0)
    key = jax.random.PRNGKey(7)
    n_real = 300
    base = np.array([[0.0, 0.0], [500.0, 0.0], [0.0, 500.0], [-500.0, 300.0]])  # far apart: nearly independent
    seps = np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 6.0], [7.0, 7.0], [-15.0, 9.0]])

    def one(r):
        ph = realization_phases(key, r, grid.n, R.STREAM_FIELD)
        p = jnp.asarray(base)[:, None, :] + jnp.asarray(seps)[None, :, :]
        w0 = R.field_values(grid, ph, jnp.asarray(base[:, 0]), jnp.asarray(base[:, 1]))
        w1 = R.field_values(grid, ph, p[..., 0], p[..., 1])
        return jnp.mean(w0[:, None] * w1, axis=0)

    prod = np.asarray(jax.vmap(one)(jnp.arange(n_real)))  # (n_real, n_sep)
    est, se = prod.mean(0), prod.std(0, ddof=1) / math.sqrt(n_real)
    s = np.hypot(seps[:, 0], seps[:, 1])
    exact_grid = np.asarray(R.grid_correlation(grid, seps[:, 0], seps[:, 1]))
    g = np.asarray(R.transverse_correlation(s, SIGMA, L))
    assert np.all(np.abs(est - exact_grid) < 4 * se)
    # the grid's own correlation against g: its variance left out above kappa_max = 2 rad/m
    assert np.all(np.abs(exact_grid - g) <= SIGMA**2 - float(grid.variance()) + 1e-12)


@pytest.mark.slow
def test_sampling_positions_and_body_fixed():
    # psi = 0 downstream (+x), the blade advancing (moving to -x) at psi = 90 deg; the air moves +x
    x, y = R.element_positions(np.array([2.0]), np.array([0.0, math.pi / 2 / OMEGA]), OMEGA, 10.0)
    np.testing.assert_allclose(np.asarray(x)[:, 0], [2.0, -10.0 * math.pi / 2 / OMEGA], atol=1e-14)
    np.testing.assert_allclose(np.asarray(y)[:, 0], [0.0, 2.0], atol=1e-14)
    grid = R.field_grid(SIGMA, L, max_separation=10.0, kappa_max=1.0)
    t = np.arange(64) * 0.01
    key = jax.random.PRNGKey(1)
    wg = R.body_fixed_gust(key, np.arange(3), grid, t, 10.0)
    w_hub = R.sample_gusts(key, np.arange(3), grid, np.array([0.0, 3.0]), t, OMEGA, 10.0)[..., 0]
    np.testing.assert_allclose(np.asarray(wg), np.asarray(w_hub), rtol=0, atol=1e-12)
    # batch independence: realization 2 alone equals realization 2 of the batch, bit for bit
    w2 = R.sample_gusts(key, np.array([2]), grid, np.array([0.0, 3.0]), t, OMEGA, 10.0)
    w_all = R.sample_gusts(key, np.arange(3), grid, np.array([0.0, 3.0]), t, OMEGA, 10.0)
    np.testing.assert_array_equal(np.asarray(w2[0]), np.asarray(w_all[2]))


@pytest.mark.slow
def test_hover_lines_against_hankel_integral():
    radii = np.array([2.0, 6.0])
    h = R.hover_lines(radii, OMEGA, SIGMA, L, n_max=200, n_fft=2**13)
    P = np.asarray(h["power"])
    assert float(h["error"]) < 1e-6 * SIGMA**2
    l, K = VON_KARMAN_A * L, 40.0  # K rad/m: the quadrature's end
    for n in (0, 1, 3):
        for i, j in ((1, 1), (0, 1)):
            c = si.quad(lambda k: 2 * np.pi * k * _phi(k) * sp.jv(n, k * radii[i]) * sp.jv(n, k * radii[j]),
                        0, K, limit=4000)[0]
            if i == j:  # the tail beyond K, with J_n^2 -> 1 / (pi k r) on average and Phi ~ k^(-8/3)
                c += (8 / 15) * SIGMA**2 * l ** (-2 / 3) * K ** (-5 / 3) / (np.pi * radii[i])
            assert P[n, i, j] == pytest.approx((2 if n else 1) * c, abs=5e-7 * SIGMA**2)
    # the cross lines sum to g(|r_i - r_j|) (Neumann's addition theorem); R_01 is analytic
    assert P[:, 0, 1].sum() == pytest.approx(float(R.transverse_correlation(4.0, SIGMA, L)), abs=1e-8)
    np.testing.assert_allclose(h["f_hz"][:3], np.arange(3) * OMEGA / (2 * np.pi))


@pytest.mark.slow
def test_hover_synthesis_lines_within_standard_error():
    radii = np.array([2.0, 6.0])
    nt = 64
    dt = 2 * np.pi / OMEGA / nt
    grid = R.field_grid(SIGMA, L, max_separation=2 * radii.max(), kappa_max=np.pi / (dt * OMEGA * radii.max()))
    n_real = 150
    w = np.asarray(R.sample_gusts(jax.random.PRNGKey(0), np.arange(n_real), grid, radii, np.arange(nt) * dt,
                                  OMEGA, 0.0))
    W = np.fft.rfft(w, axis=1) / nt  # one revolution: each harmonic n is one FFT bin
    Pm = np.abs(W[:, :9, :]) ** 2
    Pm[:, 1:] *= 2
    est, se = Pm.mean(0), Pm.std(0, ddof=1) / math.sqrt(n_real)
    # the grid's exact lines (Jacobi-Anger): sum_m G_m J_n(kappa_m r)^2 (x 2 for n >= 1)
    h = R.element_harmonics(grid, radii, OMEGA, 0.0, 8)
    Hn = np.abs(np.asarray(h["H"])) ** 2  # (m, 2N+1, NN)
    lines_grid = np.einsum("m,mnj->nj", np.asarray(h["weight"]), Hn[:, 8:, :]) * np.r_[1, [2] * 8][:, None]
    assert np.all(np.abs(est - lines_grid) < 4 * se)
    exact = np.asarray(R.hover_lines(radii, OMEGA, SIGMA, L, n_max=8)["power"])
    lines_exact = np.stack([exact[:, 0, 0], exact[:, 1, 1]], axis=1)
    # the grid's lines against the exact ones: within the variance the grid leaves out or lumps
    assert np.max(np.abs(lines_grid - lines_exact)) <= R.grid_error(grid, SIGMA, L) * SIGMA**2 + 1e-12
    assert np.all(np.abs(est - lines_exact) < 4 * se + R.grid_error(grid, SIGMA, L) * SIGMA**2)


@pytest.mark.slow
@pytest.mark.parametrize("spectrum", SPECTRA)
def test_omega_to_zero_gives_the_body_fixed_taylor_spectrum(spectrum):
    V = 10.0
    f = np.array([0.02, 0.2, 1.0, 5.0, 10.0])
    a = R.averaged_spectrum(5.0, f, 0.0, V, SIGMA, L, spectrum, dtau=2e-3)
    ref = np.asarray(LINE[spectrum](f, SIGMA, L, V, "lateral"))
    np.testing.assert_allclose(np.asarray(a["g"]), ref, rtol=3e-4)
    assert np.max(np.asarray(a["error"])) < 1e-3 * ref.max()  # the Richardson steps' size
    # two stations on the x axis (Omega = 0): w_j(t) = w_i(t - d), d = (r_j - r_i) / V, so
    # G_ij = G e^(-2 pi i f d)
    c = R.averaged_spectrum(2.0, f, 0.0, V, SIGMA, L, spectrum, dtau=2e-3, radius_j=5.0)
    np.testing.assert_allclose(np.asarray(c["g"]), ref * np.exp(-2j * np.pi * f * 3.0 / V), rtol=3e-4, atol=1e-8)


@pytest.mark.slow
def test_forward_flight_spectrum_peaks_at_multiples_of_omega():
    mu = 0.05
    V, r = mu * OMEGA * R_TIP, 6.0  # r / L = 0.2
    f0 = OMEGA / (2 * np.pi)
    f = np.concatenate([[n * f0, (n - 0.5) * f0, (n + 0.5) * f0] for n in (1, 2, 3)])
    G = np.asarray(R.averaged_spectrum(r, f, OMEGA, V, SIGMA, L, dtau=4e-3)["g"]).reshape(3, 3)
    assert np.all(G[:, 0] > 3 * G[:, 1]) and np.all(G[:, 0] > 3 * G[:, 2])
    body = np.asarray(von_karman(f.reshape(3, 3)[:, 0], SIGMA, L, V, "lateral"))
    assert np.all(G[:, 0] > body)  # the blade meets more at n Omega than the hub does


def _jacobi_anger_spectrum(f_hz, r, V, K=200.0, n_max=60):
    """The second method: G(f) = 4 pi S(2 pi f), S(w) = (1/V) sum_n int Phi_ww(k1_n, k2)
    J_n(kappa r)^2 dk2 with k1_n = (n Omega - w) / V (each component's harmonics sit at
    n Omega - k1 V), scipy.quad on |k2| < K rad/m."""
    w, tot = 2 * np.pi * f_hz, 0.0
    for n in range(-n_max, n_max + 1):
        k1 = (n * OMEGA - w) / V
        if abs(k1) < K:
            tot += 2 * si.quad(lambda k2: _phi(math.hypot(k1, k2)) * sp.jv(n, math.hypot(k1, k2) * r) ** 2, 0, K,
                               limit=2000)[0]
    return 4 * np.pi * tot / V


@pytest.mark.slow
def test_forward_flight_spectrum_against_jacobi_anger():
    V, r = 0.05 * OMEGA * R_TIP, 6.0
    f0 = OMEGA / (2 * np.pi)
    f = np.array([0.5 * f0, f0, 2 * f0])  # a trough and two peaks
    a = R.averaged_spectrum(r, f, OMEGA, V, SIGMA, L)
    ref = np.array([_jacobi_anger_spectrum(x, r, V) for x in f])
    # within the transform's own error estimate, plus 1e-3 for the quadrature's end at K
    assert np.all(np.abs(np.asarray(a["g"]) - ref) <= np.asarray(a["error"]) + 1e-3 * ref)
    assert np.all(np.abs(np.asarray(a["g"])[1:] / ref[1:] - 1) < 1e-3)  # the peaks, to 0.1 %


@pytest.mark.slow
def test_forward_flight_correlation_synthesis_against_exact():
    V, radii = 0.1 * OMEGA * R_TIP, np.array([3.0, 7.0])
    grid = R.field_grid(SIGMA, L, max_separation=2 * R_TIP + V * 0.2, kappa_max=1.5)
    n_az = 8
    t = np.arange(n_az) * 2 * np.pi / OMEGA / n_az
    taus = np.array([0.0, 0.03, 0.11, 0.2])
    tt = (t[:, None] + taus[None, :]).ravel()
    n_real = 300
    w = np.asarray(R.sample_gusts(jax.random.PRNGKey(5), np.arange(n_real), grid, radii, tt, OMEGA, V,
                                  nyquist=False)).reshape(n_real, n_az, taus.size, 2)
    prod = w[:, :, :1, :, None] * w[:, :, :, None, :]  # w_i(t) w_j(t + tau): (n_real, n_az, n_tau, 2, 2)
    exact = np.asarray(R.gust_correlation(radii, t[:, None], taus[None, :], OMEGA, V, SIGMA, L))
    # per azimuth (cyclostationary), and averaged over the azimuth
    bias = SIGMA**2 - float(grid.variance())
    est, se = prod.mean(0), prod.std(0, ddof=1) / math.sqrt(n_real)
    assert np.mean(np.abs(est - exact) < 4 * se + bias) > 0.99
    pa = prod.mean(1)
    est, se = pa.mean(0), pa.std(0, ddof=1) / math.sqrt(n_real)
    assert np.all(np.abs(est - exact.mean(0)) < 4 * se + bias)
    # the correlation depends on the azimuth in forward flight, not in hover
    Rh = np.asarray(R.gust_correlation(radii, t[:, None], taus[None, :], OMEGA, 0.0, SIGMA, L))
    np.testing.assert_allclose(Rh, np.broadcast_to(Rh[:1], Rh.shape), rtol=1e-12)
    assert np.ptp(exact[:, 2, 0, 1]) > 0.01 * SIGMA**2


def test_harmonic_order_is_the_smallest_that_keeps_the_tolerance():
    """harmonic_order against a scan written here: the smallest N whose worst element
    drops sum_m G_m (1 - J_0^2 - 2 sum_{n=1..N} J_n^2 (kappa_m r)) <= tol sigma_grid^2
    (Neumann's identity), for an N inside the first table of orders, past a few
    doublings of it and at n_limit; beyond n_limit a refusal that names tol."""
    grid = R.field_grid(SIGMA, L, max_separation=12.0, kappa_max=3.0)
    radii = np.array([0.0, 2.0, 6.0, 8.0])
    G, x = np.asarray(grid.weight), np.asarray(grid.kappa)[:, None] * radii[None, :]
    J2 = sp.jv(np.arange(61)[:, None, None], x[None]) ** 2
    kept = J2[0] + 2.0 * np.concatenate([np.zeros_like(x)[None], np.cumsum(J2[1:], axis=0)])
    worst = np.max(np.einsum("m,nmj->nj", G, 1.0 - kept), axis=1)  # N = 0..60
    seen = set()
    for tol in (1e-2, 1e-4, 1e-8, 1e-12):
        N = int(np.argmax(worst <= tol * G.sum()))
        assert worst[N] <= tol * G.sum() < worst[N - 1] and N < 60
        assert R.harmonic_order(grid, radii, tol) == N, tol
        assert R.harmonic_order(grid, radii, tol, n_limit=N) == N
        with pytest.raises(InputError, match="tol"):
            R.harmonic_order(grid, radii, tol, n_limit=N - 1)
        seen.add(N > R.FIRST_ORDERS)
    assert seen == {False, True}


@pytest.mark.slow
def test_harmonics_sum_to_the_synthesized_gusts():
    V, radii, psi0 = 10.0, np.array([2.0, 6.0]), 0.3
    grid = R.field_grid(SIGMA, L, max_separation=12.0, kappa_max=3.0)
    N = R.harmonic_order(grid, radii, tol=1e-10)
    h = R.element_harmonics(grid, radii, OMEGA, V, N, psi0=psi0)
    assert np.all(np.asarray(h["dropped"]) <= 1e-10 * float(grid.variance()))
    h0 = R.element_harmonics(grid, radii, OMEGA, V, 0, psi0=psi0)
    assert np.asarray(h0["dropped"])[1] > 0.3 * SIGMA**2  # a coarse truncation says what it drops
    t = np.linspace(0.0, 0.5, 40)
    key = jax.random.PRNGKey(3)
    w = np.asarray(R.sample_gusts(key, np.arange(2), grid, radii, t, OMEGA, V, psi0=psi0, nyquist=False))
    e = np.exp(1j * np.asarray(h["omega_n"])[:, :, None] * t[None, None, :])
    u = np.einsum("mnj,mnt->mtj", np.asarray(h["H"]), e)
    for r in range(2):
        ph = np.asarray(realization_phases(key, r, grid.n, R.STREAM_FIELD))
        wj = np.real(np.einsum("m,mtj->tj", np.sqrt(2 * np.asarray(h["weight"])) * np.exp(1j * ph), u))
        # the dropped harmonics' rms, with room for their sum over the components
        assert np.max(np.abs(wj - w[r])) < 10 * math.sqrt(float(np.max(h["dropped"]))) + 1e-9


@pytest.mark.slow
def test_rotational_spectrum_api():
    f = np.array([0.5, OMEGA / (2 * np.pi), 6.0])
    rot = Rotor(speed=OMEGA, advance_ratio=0.05, sigma_w=SIGMA, length_scale=L)
    out = R.rotational_spectrum(rot, 6.0, f, tip_radius=R_TIP)
    assert out["kind"] == "continuous"
    np.testing.assert_allclose(np.asarray(out["body_fixed"]),
                               np.asarray(von_karman(f, SIGMA, L, 0.05 * OMEGA * R_TIP, "lateral")))
    assert np.asarray(out["g"])[1] > np.asarray(out["body_fixed"])[1]
    dt = 2e-3
    grid = R.grid_for_rotor(rot, R_TIP, dt)
    assert grid.kappa_max == pytest.approx(np.pi / (dt * (OMEGA * R_TIP * 1.05)))
    assert grid.max_separation == 2 * R_TIP and float(grid.variance()) < SIGMA**2
    w = R.sample_gusts(jax.random.PRNGKey(0), np.arange(1), grid, np.array([2.0, R_TIP]), np.arange(16) * dt,
                       OMEGA, 0.05 * OMEGA * R_TIP)
    assert w.shape == (1, 16, 2) and np.all(np.isfinite(np.asarray(w)))
    hov = R.rotational_spectrum(Rotor(speed=OMEGA, sigma_w=SIGMA, length_scale=L), 6.0, f, tip_radius=R_TIP)
    assert hov["kind"] == "lines" and hov["f_hz"][1] == pytest.approx(OMEGA / (2 * np.pi))


def test_bad_input():
    with pytest.raises(InputError, match="length_scale"):
        R.field_grid(SIGMA, -1.0, max_separation=4.0)
    with pytest.raises(InputError, match="field_spectrum"):
        R.transverse_correlation(1.0, SIGMA, L, "kolmogorov")
    with pytest.raises(InputError, match="max_separation"):
        R.field_grid(SIGMA, L, max_separation=0.0)
    grid = R.field_grid(SIGMA, L, max_separation=4.0, kappa_max=5.0)
    with pytest.raises(InputError, match="dt <="):
        R.sample_gusts(jax.random.PRNGKey(0), np.arange(2), grid, np.array([2.0]), np.arange(10) * 0.05, OMEGA, 0.0)
    with pytest.raises(InputError, match="radii"):
        R.sample_gusts(jax.random.PRNGKey(0), np.arange(2), grid, np.array([-2.0]), np.arange(10) * 1e-4, OMEGA, 0.0)
    with pytest.raises(InputError, match="speed"):
        R.averaged_spectrum(2.0, [1.0], OMEGA, 0.0, SIGMA, L)


@pytest.mark.slow
def test_plot_draws_both_panels():
    from jaxblade.plots.rotational import plot_rotational_spectrum

    f = np.linspace(0.01, 10.0, 50)
    fig = plot_rotational_spectrum(f, 1 / (1 + f), 1 / (1 + f) ** 2, OMEGA, hover_f_hz=np.arange(3) * 4.3,
                                   hover_power=np.array([0.6, 0.2, 0.05]))
    assert len(fig.axes) == 2 and len(fig.axes[0].lines) >= 2
