"""Writing that is all or nothing: a folder or a file appears complete, or the earlier one stays as it was.

A result is written into a hidden sibling, ``.NAME.partial-PID-XXXX``, and
swapped in only when complete (the earlier folder moves aside to
``.NAME.old-PID-XXXX`` for the instant of the swap). A process killed on
the way (``kill -9``, a power cut) leaves such a sibling behind; the next
write into the same place removes it, and puts back an earlier result that
was moved aside and never replaced. Only rrarm's own are touched: names of
that pattern whose process (the PID in the name) no longer runs, a partial
folder only if it holds rrarm's marker file.
"""

from __future__ import annotations

import os
import re
import shutil
import tempfile
from pathlib import Path

__all__ = ["atomic_directory", "write_text_atomically", "remove_stale_partials", "PARTIAL_MARKER"]

#: The file inside every partial folder that says rrarm made it.
PARTIAL_MARKER = ".rrarm-partial"


def _chmod_as_created(path, mode: int) -> None:
    """Give ``path`` the permissions a plain open/mkdir would: ``mode`` less the umask.

    tempfile makes its files and folders private, which suits a scratch copy
    but not the result that replaces the user's.
    """
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(path, mode & ~umask)


def _process_is_gone(pid: int) -> bool:
    """True if no process ``pid`` runs on this machine (one we may not signal is taken as running)."""
    if pid == os.getpid():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        return False
    return False


def remove_stale_partials(target) -> list[Path]:
    """Clean up what killed writes into ``target`` left beside it; returns what was removed or put back.

    Parameters
    ----------
    target : str or Path
        The file or folder about to be written.

    Returns
    -------
    list of Path
        The stale siblings handled.
    """
    target = Path(target)
    parent = target.parent if str(target.parent) else Path(".")
    pattern = re.compile(rf"^\.{re.escape(target.name)}\.(partial|old)-(\d+)-")
    handled = []
    try:
        siblings = list(parent.iterdir())
    except OSError:
        return handled
    for path in siblings:
        match = pattern.match(path.name)
        if match is None or not _process_is_gone(int(match.group(2))):
            continue
        kind = match.group(1)
        if kind == "partial" and path.is_dir() and not path.is_symlink():
            if (path / PARTIAL_MARKER).is_file():
                shutil.rmtree(path, ignore_errors=True)
                handled.append(path)
        elif kind == "partial" and path.is_file():
            path.unlink(missing_ok=True)
            handled.append(path)
        elif kind == "old" and path.is_dir() and not path.is_symlink():
            # Killed between moving the earlier result aside and swapping the new one in: the earlier one
            # is the only copy, so it goes back; after the swap it is garbage.
            if not target.exists():
                os.replace(path, target)
            else:
                shutil.rmtree(path, ignore_errors=True)
            handled.append(path)
    return handled


class atomic_directory:
    """Context manager yielding a temporary folder that replaces ``target`` on success.

    On an exception the temporary folder is removed and ``target`` is left
    untouched. Parent folders are created as needed; stale partial folders of
    earlier killed writes into ``target`` are removed first
    (:func:`remove_stale_partials`).
    """

    def __init__(self, target):
        self.target = Path(target)

    def __enter__(self) -> Path:
        if self.target.exists() and not self.target.is_dir():
            # Never swap a folder in for the user's file.
            raise NotADirectoryError(f"{self.target} exists and is not a folder; choose another output folder")
        self.target.parent.mkdir(parents=True, exist_ok=True)
        remove_stale_partials(self.target)
        prefix = f".{self.target.name}.partial-{os.getpid()}-"
        self.tmp = Path(tempfile.mkdtemp(prefix=prefix, dir=self.target.parent))
        # mkdtemp makes the folder private (0700); it becomes the user's result folder.
        _chmod_as_created(self.tmp, 0o777)
        (self.tmp / PARTIAL_MARKER).write_text("a result being written by rrarm; removed when complete\n")
        return self.tmp

    def __exit__(self, exc_type, exc, tb):
        if exc_type is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)
            return False
        (self.tmp / PARTIAL_MARKER).unlink()
        old = None
        if self.target.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{self.target.name}.old-{os.getpid()}-", dir=self.target.parent))
            os.rmdir(old)
            os.replace(self.target, old)
        os.replace(self.tmp, self.target)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return False


def write_text_atomically(path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file, so ``path`` is never half-written.

    Stale temporary files of earlier killed writes to ``path`` are removed first.
    """
    path = Path(path)
    remove_stale_partials(path)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{path.name}.partial-{os.getpid()}-", dir=path.parent if str(path.parent) else "."
    )
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        _chmod_as_created(tmp, 0o666)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
