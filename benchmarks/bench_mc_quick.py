"""Quick throughput of the Monte Carlo kernel (issue 5/9): ns per realization-step.

The paper's case (15 s at dt = 1/800 s, 14-state ONERA system, u_eta = 0) run by the
solver's kernel (``jaxblade.mc.kernel``: the plan, then ``step`` over lane batches on
every local device), timed after compilation (median of a few calls,
``block_until_ready``); compile time on its own. The exact periodic discretization
is lifted into K-step blocks (default: the kernel's choice; ``--K`` another). Also
the u_eta != 0 RK4 path at one batch size, as the solver runs it (closed-form dof
mass, ``systems.resolvent.MassResolvent``), and with ``--rk4-solve`` the per-stage
solve beside it. Usage:

    python benchmarks/bench_mc_quick.py [--batches 1 64 1024] [--K 10] [--duration 15] [--rk4-solve] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from dataclasses import replace

import jax
import numpy as np

import jaxblade  # noqa: F401  (float64)
from jaxblade.integrate.discretize import discretize_periodic
from jaxblade.integrate.lifted import lifted_blocks
from jaxblade.mc.kernel import LANES, init, make_plan, run_grid, step
from jaxblade.params import Case, Gust
from jaxblade.structure.calibrate import default_blade
from jaxblade.systems.build import onera_system

SETTLE_CYCLES = 28  # the paper's case's default transient (from its Floquet rate)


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
    ap.add_argument("--K", type=int, default=None, help="block length (default: the kernel's choice)")
    ap.add_argument("--duration", type=float, default=15.0)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--rk4-batch", type=int, default=64, help="batch for the u_eta RK4 figure (0: skip)")
    ap.add_argument("--rk4-solve", action="store_true",
                    help="also time the u_eta RK4 path with the per-stage dof-mass solve (the fallback)")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)

    case = Case(blade=default_blade())
    dt = 1.0 / 800.0
    grid = run_grid(case, dt, a.duration)
    settle = SETTLE_CYCLES * grid.T if grid.n_cycles > SETTLE_CYCLES else 0.0
    plan, _ = make_plan(case, grid, seed=0, settle_time=settle)
    if a.K is not None and a.K != plan.K:
        system = onera_system(case)
        pm = jax.jit(discretize_periodic, static_argnums=(2, 3))(system, case.flow, dt, grid.P)
        plan = replace(plan, G=jax.jit(lifted_blocks, static_argnums=(2,))(pm, system.outputs, a.K), K=a.K)
    steps = grid.n_cycles * grid.P
    devs = jax.local_devices()
    rows = []
    for B in a.batches:
        # B realizations in 128-lane batches over every local device (a partial batch
        # is padded: timed per padded lane)
        B = -(-B // LANES) * LANES
        call = lambda: step(plan, init(plan), 0, B, devs).sums["m"]  # noqa: E731
        t0 = time.perf_counter()
        call()
        first = time.perf_counter() - t0
        t = _time(call, a.reps)
        ns = t / (B * steps) * 1e9
        rows.append(dict(method="exact-lifted", K=plan.K, batch=B, seconds=t, first_call_s=first,
                         ns_per_realization_step=ns, realizations_per_s=B / t))
        print(f"exact-lifted K={plan.K:3d} B={B:6d}: {t:8.4f} s  {ns:8.2f} ns/realization-step "
              f"(first call {first:.2f} s)", flush=True)
    if a.rk4_batch:
        B = -(-a.rk4_batch // LANES) * LANES  # whole lane batches
        c2 = Case(blade=case.blade, gust=Gust(u_eta_rms_ratio=0.02))
        plan_u, _ = make_plan(c2, run_grid(c2, dt, a.duration), seed=0, settle_time=settle)
        variants = [("rk4-u_eta", plan_u)]
        if a.rk4_solve:
            variants.append(("rk4-u_eta-solve", replace(plan_u, system=replace(plan_u.system, resolvent=None))))
        for name, pl in variants:
            call = lambda: step(pl, init(pl), 0, B, devs).sums["m"]  # noqa: E731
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
