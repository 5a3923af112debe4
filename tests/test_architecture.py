"""The package's layering, read from its source: no import cycles between modules (function-level
imports included), and each sub-package imports only the layers below it.

    gnss                                    lowest: constants, time, frames, orbits, LNAV
    io                                      file formats (may use gnss)
    receiver, positioning, sim              the stages (each may use gnss and io, not one another)
    analysis                                statistics and theory over the stages' results
    config                                  every stage's configuration record from and to TOML
    runs                                    one function per arrow of the data flow (may use every stage)
    cli                                     the commands (on top)

`indoorgnss` itself, `indoorgnss.errors` and the Rust extension `indoorgnss._core` are below everything.
The `track` and `rr` commands call runs: what they take from the stages is configuration records only.
"""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "python" / "indoorgnss"
BASE = {"indoorgnss", "errors", "_core"}
"""Modules every layer may import."""
STAGES = {"receiver", "positioning", "sim"}
ALLOWED = {
    "gnss": {"gnss"},
    "io": {"gnss", "io"},
    **{stage: {"gnss", "io", stage} for stage in STAGES},
    "analysis": {"gnss", "io", *STAGES, "analysis"},
    "config": {"gnss", "io", *STAGES, "config"},
    "runs": {"gnss", "io", *STAGES, "analysis", "config", "runs"},
    "cli": {"gnss", "io", *STAGES, "analysis", "config", "runs", "cli"},
}
"""The sub-packages each sub-package may import."""
RUN_COMMANDS = ("indoorgnss.cli.track", "indoorgnss.cli.rr")


def _modules() -> dict[str, Path]:
    """Every module of the package by dotted name (a package by its own name)."""
    modules = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        modules[".".join(parts)] = path
    return modules


MODULES = _modules()


def _imports(name: str) -> dict[str, set[str]]:
    """What module `name` imports from the package, anywhere in its source (function-level imports too):
    {imported module: names taken from it} ("indoorgnss._core" stands for the extension)."""
    path = MODULES[name]
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: dict[str, set[str]] = {}
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "indoorgnss":
                    found.setdefault(alias.name, set())
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                module = f"{base}.{node.module}" if node.module else base
            else:
                module = node.module or ""
            if module.split(".")[0] != "indoorgnss":
                continue
            for alias in node.names:
                submodule = f"{module}.{alias.name}"
                if submodule in MODULES or submodule == "indoorgnss._core":
                    found.setdefault(submodule, set())
                else:
                    found.setdefault(module, set()).add(alias.name)
    return found


GRAPH = {name: set(_imports(name)) - {name} for name in MODULES}


def _layer(module: str) -> str:
    """The sub-package of a module ("indoorgnss.receiver.tracking" → "receiver"), or its own name for
    `indoorgnss`, `indoorgnss.errors` and `indoorgnss._core`."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for target in graph.get(node, ()):
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                components.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return components


def test_the_import_graph_is_read_from_the_source():
    assert "indoorgnss.io.ion_metadata" in GRAPH["indoorgnss.io.ifdata"]
    assert "indoorgnss._core" in GRAPH["indoorgnss.receiver.block_processing"]


def test_no_import_cycles_between_modules():
    assert _cycles(GRAPH) == []


def test_no_import_cycles_between_sub_packages():
    packages: dict[str, set[str]] = {}
    for module, targets in GRAPH.items():
        packages.setdefault(_layer(module), set()).update(_layer(t) for t in targets if _layer(t) != _layer(module))
    assert _cycles(packages) == []


def test_every_sub_package_has_a_place_in_the_layering():
    layers = {_layer(module) for module in MODULES} - BASE
    assert layers <= set(ALLOWED), f"add {sorted(layers - set(ALLOWED))} to ALLOWED"


@pytest.mark.parametrize("module", sorted(MODULES))
def test_each_module_imports_only_the_layers_below_it(module):
    layer = _layer(module)
    if layer in BASE:
        allowed = BASE
    else:
        allowed = ALLOWED[layer] | BASE
    wrong = sorted(target for target in GRAPH[module] if _layer(target) not in allowed)
    assert wrong == [], f"{module} ({layer}) may import only {sorted(allowed)}"


def test_the_receiver_does_not_import_positioning():
    wrong = [
        (module, target)
        for module, targets in GRAPH.items()
        if _layer(module) == "receiver"
        for target in targets
        if _layer(target) == "positioning"
    ]
    assert wrong == []


@pytest.mark.parametrize("command", RUN_COMMANDS)
def test_the_run_commands_take_only_configuration_records_from_the_stages(command):
    """They call runs/ for the work: every name they import from a stage is a class (a record or an enum
    of its configuration), none a function."""
    for module, names in _imports(command).items():
        if _layer(module) not in STAGES | {"analysis"}:
            continue
        assert names, f"{command} imports the module {module}: take its configuration records by name"
        imported = importlib.import_module(module)
        functions = sorted(n for n in names if not isinstance(getattr(imported, n), type))
        assert functions == [], f"{command} calls {module}.{functions}: call indoorgnss.runs instead"
