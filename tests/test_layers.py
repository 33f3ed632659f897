"""The package's shape, read from its source with ast (imports inside functions included):
the layers cli -> bench -> env -> ui -> training -> race -> agents -> world ->
raced_tracks -> track, car point one way, nothing imports in a cycle, only racer/ui imports
pyglet, no two classes share a name, and the brains' names are spelled in one place, the
registry."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from racer.agents import registry

ROOT = Path(__file__).parent.parent / "racer"

LAYERS = {
    "racer": 0, "racer.errors": 0,
    "racer.files": 1, "racer.presets": 1, "racer.numba_cache": 1,
    "racer.car": 2,
    "racer.track": 3,
    "racer.raced_tracks": 4,
    "racer.world": 5, "racer.reward": 5,
    "racer.config": 6,
    "racer.agents": 7,
    "racer.race": 8,
    "racer.training": 9,
    "racer.ui": 10,
    "racer.env": 11,
    "racer.bench": 12,
    "racer.cli": 13, "racer.__main__": 14,
}
"""Each module's layer (by its longest listed prefix): a module imports only from its own
layer or below, and within its own layer only from its own package."""


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in sorted(ROOT.rglob("*.py"))}


def imports(path: Path) -> set[str]:
    """Every module path imports, at the top or in a function (but not in an ``if
    TYPE_CHECKING:`` block, which never runs): racer's own resolved to the module itself
    (``from racer.agents import registry`` -> racer.agents.registry)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and getattr(node.test, "id", "") == "TYPE_CHECKING":
            node.body = []
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                found.add(sub if sub in MODULES else node.module)
    return found


GRAPH = {name: {m for m in imports(path) if m in MODULES} for name, path in MODULES.items()}


def layer(module: str) -> tuple[int, str]:
    prefix = max((p for p in LAYERS if module == p or module.startswith(p + ".")), key=len)
    return LAYERS[prefix], prefix


def test_every_module_has_a_layer():
    assert all(layer(m) for m in MODULES)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_imports_point_down_the_layers(module):
    rank, package = layer(module)
    for target in GRAPH[module]:
        target_rank, target_package = layer(target)
        assert target_rank < rank or (target_rank == rank and target_package == package), (
            f"{module} (layer {rank}) imports {target} (layer {target_rank})")


def test_no_import_cycle():
    done: set[str] = set()

    def visit(module: str, path: list[str]) -> None:
        if module in path:
            cycle = path[path.index(module):] + [module]
            raise AssertionError("import cycle: " + " -> ".join(cycle))
        if module in done:
            return
        for target in sorted(GRAPH[module]):
            if target != module:
                visit(target, path + [module])
        done.add(module)

    for module in sorted(MODULES):
        visit(module, [])


def test_only_the_ui_imports_pyglet():
    outside = [m for m, p in MODULES.items() if not m.startswith("racer.ui")
               and any(i == "pyglet" or i.startswith("pyglet.") for i in imports(p))]
    assert outside == []


def test_no_two_classes_share_a_name():
    where: dict[str, list[str]] = {}
    for module, path in MODULES.items():
        for node in ast.parse(path.read_text()).body:
            if isinstance(node, ast.ClassDef):
                where.setdefault(node.name, []).append(module)
    assert {name: found for name, found in where.items() if len(found) > 1} == {}


ALSO_MEANT = {("racer.env", "human"): "gymnasium's render mode",
              ("racer.cli.bench", "td3"): "the name of a benchmark (racer bench td3)",
              ("racer.ui.pages.settings", "td3"): "the config table [td3] of a setting",
              ("racer.race.lineup", "pursuit"): "the pursuit driver's name in a race"}
"""Where a brain's name is spelled for something else, and what."""


def test_brain_names_are_spelled_only_in_the_registry():
    names = set(registry.names())
    spelled = {(m, node.value) for m, p in MODULES.items() if m != "racer.agents.registry"
               for node in ast.walk(ast.parse(p.read_text()))
               if isinstance(node, ast.Constant) and node.value in names}
    assert spelled <= set(ALSO_MEANT)
