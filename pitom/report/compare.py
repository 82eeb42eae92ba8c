"""Figures of the Chapter 4 comparative study (:mod:`pitom.studies.compare`), like the thesis'
Figures 4.9 and 4.10. matplotlib is imported inside the functions (Agg backend without a display).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .figures import _plt, save_figure

_STYLE = {"I": ("k", "-"), "II": ("tab:red", "--"), "III": ("tab:blue", "-."), "IV": ("tab:green", ":")}


def plot_trajectories(setup, results, path, joint: int = 1) -> Path:
    """Figure 4.9: the planned and the filtered reference position and velocity of ``joint``
    (0-based; joint 2 by default) for every case, against time [s]."""
    plt = _plt()
    fig, ax = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    for res in results:
        c, ls = _STYLE[res.case.value]
        ref = res.reference
        n = ref.planned.shape[1]
        ax[0].plot(ref.t[:n], ref.planned[0, :, joint], color=c, ls=ls, lw=0.8, alpha=0.5)
        ax[0].plot(ref.t, ref.derivs[0, :, joint], color=c, ls=ls, lw=1.6, label=f"{res.case.value}: {res.label}")
        ax[1].plot(ref.t[:n], ref.planned[1, :, joint], color=c, ls=ls, lw=0.8, alpha=0.5)
        ax[1].plot(ref.t, ref.derivs[1, :, joint], color=c, ls=ls, lw=1.6)
        for a in ax:
            a.axvline(res.cycle_time, color=c, ls=ls, lw=0.6)
    ax[0].set_ylabel(f"q{joint + 1} [rad]")
    ax[1].set_ylabel(f"q̇{joint + 1} [rad/s]")
    ax[1].set_xlabel("t [s]  (thin: planned, thick: filtered reference; vertical: reference at rest)")
    ax[0].legend(fontsize=8)
    ax[0].set_title(f"{setup.robot.name}: motion trajectories for joint {joint + 1} (Figure 4.9)")
    for a in ax:
        a.grid(alpha=0.3)
    return save_figure(fig, path)


def settled_deviation(res) -> tuple[np.ndarray, np.ndarray]:
    """Figure 4.10(b)'s series of one case: (time after the reference stops [s], ‖TCP − settled TCP‖ [m]) over the
    log from the stop on, about the same settled TCP as the table's ``settling_mm`` (the mean of the log's last
    0.1 s, :func:`pitom.analysis.metrics.residual_vibration`), so that its peak is that number. (It was the deviation
    from the last sample: a still-ringing TCP's one instant, every curve pulled to 0 at the end; user trial 3, F17.)
    A case that stopped early has no settled TCP: empty series."""
    t = res.log.t
    if res.settled_tcp is None:
        return np.empty(0), np.empty(0)
    after = t >= res.cycle_time
    return t[after] - res.cycle_time, np.linalg.norm(res.tcp[after] - res.settled_tcp, axis=1)


def plot_results(setup, results, path, joint: int = 1) -> Path:
    """Figure 4.10: (a) motor tracking error of ``joint`` (link side, mrad) against time, (b) TCP
    deviation from its settled position after the reference stops (mm; :func:`settled_deviation`), (c) the TCP paths in the
    vertical x–z plane against the planned one (mm)."""
    plt = _plt()
    fig = plt.figure(figsize=(11, 8))
    ax_a = fig.add_subplot(2, 2, 1)
    ax_b = fig.add_subplot(2, 2, 2)
    ax_c = fig.add_subplot(2, 1, 2)
    p0 = setup.planned_tcp[0]
    ax_c.plot(1e3 * (setup.planned_tcp[:, 0] - p0[0]), 1e3 * (setup.planned_tcp[:, 2] - p0[2]), color="0.6", lw=4,
              label="planned path")
    for res in results:
        c, ls = _STYLE[res.case.value]
        lab = f"{res.case.value}: {res.label}"
        ax_a.plot(res.motor_error_t, 1e3 * res.motor_error[:, joint], color=c, ls=ls, lw=1.2, label=lab)
        t_b, dev = settled_deviation(res)
        ax_b.plot(t_b, 1e3 * dev, color=c, ls=ls, lw=1.2, label=lab)
        ax_c.plot(1e3 * (res.tcp[:, 0] - p0[0]), 1e3 * (res.tcp[:, 2] - p0[2]), color=c, ls=ls, lw=1.2, label=lab)
    ax_a.set_xlabel("t [s]")
    ax_a.set_ylabel(f"e_m{joint + 1} / r [mrad]")
    ax_a.set_title(f"(a) motor tracking error, joint {joint + 1}")
    ax_b.set_xlabel("time after the reference stops [s]")
    ax_b.set_ylabel("|TCP − settled| [mm]")
    ax_b.set_title("(b) residual TCP vibration (settled: mean of the last 0.1 s)")
    ax_c.set_xlabel("x − x0 [mm]")
    ax_c.set_ylabel("z − z0 [mm]")
    ax_c.set_title("(c) TCP paths (relative to the rest position at t = 0)")
    ax_c.set_aspect("equal", adjustable="datalim")
    ax_c.legend(fontsize=8, loc="lower center")
    for a in (ax_a, ax_b, ax_c):
        a.grid(alpha=0.3)
    fig.suptitle(f"{setup.robot.name}: Chapter 4 comparison (Figure 4.10)")
    return save_figure(fig, path)


def plot_compare(setup, results, directory) -> list[Path]:
    """Both figures into ``directory``: compare_trajectories.png (4.9), compare_results.png (4.10)."""
    d = Path(directory)
    return [plot_trajectories(setup, results, d / "compare_trajectories.png"),
            plot_results(setup, results, d / "compare_results.png")]
