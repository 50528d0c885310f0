"""The Monte Carlo kernel and driver: the lifted kernel against the step recursion,
limit cases, cross-checks, determinism, checkpoints, CLI."""

import json
import math
from dataclasses import replace

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxblade.errors import InputError, UnstableSystemError
from jaxblade.aero.stream import pulsating_stream
from jaxblade.integrate.rk4 import integrate_rk4
from jaxblade.integrate.discretize import discretize_periodic
from jaxblade.mc.driver import onera_mc_variance
from jaxblade.mc.kernel import LANES, N_OUT, gust_table, init, make_plan, run_grid, step
from jaxblade.params import Case, Gust, Sizes
from jaxblade.systems.build import onera_system
from jaxblade.structure.calibrate import default_blade

DT = 1.0 / 800.0
# short runs that share one compiled kernel: 12 cycles, statistics from cycle 4 on
SHORT = dict(duration=1.5, settle_time=0.5)


@pytest.fixture(scope="module")
def case():
    return Case(blade=default_blade())


@pytest.mark.slow
def test_lifted_kernel_equals_the_step_recursion():
    """The kernel's sums (blocks of K steps, the gust table by inverse FFT) are those
    of x_{k+1} = Phi_k x_k + G0_k u_k + G1_k u_{k+1}, y_k = C x_k on the same table,
    to rounding (the lifted map is a re-association of the same products). An
    8-state blade."""
    sizes = Sizes(n_flap=2, n_torsion=1, n_elements=2)
    case = Case(blade=default_blade(sizes=sizes), sizes=sizes)
    grid = run_grid(case, DT, 1.0)
    plan, run = make_plan(case, grid, seed=5, settle_time=2 * grid.T)
    R = 6
    got = step(plan, init(plan), 0, R)
    assert got.count == R and run.c_settle == 2
    system = onera_system(case)
    pm = jax.jit(discretize_periodic, static_argnums=(2, 3))(system, case.flow, DT, grid.P)
    u = gust_table(plan, jnp.arange(R, dtype=jnp.uint32))  # (n_table + K + 1, R)
    P, p = grid.P, plan.n_table

    def rec(carry, k):
        x, s1, s2, s_abs = carry
        kc = k % P
        y = system.outputs @ x
        on = (k >= run.c_settle * P).astype(x.dtype)
        s1 = s1.at[kc].add(on * y.sum(-1))
        s2 = s2.at[kc].add(on * (y * y).sum(-1))
        s_abs = s_abs.at[kc].add(on * jnp.abs(y).sum(-1))
        x = pm.Phi[kc] @ x + pm.G0[kc][:, None] * u[k % p] + pm.G1[kc][:, None] * u[(k + 1) % p]
        return (x, s1, s2, s_abs), None

    z = jnp.zeros((P, N_OUT))
    (_, s1, s2, s_abs), _ = jax.lax.scan(rec, (jnp.zeros((plan.n, R)), z, z, z), jnp.arange(grid.n_cycles * P))
    # to rounding, relative to the largest sum of the terms' magnitudes per output (the sums
    # of y, the means, cancel; y^2's do not). The re-associated products round differently
    # per CPU: one commit (901e6cc) kept the means within 1e-11 of the sums themselves on
    # CI's machine, and on another (2026-12-18) was 2.2e-11 from them, 1.01e-11 of the
    # magnitudes; an error in the kernel would be of order 1
    for key, ref, mag, tol in (("m", s1, s_abs, 1e-10), ("z", s2, s2, 1e-11)):
        a, b = got.sums[key] * run.n_stat, np.asarray(ref)
        scale = np.max(np.asarray(mag), axis=0)
        assert np.all(scale > 0)
        assert np.max(np.abs(a - b) / scale) < tol, key


@pytest.mark.slow
def test_step_adds_lane_batches_in_order(case):
    grid = run_grid(case, DT, 1.0)
    plan, _ = make_plan(case, grid, seed=5, settle_time=2 * grid.T)
    s = init(plan)
    with pytest.raises(InputError, match="start"):
        step(plan, s, LANES, 4)  # not the next realization
    a = step(plan, step(plan, s, 0, LANES), LANES, 2)
    b = step(plan, s, 0, LANES + 2)
    assert a.count == b.count == LANES + 2
    for k in a.sums:
        assert np.array_equal(a.sums[k], b.sums[k]), k


@pytest.mark.slow
def test_no_gust_no_pitch_gives_zero(case):
    c = replace(case, gust=Gust(alpha_psd=0.0))
    r = onera_mc_variance(c, realizations=3, chunk=3, **SHORT)
    assert np.all(r.var_w == 0) and np.all(r.var_phi == 0)
    assert np.all(r.mean_w == 0) and np.all(r.mean_phi == 0)


@pytest.mark.slow
def test_periodic_mean_matches_a_deterministic_run(case):
    """theta0 = 3 deg, no gust: the ensemble mean per azimuth sample equals the average
    over the same cycles of one deterministic RK4 run from rest at dt/8 (same
    transient, so the comparison does not wait for it to die)."""
    th = math.radians(3.0)
    c = replace(case, gust=Gust(alpha_psd=0.0), flow=replace(case.flow, theta0=th))
    r = onera_mc_variance(c, realizations=3, chunk=3, **SHORT)
    sysm = onera_system(c)
    sub, n_cyc, c0 = 8, 12, 4
    xs = jax.jit(lambda: integrate_rk4(sysm, lambda t: pulsating_stream(c.flow, t + jnp.zeros(1)),
                                       lambda t: jnp.full(1, th), jnp.zeros((1, 14)), DT / sub,
                                       n_cyc * 100 * sub))()
    y = np.asarray(xs[:-1:sub, 0] @ sysm.outputs.T)  # (1200, 4) at the sample times
    ref = y.reshape(n_cyc, 100, 4)[c0:].mean(axis=0)
    scale = np.abs(ref).max(axis=0)
    np.testing.assert_allclose(r.mean_w, ref[:, 0], atol=1e-6 * scale[0])
    np.testing.assert_allclose(r.mean_phi, ref[:, 1], atol=1e-6 * scale[1])


@pytest.mark.slow
def test_steady_stream_gives_the_same_variance_at_every_azimuth(case):
    """mu = 0, u_eta = 0: the system is time-invariant, so the variance is the same at
    every azimuth within the estimate's standard error."""
    c = replace(case, flow=replace(case.flow, mu=0.0))
    r = onera_mc_variance(c, realizations=64, chunk=64, duration=5.0)
    for v, se in ((r.var_w, r.stderr_var_w), (r.var_phi, r.stderr_var_phi)):
        assert np.max(np.abs(v - v.mean()) / se) < 4.5
        assert np.all(se > 0) and np.all(se < 0.1 * v)


# 300 realizations: three lane batches of the lifted kernel (LANES = 128), the last
# one padded, so that chunks of 1 (-> 128), 128, 200 (-> 256) and one chunk differ
R_BASE = 300


@pytest.fixture(scope="module")
def base(case):
    return onera_mc_variance(case, realizations=R_BASE, seed=5, **SHORT)


@pytest.mark.slow
def test_variance_scales_with_the_psd_level(case, base):
    c = replace(case, gust=replace(case.gust, alpha_psd=4.0 * case.gust.alpha_psd))
    r = onera_mc_variance(c, realizations=R_BASE, seed=5, **SHORT)
    np.testing.assert_allclose(r.var_w, 4.0 * base.var_w, rtol=1e-11)
    np.testing.assert_allclose(r.var_phi, 4.0 * base.var_phi, rtol=1e-11)
    np.testing.assert_allclose(r.stderr_var_w, 4.0 * base.stderr_var_w, rtol=1e-9)


@pytest.mark.parametrize("chunk", [1, 128, 200])
def test_identical_whatever_the_chunk_size(case, base, chunk):
    r = onera_mc_variance(case, realizations=R_BASE, chunk=chunk, seed=5, **SHORT)
    for f in ("var_w", "var_phi", "var_wdot", "var_phidot", "stderr_var_w", "stderr_var_phi", "mean_w"):
        assert np.array_equal(getattr(r, f), getattr(base, f)), f


def test_resume_gives_the_uninterrupted_result(case, base, tmp_path):
    ck = str(tmp_path / "run.ckpt")
    assert onera_mc_variance(case, realizations=R_BASE, chunk=128, seed=5, checkpoint=ck, stop_after_chunks=1,
                             **SHORT) is None
    r = onera_mc_variance(case, realizations=R_BASE, chunk=256, seed=5, checkpoint=ck, resume=True, **SHORT)
    for f in ("var_w", "var_phi", "stderr_var_w", "stderr_var_phi", "mean_phi"):
        assert np.array_equal(getattr(r, f), getattr(base, f)), f
    assert r.info["realizations"] == R_BASE
    with pytest.raises(InputError, match="resume"):
        onera_mc_variance(case, realizations=R_BASE, chunk=128, seed=6, checkpoint=ck, resume=True, **SHORT)


def test_a_checkpointed_run_grows_to_the_bits_of_a_fresh_run(case, base, tmp_path):
    """200 realizations (a partial second lane batch) checkpointed, then resumed with 300:
    the bits of a fresh 300 (issue 17); fewer than the checkpoint holds is refused."""
    ck = str(tmp_path / "grow.ckpt")
    onera_mc_variance(case, realizations=200, chunk=128, seed=5, checkpoint=ck, **SHORT)
    with np.load(ck, allow_pickle=False) as st:
        assert int(st["count"]) == 200 and int(st["whole_count"]) == 128
    r = onera_mc_variance(case, realizations=R_BASE, seed=5, checkpoint=ck, resume=True, **SHORT)
    for f in ("var_w", "var_phi", "stderr_var_w", "stderr_var_phi", "mean_w", "var_phidot"):
        assert np.array_equal(getattr(r, f), getattr(base, f)), f
    assert r.info["realizations"] == R_BASE
    with pytest.raises(InputError, match=r"realizations = 100 .*at least the 300"):
        onera_mc_variance(case, realizations=100, seed=5, checkpoint=ck, resume=True, **SHORT)


@pytest.mark.slow
def test_target_stderr_stops_at_one_lane_batch_whatever_the_chunk(case, base):
    """--target-stderr: the run stops at the first lane batch whose sums reach the target,
    the same for any chunk, and that result is the fixed-count run's, bit for bit."""
    i = int(np.argmax(base.var_w))
    rel300 = float(base.stderr_var_w[i] / base.var_w[i])
    target = 1.3 * rel300  # ~1/sqrt(R): reached after 256 (x1.08), not after 128 (x1.53), by the law
    a = onera_mc_variance(case, realizations=10 * LANES, seed=5, target_stderr=target, **SHORT)
    b = onera_mc_variance(case, realizations=10 * LANES, chunk=128, seed=5, target_stderr=target, **SHORT)
    n = a.info["realizations"]
    assert a.info["target_reached"] and n % LANES == 0 and n < 10 * LANES
    assert a.info["peak_var_w_rel_stderr"] <= target
    assert b.info["realizations"] == n and np.array_equal(a.var_w, b.var_w)
    fixed = base if n == R_BASE else onera_mc_variance(case, realizations=n, seed=5, **SHORT)
    for f in ("var_w", "var_phi", "stderr_var_w", "mean_w"):
        assert np.array_equal(getattr(a, f), getattr(fixed, f)), f
    # a target out of reach: the cap, reported as not reached
    c = onera_mc_variance(case, realizations=R_BASE, seed=5, target_stderr=1e-6, **SHORT)
    assert not c.info["target_reached"] and c.info["realizations"] == R_BASE
    assert np.array_equal(c.var_w, base.var_w)
    with pytest.raises(InputError, match="target_stderr"):
        onera_mc_variance(case, realizations=R_BASE, target_stderr=1.5, **SHORT)
    with pytest.raises(InputError, match="target_stderr"):
        onera_mc_variance(case, single_record=True, target_stderr=0.1, **SHORT)


def test_seeds_differ_and_stderr_is_honest(case, base):
    """Another seed gives a different estimate, within a few combined standard errors."""
    r = onera_mc_variance(case, realizations=R_BASE, seed=11, **SHORT)
    assert not np.array_equal(r.var_w, base.var_w)
    z = (r.var_w - base.var_w) / np.hypot(r.stderr_var_w, base.stderr_var_w)
    assert np.mean(np.abs(z)) < 2.0


def test_unstable_case_is_refused(case):
    """Centroid aft of the elastic axis: past bending-torsion flutter at 23 m/s
    (docs/model.md section 1): no variance, the multiplier and growth rate instead."""
    c = replace(case, blade=replace(case.blade, e=-case.blade.e))
    with pytest.raises(UnstableSystemError) as ei:
        onera_mc_variance(c, realizations=2, **SHORT)
    assert abs(ei.value.multiplier) > 1 and ei.value.growth_rate > 0


def test_bad_inputs_before_compiling(case):
    for kw, name in ((dict(dt=1 / 777), "dt"), (dict(realizations=0), "realizations"),
                     (dict(duration=0.1), "duration"), (dict(azimuth_bins=7), "azimuth_bins"),
                     (dict(duration=1.0), "duration"), (dict(resume=True), "resume"),
                     (dict(seed=2**31), "seed"), (dict(seed=1.5), "seed"), (dict(chunk=0), "chunk"),
                     (dict(devices="some"), "devices"), (dict(settle_time=-1.0), "settle_time"),
                     (dict(checkpoint="/no/such/dir/ck.npz"), "checkpoint")):
        with pytest.raises(InputError, match=name):
            onera_mc_variance(case, **kw)


@pytest.mark.slow
def test_random_parametric_path_agrees_with_the_exact_path(case):
    """u_eta -> 0: the per-realization RK4 path (order 4, dt = 1/800 s) gives the
    exact path's variance to its discretization error (measured 0.1-0.2 %)."""
    a = onera_mc_variance(case, realizations=4, chunk=4, seed=2, **SHORT)
    c = replace(case, gust=Gust(u_eta_rms_ratio=1e-9))
    b = onera_mc_variance(c, realizations=4, chunk=4, seed=2, **SHORT)
    np.testing.assert_allclose(b.var_w, a.var_w, rtol=5e-3)
    np.testing.assert_allclose(b.var_phi, a.var_phi, rtol=5e-3)
    c = replace(case, gust=Gust(u_eta_rms_ratio=0.04))
    u = onera_mc_variance(c, realizations=4, chunk=4, seed=2, **SHORT)
    assert np.all(np.isfinite(u.var_w)) and not np.allclose(u.var_w, a.var_w, rtol=1e-3)


@pytest.mark.slow
def test_random_parametric_path_is_bit_identical_whatever_the_chunk(case):
    """u_eta != 0 runs in the same lane batches: 150 realizations (two batches) in
    one chunk and in chunks of 1 (-> one batch per call) give the same bits."""
    c = replace(case, gust=Gust(u_eta_rms_ratio=0.02))
    a = onera_mc_variance(c, realizations=150, seed=4, duration=0.75, settle_time=0.25)
    b = onera_mc_variance(c, realizations=150, seed=4, duration=0.75, settle_time=0.25, chunk=1)
    for f in ("var_w", "var_phi", "stderr_var_w", "mean_w"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
    assert np.all(a.var_w > 0)


def test_single_record(case):
    r = onera_mc_variance(case, single_record=True, seed=3, **SHORT)
    assert r.stderr_var_w is None and r.info["realizations"] == 1
    assert np.all(r.var_w > 0) and np.all(np.isfinite(r.var_phi))


def test_cli_json(capsys):
    from jaxblade.cli.main import main

    rc = main(["variance", "--method", "onera-mc", "--realizations", "4", "--chunk", "4", "--duration", "5",
               "--json"])
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    for k in ("psi_over_pi", "sigma_w_tip_in", "sigma_phi_tip_deg", "stderr_sigma_w_tip_in", "stderr_sigma_phi_tip_deg",
              "peak_sigma_w_tip_in", "peak_w_psi_over_pi"):
        assert k in d
    assert len(d["sigma_w_tip_in"]) == 100 and d["peak_sigma_w_tip_in"] > 0


@pytest.mark.slow
def test_killed_run_resumes_to_the_uninterrupted_result(tmp_path, capsys):
    """A CLI run killed (SIGKILL) after its first checkpoint, then resumed, prints
    exactly what an uninterrupted run prints. The kill needs a process of its own; the
    resume and the uninterrupted run are in this one (the checkpoint is the fact, not the
    process that reads it; test_cli_json above compiled their kernel, chunk 4)."""
    import os
    import signal
    import subprocess
    import sys
    import time

    from jaxblade.cli.main import main

    ck = str(tmp_path / "mc.ckpt")
    args = ["variance", "--method", "onera-mc", "--realizations", "24", "--chunk", "4", "--duration", "5",
            "--seed", "9", "--json"]
    env = dict(os.environ, JAX_PLATFORMS="cpu")
    p = subprocess.Popen([sys.executable, "-m", "jaxblade", *args, "--checkpoint", ck], env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    t0 = time.monotonic()
    while not os.path.exists(ck) and p.poll() is None and time.monotonic() - t0 < 300:
        time.sleep(0.05)
    killed = p.poll() is None
    if killed:
        p.send_signal(signal.SIGKILL)
    p.wait()
    assert os.path.exists(ck)
    with np.load(ck) as st:
        assert 0 < int(st["count"]) <= 24
    capsys.readouterr()
    assert main([*args, "--checkpoint", ck, "--resume"]) == 0
    resumed = json.loads(capsys.readouterr().out)
    assert main(args) == 0
    full = json.loads(capsys.readouterr().out)
    for k in ("sigma_w_tip_in", "sigma_phi_tip_deg", "stderr_sigma_w_tip_in", "stderr_sigma_phi_tip_deg", "peak_sigma_w_tip_in"):
        assert resumed[k] == full[k], k
