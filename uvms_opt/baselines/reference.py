"""``reference``: a plain, scripted-kinematics whole-body law, the peer of the benchmarks.

It lets the scenarios stand on their own before the real controllers land, and it is the peer
the benchmarks measure against. Deliberately simple and uncoupled (in the spirit of thesis 5.4):

* **Vehicle** (x, y, z, yaw tracked; pitch regulated to level; roll left to its passive
  stability): a PID in the world frame on the reference vehicle pose, plus the damping
  feed-forward D(v_ref) v_ref of the nominal model, expressed in the body frame

      F_b = R_bᵀ [K_p e_p + K_i ∫e_p + K_d (v_ref − v)] + D(v_ref) v_ref,
      M_z = K_ψ e_ψ + K_r (r_ref − r),  M_y = −K_θ θ − K_q q.

  During a push (``reference.push_force_n`` > 0) the position error along the tool's approach
  axis is dropped and replaced by the push force and an admittance on the F/T force error,
  F_axis = F_push + K_d (k_a (F_push − F_meas) − v_axis).
  The wrench (F_x, F_y, F_z, M_y, M_z) is allocated by the pseudo-inverse of the corresponding
  rows of the allocation matrix A, plus its roll row with a zero demand when the thrusters
  actuate roll too (A of full rank 6, its smallest singular value above
  :data:`ROLL_ACTUATED_RATIO` of its largest: then the law leaves roll passive without
  disturbing it), scaled down uniformly into the thrust limits. With the five thrusters of
  GIRONA 500 (roll unactuated) that is the inverse of A's 5 × 5 block; with more thrusters the
  least-norm forces. Thrusters that cannot produce the five independently are a
  :class:`~uvms_opt.errors.ControllerError` at construction.
* **Arm**: resolved rate on the tool tip with the vehicle's motion subtracted (thesis 5.4:
  "the velocity commands sent to the end-effector subtracted the velocity commands sent to the
  vehicle"): q̇ = (J_wᵀ J_w + λ² I)⁻¹ J_wᵀ W ([K_x e_x + ẋ_ref; K_R e_R + ω_ref] − J_v ν), a damped,
  weighted least squares over the tool's position and orientation (orientation rows in the tool
  frame, approach-axis roll weighted fully, the two tilts that a 4-DOF arm cannot always meet
  weighted ``tilt_weight``), scaled into the joint velocity limits.

The same law serves both reference modes: in closed loop the reference is one control period
ahead of the measured state, so the velocity terms dominate.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
from scipy.linalg import lapack

from robot_model.conventions import rpy_to_matrix
from robot_model.pinocchio_model import UvmsModel
from robot_model.thrusters import allocation_matrix
from uvms_opt.dofs import DofObserver
from uvms_opt.errors import NUMERICAL_FAILURES, ControllerError
from uvms_opt.params import Param, parse_table
from uvms_opt.step_inputs import check_step_inputs
from uvms_opt.types import Command, CommandStatus, Reference, UvmsState

COMMANDED_ROWS = (0, 1, 2, 4, 5)
"""The rows of the body wrench the law commands: Fx, Fy, Fz, My, Mz."""
ROLL_ROW = 3
ROLL_ACTUATED_RATIO = 1e-2
"""Smallest over largest singular value of A above which the thrusters count as actuating roll."""


def allocation_rows(allocation: np.ndarray, thruster_names: tuple[str, ...]) -> tuple[int, ...]:
    """The wrench rows the reference allocates (module docstring): commanded, then roll if actuated.

    Raises:
        ControllerError: The thrusters cannot produce Fx, Fy, Fz, My and Mz independently.
    """
    rank = int(np.linalg.matrix_rank(allocation[list(COMMANDED_ROWS), :]))
    if rank < len(COMMANDED_ROWS):
        raise ControllerError(
            f"reference: the thrusters ({', '.join(thruster_names)}) cannot produce Fx, Fy, Fz, "
            f"My and Mz independently (rank {rank} of those rows of the allocation matrix); "
            "the vehicle law commands all five"
        )
    sigma = np.linalg.svd(allocation, compute_uv=False)
    roll = sigma.size == 6 and sigma[-1] > ROLL_ACTUATED_RATIO * sigma[0]
    return (*COMMANDED_ROWS, ROLL_ROW) if roll else COMMANDED_ROWS


REFERENCE_PARAMS = {
    "kp_position_n_m": Param(150.0, minimum=0.0, maximum=5000.0, doc="position gain [N/m]"),
    "ki_position_n_m_s": Param(20.0, minimum=0.0, maximum=2000.0, doc="integral gain [N/(m s)]"),
    "kd_position_n_s_m": Param(250.0, minimum=0.0, maximum=5000.0, doc="velocity gain [N s/m]"),
    "integral_limit_n": Param(60.0, minimum=0.0, maximum=500.0, doc="integral clamp [N]"),
    "kp_yaw_nm_rad": Param(60.0, minimum=0.0, maximum=2000.0, doc="yaw gain [N m/rad]"),
    "kd_yaw_nm_s_rad": Param(80.0, minimum=0.0, maximum=2000.0, doc="yaw rate gain [N m s/rad]"),
    "kp_pitch_nm_rad": Param(40.0, minimum=0.0, maximum=2000.0, doc="pitch gain [N m/rad]"),
    "kd_pitch_nm_s_rad": Param(
        30.0, minimum=0.0, maximum=2000.0, doc="pitch rate gain [N m s/rad]"
    ),
    "admittance_m_s_n": Param(5e-4, minimum=0.0, maximum=0.01, doc="push admittance [m/(s N)]"),
    "arm_position_gain_1_s": Param(1.0, minimum=0.0, maximum=20.0, doc="tool position [1/s]"),
    "arm_rotation_gain_1_s": Param(1.0, minimum=0.0, maximum=20.0, doc="tool rotation [1/s]"),
    "tilt_weight": Param(0.2, minimum=0.0, maximum=1.0, doc="weight of the tool's two tilts"),
    "damping": Param(0.05, minimum=1e-4, maximum=1.0, doc="damped least squares λ"),
}
"""Gains of the reference controller (scenario ``[controller.params]``)."""


@dataclasses.dataclass(frozen=True)
class ReferenceControllerParams:
    """The validated gains (:data:`REFERENCE_PARAMS`), as attributes."""

    kp_position_n_m: float
    ki_position_n_m_s: float
    kd_position_n_s_m: float
    integral_limit_n: float
    kp_yaw_nm_rad: float
    kd_yaw_nm_s_rad: float
    kp_pitch_nm_rad: float
    kd_pitch_nm_s_rad: float
    admittance_m_s_n: float
    arm_position_gain_1_s: float
    arm_rotation_gain_1_s: float
    tilt_weight: float
    damping: float


class ReferenceController:
    """Scripted-kinematics vehicle PID + arm resolved rate (see the module docstring).

    Args:
        params: Gains (:data:`REFERENCE_PARAMS` keys); unknown keys are rejected.
        model: The controller's (nominal) Pinocchio model.
        dt_s: Control period [s].
    """

    name = "reference"

    @classmethod
    def parameter_space(cls) -> dict[str, Param]:
        """The gains, :data:`REFERENCE_PARAMS` (:mod:`uvms_opt.params`); none is tuned."""
        return REFERENCE_PARAMS

    def __init__(
        self,
        params: dict | None = None,
        model: UvmsModel | None = None,
        dt_s: float = 0.1,
        **_: object,
    ) -> None:
        self.params = ReferenceControllerParams(
            **parse_table("reference", params, REFERENCE_PARAMS)
        )
        self.uvms = model or UvmsModel()
        self.dt_s = float(dt_s)
        self.observer = DofObserver.shared(self.uvms)
        d = self.uvms.description
        self._alloc = allocation_matrix(d.thrusters)
        rows = allocation_rows(self._alloc, d.thruster_names)
        self._alloc_pinv = np.linalg.pinv(self._alloc[list(rows), :])
        self._wrench = np.zeros(len(rows))  # the roll demand, when allocated, stays 0
        self._f_max = np.array([t.max_force_n for t in d.thrusters])
        self._f_min = np.array([t.min_force_n for t in d.thrusters])
        self._lin = np.asarray(d.vehicle.linear_damping[:3])
        self._quad = np.asarray(d.vehicle.quadratic_damping[:3])
        self._qdot_max = self.uvms.arm_velocity_limit
        p = self.params
        self._weights = np.array([1.0, 1.0, 1.0, p.tilt_weight, p.tilt_weight, 1.0])
        self._weights_col = self._weights[:, None]
        self._damping_eye = p.damping**2 * np.eye(self.uvms.n_arm)
        self._target = None
        self.reset()

    def reset(self, state: UvmsState | None = None) -> None:
        """Zero the integrators."""
        self._integral = np.zeros(3)

    def step(self, state: UvmsState, reference: Reference) -> Command:
        """One control period; a numerical failure inside yields a HOLD command.

        Raises:
            ControllerError: A state or reference that does not fit the model (before the step).
        """
        check_step_inputs("reference", state, reference, self.uvms, self._alloc.shape[1])
        try:
            return self._step(state, reference)
        except NUMERICAL_FAILURES as exc:
            return Command(
                thrust_n=np.zeros(self._alloc.shape[1]),
                joint_velocities_rad_s=np.zeros(self.uvms.n_arm),
                status=CommandStatus.HOLD,
                message=f"reference controller failed: {exc}",
            )

    def _step(self, state: UvmsState, ref: Reference) -> Command:
        p = self.params
        target = ref.target
        if target is not self._target:
            self._target = target
            self._r_t = target.rotation.copy()
            self._origin = target.origin.copy()
            self._r_grasp_world = self._r_t @ target.grasp_rotation_in_target
        meas = self.observer.measure(state, target)
        r_t = self._r_t
        r_b = meas.transform_vehicle_to_world[:3, :3]
        t_e = meas.transform_ee_to_world
        push = ref.push_force_n > 0.0
        approach_axis = t_e[:3, 2]
        dofs, rates = ref.dofs, ref.dof_rates

        # ----- vehicle --------------------------------------------------------------------
        e_p = self._origin + r_t @ dofs[:3] - meas.transform_vehicle_to_world[:3, 3]
        v_ref_w = r_t @ rates[:3]
        v_w = r_b @ state.vehicle_velocity[:3]
        if push:
            e_p -= (e_p @ approach_axis) * approach_axis
        self._integral = np.minimum(
            np.maximum(
                self._integral + (p.ki_position_n_m_s * self.dt_s) * e_p, -p.integral_limit_n
            ),
            p.integral_limit_n,
        )
        f_w = p.kp_position_n_m * e_p + self._integral + p.kd_position_n_s_m * (v_ref_w - v_w)
        if push:
            # Admittance along the approach axis: approach at a speed proportional to the force
            # error, F_axis = F_push + K_d (k_a (F_push − F_meas) − v_axis).
            axial = float(-state.ft_force_n[2])
            v_adm = min(max(p.admittance_m_s_n * (ref.push_force_n - axial), -0.05), 0.05)
            v_axis = float(v_w @ approach_axis)
            along = float(f_w @ approach_axis)
            f_axis = ref.push_force_n + p.kd_position_n_s_m * (v_adm - v_axis)
            f_w += (f_axis - along) * approach_axis
        v_ref_b = r_b.T @ v_ref_w
        f_b = r_b.T @ f_w + (self._lin + self._quad * np.abs(v_ref_b)) * v_ref_b
        e_yaw = (dofs[3] - meas.dofs[3] + math.pi) % (2 * math.pi) - math.pi
        m_z = p.kp_yaw_nm_rad * e_yaw + p.kd_yaw_nm_s_rad * (rates[3] - meas.rates[3])
        pitch = math.asin(min(1.0, max(-1.0, -r_b[2, 0])))
        m_y = -p.kp_pitch_nm_rad * pitch - p.kd_pitch_nm_s_rad * float(state.vehicle_velocity[4])
        wrench = self._wrench
        wrench[:3] = f_b
        wrench[3:5] = m_y, m_z
        thrust = self._alloc_pinv @ wrench
        ratio = float(np.maximum(thrust / self._f_max, thrust / self._f_min).max())
        if ratio > 1.0:  # then clipped: the division leaves the largest 1 ulp beyond its limit
            thrust = np.clip(thrust / ratio, self._f_min, self._f_max)

        # ----- arm ------------------------------------------------------------------------
        e_x = self._origin + r_t @ dofs[4:7] - t_e[:3, 3]
        if push:
            e_x -= (e_x @ approach_axis) * approach_axis
        # R = R_grasp Rz(roll) Ry(pitch) Rx(yaw): the RPY matrix with roll and yaw swapped
        r_ed = self._r_grasp_world @ rpy_to_matrix(dofs[9], dofs[8], dofs[7])
        e_r = pin.log3(r_ed @ t_e[:3, :3].T)
        twist = np.empty(6)
        twist[:3] = p.arm_position_gain_1_s * e_x + r_t @ rates[4:7]
        twist[3:] = p.arm_rotation_gain_1_s * e_r + rates[7] * approach_axis
        jac = meas.ee_jacobian
        b = twist - jac[:, :6] @ meas.v[:6]
        if push:  # the vehicle alone sets the contact force: no arm motion along the axis
            b[:3] -= (b[:3] @ approach_axis) * approach_axis
        j_arm = jac[:, 6:].copy()
        r_e = t_e[:3, :3]
        j_arm[3:] = r_e.T @ j_arm[3:]
        b[3:] = r_e.T @ b[3:]
        jw = self._weights_col * j_arm
        # LAPACK dgesv, as np.linalg.solve (same result) without its wrapper: 5× this solve.
        _, _, qdot, info = lapack.dgesv(jw.T @ jw + self._damping_eye, jw.T @ (self._weights * b))
        if info != 0:
            raise np.linalg.LinAlgError(f"damped least squares of the arm: dgesv info {info}")
        scale = float((np.abs(qdot) / self._qdot_max).max())
        if scale > 1.0:
            qdot /= scale
        return Command(thrust_n=thrust, joint_velocities_rad_s=qdot)
