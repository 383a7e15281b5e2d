"""The package's layers: every import points down (or within a layer), and no module
imports itself back through a cycle. Read from the source with ``ast``: nothing runs."""

import ast
from pathlib import Path

import spherebot_mj

ROOT = Path(spherebot_mj.__file__).parent
# bottom to top; a module may import from its own layer and from those before it
LAYERS = [
    {"_version", "errors", "so3", "paths", "ground", "heightfield"},  # the floor: formulas, a field read
    {"measures"},
    {"actuation"},  # where the torque comes from (body torques, reaction wheels): plain physics
    {"control", "sensing"},  # laws are plain functions; a scenario names one and validates its parameters
    {"scenario"},
    {"sim"},
    {"checks"},
    {"validation", "sweeps"},
    {"report", "video"},
    {"api"},  # the public functions; the command line is a thin layer over them
    {"cli"},
]
RANK = {name: i for i, layer in enumerate(LAYERS) for name in layer}


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _runtime_nodes(tree: ast.AST):
    """Every node of ``tree`` but those under ``if TYPE_CHECKING:`` (imports for type
    annotations only: no dependency at run time, no cycle)."""
    stack = [tree]
    while stack:
        node = stack.pop()
        yield node
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and getattr(child.test, "id", None) == "TYPE_CHECKING":
                stack.extend(child.orelse)
                continue
            stack.append(child)


def _imports(path: Path) -> set[str]:
    """The spherebot_mj modules (dotted) that ``path`` imports at run time, at any depth."""
    me = _module_name(path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    out = set()
    for node in _runtime_nodes(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("spherebot_mj")}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if not target.startswith("spherebot_mj"):
                continue
            for a in node.names:  # "from .. import so3" names a module, not an attribute
                sub = f"{target}.{a.name}"
                found = (ROOT.parent / Path(*sub.split("."))).with_suffix(".py").exists() or (
                    ROOT.parent / Path(*sub.split(".")) / "__init__.py").exists()
                out.add(sub if found else target)
    return out


def _graph() -> dict[str, set[str]]:
    return {_module_name(p): _imports(p) for p in ROOT.rglob("*.py")}


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def test_every_module_is_in_a_layer():
    missing = {_layer(m) for m in _graph()} - set(RANK) - {"__init__"}
    assert not missing, f"add these to LAYERS: {missing}"


def _upward(graph: dict[str, set[str]]) -> list[str]:
    out = []
    for module, deps in graph.items():
        if _layer(module) == "__init__":
            continue  # the package root is the public face: it may gather every layer
        for dep in deps:
            if _layer(dep) == "__init__":
                out.append(f"{module} imports the package root (import from its module)")
            elif RANK[_layer(dep)] > RANK[_layer(module)]:
                out.append(f"{module} -> {dep}")
    return sorted(out)


def _cycle(graph: dict[str, set[str]]) -> list[str]:
    """One import cycle of ``graph`` as a path (first == last), or []."""
    state: dict[str, int] = {}

    def visit(m: str, path: list[str]) -> list[str]:
        state[m] = 1
        for dep in sorted(graph.get(m, ())):
            if dep == m or dep not in graph:
                continue
            if state.get(dep) == 1:
                return path[path.index(dep):] + [dep]
            if dep not in state:
                found = visit(dep, path + [dep])
                if found:
                    return found
        state[m] = 2
        return []

    for m in sorted(graph):
        if m not in state:
            found = visit(m, [m])
            if found:
                return found
    return []


def test_imports_point_down():
    upward = _upward(_graph())
    assert not upward, "imports from a higher layer:\n" + "\n".join(upward)


def test_no_import_cycle():
    cycle = _cycle(_graph())
    assert not cycle, "import cycle: " + " -> ".join(cycle)


def test_the_reader_sees_the_imports_that_exist():
    g = _graph()
    assert "spherebot_mj.sim.closed_loop" in g["spherebot_mj.sim.run"]  # lazy, inside a function
    assert "spherebot_mj.errors" in g["spherebot_mj.cli.main"]
    assert "spherebot_mj.validation.study" in g["spherebot_mj.validation.analysis"]
    assert "spherebot_mj.so3" in g["spherebot_mj.sim.closed_loop"]  # "from .. import so3"
    assert "spherebot_mj.scenario" not in g["spherebot_mj.control.sensing"]  # TYPE_CHECKING only


def test_the_checks_catch_an_upward_import_and_a_cycle():
    g = _graph()
    g["spherebot_mj.sim.model"] = g["spherebot_mj.sim.model"] | {"spherebot_mj.report.build"}
    assert "spherebot_mj.sim.model -> spherebot_mj.report.build" in _upward(g)
    g["spherebot_mj.scenario.fields"] = g["spherebot_mj.scenario.fields"] | {"spherebot_mj.scenario.core"}
    cycle = _cycle(g)
    assert cycle[0] == cycle[-1] and "spherebot_mj.scenario.fields" in cycle
