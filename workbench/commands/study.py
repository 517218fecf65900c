"""`workbench study STUDY.json [--resume] [--workers N] [--dask ADDRESS]` (SPEC §9).

Runs (or resumes) the design study the file declares; prints evaluations, unique
designs, APOF size, the archive path and seconds. Progress goes to stderr.
"""
from __future__ import annotations

import argparse

from solvers.progress import Progress


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("study", metavar="STUDY.json", help="study file (schema study/1)")
    parser.add_argument("--resume", action="store_true", help="continue from the archive and checkpoint")
    parser.add_argument("--workers", type=int, default=None,
                        help="local worker processes (default: one per CPU; 1 = serial)")
    parser.add_argument("--dask", metavar="ADDRESS", default=None,
                        help="Dask scheduler address, e.g. tcp://host:8786 (instead of a local pool)")


def run(args: argparse.Namespace, progress: Progress) -> dict:
    from solvers.optimize import run_study_file
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers = {args.workers} must be >= 1")
    res = run_study_file(args.study, resume=args.resume, workers=args.workers, dask=args.dask, progress=progress)
    out = res.to_dict()
    return {"evaluations": out.pop("evaluations"), "unique": out.pop("unique"), "apof_size": out.pop("apof_size"),
            "archive": out.pop("archive"), "seconds": out.pop("seconds"), **out}
