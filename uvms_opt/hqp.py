"""``hqp``: the dynamics-level whole-body QP controller with thruster forces as decision variables.

Each control step builds a :class:`~uvms_opt.qp.Problem` (:meth:`HqpController.build_problem`) and
solves it (:class:`~uvms_opt.qp.HierarchicalQpSolver`):

* variables x = [v̇ (nv); f (n_thr); τ (n_arm)] (:class:`~uvms_opt.layout.VariableLayout`);
* equality: the equations of motion in water, M v̇ − B f − S τ = −h (+ the push reaction);
* hard bounds: health-scaled thruster limits (a dead thruster fixed at 0), arm torque limits;
  soft bounds: the viable joint acceleration bounds of the position/velocity limits
  (:mod:`uvms_opt.limits.joint_limits`);
* tasks (:data:`uvms_opt.tasks.TASK_TYPES`), each with a priority and a weight: ``strict`` solves
  one QP per priority keeping the optimal residuals of the levels above; ``weighted`` merges all
  tasks into one QP with weight × ``weighted_level_ratio``^−(priority − 1);
* ``solver``: ``"proxsuite"`` (default, the fastest: proxsuite's dense QP called directly,
  warm-started and reused) or, in weighted mode, a ``qpsolvers`` backend
  (:mod:`uvms_opt.qp_backends`: ``proxqp``, ``osqp``, ``daqp``, ``quadprog``, ``clarabel``,
  ``highs``, ``piqp``, when installed).

The arm is velocity-commanded: the command is u = q̇ + q̈* (dt + t_lead) — the velocity at the
end of the step plus the ramp lag t_lead = k_v/k_p of the arm's integrated-velocity servo —
clipped to the viable velocity bounds (the QP respects them up to its tolerance; the clip makes
them exact). An observer of the unmodelled force on the vehicle (:mod:`uvms_opt.disturbance`)
feeds the equations of motion, so that a current does not leave a steady end-effector offset.
Thruster commands are f*, clipped to the health-scaled limits (a change within the check
tolerance). The thruster lag (0.15 s) is not modelled in the EOM (a one-step lag model rings);
``thrust_effort`` with ``target = "previous"`` smooths instead; the observer accounts for it.

Degradation (never raising inside the loop, never NaN): a level that fails is dropped (status
DEGRADED); infeasible hard constraints widen the soft joint bounds by least-squares slack
(DEGRADED); a failed solve, a failed independent check or a numerical error gives a safe hold
(HOLD): zero arm velocity and thrusters damping the vehicle's velocity while compensating the
model's restoring forces, allocated by bounded least squares within the limits.

Budget (:mod:`uvms_opt.budget`): no QP starts later than 0.8 ``step_budget_s`` (the control
period by default) after the step began (:class:`~uvms_opt.qp.HierarchicalQpSolver`, each QP
at most 2000 iterations): a first level not reached in time holds (HOLD), a lower one is
dropped (DEGRADED, the levels above kept); the message says "step budget exhausted".
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from uvms_opt.budget import step_deadline
from uvms_opt.context import check_current, parse_context
from uvms_opt.disturbance import VehicleDisturbanceObserver
from uvms_opt.errors import NUMERICAL_FAILURES, ControllerError
from uvms_opt.hqp_assembly import CompiledAssembly
from uvms_opt.layout import VariableLayout
from uvms_opt.limits import (
    equations_of_motion,
    joint_acceleration_bounds,
    thruster_limits,
    torque_limits,
    velocity_command_bounds,
)
from uvms_opt.params import Param, ParameterSpace, parse_table, unknown_key_error
from uvms_opt.qp import HierarchicalQpSolver, ScaledProblem
from uvms_opt.qp_backends import DIRECT, SOLVERS, QpsolversSolver, check_solver
from uvms_opt.qp_problem import Level, Objective, Problem, Solution
from uvms_opt.step_inputs import check_step_inputs
from uvms_opt.targets import ee_target, vehicle_target
from uvms_opt.tasks import TASK_TYPES, StepInputs, Task, ThrustEffortTask
from uvms_opt.tasks.base import COMMON_PARAMS
from uvms_opt.types import Command, CommandStatus, Reference, UvmsState
from uvms_opt.whole_body import WholeBodyModel

HQP_PARAMS = {
    "priorities": Param(
        "strict", "choice", choices=("strict", "weighted"), doc="hierarchy or one weighted QP"
    ),
    "weighted_level_ratio": Param(
        100.0, strictly_positive=True, doc="weighted mode: weight × ratio^−(priority − 1)"
    ),
    "regularization": Param(1e-6, strictly_positive=True, doc="ε of ε‖x‖²_D at every level"),
    "joint_deceleration_rad_s2": Param(
        2.0, strictly_positive=True, doc="deceleration the viability bound keeps in reserve"
    ),
    "hold_damping": Param(1.0, minimum=0.0, doc="safe hold: vehicle velocity damping [1/s]"),
    "check_tolerance": Param(1e-6, strictly_positive=True, doc="independent check tolerance"),
    "solver": Param(
        DIRECT,
        "choice",
        choices=SOLVERS,
        doc="QP solver: proxsuite directly, or a qpsolvers backend (weighted mode only)",
    ),
    "arm_command_lead_s": Param(
        None, minimum=0.0, doc="servo ramp lag t_lead [s]; default k_v/k_p of the description"
    ),
    "disturbance_time_constant_s": Param(
        1.0, minimum=0.0, doc="filter of the vehicle disturbance observer [s]; 0 disables it"
    ),
    "step_budget_s": Param(
        None,
        strictly_positive=True,
        doc="time one step may take [s]; default the control period (module docstring)",
    ),
    "assembly": Param(
        "compiled",
        "choice",
        choices=("compiled", "python"),
        doc="QP assembly: one compiled function (proxsuite solver) or the Python tasks",
    ),
}

DEFAULT_TASKS: dict[str, dict[str, Any]] = {
    "ee_pose": {"priority": 1, "weight": 1.0},
    "vehicle_pose": {"priority": 2, "weight": 1.0},
    "roll_pitch": {"priority": 2, "weight": 1.0},
    "joint_limit_distance": {"priority": 2, "weight": 1.0},
    "posture": {"priority": 3, "weight": 0.1},
    "vehicle_motion": {"priority": 3, "weight": 0.1},
    "thrust_effort": {"priority": 3, "weight": 0.01},
    "manipulability": {"enabled": False, "priority": 3, "weight": 0.1},
}
"""Default tasks (a scenario's ``tasks`` table overrides them key by key)."""


def _parse_tasks(tables: Any, uvms: Any) -> list[Task]:
    if tables is None:
        tables = {}
    if not isinstance(tables, Mapping):
        raise ControllerError(f"hqp.tasks: expected a table of task tables, got {tables!r}")
    for name in tables:
        if name not in TASK_TYPES:
            raise unknown_key_error("hqp.tasks", str(name), list(TASK_TYPES))
    tasks = []
    for name, cls in TASK_TYPES.items():
        given = tables.get(name, {})
        if not isinstance(given, Mapping):
            raise ControllerError(f"hqp.tasks.{name}: expected a table, got {given!r}")
        task = cls.from_table(f"hqp.tasks.{name}", {**DEFAULT_TASKS[name], **given}, uvms)
        if task.params["enabled"]:
            tasks.append(task)
    return tasks


class HqpController:
    """Whole-body QP controller (see the module docstring).

    Args:
        params: Plain-data parameters: :data:`HQP_PARAMS` keys and ``tasks`` (a table of task
            tables, keys of :data:`uvms_opt.tasks.TASK_TYPES`, each with ``enabled``,
            ``priority``, ``weight`` and the task's gains).
        **context: See :mod:`uvms_opt.context` (``model``, ``dt_s``, ``thruster_health``,
            ``current_world_m_s``).
    """

    name = "hqp"

    tunable_parameters: ClassVar[dict[str, tuple[float, float]]] = {
        "tasks.ee_pose.kp": (4.0, 64.0),
        "tasks.ee_pose.kd": (2.0, 32.0),
        "tasks.vehicle_pose.kp": (0.25, 4.0),
        "tasks.vehicle_pose.kd": (0.5, 8.0),
        "tasks.vehicle_pose.ki": (0.02, 2.0),
        "tasks.posture.weight": (0.01, 1.0),
        "tasks.vehicle_motion.weight": (0.01, 1.0),
        "tasks.thrust_effort.weight": (0.001, 0.1),
    }
    """What a tuner may search (log-uniform, ¼–4× the gains' defaults, the secondary
    weights over two decades around theirs)."""

    @classmethod
    def parameter_space(cls) -> ParameterSpace:
        """:data:`HQP_PARAMS`, and ``tasks``: each task's, defaulted by :data:`DEFAULT_TASKS`."""
        tasks = {
            name: {
                key: dataclasses.replace(p, default=DEFAULT_TASKS[name].get(key, p.default))
                for key, p in (COMMON_PARAMS | task.PARAMS).items()
            }
            for name, task in TASK_TYPES.items()
        }
        return {**HQP_PARAMS, "tasks": tasks}

    def __init__(self, params: Mapping[str, Any] | None = None, **context: Any) -> None:
        params = dict(params or {})
        task_tables = params.pop("tasks", None)
        check_solver("hqp.solver", params.get("solver", DIRECT))  # lists the installed ones
        self.params = parse_table("hqp", params, HQP_PARAMS)
        solver = self.params["solver"]
        if solver != DIRECT and self.params["priorities"] != "weighted":
            raise ControllerError(
                f"hqp.solver = {solver!r} needs priorities = 'weighted': the strict hierarchy "
                f"is solved by {DIRECT!r} only (got priorities = {self.params['priorities']!r})"
            )
        ctx = parse_context("hqp", context)
        self.uvms, self.dt_s, self.thrusters = ctx.model, ctx.dt_s, ctx.thrusters
        self.current_world_m_s = ctx.current_world_m_s
        self.tasks = _parse_tasks(task_tables, self.uvms)
        # Highest priority first (a stable sort: tasks keep their order within a level).
        self._ordered_tasks = sorted(self.tasks, key=lambda t: t.priority)
        self.model = WholeBodyModel(self.uvms)
        self.layout = VariableLayout(self.model.nv, self.model.n_thr, self.model.n_arm)
        self.variable_names = self.layout.names(
            self.uvms.description.thruster_names, self.uvms.arm_joint_names
        )
        scale = np.concatenate(
            [
                np.ones(self.layout.nv),
                np.maximum(np.abs(self.thrusters.nominal_min_n), self.thrusters.nominal_max_n),
                self.uvms.arm_effort_limit,
            ]
        )
        self.metric = 1.0 / scale**2
        self.metric.flags.writeable = False  # constant: the solver keeps its scaling
        tolerance = self.params["check_tolerance"]
        self.solver = (
            HierarchicalQpSolver(tolerance)
            if solver == DIRECT
            else QpsolversSolver(solver, tolerance)
        )
        arm = self.uvms.description.arm
        lead = self.params["arm_command_lead_s"]
        self.arm_command_lead_s = (
            arm.servo_damping_nm_s / arm.servo_stiffness_nm_rad if lead is None else lead
        )
        budget = self.params["step_budget_s"]
        self.step_budget_s = self.dt_s if budget is None else budget
        self.observer = VehicleDisturbanceObserver(
            self.params["disturbance_time_constant_s"], self.thrusters
        )
        self._last_t_s: float | None = None
        self.last_problem: Problem | None = None
        self.last_solution: Solution | None = None
        self._inputs: StepInputs | None = None
        self._command_bounds = (np.zeros(self.layout.n_arm), np.zeros(self.layout.n_arm))
        self.assembly = (
            CompiledAssembly(self)
            if self.params["assembly"] == "compiled" and solver == DIRECT
            else None
        )
        if self.assembly is not None and not self.assembly.available:
            self.assembly = None

    # --- configuration while running -----------------------------------------------------------
    def reset(self, state: UvmsState | None = None) -> None:
        """Forget integrators, the previous thrust and the warm starts."""
        for task in self.tasks:
            task.reset()
        self.solver.reset()
        self.observer.reset()
        self.last_problem = self.last_solution = None
        self._last_t_s = None

    def set_thruster_health(self, health: Any) -> None:
        """Per-thruster health in [0, 1] (sequence or {name: h}); 0 fixes a thruster at 0 N."""
        self.thrusters.set_health(health)

    def set_current_estimate(self, current_world_m_s: Any) -> None:
        """Water current estimate in the world frame [m/s] (``None``: unknown)."""
        self.current_world_m_s = check_current("hqp", current_world_m_s)

    # --- build --------------------------------------------------------------------------------
    def build_problem(self, state: UvmsState, reference: Reference) -> Problem:
        """The problem of one step at a measured state, inspectable and savable."""
        self.model.update(state, self.current_world_m_s)
        return self._build(reference)

    def _build(self, reference: Reference) -> Problem:
        model, layout, dt = self.model, self.layout, self.dt_s
        inputs = StepInputs(model, reference, ee_target(reference), vehicle_target(reference), dt)
        self._inputs = inputs
        uvms = self.uvms
        lo, hi = velocity_command_bounds(
            model.joint_angles_rad,
            uvms.arm_bounded,
            uvms.arm_lower_rad,
            uvms.arm_upper_rad,
            uvms.arm_velocity_limit,
            self.params["joint_deceleration_rad_s2"],
            dt,
        )
        self._command_bounds = (lo, hi)
        inequalities = (
            thruster_limits(layout, self.thrusters.min_force_n, self.thrusters.max_force_n),
            torque_limits(layout, uvms.arm_effort_limit),
            joint_acceleration_bounds(
                layout, model.joint_velocities_rad_s, lo, hi, dt + self.arm_command_lead_s
            ),
        )
        disturbance = self.observer.estimate if self.observer.enabled else None
        equalities = (equations_of_motion(model, layout, reference.push_force_n, disturbance),)
        by_priority: dict[int, list] = {}
        for task in self._ordered_tasks:
            obj = task.objective(inputs, layout)
            if obj is not None:
                by_priority.setdefault(task.priority, []).append(obj)
        if self.params["priorities"] == "weighted":
            ratio = self.params["weighted_level_ratio"]
            merged = tuple(
                Objective(o.name, o.A, o.b, o.weight * ratio ** -(p - 1))
                for p, objs in by_priority.items()
                for o in objs
            )
            levels = (Level(1, merged),)
        else:
            levels = tuple(Level(p, tuple(objs)) for p, objs in by_priority.items())
        return Problem(
            self.variable_names,
            equalities,
            inequalities,
            levels,
            self.params["regularization"],
            self.metric,
        )

    def _assemble(self, reference: Reference) -> ScaledProblem | None:
        """The compiled assembly of the step (``None``: use the Python path, module docstring)."""
        assembly, thrusters = self.assembly, self.thrusters
        if assembly is None or np.any(thrusters.min_force_n == thrusters.max_force_n):
            return None
        disturbance = self.observer.estimate if self.observer.enabled else None
        scaled = assembly.assemble(
            self.model,
            reference,
            disturbance,
            reference.push_force_n,
            thrusters.min_force_n,
            thrusters.max_force_n,
        )
        if scaled is not None:
            self._command_bounds = assembly.command_bounds
        return scaled

    def solve(self, problem: Problem) -> Solution:
        """Solve a problem built by :meth:`build_problem` (or loaded with ``Problem.load``)."""
        return self.solver.solve(problem)

    # --- step ---------------------------------------------------------------------------------
    def step(self, state: UvmsState, reference: Reference) -> Command:
        """One control step; never raises on numerical trouble (see the module docstring).

        Raises:
            ControllerError: A state or reference that does not fit the model (before the step).
        """
        t0 = time.perf_counter()
        check_step_inputs("hqp", state, reference, self.uvms, self.layout.n_thr)
        try:
            self.model.update(state, self.current_world_m_s)
            last, self._last_t_s = self._last_t_s, state.t_s
            step_s = state.t_s - last if last is not None and state.t_s > last else self.dt_s
            self.observer.update(self.model, state.thrust_n, step_s)
            deadline = step_deadline(t0, self.step_budget_s)
            scaled = self._assemble(reference)
            if scaled is None:
                problem = self._build(reference)
                solution = self.solver.solve(problem, deadline)
            else:
                problem = None
                solution = self.solver.solve_scaled(scaled, deadline)
        except (*NUMERICAL_FAILURES, RuntimeError) as exc:  # RuntimeError: proxsuite's
            return self._hold(state, f"{type(exc).__name__}: {exc}", t0)
        self.last_problem, self.last_solution = problem, solution
        if not solution.found:
            return self._hold(state, solution.message, t0, solution)
        layout, x = self.layout, solution.x
        thrusters = self.thrusters
        thrust = np.minimum(
            np.maximum(x[layout.thrust], thrusters.min_force_n), thrusters.max_force_n
        )
        lo, hi = self._command_bounds
        horizon = self.dt_s + self.arm_command_lead_s
        joint_cmd = self.model.joint_velocities_rad_s + x[layout.arm_accel] * horizon
        joint_cmd = np.minimum(np.maximum(joint_cmd, lo), hi)
        self.observer.commanded(thrust, self.dt_s)
        if problem is None:
            self.assembly.commit()
        else:
            for task in self.tasks:
                task.commit(self._inputs)
        for task in self.tasks:
            if isinstance(task, ThrustEffortTask):
                task.remember(thrust)
        status = CommandStatus.OK if solution.status == "solved" else CommandStatus.DEGRADED
        return Command(
            thrust,
            joint_cmd,
            status,
            solution.message,
            self._info(solution, thrust, t0),
        )

    def _info(self, solution: Solution | None, thrust: np.ndarray, t0: float) -> dict:
        span = self.thrusters.max_force_n - self.thrusters.min_force_n
        at_limit = (thrust <= self.thrusters.min_force_n + 1e-6 * span) | (
            thrust >= self.thrusters.max_force_n - 1e-6 * span
        )
        info: dict[str, Any] = {
            "step_time_s": time.perf_counter() - t0,
            "thrust_at_limit": at_limit & (self.thrusters.health > 0),
        }
        if solution is not None:
            info.update(
                solution_status=solution.status,
                solve_time_s=solution.solve_time_s,
                levels=[
                    (lv.priority, lv.residual, lv.iterations, lv.dof_left, lv.solved)
                    for lv in solution.levels
                ],
                equality_residual=solution.equality_residual,
                max_slack=float(solution.slack.max()) if solution.slack.size else 0.0,
            )
        info["disturbance_estimate"] = self.observer.estimate.copy()
        return info

    def _hold(
        self, state: UvmsState, message: str, t0: float, solution: Solution | None = None
    ) -> Command:
        """Safe hold: arm still, thrusters damping the vehicle (bounded allocation)."""
        thrust = np.zeros(self.layout.n_thr)
        try:
            self.model.update(state, self.current_world_m_s)
            nu = self.model.v[:6]
            wrench = self.model.bias[:6] - self.params["hold_damping"] * (
                self.model.mass[:6, :6] @ nu
            )
            if np.all(np.isfinite(wrench)):
                thrust = self.thrusters.allocate(wrench).forces_n
        except (*NUMERICAL_FAILURES, RuntimeError):
            thrust = np.zeros(self.layout.n_thr)
        thrust = np.clip(thrust, self.thrusters.min_force_n, self.thrusters.max_force_n)
        info = self._info(solution, thrust, t0)
        return Command(
            thrust, np.zeros(self.layout.n_arm), CommandStatus.HOLD, f"safe hold: {message}", info
        )
