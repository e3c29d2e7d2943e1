"""The offline feasibility checker: checks (1)–(3) in order of cost, and a named report.

``check_feasibility(source, current, start=None, optimise=False)``: ``source`` is a
demonstration file or folder (``dmp.load_demonstrations``; the first demonstration), a
``Demonstration``, a DMP ``Rollout`` or a :class:`Trajectory`; ``current`` a band name, a jet
power [%], a world vector [m/s] or a current model (:mod:`uvms_opt.feasibility.currents`).
Check (3) runs when ``optimise``; its verdict uses :data:`EE_TOLERANCE_M` and
:data:`VEHICLE_TOLERANCE_M` on the closest feasible trajectory's deviation. With ``hold`` the
report adds the station hold at the trajectory's end (:mod:`uvms_opt.feasibility.station_hold`:
the vehicle at rest there, the tool pushing with ``push_force_n`` into the panel, in the
current at that sample): whether the thrusters hold it at the trajectory's heading, and along the
current's direction (the target's +x, the jet's, in still water) the strongest flow held there
and at the best heading. It informs; it does not change the verdict (the trajectory can be
followed and still not be held with the push at its end, or the reverse).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
from collections.abc import Sequence

import numpy as np

from dmp.base import Rollout
from dmp.demonstration import Demonstration
from robot_model.arm_catalogue import ECA_ARM
from robot_model.conventions import matrix_to_rpy
from robot_model.pinocchio_model import UvmsModel
from robot_model.task_frames import TargetFrame
from robot_model.thrusters import ThrusterSet
from uvms_opt.errors import ControllerError
from uvms_opt.feasibility.checks import (
    KinematicResult,
    check_kinematics,
    check_thrust,
    vehicle_poses,
)
from uvms_opt.feasibility.currents import CurrentSpec, currents_along
from uvms_opt.feasibility.optimal import SOLVERS, closest_trajectory
from uvms_opt.feasibility.samples import default_target
from uvms_opt.feasibility.station_hold import Station, StationHold, hold_envelope
from uvms_opt.feasibility.trajectory import (
    Trajectory,
    from_demonstration,
    from_rollout,
    load_trajectories,
)
from uvms_opt.nmpc.layout import StateLayout

EE_TOLERANCE_M = 0.05
VEHICLE_TOLERANCE_M = 0.1


@dataclasses.dataclass(frozen=True)
class Binding:
    """A binding constraint.

    Fields: ``kind`` (thruster | joint | workspace | deviation), ``name``, ``limit``
    (lower | upper | reach | tolerance) and a ``detail`` in words.
    """

    kind: str
    name: str
    limit: str
    detail: str


@dataclasses.dataclass(frozen=True)
class FeasibilityReport:
    """The checker's answer.

    Attributes:
        name: The trajectory's source.
        feasible: Every check run passed.
        first_infeasible_s: First infeasible time over the checks run, None if feasible.
        failed_check: Which check found it (``kinematics`` | ``thrust`` | ``optimisation``).
        binding: The binding constraints at that time.
        current_world_m_s: The current used (3,).
        t_s: Sample times (n,); ``joint_margin_rad``, ``thrust_margin_n`` margins (n,).
        checks: Per check: passed and first failure time.
        max_deviation_m: Check (3): the closest feasible trajectory's max tool and vehicle
            deviation (None when not run).
        station_hold: The hold at the end (module docstring; None when not asked, ``error``
            when the arm cannot reach the end's tool pose).
    """

    name: str
    feasible: bool
    first_infeasible_s: float | None
    failed_check: str | None
    binding: list[Binding]
    current_world_m_s: np.ndarray
    t_s: np.ndarray
    joint_margin_rad: np.ndarray
    thrust_margin_n: np.ndarray
    checks: dict
    max_deviation_m: dict | None
    station_hold: dict | None = None

    def to_dict(self) -> dict:
        """JSON-ready dictionary (margins as lists)."""
        return {
            "name": self.name,
            "feasible": self.feasible,
            "first_infeasible_s": self.first_infeasible_s,
            "failed_check": self.failed_check,
            "binding": [dataclasses.asdict(b) for b in self.binding],
            "current_world_m_s": self.current_world_m_s.tolist(),
            "checks": self.checks,
            "max_deviation_m": self.max_deviation_m,
            "station_hold": self.station_hold,
            "margins": {
                "t_s": self.t_s.tolist(),
                "joint_margin_rad": np.nan_to_num(self.joint_margin_rad, nan=-1.0).tolist(),
                "thrust_margin_n": self.thrust_margin_n.tolist(),
            },
        }

    def text(self) -> str:
        """Human-readable summary."""
        head = "FEASIBLE" if self.feasible else "INFEASIBLE"
        lines = [f"{self.name}: {head} (current {np.round(self.current_world_m_s, 3)} m/s)"]
        for check, result in self.checks.items():
            state = "pass" if result["passed"] else f"fails at {result['first_failure_s']:.1f} s"
            lines.append(f"  check {check}: {state}")
        if not self.feasible:
            lines.append(
                f"  first infeasible at t = {self.first_infeasible_s:.1f} s ({self.failed_check})"
            )
            lines += [f"  binding: {b.kind} {b.name} ({b.limit}): {b.detail}" for b in self.binding]
        lines.append(
            f"  smallest joint margin {np.nanmin(self.joint_margin_rad):.3f} rad, "
            f"smallest thrust margin {np.min(self.thrust_margin_n):.1f} N"
        )
        if self.max_deviation_m is not None:
            lines.append(
                f"  closest feasible trajectory: tool {self.max_deviation_m['ee']:.3f} m, "
                f"vehicle {self.max_deviation_m['vehicle']:.3f} m max deviation"
            )
        hold = self.station_hold
        if hold is not None and "error" in hold:
            lines.append(f"  station hold at the end: not checked ({hold['error']})")
        elif hold is not None:
            lines.append(
                f"  station hold at the end ({hold['push_force_n']:g} N push): "
                f"{'held' if hold['held'] else 'NOT held'} at its heading (most loaded thruster "
                f"{100 * hold['peak_fraction']:.0f} %); along this current up to "
                f"{hold['station_max_speed_m_s']:.2f} m/s there, {hold['best_max_speed_m_s']:.2f} "
                f"m/s turned {hold['best_offset_deg']:+.0f}°"
            )
        return "\n".join(lines)

    def plot(self, path: str | os.PathLike) -> None:
        """Margins along the trajectory as a PNG (matplotlib Agg)."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 5))
        axes[0].plot(self.t_s, self.joint_margin_rad)
        axes[0].set_ylabel("joint margin [rad]")
        axes[1].plot(self.t_s, self.thrust_margin_n)
        axes[1].set_ylabel("thrust margin [N]")
        axes[1].set_xlabel("t [s]")
        for ax in axes:
            ax.axhline(0.0, color="k", lw=0.8)
            if self.first_infeasible_s is not None:
                ax.axvline(self.first_infeasible_s, color="r", ls="--")
        axes[0].set_title(f"{self.name}: {'feasible' if self.feasible else 'infeasible'}")
        fig.tight_layout()
        fig.savefig(path)
        plt.close(fig)


def _trajectory(source: object) -> Trajectory:
    if isinstance(source, Trajectory):
        return source
    if isinstance(source, Demonstration):
        return from_demonstration(source)
    if isinstance(source, Rollout):
        return from_rollout(source)
    return load_trajectories(os.fspath(source))[0]


def check_feasibility(
    source: str | os.PathLike | Demonstration | Rollout | Trajectory,
    current: CurrentSpec = (0.0, 0.0, 0.0),
    start_joint_angles_rad: Sequence[float] | None = None,
    optimise: bool = False,
    uvms: UvmsModel | None = None,
    target: TargetFrame | None = None,
    thrusters: ThrusterSet | None = None,
    solver: str = "sqp",
    hold: bool = False,
    push_force_n: float = 15.0,
) -> FeasibilityReport:
    """Run checks (1), (2) and, with ``optimise``, (3) (module docstring).

    Args:
        source: What to check.
        current: Band name, power [%], world vector [m/s] or a current model (evaluated at
            each sample's vehicle position and time; check (3) takes the strongest of them).
        start_joint_angles_rad: Arm start state for check (3) (the IK at the first sample by
            default); the vehicle starts at rest at the first sample's pose.
        optimise: Run the whole-trajectory NLP (3).
        uvms: Robot model.
        target: The target frame in the world (:func:`default_target` by default).
        thrusters: Thruster limits and health.
        solver: Check (3)'s NLP solver (:func:`~uvms_opt.feasibility.optimal.closest_trajectory`).
        hold: Add the station hold at the end (module docstring).
        push_force_n: The push of that hold [N] (the task's default 15 N).
    """
    if solver not in SOLVERS:
        raise ControllerError(f"feasibility solver {solver!r}; valid: {', '.join(SOLVERS)}")
    uvms = uvms or UvmsModel()
    if uvms.description.mounted_arm != ECA_ARM:
        raise ControllerError(
            f"feasibility: check (1) is the ECA ARM 5E Micro's geometric IK (4.22-4.29); the "
            f"robot carries {uvms.description.mounted_arm!r}"
        )
    target = target or default_target()
    thrusters = thrusters or ThrusterSet(uvms.description)
    traj = _trajectory(source)
    vehicles = vehicle_poses(traj, target)
    currents = currents_along(
        current, uvms.description, target.rotation, vehicles[:, :3, 3], traj.t_s
    )
    # The report's (and the NLP's single) current: the strongest along the trajectory.
    current_world = currents[int(np.argmax(np.linalg.norm(currents, axis=1)))]
    kin = check_kinematics(uvms, traj, target, vehicles)
    thrust = check_thrust(uvms, traj, vehicles, kin.joint_angles_rad, currents, thrusters)
    t = traj.t_s
    checks, failures = {}, []
    for name, ok in (("kinematics", kin.ok), ("thrust", thrust.ok)):
        bad = np.flatnonzero(~ok)
        first = float(t[bad[0]]) if bad.size else None
        checks[name] = {"passed": first is None, "first_failure_s": first}
        if first is not None:
            failures.append((first, name, int(bad[0])))
    deviation = None
    if optimise:
        lay = StateLayout.of(uvms)
        x0 = np.zeros(lay.nx)
        x0[lay.position] = vehicles[0][:3, 3]
        x0[lay.rpy] = matrix_to_rpy(vehicles[0][:3, :3])
        x0[lay.q_arm] = (
            kin.joint_angles_rad[0]
            if start_joint_angles_rad is None
            else np.asarray(start_joint_angles_rad, float)
        )
        opt = closest_trajectory(
            uvms,
            traj,
            target,
            x0,
            vehicles,
            kin.joint_angles_rad,
            thrust.forces_n,
            current_world,
            thrusters,
            solver=solver,
        )
        deviation = {
            "ee": float(opt.ee_deviation_m.max()),
            "vehicle": float(opt.vehicle_deviation_m.max()),
            "solver": opt.status,
        }
        bad = np.flatnonzero(
            (opt.ee_deviation_m > EE_TOLERANCE_M) | (opt.vehicle_deviation_m > VEHICLE_TOLERANCE_M)
        )
        first = float(opt.t_s[bad[0]]) if bad.size else None
        checks["optimisation"] = {"passed": first is None and opt.success, "first_failure_s": first}
        if first is not None:
            failures.append((first, "optimisation", -1))
    binding: list[Binding] = []
    first_time, failed = None, None
    if failures:
        first_time, failed, k = min(failures)
        if failed == "kinematics":
            kind = "workspace" if kin.limit[k] == "reach" else "joint"
            binding.append(Binding(kind, kin.joint[k], kin.limit[k], kin.reason[k]))
        elif failed == "thrust":
            for i in np.flatnonzero(thrust.saturated[k]):
                side = "upper" if thrust.forces_n[k, i] > 0 else "lower"
                detail = (
                    f"{thrust.forces_n[k, i]:.1f} N; wrench residual (X, Y, Z, N) "
                    f"{np.round(thrust.residual[k], 1).tolist()}"
                )
                binding.append(Binding("thruster", thrusters.names[i], side, detail))
        else:
            binding.append(Binding("deviation", "closest trajectory", "tolerance", str(deviation)))
    station_hold = None
    if hold:
        station_hold = _station_hold(
            uvms, target, vehicles[-1], kin, currents[-1], thrusters, push_force_n
        )
    return FeasibilityReport(
        traj.name,
        not failures,
        first_time,
        failed,
        binding,
        current_world,
        t,
        kin.joint_margin_rad,
        thrust.margin_n,
        checks,
        deviation,
        station_hold,
    )


def _station_hold(
    uvms: UvmsModel,
    target: TargetFrame,
    vehicle: np.ndarray,
    kin: KinematicResult,
    current_world: np.ndarray,
    thrusters: ThrusterSet,
    push_force_n: float,
) -> dict:
    """The station hold at the last sample (module docstring), as plain data."""
    if not kin.ok[-1]:
        return {"error": f"the arm cannot reach the last tool pose: {kin.reason[-1]}"}
    station = Station.pushing(vehicle, kin.joint_angles_rad[-1], target.rotation, push_force_n)
    check = StationHold(uvms, station, thrusters)
    now = check.hold(current_world)
    speed = float(np.linalg.norm(current_world))
    direction = current_world if speed > 0.0 else target.rotation[:, 0]
    envelope = hold_envelope(check, direction)
    return {
        "held": now.held,
        "peak_fraction": now.peak_fraction,
        "residual": now.residual.tolist(),
        "push_force_n": float(push_force_n),
        "current_speed_m_s": speed,
        "station_max_speed_m_s": envelope.station_max_speed_m_s,
        "best_max_speed_m_s": envelope.best_max_speed_m_s,
        "best_offset_deg": float(np.degrees(envelope.best_offset_rad)),
    }


def main(argv: Sequence[str] | None = None) -> int:
    """``feasibility PATH [--current BAND|PERCENT|x,y,z] [--optimise] [--json] [--plot PNG]``."""
    parser = argparse.ArgumentParser(prog="uvms feasibility")
    parser.add_argument("path")
    parser.add_argument("--current", default="0,0,0")
    parser.add_argument("--optimise", action="store_true")
    parser.add_argument("--solver", choices=SOLVERS, default="sqp", help="check (3)'s NLP solver")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--plot")
    parser.add_argument("--hold", action="store_true", help="add the station hold at the end")
    args = parser.parse_args(argv)
    spec: CurrentSpec = args.current
    if "," in args.current:
        spec = [float(v) for v in args.current.split(",")]
    elif args.current.replace(".", "", 1).isdigit():
        spec = float(args.current)
    return print_reports(
        args.path, spec, args.optimise, args.solver, args.json, args.plot, args.hold
    )


def print_reports(
    path: str | os.PathLike,
    current: CurrentSpec,
    optimise: bool = False,
    solver: str = "sqp",
    as_json: bool = False,
    plot: str | os.PathLike | None = None,
    hold: bool = False,
    push_force_n: float = 15.0,
) -> int:
    """Check every trajectory of ``path`` and print the reports (text or JSON).

    Returns:
        The command's exit code: 0 if every trajectory is feasible, else 1 (the station hold
        informs only).
    """
    reports = [
        check_feasibility(
            t, current, optimise=optimise, solver=solver, hold=hold, push_force_n=push_force_n
        )
        for t in load_trajectories(path)
    ]
    if as_json:
        print(json.dumps([r.to_dict() for r in reports]))
    else:
        print("\n".join(r.text() for r in reports))
    if plot:
        reports[0].plot(plot)
    return 0 if all(r.feasible for r in reports) else 1
