"""The `workbench` console script (SPEC §9).

Every command takes ``--json`` and then prints exactly one JSON object on stdout
(progress goes to stderr). Exit codes: 0 success, 2 bad input (ValueError; the
message on stderr and in the JSON ``"error"`` field), 1 a failed computation.
Command modules live in ``workbench/commands/`` and are imported lazily.
"""
from __future__ import annotations

import argparse
import importlib
import json
import math
import sys
from typing import Any, Sequence

from solvers.progress import stderr_progress

#: command name -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "serve": ("workbench.commands.serve", "start the browser workbench"),
    "geometry": ("workbench.commands.geometry", "build a CCM solid; report length, mass, volume"),
    "fe": ("workbench.commands.fe", "nonlinear FE of a CCM with self-contact"),
    "cj": ("workbench.commands.cj", "compliant joint from the CCM FE"),
    "dsnm": ("workbench.commands.dsnm", "run the Dynamic Spar Numerical Model"),
    "study": ("workbench.commands.study", "run or resume a design study"),
    "wingfe": ("workbench.commands.wingfe", "run the dynamic wing FE model"),
    "fit": ("workbench.commands.fit", "calibrate the model to a recording"),
    "flight": ("workbench.commands.flight", "free-flight analysis: attitude, advance ratio, pitch agility"),
    "diagnose": ("workbench.commands.diagnose", "find the physics a calibrated model misses"),
    "reproduce": ("workbench.commands.reproduce", "rerun the dissertation's tables; write docs/reproduction.md"),
}


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors become ValueError (exit 2 with a JSON error)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        raise ValueError(f"{self.prog}: {message}")


def _clean(obj: Any) -> Any:
    """Make ``obj`` strict-JSON: numpy scalars/arrays to Python, NaN/inf to None."""
    try:
        import numpy as np
    except ImportError:  # pragma: no cover
        np = None
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if np is not None:
        if isinstance(obj, np.ndarray):
            return _clean(obj.tolist())
        if isinstance(obj, np.generic):
            return _clean(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="workbench", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, (module, help_) in COMMANDS.items():
        p = sub.add_parser(name, help=help_, description=help_)
        p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
        p.set_defaults(_module=module)
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError as e:
            if e.name != module:
                raise
            p.set_defaults(_missing=True)
            continue
        mod.add_arguments(p)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    want_json = "--json" in argv
    try:
        args = build_parser().parse_args(argv)
        if args.command is None:
            raise ValueError("workbench: a COMMAND is required; see `workbench --help`")
        if getattr(args, "_missing", False):
            raise NotImplementedError(f"command {args.command!r} is not available in this build")
        mod = importlib.import_module(args._module)
        result = mod.run(args, stderr_progress())
        code = 0
    except SystemExit as e:  # --help
        return int(e.code or 0)
    except ValueError as e:
        result, code = {"error": str(e)}, 2
        print(f"error: {e}", file=sys.stderr)
    except KeyboardInterrupt:
        result, code = {"error": "interrupted"}, 1
    except Exception as e:  # a failed computation
        result, code = {"error": f"{type(e).__name__}: {e}"}, 1
        print(f"error: {type(e).__name__}: {e}", file=sys.stderr)
    if result is None:
        return code
    if want_json:
        print(json.dumps(_clean(result), allow_nan=False))
    else:
        for k, v in _clean(result).items():
            print(f"{k}: {json.dumps(v) if isinstance(v, (dict, list)) else v}")
    return code


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
