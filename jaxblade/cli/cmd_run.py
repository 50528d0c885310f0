"""``jaxblade run CASE.toml``: run one case file (a user's own, or a packaged one)."""

from __future__ import annotations

import sys

from ..lazy import deferred
from .common import add_json_flag, emit
from .progress import add_progress_flag, shows_progress

# imported on first use: the parser (--help, argument errors) needs no JAX
casefile = deferred("jaxblade.casefile")
paper = deferred("jaxblade.report.paper")


def register(sub) -> None:
    p = sub.add_parser("run", help="run one case file (TOML) and write its figure, CSV and report")
    p.add_argument("case", metavar="CASE.toml")
    p.add_argument("--out", default="out", metavar="DIR", help="output directory (default out)")
    p.add_argument("--quick", action="store_true", help="apply the case's [quick] sizes")
    add_json_flag(p)
    add_progress_flag(p)
    p.set_defaults(func=run)


def run(args) -> int:
    spec = casefile.load_case(args.case, quick=args.quick)  # a broken file fails here, named, before any work
    m = paper.run_paper(args.out, quick=args.quick, cases=[args.case], progress=paper.stderr_progress if shows_progress(args) else None)
    c = m["cases"][0]
    if c.get("error"):
        print(f"jaxblade: case failed: {' '.join(c['error'].splitlines())}", file=sys.stderr)
        # the variance command's exit codes: 3 no stationary variance, 2 bad input
        kind = c["error"].split(":", 1)[0]
        return 3 if kind == "UnstableSystemError" else 2 if kind in ("InputError", "CaseFileError") else 1
    return emit(args, {"out": args.out, "csv": c["csv"], "png": c["png"], "comparisons": c["comparisons"],
                       "case_file": args.case, "sweep": spec.get("sweep")},
                f"wrote {args.out}/{c['png']} and {args.out}/{c['csv']}", case=casefile.to_case(spec))
