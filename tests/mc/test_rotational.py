"""The onera-mc Monte Carlo in the rotationally sampled field (jaxblade.mc.rotational):
its records against turbulence.rotational.sample_gusts, its response against an RK4
reference integration of the same ODE and records, bit-identity across chunks and a
resume, hover's azimuth independence, and the field-to-response scale for a field much
larger than the disk (a random constant gust through the body-fixed step maps)."""

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxblade as jb
from jaxblade.aero.rotor import element_radii
from jaxblade.systems.build import rotor_case
from jaxblade.aero.stream import pulsating_stream
from jaxblade.errors import InputError
from jaxblade.mc import rotational as MR
from jaxblade.mc.driver import onera_mc_variance
from jaxblade.mc.kernel import N_OUT, onera_system_jit, run_grid
from jaxblade.params import Rotor
from jaxblade.systems.onera import FF_UPWASH
from jaxblade.turbulence.rotational import sample_gusts

OMEGA_R = 2 * math.pi * 8.0  # rad/s: T = 0.125 s
HUB = 0.25  # m: R_tip = 0.75 m for the paper's 0.5 m blade
DT = 1.0 / 400.0  # s: P = 50 steps a revolution


def small_case(mu=0.1, L=10.0, **kw):
    c = jb.default_case(n_flap=2, n_torsion=1, n_elements=3)
    rot = Rotor(speed=OMEGA_R, hub_radius=HUB, advance_ratio=mu, inflow_ratio=0.03, collective=math.radians(4.0),
                sigma_w=1.0, length_scale=L, turbulence="rotational", **kw)
    return dataclasses.replace(c, rotor=rot)


@pytest.fixture(scope="module")
def planned():
    rc = rotor_case(small_case())
    grid = run_grid(rc, DT, 4 * 2 * math.pi / OMEGA_R)
    plan, run, field = MR.rotational_plan(rc, grid, seed=11, settle_time=0.0)
    return rc, plan, field


@pytest.mark.slow
def test_the_case_gust_bins_do_not_bind_a_rotational_run():
    # the field is tabulated by its own plan: case.gust's alpha_G band (here above the step's
    # Nyquist limit, and bins that do not fit the step) is not the run's, so no refusal
    # naming it; the same case body-fixed is still refused for it
    case = small_case()
    gust = dataclasses.replace(case.gust, f_hi_hz=1000.0)
    rc = rotor_case(dataclasses.replace(case, gust=gust))
    grid = run_grid(rc, DT, 4 * 2 * math.pi / OMEGA_R)
    assert grid.P == 50 and grid.n_table == 0
    body = dataclasses.replace(rc, rotor=dataclasses.replace(rc.rotor, turbulence="body-fixed"))
    with pytest.raises(InputError, match="alpha_G band"):
        run_grid(body, DT, 4 * 2 * math.pi / OMEGA_R)


@pytest.mark.slow
def test_records_are_sample_gusts(planned):
    # the kernel's per-cycle records (trig table x phase matrix, the phase rotated by
    # k1 V c T) are sample_gusts' for the same realizations, whatever the lane batch
    rc, plan, field = planned
    r = np.array([3, 130, 131, 400])
    ph = MR.field_phases(plan, jnp.asarray(r, jnp.uint32))
    V = MR.forward_speed(rc)
    for c in (0, 3):
        W = np.moveaxis(np.asarray(MR.cycle_records(plan, ph, c)), 2, 0)  # (B, P + 1, NN)
        t = (c * plan.P + np.arange(plan.P + 1)) * DT
        ref = np.asarray(sample_gusts(plan.key, r, field, np.asarray(element_radii(rc)), t, OMEGA_R, V))
        scale = np.max(np.abs(ref))
        assert scale > 0.5  # a field of sigma_w = 1 m/s
        assert np.max(np.abs(W - ref)) < 1e-12 * scale


def _rk4_reference(rc, records, dt, subs):
    """RK4 at dt/sub of xdot = A(t) x + B(t) w(t), w the records (n_t, NN) held linear
    between samples; (n_t, 4) tip outputs at the samples, from rest, for each sub in subs.
    One compiled program for every sub (a traced loop bound); the system by the kernel's
    compiled forward_flight_system (onera_system_jit: one program, not one per array
    operation)."""
    sys_ = onera_system_jit(rc)
    NN = rc.sizes.n_elements

    def rate(x, t, w):
        U, Ud = pulsating_stream(rc.flow, t)
        A, _ = sys_.AB(U, Ud)
        B = sys_.input_matrix(U, Ud)[:, FF_UPWASH: FF_UPWASH + NN]
        return A @ x + B @ w

    @jax.jit
    def run(records, sub):
        h = dt / sub

        def step(x, j):
            w0, w1 = records[j], records[j + 1]

            def substep(i, x):
                s = i * h
                wa = w0 + (w1 - w0) * (s / dt)
                wm = w0 + (w1 - w0) * ((s + 0.5 * h) / dt)
                wb = w0 + (w1 - w0) * ((s + h) / dt)
                t = j * dt + s
                k1 = rate(x, t, wa)
                k2 = rate(x + 0.5 * h * k1, t + 0.5 * h, wm)
                k3 = rate(x + 0.5 * h * k2, t + 0.5 * h, wm)
                k4 = rate(x + h * k3, t + h, wb)
                return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

            x1 = jax.lax.fori_loop(0, sub, substep, x)
            return x1, sys_.outputs @ x

        _, y = jax.lax.scan(step, jnp.zeros(sys_.layout.n), jnp.arange(records.shape[0] - 1))
        return y

    return [np.asarray(run(jnp.asarray(records), jnp.asarray(sub))) for sub in subs]


@pytest.mark.slow
def test_response_against_rk4_reference(planned):
    # a second method: the kernel's outputs (exact step maps, lifted blocks) against RK4
    # with 16 and 32 substeps a sample driven by the same records (sample_gusts, FOH),
    # over two revolutions from rest. Measured (max error / max output, w_tip .. phidot_tip):
    # 16 substeps 1.0e-7 .. 8.2e-7, 32 substeps 6.4e-9 .. 5.2e-8, a ratio of 16: the
    # difference is RK4's own O(h^4) error
    rc, plan, field = planned
    r = np.array([7])
    Y = np.asarray(MR.rotational_outputs(plan, jnp.asarray(r, jnp.uint32)))  # (C, P, N_OUT, 1)
    C = 2
    y = Y[:C, ..., 0].reshape(C * plan.P, N_OUT)
    t = np.arange(C * plan.P + 1) * DT
    rec = np.asarray(sample_gusts(plan.key, r, field, np.asarray(element_radii(rc)), t, OMEGA_R,
                                  MR.forward_speed(rc)))[0]
    errs = []
    for ref in _rk4_reference(rc, rec, DT, (16, 32)):
        scale = np.max(np.abs(ref), axis=0)
        assert np.all(scale > 0)
        errs.append(np.max(np.abs(y - ref), axis=0) / scale)
    assert np.all(errs[1] < 2e-7), errs
    assert np.all((errs[0] / errs[1] > 12) & (errs[0] / errs[1] < 20)), errs  # fourth order


@pytest.mark.slow
def test_bit_identical_in_any_chunk_and_resume(tmp_path):
    # the same sums, bit for bit, in chunks of 1, 2 or 3 lane batches and after a resume
    case = small_case()
    kw = dict(realizations=300, seed=5, dt=DT, duration=0.25, settle_time=0.0)
    a = onera_mc_variance(case, chunk=128, **kw)
    b = onera_mc_variance(case, chunk=384, **kw)
    ck = str(tmp_path / "rot.npz")
    assert onera_mc_variance(case, chunk=256, checkpoint=ck, stop_after_chunks=1, **kw) is None
    c = onera_mc_variance(case, chunk=256, checkpoint=ck, resume=True, **kw)
    for r in (b, c):
        for f in ("var_w", "var_phi", "var_wdot", "var_phidot", "stderr_var_w", "mean_w"):
            assert np.array_equal(getattr(a, f), getattr(r, f)), f
    assert a.info["realizations"] == 300 and np.all(a.var_w > 0)


@pytest.mark.slow
def test_result_keys_match_body_fixed():
    # the rotational result has the body-fixed onera-mc result's fields and info keys
    kw = dict(realizations=128, seed=1, dt=DT, duration=0.25, settle_time=0.0)
    rot = jb.variance(small_case(), "onera-mc", **kw)
    c = small_case()
    body = jb.variance(dataclasses.replace(c, rotor=dataclasses.replace(c.rotor, turbulence="body-fixed")),
                       "onera-mc", **kw)
    assert set(rot.info) <= set(body.info) | {"gust_spectrum"}
    assert set(rot.info["rotor"]) == set(body.info["rotor"])
    assert rot.info["rotor"]["turbulence"] == "rotational" and "components" in rot.info["rotor"]["gust"]
    assert rot.var_w.shape == body.var_w.shape


def test_every_rotor_method_takes_the_field():
    # onera-superposed (tests/mc/test_rotational_superposed.py) and the classical methods
    # (tests/periodic/test_classical_rotational.py) too
    from jaxblade.api import ROTATIONAL_METHODS, ROTOR_METHODS

    assert set(ROTATIONAL_METHODS) == set(ROTOR_METHODS)


def test_resources_refused_before_compile(monkeypatch):
    monkeypatch.setenv("JAXBLADE_WORK_LIMIT", "1e9")
    with pytest.raises(InputError, match="realizations.*rotationally sampled Monte Carlo"):
        onera_mc_variance(small_case(), realizations=100_000, dt=DT, duration=1.0, settle_time=0.0)


@pytest.mark.slow
def test_mc_within_standard_error_of_the_exact_variance_on_the_same_grid():
    """Forward flight (mu_R = 0.1): the Monte Carlo against the exact periodic variance
    (periodic.rotational) of the same field components (its grid, kappa_max at the
    record's Nyquist limit), per azimuth bin, within 3 standard errors. (Over 16 seeds of
    512 realizations at this dt the mean relative differences were -0.5 +- 1.1 % (flap)
    and -0.55 +- 0.30 % (twist), -0.31 +- 0.17 % with 2 s more settling: the twist's
    small part is the first-order hold of the records.)"""
    from jaxblade.mc.rotational import field_grid_of
    from jaxblade.periodic.rotational import onera_rotational_variance
    from jaxblade.mc.sums import bin_samples

    case = small_case()
    dt = 1.0 / 800.0
    grid = field_grid_of(rotor_case(case), dt)
    ex = onera_rotational_variance(case, n_azimuth=100, kappa_max=grid.kappa_max)
    assert ex.info["rotational"]["components"] == grid.n
    mc = jb.variance(case, "onera-mc", realizations=1024, dt=dt, duration=6.0, azimuth_bins=5, seed=2)
    for k in ("var_w", "var_phi"):
        e = bin_samples(getattr(ex, k), 5)
        m, se = getattr(mc, k), getattr(mc, "stderr_" + k)
        print(k, (m - e) / se, se / m)
        assert np.all(np.abs(m - e) < 3 * se), (k, (m - e) / se)
        assert np.all(se < 0.05 * m)  # a test that can fail: 5 % of the variance at most


@pytest.mark.slow
def test_hover_variance_independent_of_azimuth():
    # hover: the frozen isotropic field is statistically invariant under rotation, so
    # the ensemble variance is the same at every azimuth (within its standard errors)
    case = small_case(mu=0.0)
    res = onera_mc_variance(case, realizations=256, seed=2, dt=DT, duration=3.0, settle_time=2.5, azimuth_bins=10)
    # measured: max |var - mean| / stderr 0.55 (w), 1.0 (phi); stderr 10-11 % of the mean
    for v, se in ((res.var_w, res.stderr_var_w), (res.var_phi, res.stderr_var_phi)):
        m = v.mean()
        assert np.all(np.abs(v - m) < 4 * se), (v, se)
        assert np.all(se < 0.2 * m)


@pytest.mark.slow
def test_large_field_is_a_constant_body_fixed_gust():
    # L = 1e5 m >> the 1.5 m disk and V t: each realization's field over the disk is one
    # constant W_r, so after the transient y_r(psi) = W_r h(psi), h the periodic response
    # of the body-fixed system (its own step maps, integrate.discretize_periodic) to the
    # constant alpha_G = 1/U_ref. The Monte Carlo's variance is h^2 times the sample
    # variance of the realizations' hub gusts W_r, and sigma_grid^2 h^2 within its error.
    from jaxblade.integrate.discretize import discretize_periodic
    from jaxblade.turbulence.rotational import body_fixed_gust

    case = small_case(L=1e5)
    R, seed = 128, 4
    res = onera_mc_variance(case, realizations=R, seed=seed, dt=DT, duration=7.0, settle_time=6.0)
    rc = rotor_case(case)
    sys_ = onera_system_jit(rc)  # forward_flight_system, compiled (the kernel's)
    P = 50
    pm = discretize_periodic(sys_, rc.flow, DT, P)
    n = sys_.layout.n
    u = 1.0 / float(rc.flow.u0)  # alpha_G of a unit upwash on every element
    x, xs = np.zeros(n), []
    Phi, G0, G1 = (np.asarray(a) for a in (pm.Phi, pm.G0, pm.G1))
    for k in range(P):
        xs.append(x)
        x = Phi[k] @ x + (G0[k] + G1[k]) * u
    M = np.eye(n)
    for k in range(P):
        M = Phi[k] @ M
    x0 = np.linalg.solve(np.eye(n) - M, x)  # the periodic state at psi = 0
    x, h = x0, []
    for k in range(P):
        h.append(np.asarray(sys_.outputs) @ x)
        x = Phi[k] @ x + (G0[k] + G1[k]) * u
    h = np.array(h)  # (P, 4)
    field = MR.field_grid_of(rc, DT)
    W = np.asarray(body_fixed_gust(jax.random.PRNGKey(seed), np.arange(R), field, np.array([0.0]), 0.0))[:, 0]
    s2 = W.var()
    # measured max |ratio - 1| 2.7e-3 (w and phi): the transient left after 6 s, about
    # 2 exp(-sigma 6 s) = 3e-3 at the slowest Floquet rate sigma = 1.08 1/s; the field's
    # variation over the disk, (1.5 m / L)^(2/3) ~ 6e-4, is below it. max |z| 0.34.
    ratio = res.var_w / (h[:, 0] ** 2 * s2)
    assert np.max(np.abs(ratio - 1)) < 5e-3, ratio
    z = (res.var_w - float(field.variance()) * h[:, 0] ** 2) / res.stderr_var_w
    assert np.max(np.abs(z)) < 4.0


ROT_TOML = """
[blade]
preset = "tang-dowell-1995"
n_flap = 2
n_torsion = 1
n_elements = 3

[rotor]
speed_rad_s = 50.26548245743669
hub_radius_m = 0.25
advance_ratio = 0.1
inflow_ratio = 0.03
turbulence = "rotational"
sigma_m_s = 1.0
length_scale_m = 10.0
"""


@pytest.mark.slow
def test_cli_variance_rotational_case(tmp_path, capsys):
    # jaxblade variance --case X.toml --method onera-mc with [rotor] turbulence = "rotational":
    # the JSON of the body-fixed result, the field in info.rotor.gust
    import json

    from jaxblade.cli.main import main

    p = tmp_path / "rot.toml"
    p.write_text(ROT_TOML)
    argv = ["variance", "--case", str(p), "--realizations", "128", "--dt", "0.0025", "--azimuth-bins", "10",
            "--no-progress", "--json"]
    assert main([*argv, "--method", "onera-mc", "--duration", "3.5"]) == 0  # the transient is 3.25 s
    d = json.loads(capsys.readouterr().out)
    assert d["info"]["rotor"]["turbulence"] == "rotational" and "components" in d["info"]["rotor"]["gust"]
    assert len(d["var_w_tip_m2"]) == 10 and min(d["var_w_tip_m2"]) > 0
