"""rrarm: model, control, simulate, verify and animate a planar two-link (RR) arm.

The exercise (``docs/exercise.md``): the arm's tip tracks a moving
circle by operational-space feedback linearization, in a horizontal and in a
vertical plane, and the run is verified against the designed error dynamics
e'' + K_D e' + K_P e = 0.

Examples
--------
>>> import numpy as np, rrarm
>>> arm = rrarm.RRArm(g=9.81)
>>> ctrl = rrarm.OperationalSpaceController(arm, rrarm.Circle(), kp=25.0, kd=10.0)
>>> res = rrarm.simulate(arm, ctrl, [-np.pi / 3, 2 * np.pi / 3], [0.0, 0.0], duration=3.0)
>>> res.success, bool(res.error_norm[-1] < 1e-3)
(True, True)
"""

from .model.arm import STANDARD_GRAVITY, RRArm
from .model.planar import Link, PlanarArm
from .control.clik import ClikPath, ClikSettings, closed_loop_inverse_kinematics
from .control.redundant import RedundantTaskController
from .control.redundant_sliding import RedundantSlidingModeController
from .sim.planar_run import PlanarRun, simulate_planar
from .analysis.redundant import RedundancyProfile, redundancy_profile, verify_redundant
from .control.planar_joint import JointPath, PlanarJointComputedTorque, PlanarJointPDGravity
from .analysis.planar_joint import verify_joint_tracking, verify_posture_regulation
from .control.planar_adaptive import PlanarAdaptiveController
from .analysis.planar_adaptive import verify_planar_adaptive
from .analysis.planar_verdicts import verify_planar
from .analysis.redundant_sliding import verify_redundant_sliding
from .control.controllers import (
    DEFAULT_DAMPING_RATIO,
    DEFAULT_NATURAL_FREQUENCY,
    OperationalSpaceController,
    gains_from_natural_frequency,
)
from .control.error_dynamics import predicted_error, predicted_settling_time
from .analysis.metrics import LoopMetrics, loop_metrics, settling_time
from .studies.experiment import ScenarioRun, run_scenario
from .studies.planar_experiment import PlanarScenarioRun
from .control.controllers import (
    JointComputedTorqueController,
    JointPDController,
    OperationalSpacePDController,
)
from .control.references import (
    Circle,
    Ellipse,
    FixedPoint,
    Lemniscate,
    Segment,
    circle_workspace_problem,
    reference_workspace_problem,
)
from .config.scenario import AnimationSettings, PlanarScenario, Scenario, ScenarioError, load_scenario, parse_scenario
from .sim.noise import MeasurementNoise
from .sim.result import ControlLog, SimulationResult
from .sim.simulate import SimulationSettings, simulate
from .model.uncertainty import perturbed_arm, with_payload, with_relative_errors
from .io.documents import package_version
from .analysis.verdict import Check, Verdict, VerificationSettings
from .kinds.verdicts import verify
from .model.environment import Environment, Wall
from .control.interaction import (
    AdmittanceController,
    ComplianceController,
    ForceController,
    HybridController,
    ImpedanceController,
)
from .control.adaptive import AdaptiveController
from .control.sliding_mode import SlidingModeController
from .control.robust import JointRobustController
from .control.law import Law
from .io.loading import FolderError, LoadedSweep, load_run, load_sweep


def __getattr__(name):
    # simulate_batch loads Numba, which takes a second to import: only on first use.
    if name in ("simulate_batch", "BatchResult"):
        from .analysis import batch

        return getattr(batch, name)
    raise AttributeError(f"module 'rrarm' has no attribute {name!r}")


__version__ = package_version()

__all__ = [
    "RRArm",
    "PlanarArm",
    "Link",
    "closed_loop_inverse_kinematics",
    "ClikSettings",
    "ClikPath",
    "RedundantTaskController",
    "RedundantSlidingModeController",
    "verify_redundant_sliding",
    "simulate_planar",
    "PlanarRun",
    "verify_redundant",
    "redundancy_profile",
    "RedundancyProfile",
    "JointPath",
    "PlanarJointComputedTorque",
    "PlanarJointPDGravity",
    "verify_joint_tracking",
    "verify_posture_regulation",
    "PlanarAdaptiveController",
    "verify_planar_adaptive",
    "verify_planar",
    "STANDARD_GRAVITY",
    "Circle",
    "FixedPoint",
    "Segment",
    "Ellipse",
    "Lemniscate",
    "circle_workspace_problem",
    "reference_workspace_problem",
    "OperationalSpaceController",
    "JointComputedTorqueController",
    "OperationalSpacePDController",
    "JointPDController",
    "AdaptiveController",
    "SlidingModeController",
    "JointRobustController",
    "ComplianceController",
    "ImpedanceController",
    "AdmittanceController",
    "ForceController",
    "HybridController",
    "Law",
    "Wall",
    "Environment",
    "gains_from_natural_frequency",
    "DEFAULT_NATURAL_FREQUENCY",
    "DEFAULT_DAMPING_RATIO",
    "simulate",
    "SimulationResult",
    "SimulationSettings",
    "MeasurementNoise",
    "ControlLog",
    "with_payload",
    "with_relative_errors",
    "perturbed_arm",
    "loop_metrics",
    "LoopMetrics",
    "predicted_error",
    "predicted_settling_time",
    "settling_time",
    "verify",
    "Verdict",
    "Check",
    "VerificationSettings",
    "Scenario",
    "AnimationSettings",
    "ScenarioError",
    "load_scenario",
    "load_run",
    "load_sweep",
    "LoadedSweep",
    "FolderError",
    "parse_scenario",
    "ScenarioRun",
    "PlanarScenario",
    "PlanarScenarioRun",
    "run_scenario",
    "simulate_batch",
    "BatchResult",
    "__version__",
]
