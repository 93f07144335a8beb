"""The grader's child process: runs a student's submission and answers calls, nothing more.

Started by :mod:`rrarm.app.grading_sandbox` as ``python -I grading_child.py`` in an empty
temporary folder, under CPU, memory and file-size limits. It imports neither rrarm nor
anything of the grader's: it receives the submission's source and then, one message at a
time, a function name and the arguments of each call; it sends back each call's result (a
nested list of floats, or what went wrong). The grader's reference values and seeds never
reach it. Messages are JSON lines on two pipes of their own (their file descriptors are the
arguments), so whatever the submission prints (on stdout and stderr, a capped file) cannot
be mistaken for an answer.
"""

import json
import math
import os
import sys
import traceback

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


def main():
    incoming = os.fdopen(int(sys.argv[1]), "r", encoding="utf-8")
    outgoing = os.fdopen(int(sys.argv[2]), "w", encoding="utf-8")

    def send(message):
        outgoing.write(json.dumps(message) + "\n")
        outgoing.flush()

    source = json.loads(incoming.readline())["source"]
    namespace = {"__name__": "submission"}
    try:
        exec(compile(source, "submission.py", "exec"), namespace)
    except SystemExit as exc:
        send({"loaded": False, "error": f"your file called sys.exit({exc.code!r}) while it was loading"})
        return
    except BaseException as exc:  # noqa: BLE001 - whatever the submission raises is its error
        send({"loaded": False, "error": "".join(traceback.format_exception_only(type(exc), exc)).strip()})
        return
    send({"loaded": True, "names": sorted(k for k, v in namespace.items() if callable(v))})
    import numpy as np

    for line in incoming:
        request = json.loads(line)
        function = namespace.get(request["function"])
        extra = {}
        if "reference" in request:
            extra = {"reference": _circle(request["reference"])}
        answers = []
        for args in request["calls"]:
            args = [np.asarray(a, dtype=float) if isinstance(a, list) else a for a in args]
            try:
                if "reference" in request:  # control_torque(t, q, qd, params, reference, kp, kd)
                    t, q, qd, params, kp, kd = args
                    value = function(t, q, qd, params, extra["reference"], kp, kd)
                else:
                    value = function(*args)
                answers.append(_describe(value))
            except SystemExit as exc:
                answers.append({"error": f"called sys.exit({exc.code!r})"})
            except BaseException as exc:  # noqa: BLE001
                answers.append({"error": "".join(traceback.format_exception_only(type(exc), exc)).strip()[:500]})
        send({"answers": answers})


if __name__ == "__main__":
    sys.setrecursionlimit(10_000)
    main()
