"""Per-step time of the controllers on the 8-DOF UVMS, against pink in the same run.

One run, printed ratios (not a timed test). The states and references are recorded once from a
closed loop of ``hqp`` on the Python plant (the vehicle swaying ±0.4 m with the tool following,
a 0.1 m/s current), then every controller steps through the same sequence, warm starts and all.
The peer is pink's differential IK on the same Pinocchio model: an end-effector frame task, a
posture task, and its configuration and velocity limits, solved with proxqp.

``hqp`` runs on its compiled assembly (the default, :mod:`uvms_opt.hqp_assembly`) and on the
Python tasks (``assembly = "python"``, the reference), both in the same run.
Targets (issue 16): weighted hqp ≤ 0.5× pink's step time, strict ≤ 1.0×, p99 ≤ 3× median.

Then weighted hqp's QP backends side by side (``hqp.solver``, :mod:`uvms_opt.qp_backends`; the
installed ones; they take the Python assembly's problems, so the direct path beside them does
too): on the same QPs (the problems the direct controller built along the
sequence, each solver solving them in order, so warm starts apply), the largest difference
from the direct proxsuite solution in scaled variables (max |Δx_i| / s_i, s the variable's
range: 1 for accelerations, the thrust and torque limits), in thrust [N], and of the objective
Σ w ‖A x − b‖² + ε ‖x‖²_D (relative); the median solve time and the median controller step
time (the controller run through the sequence with that solver), as ratios to the direct path.

Run (package importable, e.g. ``pip install -e .[bench,solvers]``):
``python benchmarks/bench_controllers.py [--steps N] [--repeats R]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin

from robot_model import UvmsModel
from robot_model.python_plant import PythonPlant
from robot_model.task_frames import TargetFrame, homogeneous, panel_rotation_in_world, thesis_dofs
from uvms_opt import Reference, ReferenceMode, UvmsState, make_controller
from uvms_opt.qp import HierarchicalQpSolver, Problem
from uvms_opt.qp_backends import QpsolversSolver, installed_solvers

DT_S = 0.05
TARGET = TargetFrame(homogeneous(panel_rotation_in_world(np.pi), np.array([1.6, 0.0, -5.0])))
MASK = np.array([1, 1, 1, 1, 1, 1, 1, 1, 0, 0], dtype=bool)
PYTHON_WEIGHTED = {"priorities": "weighted", "assembly": "python"}
"""The backends take the Python path's problems: they are compared with it."""


def record(uvms: UvmsModel, steps: int) -> list[tuple[UvmsState, Reference]]:
    """(state, reference) pairs of a closed loop of hqp on the Python plant."""
    q0 = uvms.configuration((0, 0, -5), (0, 0, 0), np.radians([0, 40, 50, 0]))
    dofs0 = thesis_dofs(
        uvms.frame_placement(q0, "vehicle").homogeneous,
        uvms.frame_placement(q0, "ee").homogeneous,
        TARGET,
    )
    amp = np.zeros(10)
    amp[0], amp[4] = 0.4, 0.42
    w = 2 * np.pi / 10.0
    plant = PythonPlant(uvms, dt_s=0.005)
    plant.reset(q0)
    controller = make_controller("hqp", dt_s=DT_S)
    out = []
    for k in range(steps):
        t = k * DT_S
        s, c = np.sin(w * t), np.cos(w * t)
        ref = Reference(
            t,
            TARGET,
            dofs0 + amp * s,
            amp * w * c,
            -amp * w * w * s,
            mask=MASK,
            mode=ReferenceMode.TRACKING,
        )
        q, v = plant.q, plant.v
        state = UvmsState(
            t, q[:3], q[3:7], v[:6], uvms.joint_angles(q), v[6:], thrust_n=plant.thrust_n
        )
        cmd = controller.step(state, ref)
        plant.step(cmd.thrust_n, cmd.joint_velocities_rad_s, np.array([0.0, 0.1, 0.0]), DT_S)
        out.append((state, ref))
    return out


def time_controller(name: str, params: dict | None, sequence, repeats: int) -> np.ndarray:
    controller = make_controller(name, params, dt_s=DT_S)
    times = []
    for _ in range(repeats):
        controller.reset()
        for state, ref in sequence:
            t0 = time.perf_counter()
            controller.step(state, ref)
            times.append(time.perf_counter() - t0)
    return np.array(times)


def time_pink(uvms: UvmsModel, sequence, repeats: int) -> np.ndarray:
    import pink
    from pink.limits import ConfigurationLimit, VelocityLimit
    from pink.tasks import FrameTask, PostureTask

    model = uvms.model
    data = model.createData()
    velocity_limit = np.concatenate([np.ones(6), uvms.arm_velocity_limit])
    limits = [ConfigurationLimit(model), VelocityLimit(model, velocity_limit)]
    ee_task = FrameTask("ee", position_cost=1.0, orientation_cost=0.5)
    posture = PostureTask(cost=1e-3)
    q0 = sequence[0][0]
    posture.set_target(
        uvms.configuration(q0.vehicle_position_m, (0, 0, 0), np.radians([0, 40, 50, 0]))
    )
    tasks = [ee_task, posture]
    times = []
    from robot_model.task_frames import ee_pose_from_dofs

    for _ in range(repeats):
        for state, ref in sequence:
            q = np.concatenate([state.vehicle_position_m, state.vehicle_quat_xyzw])
            angles = state.joint_angles_rad
            q = np.concatenate([q, angles[:3], [np.cos(angles[3]), np.sin(angles[3])]])
            target = ee_pose_from_dofs(ref.dofs[4:10], TARGET)
            t0 = time.perf_counter()
            configuration = pink.Configuration(model, data, q)
            ee_task.set_target(pin.SE3(target[:3, :3], target[:3, 3]))
            pink.solve_ik(configuration, tasks, DT_S, solver="proxqp", limits=limits)
            times.append(time.perf_counter() - t0)
    return np.array(times)


def weighted_objective(problem: Problem, x: np.ndarray) -> float:
    """Σ w ‖A x − b‖² + ε ‖x‖²_D of a one-level problem."""
    a, b = problem.levels[0].stacked(problem.n)
    r = a @ x - b
    return float(r @ r + problem.regularization * np.sum(problem.metric * x * x))


def compare_backends(sequence, repeats: int) -> None:
    """Print the weighted QP's backends against the direct proxsuite path (module docstring).

    Each backend is timed interleaved with a fresh direct path (solve by solve, step by step),
    so a change of the machine's load shows in both.
    """
    controller = make_controller("hqp", PYTHON_WEIGHTED, dt_s=DT_S)
    problems = []
    for state, ref in sequence:
        controller.step(state, ref)
        problems.append(controller.last_problem)
    thrust = controller.layout.thrust
    scale = 1.0 / np.sqrt(problems[0].metric)
    direct = [HierarchicalQpSolver().solve(p) for p in problems]

    def timed(call, *args) -> tuple[object, float]:
        t0 = time.perf_counter()
        out = call(*args)
        return out, time.perf_counter() - t0

    print(f"\nweighted hqp QP backends on {len(problems)} recorded QPs x {repeats} passes")
    print("solve, step: median ms of the backend | of the direct path timed beside it -> ratio")
    print(
        f"{'solver':10s} {'found':>7s} {'max|dx|/s':>10s} {'max|df| N':>10s} {'rel dobj':>9s} "
        f"{'solve ms':>21s} {'step ms':>21s}"
    )
    answers = {"proxsuite": direct}
    for name in installed_solvers()[1:]:
        pair = (HierarchicalQpSolver(), QpsolversSolver(name))
        solve_t: tuple[list, list] = ([], [])
        solutions = []
        for _ in range(repeats):
            solutions = []
            for solver in pair:
                solver.reset()
            for problem in problems:
                _, t_direct = timed(pair[0].solve, problem)
                solution, t_backend = timed(pair[1].solve, problem)
                solve_t[0].append(t_direct)
                solve_t[1].append(t_backend)
                solutions.append(solution)
        controllers = [
            make_controller("hqp", {**PYTHON_WEIGHTED, "solver": s}, dt_s=DT_S)
            for s in ("proxsuite", name)
        ]
        step_t: tuple[list, list] = ([], [])
        for _ in range(repeats):
            for c in controllers:
                c.reset()
            for state, ref in sequence:
                for c, times in zip(controllers, step_t, strict=True):
                    times.append(timed(c.step, state, ref)[1])
        answers[name] = solutions
        both = [(s, d, p) for s, d, p in zip(solutions, direct, problems, strict=True) if s.found]
        dx = max(float(np.max(np.abs(s.x - d.x) / scale)) for s, d, _ in both)
        df = max(float(np.max(np.abs(s.x[thrust] - d.x[thrust]))) for s, d, _ in both)
        dobj = max(
            abs(weighted_objective(p, s.x) - weighted_objective(p, d.x))
            / abs(weighted_objective(p, d.x))
            for s, d, p in both
        )
        solve = [np.median(t) * 1e3 for t in solve_t]
        step = [np.median(t) * 1e3 for t in step_t]
        print(
            f"{name:10s} {len(both):3d}/{len(solutions):<3d} {dx:10.2e} {df:10.2e} {dobj:9.1e} "
            f"{solve[1]:6.3f} | {solve[0]:5.3f} -> {solve[1] / solve[0]:5.2f} "
            f"{step[1]:6.3f} | {step[0]:5.3f} -> {step[1] / step[0]:5.2f}"
        )
    exact = answers.get("quadprog")
    if exact is not None:  # Goldfarb–Idnani: no tolerance, solved to machine precision
        gaps = {
            name: max(
                float(np.max(np.abs(s.x[thrust] - e.x[thrust])))
                for s, e in zip(solutions, exact, strict=True)
                if s.found and e.found
            )
            for name, solutions in answers.items()
        }
        print("max |df| [N] from quadprog's exact solution:")
        print("  " + ", ".join(f"{name} {gap:.1e}" for name, gap in gaps.items()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300, help="recorded control steps")
    parser.add_argument("--repeats", type=int, default=3, help="passes over the sequence")
    args = parser.parse_args()
    uvms = UvmsModel()
    sequence = record(uvms, args.steps)
    runs = {
        "hqp weighted": time_controller("hqp", {"priorities": "weighted"}, sequence, args.repeats),
        "hqp strict": time_controller("hqp", {"priorities": "strict"}, sequence, args.repeats),
        "  python path": time_controller(
            "hqp", {"priorities": "weighted", "assembly": "python"}, sequence, args.repeats
        ),
        "  (strict)": time_controller(
            "hqp", {"priorities": "strict", "assembly": "python"}, sequence, args.repeats
        ),
        "uncoupled": time_controller("uncoupled", None, sequence, args.repeats),
        "tpik": time_controller("tpik", None, sequence, args.repeats),
        "extended": time_controller("extended", None, sequence, args.repeats),
        "pink (peer)": time_pink(uvms, sequence, args.repeats),
    }
    pink_median = np.median(runs["pink (peer)"])
    print(f"{len(sequence)} steps x {args.repeats} passes, dt = {DT_S} s")
    print(f"{'controller':14s} {'median ms':>10s} {'p99 ms':>9s} {'p99/med':>8s} {'/pink':>7s}")
    for name, t in runs.items():
        med, p99 = np.median(t) * 1e3, np.percentile(t, 99) * 1e3
        print(
            f"{name:14s} {med:10.3f} {p99:9.3f} {p99 / med:8.2f} {np.median(t) / pink_median:7.2f}"
        )
    for name, python, target in (
        ("hqp weighted", "  python path", 0.5),
        ("hqp strict", "  (strict)", 1.0),
    ):
        ratio = np.median(runs[name]) / pink_median
        speedup = np.median(runs[python]) / np.median(runs[name])
        p99 = np.percentile(runs[name], 99) / np.median(runs[name])
        print(
            f"{name} / pink = {ratio:.2f} (target <= {target}), p99/median {p99:.2f} "
            f"(target <= 3); compiled assembly {speedup:.2f}x faster than the Python path"
        )
    compare_backends(sequence, args.repeats)


if __name__ == "__main__":
    main()
