"""Any one-sided gust spectrum through every variance method (issue 15, the gust).

Dryden and von Karman spectra of the transverse gust velocity w_G on Shinozuka bins,
alpha_G = w_G / u0: the per-bin values are the spectrum over u0^2, every method takes
them (exact weights, time-frequency weights, Monte Carlo amplitudes, superposition),
the bins' captured variance is checked against the band integral, and at mu = 0 (a
steady stream) the exact variance is the integral of the spectrum times |H(f)|^2 with
H the blade's frequency response from the steady system's resolvent (independent of
the periodic machinery). Small sizes: an 8-state blade, few bins and azimuths.
"""

import json
import math
from dataclasses import replace
from types import SimpleNamespace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxblade import api
from jaxblade.casefile import CaseFileError, load_case, to_case
from jaxblade.cli.main import main
from jaxblade.errors import InputError
from jaxblade.mc.kernel import run_grid
from jaxblade.params import Case, Flow, Gust, Sizes
from jaxblade.periodic.responses import bin_weights
from jaxblade.structure.calibrate import default_blade
from jaxblade.systems.build import bin_aero, classical_system
from jaxblade.systems.build import onera_system
from jaxblade.turbulence import spectra

SIZES = Sizes(n_flap=2, n_torsion=1, n_elements=2)
U0 = 23.0
SHAPED = {"dryden": spectra.dryden, "von-karman": spectra.von_karman}
SIGMA, L = 1.0, 5.0  # m/s, m: the corner V / (2 pi L) = 0.73 Hz


@pytest.fixture(scope="module")
def blade():
    return default_blade(sizes=SIZES)


def shaped_case(blade, spectrum, n_bins, mu=0.1, f_hi_hz=40.0):
    g = Gust(**spectra.alpha_spectrum_fields(spectrum, u0=U0, f_lo_hz=0.0, f_hi_hz=f_hi_hz, n_bins=n_bins,
                                             sigma=SIGMA, length_scale=L))
    return Case(blade=blade, sizes=SIZES, flow=Flow(u0=U0, mu=mu), gust=g)


# ------------------------------------------------------------ the bins (cheap)


def test_flat_is_todays_gust_bit_for_bit():
    g0 = Gust()
    g = Gust(**spectra.alpha_spectrum_fields("flat", u0=U0, level=g0.alpha_psd))
    assert g == g0 and g.alpha_band_variance is None
    w = np.asarray(bin_weights(SimpleNamespace(gust=g)))
    assert np.array_equal(w, np.asarray(g0.alpha_psd * g0.bin_width_hz * jnp.ones(40)))
    res = spectra.alpha_resolution(g0)
    assert res["resolved"] and res["relative_difference"] == 0.0 and res["spectrum"] == "flat"


@pytest.mark.parametrize("spectrum", sorted(SHAPED))
def test_per_bin_values_are_the_velocity_spectrum_over_u0_squared(spectrum):
    f = spectra.alpha_spectrum_fields(spectrum, u0=U0, f_lo_hz=2.0, f_hi_hz=42.0, n_bins=8, sigma=SIGMA,
                                      length_scale=L)
    g = Gust(**f)
    fc = 2.0 + (np.arange(8) + 0.5) * 5.0
    expect = np.asarray(SHAPED[spectrum](fc, SIGMA, L, U0, "lateral")) / U0**2
    np.testing.assert_allclose(np.asarray(g.alpha_psd), expect, rtol=1e-15)
    alpha, _ = spectra.bins_from_gust(g)
    np.testing.assert_array_equal(np.asarray(alpha.psd), np.asarray(g.alpha_psd))
    assert g.alpha_spectrum == spectrum and g.f_lo_hz == 2.0 and g.n_bins == 8


def test_band_integral_against_the_closed_form_dryden_integral():
    """Transverse Dryden: int_0^X (1 + 3x^2)/(1 + x^2)^2 dx = 2 atan X - X/(1 + X^2), so
    the band [f0, f1] holds sigma^2/pi [F(x1) - F(x0)] with x = 2 pi f L / V."""
    F = lambda x: 2 * math.atan(x) - x / (1 + x * x)  # noqa: E731
    x = lambda f: 2 * math.pi * f * L / U0  # noqa: E731
    for f0, f1 in ((0.0, 40.0), (3.0, 11.0)):
        closed = SIGMA**2 / math.pi * (F(x(f1)) - F(x(f0)))
        got = spectra.band_variance("dryden", f0, f1, sigma=SIGMA, length_scale=L, airspeed=U0)
        assert got == pytest.approx(closed, rel=1e-9)
    g = Gust(**spectra.alpha_spectrum_fields("dryden", u0=U0, n_bins=8, sigma=SIGMA, length_scale=L))
    assert float(g.alpha_band_variance) == pytest.approx(SIGMA**2 / math.pi * F(x(40.0)) / U0**2, rel=1e-9)


def test_table_band_integral_is_the_interpolant_integral():
    f = np.array([0.0, 1.0, 4.0, 10.0, 40.0])
    G = np.array([2.0, 1.5, 0.4, 0.1, 0.01])
    got = spectra.band_variance("table", 0.0, 40.0, table=(f, G))
    assert got == pytest.approx(float(np.sum(np.diff(f) * (G[1:] + G[:-1]) / 2)), rel=1e-10)


def test_resolution_flags_the_issue_example():
    """von Karman, sigma = 2 m/s, L = 50 m, V = 23 m/s on 40 bins of 1 Hz: the issue's
    1.22 (m/s)^2 of the band's 3.96 is the longitudinal form (the `gust` command's
    default); the transverse form of alpha_G captures 1.62 of 3.95. 4000 bins resolve
    both."""
    long = dict(sigma=2.0, length_scale=50.0, airspeed=U0, component="longitudinal")
    bins = spectra.gust_spectrum_bins("von-karman", 2.0, 50.0, U0, "longitudinal", f_hi_hz=40.0, n_bins=40)
    r = spectra.resolution(bins, spectra.band_variance("von-karman", 0.0, 40.0, **long))
    assert r["captured_variance"] == pytest.approx(1.22135, rel=1e-4) and not r["resolved"]
    assert r["band_variance"] == pytest.approx(3.96486, rel=1e-4)
    kw = dict(u0=U0, sigma=2.0, length_scale=50.0)
    coarse = spectra.alpha_resolution(Gust(**spectra.alpha_spectrum_fields("von-karman", n_bins=40, **kw)))
    assert coarse["captured_variance"] * U0**2 == pytest.approx(1.61979, rel=1e-4)
    assert coarse["band_variance"] * U0**2 == pytest.approx(3.95315, rel=1e-4)
    assert not coarse["resolved"] and coarse["relative_difference"] == pytest.approx(-0.5903, abs=1e-4)
    fine = spectra.alpha_resolution(Gust(**spectra.alpha_spectrum_fields("von-karman", n_bins=4000, **kw)))
    assert fine["resolved"] and abs(fine["relative_difference"]) < 1e-6


@pytest.mark.slow
def test_every_method_takes_the_same_per_bin_values(blade):
    """The exact and time-frequency weights and the Monte Carlo amplitudes (onera-mc and
    onera-superposed share run_grid) are the per-bin values, from bins_from_gust."""
    c = shaped_case(blade, "von-karman", 8)
    psd, df = np.asarray(c.gust.alpha_psd), c.gust.bin_width_hz
    np.testing.assert_array_equal(np.asarray(bin_weights(c)), psd * df)
    grid = run_grid(c, 1.0 / 800.0, 1.0)
    np.testing.assert_allclose(np.asarray(grid.alpha.amplitudes()), np.sqrt(2 * psd * df), rtol=1e-15)
    np.testing.assert_allclose(grid.alpha.f_hz, c.gust.bin_centres_hz())
    # gradients flow through the per-bin level and through sigma
    dw = jax.grad(lambda p: jnp.sum(bin_weights(replace(c, gust=replace(c.gust, alpha_psd=p)))))(c.gust.alpha_psd)
    np.testing.assert_allclose(np.asarray(dw), df)
    ds = jax.grad(lambda s: jnp.sum(spectra.alpha_spectrum_fields("dryden", u0=U0, n_bins=8, sigma=s,
                                                                  length_scale=L)["alpha_psd"]))(2.0)
    tot = float(np.sum(spectra.alpha_spectrum_fields("dryden", u0=U0, n_bins=8, sigma=2.0, length_scale=L)["alpha_psd"]))
    assert float(ds) == pytest.approx(2 * tot / 2.0, rel=1e-12)


def test_gust_bad_per_bin_values_are_refused():
    with pytest.raises(InputError, match="alpha_psd"):
        Gust(alpha_psd=np.ones(5), n_bins=4)
    with pytest.raises(InputError, match="alpha_psd"):
        Gust(alpha_psd=-np.ones(4), n_bins=4)
    with pytest.raises(InputError, match="spectrum"):
        spectra.alpha_spectrum_fields("kaimal", u0=U0)
    with pytest.raises(InputError, match="sigma"):
        spectra.alpha_spectrum_fields("dryden", u0=U0, sigma=-1.0, length_scale=L)


# ------------------------------------------------------------ case files (cheap)


def _write(tmp_path, gust: str, name="c.toml"):
    p = tmp_path / name
    p.write_text('[figure]\nnumber = 1\nkind = "variance"\n[gust]\n' + gust, encoding="utf-8")
    return p


@pytest.mark.slow
def test_case_file_spectra(tmp_path):
    c = to_case(load_case(_write(tmp_path, 'spectrum = "dryden"\nsigma_m_s = 1.0\nlength_scale_m = 5.0\nbins = 8\n')))
    ref = spectra.alpha_spectrum_fields("dryden", u0=U0, n_bins=8, sigma=1.0, length_scale=5.0)
    np.testing.assert_array_equal(np.asarray(c.gust.alpha_psd), np.asarray(ref["alpha_psd"]))
    assert c.gust.alpha_spectrum == "dryden"
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "w.txt").write_text("f_hz G\n0 1.0\n20 0.5\n40 0.1\n", encoding="utf-8")
    c = to_case(load_case(_write(tmp_path, 'spectrum = "table"\ntable = "w.txt"\nbins = 4\n', "sub/t.toml")))
    fc = (np.arange(4) + 0.5) * 10.0
    np.testing.assert_allclose(np.asarray(c.gust.alpha_psd), np.interp(fc, [0, 20, 40], [1.0, 0.5, 0.1]) / U0**2)
    assert float(c.gust.alpha_band_variance) == pytest.approx((0.75 * 20 + 0.3 * 20) / U0**2, rel=1e-10)
    assert to_case(load_case(_write(tmp_path, "bins = 40\n"))).gust == Gust()  # flat default unchanged
    # issue 29: bins = "auto", the program's non-uniform bins (the same as the API's)
    c = to_case(load_case(_write(tmp_path, 'spectrum = "dryden"\nsigma_m_s = 1.5\nlength_scale_m = 200.0\n'
                                           'bins = "auto"\n')))
    ref = spectra.alpha_spectrum_fields("dryden", u0=U0, n_bins="auto", sigma=1.5, length_scale=200.0)
    assert c.gust.bin_edges_hz == ref["bin_edges_hz"] and c.gust.n_bins == ref["n_bins"] < 400
    with pytest.raises(CaseFileError) as e:
        load_case(_write(tmp_path, 'bins = "many"\n'))
    assert '"auto"' in str(e.value)


@pytest.mark.parametrize("gust, key", [
    ('spectrum = "kaimal"\n', "gust.spectrum"),
    ('spectrum = "dryden"\nsigma_m_s = "1"\nlength_scale_m = 5.0\n', "gust.sigma_m_s"),
    ('spectrum = "dryden"\nsigma_m_s = 1.0\n', "gust.length_scale_m"),
    ('spectrum = "dryden"\nsigma_m_s = 1.0\nlength_scale_m = 5.0\npsd_deg2_hz = 0.1\n', "gust.psd_deg2_hz"),
    ('sigma_m_s = 1.0\n', "gust.sigma_m_s"),
    ('spectrum = "table"\n', "gust.table"),
    ('spectrum = "table"\ntable = "missing.txt"\n', "gust.table"),
    ('spectrum = "flat"\nscale = 3\n', "gust.scale"),
])
def test_case_file_gust_errors(tmp_path, gust, key):
    with pytest.raises(CaseFileError) as ei:
        to_case(load_case(_write(tmp_path, gust)))
    assert ei.value.name == key and "c.toml" in str(ei.value)


# ------------------------------------------------------------ the methods (slow)


_F_CHUNK = 256


@jax.jit
def _classical_AB(sysC, ba):
    """Eq. 16's A(C(k)) and gust input b at each of ba's frequencies (mu = 0)."""
    return (jax.vmap(lambda Ck, w: sysC.A(0.0, Ck, w))(ba.C, ba.omega),
            jax.vmap(lambda b: sysC.b_gust(0.0, b))(ba))


def _resolvent_H(case, f_hz, model):
    """(n_f, 2) complex tip responses [w_tip (m), phi_tip (rad)] per rad of alpha_G at
    f_hz, from the steady (mu = 0) system: H = C (i omega I - A)^-1 B. ONERA: A, B of
    Eq. 17 at U = u0; classical: Eq. 16 with C(k), S(k) at each frequency."""
    s = 2j * np.pi * np.asarray(f_hz)
    if model == "onera":
        sysO = onera_system(case)
        A, B = (np.asarray(x) for x in sysO.AB(U0, 0.0))
        A, B, C = np.broadcast_to(A, (s.size,) + A.shape), np.broadcast_to(B, (s.size, B.size)), sysO.outputs
    else:
        sysC = classical_system(case)
        # in chunks of one size (the last padded with its last frequency): one program and
        # one set of bin_aero's eager ops for every frequency count, not one per count
        n, pad = s.size, -s.size % _F_CHUNK
        f = np.pad(np.asarray(f_hz, dtype=float), (0, pad), mode="edge").reshape(-1, _F_CHUNK)
        A, B = (np.concatenate(x)[:n] for x in zip(*(_classical_AB(sysC, bin_aero(case, c)) for c in f)))
        C = sysC.outputs
    X = np.linalg.solve(s[:, None, None] * np.eye(A.shape[-1]) - A, B[..., None])[..., 0]
    return X @ np.asarray(C)[:2].T


def _closed_form(case, spectrum, model, n_panels=200, k=10):
    """int_band S_alpha |H|^2 df by composite Gauss-Legendre (n_panels x k = 2000 nodes)."""
    x, w = np.polynomial.legendre.leggauss(k)
    e = np.linspace(case.gust.f_lo_hz, case.gust.f_hi_hz, n_panels + 1)
    h, m = np.diff(e) / 2, (e[1:] + e[:-1]) / 2
    f, wt = (m[:, None] + h[:, None] * x).ravel(), (h[:, None] * w).ravel()
    S = np.asarray(SHAPED[spectrum](f, SIGMA, L, U0, "lateral")) / U0**2
    return (S[:, None] * np.abs(_resolvent_H(case, f, model)) ** 2 * wt[:, None]).sum(0)


@pytest.mark.slow
@pytest.mark.parametrize("model, spectrum", [("onera", "dryden"), ("classical", "von-karman")])
def test_mu0_exact_is_the_spectrum_times_the_squared_frequency_response(blade, model, spectrum):
    """mu = 0: the exact variance is flat in azimuth; on 160 bins it is the midpoint sum
    sum_i S_i |H(f_i)|^2 df of the resolvent's H (to the integrator's error) and the
    closed-form integral to the midpoint rule's error (measured 4e-5), where 40 bins'
    midpoint sum is not yet the integral. Each model with one spectrum: the solver takes
    the bins' levels whatever spectrum made them (each spectrum's a compile of its own:
    its name is static), so the pairs cover both models and both spectra's levels."""
    c = shaped_case(blade, spectrum, 160, mu=0.0)
    closed = _closed_form(c, spectrum, model)
    r = api.variance(c, f"{model}-exact", n_azimuth=4)
    got = np.array([np.mean(r.var_w), np.mean(r.var_phi)])
    assert np.ptp(r.var_w) < 1e-9 * got[0] and np.ptp(r.var_phi) < 1e-9 * got[1]
    mids = {}
    for n_bins in (40, 160):
        cn = shaped_case(blade, spectrum, n_bins, mu=0.0)
        H2 = np.abs(_resolvent_H(cn, cn.gust.bin_centres_hz(), model)) ** 2
        mids[n_bins] = (np.asarray(cn.gust.alpha_psd)[:, None] * H2).sum(0) * cn.gust.bin_width_hz
    np.testing.assert_allclose(got, mids[160], rtol=1e-6)
    np.testing.assert_allclose(got, closed, rtol=1e-3)
    assert np.all(np.abs(mids[40] / closed - 1) > 0.005)  # 1 Hz bins: not the integral yet


@pytest.mark.slow
@pytest.mark.parametrize("spectrum", ["von-karman"])
def test_every_method_agrees_with_the_exact_one_on_a_shaped_spectrum(blade, spectrum):
    """mu = 0.1, 8 bins: classical-tf is classical-exact (deterministic, its settling
    tolerance); onera-mc and onera-superposed are within their standard errors of the
    exact variance of the same discrete-time system (onera-exact at their dt). Von
    Karman only: the methods take the bins' levels whatever spectrum made them (the
    Dryden levels are checked against the closed form by the mu = 0 test above)."""
    c = shaped_case(blade, spectrum, 8)
    tf = api.variance(c, "classical-tf", n_azimuth=8)
    ce = api.variance(c, "classical-exact", n_azimuth=8)
    for a, b in ((tf.var_w, ce.var_w), (tf.var_phi, ce.var_phi)):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-6 * np.max(b))
    kw = dict(realizations=256, seed=2, duration=1.0, settle_time=0.25)
    ex = api.variance(c, "onera-exact", discrete_dt=1.0 / 800.0)
    mc = api.variance(c, "onera-mc", **kw)
    sp = api.variance(c, "onera-superposed", **kw)
    np.testing.assert_allclose(sp.var_w, mc.var_w, rtol=1e-9)
    for r in (mc, sp):
        for var, se, e in ((r.var_w, r.stderr_var_w, ex.var_w), (r.var_phi, r.stderr_var_phi, ex.var_phi)):
            z = (np.asarray(var) - np.asarray(e)) / np.asarray(se)
            assert np.max(np.abs(z)) < 4.5 and abs(np.mean(z)) < 3.0
    # the shaped spectrum is not a flat one of the same variance: that would differ (the
    # flat levels per bin, the rest of the gust kept: the program compiled above, run again)
    flat = replace(c, gust=replace(c.gust, alpha_psd=np.full(c.gust.n_bins, np.mean(c.gust.alpha_psd))))
    ef = api.variance(flat, "onera-exact", discrete_dt=1.0 / 800.0)
    zf = (np.asarray(ef.var_w) - np.asarray(ex.var_w)) / np.asarray(mc.stderr_var_w)
    assert np.mean(np.abs(zf)) > 5
    for r in (tf, ce, ex, mc, sp):
        assert r.info["gust_spectrum"]["spectrum"] == spectrum


# ------------------------------------------------------------ the CLI (in process)


@pytest.mark.parametrize("argv, name", [
    (["--spectrum", "table"], "--table"),
    (["--spectrum", "dryden", "--sigma", "-1"], "--sigma"),
    (["--spectrum", "von-karman", "--length-scale", "0"], "--length-scale"),
    (["--table", "x.txt"], "--table"),
    (["--spectrum", "table", "--table", "missing.txt"], "--table"),
])
def test_cli_variance_spectrum_errors_before_any_compile(argv, name, capsys):
    assert main(["variance", *argv]) == 2
    err = capsys.readouterr().err
    assert name in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


@pytest.mark.slow
def test_cli_variance_warns_where_the_bins_do_not_resolve_the_spectrum(capsys):
    # the module's blade (SIZES): its p-k verdict is the program the classical tests above compiled
    args = ["variance", "--method", "classical-exact", "--n-flap", "2", "--n-torsion", "1", "--n-elements", "2",
            "--azimuth-bins", "4", "--spectrum", "von-karman", "--sigma", "2", "--length-scale", "50", "--json"]
    assert main(args) == 2  # refused before any compile (issue 29), naming the bins that do
    assert "do not resolve" in capsys.readouterr().err
    assert main([*args, "--allow-unresolved"]) == 0
    cap = capsys.readouterr()
    res = json.loads(cap.out)["info"]["gust_spectrum"]
    assert not res["resolved"] and res["captured_variance"] * U0**2 == pytest.approx(1.61979, rel=1e-4)
    assert "do not resolve" in cap.err and "-59.0 %" in cap.err
    # the gust command says the same of its records (the issue's 1.22), and nothing with fine bins
    gust = ["gust", "--spectrum", "von-karman", "--sigma", "2", "--length-scale", "50", "--duration", "2"]
    assert main([*gust, "--json", "--allow-unresolved"]) == 0
    cap = capsys.readouterr()
    assert "do not resolve" in cap.err and "-69.2 %" in cap.err
    assert json.loads(cap.out)["target_variance"] == pytest.approx(1.22135, rel=1e-4)
    assert main([*gust[:-1], "20", "--bins", "4000"]) == 0
    assert "do not resolve" not in capsys.readouterr().err


def test_bins_needed_is_the_fewest_uniform_bins_against_the_closed_form():
    """Issue 29 (4): the Dryden longitudinal spectrum integrates in closed form, to F:
    sigma^2 (2/pi) atan(2 pi F L / V) (MIL-F-8785C's form; -> sigma^2 as F -> inf). With
    G written here, the midpoint sum of bins_needed's count is within 1 % of that, and
    one bin fewer is not."""
    s, L, V, F = 1.5, 200.0, 25.0, 40.0
    exact = s**2 * (2 / math.pi) * math.atan(2 * math.pi * F * L / V)
    assert exact == pytest.approx(s**2, rel=2e-3)  # the band holds nearly all of sigma^2

    def midpoint(n):
        f = (np.arange(n) + 0.5) * F / n
        x = 2 * math.pi * f * L / V
        return float(np.sum(s**2 * 2 * L / math.pi / (1 + x**2) * 2 * math.pi / V) * F / n)

    n = spectra.bins_needed("dryden", 0.0, F, sigma=s, length_scale=L, airspeed=V, component="longitudinal")
    assert abs(midpoint(n) / exact - 1) <= 0.01 < abs(midpoint(n - 1) / exact - 1)
    assert n == 1694


@pytest.mark.slow
def test_cli_refuses_unresolved_bins_naming_the_count(capsys):
    """Issue 29 (4): the issue's gust (Dryden, L = 200 m, 200 bins on 0-40 Hz: 30 % of
    the band's variance) is refused (exit 2) naming the bins that resolve it; with those
    it runs and says what part of sigma^2 its target is. The UAV wing's variance at 40
    bins is refused the same way, before any compile."""
    gust = ["gust", "--spectrum", "dryden", "--sigma", "1.5", "--length-scale", "200", "--airspeed", "25",
            "--duration", "2"]
    assert main([*gust, "--bins", "200"]) == 2
    err = capsys.readouterr().err
    assert "--bins = 200" in err and "-69.8 %" in err and "1694 uniform bins" in err and "--allow-unresolved" in err
    assert "or --bins auto (non-uniform bins" in err  # the program's choice, named beside the uniform count
    assert main([*gust, "--bins", "auto", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)["resolution"]
    assert res["resolved"] and res["non_uniform"] and res["n_bins"] < 1694 / 5
    assert main([*gust, "--bins", "1694"]) == 0
    out = capsys.readouterr().out
    assert "% of the spectrum's 2.24929 (m/s)^2 on the band (100.0 % of sigma^2 = 2.25 (m/s)^2)" in out
    assert main(["variance", "--case", "examples/uav_wing.toml", "--method", "classical-exact", "--bins", "40"]) == 2
    err = capsys.readouterr().err
    assert "--bins = 40" in err and "958 uniform bins" in err and "--bins auto" in err


# ------------------------------------------------------------ non-uniform bins (issue 29)


def test_auto_bins_capture_the_closed_form_dryden_variance_with_far_fewer_bins():
    """Issue 29: --bins auto. The transverse Dryden spectrum of the UAV wing's gust (sigma
    1.5 m/s, L = 200 m, V = 25 m/s) on 0-20 Hz integrates in closed form to sigma^2/pi
    (2 atan X - X/(1 + X^2)), X = 2 pi 20 L / V; the non-uniform bins' midpoint sum
    sum_k G(f_k) Df_k is within 1 % of it, with f_k the edges' midpoints, and they are
    far fewer than the uniform count that does the same (bins_needed: 958), never wider
    than the 40 start bins, and their edges lie on a grid of the finest width."""
    s, L_, V, F = 1.5, 200.0, 25.0, 20.0
    X = 2 * math.pi * F * L_ / V
    closed = s**2 / math.pi * (2 * math.atan(X) - X / (1 + X * X))
    e = np.asarray(spectra.auto_bin_edges("dryden", 0.0, F, sigma=s, length_scale=L_, airspeed=V))
    w, f = np.diff(e), 0.5 * (e[1:] + e[:-1])
    x = 2 * math.pi * f * L_ / V
    G = s**2 * (L_ / math.pi) * (1 + 3 * x**2) / (1 + x**2) ** 2 * 2 * math.pi / V  # written here, not dryden()
    assert abs(np.sum(G * w) / closed - 1) <= 0.01
    n_uniform = spectra.bins_needed("dryden", 0.0, F, sigma=s, length_scale=L_, airspeed=V)
    assert n_uniform == 958 and e.size - 1 <= n_uniform / 5
    assert e[0] == 0.0 and e[-1] == F and np.max(w) <= F / spectra.AUTO_START_BINS
    assert np.min(w) < np.max(w) / 16  # denser at the low frequencies, where the spectrum bends
    k = e / np.min(w)
    assert np.all(np.abs(k - np.round(k)) < 1e-9)


def test_auto_bins_of_a_table_and_a_flat_spectrum(tmp_path):
    """A tabulated spectrum with a narrow peak: the auto bins capture the interpolant's
    integral (band_variance) to 1 %; a flat one takes the 40 uniform start bins (a flat
    spectrum is resolved by any)."""
    f = [0.0, 4.9, 5.0, 5.1, 40.0]
    g = [0.01, 0.01, 5.0, 0.01, 0.01]
    b, target = spectra.auto_psd_bins("table", 0.0, 40.0, table=(np.asarray(f), np.asarray(g)))
    assert target == pytest.approx(spectra.band_variance("table", 0.0, 40.0, table=(f, g)), rel=1e-12)
    assert abs(float(b.variance()) / target - 1) <= 0.01 and b.edges_hz is not None
    fl = spectra.alpha_spectrum_fields("flat", u0=U0, n_bins="auto", level=1e-6)
    assert fl["n_bins"] == spectra.AUTO_START_BINS and "bin_edges_hz" not in fl


def test_non_uniform_bins_widths_in_the_weights_amplitudes_and_records():
    """Every route takes each bin's own width: the exact methods' weights G_k Df_k, the
    Shinozuka amplitudes sqrt(2 G_k Df_k), the Monte Carlo's table period (its
    frequencies on the FFT grid of the finest width) and the gust records' variance."""
    from jaxblade.mc.table import periodic_grid

    g = Gust(**spectra.alpha_spectrum_fields("dryden", u0=U0, f_lo_hz=0.0, f_hi_hz=20.0, n_bins="auto",
                                             sigma=1.5, length_scale=200.0))
    e = np.asarray(g.bin_edges_hz)
    case = Case(blade=default_blade(sizes=SIZES), sizes=SIZES, flow=Flow(u0=U0, mu=0.1), gust=g)
    np.testing.assert_array_equal(bin_weights(case), np.asarray(g.alpha_psd) * np.diff(e))
    alpha, _ = spectra.bins_from_gust(g)
    np.testing.assert_allclose(alpha.amplitudes(), np.sqrt(2 * np.asarray(g.alpha_psd) * np.diff(e)), rtol=1e-15)
    np.testing.assert_array_equal(alpha.f_hz, 0.5 * (e[1:] + e[:-1]))
    k, N = periodic_grid(alpha.f_hz, 1 / 800, "alpha_G")
    Tp = N / 800
    np.testing.assert_allclose(np.asarray(k) / Tp, alpha.f_hz, rtol=1e-12)
    res = spectra.alpha_resolution(g)
    assert res["resolved"] and res["non_uniform"] and res["n_bins"] == e.size - 1


@pytest.mark.slow
@pytest.mark.parametrize("model", ["onera", "classical"])
def test_mu0_exact_on_auto_bins_is_their_midpoint_sum_of_the_resolvent(blade, model):
    """At mu = 0 the exact variance on the non-uniform bins is sum_k S_k Df_k |H(f_k)|^2
    with H from the steady system's resolvent (independent of the periodic machinery) at
    the bins' centres f_k and each bin's own width Df_k."""
    g = Gust(**spectra.alpha_spectrum_fields("dryden", u0=U0, f_lo_hz=0.0, f_hi_hz=20.0, n_bins="auto",
                                             sigma=1.5, length_scale=200.0))
    c = Case(blade=blade, sizes=SIZES, flow=Flow(u0=U0, mu=0.0), gust=g)
    r = api.variance(c, f"{model}-exact", n_azimuth=4)
    e = np.asarray(g.bin_edges_hz)
    H2 = np.abs(_resolvent_H(c, g.bin_centres_hz(), model)) ** 2
    want = (np.asarray(g.alpha_psd) * np.diff(e))[:, None] * H2
    np.testing.assert_allclose([np.mean(r.var_w), np.mean(r.var_phi)], want.sum(0), rtol=1e-6)
