"""No import circles in solvers/optimize, solvers/fe or solvers as a whole (issue 17): the graph of every import statement
(module level and inside functions, relative ones resolved) between its modules is acyclic."""
import ast
from pathlib import Path

import networkx as nx

ROOT = Path(__file__).resolve().parents[1]


def _module(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph(package: str) -> nx.DiGraph:
    base = ROOT / Path(*package.split("."))
    files = sorted(base.rglob("*.py"))
    mods = {_module(f): f for f in files}
    g = nx.DiGraph()
    g.add_nodes_from(mods)
    for mod, f in mods.items():
        pkg = mod if f.name == "__init__.py" else mod.rsplit(".", 1)[0]
        for node in ast.walk(ast.parse(f.read_text())):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    up = pkg.split(".")
                    up = up[:len(up) - (node.level - 1)]
                    src = ".".join(up + ([node.module] if node.module else []))
                else:
                    src = node.module or ""
                # "from pkg import mod" imports the module mod; "from mod import name" imports mod
                subs = [f"{src}.{a.name}" for a in node.names if f"{src}.{a.name}" in mods]
                targets = subs if len(subs) == len(node.names) else [src] + subs
            for t in targets:
                if t in mods and t != mod:
                    g.add_edge(mod, t)
    return g


def test_solvers_optimize_has_no_import_circle():
    g = import_graph("solvers.optimize")
    assert "solvers.optimize.families.ccm_fe" in g and "solvers.optimize.fe_family" not in g
    cycles = list(nx.simple_cycles(g))
    assert cycles == [], f"import circles: {cycles}"


def test_solvers_fe_and_all_of_solvers_have_no_import_circle():
    g = import_graph("solvers.fe")
    # the result types live in results.py; calculix.py no longer imports the solver back
    assert "solvers.fe.results" in g and not g.has_edge("solvers.fe.calculix", "solvers.fe.solver")
    assert list(nx.simple_cycles(g)) == []
    assert list(nx.simple_cycles(import_graph("solvers"))) == []


def test_the_check_finds_a_circle():
    g = nx.DiGraph([("a", "b"), ("b", "a")])
    assert list(nx.simple_cycles(g))
