"""Realizations sharded over devices (jaxblade.mc.sharding): identical bits to one device.

The multi-device runs need XLA's forced host devices, which must be set before JAX
starts, so they run in a subprocess; the one-device runs in this process (small sizes:
an 8-state blade, 1 s, 300 realizations = 3 lane batches for onera-mc, linear and
through stall (issue 31), 22 in 11 groups for onera-superposed).
"""

import json
import os
import subprocess
import sys
import textwrap

import jax
import numpy as np
import pytest

# a subprocess (4 forced host devices) and this process compiling the kernels afresh: ~25 s,
# and the stall kernel (0.5 s at 1/3200 s) about as much again
pytestmark = pytest.mark.slow

from jaxblade.errors import InputError
from jaxblade.mc.sharding import chunk_layout, realization_mesh, resolve_devices
from jaxblade.params import Sizes
from jaxblade.structure.calibrate import default_blade

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

#: the runs (EI, K_phi given: the test process's calibration, the same bits, not compiled
#: again) into ``out``; here (one device) and in a new process with 4 forced host devices
BODY = textwrap.dedent("""
    import numpy as np
    import jax
    import jaxblade
    from dataclasses import replace
    from jaxblade.params import Case, Sizes, raw_blade
    from jaxblade.mc.driver import onera_mc_variance
    from jaxblade.mc.superposed import superposed_variance

    sizes = Sizes(n_flap=2, n_torsion=1, n_elements=2)
    case = Case(blade=replace(raw_blade(), EI=EI, K_phi=K_phi), sizes=sizes)
    out = dict(n_devices=len(jax.devices()))

    def fields(r):
        return dict(var_w=r.var_w.tolist(), var_phi=r.var_phi.tolist(), se_w=r.stderr_var_w.tolist(),
                    var_wdot=r.var_wdot.tolist(), mean_w=r.mean_w.tolist())

    # onera-mc: 300 realizations = 3 lane batches (padded to 4 on 4 devices)
    for name, devs in (("mc_first", "first"), ("mc_all", None)):
        out[name] = fields(onera_mc_variance(case, realizations=300, seed=3, duration=1.0, settle_time=0.25,
                                             devices=devs))
    # through stall (theta0 10 deg, 400 x the PSD, a 12 deg break point, flat beyond): the RK4 stall kernel
    from jaxblade.aero.stall import stall_model
    from jaxblade.params import Gust, StallBreakPoint
    deg = np.pi / 180.0
    sc = replace(case, flow=replace(case.flow, theta0=10.0 * deg), gust=Gust(alpha_psd=400 * case.gust.alpha_psd))
    st = stall_model(sc.onera, StallBreakPoint(12.0 * deg, 0.0))
    for name, devs in (("stall_first", "first"), ("stall_all", None)):
        out[name] = fields(jaxblade.variance(sc, "onera-mc", stall=st, dt=1.0 / 3200.0, realizations=300, seed=3,
                                             duration=0.5, settle_time=0.25, devices=devs))
    out["superposed"] = fields(superposed_variance(case, realizations=22, seed=3, duration=1.0, settle_time=0.25,
                                                   groups=11))
""")
SCRIPT = "import json, sys\nEI, K_phi = json.loads(sys.argv[1])\n" + BODY + "json.dump(out, sys.stdout)\n"


def _calibration():
    b = default_blade(sizes=Sizes(n_flap=2, n_torsion=1, n_elements=2))
    return b.EI, b.K_phi


def _run(n_devices):
    env = dict(os.environ)
    flags = env.get("XLA_FLAGS", "")
    flags = " ".join(f for f in flags.split() if "force_host_platform_device_count" not in f)
    if n_devices > 1:
        flags += f" --xla_force_host_platform_device_count={n_devices}"
    env["XLA_FLAGS"] = flags.strip()
    env["JAX_PLATFORMS"] = "cpu"
    # one OpenBLAS thread: its pool was seen to deadlock in np.linalg.eigvals (the
    # Floquet check) after XLA work in a fresh process
    env["OPENBLAS_NUM_THREADS"] = "1"
    p = subprocess.run([sys.executable, "-c", SCRIPT, json.dumps(list(_calibration()))], capture_output=True,
                       text=True, env=env, cwd=ROOT, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    return json.loads(p.stdout.strip().splitlines()[-1])


def _here():
    """The runs in this process (one device): what a new process would give, without its
    JAX start and traces."""
    EI, K_phi = _calibration()
    ns = dict(EI=EI, K_phi=K_phi)
    exec(compile(BODY, "<BODY>", "exec"), ns)
    return json.loads(json.dumps(ns["out"]))  # as the other's: through JSON


@pytest.fixture(scope="module")
def runs():
    """The runs in a new process with 4 forced host devices (the device count is fixed
    when JAX starts, so it cannot run in this process) and in this one, with 1: each
    compiles onera-mc, its stall kernel and onera-superposed."""
    return _run(4), _here()


def test_four_devices_are_used(runs):
    four, one = runs
    assert four["n_devices"] == 4
    assert one["n_devices"] == 1


# (reference: one device, the same in a process with 4 devices spread over all of
# them, the same there on its first device only); onera-superposed runs on the default
# device whatever the count
RUNS = {"onera-mc": ("mc_first", "mc_all", "mc_first"), "onera-superposed": ("superposed",) * 3}


@pytest.mark.parametrize("kind", sorted(RUNS))
@pytest.mark.parametrize("field", ["var_w", "var_phi", "se_w", "var_wdot", "mean_w"])
def test_bit_identical_across_device_counts(runs, kind, field):
    four, one = runs
    ref_key, all_key, first_key = RUNS[kind]
    ref = np.asarray(one[ref_key][field])
    assert np.all(np.isfinite(ref)) and np.any(ref != 0)
    # 4 devices vs 1 device in the same process, and vs a process with one device
    assert np.array_equal(np.asarray(four[all_key][field]), ref)
    assert np.array_equal(np.asarray(four[first_key][field]), ref)
    assert np.array_equal(np.asarray(one[all_key][field]), ref)


FIELDS = ("var_w", "var_phi", "se_w", "var_wdot", "mean_w")


@pytest.mark.parametrize("field", FIELDS)
def test_through_stall_bit_identical_across_device_counts(runs, field):
    """The stall Monte Carlo (issue 31): on one device, in a process with one or with four,
    and spread over four devices, the same bits. (It differed by 4.6e-15 over four devices
    while aero.stall.stall_state_rate divided by t_T^2: XLA turned that x / y into
    x * (1 / y) in one of the two compiles; it now multiplies by the reciprocal itself.)"""
    four, one = runs
    ref = np.asarray(one["stall_first"][field])
    assert np.all(np.isfinite(ref)) and np.any(ref != 0)
    assert np.array_equal(np.asarray(four["stall_first"][field]), ref)
    assert np.array_equal(np.asarray(one["stall_all"][field]), ref)
    assert np.array_equal(np.asarray(four["stall_all"][field]), ref)


def test_chunk_layout_pads_to_whole_devices():
    idx, w, n_chunks = chunk_layout(10, 4, 4)
    assert n_chunks == 3
    assert idx.shape == (4, 4) and w.shape == (4, 4)  # 3 chunks padded to 4 (one per device)
    assert np.array_equal(idx.ravel(), np.arange(16))
    assert w.sum() == 10 and np.all(w.ravel()[:10] == 1) and np.all(w.ravel()[10:] == 0)


def test_bad_input():
    with pytest.raises(InputError):
        chunk_layout(0, 4, 1)
    with pytest.raises(InputError):
        chunk_layout(8, 0, 1)
    with pytest.raises(InputError):
        realization_mesh("some")
    with pytest.raises(InputError):
        realization_mesh([])
    with pytest.raises(InputError, match="realizations"):
        chunk_layout(True, 4, 1)
    assert realization_mesh().size == len(jax.local_devices())
    assert resolve_devices("first") == jax.local_devices()[:1]
    assert resolve_devices() == jax.local_devices()
