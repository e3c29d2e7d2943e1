"""Other arms from example-robot-data mounted on the GIRONA 500, in Pinocchio and in MuJoCo.

example-robot-data 6 ships URDFs and meshes only (no Python loader); :func:`example_robot_data_dir`
finds its installed ``robots`` folder from the installed distribution's file list (or an
``AMENT_PREFIX_PATH`` / ``CMAKE_PREFIX_PATH`` prefix). An arm is the URDF's chain from its base
link to its flange; everything else (grippers, fingers, world links) is dropped and, as the thesis
did with the ECA's gripper (4.5), the V-tool with the F/T sensor is mounted on the flange.

Mounting and frames: the arm's base link is the ``arm_base`` frame of the description (at the bow,
z down: the arm hangs below the vehicle like the ECA ARM 5E); ``ft_sensor`` is the flange (turned
so that z is the tool axis), ``ee`` the V-tool tip ``ft_sensor_offset_m`` further along z;
``vehicle`` and ``camera`` are those of the description. Numbers that are not in the URDF:

* the V-tool (mass, inertia, length): the description's (``ArmParams.tool``,
  ``ft_sensor_offset_m``; same tool, other arm);
* buoyancy: estimate — the arm is ballasted (foam) to the ECA ARM 5E's in-water weight
  (``ArmParams.mass_in_water_kg``, thesis 4.4: 2.75 kg) so the description's buoyancy trim still
  holds; each part's buoyancy acts at its centre of mass (uniform density, as for the ECA);
* joint servos and drive armature: estimate — those of the ECA model (``ArmParams.servo_*``,
  ``ArmJoint.armature_kgm2``); joint, velocity and effort limits: the URDF's.

The MJCF is :func:`robot_model.mjcf.mjcf_element`'s vehicle (hulls, thrusters, buoyancy, camera)
with the ECA arm replaced by this arm: the same joint placements and inertias as Pinocchio and
capsules along the links (MuJoCo cannot read the .dae meshes).
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.metadata
import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from robot_model.arm_catalogue import ECA_ARM, ExternalArm, external_arm
from robot_model.conventions import matrix_to_quat_xyzw, quat_xyzw_to_wxyz, rpy_to_matrix
from robot_model.description import ArmJoint, UvmsDescription, default_description
from robot_model.errors import RobotModelError
from robot_model.mjcf import (
    ARM_CONTYPE,
    DEFAULT_TIMESTEP_S,
    ENVIRONMENT_CONTYPE,
    build_mjcf,
    mjcf_element,
    v_tool,
)
from robot_model.pinocchio_model import (
    UvmsModel,
    arm_base_placement,
    camera_placement,
    tool_placements,
)

LINK_RADIUS_M = 0.04
"""Radius of the capsules along the links in the MJCF (geometry only: no mass)."""
_DISTRIBUTION = "example-robot-data"
_SHARE = ("share", "example-robot-data")


@functools.cache
def example_robot_data_dir() -> Path:
    """The installed example-robot-data ``robots`` folder.

    Found from the installed distribution's files (the cmeel wheel installs under
    ``cmeel.prefix/share/example-robot-data``), else under the prefixes of ``AMENT_PREFIX_PATH``
    and ``CMAKE_PREFIX_PATH``.

    Raises:
        RobotModelError: example-robot-data is not installed.
    """
    candidates = []
    try:
        dist = importlib.metadata.distribution(_DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError:
        dist = None
    for file in (dist.files or []) if dist else []:
        if file.parts[-3:] == (*_SHARE, "package.xml"):
            candidates.append(Path(str(dist.locate_file(file))).parent / "robots")
    for variable in ("AMENT_PREFIX_PATH", "CMAKE_PREFIX_PATH"):
        for prefix in filter(None, os.environ.get(variable, "").split(os.pathsep)):
            candidates.append(Path(prefix).joinpath(*_SHARE, "robots"))
    for folder in candidates:
        if folder.is_dir():
            return folder
    raise RobotModelError(
        f"{_DISTRIBUTION} not found (looked in {[str(c) for c in candidates]}); install it "
        f"with `pip install {_DISTRIBUTION}`"
    )


def _chain_urdf(arm: ExternalArm) -> str:
    """The URDF cut to the chain from the base link to the flange, links with inertials only."""
    path = example_robot_data_dir() / arm.urdf
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as error:
        raise RobotModelError(f"arm {arm.name!r}: cannot read {path}: {error}") from None
    links = {link.get("name"): link for link in root.findall("link")}
    joint_to = {joint.find("child").get("link"): joint for joint in root.findall("joint")}
    for link in (arm.base_link, arm.flange_link):
        if link not in links:
            raise RobotModelError(
                f"arm {arm.name!r}: no link {link!r} in {path}; links: {', '.join(sorted(links))}"
            )
    chain = [arm.flange_link]
    while chain[-1] != arm.base_link:
        if chain[-1] not in joint_to:
            raise RobotModelError(
                f"arm {arm.name!r}: {arm.flange_link!r} is not below {arm.base_link!r} in {path}"
            )
        chain.append(joint_to[chain[-1]].find("parent").get("link"))
    robot = ET.Element("robot", name=arm.name)
    for name in reversed(chain):
        link = ET.SubElement(robot, "link", name=name)
        inertial = links[name].find("inertial")
        if inertial is not None:
            link.append(inertial)
    for name in reversed(chain[:-1]):
        robot.append(joint_to[name])
    return ET.tostring(robot, encoding="unicode")


def _axis(model: pin.Model, joint_id: int) -> tuple[str, bool]:
    """The revolute joint's axis ("x", "y" or "z") and whether it is unbounded."""
    kind = model.joints[joint_id].shortname().removeprefix("JointModel")
    if kind not in {f"{p}{a}" for p in ("R", "RUB") for a in "XYZ"}:
        raise RobotModelError(
            f"joint {model.names[joint_id]!r}: type {kind!r} is not a revolute joint about x, y "
            "or z; only such arms can be mounted"
        )
    return kind[-1].lower(), kind.startswith("RUB")


@dataclasses.dataclass(frozen=True)
class _MountedArm:
    """The arm's fixed-base chain model and what mounting it needs."""

    model: pin.Model
    joints: tuple[ArmJoint, ...]
    axes: tuple[str, ...]
    flange_joint: int
    ft_placement: pin.SE3
    """ft_sensor (the turned flange) in the last joint's frame."""
    tool_com_m: np.ndarray
    """V-tool centre of mass in the ft_sensor frame."""
    buoyant_fraction: float


def _mounted_arm(arm: ExternalArm, description: UvmsDescription) -> _MountedArm:
    model = pin.buildModelFromXML(_chain_urdf(arm))
    joints, axes = [], []
    for j in range(1, model.njoints):
        axis, unbounded = _axis(model, j)
        joint = model.joints[j]
        lower, upper = (
            (-math.pi, math.pi)
            if unbounded
            else (model.lowerPositionLimit[joint.idx_q], model.upperPositionLimit[joint.idx_q])
        )
        joints.append(
            ArmJoint(
                model.names[j],
                float(lower),
                float(upper),
                continuous=unbounded,
                velocity_limit_rad_s=float(model.velocityLimit[joint.idx_v]),
                effort_limit_nm=float(model.effortLimit[joint.idx_v]),
            )
        )
        axes.append(axis)
    flange = model.frames[model.getFrameId(arm.flange_link)]
    ft = flange.placement * pin.SE3(rpy_to_matrix(*arm.flange_rpy_rad), np.zeros(3))
    eca_ft, _ = tool_placements(description)
    tool = description.arm.tool
    tool_com = eca_ft.actInv(pin.SE3(np.eye(3), np.asarray(tool.centre_of_mass_m))).translation
    mass_air = sum(i.mass for i in model.inertias) + tool.mass_kg
    fraction = 1.0 - description.arm.mass_in_water_kg / mass_air
    if fraction < 0:
        raise RobotModelError(
            f"arm {arm.name!r}: {mass_air:.2f} kg in air is lighter than the in-water weight "
            f"{description.arm.mass_in_water_kg} kg it should be ballasted to"
        )
    return _MountedArm(
        model, tuple(joints), tuple(axes), flange.parentJoint, ft, tool_com, fraction
    )


def _point_masses(model: pin.Model, fraction: float) -> pin.Model:
    """A copy whose bodies are point masses ``fraction`` × m at each body's centre of mass."""
    twin = model.copy()
    for j, inertia in enumerate(model.inertias):
        twin.inertias[j] = pin.Inertia(fraction * inertia.mass, inertia.lever, np.zeros((3, 3)))
    return twin


def _vehicle_models(description: UvmsDescription) -> tuple[pin.Model, pin.Model]:
    """Free-flyer vehicle (and its buoyancy twin) with the frames vehicle, arm_base, camera."""
    veh = description.vehicle
    rho = description.water_density_kg_m3
    bodies = (
        pin.Inertia(
            veh.mass_kg, np.asarray(veh.centre_of_gravity_m), np.diag(np.asarray(veh.inertia_kgm2))
        ),
        pin.Inertia(
            rho * veh.displaced_volume_m3, np.asarray(veh.centre_of_buoyancy_m), np.zeros((3, 3))
        ),
    )
    models = []
    for body in bodies:
        m = pin.Model()
        m.gravity = pin.Motion(np.array([0.0, 0.0, -description.gravity_m_s2, 0, 0, 0]))
        vid = m.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "vehicle")
        m.appendBodyToJoint(vid, body, pin.SE3.Identity())
        for name, pose in (
            ("vehicle", pin.SE3.Identity()),
            ("arm_base", arm_base_placement(description)),
            ("camera", camera_placement(description)),
        ):
            m.addFrame(pin.Frame(name, vid, pose, pin.FrameType.OP_FRAME))
        models.append(m)
    return models[0], models[1]


def external_models(
    description: UvmsDescription,
) -> tuple[pin.Model, pin.Model, tuple[ArmJoint, ...]]:
    """The vehicle carrying ``description.mounted_arm`` (an example-robot-data arm).

    Returns the Pinocchio model, its buoyancy twin and the arm's joints, for :class:`UvmsModel`.
    """
    mounted = _mounted_arm(external_arm(description.mounted_arm), description)
    tool = description.arm.tool
    tool_inertia = pin.Inertia(tool.mass_kg, mounted.tool_com_m, np.diag(tool.inertia_kgm2))
    tool_buoyancy = pin.Inertia(
        mounted.buoyant_fraction * tool.mass_kg, mounted.tool_com_m, np.zeros((3, 3))
    )
    ee_in_ft = pin.SE3(np.eye(3), np.array([0.0, 0.0, description.arm.ft_sensor_offset_m]))
    arm_models = (mounted.model, _point_masses(mounted.model, mounted.buoyant_fraction))
    built = []
    for vehicle, arm_model, tool_body in zip(
        _vehicle_models(description), arm_models, (tool_inertia, tool_buoyancy), strict=True
    ):
        m = pin.appendModel(vehicle, arm_model, vehicle.getFrameId("arm_base"), pin.SE3.Identity())
        offset = m.njoints - arm_model.njoints  # arm joint j is joint j + offset
        last = mounted.flange_joint + offset
        m.appendBodyToJoint(last, tool_body, mounted.ft_placement)
        for name, pose in (
            ("ft_sensor", mounted.ft_placement),
            ("ee", mounted.ft_placement * ee_in_ft),
        ):
            m.addFrame(pin.Frame(name, last, pose, pin.FrameType.OP_FRAME))
        for joint in mounted.joints:
            m.armature[m.joints[m.getJointId(joint.name)].idx_v] = joint.armature_kgm2
        m.name = f"uvms_{description.mounted_arm}"
        built.append(m)
    return built[0], built[1], mounted.joints


def mounted_arm_joints(description: UvmsDescription) -> tuple[ArmJoint, ...]:
    """The joints (names, limits) of the arm on the vehicle, in chain order."""
    if description.mounted_arm == ECA_ARM:
        return tuple(description.arm.joints)
    return _external_joints(description.mounted_arm)


@functools.cache
def _external_joints(name: str) -> tuple[ArmJoint, ...]:
    return _mounted_arm(external_arm(name), default_description()).joints


def build_uvms(arm: str = ECA_ARM, description: UvmsDescription | None = None) -> UvmsModel:
    """The Pinocchio model of the vehicle carrying the named arm (see :func:`arm_names`).

    Args:
        arm: ``"eca_5e_micro"`` (the description's arm) or an example-robot-data arm.
        description: Vehicle, thrusters and water (and the ECA arm); the reference by default.
    """
    description = description or default_description()
    return UvmsModel(dataclasses.replace(description, mounted_arm=arm))


def _fmt(values: Sequence[float]) -> str:
    return " ".join(f"{float(v):.17g}" for v in values)


def _pose_attrs(pose: pin.SE3) -> dict[str, str]:
    quat = quat_xyzw_to_wxyz(matrix_to_quat_xyzw(pose.rotation))
    return {"pos": _fmt(pose.translation), "quat": _fmt(quat)}


def _inertial(body: ET.Element, inertia: pin.Inertia) -> None:
    i = inertia.inertia
    ET.SubElement(
        body,
        "inertial",
        pos=_fmt(inertia.lever),
        mass=f"{inertia.mass:.17g}",
        fullinertia=_fmt((i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2])),
    )


def _capsule(body: ET.Element, end: np.ndarray) -> None:
    if np.linalg.norm(end) > 1e-6:
        ET.SubElement(
            body,
            "geom",
            type="capsule",
            size=f"{LINK_RADIUS_M}",
            fromto=_fmt((0, 0, 0, *end)),
            rgba="0.6 0.6 0.65 1",
            contype=str(ARM_CONTYPE),
            conaffinity=str(ENVIRONMENT_CONTYPE),
        )


def _remove_eca_arm(root: ET.Element, description: UvmsDescription) -> ET.Element:
    """Strip the ECA arm (bodies and servos) from the MJCF; return the vehicle body."""
    vehicle = root.find("./worldbody/body[@name='vehicle']")
    vehicle.remove(vehicle.find("./body[@name='arm_base_link']"))
    actuators = root.find("actuator")
    for servo in actuators.findall("intvelocity"):
        if servo.get("joint") in description.arm.joint_names:
            actuators.remove(servo)
    return vehicle


def external_mjcf_element(description: UvmsDescription, timestep_s: float) -> ET.Element:
    """The MJCF root of the vehicle carrying ``description.mounted_arm`` (example-robot-data).

    :func:`robot_model.mjcf.mjcf_element`'s vehicle with the ECA arm replaced by this one.
    """
    arm = external_arm(description.mounted_arm)
    mounted = _mounted_arm(arm, description)
    model = mounted.model
    root = mjcf_element(dataclasses.replace(description, mounted_arm=ECA_ARM), timestep_s)
    root.set("model", f"uvms_{arm.name}")
    vehicle = _remove_eca_arm(root, description)
    gravcomp = f"{mounted.buoyant_fraction:.17g}"
    base = ET.SubElement(
        vehicle,
        "body",
        name=arm.base_link,
        **_pose_attrs(arm_base_placement(description)),
        gravcomp=gravcomp,
    )
    _inertial(base, model.inertias[0])
    bodies = [base]
    for j, (joint, axis) in enumerate(zip(mounted.joints, mounted.axes, strict=True), start=1):
        body = ET.SubElement(
            bodies[model.parents[j]],
            "body",
            name=f"{joint.name}_link",
            **_pose_attrs(model.jointPlacements[j]),
            gravcomp=gravcomp,
        )
        attrs = {
            "name": joint.name,
            "type": "hinge",
            "axis": {"x": "1 0 0", "y": "0 1 0", "z": "0 0 1"}[axis],
            "armature": f"{joint.armature_kgm2:.17g}",
            "limited": "false" if joint.continuous else "true",
        }
        if not joint.continuous:
            attrs["range"] = _fmt((joint.lower_rad, joint.upper_rad))
        ET.SubElement(body, "joint", **attrs)
        _inertial(body, model.inertias[j])
        bodies.append(body)
    for j in range(1, model.njoints):
        _capsule(bodies[model.parents[j]], model.jointPlacements[j].translation)
    _capsule(bodies[mounted.flange_joint], mounted.ft_placement.translation)
    v_tool(
        bodies[mounted.flange_joint],
        description,
        mounted.ft_placement,
        mounted.tool_com_m,
        gravcomp,
    )
    actuators = root.find("actuator")
    for joint in mounted.joints:
        servo = {
            "name": joint.name,
            "joint": joint.name,
            "kp": f"{description.arm.servo_stiffness_nm_rad:.17g}",
            "kv": f"{description.arm.servo_damping_nm_s:.17g}",
            "ctrlrange": _fmt((-joint.velocity_limit_rad_s, joint.velocity_limit_rad_s)),
            "forcerange": _fmt((-joint.effort_limit_nm, joint.effort_limit_nm)),
        }
        if not joint.continuous:
            servo["inheritrange"] = "1"
        ET.SubElement(actuators, "intvelocity", **servo)
    return root


def build_uvms_mjcf(
    arm: str = ECA_ARM,
    description: UvmsDescription | None = None,
    timestep_s: float = DEFAULT_TIMESTEP_S,
) -> str:
    """The MJCF (XML string) of the vehicle carrying the named arm (see :func:`arm_names`).

    Args:
        arm: ``"eca_5e_micro"`` (:func:`robot_model.mjcf.build_mjcf`) or an example-robot-data arm.
        description: Vehicle, thrusters and water (and the ECA arm); the reference by default.
        timestep_s: Physics time step [s].
    """
    description = description or default_description()
    return build_mjcf(dataclasses.replace(description, mounted_arm=arm), timestep_s)
