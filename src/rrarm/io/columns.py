"""What each column of every table rrarm writes means: a data dictionary beside each CSV.

``timeseries.csv`` gets ``timeseries.columns.json``, a sweep's ``runs.csv``
gets ``runs.columns.json``, and so on: for every column its name, its unit
(SI; "" for a pure number, "1" for a count or flag) and its meaning in a line,
and ``relative_error`` true for a column that holds a relative error (a sweep's
``model_m1`` is 0.2 for a model 20 % heavier, not a mass). The meanings come
from the declarations the tables are built from (the sweep file's keys, the
metric columns, the base parameters), so a column and its description cannot
drift apart; a column none of them knows is described from rrarm's naming
convention (a unit as the name's suffix) and marked ``described_by_suffix``.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from ..analysis.metrics import METRIC_COLUMNS
from ..config.sweep_format import GRID_KEYS
from ..model.uncertainty import LINK_ERROR_PARAMETERS
from ..model.regressor import BASE_PARAMETERS, BASE_UNITS

__all__ = ["COLUMNS_SCHEMA", "describe_column", "columns_document", "write_columns", "columns_file_name"]

#: The sidecar's schema.
COLUMNS_SCHEMA = "rrarm.columns/1"

_AXES = {"1": "joint 1", "2": "joint 2"}

#: The time series' own columns (:data:`rrarm.sim.result.CSV_COLUMNS`): name -> (unit, meaning).
TIMESERIES_COLUMNS = {
    "t": ("s", "time of the sample"),
    **{f"q{j}": ("rad", f"angle of {_AXES[j]}") for j in "12"},
    **{f"qd{j}": ("rad/s", f"rate of {_AXES[j]}") for j in "12"},
    **{f"tau{j}": ("N m", f"torque applied at {_AXES[j]}, after any saturation") for j in "12"},
    "x": ("m", "tip position, x"),
    "y": ("m", "tip position, y"),
    "x_ref": ("m", "reference position, x"),
    "y_ref": ("m", "reference position, y"),
    "xd": ("m/s", "tip velocity, x"),
    "yd": ("m/s", "tip velocity, y"),
    "xd_ref": ("m/s", "reference velocity, x"),
    "yd_ref": ("m/s", "reference velocity, y"),
    "ex": ("m", "task error x_ref - x"),
    "ey": ("m", "task error y_ref - y"),
}
#: A law's state columns after them: name -> (unit, meaning).
STATE_COLUMNS = {
    **{
        f"{p}_hat": (unit, f"the adaptive law's estimate of the base parameter {p}")
        for p, unit in zip(BASE_PARAMETERS, BASE_UNITS)
    },
    "force_error_integral": ("N s", "the force loop's integral of f_d - f along the wall's normal"),
    "xt": ("m", "the admittance law's compliant frame, x"),
    "yt": ("m", "the admittance law's compliant frame, y"),
    "xt_rate": ("m/s", "the compliant frame's velocity, x"),
    "yt_rate": ("m/s", "the compliant frame's velocity, y"),
}
#: A run with walls: the exerted force, then per wall (numbered from 1).
CONTACT_COLUMNS = {
    "hx": ("N", "force the tip exerts on the environment, x"),
    "hy": ("N", "force the tip exerts on the environment, y"),
}
_PER_WALL = {
    "penetration": ("m", "penetration of wall {i} (> 0 inside it)"),
    "force_n": ("N", "normal force of wall {i} on the tip (0 out of contact)"),
    "contact": ("1", "1 while the tip is in contact with wall {i}, else 0"),
}
#: The controller's grid of sampled-data control (``control_log.csv``).
CONTROL_COLUMNS = {
    "t": ("s", "time of the control tick"),
    **{f"q{j}": ("rad", f"true angle of {_AXES[j]} at the tick") for j in "12"},
    **{f"qd{j}": ("rad/s", f"true rate of {_AXES[j]} at the tick") for j in "12"},
    **{f"q{j}_measured": ("rad", f"angle of {_AXES[j]} as the controller measured it") for j in "12"},
    **{f"qd{j}_measured": ("rad/s", f"rate of {_AXES[j]} as the controller measured it") for j in "12"},
    **{f"tau{j}_demand": ("N m", f"torque the controller asked of {_AXES[j]}, before saturation") for j in "12"},
    **{f"tau{j}": ("N m", f"torque held at {_AXES[j]} until the next tick, after saturation") for j in "12"},
    "x": ("m", "true tip position at the tick, x"),
    "y": ("m", "true tip position at the tick, y"),
    "x_ref": ("m", "reference at the tick, x"),
    "y_ref": ("m", "reference at the tick, y"),
    "ex": ("m", "true task error at the tick, x"),
    "ey": ("m", "true task error at the tick, y"),
    "hx_measured": ("N", "force the sensor read at the tick, x"),
    "hy_measured": ("N", "force the sensor read at the tick, y"),
}
#: A Monte Carlo's error envelope (``error_envelope.csv``): the quantiles of |e| over the runs at each sample.
ENVELOPE_COLUMNS = {
    "t_s": ("s", "time of the sample"),
    "p05_m": ("m", "5th percentile of |e| over the runs"),
    "p25_m": ("m", "25th percentile of |e| over the runs"),
    "median_m": ("m", "median of |e| over the runs"),
    "p75_m": ("m", "75th percentile of |e| over the runs"),
    "p95_m": ("m", "95th percentile of |e| over the runs"),
}
#: A table of runs (a sweep's ``runs.csv``, ``rrarm compare``'s ``metrics.csv``) beside the metric columns.
RUN_TABLE_COLUMNS = {
    "run": ("1", "index of the run (its parameters are the sweep's draw or grid point of that index)"),
    "name": ("", "the scenario's name"),
    "controller": ("", "the controller kind ([controller].type)"),
    "verdict": ("", "PASS or FAIL: the run's verdict, as `rrarm run` gives it"),
    "failed_checks": ("", "the checks that FAILed, space-separated"),
    "success": ("1", "True if the run reached its duration"),
    "status": ("", "how the run ended: completed, singularity or integrator failure"),
    "peak_torque_n_m": ("N m", "peak |tau| over both joints"),
    "peak_torque_any_n_m": ("N m", "peak |tau| over every joint of an arm of n links"),
    "peak_normal_force_n": ("N", "peak of the walls' total normal force"),
    "final_normal_force_n": ("N", "the walls' total normal force at the end"),
    "late_contact_losses": ("1", "losses of contact in the run's second half (3 or more: a limit cycle)"),
    "force_error_growth_rate_1_s": ("1/s", "growth rate of the force error's envelope (< 0: it decays)"),
    "identified": ("1", "True if the run's controller log was identified"),
    "friction_model": ("", "the friction model fitted to the run"),
    "identification_problem": ("", "why the run could not be identified ('' if it was)"),
    "submission": ("", "the student's submission (its file or folder name)"),
    "score": ("points", "the submission's total"),
    "max_score": ("points", "the most it could have scored"),
}
#: Units a column name ends with, longest first (rrarm names a column's unit as its suffix).
_SUFFIX_UNITS = (
    ("_n_m_s_rad", "N m s/rad"),
    ("_kg_m2", "kg m^2"),
    ("_rad_s2", "rad/s^2"),
    ("_m_s2", "m/s^2"),
    ("_rad_s", "rad/s"),
    ("_n_s_m", "N s/m"),
    ("_n_m", "N m"),
    ("_m_s", "m/s"),
    ("_n_per_m", "N/m"),
    ("_1_s", "1/s"),
    ("_m2", "m^2"),
    ("_rad", "rad"),
    ("_deg", "deg"),
    ("_hz", "Hz"),
    ("_kg", "kg"),
    ("_s", "s"),
    ("_m", "m"),
    ("_n", "N"),
)


def _header_unit(header: str) -> tuple[str, str]:
    """A metric column's header "settling time [s]" as (unit, meaning); a % column's unit is a fraction's."""
    match = re.fullmatch(r"(.*?)\s*\[(.*)\]", header)
    if match is None:
        return "", header
    meaning, unit = match.groups()
    return ("1 (a fraction)" if unit == "%" else unit), meaning


_GRID = {key.name: key for key in GRID_KEYS}


def describe_column(
    name: str, table: str = "runs.csv", *, check_units: dict | None = None, descriptions: dict | None = None
) -> dict:
    """One column's entry: ``name``, ``unit``, ``meaning``, ``relative_error``.

    Parameters
    ----------
    name : str
        The column's header.
    table : str
        The table's file name: "timeseries.csv" and "control_log.csv" read the time series' own columns,
        any other a table of runs.
    check_units : dict, optional
        The unit of each ``check_<name>`` column's check, where the writer knows it.
    descriptions : dict, optional
        ``name -> (unit, meaning)`` of columns the writer alone knows (a grading's tests), before the rest.

    Returns
    -------
    dict
        Also ``described_by_suffix`` true where the unit was read off the name only.
    """
    entry = {"name": name, "unit": "", "meaning": "", "relative_error": False}
    found = (descriptions or {}).get(name)
    if found is not None:
        pass
    elif table == "control_log.csv":
        found = CONTROL_COLUMNS.get(name)
    elif table == "error_envelope.csv":
        found = ENVELOPE_COLUMNS.get(name)
    elif table == "timeseries.csv":
        found = TIMESERIES_COLUMNS.get(name) or STATE_COLUMNS.get(name) or CONTACT_COLUMNS.get(name)
        wall = re.fullmatch(r"(penetration|force_n|contact)_(\d+)", name)
        if wall is not None:
            unit, meaning = _PER_WALL[wall.group(1)]
            found = (unit, meaning.format(i=wall.group(2)))
    else:
        found = _run_table_column(name, check_units or {})
    if found is None:
        unit = next((u for suffix, u in _SUFFIX_UNITS if name.endswith(suffix)), "")
        found = (unit, name.replace("_", " "))
        entry["described_by_suffix"] = True
    entry["unit"], entry["meaning"] = found[0], found[1]
    entry["relative_error"] = bool(len(found) > 2 and found[2])
    return entry


def _run_table_column(name: str, check_units: dict):
    """(unit, meaning[, relative]) of a column of a table of runs, or None."""
    if name in RUN_TABLE_COLUMNS:
        return RUN_TABLE_COLUMNS[name]
    if name in METRIC_COLUMNS:
        return _header_unit(METRIC_COLUMNS[name].header)
    if name in _GRID:
        key = _GRID[name]
        relative = name.startswith(("model_", "plant_"))
        unit = "1 (relative: 0.2 = 20 % more than nominal)" if relative else key.unit
        return unit, f"varied by the sweep: {key.doc}", relative
    link_error = re.fullmatch(rf"model_({'|'.join(LINK_ERROR_PARAMETERS)})_(\d+)", name)
    if link_error is not None:  # an n-link Monte Carlo's draw of one link's model error
        parameter, link = link_error.groups()
        meaning = f"drawn by the sweep: the relative error of the model's {parameter} of link {link}"
        return "1 (relative: 0.2 = 20 % more than the plant's)", meaning, True
    if name.startswith("check_"):
        check = name[len("check_") :]
        unit = check_units.get(check, "as the check's unit in a run's metrics.json")
        return unit, f"the figure the check {check} measured (empty or NaN: not evaluated)"
    for p, unit in zip(BASE_PARAMETERS, BASE_UNITS):
        if name == f"{p}_estimate":
            return unit, f"the identified base parameter {p}"
        if name == f"{p}_se":
            return unit, f"standard error of the identified {p}"
        if name == f"{p}_z":
            return "1", f"(estimate - true {p}) / standard error"
    if name.startswith("design_"):
        unit = next((u for suffix, u in _SUFFIX_UNITS if name.endswith(suffix)), "")
        return unit, f"what the law's gains make of the wall: {name[len('design_') :].replace('_', ' ')}"
    return None


def columns_file_name(table: str) -> str:
    """``runs.csv`` -> ``runs.columns.json``."""
    return f"{Path(table).stem}.columns.json"


def columns_document(table: str, header, *, check_units: dict | None = None, descriptions: dict | None = None) -> dict:
    """The data dictionary of one table.

    Parameters
    ----------
    table : str
        Its file name.
    header : sequence of str
    check_units, descriptions : dict, optional
        As :func:`describe_column`.

    Returns
    -------
    dict
        ``schema``, ``table``, ``columns`` (one entry per column, in order).
    """
    return {
        "schema": COLUMNS_SCHEMA,
        "table": table,
        "columns": [
            describe_column(name, table, check_units=check_units, descriptions=descriptions) for name in header
        ],
    }


def write_columns(
    folder, table: str, header, *, check_units: dict | None = None, descriptions: dict | None = None
) -> str:
    """Write the data dictionary of ``folder/table`` beside it; returns the sidecar's name.

    Parameters
    ----------
    folder : str or Path
    table : str
    header : sequence of str
    check_units, descriptions : dict, optional
        As :func:`describe_column`.

    Returns
    -------
    str
    """
    name = columns_file_name(table)
    document = columns_document(table, header, check_units=check_units, descriptions=descriptions)
    with open(Path(folder) / name, "w", encoding="utf-8") as f:
        json.dump(document, f, indent=2)
        f.write("\n")
    return name
