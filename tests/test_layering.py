"""The package's layering (README, "Python API"), checked on the source's import statements."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "adaptive_rfpt"

#: Layer of each top-level module/subpackage (lower number = lower layer).
LAYERS = {
    # layer 0: shared utilities that import nothing of the package
    "errors": 0,
    "kernels": 0,
    "atomic": 0,
    "budget": 0,
    "declarations": 0,
    "value_words": 0,
    "robots": 1,
    "_robot_files": 1,
    "dynamics": 2,
    "trajectories": 3,
    "disturbances": 3,
    "sensors": 3,
    "controllers": 4,
    "simulation": 5,
}
#: Everything else (plotting, visualization, cli, scenarios, sweeps, ...) is layer 6.
TOP = 6
#: Where Pinocchio (or another dynamics engine) may be imported.
ENGINE_USERS = {"robots", "dynamics", "visualization"}


def _unit(path: Path) -> str:
    rel = path.relative_to(PACKAGE)
    return rel.parts[0].removesuffix(".py")


def _imports(path: Path):
    tree = ast.parse(path.read_text())
    package_parts = ["adaptive_rfpt", *path.relative_to(PACKAGE).parts[:-1]]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package_parts[: len(package_parts) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
                if not node.module:
                    for alias in node.names:
                        yield f"{module}.{alias.name}", node.lineno
                    continue
            else:
                module = node.module or ""
            yield module, node.lineno


SOURCES = sorted(p for p in PACKAGE.rglob("*.py") if p.name != "__main__.py")


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_respect_layers(path):
    unit = _unit(path)
    if unit == "__init__":
        return
    layer = LAYERS.get(unit, TOP)
    for module, line in _imports(path):
        parts = module.split(".")
        if parts[0] in ("pinocchio", "mujoco"):
            assert unit in ENGINE_USERS, f"{path.name}:{line} imports {module} in layer {unit}"
        if parts[0] != "adaptive_rfpt" or len(parts) < 2:
            continue
        target = parts[1]
        if target in ("__version__",) or target == unit:
            continue
        target_layer = LAYERS.get(target, TOP)
        # Layer 0 modules may use each other (errors is their common base).
        assert target_layer < layer or target_layer == layer in (0, TOP), (
            f"{path.relative_to(PACKAGE)}:{line} (layer {layer}, {unit}) imports {module} "
            f"(layer {target_layer})"
        )


def test_controllers_never_import_pinocchio():
    for path in (PACKAGE / "controllers").rglob("*.py"):
        for module, line in _imports(path):
            assert not module.startswith("pinocchio"), f"{path.name}:{line}"


#: What identification may import of the package (it reads result files, writes files).
IDENTIFICATION_USES = {"robots", "dynamics", "trajectories", "simulation.result", "errors",
                       "atomic", "kernels", "identification"}


def test_identification_imports_only_the_layers_below_and_only_cli_and_scenarios_import_it():
    for path in SOURCES:
        unit = _unit(path)
        for module, line in _imports(path):
            parts = module.split(".")
            if parts[0] != "adaptive_rfpt" or len(parts) < 2:
                continue
            if unit == "identification":
                used = parts[1] if parts[1] != "simulation" else ".".join(parts[1:3])
                assert used in IDENTIFICATION_USES, f"{path.name}:{line} imports {module}"
            elif parts[1] == "identification":
                assert unit in ("cli", "scenarios", "__init__"), (
                    f"{path.relative_to(PACKAGE)}:{line} imports {module}")


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE).with_suffix("")
    return ".".join(("adaptive_rfpt", *rel.parts))


def _import_graph() -> dict[str, set[str]]:
    """Module -> the package's modules it imports (at the top or inside a function;
    packages' ``__init__`` left out: they gather, they hold no law)."""
    modules = {_module_name(p) for p in SOURCES if p.name != "__init__.py"}
    graph: dict[str, set[str]] = {}
    for path in SOURCES:
        if path.name == "__init__.py":
            continue
        targets = set()
        for module, _ in _imports(path):
            parts = module.split(".")
            for end in range(len(parts), 1, -1):  # the longest prefix that is a module
                candidate = ".".join(parts[:end])
                if candidate in modules:
                    targets.add(candidate)
                    break
        graph[_module_name(path)] = targets - {_module_name(path)}
    return graph


def test_no_import_cycles_between_modules():
    """Where a thing lives shows what it needs: no two modules import each other,
    directly or around a loop (a lazy import inside a function counts)."""
    graph = _import_graph()
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    cycles = []

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for target in sorted(graph.get(node, ())):
            if state.get(target) == 1:
                cycles.append(path[path.index(target):] + [target])
            elif target not in state:
                visit(target, [*path, target])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)
