"""The fuzz corpus (tests/fuzz_corpus.py) against the contract of the CLI and the case
reader: exit 0 with finite results, 2 with exactly one named line on stderr, or 3 with
the Floquet multiplier and growth rate -- never a traceback. Most entries run
in-process through ``jaxblade.cli.main.main(argv)``; a handful as real subprocesses
(with a hang guard)."""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import subprocess
import sys
from collections import Counter

import pytest

from jaxblade.cli.main import main
from jaxblade.errors import InputError

from . import fuzz_corpus as corpus

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(argv)
        except SystemExit as e:  # argparse (usage errors, --version)
            rc = e.code if isinstance(e.code, int) else (0 if e.code is None else 2)
    return rc, out.getvalue(), err.getvalue()


def _lines(text):
    return [ln for ln in text.splitlines() if ln.strip() and ln.startswith("jaxblade")]


def _finite(x):
    if isinstance(x, dict):
        return all(_finite(v) for v in x.values())
    if isinstance(x, list):
        return all(_finite(v) for v in x)
    return not isinstance(x, float) or math.isfinite(x)


def check_contract(argv, rc, out, err):
    assert "Traceback" not in err + out, (argv, err[-2000:])
    if rc == 0:
        if "--json" in argv:
            assert _finite(json.loads(out)), argv
        assert "nan" not in out.lower().split(), argv
        return "0"
    lines = _lines(err)
    assert len(lines) == 1, (argv, err)
    if rc == 2:
        assert "error" in lines[0], (argv, lines)
        return "2"
    assert rc == 3, (argv, rc, err)
    assert "multiplier" in lines[0] and "growth rate" in lines[0], (argv, lines)
    return "3"


@pytest.mark.slow
def test_fuzz_cli_in_process(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for name, text in corpus.FILES.items():
        (tmp_path / name).write_text(text)
    counts = Counter()
    expected = [(a, "0") for a in corpus.OK] + [(a, "3") for a in corpus.UNSTABLE] + [(a, "2") for a in corpus.BAD]
    for argv, want in expected:
        got = check_contract(argv, *_run(list(argv)))
        assert got == want, (argv, got)
        counts[got] += 1
    assert sum(counts.values()) >= 100
    print("fuzz CLI outcomes:", dict(counts))


@pytest.mark.slow
def test_fuzz_case_reader(tmp_path):
    from jaxblade.casefile import load_case, to_case

    counts = Counter()
    for i, text in enumerate(corpus.CASES):
        p = tmp_path / f"c{i}.toml"
        p.write_text(text, encoding="utf-8", errors="surrogateescape")
        try:
            c = load_case(p)
            to_case(c)
            if c.get("sweep"):
                for v in c["sweep"]["values"]:
                    to_case(c, v)
            counts["ok"] += 1
        except InputError as e:
            msg = str(e)
            assert "\n" not in msg and str(p) in msg and "expected" in msg, msg
            counts["refused"] += 1
    assert counts["ok"] >= 5 and counts["refused"] >= 30
    print("fuzz case-reader outcomes:", dict(counts))


@pytest.mark.slow
@pytest.mark.parametrize("argv,want", corpus.SUBPROCESS)
def test_fuzz_subprocess(argv, want, tmp_path):
    env = dict(os.environ, PYTHONPATH=ROOT)
    # a hang guard, not a timing: the contract is "never past a time limit"
    r = subprocess.run([sys.executable, "-m", "jaxblade", *argv], capture_output=True, text=True, cwd=ROOT,
                       env=env, timeout=300)
    assert r.returncode == want, r.stderr
    assert "Traceback" not in r.stderr
    if want == 2:
        assert len(_lines(r.stderr)) == 1, r.stderr
