"""What the robot is: the arm's parameters, kinematics and dynamics, other arms derived from it, and its other forms.

``arm`` (RRArm: B, C, N, p, J, J'), ``linalg2`` (written-out 2x2 algebra),
``uncertainty`` (payloads, parameter errors), ``symbolic`` (the model by
Euler-Lagrange in SymPy), ``export`` (MJCF, URDF), ``engines`` (MuJoCo and
Pinocchio adapters for cross-checks). Imports nothing else of rrarm.
"""

__all__: list[str] = []
