"""The package's import rules (README, "Architecture"), checked on the source itself.

Layers, bottom first; a module may import its own layer and the layers below it only. Also: no
import circle between modules, no private name imported from another module, and few imports
of our own modules inside functions (each one there on purpose).
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "meshlab_smooth"

#: top-level module or subpackage -> layer (README's table)
LAYERS = {
    "jit": 1, "hashset": 1, "errors": 1, "predicates": 1,
    "surface": 2,
    "flips": 3, "delaunay": 3,
    "smoothing": 4, "remeshing": 4, "tet": 4,
    "quality": 5,
    "io": 6, "samples": 6,
    "filters": 7,
    "cli": 8, "batch": 8, "study": 8, "warmup": 8,
    "__init__": 9, "__main__": 9,
}
MAX_FUNCTION_LEVEL_IMPORTS = 20


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _layer(module: str) -> int:
    parts = module.split(".")
    return LAYERS["__init__"] if len(parts) == 1 else LAYERS[parts[1]]


def _imports(module: str, path: Path):
    """(target module, imported names, at module level?) of every import of our own modules."""
    tree = ast.parse(path.read_text(), str(path))
    top = set(map(id, tree.body))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            names = [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            target, names = node.names[0].name, []
        else:
            continue
        if target == "meshlab_smooth" or target.startswith("meshlab_smooth."):
            yield target, names, id(node) in top


def _resolve(target: str, names: list[str], modules: dict) -> list[str]:
    """``from package import submodule`` imports the submodule."""
    subs = [f"{target}.{n}" for n in names if f"{target}.{n}" in modules]
    return subs or [target]


def test_imports_run_downward_only():
    modules = _modules()
    upward = []
    for module, path in modules.items():
        for target, names, _ in _imports(module, path):
            for t in _resolve(target, names, modules):
                if _layer(t) > _layer(module):
                    upward.append(f"{module} (layer {_layer(module)}) imports {t} (layer {_layer(t)})")
    assert not upward, "\n".join(upward)


def test_no_import_circle():
    modules = _modules()
    graph = {m: set() for m in modules}
    for module, path in modules.items():
        for target, names, top in _imports(module, path):
            if top:
                graph[module] |= {t for t in _resolve(target, names, modules) if t in modules and t != module}
    # a package's __init__ importing its own submodules is not a circle
    for m in graph:
        graph[m] = {t for t in graph[m] if not m.startswith(t + ".")}
    state, stack, cycles = {}, [], []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for t in graph[m]:
            if state.get(t) == 1:
                cycles.append(stack[stack.index(t):] + [t])
            elif t not in state:
                visit(t)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)
    assert not cycles, "\n".join(" -> ".join(c) for c in cycles)


def test_no_private_names_across_modules():
    modules = _modules()
    # a package's private submodule (``from . import _rational``) is the package's own business
    private = [f"{module} imports {n} from {target}" for module, path in modules.items()
               for target, names, _ in _imports(module, path) if target != module
               for n in names if n.startswith("_") and not n.startswith("__")
               and not (f"{target}.{n}" in modules and module.startswith(target + "."))]
    assert not private, "\n".join(private)


def test_few_function_level_imports_of_our_modules():
    modules = _modules()
    inner = [f"{module}: {target}" for module, path in modules.items()
             for target, _, top in _imports(module, path) if not top]
    assert len(inner) <= MAX_FUNCTION_LEVEL_IMPORTS, "\n".join(inner)


def test_every_module_has_a_layer():
    # a new top-level module or subpackage must be placed in the table above (and in the README)
    tops = {m.split(".")[1] for m in _modules() if "." in m}
    assert tops <= set(LAYERS), sorted(tops - set(LAYERS))
