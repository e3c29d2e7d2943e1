"""The one description of the I-AUV: GIRONA 500 vehicle + ECA ARM 5E Micro + passive V-tool.

Everything the Pinocchio model, the MJCF and the CasADi graph are built from lives here, each
number with its source (see :mod:`robot_model.sourcing`). Frames: the body frame is FLU (x forward,
y left, z up) with its origin at the vehicle's centre of gravity; the world frame is z up. Figures
published in NED/FRD (the Stonefish/COLA2 description of GIRONA 500) are converted with
:mod:`robot_model.conventions`. Angles are radians.

Use :func:`default_description` for the reference robot and :func:`dataclasses.replace` to vary it.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from robot_model import hull_estimates as hulls
from robot_model.arm_catalogue import ECA_ARM, arm_names
from robot_model.conventions import ned_to_flu_vector
from robot_model.errors import RobotModelError, unknown_name
from robot_model.sourcing import sourced

Vec3 = tuple[float, float, float]
Vec6 = tuple[float, float, float, float, float, float]

_STONEFISH = "public Stonefish/COLA2 GIRONA 500 description (NED), converted to FLU"
_THRUST_ESTIMATE = (
    "estimate: bollard thrust of a small 0.18 m-propeller thruster, T = K_T ρ n² D⁴ with "
    "K_T ≈ 0.48 (Stonefish GIRONA 500 thruster coefficient), ρ = 1025 kg/m³, D = 0.18 m and "
    "n ≈ 14 rev/s gives ≈ 100 N; symmetric limits assumed"
)


@dataclasses.dataclass(frozen=True)
class Thruster:
    """A thruster: mounting point, positive-thrust direction (both body FLU) and limits."""

    name: str
    position_m: Vec3
    direction: Vec3
    max_force_n: float = sourced(100.0, _THRUST_ESTIMATE)
    min_force_n: float = sourced(-100.0, _THRUST_ESTIMATE)
    time_constant_s: float = sourced(
        0.15, "estimate: first-order response of a small brushless thruster, 0.1–0.2 s"
    )


def _thruster(name: str, position_ned: Vec3, direction_ned: Vec3) -> Thruster:
    return Thruster(
        name=name,
        position_m=tuple(float(c) for c in ned_to_flu_vector(position_ned)),  # type: ignore[arg-type]
        direction=tuple(float(c) for c in ned_to_flu_vector(direction_ned)),  # type: ignore[arg-type]
    )


def girona500_thrusters() -> tuple[Thruster, ...]:
    """The five thrusters of GIRONA 500 (positions and axes from the Stonefish/COLA2 description).

    Order: surge port, surge starboard, heave bow, heave stern, sway. Positions are in NED in that
    description ((x −0.33, y ∓0.26), bow x +0.53 and stern x −0.58 at z −0.31, sway near
    (−0.06, 0.03)); the thrust axes are the x axes of the published mounting rotations: surge
    thrusters push forward, heave thrusters down, the sway thruster to port.
    """
    return (
        _thruster("surge_port", (-0.3297, -0.2587, -0.021), (1.0, 0.0, 0.0)),
        _thruster("surge_starboard", (-0.3297, 0.2587, -0.021), (1.0, 0.0, 0.0)),
        _thruster("heave_bow", (0.5347, 0.0, -0.3137), (0.0, 0.0, 1.0)),
        _thruster("heave_stern", (-0.5827, 0.0, -0.3137), (0.0, 0.0, 1.0)),
        _thruster("sway", (-0.0627, 0.0307, -0.021), (0.0, -1.0, 0.0)),
    )


def girona500_eight_thrusters() -> tuple[Thruster, ...]:
    """An eight-thruster GIRONA 500 that actuates all six DOFs (roll and pitch included).

    The GIRONA 500 takes 3 to 8 thrusters (Ribas et al., "GIRONA 500 AUV: from survey to
    intervention", IEEE/ASME Trans. Mechatronics 17(1), 2012); the eight-thruster placement is
    not published, so it is an estimate built from the five-thruster layout: the two surge
    thrusters as they are; each heave thruster split into a port and a starboard one at the surge
    thrusters' ±0.26 m (the hull spacing), which adds a roll moment; a second sway thruster at the
    bow, 0.45 m ahead of the origin at the sway thruster's height, which adds a sway/yaw pair.
    Same thruster model (limits, lag) as the five.
    """
    surge_port, surge_starboard, _, _, sway = girona500_thrusters()
    heave = [
        _thruster(f"heave_{end}_{side}", (x, y, -0.3137), (0.0, 0.0, 1.0))
        for end, x in (("bow", 0.5347), ("stern", -0.5827))
        for side, y in (("port", -0.2587), ("starboard", 0.2587))
    ]
    sway_bow = _thruster("sway_bow", (0.45, 0.0307, -0.021), (0.0, -1.0, 0.0))
    return (surge_port, surge_starboard, *heave, sway, sway_bow)


THRUSTER_LAYOUTS = {"girona500_5": girona500_thrusters, "girona500_8": girona500_eight_thrusters}
"""Thruster layouts by name (the reference is ``girona500_5``)."""


def thruster_layout(name: str) -> tuple[Thruster, ...]:
    """The thrusters of a named layout; unknown names list the valid ones."""
    try:
        return THRUSTER_LAYOUTS[name]()
    except KeyError:
        raise unknown_name("thruster layout", name, THRUSTER_LAYOUTS) from None


@dataclasses.dataclass(frozen=True)
class VehicleParams:
    """Rigid body, buoyancy and hydrodynamic coefficients of the vehicle (body FLU, SI units).

    Hydrodynamic coefficients are positive numbers; the model applies them with the signs of
    Fossen's equations (added mass M_A = diag(added_mass), damping D(ν) = diag(linear) +
    diag(quadratic)·|ν|).
    """

    mass_kg: float = sourced(hulls.VEHICLE_MASS_KG, "thesis 4.3: about 140 kg")
    length_m: float = sourced(1.5, "thesis 4.3: 1.5 m long")
    width_m: float = sourced(1.0, "thesis 4.3: 1.0 m wide")
    height_m: float = sourced(1.0, "thesis 4.3: 1.0 m high")
    centre_of_gravity_m: Vec3 = sourced(
        hulls.centre_of_gravity_m(), "convention: the body origin is the centre of gravity"
    )
    inertia_kgm2: Vec3 = sourced(
        hulls.rotational_inertia_kgm2(),
        "estimate: three-hull layout of robot_model.hull_estimates (thesis 4.3)",
    )
    displaced_volume_m3: float = sourced(
        hulls.displaced_volume_m3(),
        "estimate: vehicle + arm neutrally buoyant (thesis 4.3: 140 kg; 4.4: arm 2.75 kg in water)",
    )
    centre_of_buoyancy_m: Vec3 = sourced(
        (0.0188, 0.0, hulls.centre_of_buoyancy_z_m()),
        "estimate: z from the three-hull layout (upper hulls buoyant, lower heavy, thesis 4.3); "
        "x trimmed so that the arm's in-water weight leaves the vehicle level at the arm's "
        "working posture q = (0°, 40°, 50°, 0°) (checked in tests/robot_model)",
    )
    added_mass: Vec6 = sourced(
        hulls.added_mass(), "estimate: strip theory on the three-hull layout (hull_estimates)"
    )
    linear_damping: Vec6 = sourced(
        hulls.linear_damping(), "estimate: quadratic damping force at 0.3 m/s (hull_estimates)"
    )
    quadratic_damping: Vec6 = sourced(
        hulls.quadratic_damping(), "estimate: ½ ρ C_D A on projected areas (hull_estimates)"
    )


@dataclasses.dataclass(frozen=True)
class DHRow:
    """One row (θ offset, d, a, α) of the standard Denavit–Hartenberg table, T = Rz Tz Tx Rx."""

    theta_offset_rad: float
    d_m: float
    a_m: float
    alpha_rad: float


_DH_SOURCE = "thesis 4.4.4, Table 4.1"


@dataclasses.dataclass(frozen=True)
class ArmJoint:
    """A revolute arm joint: limits (``continuous`` joints have no position limit)."""

    name: str
    lower_rad: float
    upper_rad: float
    continuous: bool = False
    velocity_limit_rad_s: float = sourced(
        0.35,
        "estimate: the ECA ARM 5E Micro moves its joints by electric linear actuators "
        "(thesis 4.4.1); a 90° stroke in about 4.5 s",
    )
    effort_limit_nm: float = sourced(
        60.0, "estimate: lifting capacity 10 kg (thesis 4.4) at ~0.6 m reach"
    )
    armature_kgm2: float = sourced(
        0.1,
        "estimate: reflected inertia of a geared brushless drive, rotor ~1e-5 kg m² times a "
        "gear ratio of ~100 squared",
    )


@dataclasses.dataclass(frozen=True)
class ArmLink:
    """Inertial data of the body that moves with a joint, in that joint's frame."""

    mass_kg: float
    centre_of_mass_m: Vec3
    inertia_kgm2: Vec3


_ARM_MASS = (
    "estimate: the 10 kg in air of thesis 4.4 split over base cylinder 2.0 kg, slew 1.5 kg, "
    "upper arm 2.5 kg, elbow 1.5 kg, forearm 1.7 kg, tool (F/T sensor, camera, V) 0.8 kg; "
    "slender-rod inertias"
)


def _rod(mass: float, com: Vec3, length: float, axis: int) -> ArmLink:
    inertia = [mass * length**2 / 12.0] * 3
    inertia[axis] = 0.5 * mass * 0.04**2
    return ArmLink(mass, com, tuple(inertia))  # type: ignore[arg-type]


@dataclasses.dataclass(frozen=True)
class ArmParams:
    """ECA ARM 5E Micro with the passive V-shaped end-effector (thesis 4.4, 4.5)."""

    dh: tuple[DHRow, ...] = sourced(
        (
            DHRow(0.0, 0.0, 0.108, -math.pi / 2),
            DHRow(0.0, 0.0, 0.264, 0.0),
            DHRow(0.0, 0.0, 0.100, math.pi / 2),
            DHRow(0.0, 0.308, 0.0, 0.0),
        ),
        _DH_SOURCE + ": a1 = 0.108, a2 = 0.264, a3 = 0.100, d4 = 0.308 m",
    )
    joints: tuple[ArmJoint, ...] = sourced(
        (
            ArmJoint("slew", math.radians(-30.0), math.radians(90.0)),
            ArmJoint("elevation", math.radians(0.0), math.radians(90.0)),
            ArmJoint("elbow", math.radians(-60.0), math.radians(70.0)),
            ArmJoint(
                "wrist",
                -math.pi,
                math.pi,
                continuous=True,
                velocity_limit_rad_s=1.0,
                effort_limit_nm=10.0,
            ),
        ),
        "thesis 4.4.1: slew 120°, elevation 90°, elbow 130°, wrist continuous; the placement of "
        "each range is an estimate: slew mostly to starboard (thesis 5.8: the valve can only be "
        "operated from the right side), elevation from level to vertical, elbow up to the "
        "stretched pose on the branch the geometric IK (4.24) returns",
    )
    links: tuple[ArmLink, ...] = sourced(
        (
            _rod(1.5, (0.054, 0.0, 0.0), 0.108, 0),
            _rod(2.5, (0.132, 0.0, 0.0), 0.264, 0),
            _rod(1.5, (0.05, 0.0, 0.0), 0.100, 0),
            _rod(1.7, (0.0, 0.0, 0.12), 0.24, 2),
        ),
        _ARM_MASS,
    )
    base_mass_kg: float = sourced(2.0, _ARM_MASS)
    tool: ArmLink = sourced(
        ArmLink(0.8, (0.0, 0.0, 0.25), (0.002, 0.002, 0.001)),
        _ARM_MASS + " (tool in joint-4 frame)",
    )
    mass_in_water_kg: float = sourced(hulls.ARM_MASS_IN_WATER_KG, "thesis 4.4: 2.75 kg in water")
    base_position_m: Vec3 = sourced(
        (0.75, 0.0, -0.25),
        "estimate: mounted at the front of the vehicle (thesis 4.3.1), at the bow below the "
        "camera, level with the lower hull",
    )
    base_rpy_rad: Vec3 = sourced(
        (math.pi, 0.0, 0.0),
        "convention: DH frame 0 is FRD (z0 down along the slew axis, x0 forward), as in COLA2",
    )
    ft_sensor_offset_m: float = sourced(
        0.18,
        "estimate: the ATI Mini45 F/T sensor sits behind the in-hand camera and the V-tool "
        "(thesis 4.5, Fig. 4.35); distance along the forearm axis from the wrist",
    )
    servo_stiffness_nm_rad: float = sourced(
        500.0,
        "estimate: the arm is velocity-controlled (thesis 4.4.7) and non-backdrivable (lead-screw "
        "linear actuators, 4.4.1); modelled as an integrated-velocity servo whose reference "
        "integrates the velocity command, tracked with this stiffness (0.6° sag under 5 N m)",
    )
    servo_damping_nm_s: float = sourced(
        30.0, "estimate: damping of the joint servo, ≈ critically damped for the forearm"
    )
    v_plate_angle_rad: float = sourced(
        math.radians(30.0), "estimate: V-shape of the passive end-effector (thesis 4.5.1)"
    )
    v_plate_length_m: float = sourced(0.08, "estimate: V-tool plate length (thesis 4.5.1)")
    v_plate_width_m: float = sourced(
        0.14, "estimate: wider than the 0.11 m valve handle (thesis 5.1)"
    )
    v_gap_m: float = sourced(
        0.014, "estimate: the V closes to just over the 0.01 m handle thickness (thesis 5.1)"
    )

    def __post_init__(self) -> None:
        n = len(self.dh)
        if not (len(self.joints) == len(self.links) == n):
            raise RobotModelError(
                f"arm description: {n} DH rows but {len(self.joints)} joints and "
                f"{len(self.links)} links; they must match"
            )
        for joint in self.joints:
            if not joint.continuous and not joint.lower_rad < joint.upper_rad:
                raise RobotModelError(
                    f"arm joint {joint.name!r}: lower limit {joint.lower_rad} must be below "
                    f"upper limit {joint.upper_rad}"
                )

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the arm joints in chain order."""
        return tuple(j.name for j in self.joints)

    @property
    def mass_kg(self) -> float:
        """Mass in air of the whole arm: base, links and tool [kg]."""
        return self.base_mass_kg + sum(link.mass_kg for link in self.links) + self.tool.mass_kg

    @property
    def buoyant_fraction(self) -> float:
        """Share of each arm part's weight its buoyancy carries (estimate: uniform density).

        From thesis 4.4: 10 kg in air, 2.75 kg in water; each part's buoyancy acts at its centre
        of mass.
        """
        return (self.mass_kg - self.mass_in_water_kg) / self.mass_kg


@dataclasses.dataclass(frozen=True)
class UvmsDescription:
    """The whole robot: vehicle, thrusters, arm, sensors and the water it moves in."""

    vehicle: VehicleParams = dataclasses.field(default_factory=VehicleParams)
    thrusters: tuple[Thruster, ...] = sourced(girona500_thrusters(), _STONEFISH)
    arm: ArmParams = dataclasses.field(default_factory=ArmParams)
    camera_position_m: Vec3 = sourced(
        (0.65, 0.0, 0.15),
        "estimate: the vehicle's forward-looking camera at the bow, above the arm (thesis 4.3.1)",
    )
    camera_rpy_rad: Vec3 = sourced(
        (-math.pi / 2, 0.0, -math.pi / 2),
        "convention: optical frame (z forward along body x, x to starboard, y down)",
    )
    water_density_kg_m3: float = sourced(hulls.WATER_DENSITY_KG_M3, "sea water, 1025 kg/m³")
    gravity_m_s2: float = sourced(9.81, "standard gravity")
    mounted_arm: str = ECA_ARM
    """The arm on the vehicle (:func:`robot_model.arm_catalogue.arm_names`): the ECA ARM 5E Micro
    of ``arm``, or an example-robot-data arm that carries ``arm``'s V-tool, servos and in-water
    weight (:mod:`robot_model.external_arms`)."""

    def __post_init__(self) -> None:
        _check_finite(self)
        if self.mounted_arm not in arm_names():
            raise unknown_name("arm", self.mounted_arm, arm_names())
        names = [t.name for t in self.thrusters]
        if len(set(names)) != len(names):
            raise RobotModelError(f"thruster names must be unique, got {names}")
        for t in self.thrusters:
            if np.linalg.norm(t.direction) < 1e-9:
                raise RobotModelError(f"thruster {t.name!r}: direction must be non-zero")
            if not t.min_force_n < t.max_force_n:
                raise RobotModelError(
                    f"thruster {t.name!r}: min_force_n {t.min_force_n} must be below "
                    f"max_force_n {t.max_force_n}"
                )
            if t.time_constant_s <= 0:
                raise RobotModelError(f"thruster {t.name!r}: time_constant_s must be positive")
        if self.vehicle.mass_kg <= 0 or self.vehicle.displaced_volume_m3 <= 0:
            raise RobotModelError("vehicle mass_kg and displaced_volume_m3 must be positive")
        for key in ("added_mass", "linear_damping", "quadratic_damping", "inertia_kgm2"):
            values = getattr(self.vehicle, key)
            if any(v < 0 for v in values):
                raise RobotModelError(f"vehicle.{key} must be non-negative, got {values}")

    @property
    def thruster_names(self) -> tuple[str, ...]:
        """Thruster names in allocation order."""
        return tuple(t.name for t in self.thrusters)


def _check_finite(obj: object, path: str = "") -> None:
    """Reject NaN/Inf anywhere in a description, naming the field."""
    if dataclasses.is_dataclass(obj):
        for f in dataclasses.fields(obj):
            _check_finite(getattr(obj, f.name), f"{path}{f.name}.")
    elif isinstance(obj, tuple):
        for i, item in enumerate(obj):
            _check_finite(item, f"{path[:-1]}[{i}].")
    elif isinstance(obj, float | int) and not isinstance(obj, bool):
        if not math.isfinite(obj):
            raise RobotModelError(f"description field {path[:-1]!r} must be finite, got {obj}")


def robot_description(arm: str = ECA_ARM, thrusters: str = "girona500_5") -> UvmsDescription:
    """The reference vehicle with a named arm (:func:`arm_names`) and thruster layout."""
    return UvmsDescription(thrusters=thruster_layout(thrusters), mounted_arm=arm)


def default_description() -> UvmsDescription:
    """The reference I-AUV: GIRONA 500 with the ECA ARM 5E Micro and the passive V-tool."""
    return UvmsDescription()
