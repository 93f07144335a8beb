"""What ``rrarm identify`` reads: a run's folder or any CSV of t, q and tau, and the arm it knows.

A run folder (``rrarm run`` output) gives the controller's log when the run
had sampled-data control (``control_log.csv``: the measured angles, noise
included, and the torque held over each tick, as a real controller would
log them), else the time series (``timeseries.csv``: the true angles and the
applied torque). Its ``metrics.json`` gives the controller's model (the
geometry and gravity identification takes as known) and, as the run was
simulated, the true plant to compare the estimates with.

A plain CSV needs a header with at least ``t, q1, q2, tau1, tau2`` (SI units,
radians, uniform in time) and a scenario for the arm's geometry and plane.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model.arm import ARM_PARAMETERS, RRArm
from .scenario import ScenarioError, load_two_link_scenario

__all__ = [
    "CSV_COLUMNS",
    "parse_column_mapping",
    "IdentificationSamples",
    "load_identification_samples",
    "IdentificationInputError",
    "MAX_CSV_BYTES",
]

#: Largest CSV identify reads into memory (1 GB is ~10 million rows: hours of a 1 kHz log).
MAX_CSV_BYTES = 1_000_000_000


class IdentificationInputError(ScenarioError):
    """Samples that cannot be identified from; the message names the file and what is wrong."""


@dataclass(frozen=True, eq=False)
class IdentificationSamples:
    """Samples to identify from, and what is known about the arm.

    Attributes
    ----------
    t : ndarray, shape (N,)
        [s].
    q, tau : ndarray, shape (N, 2)
        Measured angles [rad] and applied torques [N m].
    zero_order_hold : bool
        The torques were held between samples (a controller's log).
    source : str
        Which file they came from.
    known_arm : RRArm
        Geometry, gravity and nominal masses taken as known (the controller's model of a run).
    true_arm : RRArm or None
        The simulated plant, when the samples come from a simulation.
    name : str
        A name for the output folder.
    """

    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    zero_order_hold: bool
    source: str
    known_arm: RRArm
    true_arm: RRArm | None
    name: str


def _read_columns(path: Path, columns) -> dict:
    if path.stat().st_size > MAX_CSV_BYTES:
        raise IdentificationInputError(
            f"{path}: {path.stat().st_size / 1e9:.1f} GB is more than identify reads "
            f"({MAX_CSV_BYTES / 1e9:.0f} GB); decimate the log first"
        )
    with open(path, newline="") as f:
        header = next(csv.reader(f), None)
    if header is None:
        raise IdentificationInputError(f"{path}: the file is empty; it needs a header with {', '.join(columns)}")
    missing = [c for c in columns if c not in header]
    if missing:
        raise IdentificationInputError(
            f"{path}: no column {missing[0]!r}; the header must name "
            f"{', '.join(columns)} (SI units, radians), it has {', '.join(header)}"
        )
    try:
        table = np.loadtxt(path, delimiter=",", skiprows=1, usecols=[header.index(c) for c in columns], ndmin=2)
    except ValueError as exc:
        raise IdentificationInputError(f"{path}: not a table of numbers under its header ({exc})") from None
    return {c: table[:, i] for i, c in enumerate(columns)}


def _arm_from(document: dict, keys, path: Path) -> RRArm:
    table = document
    for key in keys:
        table = table.get(key) if isinstance(table, dict) else None
    if not isinstance(table, dict):
        raise IdentificationInputError(f"{path}: no {'.'.join(keys)}; is this an rrarm run's metrics.json?")
    return RRArm(**{k: table[k] for k in ARM_PARAMETERS if k in table})


#: The columns a CSV gives identify, by their own names (SI units, radians).
CSV_COLUMNS = ("t", "q1", "q2", "tau1", "tau2")


def parse_column_mapping(text: str) -> dict:
    """``"t=time,q1=joint1,..."`` as {"t": "time", "q1": "joint1", ...}: which header names each column of a CSV.

    Raises
    ------
    IdentificationInputError
        A pair without "=", a name identify does not read, or a name given twice.

    Examples
    --------
    >>> parse_column_mapping("t=time, tau1=torque_1")
    {'t': 'time', 'tau1': 'torque_1'}
    """
    mapping = {}
    for pair in (p.strip() for p in text.split(",") if p.strip()):
        ours, sep, theirs = (part.strip() for part in pair.partition("="))
        if not sep or not ours or not theirs:
            raise IdentificationInputError(f"--columns: {pair!r} is not NAME=HEADER (e.g. t=time,q1=joint1)")
        if ours not in CSV_COLUMNS:
            raise IdentificationInputError(
                f"--columns: {ours!r} is not a column identify reads; give any of {', '.join(CSV_COLUMNS)}"
            )
        if ours in mapping:
            raise IdentificationInputError(f"--columns: {ours!r} is given twice")
        mapping[ours] = theirs
    return mapping


def load_identification_samples(path, *, scenario=None, columns: dict | None = None) -> IdentificationSamples:
    """The samples and the known arm from a run folder or a CSV file.

    Parameters
    ----------
    path : str or Path
        A folder written by ``rrarm run``, or a CSV file.
    scenario : str or Path, optional
        A scenario whose controller's model is the known arm; required for a CSV, and
        overrides a run folder's.
    columns : dict, optional
        For a CSV from another tool: which of its header names holds each of :data:`CSV_COLUMNS`
        (:func:`parse_column_mapping`); a column not mapped keeps its own name.

    Returns
    -------
    IdentificationSamples

    Raises
    ------
    IdentificationInputError
        A missing file or column, a non-numeric table, or a CSV without a scenario.
    """
    path = Path(path)
    if path.is_dir():
        if columns:
            raise IdentificationInputError(
                f"{path}: --columns maps a CSV's header; a run folder's files have rrarm's own names (drop --columns)"
            )
        metrics_path = path / "metrics.json"
        if not metrics_path.is_file():
            raise IdentificationInputError(
                f"{path}: not an rrarm run folder (no metrics.json); give the folder "
                "`rrarm run` wrote, or a CSV with --scenario"
            )
        try:
            document = json.loads(metrics_path.read_text())
        except (OSError, ValueError) as exc:
            raise IdentificationInputError(f"{metrics_path}: cannot be read as JSON ({exc})") from None
        known = _arm_from(document, ("scenario", "controller", "model"), metrics_path)
        true_arm = _arm_from(document, ("scenario", "arm"), metrics_path)
        log = path / "control_log.csv"
        if log.is_file():
            data = _read_columns(log, ("t", "q1_measured", "q2_measured", "tau1", "tau2"))
            q = np.column_stack([data["q1_measured"], data["q2_measured"]])
            source, hold = f"{log} (the controller's measured angles and held torques)", True
        else:
            series = path / "timeseries.csv"
            if not series.is_file():
                raise IdentificationInputError(f"{path}: no timeseries.csv or control_log.csv")
            data = _read_columns(series, CSV_COLUMNS)
            q = np.column_stack([data["q1"], data["q2"]])
            source, hold = f"{series} (continuous control: true angles, applied torques)", False
        name = path.resolve().name
    elif path.is_file():
        if scenario is None:
            raise IdentificationInputError(
                f"{path}: a CSV says nothing of the arm's geometry and plane; give "
                "--scenario FILE.toml whose [arm] (or [controller.model]) is your arm"
            )
        headers = {ours: (columns or {}).get(ours, ours) for ours in CSV_COLUMNS}
        raw = _read_columns(path, tuple(headers.values()))
        data = {ours: raw[theirs] for ours, theirs in headers.items()}
        q = np.column_stack([data["q1"], data["q2"]])
        known, true_arm, source, hold, name = None, None, str(path), False, path.stem
    else:
        raise IdentificationInputError(f"{path}: no such file or folder")
    if scenario is not None:
        known = load_two_link_scenario(scenario, "rrarm identify --scenario").arm_hat
    return IdentificationSamples(
        t=data["t"],
        q=q,
        tau=np.column_stack([data["tau1"], data["tau2"]]),
        zero_order_hold=hold,
        source=source,
        known_arm=known,
        true_arm=true_arm,
        name=name,
    )
