"""Writing that is all or nothing: a folder or a file appears complete, or the earlier one stays as it was."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

__all__ = ["atomic_directory", "write_text_atomically"]


def _chmod_as_created(path, mode: int) -> None:
    """Give ``path`` the permissions a plain open/mkdir would: ``mode`` less the umask.

    tempfile makes its files and folders private, which suits a scratch copy
    but not the result that replaces the user's.
    """
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(path, mode & ~umask)


class atomic_directory:
    """Context manager yielding a temporary folder that replaces ``target`` on success.

    On an exception the temporary folder is removed and ``target`` is left
    untouched. Parent folders are created as needed.
    """

    def __init__(self, target):
        self.target = Path(target)

    def __enter__(self) -> Path:
        if self.target.exists() and not self.target.is_dir():
            # Never swap a folder in for the user's file.
            raise NotADirectoryError(f"{self.target} exists and is not a folder; choose another output folder")
        self.target.parent.mkdir(parents=True, exist_ok=True)
        self.tmp = Path(tempfile.mkdtemp(prefix=f".{self.target.name}.partial-", dir=self.target.parent))
        # mkdtemp makes the folder private (0700); it becomes the user's result folder.
        _chmod_as_created(self.tmp, 0o777)
        return self.tmp

    def __exit__(self, exc_type, exc, tb):
        if exc_type is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)
            return False
        old = None
        if self.target.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{self.target.name}.old-", dir=self.target.parent))
            os.rmdir(old)
            os.replace(self.target, old)
        os.replace(self.tmp, self.target)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return False


def write_text_atomically(path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file, so ``path`` is never half-written."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.partial-", dir=path.parent if str(path.parent) else ".")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        _chmod_as_created(tmp, 0o666)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise

