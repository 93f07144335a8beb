"""Where a result came from: one schema-versioned ``provenance.json`` per output folder.

Every folder rrarm writes (a run, a comparison, a sweep, an identification, a
class's grades; an excitation's scenario gets one beside it) records what a
reader needs to trust or redo it: the inputs whole (each file's text, or for a
data file its size, and every file's SHA-256), the seeds, the command line,
rrarm's version and the git commit of its source where it runs from a
checkout, the versions of the numerical libraries, the machine, and when the
work started and finished.

The command line's own start is recorded once per process by
:func:`begin_command` (``rrarm``'s entry point calls it); work started from
Python passes its own start, or records none.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import subprocess
import sys
from datetime import datetime, timezone
from functools import cache
from pathlib import Path

from ..sim.limits import usable_cores

__all__ = [
    "PROVENANCE_SCHEMA",
    "PROVENANCE_FILE",
    "begin_command",
    "end_command",
    "command_record",
    "input_file",
    "input_text",
    "provenance_document",
    "write_provenance",
    "software_versions",
    "machine_description",
    "source_commit",
    "utc_now",
    "package_version",
]

#: The document's schema; a reader checks it before reading the rest.
PROVENANCE_SCHEMA = "rrarm.provenance/1"
#: Its name inside a folder.
PROVENANCE_FILE = "provenance.json"
#: Largest input whose text is copied into the document whole [bytes]; a larger one (a data file) is hashed.
MAX_COPIED_TEXT = 256 * 1024

_command: dict | None = None


def utc_now() -> datetime:
    """The time now, in UTC, to the microsecond."""
    return datetime.now(timezone.utc)


def begin_command(command: str) -> None:
    """Record the command line this process runs and its start, for every folder it writes.

    Parameters
    ----------
    command : str
        The command as typed, e.g. ``"rrarm run scenarios/vertical.toml"``.
    """
    global _command
    _command = {"command": command, "started": utc_now()}


def end_command() -> None:
    """Forget the command line :func:`begin_command` recorded (the command has returned)."""
    global _command
    _command = None


def command_record() -> dict | None:
    """What :func:`begin_command` recorded (``command``, ``started``), or None (work started from Python)."""
    return _command


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def input_file(role: str, path) -> dict:
    """One input file as provenance records it: its path, size, SHA-256 and, for a text file, its text.

    Parameters
    ----------
    role : str
        What it is to the work ("scenario", "sweep", "base scenario", "samples", "submission", "grading").
    path : str or Path

    Returns
    -------
    dict
        ``role``, ``path`` (absolute), ``bytes``, ``sha256``, and ``text`` for a UTF-8 file of at most
        :data:`MAX_COPIED_TEXT` bytes (None otherwise); ``missing`` true where it could not be read.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError:
        return {"role": role, "path": str(path.absolute()), "missing": True}
    text = None
    if len(data) <= MAX_COPIED_TEXT:
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError:
            pass
    return {"role": role, "path": str(path.absolute()), "bytes": len(data), "sha256": _sha256(data), "text": text}


def input_text(role: str, text: str, *, path=None) -> dict:
    """An input given as text (a document rrarm wrote for the work, such as a run's ``scenario.toml``).

    Parameters
    ----------
    role : str
    text : str
    path : str or Path, optional
        Where the text is kept, if it is a file (as given: a name inside the folder stays relative to it).

    Returns
    -------
    dict
        As :func:`input_file`.
    """
    data = text.encode("utf-8")
    return {
        "role": role,
        "path": None if path is None else str(path),
        "bytes": len(data),
        "sha256": _sha256(data),
        "text": text,
    }


@cache
def source_commit() -> dict | None:
    """The git commit of the source rrarm is imported from, where that is a checkout; else None.

    Returns
    -------
    dict or None
        ``commit`` (40 hex digits) and ``modified`` (tracked files differ from it).
    """
    here = Path(__file__).resolve().parent
    root = next((p for p in here.parents if (p / ".git").exists()), None)
    if root is None or not (root / "pyproject.toml").is_file():  # an installed copy: no commit to name
        return None
    try:
        commit = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5, check=True
        ).stdout.strip()
        status = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        ).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    return {"commit": commit, "modified": bool(status.strip())}


def _version(distribution: str) -> str | None:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(distribution)
    except PackageNotFoundError:
        return None


def package_version() -> str:
    """rrarm's installed version, or "0+unknown" in a source tree that was not installed."""
    return _version("rrarm") or "0+unknown"


def software_versions() -> dict:
    """rrarm's version and commit, Python's, and the numerical libraries' (None: not installed)."""
    return {
        "rrarm": package_version(),
        "rrarm_source": source_commit(),
        "python": platform.python_version(),
        **{name: _version(name) for name in ("numpy", "scipy", "numba", "matplotlib")},
    }


@cache
def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine_description() -> dict:
    """The machine: operating system, CPU model, cores it has and cores this process may use."""
    usable = usable_cores()
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpu": _cpu_model(),
        "cores": os.cpu_count(),
        "usable_cores": usable,
    }


def _time(value: datetime | None) -> str | None:
    return None if value is None else value.astimezone(timezone.utc).isoformat(timespec="microseconds")


def provenance_document(
    folder: str,
    *,
    inputs=(),
    seeds: dict | None = None,
    started: datetime | None = None,
    finished: datetime | None = None,
    command: str | None = None,
) -> dict:
    """The provenance of one output folder, JSON-ready.

    Parameters
    ----------
    folder : str
        What the folder holds: "run", "compare", "sweep", "identify", "excitation" or "grade".
    inputs : sequence of dict
        As :func:`input_file` and :func:`input_text` make them.
    seeds : dict, optional
        Every seed the work drew from, by what it seeds (``{"noise": 7}``); empty where nothing was random.
    started, finished : datetime, optional
        When the work started and finished. Default: the command line's start (:func:`begin_command`),
        else unknown; finished now.
    command : str, optional
        The command line. Default: the one :func:`begin_command` recorded, else the Python program that called
        rrarm (``python script.py``).

    Returns
    -------
    dict
        ``schema``, ``folder``, ``command``, ``started``, ``finished`` (ISO 8601, UTC), ``elapsed_s``,
        ``inputs``, ``seeds``, ``software``, ``machine``.
    """
    record = command_record()
    if started is None and record is not None:
        started = record["started"]
    if command is None:
        command = record["command"] if record is not None else "python " + " ".join(sys.argv)
    finished = utc_now() if finished is None else finished
    return {
        "schema": PROVENANCE_SCHEMA,
        "folder": folder,
        "command": command,
        "started": _time(started),
        "finished": _time(finished),
        "elapsed_s": None if started is None else round((finished - started).total_seconds(), 6),
        "inputs": list(inputs),
        "seeds": dict(seeds or {}),
        "software": software_versions(),
        "machine": machine_description(),
    }


def write_provenance(folder, document: dict, *, name: str = PROVENANCE_FILE) -> Path:
    """Write ``document`` as ``folder/name`` (inside a folder being written whole, :mod:`.atomic`).

    Parameters
    ----------
    folder : str or Path
    document : dict
        As :func:`provenance_document` makes it.
    name : str

    Returns
    -------
    Path
    """
    path = Path(folder) / name
    with open(path, "w", encoding="utf-8") as f:
        json.dump(document, f, indent=2, allow_nan=False)
        f.write("\n")
    return path
