"""``mobman plot``: the HRI loop over time (``hri``), a mission's floor and paths (``mission``).

matplotlib is an extra (``pip install 'mobman[plot]'``): it is imported here, when a figure is
drawn, and its absence is a clear error naming the extra.
"""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from agents.errors import MissingExtraError
from agents.mission.record import BaseRecord
from agents.mission.trace import read_trace
from kinematics import Pose2D
from kinematics.geometry import rectangle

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


def _save(plt: Any, fig: Any, out: str | Path) -> Path:
    """Lay ``fig`` out, write it to ``out`` (PNG, its folder made), close it."""
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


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
    return _save(plt, fig, out)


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


def plot_mission(path: str | Path, out: str | Path, title: str | None = None) -> Path:
    """A mission's floor from its log: the map, every planned path, the true track, placements.

    The known obstacles and the sensed cells are HMRA's last map; each path is drawn from its
    start (a failed plan as a cross at its start); the ground-truth track of the base runs
    from a circle (start) to its footprint where it ended; each New Position sent to LMRA is
    the footprint dashed, and the target a star. A task's places (what SA asked HARA for)
    are diamonds, numbered; each object that moved, its true track from an open square to a
    filled one.
    """
    plt = _pyplot()
    from matplotlib.patches import Circle as CirclePatch
    from matplotlib.patches import Patch
    from matplotlib.patches import Polygon as PolygonPatch

    record = BaseRecord.read(path)
    fig, ax = plt.subplots(figsize=(8, 8))
    for obstacle in record.obstacles:
        patch: Patch
        if obstacle.type == "circle":
            patch = CirclePatch(obstacle.center, obstacle.radius)
        else:
            patch = PolygonPatch(np.array(obstacle.vertices), closed=True)
        patch.set(facecolor="0.55", edgecolor="0.25", zorder=1)
        ax.add_patch(patch)
    if record.cells:
        cells = np.array(record.cells)
        ax.scatter(*cells.T, s=4, marker="s", color="tab:brown", label="sensed", zorder=2)
    colours = plt.get_cmap("viridis")
    for n, plan in enumerate(record.paths):
        xy = np.array([(x, y) for x, y, _ in plan.poses])
        colour = colours(n / max(1, len(record.paths) - 1))
        if plan.success:
            took = plan.planning_time * 1e3
            label = f"{plan.purpose or 'path'}: {plan.length:.1f} m, {took:.0f} ms"
            ax.plot(*xy.T, "-", color=colour, lw=1.5, label=label, zorder=3)
        else:
            ax.plot(*xy[0], "x", color="tab:red", ms=9, label=f"no path: {plan.reason[:60]}")
    footprint = rectangle(*record.footprint) if record.footprint is not None else None
    for goal in record.goals:
        if footprint is not None:
            corners = Pose2D(goal.x, goal.y, goal.theta).transform_point(footprint)
            ax.add_patch(PolygonPatch(corners, fill=False, ls="--", ec="tab:blue", zorder=4))
        ax.plot(goal.x, goal.y, "+", color="tab:blue", ms=10, zorder=4)
    if len(record.truth):
        ax.plot(*record.truth[:, 1:3].T, "-", color="tab:orange", lw=2, label="base (truth)")
        ax.plot(*record.truth[0, 1:3], "o", color="tab:orange", zorder=5)
        if footprint is not None:
            corners = Pose2D(*record.truth[-1, 1:4]).transform_point(footprint)
            ax.add_patch(PolygonPatch(corners, fill=False, ec="tab:orange", lw=2, zorder=5))
    if record.target is not None:
        ax.plot(*record.target.position[:2], "*", color="tab:red", ms=14, label="target")
    for name, points in record.objects.items():
        if len(points) < 2:
            continue  # it never moved
        track = np.array(points)[:, 1:3]
        ax.plot(*track.T, ":", color="tab:purple", lw=1, zorder=6)
        ax.plot(*track[0], "s", mfc="none", mec="tab:purple", ms=7, zorder=6)
        ax.plot(*track[-1], "s", color="tab:purple", ms=7, zorder=6)
        ax.annotate(name, track[-1], fontsize=7, color="tab:purple", xytext=(4, 4),
                    textcoords="offset points")  # fmt: skip
    for n, place in enumerate(record.places):
        x, y, _ = place.pose.position
        ax.plot(x, y, "D", mfc="none", mec="tab:green", ms=9, zorder=6)
        where = f"{n + 1}: {place.object} on {place.support or 'the floor'}"
        ax.annotate(where, (x, y), fontsize=7, color="tab:green", xytext=(4, -10),
                    textcoords="offset points")  # fmt: skip
    if record.places:
        ax.plot([], [], "D", mfc="none", mec="tab:green", label="places asked (P1)")
    if any(len(p) > 1 for p in record.objects.values()):
        ax.plot([], [], "s:", color="tab:purple", ms=5, label="objects (truth): start, end")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.grid(alpha=0.3)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="best", fontsize=7)
    outcome = f"{record.outcome}: {record.reason}" if record.reason else record.outcome
    heading = title or f"{Path(path).stem} - {outcome or 'no outcome in the log'}"
    ax.set_title(textwrap.fill(heading[:300], 90), fontsize=9)
    return _save(plt, fig, out)


@plot_app.command("mission")
def plot_mission_command(
    log: Annotated[Path, typer.Argument(help="A mission's log (MCAP) from mobman launch.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="The PNG to write.")],
    title: Annotated[str | None, typer.Option(help="Figure title.")] = None,
) -> None:
    """The floor of a mission: map, planned paths, the base's true track, its placements."""
    try:
        written = plot_mission(log, out, title)
    except ERRORS as exc:
        raise fail(exc) from None
    console.print(f"wrote {written}", highlight=False)


__all__ = ["plot_hri", "plot_hri_command", "plot_mission", "plot_mission_command", "releases"]
