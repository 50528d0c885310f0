"""Latency of the answers that need no computation (issue 30): ``--help``, ``--version``,
a subcommand's ``--help`` and an argument error, each ``python -m jaxblade ...`` as a
subprocess, beside two references measured in the same run, interleaved so that they
see the same load: the interpreter alone (``python -c pass``, the floor) and the start
commit's way, the package's API imported before the arguments are parsed (``import
jaxblade.api`` then the same command: what ``import jaxblade`` did before its top level
was made lazy). Each timing is the minimum of ``--repeat`` runs (the machine may be
shared: the minimum is the least disturbed); the load average is recorded beside.
Results: benchmarks/results/help_latency.json and a Markdown table on stdout.

    python benchmarks/bench_help.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "results" / "help_latency.json"

#: name -> (argv, the exit status it must give)
COMMANDS = {
    "--help": (["--help"], 0),
    "--version": (["--version"], 0),
    "variance --help": (["variance", "--help"], 0),
    "paper --help": (["paper", "--help"], 0),
    "argument error": (["variance", "--method", "nope"], 2),
}
#: the issue's target (s, on the 2-core machine)
TARGET_S = 0.5


def _timed(cmd, want: int) -> float:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    t = time.perf_counter()
    r = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    dt = time.perf_counter() - t
    if r.returncode != want:
        raise RuntimeError(f"{cmd}: exit {r.returncode}, expected {want}: {r.stderr[-2000:]}")
    return dt


def _eager(argv) -> list:
    """The start commit's order: the API (and JAX) imported, then the command."""
    code = ("import sys, jaxblade.api; from jaxblade.cli.main import entry; "
            f"sys.argv = ['jaxblade', *{argv!r}]; sys.exit(entry())")
    return [sys.executable, "-c", code]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args(argv)
    load0 = os.getloadavg()
    floor, rows = [], {}
    for name in COMMANDS:
        rows[name] = {"lazy": [], "eager": []}
    for _ in range(a.repeat):
        floor.append(_timed([sys.executable, "-c", "pass"], 0))
        for name, (args, want) in COMMANDS.items():
            rows[name]["lazy"].append(_timed([sys.executable, "-m", "jaxblade", *args], want))
            rows[name]["eager"].append(_timed(_eager(args), want))
    load1 = os.getloadavg()
    res = {
        "machine": {"cpu": platform.processor() or platform.machine(), "cores_available": len(os.sched_getaffinity(0)),
                    "python": platform.python_version(), "load_average_before": load0, "load_average_after": load1},
        "repeat": a.repeat, "target_s": TARGET_S, "python_c_pass_s": min(floor),
        "commands": {n: {"now_s": min(r["lazy"]), "start_commit_way_s": min(r["eager"]),
                         "ratio_now_to_start": min(r["lazy"]) / min(r["eager"])} for n, r in rows.items()},
        "when": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(res, indent=1) + "\n")
    print(f"load average {load0[0]:.1f} -> {load1[0]:.1f} on {res['machine']['cores_available']} cores; "
          f"`python -c pass` {res['python_c_pass_s']:.3f} s (min of {a.repeat})\n")
    print("| command | now (s) | start commit's way (s) | ratio |")
    print("|---|---|---|---|")
    for n, r in res["commands"].items():
        print(f"| `jaxblade {n}` | {r['now_s']:.3f} | {r['start_commit_way_s']:.3f} | {r['ratio_now_to_start']:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
