"""The compiled n-link batch against `rrarm.simulate_planar`: one scenario, one answer.

The batch writes the arm in its base parameters (O(n^2) sums) and solves by Cholesky; the library sums its
constant tensors and calls LAPACK. Every resolution of the redundant task law, every secondary objective, every
reference kind, a wrong model and a run that stops at a singularity are run both ways: every sample agrees to
round-off, the run ends the same way with the same message, and the verdict (the library's function on either
run) agrees check by check. A sweep of the task law then runs in the batch (its rows against `rrarm run` are
tests/test_planar_scenarios.py's).
"""

import numpy as np
import pytest

import rrarm
from rrarm.compiled.planar_batch import simulate_planar_task_batch
from rrarm.kinds.references import reference_kind
from rrarm.model.planar import Link, PlanarArm, preset
from rrarm.model.uncertainty import with_link_errors
from rrarm.studies.planar_points import reference_row

ARM = preset("siciliano_3r", g=9.81)
Q0 = np.radians([30.0, 60.0, -45.0])
CIRCLE = rrarm.Circle(center=(0.8, 0.3), radius=0.2)
DURATION = 0.5  # [s]


def _both(plant, laws, q0, duration=DURATION):
    batch = simulate_planar_task_batch(
        [plant] * len(laws), laws, [reference_row(law.reference) for law in laws], [q0] * len(laws),
        np.zeros((len(laws), plant.n)), duration,
    )  # fmt: skip
    return [(rrarm.simulate_planar(plant, law, q0, np.zeros(plant.n), duration), run) for law, run in zip(laws, batch)]


def _agree(alone, batch, tolerance):
    assert (batch.status, batch.message, batch.t.size) == (alone.status, alone.message, alone.t.size)
    scale = 1.0 + np.abs(alone.table())
    assert np.max(np.abs(batch.table() - alone.table()) / scale) < tolerance
    mine, theirs = rrarm.verify_planar(batch), rrarm.verify_planar(alone)
    assert mine.passed == theirs.passed
    for a, b in zip(mine.checks, theirs.checks, strict=True):
        assert (a.name, a.passed, a.reason) == (b.name, b.passed, b.reason)
        if b.measured is not None and np.isfinite(b.measured):
            # Round-off figures (a null space of 1e-16) differ by round-off: judged against the check's bound.
            bound = b.threshold if isinstance(b.threshold, float) and b.threshold > 0 else abs(b.measured)
            assert abs(a.measured - b.measured) <= 1e-6 * max(bound, abs(b.measured), 1e-12), a.name


# joint_space in the fast tier; the other resolutions, sliding mode's and the other cases in make test-all (and the
# conformance matrix's n-link rows).
SLOW = pytest.mark.slow


@pytest.mark.parametrize("compensation", ["joint_space", pytest.param("khatib", marks=SLOW),
                                          pytest.param("pseudo_inverse", marks=SLOW)])  # fmt: skip
def test_every_resolution_and_objective_runs_in_the_batch_as_the_library_runs_it(compensation):
    laws = [
        rrarm.RedundantTaskController(ARM, CIRCLE, compensation=compensation),
        rrarm.RedundantTaskController(ARM, CIRCLE, compensation=compensation, secondary="manipulability", k0=5.0,
                                      null_damping=2.0),
        rrarm.RedundantTaskController(ARM, CIRCLE, compensation=compensation, secondary="posture", k0=5.0,
                                      posture=(0.3, 1.0, -0.5)),
    ]  # fmt: skip
    limited = PlanarArm(ARM.links, g=9.81, joint_limits=((-3.0, 3.0), (-2.5, 2.5), (-2.0, 0.5)))
    laws.append(rrarm.RedundantTaskController(limited, CIRCLE, compensation=compensation, secondary="joint_range",
                                              k0=3.0))  # fmt: skip
    for law, (alone, batch) in zip(laws, _both(ARM, laws, Q0)):
        # The manipulability's gradient is central differences of step 1e-6: round-off grows by 1e6 there.
        _agree(alone, batch, 1e-7 if law.secondary == "manipulability" else 1e-11)


@SLOW
def test_every_reference_kind_and_seven_links_and_a_wrong_model():
    references = [
        CIRCLE,
        rrarm.FixedPoint((0.9, 0.5)),
        rrarm.Segment(start=(1.0, 0.3), end=(0.6, 0.6), duration=0.4),
        rrarm.Ellipse(center=(0.8, 0.3), semi_axes=(0.2, 0.1), omega=2.0),
        rrarm.Lemniscate(center=(0.8, 0.3), half_width=0.2, half_height=0.1),
    ]
    assert {reference_kind(r).name for r in references} >= {"circle", "point", "segment", "ellipse", "lemniscate"}
    model = with_link_errors(ARM, {"mass": [0.2, -0.1, 0.3], "com": [0.1] * 3, "inertia": [0.2] * 3})
    laws = [rrarm.RedundantTaskController(model, r, null_damping=1.0) for r in references]
    for alone, batch in _both(ARM, laws, Q0):
        _agree(alone, batch, 1e-11)
    seven = PlanarArm(tuple(Link(2.0 / 7, 1.0 / 7, 1.0, (2.0 / 7) ** 2 / 12, 0.1, 0.05) for _ in range(7)), g=9.81)
    law = rrarm.RedundantTaskController(seven, rrarm.Circle(), secondary="manipulability", k0=2.0, null_damping=1.0)
    [(alone, batch)] = _both(seven, [law], np.full(7, 1.5 / 7))
    _agree(alone, batch, 1e-7)


def test_a_run_that_meets_a_singularity_stops_where_and_as_the_library_s_does():
    # A circle partly beyond the reach of 1.5 m: the arm stretches out and its Jacobian loses rank at 0.44 s.
    law = rrarm.RedundantTaskController(ARM, rrarm.Circle(center=(0.9, 0.0), radius=0.7, omega=1.0))
    [(alone, batch)] = _both(ARM, [law], np.radians([-20.0, 20.0, 20.0]), duration=2.0)
    assert alone.status == "singular" and "stopped at t = " in alone.message
    _agree(alone, batch, 1e-9)


def test_a_grid_of_the_task_law_runs_in_the_batch_and_says_so_and_a_joint_law_s_one_run_per_process(tmp_path):
    from helpers import rrarm_cli

    from test_planar_scenarios import KIND_TABLES, _sweep, _with

    out = rrarm_cli("sweep", _sweep(tmp_path, "k0 = [10.0, 40.0]"), "--out", tmp_path / "out")
    assert out.returncode == 0 and "in the compiled n-link batch, each judged as `rrarm run` judges it" in out.stdout
    other = _with(controller=KIND_TABLES["joint_computed_torque"], simulation={"duration": 0.5})
    out = rrarm_cli("sweep", _sweep(tmp_path, "clik_gain = [10.0, 20.0]", base=other), "--out", tmp_path / "other")
    assert out.returncode == 0 and "each as `rrarm run` runs it" in out.stdout, out.stdout + out.stderr


@pytest.mark.parametrize("compensation", ["joint_space", pytest.param("khatib", marks=SLOW),
                                          pytest.param("pseudo_inverse", marks=SLOW)])  # fmt: skip
def test_sliding_mode_runs_in_the_batch_as_the_library_runs_it(compensation):
    # Its demand p_d'' + Lambda e' + K sat(s / phi) resolved as the task law's: exact and 20 % heavier models,
    # the boundary layer thin enough that the saturation switches along the run.
    model = with_link_errors(ARM, {"mass": [0.2] * 3, "inertia": [0.2] * 3})
    laws = [
        rrarm.RedundantSlidingModeController(arm, CIRCLE, sliding_gain=5.0, disturbance_bound=2.0, reaching_rate=0.5,
                                             boundary_layer=0.005, compensation=compensation, null_damping=2.0)
        for arm in (ARM, model)
    ]  # fmt: skip
    for alone, batch in _both(ARM, laws, Q0):
        _agree(alone, batch, 1e-9)
