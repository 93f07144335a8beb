"""The compiled batch against walls: the loop with walls (rrarm.compiled.contact_loop) against `rrarm run`.

`rrarm run` integrates a scenario with walls by DOP853, stopping at each contact onset and loss; the batch by
fixed-step RK4, each onset and loss located inside its step and the step split there. The conformance matrix
(tests/test_conformance.py, make test-all) holds eleven rows to the contacts' tolerances; these are further checks
of the same loop, and of what the batch does around it. Those that compile a loop combination of their own are in
the slow tier (a new machine takes half a minute for each).
"""

import dataclasses

import numpy as np
import pytest
from helpers import REPO

import rrarm
from rrarm.compiled.batch import BatchWalls
from rrarm.studies.batch_runs import batch_spec
from rrarm.studies.points import scenario_at

INTERACTION = REPO / "scenarios" / "interaction"


def _batch(scenario, n=1, variations=None, **changes):
    spec = dataclasses.replace(batch_spec(scenario, variations or {}, n), keep_samples=True)
    return dataclasses.replace(spec, **changes).simulate()


def _shortened(name: str, duration: float):
    scenario = rrarm.load_scenario(INTERACTION / f"{name}.toml")
    return dataclasses.replace(scenario, simulation=dataclasses.replace(scenario.simulation, duration=duration))


@pytest.mark.slow  # compiles a loop of its own (about a minute on a new machine)
def test_direct_force_control_on_the_batch_is_rrarm_runs_run_to_the_contacts_tolerances():
    scenario = _shortened("press_force", 2.0)
    run, batch = rrarm.run_scenario(scenario), _batch(scenario)
    s = batch.samples
    events, expected = s.contact.events(0), [(e.t, e.wall, e.kind) for e in run.result.contact.events]
    assert [e[1:] for e in events] == [e[1:] for e in expected] == [(0, "onset")]
    assert abs(events[0][0] - expected[0][0]) < 1e-6
    tip = run.result.arm.tip_position(s.q[0, : run.result.t.size])
    assert np.max(np.linalg.norm(tip - run.result.p, axis=1)) < 1e-7
    read_back = batch.run_result(0, arm=scenario.plant, controller=run.controller, reference=scenario.reference,
                                 singularity_threshold=scenario.singularity_threshold,
                                 environment=scenario.environment)  # fmt: skip
    assert read_back.settings.simulated_by != run.result.settings.simulated_by
    force = read_back.contact.normal_force
    assert np.max(np.abs(force - run.result.contact.normal_force)) < 1e-6 * 10.0
    with pytest.raises(ValueError, match="pass the run's environment"):
        batch.run_result(0, arm=scenario.plant, controller=run.controller, reference=scenario.reference,
                         singularity_threshold=scenario.singularity_threshold)  # fmt: skip


@pytest.mark.slow  # compiles a loop of its own (about a minute on a new machine)
def test_a_run_with_more_events_than_its_record_holds_is_run_again_with_a_longer_one():
    # The impedance law's tip meets the wall four times on the circle: with room for one event the batch runs it
    # again with a longer record, and gives what the default record gives, to the bit.
    scenario = rrarm.load_scenario(INTERACTION / "circle_impedance.toml")
    whole = _batch(scenario, 2)
    walls = whole.samples.contact
    short = _batch(scenario, 2, walls=dataclasses.replace(batch_spec(scenario, {}, 2).walls, capacity=1))
    assert [walls.events(i) for i in range(2)] == [short.samples.contact.events(i) for i in range(2)]
    assert len(walls.events(0)) == 4 and list(short.samples.status) == ["completed"] * 2
    assert np.array_equal(whole.samples.q, short.samples.q, equal_nan=True)
    assert np.array_equal(whole.error_norm, short.error_norm, equal_nan=True)


@pytest.mark.slow  # compiles a loop of its own (about a minute on a new machine)
def test_each_run_presses_its_own_wall():
    # A Monte Carlo of the wall: each run's wall is its own, and each run is the batch of its point alone.
    base = _shortened("press_compliance", 1.5)
    values = {"wall_stiffness": np.array([5e3, 2e4]), "wall_damping": np.array([10.0, 90.0]),
              "wall_friction": np.array([0.0, 0.4])}  # fmt: skip
    both = _batch(base, 2, values)
    for i in range(2):
        alone = _batch(scenario_at(base, {k: float(v[i]) for k, v in values.items()}))
        assert np.array_equal(both.samples.q[i], alone.samples.q[0], equal_nan=True)
        assert both.samples.contact.events(i) == alone.samples.contact.events(0)
    # The same approach in free space, then each on its own wall: the soft one is pressed deeper.
    assert both.samples.contact.events(0)[0][0] == both.samples.contact.events(1)[0][0]
    assert both.samples.q_final[0, 0] != both.samples.q_final[1, 0]


def test_the_batch_refuses_what_its_walls_cannot_take_naming_the_argument():
    scenario = _shortened("press_compliance", 0.1)
    spec = batch_spec(scenario)
    with pytest.raises(ValueError, match="walls run on the loop of every kind: pass kinds="):
        dataclasses.replace(spec, kinds=None).simulate()
    with pytest.raises(ValueError, match="force sensor noise needs sampled-data control"):
        dataclasses.replace(spec, walls=BatchWalls(rows=spec.walls.rows, force_std=0.1)).simulate()
    with pytest.raises(ValueError, match="numbers per wall"):
        dataclasses.replace(spec, walls=BatchWalls(rows=spec.walls.rows[:, :5])).simulate()


# Compiles a loop of its own (half a minute on a new machine); the conformance matrix's walls-graze row holds a graze
# to `rrarm run` in the slow tier too.
@pytest.mark.slow
@pytest.mark.parametrize("depth", [1e-10, 2e-9])
def test_a_graze_within_one_step_is_an_onset_and_a_loss_on_both_paths(depth):
    # The exercise's circle reaches x = 1.5 m once; a wall `depth` inside it is touched for 30 to 95 us. The batch
    # finds it where the penetration's rate turns inside one step; `rrarm run` used to take the short contact for
    # a phase that ended where it began, and stopped as chattering.
    doc = {"arm": {"plane": "vertical"}, "initial": {"on_reference": True},
           "reference": {"type": "circle", "phase_deg": 90.0}, "simulation": {"duration": 5.0},
           "environment": {"walls": [{"point": [1.5 - depth, 0.0], "normal": [-1.0, 0.0], "stiffness": 5000.0,
                                      "damping": 10.0}]}}  # fmt: skip
    scenario = rrarm.parse_scenario(doc, origin="graze.toml")
    run, batch = rrarm.run_scenario(scenario), _batch(scenario)
    assert run.result.status == batch.samples.status[0] == "completed", run.result.message
    expected = [(e.t, e.wall, e.kind) for e in run.result.contact.events]
    events = batch.samples.contact.events(0)
    assert [e[2] for e in events] == [e[2] for e in expected] == ["onset", "loss"]
    assert max(abs(a[0] - b[0]) for a, b in zip(events, expected)) < 1e-7
    assert 2e-5 < events[1][0] - events[0][0] < 1e-3  # inside one 1 ms step


@pytest.mark.slow
@pytest.mark.parametrize("law", ["impedance", "force_control"])
def test_the_loop_with_walls_block_step_compiles_to_packed_simd_instructions(tmp_path, monkeypatch, law):
    # A guard on structure, not on time: a wall loop, Numba's min or a loop inside tanh in the loop over a block's
    # runs left it scalar (measured: the loop with walls 2.7 to 4.3 times slower); the ticks of sampled control,
    # one run at a time, held force control at 0.36 of the kernel.
    import re

    from rrarm.compiled import row_kernel
    from rrarm.kinds.controllers import CONTROLLERS
    from rrarm.kinds.references import REFERENCES

    monkeypatch.setenv(row_kernel.KERNEL_DIRECTORY_VARIABLE, str(tmp_path))  # compiled here: its code inspectable
    rows = CONTROLLERS[law].backends.rows
    point = REFERENCES["point"].backends.rows.function
    kinds = row_kernel.LoopKinds(rows.function, point, rows.states, rows.elbow, 9, 2, False, False, 2)
    module = row_kernel.assemble(kinds, "contact")
    X = np.zeros(module._BLOCK_ROWS * module.LANES)
    module._evaluate(X, 1, 1e-3, False)
    module._step_end(X, 1e-3, 1e-6, 1e-3)
    module._tick(X, 0, 0, np.zeros((4, 4)), np.zeros((4, 2)), np.zeros((4, 8)))  # noise on the joints and sensor
    for function in (module._evaluate, module._step_end, module._tick):
        asm = "\n".join(function.inspect_asm().values())
        assert re.search(r"\bvdivpd\b[^\n]*ymm", asm), f"{function.__name__} of {law} is no longer vectorized"
        assert not re.search(r"call\w*\s+\S*\b(sin|cos|tanh|atan2|fmod|exp)\b", asm)
