"""The program cache of the short commands (issue 17, jaxblade.disk_cache / jaxblade.compiled):
the exported programs give the same bits as the plain jit path, in this process and in
a new one; gradients still go through the plain path; a changed key misses; two
processes may write one entry at once; --no-cache and JAXBLADE_NO_CACHE turn it off."""

from __future__ import annotations

import dataclasses
import glob
import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxblade import compiled, disk_cache
from jaxblade.api import default_case
from jaxblade.errors import InputError
from jaxblade.cli.main import use_compilation_cache
from jaxblade.structure.galerkin import flap_energy_fraction, natural_frequencies, structural_matrices

ROOT = Path(__file__).resolve().parents[1]


def small_case():
    """Table 1 as printed (no calibration to wait for), 2 flap + 1 torsion modes: the
    programs here are small, so that the tests compile little."""
    return default_case(raw=True, n_flap=2, n_torsion=1, n_quad=24)


def _forget():
    for kept in (compiled._LOADED, compiled._UNCACHEABLE, compiled._FAILED_EXPORT):
        kept.clear()


@pytest.fixture
def cache_dir(tmp_path):
    """The program cache on in a fresh directory; off again (and this process's loaded
    programs forgotten) afterwards."""
    d = tmp_path / "programs"
    assert disk_cache.use_program_cache(str(d)) == str(d)
    _forget()
    yield d
    disk_cache.use_program_cache(None)
    _forget()


def _bits(tree):
    return [np.asarray(x).tobytes() for x in jax.tree_util.tree_leaves(tree)]


def _entries(d, kind="program"):
    return sorted(glob.glob(os.path.join(d, f"{kind}-*.pkl")))


@pytest.mark.slow
def test_exported_program_same_bits_as_plain_jit(cache_dir):
    case = small_case()
    plain = jax.jit(natural_frequencies)(case.blade, case.sizes)
    stored = compiled.jitted(natural_frequencies)(case.blade, case.sizes)  # exports and stores
    assert len(_entries(cache_dir)) == 1
    compiled._LOADED.clear()  # as a new process would: deserialized from the file
    loaded = compiled.jitted(natural_frequencies)(case.blade, case.sizes)
    assert _bits(plain) == _bits(stored) == _bits(loaded)
    # a second argument structure (another mode count) is a second entry
    sizes = dataclasses.replace(case.sizes, n_flap=1)
    two = compiled.jitted(natural_frequencies)(case.blade, sizes)
    assert two[0].shape == (2,) and len(_entries(cache_dir)) == 2
    assert _bits(two) == _bits(jax.jit(natural_frequencies)(case.blade, sizes))


@pytest.mark.slow
def test_new_process_loads_the_same_bits(cache_dir):
    case = small_case()
    f, v = compiled.jitted(natural_frequencies)(case.blade, case.sizes)
    frac = compiled.jitted(flap_energy_fraction)(case.blade, case.sizes, v)
    code = textwrap.dedent(f"""
        import json, sys
        import numpy as np
        from jaxblade import compiled, disk_cache
        from jaxblade.api import default_case
        from jaxblade.structure.galerkin import flap_energy_fraction, natural_frequencies
        disk_cache.use_program_cache({str(cache_dir)!r})
        case = default_case(raw=True, n_flap=2, n_torsion=1, n_quad=24)
        f, v = compiled.jitted(natural_frequencies)(case.blade, case.sizes)
        frac = compiled.jitted(flap_energy_fraction)(case.blade, case.sizes, v)
        print(json.dumps([len(compiled._LOADED), np.asarray(f).tobytes().hex(), np.asarray(frac).tobytes().hex()]))
    """)
    before = _entries(cache_dir)
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    n_loaded, f_hex, frac_hex = json.loads(r.stdout.strip().splitlines()[-1])
    assert n_loaded == 2 and _entries(cache_dir) == before  # loaded, nothing new written
    assert f_hex == np.asarray(f).tobytes().hex() and frac_hex == np.asarray(frac).tobytes().hex()


def test_gradient_through_a_cached_function(cache_dir):
    case = small_case()

    def first_freq(ei):
        blade = dataclasses.replace(case.blade, EI=ei)
        return compiled.jitted(natural_frequencies)(blade, case.sizes)[0][0]

    g_on = jax.grad(first_freq)(case.blade.EI)  # under a trace: the plain path
    assert _entries(cache_dir) == []
    disk_cache.use_program_cache(None)
    g_off = jax.grad(first_freq)(case.blade.EI)
    # against a central difference (f ~ sqrt(EI) for the first flap mode: d f/d EI > 0)
    h = 1e-6 * case.blade.EI
    fd = (first_freq(case.blade.EI + h) - first_freq(case.blade.EI - h)) / (2 * h)
    assert float(g_on) == float(g_off) and float(g_on) > 0
    assert abs(float(g_on) - float(fd)) < 1e-6 * abs(float(fd))


def _with_callback(x):
    jax.debug.callback(lambda v: None, x)
    return 2.0 * x


@pytest.mark.slow
def test_dataclass_output_and_plain_fallbacks(cache_dir, monkeypatch):
    case = small_case()
    # an output of our pytree dataclasses (the structural matrices' Strip): stored and rebuilt
    plain = jax.jit(structural_matrices)(case.blade, case.sizes)
    compiled.jitted(structural_matrices)(case.blade, case.sizes)
    compiled._LOADED.clear()
    loaded = compiled.jitted(structural_matrices)(case.blade, case.sizes)
    assert type(loaded) is type(plain) and _bits(loaded) == _bits(plain) and len(_entries(cache_dir)) == 1

    # a local function has no name that is the same in every process: the plain path
    def labelled(x):
        return {"twice": 2.0 * x, "label": None}

    out = compiled.jitted(labelled)(jnp.arange(3.0))
    assert out["label"] is None and np.array_equal(out["twice"], 2.0 * np.arange(3.0))
    # a host callback cannot be exported: the plain path, and the result all the same
    assert np.array_equal(compiled.jitted(_with_callback)(jnp.arange(3.0)), 2.0 * np.arange(3.0))
    assert len(_entries(cache_dir)) == 2 and len(compiled._UNCACHEABLE) == 1
    # the verdict is kept: a new process takes the plain path without exporting again
    compiled._LOADED.clear()
    compiled._UNCACHEABLE.clear()
    monkeypatch.setattr(compiled.Program, "_export", lambda *a: pytest.fail("exported again"))
    assert np.array_equal(compiled.jitted(_with_callback)(jnp.arange(3.0)), 2.0 * np.arange(3.0))
    assert len(_entries(cache_dir)) == 2 and len(compiled._UNCACHEABLE) == 1
    assert compiled._NOT_EXPORTABLE in [disk_cache.read_program(k) for k in compiled._UNCACHEABLE]


def _refuses(x, *, n):
    if n < 0:
        raise InputError("n", n, "n >= 0")
    return x * n


def test_an_error_while_tracing_reaches_the_caller(cache_dir):
    with pytest.raises(InputError, match="n >= 0"):
        compiled.jitted(_refuses, n=-1)(jnp.ones(2))
    assert _entries(cache_dir) == []  # the caller's error, not a verdict on the function
    assert np.array_equal(compiled.jitted(_refuses, n=2)(jnp.ones(2)), [2.0, 2.0]) and len(_entries(cache_dir)) == 1


def test_changed_key_misses(cache_dir, monkeypatch):
    disk_cache.write("probe", "k", (1.0, 2.0))
    assert disk_cache.read("probe", "k") == (1.0, 2.0)
    assert disk_cache.read("probe", "other") is None
    # another jaxblade source (or JAX version): the key text changes, the entry is not seen
    monkeypatch.setattr(disk_cache, "_VERSION", disk_cache.version() + "-changed")
    assert disk_cache.read("probe", "k") is None
    # a file that holds another key (a hash collision, a foreign entry) is not taken
    monkeypatch.undo()
    (path,) = _entries(cache_dir, "probe")
    os.replace(path, os.path.join(cache_dir, "x.pkl"))
    disk_cache.write("probe", "k2", (3.0,))
    (p2,) = _entries(cache_dir, "probe")
    shutil.copy(p2, os.path.join(cache_dir, os.path.basename(path)))  # k2's content under k's name
    assert disk_cache.read("probe", "k") is None
    # a damaged program entry is exported again, with the same bits
    case = small_case()
    ref = _bits(compiled.jitted(flap_energy_fraction)(case.blade, case.sizes, jnp.eye(3)))
    (prog,) = _entries(cache_dir)
    Path(prog).write_bytes(Path(prog).read_bytes()[:100])
    compiled._LOADED.clear()
    assert _bits(compiled.jitted(flap_energy_fraction)(case.blade, case.sizes, jnp.eye(3))) == ref


def test_source_hash_follows_the_source(tmp_path):
    pkg = Path(disk_cache.__file__).parent
    copy = tmp_path / "pkg"
    shutil.copytree(pkg, copy, ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.toml"))
    h0 = disk_cache.source_hash(str(copy))
    assert h0 == disk_cache.source_hash(str(pkg))
    f = copy / "units.py"
    f.write_text(f.read_text() + "\n# a change\n")
    assert disk_cache.source_hash(str(copy)) != h0


_WRITER = textwrap.dedent("""
    import hashlib, sys
    from jaxblade import disk_cache
    disk_cache.use_program_cache(sys.argv[1])
    tag = sys.argv[2].encode()
    for i in range(150):
        blob = tag * 200_000 + str(i).encode()
        disk_cache.write("race", "shared", (hashlib.sha256(blob).hexdigest(), blob))
        got = disk_cache.read("race", "shared")
        assert got is not None, "an entry in place must be whole"
        digest, data = got
        assert hashlib.sha256(data).hexdigest() == digest, "a torn entry"
    print("ok")
""")


@pytest.mark.slow
def test_two_processes_write_one_entry(tmp_path):
    d = str(tmp_path / "programs")
    procs = [subprocess.Popen([sys.executable, "-c", _WRITER, d, tag], cwd=ROOT, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for tag in ("A", "B")]
    outs = [p.communicate(timeout=300) for p in procs]
    for p, (out, err) in zip(procs, outs):
        assert p.returncode == 0 and out.strip() == "ok", err[-2000:]
    assert [os.path.basename(p) for p in glob.glob(os.path.join(d, "*"))] == [
        os.path.basename(p) for p in _entries(d, "race")]  # one entry, no temporary file left
    assert glob.glob(os.path.join(d, ".tmp-*")) == []


def test_off_switches(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.delenv("JAX_COMPILATION_CACHE_DIR", raising=False)
    monkeypatch.delenv("JAXBLADE_NO_CACHE", raising=False)
    try:
        assert use_compilation_cache(["--no-cache", "modes"]) is None and disk_cache.program_dir() is None
        monkeypatch.setenv("JAXBLADE_NO_CACHE", "1")
        assert use_compilation_cache(["modes"]) is None and disk_cache.program_dir() is None
        # the program cache alone off (to measure it), XLA's left as it is
        monkeypatch.delenv("JAXBLADE_NO_CACHE")
        monkeypatch.setenv(disk_cache.NO_PROGRAM_CACHE_ENV, "1")
        assert disk_cache.use_program_cache(str(tmp_path / "p")) is None
        monkeypatch.delenv(disk_cache.NO_PROGRAM_CACHE_ENV)
        assert disk_cache.use_program_cache(str(tmp_path / "p")) == str(tmp_path / "p")
    finally:
        disk_cache.use_program_cache(None)
    # off: jitted calls take the plain path and write nothing
    case = small_case()
    compiled.jitted(flap_energy_fraction)(case.blade, case.sizes, jnp.eye(3))
    assert not (tmp_path / "p").exists() or _entries(tmp_path / "p") == []


def _cli(argv, cache_home, **env_extra):
    env = dict(os.environ, PYTHONPATH=str(ROOT), XDG_CACHE_HOME=str(cache_home), **env_extra)
    for k in ("JAXBLADE_NO_CACHE", "JAX_COMPILATION_CACHE_DIR", disk_cache.NO_PROGRAM_CACHE_ENV):
        if k not in env_extra:
            env.pop(k, None)
    r = subprocess.run([sys.executable, "-m", "jaxblade", *argv, "--json"], cwd=ROOT, env=env,
                       capture_output=True, timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout


@pytest.mark.slow
def test_cli_json_same_bytes_with_and_without(tmp_path):
    """The command's JSON without any cache (--no-cache), with both caches being filled
    (first call) and read (second call): the same bytes; the first call keeps exported
    programs and XLA's compiled ones under $XDG_CACHE_HOME/jaxblade, an uncached one writes
    nothing there, and its options echo says --no-cache. Three processes, on the variance
    at small sizes (the default case's took 60 s for the same fact). JAXBLADE_NO_CACHE=1
    turns off the same two switches (test_off_switches); modes' program from the cache in
    a new process: test_new_process_loads_the_same_bits. onera-exact: its programs took
    3.7 s to compile in one process against classical-exact's 8.9 s (that one adds the p-k
    verdict's), about 1.5 s less over the three processes."""
    argv = ["variance", "--method", "onera-exact", "--bins", "4", "--azimuth-bins", "20", "--n-flap", "2",
            "--n-torsion", "1", "--n-elements", "2"]
    uncached = _cli(["--no-cache", *argv], tmp_path / "off")
    first = _cli(argv, tmp_path / "on")
    assert list((tmp_path / "on" / "jaxblade" / "xla").glob("*-cache")), "no compiled program was kept"
    assert _entries(tmp_path / "on" / "jaxblade" / "programs")  # it was used
    second = _cli(argv, tmp_path / "on")
    assert first == second
    d = json.loads(uncached)  # the options echo says the flag; all else the same
    assert d["options"]["no_cache"] is True
    d["options"]["no_cache"] = False
    assert d == json.loads(first)
    assert not (tmp_path / "off" / "jaxblade").exists()
