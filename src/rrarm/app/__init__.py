"""The old home of the scenario, sweep, kind and grading modules, kept so that their old names still import.

The modules moved into packages whose names say what they hold (``docs/reference/layout.md``):
``rrarm.app.scenario`` is :mod:`rrarm.config.scenario`, ``rrarm.app.controller_kinds`` is
:mod:`rrarm.kinds.controllers`, ``rrarm.app.grading`` is :mod:`rrarm.grading.grade`, and so on
(:data:`MOVED`). Importing ``rrarm.app.NAME`` gives the moved module itself; nothing inside rrarm imports
this package (``tests/test_layers.py``), so new code uses the new names.
"""

from __future__ import annotations

import importlib
import sys

__all__ = ["MOVED"]

#: Each old module name under ``rrarm.app``, and the module it is now.
MOVED = {
    "kinds": "rrarm.kinds.registry",
    "controller_kinds": "rrarm.kinds.controllers",
    "reference_kinds": "rrarm.kinds.references",
    "environment_kinds": "rrarm.kinds.walls",
    "verdicts": "rrarm.kinds.verdicts",
    "config": "rrarm.config.toml",
    "scenario": "rrarm.config.scenario",
    "scenario_format": "rrarm.config.scenario_format",
    "sweep_format": "rrarm.config.sweep_format",
    "shipped": "rrarm.config.shipped",
    "identification_input": "rrarm.config.identification_input",
    "schema": "rrarm.cli.schemas",
    "format_tables": "rrarm.cli.format_tables",
    "experiment": "rrarm.studies.experiment",
    "batch_runs": "rrarm.studies.batch_runs",
    "sweep": "rrarm.studies.sweep",
    "wall_sweeps": "rrarm.studies.wall_sweeps",
    "identification_sweep": "rrarm.studies.identification_sweep",
    "excitation_scenario": "rrarm.studies.excitation_scenario",
    "paths": "rrarm.studies.paths",
    "parallel": "rrarm.studies.parallel",
    "cluster": "rrarm.studies.cluster",
    "grading": "rrarm.grading.grade",
    "grading_catalogue": "rrarm.grading.catalogue",
    "grading_child": "rrarm.grading.child",
    "grading_class": "rrarm.grading.class_grading",
    "grading_config": "rrarm.grading.config",
    "grading_imports": "rrarm.grading.imports",
    "grading_reference": "rrarm.grading.reference",
    "grading_sandbox": "rrarm.grading.sandbox",
}

# `from rrarm.app.scenario import load_scenario` finds the moved module under its old name in sys.modules.
for _old, _new in MOVED.items():
    _module = importlib.import_module(_new)
    sys.modules[f"{__name__}.{_old}"] = _module
    globals()[_old] = _module
