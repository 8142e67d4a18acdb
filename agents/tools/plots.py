"""Figures from traces: the HRI loop's velocity command and displacement against time."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np


def _pyplot() -> Any:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise ImportError(
            "plotting needs matplotlib: pip install 'mobman[plot]' (or the dev extra)"
        ) from None
    return plt


def read_trace(path: str | Path) -> dict[str, np.ndarray]:
    """A trace CSV (``mobman launch --trace``) as columns."""
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        raise ValueError(f"{path}: no rows in the trace")
    header, data = rows[0], np.array(rows[1:], dtype=float)
    return {name: data[:, i] for i, name in enumerate(header)}


def releases(trace: dict[str, np.ndarray], threshold: float = 0.5) -> list[float]:
    """Times [s] at which the person lets go: the human force drops below ``threshold`` [N]."""
    force = np.linalg.norm(np.c_[trace["human_fx"], trace["human_fy"], trace["human_fz"]], axis=1)
    on = force > threshold
    return [float(trace["t"][i]) for i in range(1, len(on)) if on[i - 1] and not on[i]]


def plot_hri(path: str | Path, out: str | Path, title: str | None = None) -> Path:
    """The paper's figure for one trace: velocity command and displacement, releases marked.

    A third panel shows the base's heading and turn rate when the trace turns.
    """
    plt = _pyplot()
    trace = read_trace(path)
    t = trace["t"]
    turning = bool(np.abs(trace["wz"]).max() > 1e-3)
    panels = 3 if turning else 2
    fig, axes = plt.subplots(panels, 1, sharex=True, figsize=(8, 2.6 * panels))
    ax = axes[0]
    ax.plot(t, trace["vx"], label="$v_x$ command")
    ax.plot(t, trace["vy"], label="$v_y$ command")
    ax.set_ylabel("velocity [m/s]")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax = axes[1]
    for name, label in (("dx", "$\\Delta x$"), ("dy", "$\\Delta y$"), ("dz", "$\\Delta z$")):
        ax.plot(t, trace[name] * 1e3, label=label)
    ax.set_ylabel("displacement [mm]")
    ax.axhline(0.0, color="0.6", lw=0.8)
    if turning:
        ax = axes[2]
        ax.plot(t, np.degrees(trace["base_theta"]), label="heading (truth) [deg]")
        ax.plot(t, np.degrees(trace["wz"]), label="$\\omega_z$ command [deg/s]")
        ax.set_ylabel("deg, deg/s")
        ax.axhline(0.0, color="0.6", lw=0.8)
    for ax in axes:
        for release in releases(trace):
            ax.axvline(release, color="tab:red", ls="--", lw=1.0)
        ax.legend(loc="upper right", fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].set_title(title or Path(path).stem + " (dashed: release)")
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
