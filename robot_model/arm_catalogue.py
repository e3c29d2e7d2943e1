"""The arms that can be mounted on the GIRONA 500: the ECA ARM 5E Micro and example-robot-data arms.

A table of names only (no Pinocchio, no files read), so that a scenario's ``[robot] arm`` can be
validated without building a model; :mod:`robot_model.external_arms` builds them.
"""

from __future__ import annotations

import dataclasses
import math

from robot_model.errors import unknown_name

ECA_ARM = "eca_5e_micro"
"""Name of the reference arm (the ECA ARM 5E Micro of the description)."""


@dataclasses.dataclass(frozen=True)
class ExternalArm:
    """An arm of example-robot-data: where its URDF is and which chain of it is the arm.

    Attributes:
        name: The arm's name here.
        urdf: URDF path inside example-robot-data's ``robots`` folder.
        base_link: URDF link mounted on ``arm_base``.
        flange_link: URDF link carrying the tool.
        flange_rpy_rad: Rotation of the tool mount in the flange link (roll, pitch, yaw) so that
            the tool axis is z.
        source: Where the numbers come from.
    """

    name: str
    urdf: str
    base_link: str
    flange_link: str
    flange_rpy_rad: tuple[float, float, float]
    source: str


def _arm(name: str, urdf: str, base: str, flange: str, what: str, rpy=(0.0, 0.0, 0.0)):
    source = f"example-robot-data 6, robots/{urdf}: {what}"
    return ExternalArm(name, urdf, base, flange, rpy, source)


EXTERNAL_ARMS = {
    arm.name: arm
    for arm in (
        _arm("ur3", "ur_description/urdf/ur3_robot.urdf", "base_link", "tool0", "UR3, 6 DOF"),
        _arm("ur5", "ur_description/urdf/ur5_robot.urdf", "base_link", "tool0", "UR5, 6 DOF"),
        _arm("ur10", "ur_description/urdf/ur10_robot.urdf", "base_link", "tool0", "UR10, 6 DOF"),
        _arm(
            "panda",
            "panda_description/urdf/panda.urdf",
            "panda_link0",
            "panda_link8",
            "Franka Panda arm without hand and fingers, 7 DOF",
        ),
        _arm(
            "z1",
            "z1_description/urdf/z1.urdf",
            "link00",
            "link06",
            "Unitree Z1 without gripper, 6 DOF; the flange axis is link06's x (joint6 rolls "
            "about x), so the tool mount is turned by pitch +90°",
            (0.0, math.pi / 2, 0.0),
        ),
        _arm("xarm7", "xarm_description/urdf/xarm7.urdf", "link_base", "link_eef", "xArm7, 7 DOF"),
        _arm(
            "kinova",
            "kinova_description/robots/kinova.urdf",
            "j2s6s200_link_base",
            "j2s6s200_link_6",
            "Kinova Jaco2 j2s6s200 without fingers, 6 DOF (three continuous joints)",
        ),
    )
}
"""The example-robot-data arms that can be mounted on the vehicle, by name."""


def arm_names() -> tuple[str, ...]:
    """Every arm that can be mounted: the ECA ARM 5E Micro and the example-robot-data arms."""
    return (ECA_ARM, *sorted(EXTERNAL_ARMS))


def external_arm(name: str) -> ExternalArm:
    """The example-robot-data arm of that name; unknown names list the available ones."""
    try:
        return EXTERNAL_ARMS[name]
    except KeyError:
        raise unknown_name("arm", name, arm_names()) from None
