"""Forbidden imports: which of a submission's parts use a package the assignment does not allow.

A teacher forbids the packages that compute the answer (rrarm itself, the Robotics Toolbox,
Pinocchio, MuJoCo ...). Reading the source finds each part that imports one, inside its body
or through a module-level name bound by such an import, directly or through the file's own
helper functions; such a part scores zero, named. The seven graded functions are not followed
into each other: a controller calling a forbidden mass_matrix is charged nothing for it (the
grader replaces the failed B(q) with its own, as for any failed part). What reading misses
(``importlib.import_module("rr" + "arm")``) the child catches at import time
(:mod:`rrarm.grading.child`).
"""

from __future__ import annotations

import ast

__all__ = ["DEFAULT_FORBIDDEN", "forbidden_uses", "forbidden_message", "star_imports"]

#: Packages that compute the exercise's answer.
DEFAULT_FORBIDDEN = ("rrarm", "roboticstoolbox", "pinocchio", "mujoco", "pybullet", "pydrake")


def forbidden_message(package: str) -> str:
    return f"imports {package}, which this assignment does not allow"


def _root(name: str | None) -> str:
    return (name or "").split(".")[0]


def _imports_in(node, forbidden) -> set:
    found = set()
    for sub in ast.walk(node):
        if isinstance(sub, ast.Import):
            found |= {_root(a.name) for a in sub.names if _root(a.name) in forbidden}
        elif isinstance(sub, ast.ImportFrom) and sub.level == 0 and _root(sub.module) in forbidden:
            found.add(_root(sub.module))
    return found


def forbidden_uses(sources, parts, forbidden) -> dict:
    """``{part: package}`` for every function of ``parts`` that uses a package of ``forbidden``.

    Parameters
    ----------
    sources : list of str
        The file's source, or a notebook's cells (a cell that does not parse is left out).
    parts : sequence of str
        The graded functions' names.
    forbidden : sequence of str
        Top-level package names.
    """
    forbidden = set(forbidden)
    if not forbidden:
        return {}
    bound, functions = {}, {}  # module-level name -> package; function name -> its node
    for source in sources:
        try:
            tree = ast.parse(source)
        except SyntaxError:
            continue
        for node in tree.body:
            if isinstance(node, ast.Import):
                for alias in node.names:
                    if _root(alias.name) in forbidden:
                        bound[alias.asname or _root(alias.name)] = _root(alias.name)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and _root(node.module) in forbidden:
                for alias in node.names:
                    bound[alias.asname or alias.name] = _root(node.module)
            elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                functions[node.name] = node

    def direct(node) -> set:
        names = {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}
        # A graded part taken from a forbidden package (``from rrarm... import mass_matrix``) is charged to that
        # part; another part calling it is graded with rrarm's in its place, as after any failed part.
        return _imports_in(node, forbidden) | {bound[n] for n in (names & set(bound)) - set(parts)}

    def uses(name, seen) -> set:
        node = functions.get(name)
        if node is None or name in seen:
            return set()
        seen.add(name)
        found = direct(node)
        called = {n.id for n in ast.walk(node) if isinstance(n, ast.Name)} & set(functions)
        for helper in called - set(parts):  # the other graded functions are charged on their own
            found |= uses(helper, seen)
        return found

    result = {}
    for part in parts:
        found = uses(part, set())
        if found:
            result[part] = sorted(found)[0]
    return result


def star_imports(sources, forbidden) -> list[str]:
    """The modules of ``forbidden`` packages a file star-imports (``from rrarm.x import *``), in order.

    Parameters
    ----------
    sources : list of str
        The file's source, or a notebook's cells.
    forbidden : sequence of str

    Returns
    -------
    list of str
    """
    found = []
    for source in sources:
        try:
            tree = ast.parse(source)
        except SyntaxError:
            continue
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.ImportFrom)
                and node.level == 0
                and _root(node.module) in set(forbidden)
                and any(a.name == "*" for a in node.names)
            ):
                found.append(node.module)
    return found
