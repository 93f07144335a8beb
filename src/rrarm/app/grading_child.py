"""The grader's child process: runs a student's submission and answers calls, nothing more.

Started by :mod:`rrarm.app.grading_sandbox` as ``python -I grading_child.py`` in an empty
temporary folder, under CPU, memory and file-size limits. It imports neither rrarm nor
anything of the grader's: it receives the submission's source and then, one message at a
time, a function name and the arguments of each call (or the grader's model, to rebind in
place of parts that failed their tests: :mod:`rrarm.app.grading_reference`); it sends back each call's result (a
nested list of floats, or what went wrong). The grader's reference values and seeds never
reach it. Messages are JSON lines on two pipes of their own (their file descriptors are the
arguments), so whatever the submission prints (on stdout and stderr, a capped file) cannot
be mistaken for an answer.

A closed loop calls the controller thousands of times in sequence, so for it the child
switches to fixed binary frames (:data:`STATE_FRAME` in, :data:`TORQUE_FRAME` out): a JSON
round trip costs several times the controller itself.
"""

import json
import math
import os
import struct
import sys
import traceback

#: One closed-loop request: t [s], q (2) [rad], q' (2) [rad/s]; a NaN t ends the loop.
STATE_FRAME = struct.Struct("<5d")
#: One closed-loop answer: status (0 torque, 1 a JSON answer follows, its length next), u (2) [N m].
TORQUE_FRAME = struct.Struct("<bI2d")

__all__ = ["main"]


def _describe(value):
    """The value as JSON data: a nested list of numbers, or {"type": ...} when it is not numeric."""
    import numpy as np

    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return {"not_numeric": type(value).__name__, "repr": repr(value)[:200]}
    if not np.all(np.isfinite(array)):
        return {"not_finite": array.tolist() if array.size <= 16 else None, "shape": list(array.shape)}
    return {"value": array.tolist(), "shape": list(array.shape)}


def _circle(spec):
    """reference(t) -> (p_d, p_d', p_d'') of a circle, as the exercise defines it."""
    import numpy as np

    cx, cy = spec["center"]
    r, w, phase = spec["radius"], spec["omega"], spec["phase"]

    def reference(t):
        a = w * t + phase
        return (np.array([cx + r * math.cos(a), cy + r * math.sin(a)]),
                np.array([-r * w * math.sin(a), r * w * math.cos(a)]),
                np.array([-r * w * w * math.cos(a), -r * w * w * math.sin(a)]))

    return reference


class _Forbidden:
    """What a forbidden package's names are: anything done with them raises, naming the package."""

    def __init__(self, package):
        self._message = f"imports {package}, which this assignment does not allow"

    def __call__(self, *args, **kwargs):
        raise ImportError(self._message)

    def __getattr__(self, name):
        raise ImportError(self._message)


class _ForbiddenFinder:
    """A meta-path finder that imports a forbidden package (or module in it) as a module of _Forbidden names.

    The import itself succeeds, so a file that imports it at the top still loads; each part that uses it
    raises when it does, and costs that part alone.
    """

    def __init__(self, packages):
        self.packages = set(packages)

    def find_spec(self, fullname, path=None, target=None):
        package = fullname.split(".")[0]
        if package not in self.packages:
            return None
        import importlib.util

        return importlib.util.spec_from_loader(fullname, self, is_package=True)

    def create_module(self, spec):
        import types

        package = spec.name.split(".")[0]

        class ForbiddenModule(types.ModuleType):
            def __getattr__(self, name):
                if name.startswith("__"):
                    raise AttributeError(name)
                return _Forbidden(package)

        return ForbiddenModule(spec.name)

    def exec_module(self, module):
        module.__path__ = []


def _answer(function, args):
    """One call's answer as JSON data: its value, or what it raised."""
    try:
        return _describe(function(*args))
    except SystemExit as exc:
        return {"error": f"called sys.exit({exc.code!r})"}
    except BaseException as exc:  # noqa: BLE001 - whatever the submission raises is its error
        return {"error": "".join(traceback.format_exception_only(type(exc), exc)).strip()[:500]}


def _closed_loop(function, request, incoming, outgoing):
    """Answer STATE_FRAMEs with TORQUE_FRAMEs until a NaN t: control_torque at fixed params, reference, gains."""
    import numpy as np

    params, kp, kd = request["params"], np.asarray(request["kp"], float), np.asarray(request["kd"], float)
    reference = _circle(request["reference"])
    while True:
        frame = incoming.read(STATE_FRAME.size)
        if len(frame) < STATE_FRAME.size:
            return
        t, q1, q2, qd1, qd2 = STATE_FRAME.unpack(frame)
        if math.isnan(t):
            return
        answer = _answer(function, (t, np.array([q1, q2]), np.array([qd1, qd2]), params, reference, kp, kd))
        value = answer.get("value")
        if value is not None and len(value) == 2 and not isinstance(value[0], list):
            outgoing.write(TORQUE_FRAME.pack(0, 0, float(value[0]), float(value[1])))
        else:
            text = json.dumps(answer).encode()
            outgoing.write(TORQUE_FRAME.pack(1, len(text), 0.0, 0.0) + text)
        outgoing.flush()


def main():
    incoming = os.fdopen(int(sys.argv[1]), "rb")
    outgoing = os.fdopen(int(sys.argv[2]), "wb")

    def send(message):
        outgoing.write((json.dumps(message) + "\n").encode())
        outgoing.flush()

    submission = json.loads(incoming.readline())
    if submission.get("forbidden"):
        for name in [m for m in sys.modules if m.split(".")[0] in submission["forbidden"]]:
            del sys.modules[name]
        sys.meta_path.insert(0, _ForbiddenFinder(submission["forbidden"]))
    namespace = {"__name__": "submission"}
    skipped = []
    # A .py file is one piece that loads or fails; a notebook's cells run one by one, and one that
    # raises is skipped and reported (a stray last cell must not cost the functions defined before it).
    pieces = [(0, submission["source"])] if "source" in submission else submission["cells"]
    for cell, source in pieces:
        try:
            exec(compile(source, "submission.py" if cell == 0 else f"cell {cell}", "exec"), namespace)
        except SystemExit as exc:
            send({"loaded": False, "error": f"your file called sys.exit({exc.code!r}) while it was loading"})
            return
        except BaseException as exc:  # noqa: BLE001 - whatever the submission raises is its error
            error = "".join(traceback.format_exception_only(type(exc), exc)).strip()
            if isinstance(exc, SyntaxError):  # one line, not the caret drawing
                error = f"SyntaxError: {exc.msg} (line {exc.lineno})"
            if cell == 0:
                send({"loaded": False, "error": error})
                return
            first = next((line.strip() for line in source.splitlines() if line.strip()), "")
            skipped.append({"cell": cell, "first_line": first[:80], "error": error[:300]})
    send({"loaded": True, "names": sorted(k for k, v in namespace.items() if callable(v)), "skipped_cells": skipped})
    import numpy as np

    for line in iter(incoming.readline, b""):
        request = json.loads(line)
        if "substitute" in request:  # the grader's model in place of failed parts, for the controller's grading
            reference = {"__name__": "reference_model"}
            exec(compile(request["substitute"]["source"], "reference_model.py", "exec"), reference)
            namespace.update({name: reference[name] for name in request["substitute"]["parts"]})
            send({"substituted": request["substitute"]["parts"]})
            continue
        function = namespace.get(request["function"])
        if "closed_loop" in request:
            _closed_loop(function, request["closed_loop"], incoming, outgoing)
            continue
        reference = _circle(request["reference"]) if "reference" in request else None
        answers = []
        for args in request["calls"]:
            args = [np.asarray(a, dtype=float) if isinstance(a, list) else a for a in args]
            if reference is not None:  # control_torque(t, q, qd, params, reference, kp, kd)
                t, q, qd, params, kp, kd = args
                args = (t, q, qd, params, reference, kp, kd)
            answers.append(_answer(function, args))
        send({"answers": answers})


if __name__ == "__main__":
    sys.setrecursionlimit(10_000)
    main()
