"""JAX's process-wide settings that the package needs, applied once when any module of
ours that uses JAX is imported (each of them imports this module first, directly or
through :mod:`jaxblade.checks` / :mod:`jaxblade.params`; tests/test_imports.py checks it).

Float64 (``jax_enable_x64``) is switched on for the whole process: the physics needs
it (the exact variances' Floquet sums lose their digits in float32). It is not scoped:
arrays made under one setting and used under another change dtype mid-computation.
A caller's own JAX code in the same process therefore also runs in float64 after
``import jaxblade`` has loaded any computing part of the package.

The CPU backend's async dispatch is switched off: with it, a host read of a result
(np.asarray) can wait forever on a buffer that never becomes ready (jax-ml/jax#25861,
seen here in eager lax.scan calls), and on 2 cores it buys nothing.

XLA's CPU concurrency-optimized scheduler is switched off (``XLA_FLAGS``, read when the
CPU backend starts, so it applies where no JAX computation ran before the import): with
it, the classical-exact harmonic-balance program (a pivoted solve beside an SVD per bin)
at 10 or 11 bins of examples/uav_wing.toml stopped with every thread idle and never
returned, in most runs but not all (a race; jaxlib 0.10.2, 2 cores): `jaxblade variance
--case examples/uav_wing.toml --bins 200` waited forever, three times of three. Off, the
same program returned every time (12 of 12), in seconds. An ``XLA_FLAGS`` of your own
that names the flag is kept.

XLA's newer CPU fusion emitters are switched off (``xla_cpu_use_fusion_emitters``): the
classic emitter compiles the package's large programs about a quarter faster (the paper
case's classical and ONERA exact variance programs, 4.0 and 2.4 s against 3.6 and 1.6 s on
2 cores; tests/periodic/test_timefreq.py with test_classical_stages.py, 270 against 204 s
of CPU) and runs them as fast (benchmarks/results/compare_trees_fusion_emitters.json).
Results differ from the newer emitters' in the last bits: of benchmarks/equality.py's
1702 quantities, 1272 are bit-identical and 424 within 1e-12 relative. The other 6: the
Magnus-4 classical-exact covariances w-wdot and phi-phidot (2e-11 relative to their own
peak, 7e-13 to the bound sqrt(var_w var_wdot) they sit under) and rate variances (1.0e-12
and 1.7e-12), and the time-frequency settling-error estimates (8e-8 relative to an
estimate of 1e-8, itself a difference of near-equal variances: 8e-16 absolute). An
``XLA_FLAGS`` of your own that names it is kept.
"""

import os

#: XLA flags the package sets unless ``XLA_FLAGS`` already names them (see above)
XLA_CPU_FLAGS = {"xla_cpu_enable_concurrency_optimized_scheduler": "false",
                 "xla_cpu_use_fusion_emitters": "false"}


def with_package_flags(flags: str) -> str:
    """``flags`` (an XLA_FLAGS string) with each of :data:`XLA_CPU_FLAGS` appended that it
    does not name."""
    extra = [f"--{k}={v}" for k, v in XLA_CPU_FLAGS.items() if k not in flags]
    return " ".join([flags.strip(), *extra]).strip()


os.environ["XLA_FLAGS"] = with_package_flags(os.environ.get("XLA_FLAGS", ""))

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_cpu_enable_async_dispatch", False)
