"""``hqp``'s QP assembled by one compiled function: task rows, equations of motion, bounds.

The Python path (:meth:`uvms_opt.hqp.HqpController.build_problem`, the tasks of
:mod:`uvms_opt.tasks`, then :meth:`uvms_opt.qp.HierarchicalQpSolver.scaled`) is the reference;
this module is its CasADi twin, generated once from the controller's tasks, compiled to C
(:mod:`uvms_opt.codegen`, cached per machine) and called through CasADi's zero-copy buffers on
preallocated arrays. From what :class:`~uvms_opt.whole_body.WholeBodyModel` computed with
Pinocchio (M, h, frame Jacobians, drifts and placements) and the reference, one call writes the
arrays of a :class:`~uvms_opt.qp.ScaledProblem`, in the variables y = x ⊘ s (s = 1/√D):

* task rows  a = √w [J 0 0] ⊙ s,  b = √w (a* − J̇ v)  (each task's law, :mod:`uvms_opt.tasks.base`:
  the PD law or the reference acceleration, the axes' masks as 0/1 row factors, the peak scaled
  to :data:`~uvms_opt.tasks.base.MAX_TASK_ACCELERATION`); ``thrust_effort`` on the thrust block;
  w the task's weight (× ``weighted_level_ratio``^−(priority − 1) in weighted mode);
* weighted mode: H = aᵀa + εI and g = −aᵀb, divided by H's largest diagonal entry;
* the equations of motion E x = e, E = [M, −B, −S], e = −h + [d̂; 0] + J_p,eeᵀ (−F z_ee), unscaled
  and with unit ∞-norm rows in y;
* the box bounds of f, τ and q̈ (the viable joint accelerations of
  :mod:`uvms_opt.limits.joint_limits`) and the velocity command bounds;
* the vehicle pose task's integral after the step (committed when the command is sent).

The rows of the tasks are those of the Python tasks with the unselected ones zeroed (strict mode
drops them, as the Python path never builds them). Tested equal to the reference to 1e-10.
The rotation error log₃ is computed as atan2(‖w‖, (tr R − 1)/2) w/‖w‖ with w = vee(R − Rᵀ)/2, exact
to rounding up to :data:`MAX_EXACT_ROTATION_ERROR_RAD`; beyond it (or with a fixed thruster,
whose row the reference moves to the equalities) a step uses the Python path.

Task types without a twin (``manipulability``) make the assembly unavailable (``available``
False, ``message`` says why): the controller then uses the Python path, as it does when no C
compiler is found (CasADi's interpreter would be slower than numpy).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, ClassVar, NamedTuple

import casadi as ca
import numpy as np

from robot_model.task_frames import DOF_NAMES, FACING_ROTATION_IN_PANEL, GRASP_ROTATION_IN_VALVE
from uvms_opt.codegen import compile_functions
from uvms_opt.layout import VariableLayout
from uvms_opt.qp import ConstraintRows, ScaledProblem
from uvms_opt.targets import EE_MASK_ORDER
from uvms_opt.tasks import (
    EndEffectorPoseTask,
    JointLimitDistanceTask,
    PostureTask,
    RollPitchTask,
    Task,
    ThrustEffortTask,
    VehicleMotionTask,
    VehiclePoseTask,
)
from uvms_opt.tasks.base import MAX_TASK_ACCELERATION
from uvms_opt.tasks.ee_pose_task import EE_AXES
from uvms_opt.tasks.vehicle_pose_task import VEHICLE_AXES
from uvms_opt.types import Reference, ReferenceMode
from uvms_opt.whole_body import WholeBodyModel

MAX_EXACT_ROTATION_ERROR_RAD = math.radians(150.0)
"""Largest tool rotation error assembled here (log₃ loses digits towards π)."""

_N_DOFS = len(DOF_NAMES)


class _Fields:
    """Named slices of one flat parameter vector: numpy views and CasADi symbols alike.

    A (r, c) field is stored row-major (numpy's order); :meth:`sym` returns it as an (r, c)
    CasADi matrix.
    """

    def __init__(self, shapes: Sequence[tuple[str, tuple[int, ...]]]) -> None:
        self.slices: dict[str, tuple[slice, tuple[int, ...]]] = {}
        start = 0
        for name, shape in shapes:
            size = int(np.prod(shape))
            self.slices[name] = (slice(start, start + size), shape)
            start += size
        self.size = start
        self.symbol = ca.SX.sym("p", start)

    def sym(self, name: str) -> ca.SX:
        sl, shape = self.slices[name]
        flat = self.symbol[sl]
        if len(shape) == 2:
            return ca.reshape(flat, shape[1], shape[0]).T
        return flat

    def views(self, buffer: np.ndarray) -> dict[str, np.ndarray]:
        return {name: buffer[sl].reshape(shape) for name, (sl, shape) in self.slices.items()}


# --- symbolic helpers (twins of uvms_opt.euler, robot_model.conventions, pin.log3) ------------
def _rpy_of(r: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
    pitch = ca.asin(ca.fmin(1.0, ca.fmax(-1.0, -r[2, 0])))
    return ca.atan2(r[2, 1], r[2, 2]), pitch, ca.atan2(r[1, 0], r[0, 0])


def _euler_rate(roll: ca.SX, pitch: ca.SX) -> ca.SX:
    sr, cr, cp, tp = ca.sin(roll), ca.cos(roll), ca.cos(pitch), ca.tan(pitch)
    return ca.vertcat(
        ca.horzcat(1.0, sr * tp, cr * tp),
        ca.horzcat(0.0, cr, -sr),
        ca.horzcat(0.0, sr / cp, cr / cp),
    )


def _euler_rate_dot(roll: ca.SX, pitch: ca.SX, w: ca.SX) -> ca.SX:
    sr, cr, sp, cp = ca.sin(roll), ca.cos(roll), ca.sin(pitch), ca.cos(pitch)
    tp = sp / cp
    droll = w[0] + sr * tp * w[1] + cr * tp * w[2]
    dpitch = cr * w[1] - sr * w[2]
    c2 = cp * cp
    return ca.vertcat(
        ca.horzcat(0.0, cr * tp * droll + sr * dpitch / c2, -sr * tp * droll + cr * dpitch / c2),
        ca.horzcat(0.0, -sr * droll, -cr * droll),
        ca.horzcat(
            0.0, cr * droll / cp + sr * sp * dpitch / c2, -sr * droll / cp + cr * sp * dpitch / c2
        ),
    )


def _rz(a: ca.SX) -> ca.SX:
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(c, -s, 0.0), ca.horzcat(s, c, 0.0), ca.horzcat(0.0, 0.0, 1.0))


def _wrap(a: ca.SX) -> ca.SX:
    """(a + π) mod 2π − π (floor modulo, as numpy's %)."""
    two_pi = 2.0 * math.pi
    x = a + math.pi
    return x - two_pi * ca.floor(x / two_pi) - math.pi


def _log3(r: ca.SX) -> tuple[ca.SX, ca.SX]:
    """(log₃ R (3,), cos θ): the rotation vector of R (module docstring)."""
    w = 0.5 * ca.vertcat(r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1])
    s = ca.norm_2(w)
    c = 0.5 * (r[0, 0] + r[1, 1] + r[2, 2] - 1.0)
    theta = ca.atan2(s, c)
    factor = ca.if_else(s > 1e-7, theta / ca.fmax(s, 1e-300), 1.0 + s * s / 6.0)
    return factor * w, c


def _tool_motion(d: ca.SX, r: ca.SX, a: ca.SX, grasp: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Twin of :func:`uvms_opt.euler.tool_motion` (angles z, y, x = roll, pitch, yaw)."""
    z, y, x = d[0], d[1], d[2]
    dz, dy, dx = r[0], r[1], r[2]
    az, ay, ax = a[0], a[1], a[2]
    cz, sz, cy, sy, cx, sx = ca.cos(z), ca.sin(z), ca.cos(y), ca.sin(y), ca.cos(x), ca.sin(x)
    a_x = ca.vertcat(cz * cy, sz * cy, -sy)
    a_y = ca.vertcat(-sz, cz, 0.0)
    a_z = ca.vertcat(cz * sy, sz * sy, cy)
    w_zy = ca.vertcat(-sz * dy, cz * dy, dz)
    e_z = ca.vertcat(0.0, 0.0, 1.0)
    e_z_cross = ca.vertcat(-cz, -sz, 0.0)
    rot = ca.horzcat(a_x, cx * a_y + sx * a_z, cx * a_z - sx * a_y)
    omega = e_z * dz + a_y * dy + a_x * dx
    alpha = e_z * az + a_y * ay + a_x * ax + e_z_cross * dz * dy + ca.cross(w_zy, a_x) * dx
    return grasp @ rot, grasp @ omega, grasp @ alpha


class _Step:
    """The symbolic quantities of one step every task reads (twin of ``StepInputs``)."""

    def __init__(self, f: _Fields) -> None:
        self.f = f
        self.v = f.sym("v")
        self.closed_loop = f.sym("closed_loop")[0] > 0.5
        d, r, a, m = f.sym("dofs"), f.sym("rates"), f.sym("accels"), f.sym("mask")
        transform = f.sym("target_transform")
        self.target_rotation = transform[:3, :3]
        origin, r_t = transform[:3, 3], self.target_rotation
        grasp = _rz(f.sym("handle_angle")[0]) @ ca.DM(GRASP_ROTATION_IN_VALVE)
        rot_t, omega_t, alpha_t = _tool_motion(d[7:10], r[7:10], a[7:10], grasp)
        self.ee_position = origin + r_t @ d[4:7]
        self.ee_rotation = r_t @ rot_t
        self.ee_velocity = ca.vertcat(r_t @ r[4:7], r_t @ omega_t)
        self.ee_acceleration = ca.vertcat(r_t @ a[4:7], r_t @ alpha_t)
        self.ee_mask = ca.vertcat(*[m[int(i)] for i in EE_MASK_ORDER])
        self.vehicle_position = origin + r_t @ d[0:3]
        self.vehicle_velocity = r_t @ r[0:3]
        self.vehicle_acceleration = r_t @ a[0:3]
        self.vehicle_yaw, self.vehicle_yaw_rate, self.vehicle_yaw_acceleration = d[3], r[3], a[3]
        self.vehicle_mask = m[0:4]
        self.vehicle_rotation = f.sym("vehicle_rotation")
        self.q_arm = f.sym("q_arm")
        self.ok = ca.SX(1.0)


class _Rows(NamedTuple):
    """One task's symbolic terms (twin of ``TaskTerms``) and its 0/1 row mask.

    J (m, nv); e, J̇ v, ẋ_ref, ẍ_ref, active (m,); ``integral`` k_i ∫e (m,) or ``None``.
    """

    jac: Any
    error: Any
    drift: Any
    velocity_ref: Any
    acceleration_ref: Any
    active: Any
    integral: Any = None


def _frame_fields(frame: str, nv: int) -> list[tuple[str, tuple[int, ...]]]:
    return [
        (f"{frame}.jacobian", (6, nv)),
        (f"{frame}.drift", (6,)),
        (f"{frame}.placement", (4, 4)),
    ]


# --- each task's twin: its constants (per controller) and its rows (symbolic) ------------------
def _selection(task: Task, step_mask: ca.SX) -> ca.SX:
    mask = ca.DM(task.axes_mask.astype(float))
    if task.params["use_reference_mask"]:
        return mask * step_mask
    return mask


def _ee_pose_constants(task: EndEffectorPoseTask) -> dict[str, Any]:
    return {"kp": task.kp, "kd": task.kd}


def _ee_pose_rows(task: EndEffectorPoseTask, s: _Step, c: Callable) -> _Rows:
    f, frame = s.f, task.frame
    placement = f.sym(f"{frame}.placement")
    rot = placement[:3, :3]
    r_t_t, r_ee_t = s.target_rotation.T, rot.T
    jac, drift = f.sym(f"{frame}.jacobian"), f.sym(f"{frame}.drift")
    local_jac = ca.vertcat(r_t_t @ jac[:3, :], r_ee_t @ jac[3:, :])
    local_drift = ca.vertcat(r_t_t @ drift[:3], r_ee_t @ drift[3:])
    vel = ca.vertcat(r_t_t @ s.ee_velocity[:3], r_ee_t @ s.ee_velocity[3:])
    acc = ca.vertcat(r_t_t @ s.ee_acceleration[:3], r_ee_t @ s.ee_acceleration[3:])
    log, cos_theta = _log3(r_ee_t @ s.ee_rotation)
    s.ok = s.ok * (cos_theta > math.cos(MAX_EXACT_ROTATION_ERROR_RAD))
    error = ca.vertcat(r_t_t @ (s.ee_position - placement[:3, 3]), log)
    return _Rows(local_jac, error, local_drift, vel, acc, _selection(task, s.ee_mask))


def _vehicle_pose_constants(task: VehiclePoseTask) -> dict[str, Any]:
    return {"kp": task.kp, "kd": task.kd, "ki": task.ki, "integral_limit": task.integral_limit}


def _vehicle_pose_rows(task: VehiclePoseTask, s: _Step, c: Callable) -> _Rows:
    f, nv = s.f, s.v.shape[0]
    r_t_t = s.target_rotation.T
    heading = s.target_rotation @ ca.DM(FACING_ROTATION_IN_PANEL)
    roll, pitch, yaw = _rpy_of(heading.T @ s.vehicle_rotation)
    omega = s.v[3:6]
    yaw_jac = ca.horzcat(ca.SX.zeros(1, 3), _euler_rate(roll, pitch)[2, :], ca.SX.zeros(1, nv - 6))
    jac = ca.vertcat(r_t_t @ f.sym("vehicle.jacobian")[:3, :], yaw_jac)
    drift = ca.vertcat(
        r_t_t @ f.sym("vehicle.drift")[:3], _euler_rate_dot(roll, pitch, omega)[2, :] @ omega
    )
    error = ca.vertcat(
        r_t_t @ (s.vehicle_position - f.sym("vehicle.placement")[:3, 3]),
        _wrap(s.vehicle_yaw - yaw),
    )
    vel = ca.vertcat(r_t_t @ s.vehicle_velocity, s.vehicle_yaw_rate)
    acc = ca.vertcat(r_t_t @ s.vehicle_acceleration, s.vehicle_yaw_acceleration)
    integral = c("ki") * f.sym("vehicle_integral")
    return _Rows(jac, error, drift, vel, acc, _selection(task, s.vehicle_mask), integral)


def _integrated(rows: _Rows, s: _Step, c: Callable, dt: ca.SX) -> ca.SX:
    """∫e after the step (twin of ``VehiclePoseTask.integrate``; ki = 0 keeps it)."""
    integral, lim = s.f.sym("vehicle_integral"), c("integral_limit")
    stepped = ca.fmin(ca.fmax(integral + rows.error * rows.active * dt, -lim), lim)
    hold = ca.logic_or(s.closed_loop, c("ki")[0] == 0.0)
    return ca.if_else(hold, integral, stepped)


def _roll_pitch_constants(task: RollPitchTask) -> dict[str, Any]:
    return {"kp": task.kp, "kd": task.kd}


def _roll_pitch_rows(task: RollPitchTask, s: _Step, c: Callable) -> _Rows:
    nv = s.v.shape[0]
    roll, pitch, _ = _rpy_of(s.vehicle_rotation)
    omega = s.v[3:6]
    jac = ca.horzcat(ca.SX.zeros(2, 3), _euler_rate(roll, pitch)[:2, :], ca.SX.zeros(2, nv - 6))
    drift = _euler_rate_dot(roll, pitch, omega)[:2, :] @ omega
    zero = ca.SX.zeros(2)
    return _Rows(jac, ca.vertcat(-roll, -pitch), drift, zero, zero, ca.DM.ones(2))


def _arm_selection(nv: int, n_arm: int) -> ca.DM:
    jac = np.zeros((n_arm, nv))
    jac[:, 6:] = np.eye(n_arm)
    return ca.DM(jac)


def _joint_limit_constants(task: JointLimitDistanceTask) -> dict[str, Any]:
    return {"kp": task.kp, "kd": task.kd, "lower": task.lower, "upper": task.upper}


def _joint_limit_rows(task: JointLimitDistanceTask, s: _Step, c: Callable) -> _Rows:
    q, n_arm = s.q_arm, s.q_arm.shape[0]
    error = ca.fmin(ca.fmax(q, c("lower")), c("upper")) - q
    active = ca.vertcat(*[ca.if_else(error[i] != 0.0, 1.0, 0.0) for i in range(n_arm)])
    return _Rows(
        _arm_selection(s.v.shape[0], n_arm),
        error,
        ca.SX.zeros(n_arm),
        ca.SX.zeros(n_arm),
        ca.SX.zeros(n_arm),
        active,
    )


def _posture_constants(task: PostureTask) -> dict[str, Any]:
    return {"kp": task.kp, "kd": task.kd, "posture": task.posture_rad}


def _posture_rows(task: PostureTask, s: _Step, c: Callable) -> _Rows:
    error = c("posture") - s.q_arm
    n_arm = s.q_arm.shape[0]
    wrapped = set(np.flatnonzero(task.uvms.arm_continuous).tolist())
    error = ca.vertcat(*[_wrap(error[i]) if i in wrapped else error[i] for i in range(n_arm)])
    zero = ca.SX.zeros(n_arm)
    return _Rows(_arm_selection(s.v.shape[0], n_arm), error, zero, zero, zero, ca.DM.ones(n_arm))


def _vehicle_motion_constants(task: VehicleMotionTask) -> dict[str, Any]:
    return {"kp": task.kp, "kd": task.kd}


def _vehicle_motion_rows(task: VehicleMotionTask, s: _Step, c: Callable) -> _Rows:
    nv = s.v.shape[0]
    jac = np.zeros((6, nv))
    jac[:, :6] = np.eye(6)
    zero = ca.SX.zeros(6)
    return _Rows(ca.DM(jac), zero, zero, zero, zero, ca.DM.ones(6))


def _thrust_effort_constants(task: ThrustEffortTask) -> dict[str, Any]:
    return {"scale": task.scale, "previous": float(task.params["target"] == "previous")}


TWINS: dict[type, tuple[Callable, Callable]] = {
    EndEffectorPoseTask: (_ee_pose_constants, _ee_pose_rows),
    VehiclePoseTask: (_vehicle_pose_constants, _vehicle_pose_rows),
    RollPitchTask: (_roll_pitch_constants, _roll_pitch_rows),
    JointLimitDistanceTask: (_joint_limit_constants, _joint_limit_rows),
    PostureTask: (_posture_constants, _posture_rows),
    VehicleMotionTask: (_vehicle_motion_constants, _vehicle_motion_rows),
    ThrustEffortTask: (_thrust_effort_constants, None),
}
"""Task types with a symbolic twin: (their constants, their rows)."""


def _desired(task: Task, rows: _Rows, s: _Step, c: Callable) -> ca.SX:
    """A* − J̇ v on the active rows, peak-scaled (twin of ``Task.rows``)."""
    pd = (rows.velocity_ref - rows.jac @ s.v) * c("kd") + rows.acceleration_ref
    pd = pd + c("kp") * rows.error
    if rows.integral is not None:
        pd = pd + rows.integral
    acc = ca.if_else(s.closed_loop, rows.acceleration_ref, pd) if task.follows_reference else pd
    target = (acc - rows.drift) * rows.active
    peak = ca.mmax(ca.fabs(target))
    return ca.if_else(peak > MAX_TASK_ACCELERATION, target * (MAX_TASK_ACCELERATION / peak), target)


class CompiledAssembly:
    """The compiled assembly of one controller's QP (module docstring).

    Args:
        controller: The :class:`~uvms_opt.hqp.HqpController` (its model, tasks, layout and
            parameters are read here, once).

    Attributes:
        available: Whether :meth:`assemble` may be used.
        message: Where the library is, or why the assembly is unavailable.
    """

    _cache: ClassVar[dict[bytes, tuple[Any, str, bool]]] = {}
    """Compiled functions per structure (the graph is built once per process)."""

    def __init__(self, controller: Any) -> None:
        self.available, self.message = False, ""
        tasks = controller._ordered_tasks
        missing = sorted({type(t).__name__ for t in tasks if type(t) not in TWINS})
        if missing:
            self.message = f"no compiled twin of {', '.join(missing)}: the Python path is used"
            return
        model: WholeBodyModel = controller.model
        layout: VariableLayout = controller.layout
        self.layout, self.tasks, self.model = layout, tasks, model
        self.weighted = controller.params["priorities"] == "weighted"
        ratio = controller.params["weighted_level_ratio"]
        uvms = controller.uvms
        nv, n_arm, n_thr, n = layout.nv, layout.n_arm, layout.n_thr, layout.n
        self.scale = 1.0 / np.sqrt(controller.metric)
        self.frames = sorted({"ee", "vehicle"} | {t.frame for t in tasks if hasattr(t, "frame")})
        constants = [
            (i, name, np.atleast_1d(np.asarray(value, dtype=float)))
            for i, task in enumerate(tasks)
            for name, value in TWINS[type(task)][0](task).items()
        ]
        weights = [
            task.weight * (ratio ** -(task.priority - 1) if self.weighted else 1.0)
            for task in tasks
        ]
        shapes = [
            ("mass", (nv, nv)),
            ("bias", (nv,)),
            ("v", (nv,)),
            ("q_arm", (n_arm,)),
            ("vehicle_rotation", (3, 3)),
            *[field for frame in self.frames for field in _frame_fields(frame, nv)],
            ("dofs", (_N_DOFS,)),
            ("rates", (_N_DOFS,)),
            ("accels", (_N_DOFS,)),
            ("mask", (_N_DOFS,)),
            ("target_transform", (4, 4)),
            ("handle_angle", (1,)),
            ("closed_loop", (1,)),
            ("vehicle_integral", (4,)),
            ("previous_thrust", (n_thr,)),
            ("disturbance", (6,)),
            ("push", (1,)),
            ("thrust_min", (n_thr,)),
            ("thrust_max", (n_thr,)),
            ("weights", (len(tasks),)),
            ("limits", (5, n_arm)),  # lower, upper, velocity limit, effort limit, bounded
            ("timing", (3,)),  # dt, dt + lead, deceleration
            *[(f"{i}.{name}", value.shape) for i, name, value in constants],
        ]
        self.fields = _Fields(shapes)
        self.buffer = np.zeros(self.fields.size)
        self.inputs = self.fields.views(self.buffer)
        for i, name, value in constants:
            self.inputs[f"{i}.{name}"][:] = value
        self.inputs["weights"][:] = weights
        self.inputs["limits"][:] = np.stack(
            [
                np.where(uvms.arm_bounded, uvms.arm_lower_rad, 0.0),
                np.where(uvms.arm_bounded, uvms.arm_upper_rad, 0.0),
                uvms.arm_velocity_limit,
                uvms.arm_effort_limit,
                np.asarray(uvms.arm_bounded, dtype=float),
            ]
        )
        dt = controller.dt_s
        self.inputs["timing"][:] = (
            dt,
            dt + controller.arm_command_lead_s,
            controller.params["joint_deceleration_rad_s2"],
        )
        self.regularization = controller.params["regularization"]
        self.row_counts = [self._row_count(t, nv, n_arm, n_thr) for t in tasks]
        self.m = sum(self.row_counts)
        self.n_box = n_thr + 2 * n_arm
        self.outputs = {
            "a": np.zeros((self.m, n)),
            "b": np.zeros(self.m),
            "active": np.zeros(self.m),
            "e_mat": np.zeros((nv, n)),
            "e_vec": np.zeros(nv),
            "e_y": np.zeros((nv, n)),
            "e_vec_y": np.zeros(nv),
            "lower": np.zeros(self.n_box),
            "upper": np.zeros(self.n_box),
            "command_bounds": np.zeros((2, n_arm)),
            "vehicle_integral": np.zeros(4),
            "ok": np.zeros(1),
        }
        if self.weighted:
            self.outputs["h"] = np.zeros((n, n))
            self.outputs["g"] = np.zeros(n)
        key = self._structure_key(controller, [type(t).__name__ for t in tasks], shapes)
        cached = self._cache.get(key)
        if cached is None:
            function = self._function()
            result = compile_functions([function], "hqp_assembly")
            cached = (result.functions[function.name()], result.message, result.compiled)
            self._cache[key] = cached
        function, self.message, compiled = cached
        if not compiled:
            self.message += "; the Python path is used"
            return
        self._buffer, self._eval = function.buffer()
        self._buffer.set_arg(0, memoryview(self.buffer))
        for i, name in enumerate(self.outputs):
            self._buffer.set_res(i, memoryview(self.outputs[name]))
        self.available = True
        self._levels = self._level_slices([t.priority for t in tasks])
        self._box = self._box_rows(layout)
        self._soft = np.zeros(self.n_box, dtype=bool)
        self._soft[n_thr + n_arm :] = True
        self._row = 1.0 / self.scale[np.concatenate(self._box_columns(layout))]
        self._c_y = self._box.copy()
        self._c_y.flags.writeable = False
        self._box.flags.writeable = False
        self._vehicle_task = next((t for t in tasks if isinstance(t, VehiclePoseTask)), None)
        self._thrust_tasks = [t for t in tasks if isinstance(t, ThrustEffortTask)]

    # --- structure ------------------------------------------------------------------------------
    @staticmethod
    def _row_count(task: Task, nv: int, n_arm: int, n_thr: int) -> int:
        return {
            EndEffectorPoseTask: len(EE_AXES),
            VehiclePoseTask: len(VEHICLE_AXES),
            RollPitchTask: 2,
            JointLimitDistanceTask: n_arm,
            PostureTask: n_arm,
            VehicleMotionTask: 6,
            ThrustEffortTask: n_thr,
        }[type(task)]

    def _level_slices(self, priorities: list[int]) -> list[tuple[int, slice]]:
        out: list[tuple[int, slice]] = []
        start = 0
        for priority, count in zip(priorities, self.row_counts, strict=True):
            if out and out[-1][0] == priority:
                out[-1] = (priority, slice(out[-1][1].start, start + count))
            else:
                out.append((priority, slice(start, start + count)))
            start += count
        return out

    @staticmethod
    def _box_columns(layout: VariableLayout) -> list[np.ndarray]:
        return [
            np.arange(layout.thrust.start, layout.thrust.stop),
            np.arange(layout.torque.start, layout.torque.stop),
            np.arange(layout.arm_accel.start, layout.arm_accel.stop),
        ]

    def _box_rows(self, layout: VariableLayout) -> np.ndarray:
        columns = np.concatenate(self._box_columns(layout))
        rows = np.zeros((columns.size, layout.n))
        rows[np.arange(columns.size), columns] = 1.0
        return rows

    def _structure_key(self, controller: Any, names: list[str], shapes: list) -> bytes:
        uvms = controller.uvms
        parts = [
            repr((names, [t.priority for t in self.tasks], self.weighted, self.frames, shapes)),
            repr([getattr(t, "follows_reference", False) for t in self.tasks]),
            repr([t.params.get("use_reference_mask") for t in self.tasks]),
            repr([getattr(t, "axes_mask", np.zeros(0)).tolist() for t in self.tasks]),
            repr(self.regularization),
            repr(np.asarray(uvms.arm_continuous, dtype=bool).tolist()),
        ]
        return b"\0".join(
            [p.encode() for p in parts]
            + [self.model.thruster_matrix.tobytes(), self.scale.tobytes()]
        )

    # --- the symbolic function --------------------------------------------------------------------
    def _function(self) -> ca.Function:
        f, layout, scale = self.fields, self.layout, self.scale
        nv, n_arm, n_thr, n = layout.nv, layout.n_arm, layout.n_thr, layout.n
        s = _Step(f)
        weights = f.sym("weights")
        a_rows, b_rows, active_rows = [], [], []
        vehicle_integral = f.sym("vehicle_integral")
        for i, task in enumerate(self.tasks):

            def c(name: str, i: int = i) -> ca.SX:
                return f.sym(f"{i}.{name}")

            sqrt_w = ca.sqrt(weights[i])
            if isinstance(task, ThrustEffortTask):
                sel = np.zeros((n_thr, n))
                sel[:, layout.thrust] = np.eye(n_thr)
                a_task = ca.diag(c("scale")) @ ca.DM(sel)
                b_task = c("scale") * f.sym("previous_thrust") * c("previous")[0]
                active = ca.DM.ones(n_thr)
            else:
                rows = TWINS[type(task)][1](task, s, c)
                m = rows.jac.shape[0]
                jac = rows.jac * ca.repmat(rows.active, 1, nv)
                a_task = ca.horzcat(jac, ca.SX.zeros(m, n - nv))
                b_task = _desired(task, rows, s, c)
                active = rows.active
                if isinstance(task, VehiclePoseTask):
                    vehicle_integral = _integrated(rows, s, c, f.sym("timing")[0])
            a_rows.append(sqrt_w * a_task @ ca.diag(ca.DM(scale)))
            b_rows.append(sqrt_w * b_task)
            active_rows.append(active)
        a, b = ca.vertcat(*a_rows), ca.vertcat(*b_rows)
        # Equations of motion: [M, −B, −S] x = −h + [d̂; 0] + J_p,eeᵀ (−F z_ee).
        torque_block = np.zeros((nv, n_arm))
        torque_block[6:] = np.eye(n_arm)
        e_mat = ca.horzcat(f.sym("mass"), ca.DM(-self.model.thruster_matrix), ca.DM(-torque_block))
        push = f.sym("push")[0]
        approach = f.sym("ee.placement")[:3, 2]
        e_vec = (
            -f.sym("bias")
            + ca.vertcat(f.sym("disturbance"), ca.SX.zeros(nv - 6))
            + f.sym("ee.jacobian")[:3, :].T @ (-push * approach)
        )
        e_scaled = e_mat @ ca.diag(ca.DM(scale))
        row_peak = ca.vertcat(*[ca.mmax(ca.fabs(e_scaled[i, :])) for i in range(nv)])
        row_factor = ca.if_else(row_peak > 0.0, 1.0 / ca.fmax(row_peak, 1e-300), 1.0)
        e_y = e_scaled * ca.repmat(row_factor, 1, n)
        e_vec_y = e_vec * row_factor
        # Bounds: thrust, torque, viable joint accelerations (uvms_opt.limits).
        lim, timing = f.sym("limits"), f.sym("timing")
        lower_q, upper_q, vmax, effort, bounded = (lim[k, :].T for k in range(5))
        dt, horizon, decel = timing[0], timing[1], timing[2]
        q, qd = s.q_arm, s.v[6:]
        towards = []
        for dist in (upper_q - q, q - lower_q):
            inside = decel * (ca.sqrt(dt * dt + 2.0 * ca.fmax(dist, 0.0) / decel) - dt)
            t = ca.if_else(dist >= 0.0, ca.fmin(vmax, inside), ca.fmax(-vmax, dist / dt))
            towards.append(ca.if_else(bounded > 0.5, t, vmax))
        hi = towards[0]
        lo = ca.fmin(-towards[1], hi)
        lower = ca.vertcat(f.sym("thrust_min"), -effort, (lo - qd) / horizon)
        upper = ca.vertcat(f.sym("thrust_max"), effort, (hi - qd) / horizon)
        outputs = {
            "a": a,
            "b": b,
            "active": ca.vertcat(*active_rows),
            "e_mat": e_mat,
            "e_vec": e_vec,
            "e_y": e_y,
            "e_vec_y": e_vec_y,
            "lower": lower,
            "upper": upper,
            "command_bounds": ca.horzcat(lo, hi).T,
            "vehicle_integral": vehicle_integral,
            "ok": s.ok,
        }
        if self.weighted:  # divided by its largest diagonal entry, as the solver does
            h = a.T @ a + self.regularization * ca.SX.eye(n)
            peak = ca.mmax(ca.fabs(ca.diag(h)))
            outputs["h"] = h / peak
            outputs["g"] = -(a.T @ b) / peak
        # numpy's C-order (r, c) arrays are CasADi's column-major (c, r): write the transposes.
        return ca.Function(
            "hqp_assembly",
            [f.symbol],
            [ca.densify(ca.SX(e).T if e.shape[1] > 1 else ca.SX(e)) for e in outputs.values()],
            ["p"],
            list(outputs),
        )

    # --- one step -----------------------------------------------------------------------------
    def assemble(
        self,
        model: WholeBodyModel,
        reference: Reference,
        disturbance: np.ndarray | None,
        push_force_n: float,
        thrust_min_n: np.ndarray,
        thrust_max_n: np.ndarray,
    ) -> ScaledProblem | None:
        """The step's problem (``None``: outside the exact domain, use the Python path)."""
        x = self.inputs
        x["mass"][:] = model.mass
        x["bias"][:] = model.bias
        x["v"][:] = model.v
        x["q_arm"][:] = model.joint_angles_rad
        x["vehicle_rotation"][:] = model.vehicle_rotation
        for frame in self.frames:
            x[f"{frame}.jacobian"][:] = model.jacobian(frame)
            x[f"{frame}.drift"][:] = model.drift(frame)
            x[f"{frame}.placement"][:] = model.placement(frame).homogeneous
        target = reference.target
        x["dofs"][:] = reference.dofs
        x["rates"][:] = reference.dof_rates
        x["accels"][:] = reference.dof_accelerations
        x["mask"][:] = reference.mask
        x["target_transform"][:] = target.transform_target_to_world
        x["handle_angle"][0] = target.handle_angle_rad
        x["closed_loop"][0] = reference.mode is ReferenceMode.CLOSED_LOOP
        if self._vehicle_task is not None:
            x["vehicle_integral"][:] = self._vehicle_task.integral
        for task in self._thrust_tasks:
            x["previous_thrust"][:] = task.previous_n
        x["disturbance"][:] = 0.0 if disturbance is None else disturbance
        x["push"][0] = push_force_n
        x["thrust_min"][:] = thrust_min_n
        x["thrust_max"][:] = thrust_max_n
        self._eval()
        out = self.outputs
        if out["ok"][0] != 1.0:
            return None
        a, b = out["a"], out["b"]
        if self.weighted:
            levels = [(1, a, b)]
            weighted = (out["h"], out["g"])
        else:
            active = out["active"] != 0.0
            levels = []
            for priority, rows in self._levels:
                keep = active[rows]
                if keep.any():
                    levels.append((priority, a[rows][keep], b[rows][keep]))
            weighted = None
        lower, upper = out["lower"], out["upper"]
        rows_all = ConstraintRows(self._box, lower, upper, None)
        return ScaledProblem(
            self.scale,
            levels,
            self.regularization,
            out["e_mat"],
            out["e_vec"],
            out["e_y"],
            out["e_vec_y"],
            rows_all,
            rows_all,
            self._soft,
            self._c_y,
            self._row,
            weighted,
        )

    @property
    def command_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(u_lo, u_hi) (n_arm,) of the last assembly."""
        bounds = self.outputs["command_bounds"]
        return bounds[0], bounds[1]

    def commit(self) -> None:
        """Advance the vehicle pose task's integrator (computed by the last assembly)."""
        if self._vehicle_task is not None:
            self._vehicle_task.integral = self.outputs["vehicle_integral"].copy()
