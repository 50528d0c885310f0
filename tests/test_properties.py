"""Property tests over the parameter space (issue 10), with hypothesis.

- where the system is stable, the exact variances are finite and >= 0 (and > 0 with a
  gust); where it is not, the stability check refuses it with |rho| > 1;
- the variance scales linearly with the gust PSD level (exactly: the level is the last
  factor of Eqs. 27-29, so only one rounding separates c var(G) from var(c G));
- results do not depend on the unit system of the input: the structure computed in
  any consistent unit system (length, mass, time scaled) gives the same frequencies
  in Hz times the time scale; Table 1 in its own inch-pound-second units gives the
  same Hz as through jaxblade.units in SI; the CLI's paper units give the Python
  API's SI result;
- determinism: the same seed gives bit-identical Monte Carlo results whatever the
  chunk size, and the same records whatever batch a realization is drawn in.

Every jitted function is compiled once per test and called on pytrees of the same
structure, so the examples cost run time, not compiles. Examples are derandomized
(the same draws in every CI run) and few.
"""

import math
from dataclasses import replace

import jax
import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from jaxblade import units
from jaxblade.errors import UnstableSystemError
from jaxblade.params import Blade, Case, Flow, Gust, Sizes, raw_blade
from jaxblade.structure.calibrate import default_blade
from jaxblade.structure.galerkin import natural_frequencies

SETTINGS = dict(deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])

SIZES = Sizes()  # the paper's 3 flap + 2 torsion, 4 elements
N_AZ, STEPS_PER_AZ = 8, 8  # 64 Magnus-4 steps a period
GUST4 = Gust(n_bins=4)


@pytest.fixture(scope="module")
def exact_fns():
    from jaxblade.systems.build import bin_aero, classical_system
    from jaxblade.periodic.exact import classical_variance_curves
    from jaxblade.periodic.floquet import floquet_multipliers, monodromy

    @jax.jit
    def curves(case):
        v = classical_variance_curves(case, n_azimuth=N_AZ, steps_per_azimuth=STEPS_PER_AZ)
        v.pop("multipliers", None)
        return v

    @jax.jit
    def multipliers(case):
        sys, ba = classical_system(case), bin_aero(case)
        return jax.vmap(lambda bi: floquet_multipliers(
            monodromy(lambda t: sys.A(t, bi.C, bi.omega), sys.T, N_AZ * STEPS_PER_AZ, "magnus4")))(ba)

    return curves, multipliers


@pytest.mark.slow
@settings(max_examples=8, **SETTINGS)
@given(u0=st.floats(8.0, 30.0), mu=st.floats(0.0, 0.4), theta0_deg=st.floats(-5.0, 5.0),
       level_deg2_hz=st.floats(1e-6, 1e-2), aft=st.booleans(), scale=st.floats(1e-3, 1e3))
def test_variance_nonnegative_finite_and_linear_in_the_psd(exact_fns, u0, mu, theta0_deg, level_deg2_hz, aft,
                                                           scale):
    from jaxblade.periodic.floquet import check_stable

    curves, multipliers = exact_fns
    blade = default_blade()
    if aft:
        blade = replace(blade, e=-blade.e)
    flow = Flow(u0=u0, mu=mu, omega=2 * math.pi * 8.0, theta0=math.radians(theta0_deg))
    gust = replace(GUST4, alpha_psd=units.deg2_per_hz_to_rad2_per_hz(level_deg2_hz))
    case = Case(blade=blade, flow=flow, gust=gust, sizes=SIZES)
    mult = np.asarray(multipliers(case))
    T = 2 * math.pi / flow.omega
    if np.max(np.abs(mult)) >= 1.0 - 1e-12:
        event("unstable")
        with pytest.raises(UnstableSystemError) as e:
            check_stable(mult, T)
        assert abs(e.value.multiplier) > 1.0 - 1e-12 and math.isfinite(e.value.growth_rate)
        return
    event("stable")
    v = {k: np.asarray(x) for k, x in curves(case).items()}
    for k in ("var_w", "var_phi", "var_wdot", "var_phidot"):
        assert np.all(np.isfinite(v[k])), k
        assert np.all(v[k] > 0), k  # sums of squares times a positive level
    v2 = {k: np.asarray(x) for k, x in curves(replace(case, gust=replace(gust, alpha_psd=scale * gust.alpha_psd))).items()}
    for k in ("var_w", "var_phi", "var_wdot", "var_phidot", "cov_w_wdot"):
        # the level multiplies last: c var(G) and var(c G) differ by a rounding or two
        np.testing.assert_allclose(v2[k], scale * v[k], rtol=1e-13, atol=0, err_msg=k)


# ------------------------------------------------------------ unit systems


def _scaled_blade(b: Blade, L: float, M: float, S: float) -> Blade:
    """The same blade written in units of L metres, M kilograms, S seconds."""
    force_len2 = M * L**3 / S**2  # N m^2 -> new units
    return Blade(R=b.R / L, b=b.b / L, EI=b.EI / force_len2, GJ=b.GJ / force_len2, m=b.m / (M / L),
                 K_m=b.K_m / L, K_phi=b.K_phi / (M * L**2 / S**2), e=b.e / L, a=b.a, g=b.g / (L / S**2),
                 zeta=b.zeta, root=b.root)


@pytest.fixture(scope="module")
def freqs():
    return jax.jit(lambda b: natural_frequencies(b, SIZES)[0])


log_scale = st.floats(-2.0, 2.0).map(lambda x: 10.0**x)


@settings(max_examples=15, **SETTINGS)
@given(L=log_scale, M=log_scale, S=log_scale, raw=st.booleans())
def test_frequencies_do_not_depend_on_the_unit_system(freqs, L, M, S, raw):
    b = default_blade(raw=raw)
    f_si = np.asarray(freqs(b))  # Hz
    f_new = np.asarray(freqs(_scaled_blade(b, L, M, S)))  # cycles per S seconds
    # every Galerkin matrix scales by one factor: only rounding differs
    np.testing.assert_allclose(f_new, f_si * S, rtol=1e-10)


@settings(max_examples=10, **SETTINGS)
@given(fac=st.lists(st.floats(0.8, 1.25), min_size=6, max_size=6))
def test_table1_in_inch_pound_gives_the_same_hz_as_in_si(freqs, fac):
    """Table 1 (perturbed) run in its own in-lbf-s units, against the same values through
    jaxblade.units (SI). Constants from their definitions: 1 in = 0.0254 m,
    1 lbf = 0.45359237 kg x 9.80665 m/s^2."""
    t = dict(units.TABLE1_IPS)
    for k, f in zip(("R_in", "GJ_lb_in2", "m_lb_s2_per_in2", "K_m_in", "K_phi_lb_in_per_rad", "e_in"), fac):
        t[k] = t[k] * f
    lbf = 0.45359237 * 9.80665
    assert units.LBF == pytest.approx(lbf, rel=1e-15) and units.INCH == 0.0254
    EI_ips = raw_blade().EI / (lbf * 0.0254**2)  # Table 1 has no EI: the SI raw value, in lb in^2
    ips = Blade(R=t["R_in"], b=t["b_in"], EI=EI_ips, GJ=t["GJ_lb_in2"], m=t["m_lb_s2_per_in2"], K_m=t["K_m_in"],
                K_phi=t["K_phi_lb_in_per_rad"], e=t["e_in"], a=t["ab_in"] / t["b_in"],
                g=units.G_STANDARD / 0.0254, root="spring")  # in/s^2
    si = Blade(R=units.inch_to_m(t["R_in"]), b=units.inch_to_m(t["b_in"]), EI=EI_ips * units.LBF_IN2,
               GJ=t["GJ_lb_in2"] * units.LBF_IN2, m=t["m_lb_s2_per_in2"] * units.LBF_S2_PER_IN2,
               K_m=units.inch_to_m(t["K_m_in"]), K_phi=t["K_phi_lb_in_per_rad"] * units.LBF_IN,
               e=units.inch_to_m(t["e_in"]), a=t["ab_in"] / t["b_in"], g=units.G_STANDARD, root="spring")
    np.testing.assert_allclose(np.asarray(freqs(ips)), np.asarray(freqs(si)), rtol=1e-10)


# ------------------------------------------------------------ Monte Carlo: determinism, CLI units

MC_SIZES = Sizes(n_flap=2, n_torsion=1, n_elements=2)
DT = 1.0 / 800.0


@pytest.fixture(scope="module")
def mc_case():
    return Case(blade=default_blade(sizes=MC_SIZES), gust=Gust(n_bins=8), sizes=MC_SIZES)


def _mc(case, **kw):
    from jaxblade.mc.driver import onera_mc_variance

    kw.setdefault("settle_time", 2 * 0.125)
    return onera_mc_variance(case, dt=DT, duration=1.0, **kw)


# 300 realizations: three lane batches of the lifted kernel (LANES = 128), the last padded
R_MC = 300


@pytest.fixture(scope="module")
def mc_reference(mc_case):
    return _mc(mc_case, realizations=R_MC, seed=12345)  # one chunk


# chunks of 1 (rounded up to one lane batch), 2, 128, 200 (two lane batches) and 1000
@pytest.mark.slow
@pytest.mark.parametrize("chunk", [1, 2, 128, 200, 1000])
def test_same_seed_is_bit_identical_whatever_the_chunk(mc_case, mc_reference, chunk):
    a = mc_reference
    b = _mc(mc_case, realizations=R_MC, seed=12345, chunk=chunk)
    for f in ("var_w", "var_phi", "var_wdot", "var_phidot", "stderr_var_w", "stderr_var_phi", "mean_w"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f


def test_the_seed_matters(mc_case, mc_reference):
    c = _mc(mc_case, realizations=R_MC, seed=12346)
    assert not np.array_equal(mc_reference.var_w, c.var_w)


@settings(max_examples=6, **SETTINGS)
@given(idx=st.lists(st.integers(0, 2**20), min_size=1, max_size=6, unique=True), split=st.integers(1, 5))
def test_a_record_does_not_depend_on_its_batch(idx, split):
    from jaxblade.turbulence import TimeGrid, paper_alpha_g, synthesize_records

    grid = TimeGrid(n_t=64, dt_s=DT)
    bins = paper_alpha_g(0.0027, (0.0, 40.0), 8)
    key = jax.random.PRNGKey(7)
    # one batch of 6 (padded with the first index), against batches of `split` (padded the same way)
    pad = lambda r, n: np.array(r + [r[0]] * (n - len(r)))  # noqa: E731 - one shape, one compile
    whole = np.asarray(synthesize_records(key, pad(idx, 6), grid, bins, method="direct"))[: len(idx)]
    parts = [np.asarray(synthesize_records(key, pad(idx[i:i + split], 6), grid, bins, method="direct"))
             [: len(idx[i:i + split])] for i in range(0, len(idx), split)]
    assert np.array_equal(whole, np.concatenate(parts))


@pytest.mark.slow
def test_cli_paper_units_equal_the_api_si(mc_case, capsys):
    """``jaxblade variance`` in m/s, Hz, deg, deg^2/Hz against jaxblade.variance in SI."""
    import json

    from jaxblade.cli.main import main

    u0, f_hz, th_deg, level = 21.5, 8.0, 2.5, 0.004
    rc = main(["variance", "--method", "onera-mc", "--u0", str(u0), "--omega-hz", str(f_hz), "--theta0-deg",
               str(th_deg), "--psd-deg2-hz", str(level), "--bins", "8", "--n-flap", "2", "--n-torsion", "1",
               "--n-elements", "2", "--realizations", "3", "--seed", "11", "--duration", "5",
               "--azimuth-bins", "100", "--json", "--no-progress"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    d = json.loads(cap.out)
    si = replace(mc_case, flow=Flow(u0=u0, omega=2 * np.pi * f_hz, theta0=th_deg * np.pi / 180),
                 gust=replace(mc_case.gust, alpha_psd=level * (np.pi / 180) ** 2))
    import jaxblade

    r = jaxblade.variance(si, "onera-mc", realizations=3, seed=11, dt=DT, duration=5.0, azimuth_bins=100)
    # the two differ only by how the degrees were converted (an ulp or two)
    np.testing.assert_allclose(d["sigma_w_tip_in"], np.sqrt(r.var_w) / 0.0254, rtol=1e-9)
    np.testing.assert_allclose(d["sigma_phi_tip_deg"], np.sqrt(r.var_phi) * 180 / np.pi, rtol=1e-9)
    np.testing.assert_allclose(d["mean_w_tip_in"], np.asarray(r.mean_w) / 0.0254, rtol=1e-9, atol=1e-15)
    assert max(d["mean_w_tip_in"]) > 0  # theta0 != 0 gives a mean
