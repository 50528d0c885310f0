"""onera-superposed in the rotationally sampled field (jaxblade.mc.rotational_superposed):
every output of every revolution equal to the onera-mc kernel's (mc.rotational) for the
same realizations, the estimate and (groups = realizations) its standard error equal to
onera-mc's to rounding, the batch-means error of the size of onera-mc's, hover flat in
azimuth, resources refused before compile, and the CLI. The small rotor of
tests/mc/test_rotational.py (2 flap, 1 torsion, 3 elements, P = 50)."""

import dataclasses
import json
import math

import jax.numpy as jnp
import numpy as np
import pytest

import jaxblade as jb
from jaxblade.systems.build import rotor_case
from jaxblade.errors import InputError
from jaxblade.mc import rotational as MR
from jaxblade.mc import rotational_superposed as RS
from jaxblade.mc.driver import onera_mc_variance
from jaxblade.mc.kernel import run_grid
from jaxblade.mc.superposed import superposed_variance

from ..cli.test_output import check_json
from ..mc.test_rotational import DT, OMEGA_R, ROT_TOML, small_case

FIELDS = ("var_w", "var_phi", "var_wdot", "var_phidot", "mean_w", "mean_phi")
# 8 revolutions of 0.125 s, statistics from revolution 2 on; 256 realizations = 2 lane batches
KW = dict(realizations=256, seed=5, dt=DT, duration=1.0, settle_time=0.25)


@pytest.fixture(scope="module")
def pair():
    case = small_case()
    return onera_mc_variance(case, **KW), superposed_variance(case, groups=256, **KW), superposed_variance(case, **KW)


@pytest.mark.slow
def test_every_output_is_the_kernels():
    # the superposition's outputs (steady table x phases minus the homogeneous transient)
    # against the onera-mc kernel's (records by the trig table, lifted step maps) for the
    # same realizations, in every revolution from rest. Measured 1.5e-14 .. 3.2e-14 of the
    # largest (w_tip .. phidot_tip)
    rc = rotor_case(small_case())
    grid = run_grid(rc, DT, 5 * 2 * math.pi / OMEGA_R)
    mp, _, _ = MR.rotational_plan(rc, grid, seed=11, settle_time=0.0)
    sp, _, _ = RS.superposed_rotational_plan(rc, grid, seed=11, settle_time=0.0)
    r = jnp.asarray([0, 129, 400], jnp.uint32)
    ref = np.asarray(MR.rotational_outputs(mp, r))  # (C, P, N_OUT, B)
    got = np.asarray(RS.superposed_outputs(sp, r))
    scale = np.max(np.abs(ref), axis=(0, 1, 3))
    assert np.all(scale > 0)
    err = np.max(np.abs(got - ref), axis=(0, 1, 3)) / scale
    assert np.all(err < 1e-10), err


@pytest.mark.slow
@pytest.mark.parametrize("field", FIELDS + ("stderr_var_w", "stderr_var_phi"))
def test_equals_onera_mc_to_rounding(pair, field):
    # groups = realizations: each unit one realization, so the error is onera-mc's too
    # (measured: 2e-15 .. 2e-14 relative)
    mc, sp, _ = pair
    a, b = getattr(sp, field), getattr(mc, field)
    assert np.max(np.abs(b)) > 0
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12 * np.max(np.abs(b)))


@pytest.mark.slow
def test_same_grid_and_transient(pair):
    mc, sp, sp64 = pair
    assert sp.method == sp64.method == "onera-superposed"
    assert np.array_equal(sp.psi_over_pi, mc.psi_over_pi)
    for k in ("realizations", "seed", "steps_per_cycle", "cycles", "settle_cycles", "stat_cycles", "dt_s",
              "duration_s"):
        assert sp.info[k] == mc.info[k], k
    assert sp64.info["groups"] == 64 and "batch means" in sp64.info["stderr"]
    assert "components" in sp.info["field"] and sp.info["field"] == mc.info["field"]


def test_batch_means_error_is_the_size_of_the_delta_method_one(pair):
    """The default 64 groups of 4: the same variance, and a standard error equal in
    expectation to onera-mc's (measured median ratio 0.92 (w), 0.98 (phi))."""
    mc, _, sp = pair
    for f in ("var_w", "var_phi"):
        np.testing.assert_allclose(getattr(sp, f), getattr(mc, f), rtol=1e-9)
    for f in ("stderr_var_w", "stderr_var_phi"):
        ratio = np.median(getattr(sp, f) / getattr(mc, f))
        assert 0.7 < ratio < 1.3, (f, ratio)


@pytest.mark.slow
def test_default_transient_and_azimuth_bins_as_onera_mc():
    # the default settle time (Floquet rate: 26 of the 28 revolutions, all skipped by the
    # superposition) and 10 azimuth bins: still onera-mc's estimate (measured 2e-15 relative)
    case = small_case()
    kw = dict(realizations=128, seed=3, dt=DT, duration=3.5, azimuth_bins=10)
    mc, sp = onera_mc_variance(case, **kw), superposed_variance(case, **kw)
    assert sp.info["settle_cycles"] == mc.info["settle_cycles"] > 20
    assert np.array_equal(sp.psi_over_pi, mc.psi_over_pi) and sp.var_w.shape == (10,)
    for f in ("var_w", "var_phi"):
        np.testing.assert_allclose(getattr(sp, f), getattr(mc, f), rtol=1e-9)


@pytest.mark.slow
def test_hover_variance_independent_of_azimuth():
    # hover: the frozen isotropic field is statistically invariant under rotation, so
    # the variance is the same at every azimuth within its standard errors (batch means).
    # Measured max |var - mean| / stderr 0.53 (w), 1.13 (phi); stderr 7-11 % of the mean
    res = jb.variance(small_case(mu=0.0), "onera-superposed", realizations=256, seed=2, dt=DT, duration=3.0,
                      settle_time=2.5, azimuth_bins=10)
    for v, se in ((res.var_w, res.stderr_var_w), (res.var_phi, res.stderr_var_phi)):
        m = v.mean()
        assert np.all(np.abs(v - m) < 4 * se), (v, se)
        assert np.all(se < 0.2 * m)


def test_no_field_no_response():
    c = small_case()
    quiet = dataclasses.replace(c, rotor=dataclasses.replace(c.rotor, sigma_w=0.0))
    r = superposed_variance(quiet, realizations=4, dt=DT, duration=0.5, settle_time=0.125)
    assert np.all(r.var_w == 0) and np.all(r.var_phi == 0) and np.all(r.mean_w == 0)


def test_resources_refused_before_compile(monkeypatch):
    monkeypatch.setenv("JAXBLADE_WORK_LIMIT", "1e9")
    with pytest.raises(InputError, match="realizations.*rotationally sampled superposition"):
        superposed_variance(small_case(), realizations=100_000, dt=DT, duration=1.0, settle_time=0.0)


@pytest.mark.parametrize("kw, name", [(dict(groups=3), "groups"), (dict(duration=0.2), "duration"),
                                      (dict(settle_time=-1.0), "settle_time"), (dict(azimuth_bins=7), "azimuth_bins")])
def test_bad_input(kw, name):
    args = dict(realizations=8, dt=DT, duration=1.0, settle_time=0.25)
    args.update(kw)
    with pytest.raises(InputError, match=name):
        superposed_variance(small_case(), **args)


def test_cli_variance_rotational_case(tmp_path, capsys):
    # jaxblade variance --case X.toml --method onera-superposed with turbulence = "rotational":
    # every JSON key in the one list, the field in info.rotor.gust
    from jaxblade.cli.main import main

    p = tmp_path / "rot.toml"
    p.write_text(ROT_TOML)
    argv = ["variance", "--case", str(p), "--method", "onera-superposed", "--realizations", "128", "--dt", "0.0025",
            "--duration", "3.5", "--azimuth-bins", "10", "--no-progress", "--json"]
    capsys.readouterr()
    assert main(argv) == 0
    d = json.loads(capsys.readouterr().out)
    check_json("variance", d)
    assert d["method"] == "onera-superposed" and d["info"]["groups"] == 64
    assert d["info"]["rotor"]["turbulence"] == "rotational" and "components" in d["info"]["rotor"]["gust"]
    assert len(d["var_w_tip_m2"]) == 10 and min(d["var_w_tip_m2"]) > 0


#: the run, here (one device) and in a process with two; prints its outputs
DEVICE_RUN = """
import jax
from tests.mc.test_rotational import small_case, DT
from jaxblade.mc.superposed import superposed_variance
r = superposed_variance(small_case(), realizations=300, seed=3, dt=DT, duration=0.5, settle_time=0.25, groups=30)
out = dict(n=len(jax.devices()), v=[r.var_w.tolist(), r.var_phi.tolist(), r.stderr_var_w.tolist()])
"""
DEVICE_SCRIPT = "import json, sys\nsys.path.insert(0, '.')\n" + DEVICE_RUN + "json.dump(out, sys.stdout)\n"


@pytest.mark.slow
def test_bit_identical_on_one_and_two_devices():
    # the lane batches spread over the devices as onera-mc's (3 lane batches, padded to
    # 4 on 2 devices), the groups summed on the host in realization order: the same bits.
    # One device: this process (its own JAX start and traces would be a new process's
    # cost); two: a new one (the count is fixed when JAX starts)
    import os
    import subprocess
    import sys

    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    here = {}
    exec(compile(DEVICE_RUN, "<DEVICE_RUN>", "exec"), here)
    outs = [json.loads(json.dumps(here["out"]))]  # as the other's: through JSON
    env = dict(os.environ, JAX_PLATFORMS="cpu", OPENBLAS_NUM_THREADS="1")
    flags = " ".join(f for f in env.get("XLA_FLAGS", "").split() if "force_host_platform_device_count" not in f)
    env["XLA_FLAGS"] = (flags + " --xla_force_host_platform_device_count=2").strip()
    p = subprocess.run([sys.executable, "-c", DEVICE_SCRIPT], capture_output=True, text=True, env=env, cwd=root,
                       timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    outs.append(json.loads(p.stdout.strip().splitlines()[-1]))
    assert [o["n"] for o in outs] == [1, 2]
    assert outs[0]["v"] == outs[1]["v"] and min(outs[0]["v"][0]) > 0


def test_memory_refused_before_compile(monkeypatch):
    # beyond the memory limit: the size furthest above its default is named (the field's
    # 1376 components against the default 1200)
    from jaxblade import limits

    monkeypatch.setattr(limits, "MEMORY_FRACTION", 1e-7)
    with pytest.raises(InputError, match="Rotor.length_scale.*fits in memory"):
        superposed_variance(small_case(), realizations=8, dt=DT, duration=1.0, settle_time=0.0)
