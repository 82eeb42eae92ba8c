"""Figures of simulation runs (matplotlib is imported inside the functions, with the Agg backend
when no display is set)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _plt():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path, dpi: int = 120) -> Path:
    """Lay out, write (creating the folder) and close a figure; returns the path."""
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    _plt().close(fig)
    return path


def plot_step_response(log, robot, joint: int, t_stop: float, path, title: str = "") -> Path:
    """Reference vs motor (÷ r) vs link position of one joint (0-based), the link deflection, and the
    TCP deviation after the stop; saved to ``path`` (PNG)."""
    from ..analysis.metrics import tcp_positions

    plt = _plt()
    t = log.t
    r = robot.drive.gear_ratio[joint]
    q_ref, _ = log.reference_interpolated()  # what the interpolating servo tracks
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    ax[0].plot(t, np.degrees(log.q_ref[:, joint]), "k--", label="reference q_d")
    ax[0].plot(t, np.degrees(log.q_m[:, joint] / r), label="motor q_m / r")
    ax[0].plot(t, np.degrees(log.q_r[:, joint]), label="link q_r")
    ax[0].set_ylabel(f"joint {joint + 1} [deg]")
    ax[0].legend(loc="best")
    ax[1].plot(t, 1e3 * (log.q_r[:, joint] - q_ref[:, joint]), label="link − reference")
    ax[1].plot(t, 1e3 * (log.q_m[:, joint] / r - q_ref[:, joint]), label="motor/r − reference")
    ax[1].set_ylabel("error [mrad]")
    ax[1].legend(loc="best")
    p = tcp_positions(robot, log.q_r)
    p_ref = tcp_positions(robot, q_ref)
    ax[2].plot(t, 1e3 * np.linalg.norm(p - p_ref, axis=1))
    ax[2].axvline(t_stop, color="grey", lw=0.8, ls=":")
    ax[2].set_ylabel("TCP error [mm]")
    ax[2].set_xlabel("time [s]")
    fig.suptitle(title)
    return save_figure(fig, path, dpi=110)
