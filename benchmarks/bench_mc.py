"""Monte Carlo throughput of the paper's direct time-domain case, against baselines.

The paper's case: the 14-state ONERA system (3 flap + 2 torsion modes, NN = 4),
u0 = 23 m/s, mu = 0.1, Omega = 8 Hz, alpha_G flat 0.0027 deg^2/Hz on 0-40 Hz, 15 s
at dt = 1/800 s (120 cycles, 12,000 steps), float64, u_eta = 0. Measured:

1. the machine (CPU, cores, load, versions, XLA flags) and its float64 GEMM rate
   (NumPy and JAX), for the roofline ratio;
2. the solver ``jaxblade.mc.driver.onera_mc_variance`` at 1, 64, 1024 and 16,384
   realizations, each in a fresh subprocess (peak RSS from getrusage): the warm
   time, ns per realization-step, realizations per second, the compile time
   (first call minus the warm time of the same work) on its own; and the
   superposition method ``jaxblade.mc.superposed.superposed_variance`` (the same
   estimate from 2M + 1 deterministic runs) beside it;
3. the baselines of ``benchmarks/baselines.py`` on the same realizations (SciPy
   solve_ivp on a few, NumPy batched RK4, a plain lax.scan RK4, diffrax Tsit5 +
   vmap if installed), their ns per realization-step and ratios to the solver, and
   the variances they give beside the solver's;
4. floating-point work per step of each method and the measured rate against the
   GEMM rate (roofline ratio);
5. the exact periodic steady-state variance (``jaxblade.periodic.exact``; a composition of
   ``jaxblade.periodic`` where the ONERA exact method is not in the tree yet), its
   time, and the Monte Carlo run that reaches a 1 % standard error on the peak flap
   variance (from the measured standard error, which falls as 1/sqrt(N));
6. what bounds the kernel: variants timed (GEMMs alone, + statistics, + the input
   table, one realization = the per-block overhead);
7. how the cost grows with realizations, duration, mode counts (up to 10 + 10) and
   NN (up to 20); and the random parametric case (u_eta != 0, RK4 with
   per-realization coefficients).

Results: ``benchmarks/results/bench_mc.json`` (``--quick``: ``bench_mc_quick.json``);
plots by ``benchmarks/plot_bench.py``. Usage:

    python benchmarks/bench_mc.py [--quick] [--out FILE] [--skip-baselines]

Timings are wall clock after compilation around ``block_until_ready`` (best of a
few repeats for the short ones); on a machine shared with other work they are noisy:
the load average before and after is recorded.
"""

from __future__ import annotations

import argparse
import datetime
import hashlib
import json
import math
import os
import platform
import resource
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
ROOT = os.path.dirname(HERE)

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import jaxblade  # noqa: E402,F401  (float64)
from jaxblade.params import Case, Gust, Sizes  # noqa: E402
from jaxblade.structure.calibrate import default_blade  # noqa: E402

DT = 1.0 / 800.0


# ------------------------------------------------------------------ helpers


def machine() -> dict:
    cpu = "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    import scipy

    try:
        affinity = len(os.sched_getaffinity(0))
    except AttributeError:
        affinity = os.cpu_count()
    return dict(cpu=cpu, logical_cores=os.cpu_count(), cores_available=affinity, platform=platform.platform(),
                python=platform.python_version(), jax=jax.__version__, numpy=np.__version__, scipy=scipy.__version__,
                xla_flags=os.environ.get("XLA_FLAGS", ""), jax_devices=[str(d) for d in jax.devices()],
                load_average=os.getloadavg(), date_utc=datetime.datetime.now(datetime.timezone.utc).isoformat())


def best_time(fn, repeat=3):
    """(first call s, best warm s) with block_until_ready."""
    t = time.perf_counter()
    jax.block_until_ready(fn())
    first = time.perf_counter() - t
    best = math.inf
    for _ in range(repeat):
        t = time.perf_counter()
        jax.block_until_ready(fn())
        best = min(best, time.perf_counter() - t)
    return first, best


def gemm_rates(n=1500, repeat=3) -> dict:
    """float64 GEMM GFLOP/s (2 n^3 flops), NumPy and jax.jit."""
    rng = np.random.default_rng(0)
    a, b = rng.standard_normal((n, n)), rng.standard_normal((n, n))
    best = math.inf
    a @ b
    for _ in range(repeat):
        t = time.perf_counter()
        a @ b
        best = min(best, time.perf_counter() - t)
    ja, jb = jnp.asarray(a), jnp.asarray(b)
    f = jax.jit(jnp.matmul)
    _, bj = best_time(lambda: f(ja, jb), repeat)
    return dict(n=n, numpy_gflops=2 * n**3 / best / 1e9, jax_gflops=2 * n**3 / bj / 1e9)


def paper_case(n_flap=3, n_torsion=2, n_elements=4, u_eta=0.0, zeta=0.0) -> Case:
    from dataclasses import replace

    sizes = Sizes(n_flap=n_flap, n_torsion=n_torsion, n_elements=n_elements)
    blade = replace(default_blade(sizes=sizes), zeta=zeta)
    return Case(blade=blade, sizes=sizes, gust=Gust(u_eta_rms_ratio=u_eta))


def ns_per(seconds, realizations, steps):
    return seconds / (realizations * steps) * 1e9


# ------------------------------------------------------------------ worker (fresh process per size)


def worker(a) -> dict:
    """One size in this process: the solver (and the superposition method) timed; peak RSS."""
    from jaxblade.mc.driver import DEFAULT_CHUNK, onera_mc_variance

    case = paper_case(a.n_flap, a.n_torsion, a.n_elements, a.u_eta, a.zeta)
    N = a.realizations
    kw = dict(dt=a.dt, duration=a.duration)
    if a.settle_time is not None:
        kw["settle_time"] = a.settle_time
    warm_n = min(N, DEFAULT_CHUNK)  # the same chunk shape: the same compiled kernel
    t = time.perf_counter()
    r0 = onera_mc_variance(case, realizations=warm_n, seed=a.seed, **kw)
    first = time.perf_counter() - t
    kern = _KernelClock()
    with kern:
        t = time.perf_counter()
        r = onera_mc_variance(case, realizations=N, seed=a.seed, **kw)
        warm = time.perf_counter() - t
    steps = r.info["cycles"] * r.info["steps_per_cycle"]
    kernel_s = kern.seconds if kern.calls else float("nan")
    digest = hashlib.sha256(np.concatenate([r.var_w, r.var_phi, r.stderr_var_w if r.stderr_var_w is not None
                                            else np.zeros(0)]).tobytes()).hexdigest()
    out = dict(kernel=dict(calls=kern.calls, what=kern.what), kernel_s=kernel_s, setup_s=warm - kernel_s,
               kernel_ns_per_realization_step=ns_per(kernel_s, N, steps), realizations=N, steps=steps,
               first_call_s=first, warm_s=warm, devices=len(jax.local_devices()), result_sha256=digest,
               compile_s=max(first - warm * warm_n / N, 0.0), ns_per_realization_step=ns_per(warm, N, steps),
               realizations_per_s=N / warm, settle_cycles=r.info["settle_cycles"], n_state=2 * (a.n_flap + a.n_torsion)
               + a.n_elements, method=r.method)
    i = int(np.argmax(r.var_w))
    out.update(peak_var_w_m2=float(r.var_w[i]), peak_w_psi_over_pi=float(r.psi_over_pi[i]),
               peak_sigma_w_tip_in=float(r.to_json()["peak_sigma_w_tip_in"]),
               peak_rel_stderr_var_w=(float(r.stderr_var_w[i] / r.var_w[i]) if r.stderr_var_w is not None else None),
               mean_var_w_m2=float(np.mean(r.var_w)), mean_var_phi_rad2=float(np.mean(r.var_phi)))
    if a.save_curves:
        out["curves"] = dict(psi_over_pi=r.psi_over_pi.tolist(), var_w=r.var_w.tolist(), var_phi=r.var_phi.tolist(),
                             stderr_var_w=None if r.stderr_var_w is None else r.stderr_var_w.tolist())
    del r0
    if a.superposed and a.u_eta == 0.0:
        from jaxblade.mc.superposed import superposed_variance

        skw = dict(kw, settle_time=r.info["settle_time_s"])
        t = time.perf_counter()
        superposed_variance(case, realizations=N, seed=a.seed, **skw)  # compiles for this size
        s_first = time.perf_counter() - t
        t = time.perf_counter()
        rs = superposed_variance(case, realizations=N, seed=a.seed, **skw)
        s_warm = time.perf_counter() - t
        out["superposed"] = dict(first_call_s=s_first, warm_s=s_warm, ns_per_realization_step=ns_per(s_warm, N, steps),
                                 groups=rs.info["groups"],
                                 max_rel_diff_var_w_vs_solver=float(np.max(np.abs(rs.var_w - r.var_w))
                                                                    / np.max(r.var_w)),
                                 max_rel_diff_var_phi_vs_solver=float(np.max(np.abs(rs.var_phi - r.var_phi))
                                                                      / np.max(r.var_phi)),
                                 median_stderr_ratio_w=(float(np.median(rs.stderr_var_w / r.stderr_var_w))
                                                        if rs.stderr_var_w is not None and r.stderr_var_w is not None
                                                        else None))
    ru = resource.getrusage(resource.RUSAGE_SELF)
    out["peak_rss_mib"] = ru.ru_maxrss / 1024.0  # Linux: KiB
    try:
        ms = jax.devices()[0].memory_stats()
        out["xla_memory_stats"] = {k: int(v) for k, v in (ms or {}).items() if "peak" in k or "limit" in k}
    except Exception:  # noqa: BLE001 - CPU backends may not report
        out["xla_memory_stats"] = None
    return out


class _KernelClock:
    """Wall time spent inside the solver's kernel during one run: every
    ``jaxblade.mc.kernel.step`` the driver calls (the lane batches on every device,
    lifted maps for u_eta = 0 or RK4 for u_eta != 0, the gather and the host-side
    sums), wrapped for the duration of a ``with`` block. The rest of the call
    (validation, assembly, step maps, Floquet check) is the setup."""

    def __enter__(self):
        from jaxblade.mc import driver

        self.mod, self.seconds, self.calls, self.what = driver, 0.0, 0, ["jaxblade.mc.kernel.step"]
        self.saved = driver.step

        def timed(*args, **kw):
            t = time.perf_counter()
            out = self.saved(*args, **kw)  # host NumPy sums: ready on return
            self.seconds += time.perf_counter() - t
            self.calls += 1
            return out

        driver.step = timed
        return self

    def __exit__(self, *exc):
        self.mod.step = self.saved
        return False


def run_worker(args: list[str], timeout=240, devices=1) -> dict:
    cmd = [sys.executable, os.path.abspath(__file__), "--worker", *args]
    # OpenBLAS's thread pool deadlocked (futex) twice in np.linalg.eigvals (the
    # Floquet check) after XLA work in these fresh processes; the workers' NumPy work
    # is small (eigenvalues of 14x14, the host sums), so one BLAS thread.
    # devices: JAX CPU devices in the worker (the solver spreads its lane batches)
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", JAX_NUM_CPU_DEVICES=str(devices))
    t = time.perf_counter()
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=ROOT, env=env)
    except subprocess.TimeoutExpired:
        return dict(error=f"worker timed out after {timeout} s", args=args)
    if p.returncode != 0:
        return dict(error=p.stderr.strip().splitlines()[-1] if p.stderr.strip() else f"exit {p.returncode}",
                    args=args)
    d = json.loads(p.stdout.strip().splitlines()[-1])
    d["process_wall_s"] = time.perf_counter() - t
    return d


# ------------------------------------------------------------------ sections


def solver_sizes(sizes, duration, superposed=True, devices=(1,)) -> list:
    """The solver at each size, in a fresh process per (size, device count)."""
    rows = []
    for N in sizes:
        for nd in devices:
            last = nd == devices[-1]
            d = run_worker(["--realizations", str(N), "--duration", str(duration)]
                           + (["--superposed"] if superposed and nd == 1 else [])
                           + (["--save-curves"] if N == max(sizes) and nd == 1 else []), devices=nd, timeout=420)
            d["devices_asked"] = nd
            rows.append(d)
            if "error" in d:
                print(f"  N = {N}, {nd} device(s): {d['error']}")
                continue
            print(f"  N = {N:>6}, {nd} dev: {d['ns_per_realization_step']:8.2f} ns/rs  {d['realizations_per_s']:10.1f} "
                  f"real/s  compile {d['compile_s']:6.2f} s  peak RSS {d['peak_rss_mib']:7.1f} MiB"
                  + f"  (kernel {d['kernel_ns_per_realization_step']:8.2f}; setup + host {d['setup_s']:.3f} s)"
                  + (f"   superposed {d['superposed']['ns_per_realization_step']:8.3f} ns/rs" if "superposed" in d
                     else ""), flush=True)
            if last and len(devices) > 1:
                same = {r["result_sha256"] for r in rows[-len(devices):] if "result_sha256" in r}
                print(f"           same bits on {', '.join(map(str, devices))} devices: {len(same) == 1}", flush=True)
    return rows


def baselines_section(case, seed, settle, quick, solver_ns, kernel_ns=None, solver_one_ns=None) -> dict:
    import baselines as bl

    pb = bl.make_problem(case, DT)
    M = pb.f_hz.size
    out = dict(flops_per_step=bl.FLOPS(pb.n))
    P = pb.P
    # NumPy batched RK4 and plain lax.scan RK4: a batch over a few cycles, scaled
    R, nc = (256, 4) if quick else (1024, 16)
    ph = bl.phases(seed, np.arange(R), M)
    t = time.perf_counter()
    bl.numpy_rk4(pb, ph, nc, 0)
    e = time.perf_counter() - t
    out["numpy_rk4"] = dict(realizations=R, cycles=nc, s=e, ns_per_realization_step=ns_per(e, R, nc * P))
    f = bl.jax_rk4(pb, ph, nc, 0)
    first, best = best_time(f, 2)
    out["jax_rk4_scan"] = dict(realizations=R, cycles=nc, s=best, compile_s=first - best,
                               ns_per_realization_step=ns_per(best, R, nc * P))
    # SciPy solve_ivp, one realization at a time, a few realizations, scaled
    Ri, nci = (1, 2) if quick else (2, 8)
    t = time.perf_counter()
    nfev = 0
    for r in range(Ri):
        nfev += bl.scipy_solve_ivp(pb, ph[r], nci, 0)[2]
    e = time.perf_counter() - t
    out["scipy_solve_ivp"] = dict(realizations=Ri, cycles=nci, s=e, ns_per_realization_step=ns_per(e, Ri, nci * P),
                                  rhs_evaluations_per_step=nfev / (Ri * nci * P))
    if bl.have_diffrax():
        import diffrax

        Rd, ncd = (16, 2) if quick else (64, 8)
        g = bl.diffrax_tsit5(pb, ph[:Rd], ncd, 0)
        first, best = best_time(g, 1)
        out["diffrax_tsit5_vmap"] = dict(realizations=Rd, cycles=ncd, s=best, compile_s=first - best,
                                         ns_per_realization_step=ns_per(best, Rd, ncd * P), version=diffrax.__version__)
    else:
        out["diffrax_tsit5_vmap"] = dict(skipped="diffrax not installed (pip install 'jaxblade[bench]')")
    # the same realizations' variance: the solver's (lifted, FOH input) vs RK4
    # (continuous input at the half-steps), full length, with the solver's transient
    if not quick:
        from jaxblade.mc.driver import onera_mc_variance

        Rv = 256
        ph = bl.phases(seed, np.arange(Rv), M)
        n_cycles = int(round(15.0 / (P * DT)))
        s1r, s2r = bl.jax_rk4(pb, ph, n_cycles, settle)()
        rv = onera_mc_variance(case, realizations=Rv, seed=seed, dt=DT, duration=15.0, settle_time=settle * P * DT)
        N = Rv * (n_cycles - settle)
        vr = np.asarray(s2r) / N - (np.asarray(s1r) / N) ** 2
        vf = np.stack([rv.var_w, rv.var_phi], axis=1)
        out["same_realizations_variance"] = dict(
            realizations=Rv, rk4_vs_lifted_peak_var_w_rel=float(vr[:, 0].max() / vf[:, 0].max() - 1),
            rk4_vs_lifted_max_rel_var_w=float(np.max(np.abs(vr[:, 0] - vf[:, 0])) / vf[:, 0].max()),
            rk4_vs_lifted_max_rel_var_phi=float(np.max(np.abs(vr[:, 1] - vf[:, 1])) / vf[:, 1].max()))
    for k in ("numpy_rk4", "jax_rk4_scan", "scipy_solve_ivp", "diffrax_tsit5_vmap"):
        v = out[k]
        if "ns_per_realization_step" in v:
            v["ratio_to_solver"] = v["ns_per_realization_step"] / solver_ns
            v["ratio_to_solver_kernel"] = (v["ns_per_realization_step"] / kernel_ns) if kernel_ns else None
            v["ratio_to_solver_one_device"] = (v["ns_per_realization_step"] / solver_one_ns) if solver_one_ns else None
            print(f"  {k:<20} {v['ns_per_realization_step']:12.1f} ns/rs   x{v['ratio_to_solver']:10.1f} the solver's "
                  f"whole call" + (f", x{v['ratio_to_solver_kernel']:10.1f} its kernel" if kernel_ns else ""),
                  flush=True)
    return out


def exact_section(case) -> dict:
    """Time of the exact periodic steady-state variance (warm, and with compile)."""
    from jaxblade.periodic import exact

    fn = getattr(exact, "onera_exact_variance", None)
    if fn is not None:
        t = time.perf_counter()
        r = fn(case)
        first = time.perf_counter() - t
        t = time.perf_counter()
        r = fn(case)
        warm = time.perf_counter() - t
        src = "jaxblade.periodic.exact.onera_exact_variance"
        var_w = np.asarray(r.var_w)
    else:
        # the same method from public pieces: per gust bin, p periodic with
        # pdot = (A - i w) p + B (jaxblade.periodic), y = C p e^{iwt}, var = sum G df |y|^2
        from jaxblade.aero.stream import pulsating_stream
        from jaxblade.periodic.steady import periodic_steady_state
        from jaxblade.systems.build import onera_system

        g = case.gust
        w_i = jnp.asarray(2 * np.pi * g.bin_centres_hz())
        T = 2 * np.pi / float(case.flow.omega)
        n_az = 100

        @jax.jit
        def curves(case):
            system = onera_system(case)

            def A_fn(t):
                return system.AB(*pulsating_stream(case.flow, t))[0]

            def one(w):
                def b_fn(t):
                    return system.AB(*pulsating_stream(case.flow, t))[1].astype(complex)

                ss = periodic_steady_state(A_fn, b_fn, w, T, 2 * n_az, n_out=n_az, t0=0.0, method="magnus4",
                                           multipliers=False)
                ts = T * jnp.arange(n_az) / n_az
                return (ss.p @ system.outputs.T.astype(complex)) * jnp.exp(1j * w * ts)[:, None]

            y = jax.vmap(one)(w_i)
            return jnp.einsum("i,itk->tk", case.gust.alpha_psd * g.bin_width_hz * jnp.ones(g.n_bins),
                              jnp.abs(y) ** 2)

        first, warm = best_time(lambda: curves(case), 2)
        var_w = np.asarray(curves(case))[:, 0]
        src = "composed from jaxblade.periodic.steady.periodic_steady_state (magnus4, 200 steps/period, 40 bins)"
    i = int(np.argmax(var_w))
    return dict(source=src, first_call_s=first, warm_s=warm, peak_var_w_m2=float(var_w[i]),
                peak_w_psi_over_pi=float(2 * i / var_w.size), var_w_m2=[float(v) for v in var_w])


def bounds_section(case, settle, N=1024, quick=False) -> dict:
    """Variants of the lifted kernel on the same chunk: what the time goes to."""
    from jaxblade.mc.kernel import gust_table, make_plan, run_grid

    # the solver's plan: its block length (10 steps at P = 100), its gust table
    grid = run_grid(case, DT, 15.0 if not quick else 3.75)
    plan, _ = make_plan(case, grid, seed=0, settle_time=min(settle, 2 if quick else settle) * grid.T)
    K, P, n, p = plan.K, plan.P, plan.n, plan.n_table
    nb = P // K
    steps = grid.n_cycles * P

    def make(mode):
        @jax.jit
        def f(plan, r):
            C = r.shape[0]
            u = gust_table(plan, r) if mode != "gemm_const_input" else jnp.ones((p + K + 1, C))

            def block(carry, jb):
                zp, a1, a2 = carry
                b, j0 = jb
                ub = jax.lax.dynamic_slice_in_dim(u, j0, K + 1, axis=0)
                # the whole product stays live (carried), so that XLA cannot drop the
                # output rows of the GEMM in the variants without statistics
                z = plan.G[b] @ jnp.concatenate([zp[4 * K:], ub], axis=0)
                if mode == "full":
                    y = z[: 4 * K]
                    a1, a2 = a1.at[b].add(y), a2.at[b].add(y * y)
                return (z, a1, a2), None

            def cycle(carry, c):
                j0 = jnp.mod(c * P + jnp.arange(nb) * K, p)
                return jax.lax.scan(block, carry, (jnp.arange(nb), j0))[0], None

            shp = (nb, 4 * K, C) if mode == "full" else (1,)
            carry, _ = jax.lax.scan(cycle, (jnp.zeros((4 * K + n, C)), jnp.zeros(shp), jnp.zeros(shp)),
                                    jnp.arange(plan.n_cycles))
            return carry

        return f

    out = dict(block=K, realizations=N)
    r = jnp.arange(N, dtype=jnp.uint32)
    for mode in ("gemm_const_input", "gemm_table", "full"):
        f = make(mode)
        _, best = best_time(lambda: f(plan, r), 2)
        out[mode + "_ns"] = ns_per(best, N, steps)
    tab = jax.jit(gust_table)
    _, best = best_time(lambda: tab(plan, r), 3)
    out["table_ns"] = ns_per(best, N, steps)
    f = make("gemm_const_input")
    r1 = jnp.arange(1, dtype=jnp.uint32)
    _, best = best_time(lambda: f(plan, r1), 3)
    out["one_realization_us_per_block"] = best / (steps / K) * 1e6
    flops = 2 * (4 * K + n) * (n + K + 1) / K
    out["gemm_flops_per_step"] = flops
    out["gemm_gflops"] = flops / out["gemm_table_ns"]
    print("  bounds: " + ", ".join(f"{k} {v:.3g}" for k, v in out.items() if isinstance(v, float)), flush=True)
    return out


def scaling_section(quick) -> dict:
    """ns per realization-step of the solver against duration, modes, NN (fresh
    processes; a fixed 0.25 s transient so that short runs and lightly damped
    high modes still count cycles: this measures cost, not accuracy)."""
    N = 64 if quick else 256
    dur = 1.875 if quick else 3.75
    out = dict(realizations=N, duration_s=dur, durations=[], modes=[], elements=[])
    for d in ([0.625, 1.25] if quick else [3.75, 15.0]):
        r = run_worker(["--realizations", str(N), "--duration", str(d), "--settle-time", "0.25"])
        out["durations"].append(dict(duration_s=d, **r))
    # dt must resolve the highest mode (jaxblade.checks): 1/800 s for 3 flap modes,
    # 1/1600 s for 5, 1/6400 s for 10 (10th flap mode about 2.5 kHz); the cost per
    # realization-step is what is compared. 2 % structural damping in every mode row:
    # with none, the ONERA model leaves high flap modes undamped and 10 + 10 is
    # unstable (Floquet |rho| = 1.16, refused); damping does not change the cost
    out["modes_zeta"] = 0.02
    for nf, nt, dt in [(3, 2, 1 / 800), (5, 5, 1 / 1600), (10, 10, 1 / 6400)]:
        r = run_worker(["--realizations", str(N), "--duration", str(dur if dt == DT else 1.25), "--settle-time",
                        "0.25", "--n-flap", str(nf), "--n-torsion", str(nt), "--dt", repr(dt), "--zeta", "0.02"],
                       timeout=600)
        out["modes"].append(dict(n_flap=nf, n_torsion=nt, dt_s=dt, **r))
    for NN in ([4, 10] if quick else [4, 10, 20]):
        r = run_worker(["--realizations", str(N), "--duration", str(dur), "--settle-time", "0.25",
                        "--n-elements", str(NN)])
        out["elements"].append(dict(n_elements=NN, **r))
    for k in ("durations", "modes", "elements"):
        for row in out[k]:
            tag = {kk: row[kk] for kk in ("duration_s", "n_flap", "n_torsion", "n_elements") if kk in row}
            print(f"  {k:<9} {tag}: " + (f"{row['ns_per_realization_step']:.2f} ns/rs, n = {row['n_state']}, "
                                         f"warm {row['warm_s']:.3g} s" if "error" not in row else row["error"]),
                  flush=True)
    return out


def sharding_summary(rows, devs) -> dict:
    """The solver on 1 device and on one device per core (JAX_NUM_CPU_DEVICES): the
    speed-up and whether the result bits (a hash of var_w, var_phi, stderr) agree."""
    out = []
    for N in sorted({r["realizations"] for r in rows if "error" not in r}):
        by = {r["devices"]: r for r in rows if "error" not in r and r["realizations"] == N}
        if len(by) < 2:
            continue
        lo, hi = by[min(by)], by[max(by)]
        out.append(dict(realizations=N, devices=[min(by), max(by)], ns_one=lo["ns_per_realization_step"],
                        ns_all=hi["ns_per_realization_step"],
                        speedup=lo["ns_per_realization_step"] / hi["ns_per_realization_step"],
                        identical=lo["result_sha256"] == hi["result_sha256"]))
    print("sharding: " + "; ".join(f"N = {d['realizations']}: x{d['speedup']:.2f} on {d['devices'][1]} devices, "
                                   f"identical bits {d['identical']}" for d in out), flush=True)
    return dict(rows=out, how="JAX_NUM_CPU_DEVICES=<cores>: one XLA CPU device per core; the solver spreads "
                              "its 128-lane batches over jax.local_devices()")


def parametric_section(quick) -> dict:
    """u_eta != 0 (0.2 mu u0 rms): RK4 with per-realization coefficients."""
    rows = []
    for N in ([16] if quick else [16, 256, 1024]):
        r = run_worker(["--realizations", str(N), "--duration", "1.875" if quick else "3.75", "--settle-time", "0.25",
                        "--u-eta", "0.02"])
        rows.append(r)
        print(f"  u_eta: N = {N}: " + (f"{r['ns_per_realization_step']:.1f} ns/rs" if "error" not in r
                                       else r["error"]), flush=True)
    return dict(u_eta_rms_ratio=0.02, rows=rows)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes (under about a minute of timing)")
    ap.add_argument("--out", default=None)
    ap.add_argument("--skip-baselines", action="store_true")
    ap.add_argument("--seed", type=int, default=0)
    # worker options (one size in a fresh process)
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--realizations", type=int, default=64, help=argparse.SUPPRESS)
    ap.add_argument("--duration", type=float, default=15.0, help=argparse.SUPPRESS)
    ap.add_argument("--settle-time", type=float, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--n-flap", type=int, default=3, help=argparse.SUPPRESS)
    ap.add_argument("--n-torsion", type=int, default=2, help=argparse.SUPPRESS)
    ap.add_argument("--n-elements", type=int, default=4, help=argparse.SUPPRESS)
    ap.add_argument("--u-eta", type=float, default=0.0, help=argparse.SUPPRESS)
    ap.add_argument("--zeta", type=float, default=0.0, help=argparse.SUPPRESS)
    ap.add_argument("--dt", type=float, default=DT, help=argparse.SUPPRESS)
    ap.add_argument("--superposed", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--save-curves", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.worker:
        print(json.dumps(worker(a)))
        return 0

    out_path = a.out or os.path.join(HERE, "results", "bench_mc_quick.json" if a.quick else "bench_mc.json")
    t_start = time.perf_counter()
    res = dict(case="paper: 14-state ONERA, u0 23 m/s, mu 0.1, Omega 8 Hz, 0.0027 deg^2/Hz on 0-40 Hz, "
                    "dt 1/800 s, float64", quick=a.quick, machine=machine())
    print(f"machine: {res['machine']['cpu']}, {res['machine']['cores_available']} cores, jax {jax.__version__}, "
          f"load {res['machine']['load_average']}", flush=True)
    res["gemm"] = gemm_rates(800 if a.quick else 1500)
    print(f"  GEMM float64: NumPy {res['gemm']['numpy_gflops']:.1f} GFLOP/s, JAX {res['gemm']['jax_gflops']:.1f} GFLOP/s",
          flush=True)
    duration = 3.75 if a.quick else 15.0
    sizes = [1, 64, 256] if a.quick else [1, 64, 1024, 16384]
    print(f"solver (jaxblade.mc.driver.onera_mc_variance), {duration} s at dt = 1/800 s:", flush=True)
    ncores = res["machine"]["cores_available"]
    devs = (1, ncores) if ncores > 1 else (1,)
    res["solver"] = solver_sizes(sizes, duration, devices=devs)
    ok = [r for r in res["solver"] if "error" not in r]
    one = [r for r in ok if r["devices"] == 1]
    ok_all = [r for r in ok if r["devices"] == devs[-1]]
    ref = [r for r in ok_all if r["realizations"] >= (256 if a.quick else 1024)]
    ref = ref[0] if ref else (ok_all[-1] if ok_all else None)
    ref1 = [r for r in one if ref and r["realizations"] == ref["realizations"]]
    ref1 = ref1[0] if ref1 else None
    res["sharding"] = sharding_summary(res["solver"], devs)
    case = paper_case()
    settle = ref["settle_cycles"] if ref else 20
    if not a.skip_baselines and ref:
        print("baselines (same realizations):", flush=True)
        kn = ref.get("kernel_ns_per_realization_step")
        res["baselines"] = baselines_section(case, a.seed, settle, a.quick, ref["ns_per_realization_step"],
                                             kn if kn and math.isfinite(kn) else None,
                                             ref1["ns_per_realization_step"] if ref1 else None)
    gem = max(res["gemm"]["numpy_gflops"], res["gemm"]["jax_gflops"])
    if ref:
        from baselines import FLOPS

        K_s = ref.get("kernel", {}).get("block", 10)
        fl = FLOPS(ref["n_state"], K=K_s)
        kn = ref.get("kernel_ns_per_realization_step", float("nan"))
        res["roofline"] = dict(gemm_gflops=gem, solver_block=K_s, solver_flops_per_step=fl["lifted"],
                               solver_whole_call_gflops=fl["lifted"] / ref["ns_per_realization_step"],
                               solver_whole_call_ratio=fl["lifted"] / ref["ns_per_realization_step"] / gem,
                               solver_kernel_gflops=fl["lifted"] / kn, solver_kernel_ratio=fl["lifted"] / kn / gem,
                               floor_ns_one_matvec=2 * 14 * 14 / gem, floor_ns_lifted=fl["lifted"] / gem)
        for k, v in res.get("baselines", {}).items():
            if isinstance(v, dict) and "ns_per_realization_step" in v:
                fk = dict(numpy_rk4="rk4", jax_rk4_scan="rk4", scipy_solve_ivp="solve_ivp",
                          diffrax_tsit5_vmap="rk4")[k]
                flops = fl[fk] if k != "scipy_solve_ivp" else fl["rk45_rhs"] * v["rhs_evaluations_per_step"]
                if k == "diffrax_tsit5_vmap":
                    flops = 6 * fl["rk45_rhs"]  # 6 stages, a solve and the alpha_G sum each
                v["flops_per_step"] = flops
                v["roofline_ratio"] = flops / v["ns_per_realization_step"] / gem
        rf = res["roofline"]
        print(f"  roofline (GEMM {gem:.1f} GFLOP/s): solver kernel {rf['solver_kernel_gflops']:.2f} GFLOP/s = "
              f"{100 * rf['solver_kernel_ratio']:.1f} %, whole call {100 * rf['solver_whole_call_ratio']:.1f} %"
              + f"; floor of one 14x14 matvec {rf['floor_ns_one_matvec']:.2f} ns", flush=True)
        print("exact periodic steady state:", flush=True)
        ex = exact_section(case)
        res["exact"] = ex
        big = max(ok, key=lambda r: r["realizations"])
        rel = big["peak_rel_stderr_var_w"]
        n1 = big["realizations"] * (rel / 0.01) ** 2
        best_ns = min(r["ns_per_realization_step"] for r in ok if r["realizations"] >= 64)
        ex["mc_for_1pct"] = dict(measured_realizations=big["realizations"], measured_rel_stderr_peak_var_w=rel,
                                 realizations_for_1pct=n1, seconds=n1 * big["steps"] * best_ns * 1e-9,
                                 ns_per_realization_step_used=best_ns, mc_peak_var_w_m2=big["peak_var_w_m2"])
        if "superposed" in big:
            ex["mc_for_1pct"]["seconds_superposed"] = (n1 * big["steps"] * 1e-9
                                                      * big["superposed"]["ns_per_realization_step"])
        cur = big.get("curves")
        ev = np.asarray(ex["var_w_m2"])
        if cur is not None and len(cur["var_w"]) == ev.size:
            # at the exact curve's peak azimuth (the maximum of a noisy curve is biased up)
            j = int(np.argmax(ev))
            mv, se = cur["var_w"][j], cur["stderr_var_w"][j]
            ex["mc_vs_exact"] = dict(at_exact_peak_rel=mv / ev[j] - 1, at_exact_peak_z=(mv - ev[j]) / se,
                                     cycle_mean_rel=float(np.mean(cur["var_w"]) / np.mean(ev) - 1),
                                     note="MC holds alpha_G linear between 1/800 s samples; the exact method "
                                          "takes the continuous Shinozuka sum")
        print(f"  exact: {ex['warm_s']:.3g} s warm ({ex['first_call_s']:.3g} s with compile); MC to 1 % at the peak: "
              f"{n1:.0f} realizations, {ex['mc_for_1pct']['seconds']:.3g} s at {best_ns:.3g} ns/rs; "
              + (f"MC/exact - 1 at the exact peak {ex['mc_vs_exact']['at_exact_peak_rel']:+.4f} "
                 f"(z = {ex['mc_vs_exact']['at_exact_peak_z']:+.2f}), cycle mean "
                 f"{ex['mc_vs_exact']['cycle_mean_rel']:+.4f}" if "mc_vs_exact" in ex else ""), flush=True)
        print("what bounds the kernel:", flush=True)
        from jaxblade.mc.kernel import LANES

        res["bounds"] = bounds_section(case, settle, LANES, a.quick)  # one lane batch, as the solver runs it
    if not a.quick:
        print("scaling:", flush=True)
        res["scaling"] = scaling_section(a.quick)
    print("random parametric case:", flush=True)
    res["parametric"] = parametric_section(a.quick)
    res["machine"]["load_average_end"] = os.getloadavg()
    res["total_s"] = time.perf_counter() - t_start
    os.makedirs(os.path.dirname(out_path), exist_ok=True)
    tmp = out_path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(res, f, indent=1, default=float)
    os.replace(tmp, out_path)
    print(f"wrote {out_path} ({res['total_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
