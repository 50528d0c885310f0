"""The paper's readings (docs/model.md, "The paper's numbers"): the spectral conventions,
the classical gust force's scaling, the single-record statistics and their peak counter."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.integrate

import jaxblade
from jaxblade.casefile import CaseFileError, parse_case, to_case
from jaxblade.errors import InputError
from jaxblade.params import Classical, Gust
from jaxblade.periodic.responses import bin_weights
from jaxblade.periodic.single_record import single_record_variances
from jaxblade.report.apparent_mass import model_sizes
from jaxblade.report.figures import count_periodic_peaks
from jaxblade.report.readings import MODELS, MUS, READINGS, render_readings
from jaxblade.systems.build import bin_aero, classical_system
from jaxblade.turbulence import spectra


# ------------------------------------------------------------ the spectral conventions


@pytest.mark.parametrize("conv", ["paper", "two-sided-per-rad-s"])
def test_flat_band_variance_ratio_is_4pi(conv):
    g0, g1 = Gust(), Gust(psd_convention=conv)
    a0, _ = spectra.bins_from_gust(g0)
    a1, _ = spectra.bins_from_gust(g1)
    assert float(a1.variance() / a0.variance()) == pytest.approx(4 * math.pi, rel=1e-15)
    # the same factor in the bin weights the exact methods sum
    case = jaxblade.Case(blade=jaxblade.raw_blade(), gust=g1)
    np.testing.assert_allclose(bin_weights(case) / bin_weights(jaxblade.Case(blade=case.blade)), 4 * math.pi,
                               rtol=1e-15)


def test_paper_convention_is_the_papers_amplitudes():
    """Eqs. 25-26 as printed: amplitudes 2 sqrt(S(w_i) dw) with the printed number S and
    dw = 2 pi rad/s for a 1 Hz bin; the record's variance sum A_i^2 / 2 is what "paper" gives."""
    g = Gust(psd_convention="paper")
    S = float(g.alpha_psd)  # the printed 0.0027 deg^2/Hz, in rad^2
    dw = 2 * math.pi * g.bin_width_hz
    amp = np.full(g.n_bins, 2 * math.sqrt(S * dw))
    alpha, _ = spectra.bins_from_gust(g)
    np.testing.assert_allclose(np.asarray(alpha.amplitudes()), amp, rtol=1e-15)
    assert float(alpha.variance()) == pytest.approx(float(np.sum(amp**2 / 2)), rel=1e-14)


def test_default_convention_is_bitwise_identity():
    x = jnp.asarray([0.1, 0.2, 3.0])
    assert spectra.to_one_sided_per_hz(x) is x
    assert spectra.from_one_sided_per_hz(x, "one-sided-per-hz") is x


@pytest.mark.parametrize("fn", [spectra.dryden, spectra.von_karman])
@pytest.mark.parametrize("component", ["longitudinal", "lateral"])
def test_round_trip_and_two_sided_integral(fn, component):
    sigma, L, V = 1.7, 30.0, 23.0
    f = np.linspace(0.0, 40.0, 81)
    G = fn(f, sigma, L, V, component)
    w, S = spectra.two_sided_from_one_sided(f, G)
    f2, G2 = spectra.one_sided_from_two_sided(w, S)
    np.testing.assert_allclose(f2, f, rtol=1e-15, atol=0)
    np.testing.assert_allclose(G2, G, rtol=1e-15, atol=0)
    for conv in spectra.PSD_CONVENTIONS:
        np.testing.assert_allclose(spectra.to_one_sided_per_hz(spectra.from_one_sided_per_hz(G, conv), conv), G,
                                   rtol=1e-15)
    # S two-sided per rad/s integrates to sigma^2 over -inf..inf (S even in w)
    s_of_w = lambda om: float(spectra.two_sided_from_one_sided(abs(om) / (2 * math.pi),  # noqa: E731
                                                                 fn(abs(om) / (2 * math.pi), sigma, L, V,
                                                                    component))[1])
    total = 2 * scipy.integrate.quad(s_of_w, 0.0, np.inf, limit=400)[0]
    assert total == pytest.approx(sigma**2, rel=1e-6)


def test_bad_readings_are_input_errors():
    with pytest.raises(InputError, match="Gust.psd_convention"):
        Gust(psd_convention="per-hz")
    with pytest.raises(InputError, match="Classical.gust_force"):
        Classical(gust_force="U2")
    with pytest.raises(InputError, match="psd_convention"):
        spectra.to_one_sided_per_hz(1.0, "two-sided")
    with pytest.raises(CaseFileError, match="gust.psd_convention"):
        parse_case({"figure": {"kind": "variance", "number": 1}, "gust": {"psd_convention": "two-sided"}})
    with pytest.raises(CaseFileError, match="classical.gust_force"):
        parse_case({"figure": {"kind": "variance", "number": 1}, "classical": {"gust_force": "u^2"}})


def test_case_file_keys_reach_the_case():
    c = to_case(parse_case({"figure": {"kind": "variance", "number": 1}, "gust": {"psd_convention": "paper", "bins": 4},
                            "classical": {"gust_force": "u2"}}))
    assert c.gust.psd_convention == "paper" and c.classical.gust_force == "u2"
    d = to_case(parse_case({"figure": {"kind": "variance", "number": 1}, "gust": {"bins": 4}}))
    assert d.gust.psd_convention == "one-sided-per-hz" and d.classical.gust_force == "u-u0"


# ------------------------------------------------------------ the classical gust force


@jax.jit
def _gust_forcing(case, t):
    bi = jax.tree_util.tree_map(lambda x: x[1], bin_aero(case))
    return jax.vmap(lambda tk: classical_system(case).b_gust(tk, bi))(t)


@pytest.mark.slow
def test_u2_gust_force_scales_by_U_over_u0():
    t = np.array([0.013, 0.05, 0.11])
    for mu in (0.0, 0.25):
        base = jaxblade.default_case(mu=mu, n_bins=4)
        u2 = jaxblade.default_case(mu=mu, n_bins=4, gust_force="u2")
        fa, fb = np.asarray(_gust_forcing(base, t)), np.asarray(_gust_forcing(u2, t))
        if mu == 0.0:
            np.testing.assert_array_equal(fa, fb)  # U = u0 exactly: bit for bit
        else:
            ratio = 1 + mu * np.sin(float(base.flow.omega) * t)  # U / u0
            np.testing.assert_allclose(fb, ratio[:, None] * fa, rtol=1e-12)


@pytest.mark.slow
def test_u2_reduces_to_default_at_mu_0_and_is_echoed():
    opts = dict(n_azimuth=8)
    small = dict(mu=0.0, n_bins=3, n_flap=2, n_torsion=1)  # the fact needs no more modes
    a = jaxblade.variance(jaxblade.default_case(**small), "classical-exact", **opts)
    b = jaxblade.variance(jaxblade.default_case(**small, gust_force="u2"), "classical-exact", **opts)
    np.testing.assert_allclose(b.var_w, a.var_w, rtol=1e-14, atol=0)
    np.testing.assert_allclose(b.var_phi, a.var_phi, rtol=1e-14, atol=0)
    assert (a.info["gust_force"], b.info["gust_force"]) == ("u-u0", "u2")
    assert a.info["psd_convention"] == "one-sided-per-hz"


# ------------------------------------------------------------ single records and peaks


def test_peak_counter_on_constructed_curves():
    psi = np.linspace(0, 2 * np.pi, 100, endpoint=False)
    assert count_periodic_peaks(1 + 0.5 * np.cos(2 * psi)) == 2
    assert count_periodic_peaks(1 + 0.5 * np.cos(4 * psi + 0.3)) == 4
    # a peak straddling the ends of the sampled cycle counts once
    assert count_periodic_peaks(1 + 0.5 * np.cos(psi - 0.01)) == 1
    # ripple below 10 % of the range is not a peak; above it is
    assert count_periodic_peaks(1 + np.cos(2 * psi) + 0.02 * np.cos(12 * psi)) == 2
    assert count_periodic_peaks(1 + np.cos(2 * psi) + 0.3 * np.cos(psi)) == 2  # unequal peaks
    assert count_periodic_peaks(np.ones(50)) == 0


@pytest.mark.slow
def test_single_record_variances_against_an_explicit_record():
    """The cycle-folded variance of explicitly summed records (a second route)."""
    rng = np.random.default_rng(3)
    nb, nt, C, T = 5, 12, 7, 0.125
    y = rng.normal(size=(nb, nt, 2)) + 1j * rng.normal(size=(nb, nt, 2))
    amp = rng.uniform(0.5, 1.5, nb)
    om = 2 * np.pi * (np.arange(nb) + 0.5)
    ph = rng.uniform(0, 2 * np.pi, (3, nb))
    got = np.asarray(single_record_variances(jnp.asarray(y), jnp.asarray(amp), jnp.asarray(ph), jnp.asarray(om),
                                             T, C))
    for r in range(3):
        rec = np.zeros((C, nt, 2))
        for c in range(C):
            for i in range(nb):
                rec[c] += amp[i] * np.real(y[i] * np.exp(1j * (om[i] * c * T + ph[r, i])))
        want = np.var(rec, axis=0)
        np.testing.assert_allclose(got[r], want, rtol=1e-10, atol=1e-12)


@pytest.mark.slow
def test_single_record_statistics_tiny():
    from jaxblade.periodic.single_record import single_record_statistics

    case = jaxblade.default_case(n_bins=4, f_hi_hz=16.0)
    s = single_record_statistics(case, records=6, duration=1.0, n_azimuth=10, chunk=4)
    assert s["var_single"].shape == (6, 10, 2) and s["n_cycles"] == 8
    exact = jaxblade.variance(case, "onera-exact", n_azimuth=10)
    np.testing.assert_allclose(s["var_exact"][:, 0], exact.var_w, rtol=1e-12)
    np.testing.assert_allclose(s["var_exact"][:, 1], exact.var_phi, rtol=1e-12)
    assert np.all(s["var_single"] >= 0) and np.all(np.isfinite(s["var_single"]))
    with pytest.raises(InputError, match="duration"):
        single_record_statistics(case, records=2, duration=0.1)


def test_the_readings_section_names_its_sizes():
    """Each table of the readings section follows a line naming the sizes behind it (the
    report mixes resolutions: the quick figures' bins are not these), from the rows' own
    sizes, not from the defaults."""
    rows = [dict(reading=label, model=model, mu=mu, n_bins=7, n_azimuth=50, n_flap=2, n_torsion=1, n_elements=3,
                 peak_sigma_w_in=0.1 * (1 + mu), peak_psi_over_pi=0.8, paper_in=0.16, ratio=0.6 * (1 + mu))
            for label, _ in READINGS for model in MODELS for mu in MUS]
    sr = [dict(bin_width_hz=1.0, n_bins=40, records=3, n_cycles=120, seconds=1.0, model=model_sizes(4, 3, 5),
               flap_peaks=np.array([2, 2, 3]), torsion_peaks=np.array([4, 4, 4]), inflation_w=np.ones(3),
               inflation_phi=np.ones(3), exact_peaks=(2, 4))]
    lines = render_readings(rows, sr)
    want = ("Sizes: 7 gust bins on 0-40 Hz, 50 azimuth points (exact methods: no realizations); "
            "2 flap + 1 torsion modes, 3 ONERA elements.")
    assert lines.index(want) < lines.index("| reading | model | mu | ours | paper | ours/paper | growth 0.1 -> 0.3 |")
    i = next(k for k, x in enumerate(lines) if x.startswith("| bins | records |"))
    assert lines[i - 2] == "Sizes: 4 flap + 3 torsion modes, 5 ONERA elements; gust bins and records per row."


# ------------------------------------------------------------ the command line


def test_cli_gust_psd_convention(capsys, tmp_path):
    import json

    from jaxblade.cli.main import main

    def run(*args):
        rc = main(["gust", "--duration", "2", "--bins", "4", "--band-hz", "0", "4", *args, "--json"])
        out = capsys.readouterr()
        assert rc == 0, out.err
        return json.loads(out.out)

    a, b = run(), run("--psd-convention", "paper")
    assert (a["psd_convention"], b["psd_convention"]) == ("one-sided-per-hz", "paper")
    assert b["target_variance"] == pytest.approx(4 * math.pi * a["target_variance"], rel=1e-14)
    table = tmp_path / "g.txt"
    table.write_text("0 1e-3\n10 1e-3\n")
    c = run("--spectrum", "table", "--table", str(table), "--psd-convention", "two-sided-per-rad-s")
    assert c["target_variance"] == pytest.approx(4 * math.pi * 1e-3 * 4, rel=1e-14)
    assert main(["gust", "--spectrum", "dryden", "--psd-convention", "paper"]) == 2
    assert "--psd-convention" in capsys.readouterr().err


def test_cli_variance_options_reach_the_case():
    from jaxblade.cli.cmd_variance import variance_case
    from jaxblade.cli.main import build_parser

    args = build_parser().parse_args(["variance", "--method", "classical-exact", "--psd-convention", "paper",
                                      "--gust-force", "u2", "--bins", "4"])
    c = variance_case(args)
    assert (c.gust.psd_convention, c.classical.gust_force) == ("paper", "u2")
    with pytest.raises(SystemExit):
        build_parser().parse_args(["variance", "--gust-force", "U2"])
