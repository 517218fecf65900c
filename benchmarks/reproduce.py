"""The reproduction report (issue 15): run every ``examples/NN_*.py`` and write docs/reproduction.md.

Each example reproduces one table or figure of the dissertation (seed value, ours, ratio, the
command, a one-line cause beyond 15 %). The report's header says how it was generated, when and
how long it took; this script also prints the headline and the CPU seconds per example.

Run: ``OPENBLAS_NUM_THREADS=1 python benchmarks/reproduce.py`` (full variants, ≤ 60 min on the
2-core machine), ``--quick`` for the CI-sized variants, ``--only 48`` for examples whose file name
contains "48", ``--out FILE.md`` for another destination, ``--only 41 --refresh`` to re-run the
selected examples and replace only their sections of the existing report (headline recounted).
"""
from __future__ import annotations

import argparse
import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("NUMBA_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from examples._rows import write_report  # noqa: E402


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="the CI-sized variants (rows(quick=True))")
    p.add_argument("--only", default=None, help="run only examples whose file name contains this")
    p.add_argument("--out", default=None, help="markdown file to write (default docs/reproduction.md)")
    p.add_argument("--refresh", action="store_true",
                   help="replace only the re-run sections (--only) of the existing report; headline recounted")
    a = p.parse_args(argv)
    cmd = ("python benchmarks/reproduce.py" + (" --quick" if a.quick else "") + (f" --only {a.only}" if a.only else "")
           + (" --refresh" if a.refresh else ""))
    out, s, results = write_report(a.out, quick=a.quick, only=a.only, command=cmd,
                                   progress=lambda m: print(m, flush=True), refresh=a.refresh)
    print(f"\nwrote {out}")
    for r in results:
        print(f"{r.path.name:40s} {len(r.rows):3d} rows  {r.cpu_s:8.1f} s CPU  {r.wall_s:8.1f} s wall"
              + (f"  ERROR {r.error}" if r.error else ""))
    print(f"headline: {s['within_15pct']}/{s['numeric_rows']} numeric rows within 15 %, "
          f"{s['tolerance_pass']}/{s['with_tolerance']} tolerance checks pass, "
          f"{s['failed_examples']} examples failed; {s['wall_s'] / 60:.1f} min wall, {s['cpu_s'] / 60:.1f} min CPU")
    return 1 if s["failed_examples"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
