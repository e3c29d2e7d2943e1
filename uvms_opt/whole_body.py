"""One control step's kinematics and dynamics of the UVMS, computed once and shared by all tasks.

:meth:`WholeBodyModel.update` runs one ``pin.computeAllTerms`` pass (mass matrix, non-linear
effects, joint Jacobians, and the joint accelerations at v̇ = 0, whose frame values are the
classical drift accelerations J̇ v), then adds the fluid terms of :mod:`robot_model.dynamics`:

    M = M_RB(q) + blockdiag(M_A, 0)
    h = C_RB(q, v) v + g(q) − g_B(q) + [C_A(ν_r) ν_r + D(ν_r) ν_r + M_A [ω × ν_c; 0]; 0]

with ν_r = ν − [ν_c; 0] the velocity relative to the (estimated) current ν_c in the body frame.
The result is the same as :class:`robot_model.UvmsDynamics` (checked in the tests) without its
per-call validation, which matters at a 0.25 ms budget. The symmetric completion of M, the added
mass and the fluid terms run as one compiled CasADi function (:mod:`uvms_opt.codegen`, called
through zero-copy buffers, about 5 µs against 35 µs of Python); the Python code
(:meth:`WholeBodyModel._fluid`) is the reference, used when ``compiled`` is False or no compiler
is found, and the tests check that both agree to 1e-12.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import ClassVar

import numpy as np
import pinocchio as pin

from robot_model.pinocchio_model import UvmsModel
from robot_model.thrusters import allocation_matrix
from uvms_opt.types import UvmsState

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def cross3(a: Sequence[float], b: Sequence[float]) -> tuple[float, float, float]:
    """A × b for 3-sequences of floats (plain Python: faster than numpy on 3 entries)."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


class WholeBodyModel:
    """Kinematics and dynamics of the UVMS at the current state, for the controllers.

    Args:
        uvms: The Pinocchio model of the robot (the controller's model of the plant).
        compiled: Complete M and add the fluid terms in compiled C (module docstring).

    Attributes:
        nv, n_arm, n_thr: Velocity dimension (10), arm joints (4), thrusters (5).
        thruster_matrix: B = [A; 0] (nv, n_thr), generalised force of unit thruster forces.
        q: Configuration (nq,) of the last update; ``v`` its velocity (nv,).
        mass: M(q) (nv, nv), symmetric positive definite, with added mass.
        bias: h(q, v, c) (nv,) (left-hand side).
        joint_angles_rad, joint_velocities_rad_s: The arm's (n_arm,).
        vehicle_rotation: world_R_body (3, 3).
        current_body_m_s: The current estimate in the body frame (3,).
    """

    def __init__(self, uvms: UvmsModel, compiled: bool = True) -> None:
        self.uvms = uvms
        self.model = uvms.model
        self.data = uvms.model.createData()
        self.buoyancy_model = uvms.buoyancy_model
        self.buoyancy_data = uvms.buoyancy_model.createData()
        veh = uvms.description.vehicle
        self.added_mass_diag = np.asarray(veh.added_mass, dtype=float)  # (6,)
        self.linear_damping = np.asarray(veh.linear_damping, dtype=float)  # (6,)
        self.quadratic_damping = np.asarray(veh.quadratic_damping, dtype=float)  # (6,)
        self.nq, self.nv, self.n_arm = uvms.nq, uvms.nv, uvms.n_arm
        self.n_thr = len(uvms.description.thrusters)
        self.allocation = allocation_matrix(uvms.description.thrusters)  # (6, n_thr)
        self.thruster_matrix = np.zeros((self.nv, self.n_thr))
        self.thruster_matrix[:6] = self.allocation
        self._continuous = [bool(c) for c in uvms.arm_continuous]
        self._q_index = self._arm_q_indices()
        self._frame_ids = {name: uvms.frame_id(name) for name in uvms.frame_names}
        self._lower = np.tril_indices(self.nv, -1)
        self._vehicle_diag = np.diag_indices(6)
        self._damping = np.stack([self.linear_damping, self.quadratic_damping]).T.tolist()
        self._added_mass = self.added_mass_diag.tolist()
        self.q = uvms.configuration()
        self.v = np.zeros(self.nv)
        self.mass = np.eye(self.nv)
        self.bias = np.zeros(self.nv)
        self.joint_angles_rad = np.zeros(self.n_arm)
        self.joint_velocities_rad_s = np.zeros(self.n_arm)
        self.current_body_m_s = np.zeros(3)
        self.vehicle_rotation = np.eye(3)
        self._jacobians: dict[str, np.ndarray] = {}
        self._drifts: dict[str, np.ndarray] = {}
        self._terms = _CompiledTerms(self) if compiled else None
        if self._terms is not None and not self._terms.available:
            self._terms = None

    def _arm_q_indices(self) -> list[int]:
        out, i = [], 7
        for unbounded in self._continuous:
            out.append(i)
            i += 2 if unbounded else 1
        return out

    def configuration(self, state: UvmsState) -> np.ndarray:
        """Pinocchio configuration (nq,) of a measured state."""
        q = np.empty(self.nq)
        q[:3] = state.vehicle_position_m
        q[3:7] = state.vehicle_quat_xyzw
        angles = np.asarray(state.joint_angles_rad, dtype=float).tolist()
        for i, unbounded, angle in zip(self._q_index, self._continuous, angles, strict=True):
            if unbounded:
                q[i], q[i + 1] = math.cos(angle), math.sin(angle)
            else:
                q[i] = angle
        return q

    def update(self, state: UvmsState, current_world_m_s: np.ndarray | None = None) -> None:
        """Compute M, h, frame placements, Jacobians and drifts at a measured state.

        Args:
            state: The measured state.
            current_world_m_s: Estimated water current in the world frame (3,) [m/s]; zero
                (unknown, rejected as a disturbance) when ``None``.
        """
        v = np.empty(self.nv)
        v[:6] = state.vehicle_velocity
        v[6:] = state.joint_velocities_rad_s
        self._update(self.configuration(state), v, current_world_m_s)
        self.joint_angles_rad = state.joint_angles_rad

    def update_qv(
        self, q: np.ndarray, v: np.ndarray, current_world_m_s: np.ndarray | None = None
    ) -> None:
        """As :meth:`update`, from a Pinocchio configuration (nq,) and velocity (nv,)."""
        self._update(q, v, current_world_m_s)
        self.joint_angles_rad = self.uvms.joint_angles(q)

    def _update(self, q: np.ndarray, v: np.ndarray, current_world_m_s: np.ndarray | None) -> None:
        model, data = self.model, self.data
        self.q, self.v = q, v
        pin.computeAllTerms(model, data, q, v)  # also data.a: the accelerations at v̇ = 0
        buoyancy = pin.computeGeneralizedGravity(self.buoyancy_model, self.buoyancy_data, q)
        pin.updateFramePlacements(model, data)
        rot = data.oMi[1].rotation  # world_R_body
        self.vehicle_rotation = rot
        if self._terms is not None:
            self.mass, self.bias, self.current_body_m_s = self._terms.evaluate(
                data.M, data.nle, buoyancy, rot, v, current_world_m_s
            )
        else:
            mass = data.M.copy()  # upper triangle only
            mass[self._lower] = mass.T[self._lower]
            mass[self._vehicle_diag] += self.added_mass_diag
            self.mass = mass
            if current_world_m_s is None:
                self.current_body_m_s = np.zeros(3)
            else:
                self.current_body_m_s = rot.T @ np.asarray(current_world_m_s, dtype=float)
            bias = data.nle - buoyancy
            bias[:6] += self._fluid(v[:6].tolist(), self.current_body_m_s.tolist())
            self.bias = bias
        self.joint_velocities_rad_s = v[6:]
        self._jacobians.clear()
        self._drifts.clear()

    def _fluid(self, nu: list[float], c_body: list[float]) -> list[float]:
        """C_A(ν_r) ν_r + D(ν_r) ν_r + M_A [ω × ν_c; 0] (6,) (Fossen, diagonal M_A).

        Plain floats (six entries: numpy's per-call overhead would dominate).
        """
        am = self._added_mass
        nu_r = [nu[0] - c_body[0], nu[1] - c_body[1], nu[2] - c_body[2], *nu[3:]]
        vr, w = nu_r[:3], nu_r[3:]
        pv = [am[i] * vr[i] for i in range(3)]
        pw = [am[i + 3] * w[i] for i in range(3)]
        out = [
            (lin + quad * abs(x)) * x for (lin, quad), x in zip(self._damping, nu_r, strict=True)
        ]
        a, b = cross3(w, pv), cross3(nu[3:], c_body)
        c, d = cross3(vr, pv), cross3(w, pw)
        for i in range(3):
            out[i] += a[i] + am[i] * b[i]
            out[i + 3] += c[i] + d[i]
        return out

    def frame_id(self, name: str) -> int:
        """Pinocchio id of a named frame (unknown names list the valid ones)."""
        return self.uvms.frame_id(name)

    def _id(self, name: str) -> int:
        fid = self._frame_ids.get(name)
        return self.uvms.frame_id(name) if fid is None else fid

    def placement(self, frame: str) -> pin.SE3:
        """World pose of a frame at the last update (a view: do not modify)."""
        return self.data.oMf[self._id(frame)]

    def jacobian(self, frame: str) -> np.ndarray:
        """Frame Jacobian (6, nv), LOCAL_WORLD_ALIGNED: v ↦ [ṗ_world; ω_world]."""
        jac = self._jacobians.get(frame)
        if jac is None:
            jac = pin.getFrameJacobian(self.model, self.data, self._id(frame), _LWA)
            self._jacobians[frame] = jac
        return jac

    def drift(self, frame: str) -> np.ndarray:
        """Classical acceleration of a frame at v̇ = 0, J̇ v (6,): [p̈_world; ω̇_world]."""
        acc = self._drifts.get(frame)
        if acc is None:
            acc = pin.getFrameClassicalAcceleration(
                self.model, self.data, self._id(frame), _LWA
            ).vector
            self._drifts[frame] = acc
        return acc

    def velocity(self, frame: str) -> np.ndarray:
        """Frame velocity [ṗ_world; ω_world] (6,) = J v."""
        return self.jacobian(frame) @ self.v


class _CompiledTerms:
    """M (completed, with added mass), h and ν_c of :meth:`WholeBodyModel._update` in compiled C.

    The CasADi twin of the Python lines there and of :meth:`WholeBodyModel._fluid`.
    """

    _cache: ClassVar[dict[bytes, tuple]] = {}

    def __init__(self, model: WholeBodyModel) -> None:
        import casadi as ca

        from uvms_opt.codegen import compile_functions

        nv = model.nv
        key = b"".join(
            np.ascontiguousarray(a, dtype=float).tobytes()
            for a in (model.added_mass_diag, model.linear_damping, model.quadratic_damping, [nv])
        )
        cached = self._cache.get(key)
        if cached is None:
            function = self._function(ca, model)
            result = compile_functions([function], "whole_body_terms")
            cached = (result.functions[function.name()], result.compiled, result.message)
            self._cache[key] = cached
        function, self.available, self.message = cached
        self.inputs = {
            "M": np.zeros((nv, nv)),
            "nle": np.zeros(nv),
            "buoyancy": np.zeros(nv),
            "rotation": np.zeros((3, 3)),
            "v": np.zeros(nv),
            "current": np.zeros(3),
        }
        self.outputs = {"mass": np.zeros((nv, nv)), "bias": np.zeros(nv), "c_body": np.zeros(3)}
        if self.available:
            self._buffer, self._eval = function.buffer()
            for i, arr in enumerate(self.inputs.values()):
                self._buffer.set_arg(i, memoryview(arr))
            for i, arr in enumerate(self.outputs.values()):
                self._buffer.set_res(i, memoryview(arr))

    @staticmethod
    def _function(ca, model: WholeBodyModel):
        """Inputs are numpy's C-order arrays, which CasADi reads transposed (column-major)."""
        nv = model.nv
        m_t, nle, buoyancy = ca.SX.sym("M_t", nv, nv), ca.SX.sym("nle", nv), ca.SX.sym("gb", nv)
        rot_t = ca.SX.sym("R_t", 3, 3)
        rot = rot_t.T
        v, current = ca.SX.sym("v", nv), ca.SX.sym("current", 3)
        upper = m_t.T  # Pinocchio fills the upper triangle
        mass = ca.triu(upper) + ca.triu(upper, False).T
        am = model.added_mass_diag
        mass = mass + ca.diag(ca.vertcat(ca.DM(am), ca.DM.zeros(nv - 6)))
        c_body = rot.T @ current
        nu = v[:6]
        nu_r = ca.vertcat(nu[:3] - c_body, nu[3:])
        vr, w = nu_r[:3], nu_r[3:]
        pv, pw = ca.DM(am[:3]) * vr, ca.DM(am[3:]) * w
        lin, quad = ca.DM(model.linear_damping), ca.DM(model.quadratic_damping)
        fluid = (lin + quad * ca.fabs(nu_r)) * nu_r
        fluid = fluid + ca.vertcat(
            ca.cross(w, pv) + ca.DM(am[:3]) * ca.cross(nu[3:], c_body),
            ca.cross(vr, pv) + ca.cross(w, pw),
        )
        bias = nle - buoyancy + ca.vertcat(fluid, ca.SX.zeros(nv - 6))
        return ca.Function(
            "whole_body_terms",
            [m_t, nle, buoyancy, rot_t, v, current],
            [mass.T, bias, c_body],
        )

    def evaluate(
        self,
        mass_upper: np.ndarray,
        nle: np.ndarray,
        buoyancy: np.ndarray,
        rotation: np.ndarray,
        v: np.ndarray,
        current_world_m_s: np.ndarray | None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, h, ν_c) (new arrays)."""
        x = self.inputs
        x["M"][:] = mass_upper
        x["nle"][:] = nle
        x["buoyancy"][:] = buoyancy
        x["rotation"][:] = rotation
        x["v"][:] = v
        x["current"][:] = 0.0 if current_world_m_s is None else current_world_m_s
        self._eval()
        out = self.outputs
        return out["mass"].copy(), out["bias"].copy(), out["c_body"].copy()
