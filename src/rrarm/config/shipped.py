"""The scenario files rrarm ships: the exercise's two cases, the studies and the sweeps.

They live in the repository's ``scenarios/`` folder, where users see and
edit them. A wheel (``pip install .``) carries a copy inside the package as
``rrarm/scenarios/``; an editable install (``pip install -e .``) runs the
package from ``src/rrarm`` in the checkout, where no such copy exists, so
the checkout's own ``scenarios/`` two levels up is used. Both are tested
(``tests/test_install.py``).
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from .scenario import ScenarioError

__all__ = [
    "EXERCISE_SCENARIOS",
    "shipped_scenarios_folder",
    "exercise_scenario_path",
    "shipped_schema_path",
    "checkout_schema_path",
]

#: The exercise's two cases, in the order ``rrarm demo`` runs them.
EXERCISE_SCENARIOS = ("horizontal", "vertical")


def _candidates(folder: str = "scenarios") -> list[Path]:
    package = Path(str(files("rrarm")))
    # Installed wheel: rrarm/<folder>. Editable install or source tree: src/rrarm -> the checkout's <folder>/.
    return [package / folder, package.parent.parent / folder]


def shipped_schema_path(name: str) -> Path | None:
    """The JSON Schema file of a format the installation ships ("scenario", "sweep", "grading"), or None.

    The shipped scenarios' ``#:schema`` lines name it relative to themselves; files rrarm writes elsewhere
    name it by this path.
    """
    for folder in _candidates("schemas"):
        path = folder / f"{name}.schema.json"
        if path.is_file():
            return path
    return None


def checkout_schema_path(name: str) -> Path | None:
    """The JSON Schema of a format in a source checkout (an editable install), or None for an installed wheel.

    What a file rrarm writes may name on its ``#:schema`` line: a path into an environment's site-packages would
    change with the environment and mean nothing to the next reader of the file.
    """
    path = shipped_schema_path(name)
    if path is None or any(part in ("site-packages", "dist-packages") for part in path.parts):
        return None
    return path


def shipped_scenarios_folder() -> Path:
    """The folder holding the shipped scenarios (``horizontal.toml``, ``vertical.toml``, ``studies/``, ``sweeps/``).

    Returns
    -------
    Path

    Raises
    ------
    ScenarioError
        If neither the installed copy nor a source checkout's folder holds them.
    """
    candidates = _candidates()
    for folder in candidates:
        if all((folder / f"{name}.toml").is_file() for name in EXERCISE_SCENARIOS):
            return folder
    looked = " and ".join(str(c) for c in candidates)
    raise ScenarioError(
        f"rrarm's shipped scenarios are missing from this installation (looked in {looked}); "
        "reinstall it with `pip install rrarm` or `pip install -e .` in a checkout"
    )


def exercise_scenario_path(name: str) -> Path:
    """Path of a shipped exercise scenario file.

    Parameters
    ----------
    name : {"horizontal", "vertical"}

    Returns
    -------
    Path

    Examples
    --------
    >>> exercise_scenario_path("vertical").name
    'vertical.toml'
    """
    if name not in EXERCISE_SCENARIOS:
        raise ValueError(f"no shipped scenario {name!r}; choose one of {', '.join(EXERCISE_SCENARIOS)}")
    return shipped_scenarios_folder() / f"{name}.toml"
