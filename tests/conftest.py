import os

os.environ.setdefault("MPLBACKEND", "Agg")

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)
jax.config.update("jax_cpu_enable_async_dispatch", False)  # jax-ml/jax#25861: CPU hangs

import atexit  # noqa: E402
import collections  # noqa: E402
import gc  # noqa: E402
import shutil  # noqa: E402
import tempfile  # noqa: E402


def _share_compiled_programs():
    """One XLA compilation cache for the whole run, empty at its start: the two xdist
    workers, the modules after a worker's ``jax.clear_caches()`` and the ``jaxblade``
    processes the tests start (they inherit JAX_COMPILATION_CACHE_DIR) load a program
    another one compiled instead of compiling it again. A hit is the same executable, so
    results are the same bits; it still counts as a backend compile in tests/compiles.py.
    The directory is removed when the run that made it ends; a JAX_COMPILATION_CACHE_DIR
    of your own is used as it is."""
    if "JAX_COMPILATION_CACHE_DIR" not in os.environ:  # the controller, or a run without xdist
        path = tempfile.mkdtemp(prefix="jaxblade-tests-xla-")
        os.environ["JAX_COMPILATION_CACHE_DIR"] = path
        atexit.register(shutil.rmtree, path, ignore_errors=True)
    jax.config.update("jax_compilation_cache_dir", os.environ["JAX_COMPILATION_CACHE_DIR"])
    # a program that compiles faster than its file is read and written is not kept
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.3)
    log = os.environ.get("JAXBLADE_TEST_CACHE_LOG")
    if log:  # the compile seconds the shared cache saved this process (its own estimate)
        saved = {"hits": 0, "saved_s": 0.0}

        def on_duration(event, secs, **kw):
            if event == "/jax/compilation_cache/compile_time_saved_sec":
                saved["hits"] += 1
                saved["saved_s"] += secs

        def write():
            with open(log, "a") as fh:
                fh.write(f"{os.environ.get('PYTEST_XDIST_WORKER', 'main')} pid={os.getpid()} "
                         f"hits={saved['hits']} saved_s={saved['saved_s']:.1f}\n")

        jax.monitoring.register_event_duration_secs_listener(on_duration)
        atexit.register(write)


_share_compiled_programs()

import pytest  # noqa: E402


def _maps_and_rss():
    try:
        with open("/proc/self/maps") as fh:
            maps = sum(1 for _ in fh)
        with open("/proc/self/status") as fh:
            rss = next(int(line.split()[1]) for line in fh if line.startswith("VmRSS"))
        return maps, rss // 1024
    except OSError:  # not Linux
        return None, None


#: memory maps past which a worker drops its compiled programs (see below)
MAPS_LIMIT = 30000


@pytest.fixture(autouse=True, scope="module")
def _release_compiled_programs(request):
    """Drop JAX's compiled programs after a test module that leaves the worker with more
    than MAPS_LIMIT memory maps. One xdist worker runs half the suite's modules in one
    process; kept for good, their executables' maps grow past the kernel's
    vm.max_map_count (65530) and LLVM aborts the worker ("out of memory") in a later
    module (CI, 2026-12-18, in tests/test_output.py after 50 min). Kept below the limit,
    a later module reuses the traced and compiled programs of an earlier one (the shared
    disk cache saves only XLA's compile, and no program under 0.3 s): the quick tier
    96.8 and 99.2 s with a release after every module, 90.6 and 86.7 s with this
    (alternated, 2 cores). The most one module added in the full suite: 14294 and 14973
    maps on two machines (tests/cli/test_output.py); a release past MAPS_LIMIT leaves
    35530, over twice that.
    JAXBLADE_TEST_MAPS=file appends the worker's map count ("before->after" where
    released) and resident memory (MiB) after each module."""
    yield
    maps, rss = _maps_and_rss()
    released = maps is None or maps > MAPS_LIMIT
    if released:
        jax.clear_caches()
        gc.collect()
    log = os.environ.get("JAXBLADE_TEST_MAPS")
    if log:
        if released and maps is not None:
            maps = f"{maps}->{_maps_and_rss()[0]}"
        with open(log, "a") as fh:
            fh.write(f"{os.environ.get('PYTEST_XDIST_WORKER', 'main')} {request.module.__name__} maps={maps} rss_mib={rss}\n")


#: A slow-marked test's weight against a quick one's in the module order below (their
#: mean times in the full suite: about 3.4 s and 0.15 s)
SLOW_WEIGHT = 20


def pytest_collection_modifyitems(config, items):
    """The heaviest modules first (weight: a slow test SLOW_WEIGHT, another 1), each
    module's tests in their own order. With ``--dist loadfile`` a worker takes the next
    module when it is free, so the run ends on small modules and both workers finish
    together; xdist's own order (by test count, switched off in pyproject's addopts)
    put modules of few long tests last (tests/test_notebook.py: 44 s alone at the end of
    one worker, 2026-12-25)."""
    weight = collections.Counter()
    for item in items:
        weight[item.path] += SLOW_WEIGHT if item.get_closest_marker("slow") else 1
    items.sort(key=lambda item: -weight[item.path])  # stable: each module stays contiguous
