"""The MJCF of the UVMS for MuJoCo, built from the same description as the Pinocchio model.

Same kinematics and inertias as :mod:`robot_model.pinocchio_model`: each arm body is placed at its
joint placement and carries that joint's inertial; the tool (F/T sensor, in-hand camera, two V
plates) is a welded child of the last link whose origin is the F/T sensor site, so MuJoCo's
force/torque sensors there measure what the tool receives. Thrusters are ``general`` actuators on
sites at their mounting points (force along the thrust axis, first-order ``filterexact`` dynamics
with the thruster's time constant, control and force limited to the thrust limits). Arm joints are
velocity-commanded like the real arm: ``intvelocity`` servos whose reference integrates the
velocity command (clamped to the joint range) and is tracked by a stiff PD, limited to the joint
velocity (control) and torque (force) limits — a non-backdrivable arm holds its pose at zero
command.

Buoyancy and the exact part of the added mass use MuJoCo's own features (see
:class:`robot_model.hydrodynamics.AddedMassSplit`):

* a weightless child body ``vehicle_added_mass`` at the origin (``gravcomp = 1``) carries the
  isotropic translational added mass and the rotational added inertia;
* a tiny child body ``vehicle_buoyancy`` at the centre of buoyancy with ``gravcomp`` > 1 exerts the
  vehicle's buoyancy there; arm bodies carry their buoyancy as a ``gravcomp`` fraction at their
  centre of mass.

MuJoCo's own fluid model stays off (``density = 0``): its ellipsoid model omits the added-mass
inertia term (it only applies the velocity-dependent part, MuJoCo 3.x–4.0), and it cannot take
per-axis Fossen coefficients. The remaining fluid terms — damping, added-mass Coriolis and the
anisotropic added-mass remainder on the velocity relative to the water — are applied each physics
update by :class:`robot_model.mujoco_hydro.MujocoHydrodynamics`.

Collision classes: vehicle geoms have ``contype`` 1, arm and tool geoms ``contype`` 2, and both
collide only with geoms whose ``contype`` has bit 4 (the environment); the robot does not collide
with itself (its joint limits keep the arm clear of the hull).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from robot_model.arm_catalogue import ECA_ARM
from robot_model.conventions import OPTICAL_TO_MUJOCO_CAMERA, matrix_to_quat_xyzw, quat_xyzw_to_wxyz
from robot_model.description import UvmsDescription, default_description
from robot_model.dh import dh_static
from robot_model.hydrodynamics import split_added_mass
from robot_model.pinocchio_model import arm_base_placement, camera_placement, tool_placements

VEHICLE_CONTYPE = 1
ARM_CONTYPE = 2
ENVIRONMENT_CONTYPE = 4
BUOYANCY_BODY_MASS_KG = 1e-6
"""Mass of the body that carries the vehicle's buoyancy via gravcomp (negligible inertia)."""
DEFAULT_TIMESTEP_S = 0.002


def _fmt(values: Sequence[float]) -> str:
    return " ".join(f"{float(v):.17g}" for v in values)


def _quat_wxyz(rotation: np.ndarray) -> str:
    return _fmt(quat_xyzw_to_wxyz(matrix_to_quat_xyzw(rotation)))


def _pose_attrs(pose: pin.SE3) -> dict[str, str]:
    return {"pos": _fmt(pose.translation), "quat": _quat_wxyz(pose.rotation)}


def _inertial(parent: ET.Element, mass: float, com: Sequence[float], diag: Sequence[float]) -> None:
    diag = [max(float(d), 1e-9) for d in diag]
    ET.SubElement(parent, "inertial", pos=_fmt(com), mass=f"{mass:.17g}", diaginertia=_fmt(diag))


def _vehicle(world: ET.Element, d: UvmsDescription) -> ET.Element:
    veh = d.vehicle
    body = ET.SubElement(world, "body", name="vehicle", pos="0 0 0")
    ET.SubElement(body, "freejoint", name="vehicle")
    # The buoyancy body's tiny mass is taken from the hull so that mass and centre of gravity
    # stay exactly those of the description.
    hull_mass = veh.mass_kg - BUOYANCY_BODY_MASS_KG
    hull_com = (
        veh.mass_kg * np.asarray(veh.centre_of_gravity_m)
        - BUOYANCY_BODY_MASS_KG * np.asarray(veh.centre_of_buoyancy_m)
    ) / hull_mass
    _inertial(body, hull_mass, hull_com, veh.inertia_kgm2)
    half = veh.length_m / 2
    hull_geoms = (
        ("hull_port", 0.30, 0.20, 0.109),
        ("hull_starboard", -0.30, 0.20, 0.109),
        ("hull_lower", 0.0, -0.20, 0.077),
    )
    for name, y, z, r in hull_geoms:
        ET.SubElement(
            body,
            "geom",
            name=name,
            type="capsule",
            size=f"{r}",
            fromto=_fmt((-half + r, y, z, half - r, y, z)),
            rgba="0.95 0.75 0.1 1",
            contype=str(VEHICLE_CONTYPE),
            conaffinity=str(ENVIRONMENT_CONTYPE),
        )
    ET.SubElement(
        body,
        "geom",
        name="frame",
        type="box",
        size=_fmt((0.55, 0.32, 0.03)),
        pos="0 0 0.0",
        rgba="0.3 0.3 0.3 1",
        contype=str(VEHICLE_CONTYPE),
        conaffinity=str(ENVIRONMENT_CONTYPE),
    )

    split = split_added_mass(np.asarray(veh.added_mass))
    am = ET.SubElement(body, "body", name="vehicle_added_mass", pos="0 0 0", gravcomp="1")
    _inertial(am, split.isotropic_kg, (0, 0, 0), split.rotational_kgm2)
    buoyancy_n = d.water_density_kg_m3 * veh.displaced_volume_m3 * d.gravity_m_s2
    gravcomp = 1.0 + buoyancy_n / (BUOYANCY_BODY_MASS_KG * d.gravity_m_s2)
    cob = ET.SubElement(
        body,
        "body",
        name="vehicle_buoyancy",
        pos=_fmt(veh.centre_of_buoyancy_m),
        gravcomp=f"{gravcomp:.17g}",
    )
    _inertial(cob, BUOYANCY_BODY_MASS_KG, (0, 0, 0), (1e-9, 1e-9, 1e-9))

    for t in d.thrusters:
        ET.SubElement(
            body,
            "site",
            name=f"thruster_{t.name}",
            pos=_fmt(t.position_m),
            size="0.03",
            rgba="0.2 0.2 0.9 1",
        )
    ET.SubElement(body, "site", name="arm_base", **_pose_attrs(arm_base_placement(d)), size="0.02")
    cam = camera_placement(d)
    ET.SubElement(
        body,
        "camera",
        name="camera",
        pos=_fmt(cam.translation),
        quat=_quat_wxyz(cam.rotation @ OPTICAL_TO_MUJOCO_CAMERA),
        fovy="70",
    )
    ET.SubElement(body, "site", name="camera", **_pose_attrs(cam), size="0.01")
    return body


def _arm(vehicle: ET.Element, d: UvmsDescription) -> None:
    arm = d.arm
    fraction = arm.buoyant_fraction
    base = arm_base_placement(d)
    base_body = ET.SubElement(
        vehicle, "body", name="arm_base_link", **_pose_attrs(base), gravcomp=f"{fraction:.17g}"
    )
    _inertial(base_body, arm.base_mass_kg, (0, 0, 0), (1e-3, 1e-3, 1e-3))
    ET.SubElement(
        base_body,
        "geom",
        type="cylinder",
        size="0.05 0.05",
        rgba="0.5 0.5 0.5 1",
        contype=str(ARM_CONTYPE),
        conaffinity=str(ENVIRONMENT_CONTYPE),
    )
    parent = base_body
    placement = pin.SE3.Identity()
    for i, (joint, link, row) in enumerate(zip(arm.joints, arm.links, arm.dh, strict=True)):
        body = ET.SubElement(
            parent,
            "body",
            name=f"{joint.name}_link",
            **_pose_attrs(placement),
            gravcomp=f"{fraction:.17g}",
        )
        attrs = {
            "name": joint.name,
            "type": "hinge",
            "axis": "0 0 1",
            "armature": f"{joint.armature_kgm2:.17g}",
        }
        if not joint.continuous:
            attrs.update(range=_fmt((joint.lower_rad, joint.upper_rad)), limited="true")
        else:
            attrs.update(limited="false")
        ET.SubElement(body, "joint", **attrs)
        _inertial(body, link.mass_kg, link.centre_of_mass_m, link.inertia_kgm2)
        static = dh_static(row)
        end = static[:3, 3]
        last = i == len(arm.joints) - 1
        # The last link's capsule stops at the F/T sensor; the tool body carries the rest.
        tip = tool_placements(d)[0].translation if last else end
        if np.linalg.norm(tip) > 1e-6:
            ET.SubElement(
                body,
                "geom",
                type="capsule",
                size="0.03",
                fromto=_fmt((0, 0, 0, *tip)),
                rgba="0.6 0.6 0.65 1",
                contype=str(ARM_CONTYPE),
                conaffinity=str(ENVIRONMENT_CONTYPE),
            )
        parent = body
        placement = pin.SE3(static[:3, :3].copy(), end.copy())
        if last:
            _tool(body, d, fraction)


def _tool(last_link: ET.Element, d: UvmsDescription, fraction: float) -> None:
    ft, _ = tool_placements(d)
    com = ft.actInv(pin.SE3(np.eye(3), np.asarray(d.arm.tool.centre_of_mass_m))).translation
    v_tool(last_link, d, ft, com, f"{fraction:.17g}")


def v_tool(
    parent: ET.Element, d: UvmsDescription, ft_pose: pin.SE3, com_in_ft_m: np.ndarray, gravcomp: str
) -> None:
    """The V-tool body on ``parent`` at ``ft_pose``: F/T site at its origin, ``ee`` at the tip.

    Args:
        parent: The arm's last link.
        d: The description (``arm.tool``, the V plates, ``ft_sensor_offset_m``).
        ft_pose: The F/T sensor frame in the parent body (z the tool axis).
        com_in_ft_m: The tool's centre of mass in that frame [m].
        gravcomp: The body's buoyant share of its weight (MuJoCo ``gravcomp``).
    """
    arm = d.arm
    tool = ET.SubElement(parent, "body", name="tool", **_pose_attrs(ft_pose), gravcomp=gravcomp)
    _inertial(tool, arm.tool.mass_kg, com_in_ft_m, arm.tool.inertia_kgm2)
    ET.SubElement(tool, "site", name="ft_sensor", pos="0 0 0", size="0.015", rgba="0.9 0.1 0.1 1")
    tip = (0.0, 0.0, arm.ft_sensor_offset_m)
    ET.SubElement(tool, "site", name="ee", pos=_fmt(tip), size="0.01", rgba="0 1 0 1")
    depth = arm.ft_sensor_offset_m
    length, angle, gap = arm.v_plate_length_m, arm.v_plate_angle_rad, arm.v_gap_m
    thickness = 0.004
    z_mid = depth - 0.5 * length * math.cos(angle)
    x_mid = 0.5 * gap + 0.5 * length * math.sin(angle)
    for side, sign in (("v_plate_left", 1.0), ("v_plate_right", -1.0)):
        # The plate's long axis (its z) leans outwards towards the tip: the V opens to the valve.
        rot = pin.utils.rotate("y", sign * angle)
        ET.SubElement(
            tool,
            "geom",
            name=side,
            type="box",
            size=_fmt((thickness / 2, arm.v_plate_width_m / 2, length / 2)),
            pos=_fmt((sign * x_mid, 0.0, z_mid)),
            quat=_quat_wxyz(rot),
            rgba="0.9 0.9 0.9 1",
            contype=str(ARM_CONTYPE),
            conaffinity=str(ENVIRONMENT_CONTYPE),
            friction="0.6 0.005 0.0001",
        )
    ET.SubElement(
        tool,
        "geom",
        name="tool_housing",
        type="cylinder",
        size="0.035 0.05",
        pos=_fmt((0, 0, 0.0)),
        rgba="0.2 0.2 0.2 1",
        contype=str(ARM_CONTYPE),
        conaffinity=str(ENVIRONMENT_CONTYPE),
    )


def _actuators(root: ET.Element, d: UvmsDescription) -> None:
    act = ET.SubElement(root, "actuator")
    for t in d.thrusters:
        direction = np.asarray(t.direction, dtype=float)
        direction /= np.linalg.norm(direction)
        limits = _fmt((t.min_force_n, t.max_force_n))
        ET.SubElement(
            act,
            "general",
            name=t.name,
            site=f"thruster_{t.name}",
            gear=_fmt((*direction, 0, 0, 0)),
            dyntype="filterexact",
            dynprm=f"{t.time_constant_s:.17g}",
            gainprm="1",
            biastype="none",
            ctrlrange=limits,
            ctrllimited="true",
            forcerange=limits,
            forcelimited="true",
            actlimited="true",
            actrange=limits,
        )
    for j in d.arm.joints:
        attrs = {
            "name": j.name,
            "joint": j.name,
            "kp": f"{d.arm.servo_stiffness_nm_rad:.17g}",
            "kv": f"{d.arm.servo_damping_nm_s:.17g}",
            "ctrlrange": _fmt((-j.velocity_limit_rad_s, j.velocity_limit_rad_s)),
            "ctrllimited": "true",
            "forcerange": _fmt((-j.effort_limit_nm, j.effort_limit_nm)),
            "forcelimited": "true",
        }
        if not j.continuous:
            attrs["inheritrange"] = "1"
        ET.SubElement(act, "intvelocity", **attrs)


def _sensors(root: ET.Element) -> None:
    sensor = ET.SubElement(root, "sensor")
    ET.SubElement(sensor, "force", name="ft_force", site="ft_sensor")
    ET.SubElement(sensor, "torque", name="ft_torque", site="ft_sensor")


def mjcf_element(
    description: UvmsDescription | None = None, timestep_s: float = DEFAULT_TIMESTEP_S
) -> ET.Element:
    """The UVMS MJCF as an ElementTree root, for callers that add a world around it.

    Args:
        description: The robot; the reference robot by default.
        timestep_s: Physics time step [s] (500 Hz by default).
    """
    d = description or default_description()
    if d.mounted_arm != ECA_ARM:
        # Imported here: external_arms builds on this module's vehicle.
        from robot_model.external_arms import external_mjcf_element

        return external_mjcf_element(d, timestep_s)
    root = ET.Element("mujoco", model="uvms")
    ET.SubElement(root, "compiler", angle="radian", autolimits="true")
    ET.SubElement(
        root,
        "option",
        timestep=f"{timestep_s:.17g}",
        integrator="implicitfast",
        gravity=_fmt((0, 0, -d.gravity_m_s2)),
        density="0",
        viscosity="0",
    )
    world = ET.SubElement(root, "worldbody")
    vehicle = _vehicle(world, d)
    _arm(vehicle, d)
    _actuators(root, d)
    _sensors(root)
    return root


def build_mjcf(
    description: UvmsDescription | None = None, timestep_s: float = DEFAULT_TIMESTEP_S
) -> str:
    """The UVMS MJCF as an XML string (see :func:`mjcf_element`)."""
    root = mjcf_element(description, timestep_s)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode")
