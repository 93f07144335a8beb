"""Read back what rrarm wrote: a run's folder as a run, a sweep's folder as its table, parameters and summary.

:func:`load_run` rebuilds the scenario from the folder's ``scenario.toml``,
the controller from the scenario (as ``rrarm run`` built it), and the run from
``result.npz`` (every array bit for bit), then judges it again with the code
that reads it: the result verifies, plots and writes as the run did, and
``run.recorded.differences(run.verdict)`` says whether today's code agrees with
the verdict the folder recorded. :func:`load_sweep` reads ``runs.csv`` into a
NumPy structured array (a pandas DataFrame through ``to_pandas()``), with
``summary.json``, the data dictionary and the provenance.
"""

from __future__ import annotations

import csv
import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..analysis.verdict import RecordedVerdict
from ..config.scenario import ScenarioError, parse_scenario
from ..sim.result import SimulationResult
from ..studies.experiment import ScenarioRun, build_controller, judge_run
from .columns import columns_file_name
from .provenance import PROVENANCE_FILE, PROVENANCE_SCHEMA

__all__ = ["load_run", "load_sweep", "LoadedSweep", "FolderError"]


class FolderError(ValueError):
    """A folder that is not one rrarm wrote, or not whole; the message names the file and what to do."""


def _json(path: Path, what: str) -> dict:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise FolderError(f"{path.parent}: no {path.name}; {what}") from None
    except (OSError, ValueError) as exc:
        raise FolderError(f"{path}: cannot be read as JSON ({exc})") from None


def _provenance(folder: Path) -> dict | None:
    """The folder's provenance, or None for a folder written before rrarm kept one."""
    path = folder / PROVENANCE_FILE
    if not path.is_file():
        return None
    document = _json(path, "")
    if document.get("schema") != PROVENANCE_SCHEMA:
        raise FolderError(f"{path}: schema {document.get('schema')!r}, this rrarm reads {PROVENANCE_SCHEMA}")
    return document


def load_run(folder) -> ScenarioRun:
    """A run's folder, as ``rrarm run`` (or :func:`rrarm.io.folders.write_run`) wrote it, read back as the run.

    Parameters
    ----------
    folder : str or Path
        Holding ``scenario.toml``, ``result.npz`` and ``metrics.json``.

    Returns
    -------
    ScenarioRun
        ``scenario`` parsed from ``scenario.toml``; ``controller`` built from it; ``result`` with every array
        as it was written (time series, torques, the controller's state and grid, the contact log and its
        events), joined to the plant, reference and controller so that :func:`rrarm.verify` and every figure
        function take it; ``verdict`` and ``energy``: the run judged again by this code; ``recorded``: the
        verdict ``metrics.json`` holds (``recorded.differences(verdict)`` lists any disagreement);
        ``provenance``: the folder's ``provenance.json``.

    Raises
    ------
    FolderError
        A file missing or unreadable (named, with what wrote it), or a scenario this rrarm no longer accepts.

    Examples
    --------
    >>> run = rrarm.load_run("out/vertical")            # doctest: +SKIP
    >>> run.recorded.differences(run.verdict)           # doctest: +SKIP
    []
    >>> rrarm.viz.figures.plot_tracking_error(run.result, run.verdict)  # doctest: +SKIP
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise FolderError(f"{folder}: no such folder; give the folder `rrarm run` wrote (out/NAME)")
    scenario_path = folder / "scenario.toml"
    if not scenario_path.is_file():
        raise FolderError(
            f"{folder}: no scenario.toml; a run's folder has one since rrarm kept it (a scenario built in Python "
            "has none): run the scenario again with `rrarm run`"
        )
    try:
        document = tomllib.loads(scenario_path.read_text(encoding="utf-8"))
        scenario = parse_scenario(document, origin=str(scenario_path), default_name=folder.name)
    except (OSError, tomllib.TOMLDecodeError, ScenarioError) as exc:
        raise FolderError(f"{scenario_path}: {exc}") from None
    archive = folder / "result.npz"
    if not archive.is_file():
        raise FolderError(f"{folder}: no result.npz (the run's arrays); run the scenario again with `rrarm run`")
    controller = build_controller(scenario)
    try:
        result = SimulationResult.from_npz(
            archive,
            arm=scenario.plant,
            reference=scenario.reference,
            controller=controller,
            environment=scenario.environment,
            noise=scenario.noise,
        )
    except (OSError, ValueError, KeyError) as exc:
        raise FolderError(f"{archive}: {exc}") from None
    recorded = RecordedVerdict.from_dict(_json(folder / "metrics.json", "the run's verdict is missing"))
    verdict, energy = judge_run(scenario, controller, result)
    return ScenarioRun(
        scenario=scenario,
        controller=controller,
        result=result,
        verdict=verdict,
        energy=energy,
        recorded=recorded,
        provenance=_provenance(folder),
    )


@dataclass(frozen=True, eq=False)
class LoadedSweep:
    """A sweep's folder read back.

    Attributes
    ----------
    table : ndarray, structured, shape (N,)
        ``runs.csv``, one field per column: numbers as float (NaN where empty), whole numbers as int, flags as
        bool, words as str.
    parameters : tuple of str
        The columns the sweep varied.
    summary : dict
        ``summary.json``.
    columns : dict
        The data dictionary: column name -> its entry (``unit``, ``meaning``, ``relative_error``).
    provenance : dict or None
        ``provenance.json`` (None for a folder written before rrarm kept one).
    envelope : ndarray, structured, or None
        The error envelope's quantile curves (``error_envelope.csv``) of a Monte Carlo that tracks.
    """

    table: np.ndarray
    parameters: tuple
    summary: dict
    columns: dict
    provenance: dict | None
    envelope: np.ndarray | None = None

    def to_pandas(self):
        """The table as a pandas DataFrame (pandas is not one of rrarm's dependencies: install it to use this).

        Returns
        -------
        pandas.DataFrame
        """
        try:
            import pandas
        except ImportError:
            raise ImportError("to_pandas needs pandas: pip install pandas (the table is .table without it)") from None
        return pandas.DataFrame.from_records(self.table)


def _typed_columns(header, rows) -> np.ndarray:
    """CSV text columns as one structured array: each column's narrowest type of bool, int, float, str."""
    fields, data = [], []
    for j, name in enumerate(header):
        cells = [row[j] for row in rows]
        if cells and all(c in ("True", "False") for c in cells):
            values, dtype = np.array([c == "True" for c in cells]), bool
        else:
            try:
                values, dtype = np.array([int(c) for c in cells], dtype=np.int64), np.int64
            except ValueError:
                try:
                    values = np.array([float(c) if c not in ("", "None") else math.nan for c in cells])
                    dtype = float
                except ValueError:
                    dtype = f"U{max((len(c) for c in cells), default=1) or 1}"
                    values = np.array(cells, dtype=dtype)
        fields.append((name, dtype))
        data.append(values)
    table = np.empty(len(rows), dtype=fields)
    for (name, _), values in zip(fields, data):
        table[name] = values
    return table


def _read_csv(path: Path) -> np.ndarray:
    try:
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.reader(f)
            header = next(reader)
            rows = list(reader)
    except FileNotFoundError:
        raise FolderError(f"{path.parent}: no {path.name}; give the folder `rrarm sweep` wrote") from None
    except (OSError, StopIteration) as exc:
        raise FolderError(f"{path}: cannot be read ({exc or 'empty'})") from None
    return _typed_columns(header, rows)


def load_sweep(folder) -> LoadedSweep:
    """A sweep's folder, as ``rrarm sweep`` wrote it, read back.

    Parameters
    ----------
    folder : str or Path
        Holding ``runs.csv`` and ``summary.json``.

    Returns
    -------
    LoadedSweep

    Raises
    ------
    FolderError
        A file missing or unreadable, named.

    Examples
    --------
    >>> sweep = rrarm.load_sweep("out/sweep-mass_monte_carlo")   # doctest: +SKIP
    >>> sweep.table["steady_state_rms_error_m"].max()             # doctest: +SKIP
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise FolderError(f"{folder}: no such folder; give the folder `rrarm sweep` wrote (out/sweep-NAME)")
    table = _read_csv(folder / "runs.csv")
    summary = _json(folder / "summary.json", "give the folder `rrarm sweep` wrote")
    columns_path = folder / columns_file_name("runs.csv")
    columns = {}
    if columns_path.is_file():
        columns = {c["name"]: c for c in _json(columns_path, "")["columns"]}
    envelope_path = folder / "error_envelope.csv"
    envelope = _read_csv(envelope_path) if envelope_path.is_file() else None
    return LoadedSweep(
        table=table,
        parameters=tuple(summary.get("parameters", ())),
        summary=summary,
        columns=columns,
        provenance=_provenance(folder),
        envelope=envelope,
    )
