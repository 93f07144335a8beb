"""Are identification's standard errors honest? A Monte Carlo over measurement-noise seeds.

Run:  .venv/bin/python validation/identification_monte_carlo.py [--seeds 24] [--workers 2]

The plant: the vertical exercise's arm with joint friction (fv = 0.4, 0.25 N m s/rad,
fc = 0.3, 0.2 N m) that the controller's model leaves out, tracking the designed
excitation (scenarios/identification/excitation.toml: 3 periods of 10 s) under
sampled-data control at 1 kHz, a 30 N m torque limit and 0.01 deg of angle noise.
Each seed is one run (the single-run path: the compiled batch has no friction or
excitation) identified from its controller log, as `rrarm identify` does. For each
base parameter it prints the true value, the mean estimate, the spread of the
estimates over seeds beside the mean stated standard error (equal when the errors
are honest), the RMS of z = (estimate - true) / standard error (1 when honest)
and the fraction of seeds within two standard errors (0.95 when honest); and the
same run without noise (the method's own bias).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
SCENARIO = REPO / "scenarios" / "identification" / "excitation.toml"


def identify_seed(seed):
    """(estimate, standard error, truth) of one run; seed None: no noise."""
    import rrarm
    from rrarm.analysis.identification import identify_parameters
    from rrarm.model.regressor import base_parameters

    scenario = rrarm.load_scenario(SCENARIO)
    noise = None if seed is None else dataclasses.replace(scenario.noise, seed=seed)
    run = rrarm.run_scenario(dataclasses.replace(scenario, noise=noise))
    log = run.result.control
    model = identify_parameters(log.t, log.q_measured, log.tau, l1=scenario.arm_hat.l1, g=scenario.arm_hat.g,
                                coulomb_velocity=scenario.arm_hat.coulomb_velocity, zero_order_hold=True)  # fmt: skip
    return model.estimate, model.standard_error, base_parameters(scenario.plant)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=24)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    from rrarm.model.regressor import BASE_PARAMETERS, BASE_UNITS

    with ProcessPoolExecutor(args.workers) as pool:
        results = list(pool.map(identify_seed, [None, *range(1, args.seeds + 1)]))
    clean, noisy = results[0], results[1:]
    truth = clean[2]
    est = np.array([r[0] for r in noisy])
    se = np.array([r[1] for r in noisy])
    z = (est - truth) / se
    print(f"{len(noisy)} noise seeds, {SCENARIO.relative_to(REPO)}; bias = noise-free estimate - true")
    print(f"{'param':<8}{'true':>10}{'noise-free':>12}{'mean est':>11}{'spread':>10}{'mean se':>10}"
          f"{'RMS z':>8}{'|z|<2':>7}  unit")  # fmt: skip
    for j, (name, unit) in enumerate(zip(BASE_PARAMETERS, BASE_UNITS)):
        print(f"{name:<8}{truth[j]:>10.4g}{clean[0][j]:>12.5g}{est[:, j].mean():>11.5g}{est[:, j].std(ddof=1):>10.2g}"
              f"{se[:, j].mean():>10.2g}{np.sqrt(np.mean(z[:, j] ** 2)):>8.2f}{np.mean(np.abs(z[:, j]) < 2):>7.2f}  {unit}")  # fmt: skip
    print(f"all parameters: RMS z {np.sqrt(np.mean(z**2)):.2f}, within 2 se {np.mean(np.abs(z) < 2):.2f}; "
          f"worst relative error {np.max(np.abs(est - truth) / np.abs(truth)):.2%}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
