"""Exact periodic steady-state variances (jaxblade.periodic.exact): step convergence, the ONERA
continuous- vs discrete-time difference, the Monte Carlo cross-check, instability."""

from dataclasses import replace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxblade.compiled import jitted
from jaxblade.errors import InputError, UnstableSystemError
from jaxblade.excitation import GUST_BINS, SAMPLED_FIELD
from jaxblade.periodic.exact import (
    classical_exact_variance,
    classical_variance_curves,
    onera_exact_variance,
    onera_variance_curves,
)
from jaxblade.params import Case, Flow, Gust, Rotor, Sizes
from jaxblade.periodic.timefreq import classical_tf_variance
from jaxblade.structure.calibrate import default_blade
from jaxblade.systems.build import classical_parts, excitation, onera_parts

#: the CLI's blade at --n-flap 2 --n-torsion 1 --n-elements 2 (n_quad its default): the
#: CLI test below shares the module's compiled programs
SIZES = Sizes(n_flap=2, n_torsion=1, n_elements=2)
N_AZ = 20


@pytest.fixture(scope="module")
def case():
    return Case(blade=default_blade(sizes=SIZES), gust=Gust(n_bins=8), sizes=SIZES)


def _rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(np.asarray(b))))


@pytest.mark.slow
def test_classical_exact_converges_under_step_doubling(case):
    """Defaults (RK4, 200 steps a period) are accurate to ~1e-6 relative: the change on
    doubling the steps of a fourth-order scheme is 15/16 of the error."""
    # jitted as classical_exact_variance(case, n_azimuth=N_AZ) takes them (10 steps an azimuth
    # bin: the default there; the case's assembly an argument), so the later tests reuse the first program
    parts = classical_parts(case)
    v1 = jitted(classical_variance_curves, n_azimuth=N_AZ, steps_per_azimuth=10, method="rk4")(case, parts)
    v2 = jitted(classical_variance_curves, n_azimuth=N_AZ, steps_per_azimuth=20, method="rk4")(case, parts)
    for k in ("var_w", "var_phi", "var_wdot", "var_phidot"):
        assert _rel(v1[k], v2[k]) < 1e-6, k


@pytest.mark.slow
def test_a_method_takes_the_cases_assembly_and_gives_what_it_assembles_itself(case):
    """The concrete methods pass the case's assembly (systems.build.classical_parts,
    onera_parts) to their programs as an argument, so that a program compiles without the
    mode shapes, the strip and Theodorsen's and Sears' functions, and one assembly serves the
    multipliers, the curves and the mean. Their values are the self-assembling program's:
    the ONERA curves bit for bit; the classical ones to rounding (C and S at the bins
    evaluated in another program differ in the last bit; the relative difference is 1e-15 in
    var_w and up to 6e-14 in the small covariances). The given assembly is the one used:
    a blade changed in the case alone changes nothing."""
    opts = dict(n_azimuth=N_AZ, steps_per_azimuth=10, method="rk4")
    system = onera_parts(case)
    given = jitted(onera_variance_curves, **opts)(case, system)
    onera_own = jitted(onera_variance_curves, **opts)(case)
    for k in onera_own:
        np.testing.assert_array_equal(given[k], onera_own[k], err_msg=k)
    parts = classical_parts(case)
    given = jitted(classical_variance_curves, **opts)(case, parts)
    own = jitted(classical_variance_curves, **opts)(case)
    for k in own:
        scale = float(np.max(np.abs(np.asarray(own[k]))))
        np.testing.assert_allclose(given[k], own[k], rtol=0, atol=1e-12 * scale, err_msg=k)
    stiffer = replace(case, blade=replace(case.blade, EI=2.0 * case.blade.EI))
    np.testing.assert_array_equal(jitted(onera_variance_curves, **opts)(stiffer, system)["var_w"], onera_own["var_w"])
    assert not np.allclose(jitted(onera_variance_curves, **opts)(stiffer)["var_w"], onera_own["var_w"], rtol=1e-3)


@pytest.mark.slow
def test_onera_exact_converges_and_discrete_differs_little(case):
    system = onera_parts(case)  # as onera_exact_variance passes it
    v1 = jitted(onera_variance_curves, n_azimuth=N_AZ, steps_per_azimuth=10, method="rk4")(case, system)
    v2 = jitted(onera_variance_curves, n_azimuth=N_AZ, steps_per_azimuth=20, method="rk4")(case, system)
    assert _rel(v1["var_w"], v2["var_w"]) < 1e-6
    # the MC's discretization (dt = 1/800 s, first-order hold) against the harmonic input:
    # a small O(dt^2) difference (measured 7e-4 on w, 1.6e-3 on phi at the full size)
    # (the discrete maps' programs of onera_exact_variance: the Monte Carlo test's below)
    vd = onera_exact_variance(case, discrete_dt=1.0 / 800.0)
    P = vd.var_w.shape[0]
    assert P == 100
    d_w = _rel(vd.var_w[::5], v2["var_w"])
    d_p = _rel(vd.var_phi[::5], v2["var_phi"])
    assert 1e-6 < d_w < 1e-2 and 1e-6 < d_p < 1e-2
    # and it shrinks like dt^2 (FOH input and sampled outputs): dt/2 cuts it by ~4
    T = 1.0 / 8.0
    vd2 = onera_exact_variance(case, discrete_dt=T / 200)
    d_w2 = _rel(vd2.var_w[::10], v2["var_w"])
    assert 2.5 < d_w / d_w2 < 6.0


@pytest.mark.slow
def test_monte_carlo_is_within_its_standard_error_of_the_discrete_exact_variance(case):
    from jaxblade.mc.driver import onera_mc_variance

    mc = onera_mc_variance(case, realizations=64, seed=3, duration=6.0)
    ex = onera_exact_variance(case, discrete_dt=1.0 / 800.0)
    for var, se, e in ((mc.var_w, mc.stderr_var_w, ex.var_w), (mc.var_phi, mc.stderr_var_phi, ex.var_phi)):
        z = (np.asarray(var) - np.asarray(e)) / np.asarray(se)
        # per-azimuth z-scores of a 64-member ensemble: |z| < 4.5 everywhere, and the
        # cycle mean of z (correlated across azimuth) within 3 of zero
        assert np.max(np.abs(z)) < 4.5
        assert abs(np.mean(z)) < 3.0


@pytest.mark.slow
def test_unstable_case_is_refused_with_its_multiplier(case):
    aft = replace(case, blade=replace(case.blade, e=-case.blade.e), flow=Flow(u0=40.0))
    with pytest.raises(UnstableSystemError) as ei:
        classical_exact_variance(aft, n_azimuth=N_AZ)
    assert abs(ei.value.multiplier) > 1 and ei.value.growth_rate > 0
    with pytest.raises(UnstableSystemError):
        onera_exact_variance(aft, n_azimuth=N_AZ)


@pytest.mark.slow
def test_classical_and_onera_exact_are_close_at_the_paper_case(case):
    """Model difference, not method difference: the two aerodynamic models give tip
    variances of the same size (the paper: 'reasonably good' agreement)."""
    c = classical_exact_variance(case, n_azimuth=N_AZ)
    o = onera_exact_variance(case, n_azimuth=N_AZ)
    r = float(np.max(o.var_w) / np.max(c.var_w))
    assert 0.5 < r < 2.0


def _peak_var_w(curves, case, leaf, **kw):
    """p -> peak over azimuth of var_w with blade.<leaf> = p (the arg-max held, envelope)."""
    def f(p):
        c = replace(case, blade=replace(case.blade, **{leaf: p}))
        return jnp.max(curves(c, **kw)["var_w"])

    return f


@pytest.mark.slow
@pytest.mark.parametrize("curves,leaf", [(classical_variance_curves, "e"), (onera_variance_curves, "EI")])
def test_exact_curves_differentiate_in_both_modes_like_central_differences(case, curves, leaf):
    small = replace(case, gust=Gust(n_bins=3))
    f = _peak_var_w(curves, small, leaf, n_azimuth=8)
    p = float(getattr(small.blade, leaf))
    h = 1e-5 * abs(p)
    # f and its forward-mode derivative in one program (one compile for both; the central
    # difference reads its f), reverse mode in another
    fwd = jax.jit(lambda x: (f(x), jax.jacfwd(f)(x)))
    fd = (float(fwd(p + h)[0]) - float(fwd(p - h)[0])) / (2 * h)
    # central difference error ~ h^2 f''' / 6, ~1e-10 relative (measured 5e-10 to 2e-9)
    assert float(jax.jit(jax.grad(f))(p)) == pytest.approx(fd, rel=1e-7)
    assert float(fwd(p)[1]) == pytest.approx(fd, rel=1e-7)


def test_bad_input_is_refused_before_any_work(case):
    for kw in (dict(n_azimuth=2), dict(n_azimuth=20.0), dict(n_azimuth=20, steps_per_azimuth=0),
               dict(n_azimuth=True)):
        with pytest.raises(InputError, match="n_azimuth|steps_per_azimuth"):
            classical_exact_variance(case, **kw)
        with pytest.raises(InputError, match="n_azimuth|steps_per_azimuth"):
            onera_exact_variance(case, **kw)
    with pytest.raises(InputError, match="dt"):
        onera_exact_variance(case, discrete_dt=1.0 / 799.5)
    with pytest.raises(InputError, match="method"):
        classical_exact_variance(case, n_azimuth=20, method="euler")
    with pytest.raises(InputError, match="u_eta_rms_ratio"):
        onera_exact_variance(replace(case, gust=Gust(n_bins=8, u_eta_rms_ratio=0.02)))


def test_the_body_fixed_functions_refuse_the_rotationally_sampled_field(case):
    """exact's and timefreq's variances are the body-fixed gust bins' methods; the
    rotationally sampled field has its own (jaxblade.variance chooses it, issue 28): a
    rotational case given to them directly is an InputError naming Rotor.turbulence,
    raised host-side before any compile, not a body-fixed answer."""
    rot = replace(case, rotor=Rotor(speed=2 * np.pi * 8.0, advance_ratio=0.1, turbulence="rotational",
                                    sigma_w=0.5, length_scale=30.0))
    assert excitation(rot) is SAMPLED_FIELD and excitation(case) is GUST_BINS
    for fn in (onera_exact_variance, classical_exact_variance, classical_tf_variance):
        with pytest.raises(InputError, match="Rotor.turbulence"):
            fn(rot, n_azimuth=20)


def test_an_unstable_bin_is_named_with_what_changes_it():
    """Issue 29 (3): multipliers per gust bin (n_bins, n): the message names the bin of
    the largest |rho|, the span of unstable bins and the cause given."""
    from jaxblade.periodic.floquet import check_stable

    mult = np.array([[1.5, 0.2], [1.1, 0.3], [0.9, 0.1], [0.5, 0.4]])
    with pytest.raises(UnstableSystemError) as e:
        check_stable(mult, 0.125, "the classical system", bins_hz=[0.5, 1.5, 2.5, 3.5], cause="a higher band")
    msg = str(e.value)
    assert "gust bin f = 0.5 Hz (bin 1 of 4)" in msg and "2 of 4 bins unstable, 0.5-1.5 Hz" in msg
    assert msg.endswith("; a higher band")
    assert check_stable(mult[2:], 0.125, bins_hz=[2.5, 3.5]) == pytest.approx(0.9)


@pytest.mark.slow
def test_aft_blade_at_19_m_s_is_refused_by_the_p_k_verdict(capsys):
    """Issue 29 (5): the aft-centroid blade at u0 = 19 m/s, mu = 0.1 (the CLI's default), is
    refused (exit 3) by the p-k verdict, not by its bins: the stream reaches u0 (1 + mu)
    = 20.9 m/s, past the p-k flutter speed 20.07 m/s (tests/analysis/test_flutter.py);
    the message names the branch and the speed range. Slow: the blade's p-k sweep
    compiles (about 25 s of CPU; the module's case, so after the tests above it is the
    program they compiled)."""
    from jaxblade.cli.main import main

    rc = main(["variance", "--method", "classical-exact", "--centroid", "aft", "--u0", "19", "--n-flap", "2",
               "--n-torsion", "1", "--n-elements", "2", "--bins", "8", "--azimuth-bins", "4"])  # the module's case
    err = capsys.readouterr().err
    assert rc == 3
    assert "the p-k branch" in err and "u0 (1 +- mu) = 17.1-20.9 m/s" in err and "growth rate" in err


def uav_case(f_hi_hz=1.0, n_bins=2, **flow):
    """The UAV wing of examples/uav_wing.toml with a flat gust of 1e-3 rad^2/Hz on
    0-f_hi_hz (the frequency-matched systems of its bins below about 1.5 Hz grow:
    at 0.25 Hz at 46 1/s)."""
    from pathlib import Path

    from jaxblade.casefile import load_case, to_case

    c = to_case(load_case(Path(__file__).parents[2] / "examples" / "uav_wing.toml", figure=False))
    gust = Gust(f_lo_hz=0.0, f_hi_hz=f_hi_hz, n_bins=n_bins, alpha_psd=1e-3)
    return replace(c, flow=replace(c.flow, **flow), gust=gust)


def _frequency_domain_variance(case):
    """Independent of the period map and of the harmonic balance: at mu = 0 each bin's
    response is the frequency response H(omega) = (-omega^2 M + i omega C(omega) + K(omega))^-1 f
    (M, C, K with Theodorsen's C at the bin, f the gust force per rad of alpha_G), the
    tip rows y = [c_w q, c_phi q, i omega c_w q, i omega c_phi q], and the variance
    sum |y|^2 G df (Eq. 27). Returns (var_w, var_phi, the bins' largest Re lambda of A(omega))."""
    from jaxblade.systems.build import bin_aero, classical_system

    sys = classical_system(case)
    bins = bin_aero(case)
    N = case.sizes.n_dof
    var_w = var_phi = 0.0
    growth = []
    for i, f in enumerate(case.gust.bin_centres_hz()):
        bi = jax.tree_util.tree_map(lambda x: x[i], bins)
        om = 2 * np.pi * f
        M, C, K = (np.asarray(a) for a in sys.matrices(0.0, bi.C, bi.omega))
        force = M @ np.asarray(sys.b_gust(0.0, bi))[N:]  # b = [0, M^-1 f]
        q = np.linalg.solve(-om**2 * M + 1j * om * C + K, force)
        out = np.asarray(sys.outputs)[:, :N]
        var_w += abs(out[0] @ q) ** 2 * 1e-3 * case.gust.bin_width_hz
        var_phi += abs(out[1] @ q) ** 2 * 1e-3 * case.gust.bin_width_hz
        A = np.block([[np.zeros((N, N)), np.eye(N)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
        growth.append(np.linalg.eigvals(A).real.max())
    return var_w, var_phi, np.array(growth)


@pytest.mark.slow
def test_classical_exact_at_unstable_bins_is_the_frequency_response():
    """Issue 29 (5): bins whose frequency-matched systems grow (refused as 'unstable'
    before) are solved (harmonic balance), and at mu = 0 the variance equals the
    frequency-domain sum written here to 1e-10; the verdict is p-k's (stable). Slow:
    the 5-mode wing's p-k sweep, period map, harmonic balance and mean response each
    compile (about 90 s of CPU; two bins are the fewest that show it)."""
    case = uav_case(mu=0.0)
    r = classical_exact_variance(case, n_azimuth=8)
    var_w, var_phi, growth = _frequency_domain_variance(case)
    assert growth.min() > 10.0  # both bins' frequency-matched systems grow (|rho| = e^{10 T} and more)
    assert r.info["harmonic_balance_bins"] == 2 and r.info["stability"]["verdict"] == "stable"
    assert r.info["stability"]["growth_rate_per_s"] < 0
    np.testing.assert_allclose(r.var_w, var_w, rtol=1e-10)
    np.testing.assert_allclose(r.var_phi, var_phi, rtol=1e-10)


@pytest.mark.slow
def test_traced_classical_exact_solves_the_bins_the_concrete_call_does():
    """A traced classical-exact (jax.jvp or jax.grad over concrete inputs, as
    ``sensitivity`` takes it) makes the concrete call's per-bin choice
    (``classical_bin_plan``): the bins whose period map is not a contraction (the UAV
    wing's two low bins, |rho| = e^{10 T} and more) by harmonic balance. Its primal is
    the concrete variance and its tangent the concrete variance's central difference in
    u0; the traced call had taken the period map at every bin. Slow: the p-k sweep,
    period map and harmonic balance compile, forward and tangent."""
    from jaxblade import api

    case, n = uav_case(), 8
    at = lambda u0: replace(case, flow=replace(case.flow, u0=u0))  # noqa: E731
    concrete = classical_exact_variance(case, n_azimuth=n)
    assert concrete.info["harmonic_balance_bins"] == 2
    u0, h = float(case.flow.u0), 1e-3
    primal, tangent = jax.jvp(lambda u: api.variance(at(u), "classical-exact", n_azimuth=n).var_w,
                              (jnp.float64(u0),), (jnp.float64(1.0),))
    np.testing.assert_allclose(np.asarray(primal), concrete.var_w, rtol=1e-10)
    fd = (classical_exact_variance(at(u0 + h), n_azimuth=n).var_w
          - classical_exact_variance(at(u0 - h), n_azimuth=n).var_w) / (2 * h)
    np.testing.assert_allclose(np.asarray(tangent), fd, rtol=1e-5)


@pytest.mark.slow
def test_uav_wing_verdict_does_not_depend_on_the_bins(capsys):
    """Issue 29 (5): examples/uav_wing.toml at 25 m/s (Dryden, L = 200 m) gave exit 3 at
    40 bins, 34 1/s with --band-hz 0 20, an overflow at 400 bins and stable with --bins
    35 --band-hz 5 40. Now every grid gives the p-k verdict (stable) and a variance, and
    the peak sigma_w converges with the bins towards the case file's 960. Slow: 960 and
    400 bins of the 5-mode wing at 780 RK4 steps a period (minutes of CPU)."""
    import json

    from jaxblade.cli.main import main

    def run(*opts):
        rc = main(["variance", "--case", "examples/uav_wing.toml", "--method", "classical-exact", *opts,
                   "--allow-unresolved", "--azimuth-bins", "4", "--json"])
        out = capsys.readouterr().out
        assert rc == 0
        d = json.loads(out)
        return d["info"]["stability"], d["peak_sigma_w_tip_m"]

    # the case file's band is 0-20 Hz: "--bins 40" is also the "--bins 40 --band-hz 0 20"
    runs = [run(*o) for o in (["--bins", "40"], ["--bins", "400"], ["--bins", "35", "--band-hz", "5", "40"], [])]
    assert {s["verdict"] for s, _ in runs} == {"stable"}
    assert len({(s["mode"], s["growth_rate_per_s"]) for s, _ in runs}) == 1  # the blade's, not the bins'
    s40, s400, s960 = runs[0][1], runs[1][1], runs[3][1]
    assert abs(s400 - s960) < 0.2 * abs(s40 - s960)
