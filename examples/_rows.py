"""Rows of the reproduction report (issue 15; contract in EXAMPLES_CONTRACT.md).

Every ``examples/NN_<slug>.py`` defines ``TITLE`` and ``rows(quick=False) -> list[dict]``; a row is

    {"table": "Table 4.8", "quantity": "f1 (deg)", "seed": 2.1, "ours": 1.9, "unit": "deg",
     "command": "workbench dsnm --preset solid --json", "cause": "", "rtol": 0.2, "atol": 0.2}

``check_row`` validates a row (ValueError naming the key) and says whether it is within its
tolerance; ``print_rows`` prints rows as an aligned table; ``discover``/``run_examples``/
``write_report`` are the engine of ``benchmarks/reproduce.py`` and ``workbench reproduce``.
"""
from __future__ import annotations

import datetime as _dt
import importlib.util
import math
import re
import subprocess
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

#: keys every row carries, with the types allowed (None allowed for seed/ours only as listed)
REQUIRED = {"table": str, "quantity": str, "seed": (int, float, str), "ours": (int, float, str, type(None)),
            "unit": str, "command": str, "cause": str}
OPTIONAL = {"rtol": (int, float, type(None)), "atol": (int, float, type(None))}
#: a difference beyond this (relative) needs a one-line cause in the report
CAUSE_BEYOND = 0.15
EXAMPLES_DIR = Path(__file__).resolve().parent
_NAME = re.compile(r"^\d\d_[A-Za-z0-9_]+\.py$")


def _num(x: Any) -> float | None:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return None
    return float(x)


def validate_row(row: Any) -> dict:
    """Check the keys and types of one row; raise ValueError naming the key, value and what is allowed."""
    if not isinstance(row, dict):
        raise ValueError(f"row must be a dict, got {type(row).__name__}: {row!r}")
    for key, typ in REQUIRED.items():
        if key not in row:
            raise ValueError(f"row {row.get('quantity', row)!r} lacks key {key!r} (required: {sorted(REQUIRED)})")
        if isinstance(row[key], bool) or not isinstance(row[key], typ):
            raise ValueError(f"row {row.get('quantity')!r}: {key} = {row[key]!r} must be {typ}")
    for key, typ in OPTIONAL.items():
        if key in row and (isinstance(row[key], bool) or not isinstance(row[key], typ)):
            raise ValueError(f"row {row.get('quantity')!r}: {key} = {row[key]!r} must be a number or None")
        if key in row and row[key] is not None and not (math.isfinite(row[key]) and row[key] >= 0):
            raise ValueError(f"row {row.get('quantity')!r}: {key} = {row[key]!r} must be finite and >= 0")
    extra = set(row) - set(REQUIRED) - set(OPTIONAL)
    if extra:
        raise ValueError(f"row {row.get('quantity')!r} has unknown keys {sorted(extra)}; "
                         f"allowed: {sorted(REQUIRED) + sorted(OPTIONAL)}")
    if not row["table"].strip() or not row["quantity"].strip():
        raise ValueError(f"row {row!r}: table and quantity must be non-empty")
    return row


def ratio(row: dict) -> float | None:
    """ours / seed for numeric rows (None if either is not a number or seed is 0)."""
    s, o = _num(row.get("seed")), _num(row.get("ours"))
    if s is None or o is None or s == 0.0 or not math.isfinite(o):
        return None
    return o / s


def check_row(row: dict) -> bool | None:
    """Validate ``row``; True/False: within its tolerance (|ours−seed| ≤ rtol·|seed| or ≤ atol,
    either suffices), None: the row carries no tolerance (reported, not enforced). Non-numeric
    rows (e.g. "yes"/"no") with a tolerance pass when ``ours == seed``."""
    validate_row(row)
    rtol, atol = row.get("rtol"), row.get("atol")
    if rtol is None and atol is None:
        return None
    s, o = _num(row["seed"]), _num(row["ours"])
    if s is None or o is None:
        return row["ours"] == row["seed"]
    if not math.isfinite(o):
        return False
    d = abs(o - s)
    return bool((rtol is not None and d <= rtol * abs(s)) or (atol is not None and d <= atol))


def needs_cause(row: dict) -> bool:
    """True when the row differs from the seed by more than CAUSE_BEYOND (or cannot be compared)."""
    r = ratio(row)
    if r is None:
        if _num(row.get("seed")) is not None and _num(row.get("seed")) == 0.0 and _num(row.get("ours")) is not None:
            return abs(row["ours"]) > 0 and not check_row(row)
        return row.get("ours") != row.get("seed")
    return abs(r - 1.0) > CAUSE_BEYOND


def _fmt(x: Any) -> str:
    if x is None:
        return "—"
    if isinstance(x, float):
        if x == 0.0:
            return "0"
        a = abs(x)
        if a >= 1e4 or a < 1e-3:
            return f"{x:.3g}"
        return f"{x:.4g}"
    return str(x)


def _status(row: dict) -> str:
    ok = check_row(row)
    return "—" if ok is None else ("pass" if ok else "FAIL")


def print_rows(rows: Iterable[dict], file=None) -> None:
    """Print rows as an aligned text table: table, quantity, seed, ours, unit, ratio, tolerance check, cause."""
    rows = [validate_row(r) for r in rows]
    head = ("table", "quantity", "seed", "ours", "unit", "ratio", "check", "cause")
    body = [(r["table"], r["quantity"], _fmt(r["seed"]), _fmt(r["ours"]), r["unit"],
             _fmt(ratio(r)), _status(r), r["cause"]) for r in rows]
    widths = [max(len(h), *(len(b[i]) for b in body)) if body else len(h) for i, h in enumerate(head)]
    out = file or sys.stdout
    print("  ".join(h.ljust(w) for h, w in zip(head, widths)).rstrip(), file=out)
    print("  ".join("-" * w for w in widths), file=out)
    for b in body:
        print("  ".join(c.ljust(w) for c, w in zip(b, widths)).rstrip(), file=out)


# ---------------------------------------------------------------- discovery and the report
def discover(directory: Path | str = EXAMPLES_DIR, only: str | None = None) -> list[Path]:
    """The example scripts ``NN_<slug>.py`` in ``directory``, sorted; ``only`` filters by a
    substring of the file name (e.g. "48" or "table_4_8"), or several separated by commas
    ("20_,21_,41_": a file matching any of them)."""
    paths = sorted(p for p in Path(directory).iterdir() if _NAME.match(p.name))
    if only:
        subs = [x.strip() for x in str(only).split(",") if x.strip()]
        paths = [p for p in paths if any(x in p.name for x in subs)]
    return paths


def load_example(path: Path | str):
    """Import one example script as module ``examples.<stem>`` (no work runs at import time)."""
    path = Path(path)
    name = f"examples.{path.stem}"
    if name in sys.modules:
        return sys.modules[name]
    root = str(path.resolve().parent.parent)
    if root not in sys.path:
        sys.path.insert(0, root)
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    try:
        spec.loader.exec_module(mod)
    except BaseException:
        sys.modules.pop(name, None)
        raise
    if not isinstance(getattr(mod, "TITLE", None), str) or not callable(getattr(mod, "rows", None)):
        raise ValueError(f"{path.name}: an example must define TITLE (str) and rows(quick=False)")
    return mod


@dataclass
class ExampleResult:
    """What one example produced: its rows, or the error it raised; CPU and wall seconds."""

    path: Path
    title: str = ""
    rows: list[dict] = field(default_factory=list)
    error: str = ""
    cpu_s: float = 0.0
    wall_s: float = 0.0


def run_example(path: Path | str, quick: bool = False) -> ExampleResult:
    """Run one example's ``rows(quick)``; an exception becomes ``error`` (the report goes on)."""
    res = ExampleResult(Path(path))
    w0, c0 = time.perf_counter(), time.process_time()
    try:
        mod = load_example(path)
        res.title = mod.TITLE
        res.rows = [validate_row(r) for r in mod.rows(quick=quick)]
    except Exception as e:  # reported in the document, never silently dropped
        res.error = f"{type(e).__name__}: {e}"
        res.rows = []
        tb = traceback.format_exc().strip().splitlines()
        res.error += f" ({tb[-3].strip()})" if len(tb) >= 3 else ""
    res.cpu_s, res.wall_s = time.process_time() - c0, time.perf_counter() - w0
    return res


def run_examples(quick: bool = False, only: str | None = None, directory: Path | str = EXAMPLES_DIR,
                 progress: Callable[[str], None] | None = None) -> list[ExampleResult]:
    """Run every example (``only``: file-name substring) in number order."""
    out = []
    paths = discover(directory, only)
    for i, p in enumerate(paths):
        if progress:
            progress(f"[{i + 1}/{len(paths)}] {p.name}")
        out.append(run_example(p, quick=quick))
        if progress:
            r = out[-1]
            progress(f"    {len(r.rows)} rows, {r.cpu_s:.1f} s CPU, {r.wall_s:.1f} s wall"
                     + (f", ERROR {r.error}" if r.error else ""))
    return out


def summary(results: Sequence[ExampleResult]) -> dict:
    """Counts for the headline: rows, numeric rows within 15 %, rows with a tolerance and passing."""
    rows = [r for res in results for r in res.rows]
    ratios = [ratio(r) for r in rows]
    numeric = [q for q in ratios if q is not None]
    checks = [check_row(r) for r in rows]
    return {
        "examples": len(results), "failed_examples": sum(1 for r in results if r.error),
        "rows": len(rows), "numeric_rows": len(numeric),
        "within_15pct": sum(1 for q in numeric if abs(q - 1) <= CAUSE_BEYOND),
        "with_tolerance": sum(1 for c in checks if c is not None),
        "tolerance_pass": sum(1 for c in checks if c is True),
        "missing_cause": sum(1 for r in rows if needs_cause(r) and not r["cause"].strip()),
        "cpu_s": sum(r.cpu_s for r in results), "wall_s": sum(r.wall_s for r in results),
    }


def _git_commit(root: Path) -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True,
                              text=True, timeout=10).stdout.strip() or "unknown"
    except Exception:
        return "unknown"


def _md(x: Any) -> str:
    return _fmt(x).replace("|", "\\|").replace("\n", " ")


def render_markdown(results: Sequence[ExampleResult], command: str, quick: bool,
                    started: _dt.datetime, wall_s: float, cpu_s: float) -> str:
    """docs/reproduction.md: a header saying how, when and how long, the headline, one table per example."""
    s = summary(results)
    root = EXAMPLES_DIR.parent
    lines = [
        "# Reproduction of the dissertation's numbers",
        "",
        f"Generated by `{command}` — do not edit by hand (rerun the command).",
        f"Started {started.strftime('%Y-%m-%d %H:%M UTC')}, commit {_git_commit(root)}, "
        f"{'quick (CI-sized) variants' if quick else 'full variants'}; took {wall_s / 60:.1f} min wall, "
        f"{cpu_s / 60:.1f} min CPU of this process (2-core machine, single-threaded BLAS).",
        "",
        "Each section is one script under `examples/` (rerun one alone with "
        "`python -m examples.NN_slug`). *ratio* = ours / seed; *check* is the tolerance the test "
        "suite enforces on that row (`tests/test_examples.py`), — when the row is reported only; "
        f"*cause* is given for every difference beyond {CAUSE_BEYOND:.0%}.",
        "",
        "## Headline",
        "",
        f"- {s['rows']} rows from {s['examples']} examples ({s['failed_examples']} failed to run).",
        f"- {s['within_15pct']} of {s['numeric_rows']} numeric rows within 15 % of the dissertation.",
        f"- {s['tolerance_pass']} of {s['with_tolerance']} rows with a declared tolerance pass it.",
    ]
    if s["missing_cause"]:
        lines.append(f"- {s['missing_cause']} rows differ by more than 15 % without a stated cause.")
    lines.append("")
    for res in results:
        lines += [f"## {res.path.stem}: {res.title or '(not loaded)'}", "",
                  f"{res.wall_s:.1f} s wall, {res.cpu_s:.1f} s CPU ({'quick' if quick else 'full'} variant).", ""]
        if res.error:
            lines += [f"**Failed**: `{res.error}`", ""]
            continue
        lines += ["| table | quantity | seed | ours | unit | ratio | check | command | cause |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for r in res.rows:
            cause = r["cause"].strip()
            if not cause and needs_cause(r):
                cause = "**(no cause stated)**"
            lines.append("| " + " | ".join([
                _md(r["table"]), _md(r["quantity"]), _md(r["seed"]), _md(r["ours"]), _md(r["unit"]),
                _md(ratio(r)), _status(r), f"`{r['command']}`" if r["command"] else "", _md(cause)]) + " |")
        lines.append("")
    return "\n".join(lines)


_CELL = re.compile(r"(?<!\\)\|")
_SECTION = re.compile(r"^## (\d\d_[A-Za-z0-9_]+): ", re.M)


def _split_sections(md: str) -> tuple[str, list[tuple[str, str]]]:
    """(text before the first example section, [(stem, section text)]) of a generated report."""
    hits = list(_SECTION.finditer(md))
    if not hits:
        return md, []
    head = md[:hits[0].start()]
    secs = [(m.group(1), md[m.start():(hits[i + 1].start() if i + 1 < len(hits) else len(md))])
            for i, m in enumerate(hits)]
    return head, secs


def summary_from_markdown(md: str) -> dict:
    """The headline counts of a generated report, read back from its tables (ratio and check columns):
    what :func:`summary` computes from the rows, for sections that were not re-run."""
    _, secs = _split_sections(md)
    s = {"examples": len(secs), "failed_examples": 0, "rows": 0, "numeric_rows": 0, "within_15pct": 0,
         "with_tolerance": 0, "tolerance_pass": 0, "missing_cause": 0}
    for _, text in secs:
        if "**Failed**" in text:
            s["failed_examples"] += 1
        for line in text.splitlines():
            if not line.startswith("| ") or line.startswith("| table |"):
                continue
            cells = [c.strip() for c in _CELL.split(line)[1:-1]]
            if len(cells) != 9:
                raise ValueError(f"report row has {len(cells)} cells, expected 9: {line[:80]!r}")
            s["rows"] += 1
            if cells[5] != "—":
                s["numeric_rows"] += 1
                s["within_15pct"] += abs(float(cells[5]) - 1.0) <= CAUSE_BEYOND
            if cells[6] != "—":
                s["with_tolerance"] += 1
                s["tolerance_pass"] += cells[6] == "pass"
            s["missing_cause"] += cells[8] == "**(no cause stated)**"
    return s


def refresh_markdown(old_md: str, results: Sequence[ExampleResult], command: str, quick: bool,
                     started: _dt.datetime, wall_s: float, cpu_s: float) -> str:
    """A generated report with the sections of ``results`` re-run and replaced (others kept as they
    were generated), the headline recounted from every section, and a header line saying which
    sections were re-run, when, at which commit and at what cost."""
    head, secs = _split_sections(old_md)
    if not secs or not head.startswith("# Reproduction"):
        raise ValueError("refresh: the existing report has no example sections; run the full report first")
    fresh = render_markdown(results, command, quick, started, wall_s, cpu_s)
    _, new_secs = _split_sections(fresh)
    new = dict(new_secs)
    order = [k for k, _ in secs] + [k for k, _ in new_secs if k not in dict(secs)]
    merged = {**dict(secs), **new}
    order.sort()
    body = "".join(merged[k] if merged[k].endswith("\n\n") else merged[k].rstrip("\n") + "\n\n" for k in order)
    s = summary_from_markdown(body)
    lines = head.split("\n## Headline")[0].rstrip("\n").split("\n")
    lines.append(f"Sections {', '.join(k for k, _ in new_secs)} re-run ({'quick' if quick else 'full'} variants; "
                 f"the variant is on each re-run section) by `{command}` "
                 f"{started.strftime('%Y-%m-%d %H:%M UTC')}, commit {_git_commit(EXAMPLES_DIR.parent)}; "
                 f"took {wall_s / 60:.1f} min wall, {cpu_s / 60:.1f} min CPU.")
    lines += ["", "## Headline", "",
              f"- {s['rows']} rows from {s['examples']} examples ({s['failed_examples']} failed to run).",
              f"- {s['within_15pct']} of {s['numeric_rows']} numeric rows within 15 % of the dissertation.",
              f"- {s['tolerance_pass']} of {s['with_tolerance']} rows with a declared tolerance pass it."]
    if s["missing_cause"]:
        lines.append(f"- {s['missing_cause']} rows differ by more than 15 % without a stated cause.")
    return "\n".join(lines) + "\n\n" + body.rstrip("\n") + "\n"


def write_report(out: Path | str | None = None, quick: bool = False, only: str | None = None,
                 command: str = "python benchmarks/reproduce.py",
                 progress: Callable[[str], None] | None = None,
                 refresh: bool = False) -> tuple[Path, dict, list[ExampleResult]]:
    """Run every example (``only``: those whose file name contains it) and write the markdown report
    (default docs/reproduction.md). refresh: keep the existing report's other sections and replace
    only the re-run ones (the headline is recounted from every section; the header says what was
    re-run), so one table can be regenerated without the hour of the full report."""
    out = Path(out) if out is not None else EXAMPLES_DIR.parent / "docs" / "reproduction.md"
    if out.suffix.lower() != ".md":
        raise ValueError(f"out = {str(out)!r} must end in .md")
    if refresh and not out.exists():
        raise ValueError(f"refresh: {out} does not exist; run the full report first")
    old_md = out.read_text() if refresh else ""
    started = _dt.datetime.now(_dt.timezone.utc)
    w0, c0 = time.perf_counter(), time.process_time()
    results = run_examples(quick=quick, only=only, progress=progress)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    out.parent.mkdir(parents=True, exist_ok=True)
    if refresh:
        md = refresh_markdown(old_md, results, command, quick, started, wall, cpu)
        out.write_text(md)
        s = summary_from_markdown(md)
    else:
        out.write_text(render_markdown(results, command, quick, started, wall, cpu) + "\n")
        s = summary(results)
    s.update(wall_s=wall, cpu_s=cpu)
    return out, s, results
