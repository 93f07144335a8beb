"""Command line: ``rrarm demo``, ``run``, ``compare``, ``sweep``, ``explore``, ``derive``, ``export``,
``excitation``, ``identify`` and ``grade``.

Each subcommand parses, calls one library function per case, writes, and
prints a summary; no numerics, process pools or cluster lifecycles live here
(:mod:`rrarm.io.cases`, :mod:`rrarm.studies.cluster`).

Exit codes: 0 every case PASS; 1 a case ran but FAILed its verdict, or
writing failed; 2 bad input (arguments or scenario), with nothing written;
3 an internal error (a bug in rrarm): one line on standard error naming the
file that holds the traceback, and nothing half-written.
A handler raises; :func:`main` maps each exception to its status in one place
(:data:`EXIT_STATUSES`).
"""

from __future__ import annotations

import gc
import shlex
import sys

from .errors import EXIT_BAD_INPUT, EXIT_FAIL, EXIT_INTERNAL_ERROR, EXIT_PASS, EXIT_STATUSES, BadInput, WriteFailed
from .parser import build_parser

__all__ = [
    "main",
    "command",
    "build_parser",
    "EXIT_PASS",
    "EXIT_FAIL",
    "EXIT_BAD_INPUT",
    "EXIT_INTERNAL_ERROR",
    "BadInput",
    "WriteFailed",
    "EXIT_STATUSES",
]


def main(argv=None) -> int:
    """Entry point of ``rrarm`` and ``python -m rrarm``; returns the exit status."""
    argv = sys.argv[1:] if argv is None else [str(a) for a in argv]
    args = build_parser().parse_args(argv)
    # What the report and metrics.json record as the command that made them.
    args.command_line = shlex.join(["rrarm", *argv])
    from ..io.provenance import begin_command, end_command

    begin_command(args.command_line)  # every folder the command writes records it and its start
    stdout, sys.stdout = sys.stdout, _PipeTolerant(sys.stdout)
    try:
        return args.handler(args)
    except tuple(error for error, _ in EXIT_STATUSES) as exc:
        print(f"rrarm: error: {exc}", file=sys.stderr)
        return next(status for error, status in EXIT_STATUSES if isinstance(exc, error))
    except KeyboardInterrupt:
        print("rrarm: interrupted; no partial results were left in place", file=sys.stderr)
        return 130
    except Exception as exc:  # anything else is rrarm's own bug: never a verdict, never a bare traceback
        print(
            f"rrarm: internal error (a bug in rrarm, not in your input): {_one_line(exc)}; nothing was "
            f"half-written; the traceback is in {_save_traceback(exc, argv)}, please report it",
            file=sys.stderr,
        )
        return EXIT_INTERNAL_ERROR
    finally:
        sys.stdout = stdout
        end_command()  # a caller in the same process (a notebook, the tests) writes under its own name


def command() -> int:
    """The ``rrarm`` console script and ``python -m rrarm``: :func:`main`, then a quick exit; returns the status.

    Only for a process that ends with the command: a caller that goes on (a notebook, the tests) calls
    :func:`main`.
    """
    status = main()
    # At exit, CPython's last garbage collection walks every object the command left (Numba's compiled
    # functions and their types, Matplotlib's artists): 1.3-1.5 s after a sweep of the loop with walls on the
    # project machine, 0.1-0.2 s with them frozen out of it. Everything was written and closed by now, and the
    # atexit handlers still run; only unreachable cycles go unswept, which the process's end frees anyway.
    gc.freeze()
    return status


class _PipeTolerant:
    """Standard output that a reader may stop reading (``rrarm run ... | head -1``): the command still finishes
    its work and its exit status says how it went; what it would have printed after the reader left is dropped.
    """

    def __init__(self, stream):
        self._stream = stream

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text)
        except BrokenPipeError:
            self._drop()
            return len(text)

    def flush(self) -> None:
        try:
            self._stream.flush()
        except BrokenPipeError:
            self._drop()

    def _drop(self) -> None:
        # Point the descriptor at the null device, so the interpreter's own last flush has nowhere to fail either.
        import os

        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), self._stream.fileno())
        except (OSError, ValueError, AttributeError):
            pass

    def __getattr__(self, name):
        return getattr(self._stream, name)


def _one_line(exc: BaseException) -> str:
    """The exception's type and the first line of its message."""
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


def _save_traceback(exc: BaseException, argv) -> str:
    """Write the command and the traceback to a new file in the temporary folder; returns its path."""
    import tempfile
    import traceback

    from ..io.documents import package_version

    text = (
        f"rrarm {package_version()}, Python {sys.version.split()[0]}\ncommand: {shlex.join(['rrarm', *argv])}\n\n"
        + "".join(traceback.format_exception(exc))
    )
    try:
        fd, path = tempfile.mkstemp(prefix="rrarm-traceback-", suffix=".txt")
        with open(fd, "w", encoding="utf-8") as file:
            file.write(text)
    except OSError:
        return "(no file: the temporary folder is not writable)"
    return path
