"""``mobman plot``: figures from traces, the HRI loop's command and displacement over time.

matplotlib is an extra (``pip install 'mobman[plot]'``): it is imported here, when a figure is
drawn, and its absence is a clear error naming the extra.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from agents.errors import MissingExtraError
from agents.mission.trace import read_trace

from ._common import ERRORS, app, console, fail

plot_app = typer.Typer(help="Figures from traces.", no_args_is_help=True)
app.add_typer(plot_app, name="plot")


def _pyplot() -> Any:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise MissingExtraError(
            "plotting needs matplotlib: pip install 'mobman[plot]' (or the dev extra)"
        ) from None
    return plt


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


@plot_app.command("hri")
def plot_hri_command(
    trace: Annotated[Path, typer.Argument(help="A trace from mobman launch --trace.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="The PNG to write.")],
    title: Annotated[str | None, typer.Option(help="Figure title.")] = None,
) -> None:
    """Velocity command and displacement against time, the releases marked (Figs. 7-10)."""
    try:
        written = plot_hri(trace, out, title)
    except ERRORS as exc:
        raise fail(exc) from None
    console.print(f"wrote {written}", highlight=False)


__all__ = ["plot_hri", "plot_hri_command", "releases"]
