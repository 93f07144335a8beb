"""The adaptive laws' default gains against plain feedback linearization on the shipped 20 % mass error.

Run:  .venv/bin/python validation/adaptive_defaults.py

The exercise's vertical case, both link masses 20 % heavier in the controller's model (as
scenarios/studies/mass_error.toml), 10 s: each law with its default gains. Prints the steady-state RMS
error over the last 5 s and the peak torque; the adaptive defaults (rrarm.control.adaptive) were chosen so
that both beat feedback linearization on both.
"""

from __future__ import annotations

import rrarm
from rrarm.studies.parallel import run_each

LAWS = ("operational_space", "adaptive_operational", "joint_computed_torque", "adaptive_joint")


def run(kind: str):
    scenario = rrarm.parse_scenario({"initial": {"q_deg": [-60.0, 120.0]}, "arm": {"plane": "vertical"},
                                     "controller": {"type": kind, "model": {"relative_error": {"m1": 0.2, "m2": 0.2}}}})
    loop = rrarm.run_scenario(scenario).verdict.loop
    return kind, loop.steady_state_rms_error_m, max(loop.peak_torque_n_m)


def main():
    for kind, rms, peak in run_each(run, LAWS, workers=2):
        print(f"{kind:<24} steady RMS |e| {1e3 * rms:7.2f} mm   peak |tau| {peak:6.1f} N m")


if __name__ == "__main__":
    main()
