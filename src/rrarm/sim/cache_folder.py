"""rrarm's cache folder: the compiled batch's assembled kernels and their compiled cache, the rates this machine measured."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["kernel_directory", "replace_file", "KERNEL_DIRECTORY_VARIABLE"]

#: Where the assembled module and its compiled cache go when set; else the user's cache folder.
KERNEL_DIRECTORY_VARIABLE = "RRARM_KERNEL_DIR"


def kernel_directory() -> Path:
    """The folder of the assembled kernels and the measured rates: ``$RRARM_KERNEL_DIR``, else
    ``~/.cache/rrarm/kernels``.

    Falls back to a folder in the system's temporary directory where the cache folder cannot be written.
    """
    chosen = os.environ.get(KERNEL_DIRECTORY_VARIABLE)
    if chosen:
        candidates = [Path(chosen)]
    else:
        cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
        candidates = [cache / "rrarm" / "kernels", Path(tempfile.gettempdir()) / f"rrarm-kernels-{os.getuid()}"]
    for folder in candidates:
        try:
            folder.mkdir(parents=True, exist_ok=True)
            if os.access(folder, os.W_OK):
                return folder
        except OSError:
            continue
    raise OSError(
        f"no writable folder for the compiled batch's kernels (tried {', '.join(map(str, candidates))}); "
        f"set {KERNEL_DIRECTORY_VARIABLE} to one"
    )


def replace_file(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` whole: beside it first, then renamed, so a concurrent process reads the old
    file or the new one, never half of one."""
    partial = path.with_suffix(f".{os.getpid()}.tmp")
    partial.write_text(text)
    os.replace(partial, path)
