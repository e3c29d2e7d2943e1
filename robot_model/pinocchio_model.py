"""The Pinocchio model of the UVMS: a free-flyer vehicle carrying the arm.

Built from a :class:`~robot_model.description.UvmsDescription`: the vehicle is the free-flyer root
joint (its velocity is Fossen's ν: linear and angular velocity of the body origin in the body
frame); the arm's joint placements come from the D-H table, the continuous wrist is an unbounded
revolute joint (so ``nq = nv + 2``: the free-flyer quaternion and the wrist's (cos, sin)). Frames:
``vehicle``, ``arm_base`` (D-H frame 0), ``camera`` (optical), ``ft_sensor``, ``ee`` (V-tool tip).

A second model, :attr:`UvmsModel.buoyancy_model`, holds each body's displaced water (mass ρV at
its centre of buoyancy) so that buoyancy is the negative of that model's generalised gravity.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from robot_model.arm_catalogue import ECA_ARM
from robot_model.conventions import (
    joint_angles_from_pinocchio_q,
    matrix_to_quat_xyzw,
    rpy_to_matrix,
)
from robot_model.description import ArmJoint, UvmsDescription, default_description
from robot_model.dh import dh_static
from robot_model.errors import RobotModelError, unknown_name

FRAME_NAMES = ("vehicle", "arm_base", "camera", "ft_sensor", "ee")


def _se3(rotation: np.ndarray, translation: Sequence[float]) -> pin.SE3:
    return pin.SE3(np.asarray(rotation, dtype=float), np.asarray(translation, dtype=float))


def _se3_from_h(h: np.ndarray) -> pin.SE3:
    return pin.SE3(h[:3, :3].copy(), h[:3, 3].copy())


def arm_base_placement(description: UvmsDescription) -> pin.SE3:
    """Pose of D-H frame 0 (``arm_base``) in the vehicle body frame."""
    arm = description.arm
    return _se3(rpy_to_matrix(*arm.base_rpy_rad), arm.base_position_m)


def camera_placement(description: UvmsDescription) -> pin.SE3:
    """Pose of the optical camera frame in the vehicle body frame."""
    return _se3(rpy_to_matrix(*description.camera_rpy_rad), description.camera_position_m)


def tool_placements(description: UvmsDescription) -> tuple[pin.SE3, pin.SE3]:
    """Poses of ``ft_sensor`` and ``ee`` in the last joint's frame.

    ``ee`` is the last D-H frame (the V-tool tip, z along the approach axis); the F/T sensor has
    the same orientation, ``ft_sensor_offset_m`` behind the tip along that axis.
    """
    ee = _se3_from_h(dh_static(description.arm.dh[-1]))
    offset = description.arm.ft_sensor_offset_m
    ft = _se3(ee.rotation, ee.translation - offset * ee.rotation[:, 2])
    return ft, ee


def _inertia(mass: float, com: Sequence[float], diag: Sequence[float]) -> pin.Inertia:
    return pin.Inertia(float(mass), np.asarray(com, dtype=float), np.diag(np.asarray(diag, float)))


def _buoyant_inertia(mass: float, com: Sequence[float]) -> pin.Inertia:
    return pin.Inertia(float(mass), np.asarray(com, dtype=float), np.zeros((3, 3)))


def build_models(description: UvmsDescription) -> tuple[pin.Model, pin.Model]:
    """Build the rigid-body model and its buoyancy twin from a description.

    Returns:
        ``(model, buoyancy_model)``: same joints and frames; the twin's bodies are the displaced
        water of each body (ρ V at the centre of buoyancy, no rotational inertia).
    """
    veh, arm = description.vehicle, description.arm
    rho = description.water_density_kg_m3
    model, twin = pin.Model(), pin.Model()
    model.name, twin.name = "uvms", "uvms_buoyancy"
    for m in (model, twin):
        m.gravity = pin.Motion(np.array([0.0, 0.0, -description.gravity_m_s2, 0, 0, 0]))

    base = arm_base_placement(description)
    vid = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "vehicle")
    twin.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "vehicle")
    model.appendBodyToJoint(
        vid, _inertia(veh.mass_kg, veh.centre_of_gravity_m, veh.inertia_kgm2), pin.SE3.Identity()
    )
    model.appendBodyToJoint(
        vid, _inertia(arm.base_mass_kg, base.translation, (1e-3,) * 3), pin.SE3.Identity()
    )
    twin.appendBodyToJoint(
        vid,
        _buoyant_inertia(rho * veh.displaced_volume_m3, veh.centre_of_buoyancy_m),
        pin.SE3.Identity(),
    )

    buoyant_fraction = arm.buoyant_fraction
    twin.appendBodyToJoint(
        vid,
        _buoyant_inertia(buoyant_fraction * arm.base_mass_kg, base.translation),
        pin.SE3.Identity(),
    )

    parent, placement = vid, base
    for i, (joint, link) in enumerate(zip(arm.joints, arm.links, strict=True)):
        jmodel = pin.JointModelRUBZ() if joint.continuous else pin.JointModelRZ()
        for m in (model, twin):
            jid = m.addJoint(parent, jmodel, placement, joint.name)
            idx_v = m.joints[jid].idx_v
            m.velocityLimit[idx_v] = joint.velocity_limit_rad_s
            m.effortLimit[idx_v] = joint.effort_limit_nm
            m.armature[idx_v] = joint.armature_kgm2
            if not joint.continuous:
                idx_q = m.joints[jid].idx_q
                m.lowerPositionLimit[idx_q] = joint.lower_rad
                m.upperPositionLimit[idx_q] = joint.upper_rad
        model.appendBodyToJoint(
            jid,
            _inertia(link.mass_kg, link.centre_of_mass_m, link.inertia_kgm2),
            pin.SE3.Identity(),
        )
        twin.appendBodyToJoint(
            jid,
            _buoyant_inertia(buoyant_fraction * link.mass_kg, link.centre_of_mass_m),
            pin.SE3.Identity(),
        )
        parent, placement = jid, _se3_from_h(dh_static(arm.dh[i]))
    tool = arm.tool
    model.appendBodyToJoint(
        parent, _inertia(tool.mass_kg, tool.centre_of_mass_m, tool.inertia_kgm2), pin.SE3.Identity()
    )
    twin.appendBodyToJoint(
        parent,
        _buoyant_inertia(buoyant_fraction * tool.mass_kg, tool.centre_of_mass_m),
        pin.SE3.Identity(),
    )

    ft, ee = tool_placements(description)
    frames = (
        ("vehicle", vid, pin.SE3.Identity()),
        ("arm_base", vid, base),
        ("camera", vid, camera_placement(description)),
        ("ft_sensor", parent, ft),
        ("ee", parent, ee),
    )
    for m in (model, twin):
        for name, jid, pose in frames:
            m.addFrame(pin.Frame(name, jid, pose, pin.FrameType.OP_FRAME))
    return model, twin


class UvmsModel:
    """The Pinocchio model of the UVMS with named frames, limits and configuration helpers.

    Args:
        description: The robot; the reference GIRONA 500 + ECA ARM 5E Micro by default.
    """

    def __init__(self, description: UvmsDescription | None = None) -> None:
        description = description or default_description()
        if description.mounted_arm == ECA_ARM:
            self._set_up(description, *build_models(description), description.arm.joints)
        else:
            # Imported here: external_arms builds on this module (and reads URDF files).
            from robot_model.external_arms import external_models

            self._set_up(description, *external_models(description))

    @classmethod
    def from_models(
        cls,
        description: UvmsDescription,
        model: pin.Model,
        buoyancy_model: pin.Model,
        arm_joints: Sequence[ArmJoint],
    ) -> UvmsModel:
        """A UVMS around prebuilt models: the vehicle carrying another arm.

        See :mod:`robot_model.external_arms`. The description gives the vehicle, thrusters and
        water (its ``arm`` is not the mounted arm); ``arm_joints`` the mounted arm's joints.

        Args:
            description: Vehicle, thrusters and water.
            model: Free-flyer ``vehicle`` root, then one revolute joint per arm joint (unbounded
                ones as RUB joints), with the frames of :data:`FRAME_NAMES`.
            buoyancy_model: Its buoyancy twin (same joints and frames).
            arm_joints: Names and limits of the arm's joints in chain order.
        """
        uvms = cls.__new__(cls)
        uvms._set_up(description, model, buoyancy_model, tuple(arm_joints))
        return uvms

    def _set_up(
        self,
        description: UvmsDescription,
        model: pin.Model,
        buoyancy_model: pin.Model,
        joints: tuple[ArmJoint, ...],
    ) -> None:
        self.description = description
        self.model, self.buoyancy_model = model, buoyancy_model
        missing = [name for name in FRAME_NAMES if not model.existFrame(name)]
        if missing or model.nv != 6 + len(joints):
            raise RobotModelError(
                f"UVMS model: expected frames {FRAME_NAMES} and nv = 6 + {len(joints)} arm "
                f"joints; missing frames {missing}, nv = {model.nv}"
            )
        self.data = self.model.createData()
        self.buoyancy_data = self.buoyancy_model.createData()
        self.arm_joints = joints
        """The arm's joints (names, limits) in chain order."""
        self.arm_joint_names = tuple(j.name for j in joints)
        self.arm_continuous = tuple(j.continuous for j in joints)
        self.nq, self.nv = self.model.nq, self.model.nv
        self.n_arm = self.nv - 6
        self._frame_ids = {name: self.model.getFrameId(name) for name in FRAME_NAMES}
        bounded = [not j.continuous for j in joints]
        self.arm_bounded = np.array(bounded)
        """Which arm joints have position limits, shape (n_arm,)."""
        self.arm_lower_rad = np.array([j.lower_rad for j in joints])
        self.arm_upper_rad = np.array([j.upper_rad for j in joints])
        self.arm_velocity_limit = np.array([j.velocity_limit_rad_s for j in joints])
        self.arm_effort_limit = np.array([j.effort_limit_nm for j in joints])

    @property
    def frame_names(self) -> tuple[str, ...]:
        """Names of the model's operational frames."""
        return FRAME_NAMES

    def frame_id(self, name: str) -> int:
        """Pinocchio id of a named frame; unknown names list the valid ones."""
        try:
            return self._frame_ids[name]
        except KeyError:
            raise unknown_name("frame", name, self._frame_ids) from None

    def configuration(
        self,
        position_m: Sequence[float] = (0.0, 0.0, 0.0),
        rpy_rad: Sequence[float] = (0.0, 0.0, 0.0),
        joint_angles_rad: Sequence[float] | None = None,
    ) -> np.ndarray:
        """Pinocchio configuration from a vehicle pose (world) and arm joint angles.

        Args:
            position_m: Vehicle origin in the world frame.
            rpy_rad: Vehicle roll, pitch, yaw.
            joint_angles_rad: Arm joint angles (zeros by default), shape (n_arm,).
        """
        angles = (
            np.zeros(self.n_arm)
            if joint_angles_rad is None
            else np.asarray(joint_angles_rad, dtype=float)
        )
        if angles.shape != (self.n_arm,) or len(position_m) != 3 or len(rpy_rad) != 3:
            raise RobotModelError(
                f"configuration: expected position (3,), rpy (3,) and {self.n_arm} joint angles, "
                f"got {np.shape(position_m)}, {np.shape(rpy_rad)}, {angles.shape}"
            )
        values = np.concatenate([position_m, rpy_rad, angles])
        if not np.all(np.isfinite(values)):
            raise RobotModelError(f"configuration: non-finite value in {values}")
        parts = [np.asarray(position_m, float), matrix_to_quat_xyzw(rpy_to_matrix(*rpy_rad))]
        for angle, unbounded in zip(angles, self.arm_continuous, strict=True):
            parts.append(np.array([np.cos(angle), np.sin(angle)]) if unbounded else [angle])
        return np.concatenate(parts)

    def joint_angles(self, q: np.ndarray) -> np.ndarray:
        """Arm joint angles [rad] of a configuration, shape (n_arm,)."""
        return joint_angles_from_pinocchio_q(q, self.arm_continuous)

    def frame_placement(self, q: np.ndarray, name: str) -> pin.SE3:
        """World pose of a named frame at configuration ``q``."""
        fid = self.frame_id(name)
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[fid].copy()

    def frame_jacobian(
        self,
        q: np.ndarray,
        name: str,
        reference: pin.ReferenceFrame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
    ) -> np.ndarray:
        """Frame Jacobian (6, nv): maps v to the frame's [linear; angular] velocity."""
        fid = self.frame_id(name)
        return pin.computeFrameJacobian(self.model, self.data, q, fid, reference).copy()

    def restoring_generalized_force(self, q: np.ndarray) -> np.ndarray:
        """Gravity minus buoyancy as a generalised force g(q) (nv,), to go on the left-hand side.

        Equations of motion: M v̇ + C v + g(q) + ... = τ, with g = g_weight − g_buoyancy.
        """
        g = pin.computeGeneralizedGravity(self.model, self.data, q)
        b = pin.computeGeneralizedGravity(self.buoyancy_model, self.buoyancy_data, q)
        return g - b
