"""The layers of tools/frictionfmu, read from its import statements (module level AND inside functions).

Every ``import``/``from ... import`` of one of our modules is an edge, wherever it stands (``ast.walk``
over the whole file). The graph must be acyclic, every edge must go to the same or a lower layer, and an
import inside a function is allowed only for a heavy optional dependency, with a comment saying so.
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "tools" / "frictionfmu"

# Lowest first; a module may import modules of its own layer or below (never above).
LAYERS: list[set[str]] = [
    {"scenario", "scenario_reader", "signals", "sweep_spec", "tables", "parallel", "inputs", "ssp_format", "analytic",
     "resources", "streaming", "sinks", "scratch"},
    {"fmu", "checks"},
    {"plan", "validation", "fmu_design", "bundle"},
    {"master"},
    {"native"},
    {"simulation"},
    {"sweep", "plots", "ssp", "ssp_import", "design_text", "charts", "container"},
    {"analyses", "sweep_study"},
    {"runner"},
    {"report"},
    {"cli"},
]
LAZY_ALLOWED = {"distributed", "pyarrow"}  # heavy optional dependencies (see the comments at their imports)


def _modules() -> dict[str, Path]:
    out = {}
    for p in PKG.rglob("*.py"):
        parts = list(p.relative_to(PKG).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


@functools.cache
def _graph() -> tuple[dict[str, set[str]], list[tuple[str, int, str]]]:
    mods = _modules()
    edges: dict[str, set[str]] = {m: set() for m in mods}
    lazy: list[tuple[str, int, str]] = []
    for name, path in mods.items():
        pkg = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
        if name == "":
            pkg = []
        tree = ast.parse(path.read_text())
        top = {id(n) for n in tree.body}
        for node in ast.walk(tree):
            if not isinstance(node, (ast.Import, ast.ImportFrom)):
                continue
            targets: list[str] = []
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = pkg[: len(pkg) - (node.level - 1)] if node.level > 1 else list(pkg)
                    mod = ".".join([*base, *([node.module] if node.module else [])])
                elif (node.module or "").startswith("frictionfmu"):
                    mod = (node.module or "").removeprefix("frictionfmu").lstrip(".")
                else:
                    mod = None
                if mod is not None:
                    for a in node.names:
                        sub = f"{mod}.{a.name}" if mod else a.name
                        targets.append(sub if sub in mods else mod)
                ext = None if node.level or mod is not None else (node.module or "").split(".")[0]
            else:
                targets = [a.name.removeprefix("frictionfmu").lstrip(".") for a in node.names
                           if a.name.startswith("frictionfmu")]
                ext = node.names[0].name.split(".")[0]
            edges[name].update(t for t in targets if t in mods and t != name)
            if id(node) not in top:
                lazy.append((name, node.lineno, ext or "frictionfmu"))
    return edges, lazy


def _layer(mod: str) -> int:
    head = mod.split(".")[0]
    for i, layer in enumerate(LAYERS):
        if head in layer:
            return i
    raise AssertionError(f"module {mod!r} is in no layer: add it to LAYERS")


def test_no_import_cycle_counting_imports_inside_functions() -> None:
    edges, _ = _graph()
    state: dict[str, int] = {}

    def visit(m: str, path: list[str]) -> None:
        state[m] = 1
        for n in sorted(edges[m]):
            assert state.get(n) != 1, f"import cycle: {' -> '.join([*path, m, n])}"
            if n not in state:
                visit(n, [*path, m])
        state[m] = 2

    for m in sorted(edges):
        if m not in state:
            visit(m, [])
    assert len(edges) > 30 and sum(map(len, edges.values())) > 60  # the graph was read


def test_imports_go_down_the_layers() -> None:
    edges, _ = _graph()
    bad = [f"{a} (layer {_layer(a)}) imports {b} (layer {_layer(b)})" for a in sorted(edges) if a
           for b in sorted(edges[a]) if b and _layer(b) > _layer(a)]
    assert not bad, "\n".join(bad)


def test_imports_inside_functions_only_for_heavy_optional_dependencies() -> None:
    _, lazy = _graph()
    mods = _modules()
    bad = []
    for mod, line, ext in lazy:
        text = mods[mod].read_text().splitlines()
        near = " ".join(text[max(0, line - 3):line])  # the import line and the two above it
        if ext not in LAZY_ALLOWED or "lazy" not in near:
            bad.append(f"{mod}:{line} imports {ext} inside a function")
    assert not bad, "\n".join(bad)
    assert {ext for _, _, ext in lazy} <= LAZY_ALLOWED
