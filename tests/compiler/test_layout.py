"""The compiler's layout (README, "Layout"; docs/planning.md): layers that only import
downward (the import-linter contract in pyproject.toml), no import cycle
between modules, and no long module without a reason at its top."""

from __future__ import annotations

from pathlib import Path

import grimp
import networkx as nx
from importlinter.cli import lint_imports

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "compiler" / "plancc"
LONG = 400   # lines


def import_graph() -> nx.DiGraph:
    g = grimp.build_graph("plancc")
    out = nx.DiGraph()
    for m in g.modules:
        out.add_node(m)
        for i in g.find_modules_directly_imported_by(m):
            out.add_edge(m, i)
    return out


def test_the_layer_contract_is_kept():
    assert lint_imports(config_filename=str(ROOT / "pyproject.toml")) == 0


def test_no_import_cycle_between_modules():
    cycles = sorted(nx.simple_cycles(import_graph()), key=len)
    assert cycles == [], f"import cycles, shortest first: {cycles[:5]}"


def test_the_graph_sees_function_level_imports():
    # the cycle check is only as good as the graph: plancc.cli.compile imports
    # plancc.calibration.trials inside a function only
    assert import_graph().has_edge("plancc.cli.compile", "plancc.calibration.trials")


def test_no_long_module_without_a_reason():
    long = []
    for f in sorted(PACKAGE.rglob("*.py")):
        text = f.read_text(encoding="utf-8")
        if text.count("\n") > LONG and f"Longer than {LONG} lines:" not in text[:3000]:
            long.append(f"{f.relative_to(ROOT)} ({text.count(chr(10))} lines)")
    assert long == []
