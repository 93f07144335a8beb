"""The package's layers: imports point one way, and no modules import each other in a loop.

Read from the source with ``ast``, so an import anywhere in a module counts,
also one inside a function (a lazy import is still a dependency). The one
exception is the display hooks of result objects (``_repr_html_``,
``animate``), which may reach the display layer and the verdict they show
(``rrarm.kinds.verdicts``; ``../shared/STYLE.md``).
"""

import ast
from pathlib import Path


import rrarm

PACKAGE = Path(rrarm.__file__).resolve().parent

#: Lowest first; a module may import its own layer and the ones before it.
LAYERS = ("model", "control", "sim", "compiled", "analysis", "kinds", "config", "studies", "viz", "io", "grading", "cli", "app")
#: Methods of result objects that may import the display layer lazily.
DISPLAY_HOOKS = {"_repr_html_", "animate"}


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def layer_of(module: str) -> str | None:
    """The layer of ``rrarm.<layer>...``; None for the package's face (rrarm, rrarm.__main__)."""
    parts = module.split(".")
    if len(parts) == 1 or parts[1] == "__main__":
        return None
    return parts[1]


def imported_modules(path: Path, module: str):
    """(imported rrarm module, line, inside a display hook) for every import in the file."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]

    def visit(node, in_hook):
        for child in ast.iter_child_nodes(node):
            hook = in_hook or (isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)) and child.name in DISPLAY_HOOKS)
            if isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")
                    base = base[: len(base) - (child.level - 1)]
                    target = ".".join(base + ([child.module] if child.module else []))
                else:
                    target = child.module or ""
                if target.split(".")[0] == "rrarm":
                    # `from . import x` may name a submodule: count it as the submodule.
                    for alias in child.names:
                        candidate = f"{target}.{alias.name}"
                        known = (PACKAGE.parent / Path(*candidate.split("."))).with_suffix(".py").exists() or \
                            (PACKAGE.parent / Path(*candidate.split("."))).is_dir()  # fmt: skip
                        yield (candidate if known else target), child.lineno, hook
            elif isinstance(child, ast.Import):
                for alias in child.names:
                    if alias.name.split(".")[0] == "rrarm":
                        yield alias.name, child.lineno, hook
            yield from visit(child, hook)

    yield from visit(tree, False)


def graph():
    modules = {module_name(p): p for p in PACKAGE.rglob("*.py")}
    return modules, {m: list(imported_modules(p, m)) for m, p in modules.items()}


def test_every_module_belongs_to_a_layer():
    modules, _ = graph()
    strays = [m for m in modules if layer_of(m) not in (*LAYERS, None)]
    assert strays == [], f"modules outside the layers {LAYERS}: {strays}"


def direction_violations(imports):
    """One line per import that points up the layers (or at the package's face from inside)."""
    against = []
    for module, targets in imports.items():
        source = layer_of(module)
        for target, line, in_hook in targets:
            if target == "rrarm" and source is not None:
                against.append(f"{module}:{line} imports the package's face (rrarm) from inside")
                continue
            if source is None or target == "rrarm":
                continue
            wanted = layer_of(target)
            # A result's display hook draws (viz) and shows the one verdict, rrarm.verify's (kinds.verdicts).
            if in_hook and (wanted == "viz" or target == "rrarm.kinds.verdicts"):
                continue
            if LAYERS.index(wanted) > LAYERS.index(source):
                against.append(f"{module}:{line} ({source}) imports {target} ({wanted})")
    return against


def import_cycles(imports, modules):
    """Every loop of modules importing each other (display hooks aside), as lists of names."""
    edges = {m: {t for t, _, hook in targets if not hook and t in modules and t != m} for m, targets in imports.items()}
    cycles, state, stack = [], {}, []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(edges[node]):
            if state.get(nxt) == "open":
                cycles.append(stack[stack.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = "done"

    for node in sorted(edges):
        if node not in state:
            visit(node)
    return cycles


def test_imports_point_down_the_layers():
    _, imports = graph()
    against = direction_violations(imports)
    assert against == [], "imports against the direction " + " -> ".join(LAYERS) + ":\n" + "\n".join(against)


def test_no_modules_import_each_other_in_a_loop():
    modules, imports = graph()
    cycles = import_cycles(imports, modules)
    assert cycles == [], "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_the_checks_catch_an_upward_import_and_a_loop():
    # The old flat package's loop, rebuilt in layers: result -> notebook at module level is both.
    imports = {
        "rrarm.sim.result": [("rrarm.viz.notebook", 1, False)],
        "rrarm.viz.notebook": [("rrarm.viz.figures", 1, False)],
        "rrarm.viz.figures": [("rrarm.sim.result", 1, False)],
        "rrarm.studies.experiment": [("rrarm.viz.notebook", 9, True), ("rrarm", 3, False)],
    }
    assert direction_violations(imports) == [
        "rrarm.sim.result:1 (sim) imports rrarm.viz.notebook (viz)",
        "rrarm.studies.experiment:3 imports the package's face (rrarm) from inside",
    ]
    assert import_cycles(imports, set(imports)) == [["rrarm.sim.result", "rrarm.viz.notebook", "rrarm.viz.figures",
                                                      "rrarm.sim.result"]]  # fmt: skip
    # The same import inside a display hook is allowed and opens the loop.
    imports["rrarm.sim.result"] = [("rrarm.viz.notebook", 1, True)]
    assert direction_violations(imports)[:1] != ["rrarm.sim.result:1 (sim) imports rrarm.viz.notebook (viz)"]
    assert import_cycles(imports, set(imports)) == []


def test_nothing_inside_rrarm_imports_the_old_names():
    # rrarm.app only keeps the moved modules' old names importable for users; the package itself uses the new ones.
    _, imports = graph()
    users = [f"{module}:{line}" for module, targets in imports.items() if not module.startswith("rrarm.app")
             for target, line, _ in targets if target == "rrarm.app" or target.startswith("rrarm.app.")]
    assert users == []


def test_the_old_module_names_still_import_the_moved_modules():
    import rrarm.config.scenario
    import rrarm.kinds.controllers
    from rrarm.app.controller_kinds import CONTROLLERS
    from rrarm.app.scenario import load_scenario

    assert CONTROLLERS is rrarm.kinds.controllers.CONTROLLERS and load_scenario is rrarm.config.scenario.load_scenario


def test_the_hybrid_checks_still_import_from_where_they_were():
    import rrarm.analysis.hybrid
    from rrarm.analysis.interaction import RELEASE_TIME_TOLERANCE, hybrid_checks

    assert hybrid_checks is rrarm.analysis.hybrid.hybrid_checks
    assert RELEASE_TIME_TOLERANCE == rrarm.analysis.hybrid.RELEASE_TIME_TOLERANCE
