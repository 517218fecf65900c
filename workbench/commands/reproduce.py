"""`workbench reproduce [--quick] [--only SUBSTR] [--out FILE.md] [--refresh]` (issue 15).

Runs every reproduction example (``examples/NN_*.py``, from the repository checkout) and writes
docs/reproduction.md: seed value, ours, ratio, command and cause per row. json: the headline
counts, seconds, the report path and every row. --refresh re-runs only the --only examples and
replaces their sections of the existing report (the headline is recounted from every section).
"""
from __future__ import annotations

import argparse


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true", help="the CI-sized variants of every example")
    p.add_argument("--only", default=None, help="run only examples whose file name contains this")
    p.add_argument("--out", default=None, help="markdown report to write (default docs/reproduction.md)")
    p.add_argument("--refresh", action="store_true",
                   help="replace only the re-run sections of the existing report (headline recounted)")


def run(args, progress) -> dict:
    try:
        from examples._rows import write_report
    except ModuleNotFoundError as e:  # an installed wheel has no examples/
        raise ValueError("reproduce: the examples/ folder is not importable; run from the repository "
                         "checkout (the folder holding examples/)") from e
    refresh = bool(getattr(args, "refresh", False))
    cmd = ("workbench reproduce" + (" --quick" if args.quick else "") + (f" --only {args.only}" if args.only else "")
           + (" --refresh" if refresh else ""))
    from examples._rows import discover
    total = max(len(discover(only=args.only)), 1)
    done = {"n": 0}

    def _p(msg: str) -> None:
        if msg.startswith("["):
            done["n"] += 1
        progress(min((done["n"] - 0.5) / total, 0.999), msg.strip())

    if not discover(only=args.only):
        raise ValueError(f"reproduce: --only {args.only!r} matches no example (examples/NN_*.py)")
    out, s, results = write_report(args.out, quick=args.quick, only=args.only, command=cmd, progress=_p,
                                   refresh=refresh)
    progress(1.0, f"wrote {out}")
    return {**s, "out": str(out), "examples_run": [
        {"example": r.path.name, "title": r.title, "error": r.error, "cpu_s": r.cpu_s, "wall_s": r.wall_s,
         "rows": r.rows} for r in results]}
