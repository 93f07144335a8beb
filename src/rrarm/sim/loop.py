"""Rules every simulation path shares: saturation, the singularity stop and its message."""

from __future__ import annotations

import numpy as np

__all__ = ["DEFAULT_SINGULARITY_THRESHOLD", "saturate", "singular_stop_message"]

#: |det J| [m^2] below which a run is stopped as singular. For l1 = l2 = 1 m
#: it is |sin q2| = 0.01, q2 within 0.57 deg of stretched or folded, where the
#: torques of the exercise's controller grow past 10^3 N m.
DEFAULT_SINGULARITY_THRESHOLD = 1e-2


def saturate(tau, limit):
    return tau if limit is None else np.clip(tau, -limit, limit)



def singular_stop_message(t_stop, q_stop, threshold):
    q_deg = np.degrees(q_stop)
    return (
        f"stopped at t = {t_stop:.4f} s: |det J| fell to {threshold:g} m^2 at "
        f"q = ({q_deg[0]:.2f}, {q_deg[1]:.2f}) deg, near a singular configuration (q2 = 0 or 180 deg)"
    )

