"""simulate_batch: every run equals the single-run simulation with the same fixed-step scheme."""

import subprocess
import sys

import numpy as np
import pytest
from helpers import EXERCISE_Q0

import rrarm
from rrarm.compiled.batch import ARM_FIELDS


def single(arm, arm_hat, kp, kd, reference, q0, qd0, duration, **options):
    ctrl = rrarm.OperationalSpaceController(arm_hat, reference, kp=kp, kd=kd)
    return rrarm.simulate(arm, ctrl, q0, qd0, duration, **options)


# The every-stage case (12 s here) is in the slow tier: the fast one keeps the sampled case, and every sweep test
# runs the batch at every stage.
@pytest.mark.parametrize("control_rate", [pytest.param(None, id="every-stage", marks=pytest.mark.slow),
                                          pytest.param(200.0, id="zoh-200Hz")])  # fmt: skip
def test_batch_runs_equal_single_runs_with_mixed_parameters(rng, control_rate):
    n = 40
    nominal = rrarm.RRArm(g=9.81)
    plant = {"m1": rng.uniform(0.8, 1.2, n), "m2": rng.uniform(0.8, 1.2, n), "iz2": rng.uniform(0.8, 1.2, n)}
    model = {"m2": rng.uniform(0.8, 1.2, n), "g": 9.81}
    kp = rng.uniform(9.0, 49.0, (n, 2))
    kd = rng.uniform(4.0, 14.0, (n, 2))
    center = np.column_stack([rng.uniform(0.9, 1.1, n), rng.uniform(0.9, 1.1, n)])
    radius, omega, phase = rng.uniform(0.3, 0.5, n), rng.uniform(-1.5, 1.5, n), rng.uniform(-1, 1, n)
    q0 = EXERCISE_Q0 + rng.uniform(-0.1, 0.1, (n, 2))
    limit = np.where(rng.uniform(size=(n, 2)) < 0.3, 40.0, np.inf)
    batch = rrarm.simulate_batch(nominal, q0, np.zeros(2), 1.5, plant=plant, model=model, kp=kp, kd=kd, center=center,
                                 radius=radius, omega=omega, phase=phase, torque_limit=limit, control_rate=control_rate,
                                 keep_samples=True)  # fmt: skip
    assert batch.q.shape == (n, 151, 2)
    assert batch.success.sum() >= 30  # a few saturated runs may be thrown out of the workspace
    for i in rng.choice(np.flatnonzero(batch.success), size=6, replace=False):
        arm = rrarm.RRArm(**{k: (plant[k][i] if k in plant else getattr(nominal, k)) for k in ARM_FIELDS})
        arm_hat = rrarm.RRArm(**{k: (np.broadcast_to(model[k], n)[i] if k in model else getattr(nominal, k))
                                 for k in ARM_FIELDS})  # fmt: skip
        ref = rrarm.Circle(center=center[i], radius=radius[i], omega=abs(omega[i]), phase=phase[i],
                           clockwise=bool(omega[i] < 0))  # fmt: skip
        options = {"method": "RK4", "max_step": 1e-3} if control_rate is None else \
            {"control_rate": control_rate, "plant_step": 1e-3}  # fmt: skip
        res = single(arm, arm_hat, kp[i], kd[i], ref, q0[i], [0.0, 0.0], 1.5, torque_limit=limit[i], **options)
        np.testing.assert_allclose(batch.q[i], res.q, rtol=0, atol=1e-12)
        np.testing.assert_allclose(batch.qd[i], res.qd, rtol=0, atol=1e-11)
        np.testing.assert_allclose(batch.error_norm[i], res.error_norm, rtol=0, atol=1e-12)
        np.testing.assert_allclose(batch.q_final[i], res.q[-1], atol=1e-12)


def test_batch_metrics_and_rk4_accuracy():
    arm = rrarm.RRArm(g=9.81)
    batch = rrarm.simulate_batch(arm, EXERCISE_Q0, [0.0, 0.0], 10.0, n_runs=2)
    # RK4 at 1 ms is itself close to the closed form of the error dynamics.
    e_pred, _ = rrarm.predicted_error(batch.t, [0.5, 1.0], [0.0, 0.5], [25.0, 25.0], [10.0, 10.0])
    assert np.max(np.abs(batch.error_norm[0] - np.linalg.norm(e_pred, axis=1))) < 1e-9
    assert batch.settling_time[0] == pytest.approx(1.89, abs=0.011)
    assert batch.final_error[0] < 1e-10 and batch.steady_state_rms_error[0] < 1e-9
    np.testing.assert_allclose(batch.peak_torque[0], [106.738, 22.060], atol=1e-3)
    assert batch.q is None  # samples kept only on request


def test_batch_reports_singular_and_diverging_runs():
    arm = rrarm.RRArm()
    batch = rrarm.simulate_batch(arm, EXERCISE_Q0, [0.0, 0.0], 5.0, center=[(1.0, 1.0), (0.0, 0.0), (1.0, 1.0)],
                                 radius=[0.5, 1.9, 0.5], omega=[1.0, 0.5, 1.0], kp=[25.0, 100.0, 1e9],
                                 kd=[10.0, 2.0, 1.0])  # fmt: skip
    # A fixed step may jump from just outside the singularity threshold straight to a diverged
    # state (the torques grow without bound there), so either stop reason is a failure.
    assert batch.status[0] == "completed" and batch.status[1] in ("singularity", "diverged")
    assert batch.status[2] == "diverged"
    assert batch.success.tolist() == [True, False, False]
    assert np.isnan(batch.error_norm[1, -1]) and np.isinf(batch.settling_time[2])


def test_bad_batch_arguments_are_named():
    arm = rrarm.RRArm()
    with pytest.raises(ValueError, match="different lengths"):
        rrarm.simulate_batch(arm, EXERCISE_Q0, [0, 0], 1.0, kp=np.ones(3) * 25, radius=np.ones(4) * 0.5)
    with pytest.raises(ValueError, match="whole number of steps"):
        rrarm.simulate_batch(arm, EXERCISE_Q0, [0, 0], 1.0005)
    with pytest.raises(ValueError, match="control period"):
        rrarm.simulate_batch(arm, EXERCISE_Q0, [0, 0], 1.0, control_rate=300.0)
    with pytest.raises(ValueError, match="lengths and masses must be > 0"):
        rrarm.simulate_batch(arm, EXERCISE_Q0, [0, 0], 1.0, plant={"m1": [1.0, -1.0]})
    with pytest.raises(ValueError, match="centre of mass must lie on its link"):
        rrarm.simulate_batch(arm, EXERCISE_Q0, [0, 0], 1.0, model={"r2": [0.5, 1.5]})
    with pytest.raises(ValueError, match=r"\|omega\| \* duration \+ \|phase\| must stay below 100000 rad"):
        rrarm.simulate_batch(arm, EXERCISE_Q0, [0, 0], 10.0, omega=[1.0, 2e4])


def test_without_numba_the_same_code_gives_the_same_numbers(tmp_path):
    # A fresh interpreter in which numba cannot be imported runs the kernel as plain Python.
    script = tmp_path / "plain.py"
    script.write_text(
        "import sys\n"
        "sys.modules['numba'] = None\n"
        "import numpy as np, rrarm\n"
        "from rrarm.compiled import batch\n"
        "assert not batch.NUMBA_AVAILABLE\n"
        "r = rrarm.simulate_batch(rrarm.RRArm(g=9.81), [[-1.0, 2.0], [-1.1, 2.1]], [0, 0], 0.2, kp=[25.0, 36.0],\n"
        "                         torque_limit=[np.inf, 60.0], keep_samples=True)\n"
        "parts = [r.q.ravel(), r.qd.ravel(), r.error_norm.ravel(), r.peak_torque.ravel()]\n"
        "np.save(sys.argv[1], np.concatenate(parts))\n"
    )
    out = tmp_path / "plain.npy"
    subprocess.run([sys.executable, str(script), str(out)], check=True, timeout=600)
    compiled = rrarm.simulate_batch(rrarm.RRArm(g=9.81), [[-1.0, 2.0], [-1.1, 2.1]], [0, 0], 0.2, kp=[25.0, 36.0],
                                    torque_limit=[np.inf, 60.0], keep_samples=True)  # fmt: skip
    assert rrarm.compiled.batch.NUMBA_AVAILABLE
    expected = np.concatenate([compiled.q.ravel(), compiled.qd.ravel(), compiled.error_norm.ravel(),
                               compiled.peak_torque.ravel()])  # fmt: skip
    np.testing.assert_allclose(np.load(out), expected, rtol=0, atol=1e-13)


@pytest.mark.slow
def test_the_kernels_hot_loop_compiles_to_packed_simd_instructions():
    # A guard on structure, not on time: a library call or a branch in the loop over runs makes LLVM
    # leave it scalar (about 4x slower). Packed divides appear only if the right-hand side vectorized.
    import re

    from numba import njit

    from rrarm.compiled import kernel as batch_kernel

    @njit(error_model="numpy")
    def one_stage(value):
        # As in _run_block: a block allocated here, so its shape is known when compiling.
        X = np.full((batch_kernel._BLOCK_ROWS, batch_kernel.LANES), value)
        batch_kernel._rk4_stage(X, 1, 1e-3, False, False)
        return X[batch_kernel._K3, 0]

    one_stage(1.0)
    asm = "\n".join(one_stage.inspect_asm().values())
    assert re.search(r"\bv?divpd\b", asm), "the batch kernel's loop over runs is no longer vectorized"
    assert not re.search(r"call\w*\s+\S*\b(sin|cos|sincos)\b", asm)
