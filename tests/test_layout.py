"""The code's layers (docs/architecture.md): every import, local ones included, runs down the layers."""

from __future__ import annotations

import ast
import graphlib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SOURCES = {"morphbench": ROOT / "morphbench", "morphbench.analysis": ROOT / "analysis"}


def _unit(module: str) -> str | None:
    """The package part an import lands in: 'train' for morphbench.train.ppo, 'cli' for morphbench.cli."""
    parts = module.split(".")
    return parts[1] if parts[0] == "morphbench" and len(parts) > 1 else None


def import_graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {}
    for package, folder in SOURCES.items():
        for path in folder.rglob("*.py"):
            relative = path.relative_to(folder).with_suffix("").parts
            source = _unit(".".join((package, *relative)))
            if source is None or source == "__init__":
                continue
            targets = graph.setdefault(source, set())
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                    modules = [node.module]
                    if node.module == "morphbench":
                        modules = [f"morphbench.{alias.name}" for alias in node.names]
                elif isinstance(node, ast.Import):
                    modules = [alias.name for alias in node.names]
                else:
                    continue
                targets |= {unit for unit in map(_unit, modules) if unit not in (None, source, "__init__")}
    return graph


def test_the_packages_import_each_other_without_a_cycle():
    graph = import_graph()
    assert {"env", "train", "evaluate", "sweep", "results", "analysis", "report", "cli"} <= set(graph)
    order = list(graphlib.TopologicalSorter(graph).static_order())  # raises CycleError, naming the cycle
    assert order.index("env") < order.index("train") < order.index("evaluate") < order.index("sweep")


def test_no_import_climbs_to_a_layer_above():
    graph = import_graph()
    above = {
        "terrain": {"env", "train", "evaluate"},
        "env": {"train", "evaluate", "sweep", "report"},
        "train": {"evaluate", "sweep", "results", "report", "cli"},  # what both need about a run is in rundir
        "evaluate": {"sweep", "results", "report", "cli"},
        "analysis": {"report", "results", "sweep", "train", "evaluate"},  # pure functions of tables
        "rundir": {"train", "evaluate", "sweep"},
    }
    climbs = {source: sorted(graph[source] & targets) for source, targets in above.items() if graph[source] & targets}
    assert climbs == {}
