"""Quick throughput of the Monte Carlo kernel (issue 5/9): ns per realization-step.

The paper's case (15 s at dt = 1/800 s, 14-state ONERA system, u_eta = 0) with the
exact periodic discretization lifted into K-step blocks, timed after compilation
(median of a few calls, ``block_until_ready``); compile time on its own. Also the
u_eta != 0 RK4 path at one batch size, as the solver runs it (closed-form dof mass,
``statespace.MassResolvent``), and with ``--rk4-solve`` the per-stage solve beside it.
Usage:

    python benchmarks/bench_mc_quick.py [--batches 1 64 1024] [--K 10] [--rk4-solve] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import time

import jax
import jax.numpy as jnp
import numpy as np

import jaxblade  # noqa: F401  (float64)
from jaxblade.mc import driver as mc
from jaxblade.integrate.discretize import discretize_periodic, steps_per_cycle
from jaxblade.integrate.lifted import lifted_blocks
from jaxblade.params import Case, Gust
from jaxblade.systems.onera import onera_system, with_mass_resolvent
from jaxblade.structure.calibrate import default_blade


def _time(f, reps):
    f()  # compile / warm
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        jax.block_until_ready(f())
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--batches", type=int, nargs="+", default=[1, 64, 1024])
    ap.add_argument("--K", type=int, default=None, help="block length (default: montecarlo's choice)")
    ap.add_argument("--duration", type=float, default=15.0)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--rk4-batch", type=int, default=64, help="batch for the u_eta RK4 figure (0: skip)")
    ap.add_argument("--rk4-solve", action="store_true",
                    help="also time the u_eta RK4 path with the per-stage dof-mass solve (the fallback)")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)

    case = Case(blade=default_blade())
    dt = 1.0 / 800.0
    P = steps_per_cycle(case.flow, dt)
    n_cycles = int(round(a.duration / (P * dt)))
    steps = n_cycles * P
    system = onera_system(case)
    pm = jax.jit(discretize_periodic, static_argnums=(3,))(system, case.flow, dt, P)
    K = a.K or mc._block_length(P)
    G = jax.jit(lifted_blocks, static_argnums=(2,))(pm, system.outputs, K)
    f_a = case.gust.bin_centres_hz()
    k_idx, N = mc._periodic_grid(f_a, dt, "alpha_G")
    amps = jnp.full(f_a.shape, math.sqrt(2.0 * case.gust.alpha_psd * case.gust.bin_width_hz))
    key = jax.random.PRNGKey(0)
    rows = []
    c_settle = jnp.asarray(28, jnp.int32)
    fn = mc._lane_kernel(k_idx, N, K, system.layout.n, n_cycles, 4)
    args = (G, amps, jnp.asarray(0.0), key, c_settle)
    for B in a.batches:
        # the solver's kernel: B realizations in 128-lane batches over every local device
        # (a partial batch is padded: timed per padded lane)
        B = -(-B // mc.LANES) * mc.LANES
        call = lambda: mc._sums_by_lane(fn, args, 0, B, n_cycles - 28, jax.local_devices())  # noqa: E731
        t0 = time.perf_counter()
        jax.block_until_ready(call())
        first = time.perf_counter() - t0
        t = _time(call, a.reps)
        ns = t / (B * steps) * 1e9
        rows.append(dict(method="exact-lifted", K=K, batch=B, seconds=t, first_call_s=first,
                         ns_per_realization_step=ns, realizations_per_s=B / t))
        print(f"exact-lifted K={K:3d} B={B:6d}: {t:8.4f} s  {ns:8.2f} ns/realization-step "
              f"(first call {first:.2f} s)", flush=True)
    if a.rk4_batch:
        B = a.rk4_batch
        gust = Gust(u_eta_rms_ratio=0.02)
        c2 = Case(blade=case.blade, gust=gust)
        f_u = (np.arange(gust.u_eta_bins) + 0.5) * (gust.u_eta_band_hz / gust.u_eta_bins)
        ku, Nu = mc._periodic_grid(f_u, dt / 2, "u_eta")
        k2, N2 = mc._periodic_grid(f_a, dt / 2, "alpha_G")
        amps_u = jnp.where(jnp.asarray(f_u) <= 40.0, math.sqrt(2 * (0.02 * 23.0) ** 2 / 40.0 * 0.8), 0.0)
        B = -(-B // mc.LANES) * mc.LANES  # whole lane batches
        fu = jnp.asarray(f_u)
        variants = [("rk4-u_eta", with_mass_resolvent(system))]
        if a.rk4_solve:
            variants.append(("rk4-u_eta-solve", system))
        fr = mc._rk4_lane_kernel(k2, N2, ku, Nu, P, n_cycles, dt)
        for name, sysv in variants:
            args_u = (sysv, c2.flow, amps, amps_u, fu, key, c_settle)
            call = lambda: mc._sums_by_lane(fr, args_u, 0, B, n_cycles - 28,  # noqa: E731
                                            jax.local_devices())
            t = _time(call, a.reps)
            ns = t / (B * steps) * 1e9
            rows.append(dict(method=name, batch=B, seconds=t, ns_per_realization_step=ns))
            print(f"{name:17s} B={B:6d}: {t:8.4f} s  {ns:8.2f} ns/realization-step", flush=True)
    out = dict(machine=dict(platform=platform.platform(), processor=platform.processor(),
                            devices=[str(d) for d in jax.devices()], jax=jax.__version__),
               steps=steps, rows=rows)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)
    return out


if __name__ == "__main__":
    main()
