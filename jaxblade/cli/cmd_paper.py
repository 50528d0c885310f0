"""``jaxblade paper``: every figure of the paper (2-13), the numbers behind them, report.md."""

from __future__ import annotations

from ..errors import InputError
from ..lazy import deferred
from .common import add_json_flag, emit
from .progress import add_progress_flag, shows_progress

# imported on first use: the parser (--help, argument errors) needs no JAX
casefile = deferred("jaxblade.casefile")
paper = deferred("jaxblade.report.paper")


def register(sub) -> None:
    p = sub.add_parser("paper", help="reproduce the paper's figures 2-13 and write report.md")
    p.add_argument("--out", default="paper_out", metavar="DIR", help="output directory (default paper_out)")
    p.add_argument("--quick", action="store_true", help="the same cases at smaller sizes (each figure's sizes are named in report.md)")
    p.add_argument("--only", nargs="+", metavar="NAME", default=None,
                   help="run only the packaged cases whose file name contains one of these (e.g. fig08)")
    add_json_flag(p)
    add_progress_flag(p)
    p.set_defaults(func=run)


def run(args) -> int:
    cases = None
    if args.only:
        cases = [p for p in casefile.paper_case_paths() if any(s in p.stem for s in args.only)]
        if not cases:
            raise InputError("--only", args.only, f"names matching {[p.stem for p in casefile.paper_case_paths()]}")
    m = paper.run_paper(args.out, quick=args.quick, cases=cases, progress=paper.stderr_progress if shows_progress(args) else None)
    failed = [c["name"] for c in m["cases"] if c.get("error")]
    if "error" in m.get("readings", {}):
        failed.append("readings")
    payload = {"out": args.out, "report": f"{args.out}/report.md", "seconds": m["seconds"],
               "cases": [c["name"] for c in m["cases"]], "failed": failed}
    emit(args, payload, f"wrote {args.out}/report.md ({sum(not c.get('error') for c in m['cases'])} cases ok, "
                        f"{len(failed)} failed{': ' + ', '.join(failed) if failed else ''})")
    return 1 if failed else 0
