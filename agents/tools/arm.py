"""``mobman arm``: the arm's kinematics from a robot file: fk, ik, urdf, workspace.

Without ``--config`` the shipped RobuTER/ULM robot file is used.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import numpy as np
import typer
from rich.table import Table

from agents import shipped
from agents.errors import UsageError

from ._common import ERRORS, NUMBERS, JsonOption, app, console, fail, print_json, table

if TYPE_CHECKING:
    from kinematics import MDHArm

arm_app = typer.Typer(help="The arm's kinematics: fk, ik, urdf, workspace.", no_args_is_help=True)
app.add_typer(arm_app, name="arm")

RobotOption = Annotated[
    Path | None,
    typer.Option("--config", "-c", help="Robot file (default: the shipped robuter_ulm)."),
]
DegOption = Annotated[bool, typer.Option("--deg", help="Angles in degrees (default radians).")]


def _load_arm(config: Path | None) -> MDHArm:
    from kinematics import MDHArm  # Pinocchio: loaded only by the commands that need it

    try:
        return MDHArm.from_config(config if config is not None else shipped.robot())
    except ERRORS as exc:
        raise fail(exc) from None


def _pose_table(title: str, armMee: np.ndarray, seq: str, deg: bool) -> Table:  # noqa: N803
    from kinematics import matrix_to_euler

    unit = "deg" if deg else "rad"
    pose = table(title, "x [m]", "y [m]", "z [m]", f"{seq} [{unit}]")
    angles = matrix_to_euler(seq, armMee[:3, :3], degrees=deg)
    pose.add_row(*(f"{v:.5f}" for v in armMee[:3, 3]), " ".join(f"{a:.3f}" for a in angles))
    return pose


@arm_app.command("fk", context_settings=NUMBERS)
def fk_command(
    q: Annotated[list[float], typer.Argument(help="Joint angles q1..qn.")],
    config: RobotOption = None,
    deg: DegOption = False,
    euler: Annotated[str, typer.Option(help="Euler sequence to print the orientation in.")] = "ZXZ",
    json_out: JsonOption = False,
) -> None:
    """Forward kinematics: the pose armMee of the end effector in the arm frame R_M."""
    from kinematics import matrix_to_euler

    arm = _load_arm(config)
    scale = math.pi / 180 if deg else 1.0
    try:
        armMee = arm.fk(np.array(q) * scale)  # noqa: N806
        angles = matrix_to_euler(euler, armMee[:3, :3], degrees=deg)
    except ERRORS as exc:
        raise fail(exc) from None
    if json_out:
        print_json(
            {
                "position": armMee[:3, 3].tolist(),
                "euler": {"seq": euler, "angles": angles.tolist(), "unit": "deg" if deg else "rad"},
                "armMee": armMee.tolist(),
                "within_limits": arm.within_limits(np.array(q) * scale),
            }
        )
        return
    console.print(_pose_table("armMee", armMee, euler, deg))
    if not arm.within_limits(np.array(q) * scale):
        console.print("[yellow]warning:[/yellow] q is outside the joint limits")


@arm_app.command("ik", context_settings=NUMBERS)
def ik_command(
    x: float,
    y: float,
    z: float,
    euler: Annotated[
        tuple[str, float, float, float], typer.Option(help="SEQ A B C: orientation.")
    ] = ("ZXZ", 0.0, 0.0, 0.0),
    config: RobotOption = None,
    deg: DegOption = False,
    json_out: JsonOption = False,
) -> None:
    """Inverse kinematics of the pose (x, y, z [m]; Euler SEQ A B C) in the arm frame R_M."""
    from kinematics import euler_to_matrix
    from kinematics.frames import homogeneous

    arm = _load_arm(config)
    seq, *angles = euler
    try:
        target = homogeneous(euler_to_matrix(seq, angles, degrees=deg), (x, y, z))
        result = arm.ik(target)
    except ERRORS as exc:
        raise fail(exc) from None
    q_out = np.degrees(result.q) if deg else result.q
    summary = {
        "success": result.success,
        "q": q_out.tolist(),
        "unit": "deg" if deg else "rad",
        "position_error": result.position_error,
        "orientation_error": result.orientation_error,
        "iterations": result.iterations,
        "restarts": result.restarts,
    }
    if json_out:
        print_json(summary)
    else:
        title = f"IK of ({x}, {y}, {z}) m, {seq} {angles} {'deg' if deg else 'rad'}"
        joints = table(title, *(f"{name} [{summary['unit']}]" for name in arm.joint_names))
        joints.add_row(*(f"{v:.4f}" for v in q_out))
        console.print(joints)
        colour = "green" if result.success else "red"
        console.print(
            f"[{colour}]success={result.success}[/{colour}] position error "
            f"{result.position_error:.2e} m, orientation error {result.orientation_error:.2e} rad, "
            f"{result.iterations} iterations, {result.restarts} restarts"
        )
    if not result.success:
        raise typer.Exit(1)


@arm_app.command("urdf")
def urdf_command(
    config: RobotOption = None,
    output: Annotated[Path | None, typer.Option("--output", "-o", help="Write to a file.")] = None,
) -> None:
    """Print (or write) a URDF of the arm, with its collision shapes (the robot file's)."""
    from agents.control.collision_model import robot_shapes, urdf_collisions
    from kinematics.config import MobileManipulatorConfig, load_yaml

    arm = _load_arm(config)
    try:
        robot = load_yaml(
            config if config is not None else shipped.robot(), MobileManipulatorConfig
        )
    except ERRORS as exc:
        raise fail(exc) from None
    text = arm.to_urdf(collisions=urdf_collisions(robot_shapes(robot, arm)))
    if output is None:
        print(text, end="")
    else:
        output.write_text(text)


@arm_app.command("workspace")
def workspace_command(
    config: RobotOption = None,
    samples: Annotated[int, typer.Option(help="Joint vectors sampled within the limits.")] = 20000,
    json_out: JsonOption = False,
) -> None:
    """Sample the reachable workspace: height range, reach, radial reach per height band."""
    from kinematics.workspace import ArmWorkspace

    if samples < 1:
        raise fail(UsageError("--samples must be >= 1"))
    workspace = ArmWorkspace.sample(_load_arm(config), samples=samples)
    lo, hi = workspace.z_range
    summary = {
        "samples": samples,
        "z_min": lo,
        "z_max": hi,
        "reach": workspace.reach,
        "radial_max": float(np.nanmax(workspace.radial_max)),
    }
    if json_out:
        print_json(summary)
        return
    bands = table(f"workspace in R_M from {samples} samples", "z band [m]", "radial reach [m]")
    for i in range(0, len(workspace.radial_min), 4):
        rmin, rmax = workspace.radial_min[i], workspace.radial_max[i]
        if not np.isnan(rmin):
            bands.add_row(f"{workspace.z_edges[i]:+.2f}", f"{rmin:.2f} .. {rmax:.2f}")
    console.print(bands)
    console.print(f"height {lo:.3f} .. {hi:.3f} m, reach {workspace.reach:.3f} m")
