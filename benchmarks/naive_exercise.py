"""The exercise as a newcomer scripts it without rrarm: the yardstick `rrarm demo` is timed against.

Run:  .venv/bin/python benchmarks/naive_exercise.py OUT_DIR

Both cases of the exercise (horizontal, vertical), written from the textbook's equations with NumPy,
SciPy and Matplotlib only: the model and the operational-space law by hand, ``solve_ivp`` (DOP853,
rtol 1e-10) sampled at 100 Hz, the four figures a report shows (tip path, error, joint angles,
torques), and the animation of the arm saved with ``FuncAnimation(...).save`` to MP4 and to GIF,
redrawing every frame (25 fps, 251 frames), one save per format. It prints each case's final tip
error, so that the same numbers as rrarm's are known to come out. ``benchmarks/bench_demo.py`` times
it against ``rrarm demo`` in the same run.
"""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path

import imageio_ffmpeg
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def solve_case(path: Path, out: Path) -> float:
    s = tomllib.loads(path.read_text())
    a, ref, c = s["arm"], s["reference"], s["controller"]
    l1, l2, r1, r2, m1, m2, i1, i2 = (a[k] for k in ("l1", "l2", "r1", "r2", "m1", "m2", "iz1", "iz2"))
    g = a.get("g", 0.0)  # the horizontal case states no gravity
    alpha = i1 + i2 + m1 * r1**2 + m2 * (l1**2 + r2**2)
    beta, delta = m2 * l1 * r2, i2 + m2 * r2**2
    kp, kd = c["wn"] ** 2, 2 * c["zeta"] * c["wn"]
    cx, cy = ref["center"]
    rad, w = ref["radius"], ref["omega"]

    def model(q, qd):
        c2, s2 = np.cos(q[1]), np.sin(q[1])
        B = np.array([[alpha + 2 * beta * c2, delta + beta * c2], [delta + beta * c2, delta]])
        h = -beta * s2
        C = np.array([[h * qd[1], h * (qd[0] + qd[1])], [-h * qd[0], 0.0]])
        n2 = m2 * r2 * g * np.cos(q[0] + q[1])
        N = np.array([(m1 * r1 + m2 * l1) * g * np.cos(q[0]) + n2, n2])
        return B, C, N

    def kinematics(q, qd):
        s1, c1, s12, c12 = np.sin(q[0]), np.cos(q[0]), np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
        p = np.array([l1 * c1 + l2 * c12, l1 * s1 + l2 * s12])
        J = np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])
        w1, w12 = qd[0], qd[0] + qd[1]
        Jd = np.array([[-l1 * c1 * w1 - l2 * c12 * w12, -l2 * c12 * w12], [-l1 * s1 * w1 - l2 * s12 * w12, -l2 * s12 * w12]])
        return p, J, Jd

    def desired(t):
        return (np.array([cx + rad * np.cos(w * t), cy + rad * np.sin(w * t)]),
                np.array([-rad * w * np.sin(w * t), rad * w * np.cos(w * t)]),
                np.array([-rad * w * w * np.cos(w * t), -rad * w * w * np.sin(w * t)]))

    def control(t, q, qd):
        B, C, N = model(q, qd)
        p, J, Jd = kinematics(q, qd)
        pd, pdd, pddd = desired(t)
        y = pddd + kd * (pdd - J @ qd) + kp * (pd - p) - Jd @ qd
        return B @ np.linalg.solve(J, y) + C @ qd + N

    def rhs(t, x):
        q, qd = x[:2], x[2:]
        B, C, N = model(q, qd)
        return np.concatenate([qd, np.linalg.solve(B, control(t, q, qd) - C @ qd - N)])

    q0 = np.radians(s["initial"]["q_deg"])
    duration = s["simulation"]["duration"]
    t = np.linspace(0.0, duration, int(duration * 100) + 1)
    sol = solve_ivp(rhs, (0.0, duration), np.concatenate([q0, [0.0, 0.0]]), method="DOP853", t_eval=t,
                    rtol=1e-10, atol=1e-12)  # fmt: skip
    q, qd = sol.y[:2].T, sol.y[2:].T
    tips = np.array([kinematics(qq, ww)[0] for qq, ww in zip(q, qd)])
    goals = np.array([desired(tt)[0] for tt in t])
    error = np.linalg.norm(goals - tips, axis=1)
    torques = np.array([control(tt, qq, ww) for tt, qq, ww in zip(t, q, qd)])
    name = path.stem
    for title, x, ys, ylabel in (("tip path", None, None, None), ("tracking error", t, [error], "|e| [m]"),
                                 ("joint angles", t, [q[:, 0], q[:, 1]], "q [rad]"),
                                 ("joint torques", t, [torques[:, 0], torques[:, 1]], "u [N m]")):  # fmt: skip
        fig, ax = plt.subplots(figsize=(6, 4))
        if x is None:
            ax.plot(goals[:, 0], goals[:, 1], "--", label="reference")
            ax.plot(tips[:, 0], tips[:, 1], label="tip")
            ax.set_aspect("equal")
            ax.legend()
        else:
            for y in ys:
                ax.plot(x, y)
            ax.set_xlabel("t [s]")
            ax.set_ylabel(ylabel)
        ax.set_title(f"{name}: {title}")
        fig.savefig(out / f"{name}_{title.replace(' ', '_')}.png", dpi=100)
        plt.close(fig)
    # The animation: 25 fps of the 10 s, every frame redrawn in full by Animation.save.
    frames = np.linspace(0, len(t) - 1, 251).astype(int)
    fig, ax = plt.subplots(figsize=(6, 6))
    ax.set_xlim(-2.2, 2.2)
    ax.set_ylim(-2.2, 2.2)
    ax.set_aspect("equal")
    ax.plot(goals[:, 0], goals[:, 1], "--", color="0.6")
    (links,) = ax.plot([], [], "o-", lw=4)
    (trace,) = ax.plot([], [], color="tab:red")
    label = ax.text(-2.0, 2.0, "")

    def draw(k):
        i = frames[k]
        elbow = [l1 * np.cos(q[i, 0]), l1 * np.sin(q[i, 0])]
        links.set_data([0, elbow[0], tips[i, 0]], [0, elbow[1], tips[i, 1]])
        trace.set_data(tips[: i + 1, 0], tips[: i + 1, 1])
        label.set_text(f"t = {t[i]:.2f} s, |e| = {error[i]:.2e} m")
        return links, trace, label

    animation = FuncAnimation(fig, draw, frames=len(frames), blit=False, repeat=False)
    matplotlib.rcParams["animation.ffmpeg_path"] = imageio_ffmpeg.get_ffmpeg_exe()
    animation.save(out / f"{name}.mp4", writer=FFMpegWriter(fps=25, extra_args=["-vcodec", "libx264", "-pix_fmt", "yuv420p"]))
    animation.save(out / f"{name}.gif", writer=PillowWriter(fps=25))
    plt.close(fig)
    return float(error[-1])


def main(argv=None) -> int:
    out = Path((argv or sys.argv[1:])[0])
    out.mkdir(parents=True, exist_ok=True)
    for case in ("horizontal", "vertical"):
        print(f"{case}: final |e| = {solve_case(SCENARIOS / f'{case}.toml', out):.3e} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
