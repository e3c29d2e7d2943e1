"""The MuJoCo valve-panel world: the CIRS tank, the sub-sea panel and its T-valves (thesis 5.1).

The world is built around the robot MJCF of :func:`robot_model.mjcf_element` (built from the
*plant's* description, see :mod:`scenarios.plant`):

* World frame: z up, origin at the centre of the water surface of the 16 × 8 × 5 m tank (thesis
  5.1), x east, y north; the floor is at z = −5 m. Walls and floor are boxes.
* The panel (0.8 × 0.5 m, 0.02 m thick) hangs on one wall, its back face on the wall; its frame
  (thesis 5.1, :mod:`robot_model.task_frames`) has its origin at the centre of the front face, z
  the outward normal, y up, x horizontal.
* Up to four T-valves (thesis 5.1: 0.11 × 0.10 m, 0.01 m thick). Each handle is a flat T in the
  plane of its axis: a 0.02 m wide stem rising 0.03 m from the panel and a 0.11 m long, 0.07 m
  deep crossbar on top (0.10 m in all), 0.01 m thick across the handle, so that the V-tool's
  groove (0.069 m deep) closes on the crossbar, whose ends give the turning torque its lever.
  The handle turns on a hinge about the valve's z axis limited to ``travel_deg`` (90° on the
  mock-up, thesis 4.2) in the valve's turning direction, against a dry-friction
  resistance torque (MuJoCo ``frictionloss``, with a stiff friction constraint and a 0.02 kg m²
  stem/gear inertia so that MuJoCo's soft dry friction creeps < 0.03°/s below the resistance).
  A blocked valve has no hinge: its handle is welded to the panel.
* The panel's front face is painted with the drawing the robot's detector knows
  (:mod:`uvms_opt.perception.panel_template`): a 2-D texture on a 0.1 mm visual-only box
  (no contacts), in a body after the valves so that no existing geom or body changes its id.
* Valve frame (:class:`robot_model.task_frames.TargetFrame`): origin on the valve axis at the
  centre of the crossbar, :data:`HANDLE_CENTRE_HEIGHT_M` in front of the panel face; axes of the
  panel, with the handle angle about z.
* The two perturbation thrusters of thesis 5.6 appear as visual-only geoms at the jet nozzle (the
  flow itself is :mod:`scenarios.currents`).

Collision classes follow :mod:`robot_model.mjcf`: environment geoms have ``contype`` 4 and
``conaffinity`` 3, so they touch the robot (contype 1/2, conaffinity 4) but not each other.
MuJoCo's own check of the state before each step stays on (``autoreset``, the default): a NaN or
huge (> 1e10) position, velocity or acceleration is caught before the collision stage integrates
it, and :class:`scenarios.plant.Plant` turns the warning into a recorded divergence with the last
sane state restored, never a silent restart (nor, as with MuJoCo 4.1's capsule–box collision fed
NaN positions, a crash).
"""

from __future__ import annotations

import dataclasses
import math
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

from robot_model.description import UvmsDescription
from robot_model.external_arms import mounted_arm_joints
from robot_model.mjcf import mjcf_element
from robot_model.task_frames import TargetFrame, homogeneous, panel_rotation_in_world
from scenarios._fields import check_fields, param
from scenarios.errors import ScenarioError
from uvms_opt.perception.panel_geometry import PanelGeometry
from uvms_opt.perception.panel_template import template_path

ENV_CONTYPE = 4
ENV_CONAFFINITY = 3
PANEL_THICKNESS_M = 0.02
WALL_THICKNESS_M = 0.5
HANDLE_LENGTH_M = 0.11
HANDLE_HEIGHT_M = 0.10
HANDLE_THICKNESS_M = 0.01
CROSSBAR_DEPTH_M = 0.07
STEM_WIDTH_M = 0.02
PANEL_PAINT_M = 1e-4
"""Thickness of the painted face's visual box in front of the panel face [m] (0.1 mm: no depth
fighting with the face at 4 m, a negligible offset for the detector)."""
HANDLE_CENTRE_HEIGHT_M = HANDLE_HEIGHT_M - CROSSBAR_DEPTH_M / 2
"""Distance of the valve frame origin (crossbar centre) from the panel's front face [m]."""
VALVE_MASS_KG = 0.15
PANEL_FRICTION = 0.3
"""Sliding friction of the panel face (painted/plastic face in water, an estimate); the panel's
geom priority makes it the coefficient of every contact with the panel."""
WALL_NORMAL_YAW_RAD = {"east": math.pi, "west": 0.0, "north": -math.pi / 2, "south": math.pi / 2}
"""Heading of the outward normal of a panel hung on each wall (into the tank)."""


@dataclasses.dataclass(frozen=True)
class ValveConfig:
    """One T-valve on the panel.

    Attributes:
        position_m: Valve axis on the panel, (x, y) in the panel frame [m].
        handle_angle_deg: Initial handle angle about the panel normal, 0 = handle vertical [deg].
        resistance_nm: Dry-friction torque the handle needs to turn [N m].
        blocked: The valve is seized: the handle does not turn at all.
        turn_direction: +1 turns about +z_valve (counter-clockwise seen from the vehicle), −1
            the other way; the handle starts at one end stop and turns ``travel_deg`` to the other.
        travel_deg: Travel between the end stops [deg] (thesis 4.2: 90°).
    """

    position_m: tuple[float, float] = param((0.0, 0.0), lo=-1.0, hi=1.0, length=2, unit="m")
    handle_angle_deg: float = param(0.0, lo=-180.0, hi=180.0, unit="deg")
    resistance_nm: float = param(0.5, lo=0.0, hi=20.0, unit="N m")
    blocked: bool = param(False)
    turn_direction: int = param(1, choices=(1, -1))
    travel_deg: float = param(90.0, lo=10.0, hi=180.0, unit="deg")

    def __post_init__(self) -> None:
        check_fields(self)


@dataclasses.dataclass(frozen=True)
class PanelConfig:
    """The sub-sea panel, hung on a wall of the tank.

    Attributes:
        wall: Which wall it hangs on (its outward normal points into the tank).
        offset_m: Horizontal position of the panel centre along the wall, along the panel's x
            axis, from the wall's centre [m].
        depth_m: Depth of the panel centre below the surface [m].
        size_m: Width (x) and height (y) of the panel [m] (thesis 5.1: 0.8 × 0.5 m).
        valves: The valves (1 to 4).
        target_valve: Index of the valve to turn.
    """

    wall: str = param("east", choices=tuple(WALL_NORMAL_YAW_RAD))
    offset_m: float = param(0.0, lo=-7.0, hi=7.0, unit="m")
    depth_m: float = param(2.5, lo=0.3, hi=4.7, unit="m")
    size_m: tuple[float, float] = param((0.8, 0.5), lo=0.2, hi=2.0, length=2, unit="m")
    valves: tuple[ValveConfig, ...] = param(
        default_factory=lambda: (
            ValveConfig(position_m=(-0.25, 0.1)),
            ValveConfig(position_m=(-0.085, 0.1)),
            ValveConfig(position_m=(0.085, 0.1)),
            ValveConfig(position_m=(0.25, 0.1)),
        )
    )
    target_valve: int = param(1, lo=0, hi=3)

    def __post_init__(self) -> None:
        check_fields(self)
        if not 1 <= len(self.valves) <= 4:
            raise ScenarioError(f"valves = {len(self.valves)} valves: the panel holds 1 to 4")
        if self.target_valve >= len(self.valves):
            raise ScenarioError(
                f"target_valve = {self.target_valve}: must index one of the "
                f"{len(self.valves)} valves (0..{len(self.valves) - 1})"
            )
        half_w, half_h = self.size_m[0] / 2, self.size_m[1] / 2
        reach = HANDLE_LENGTH_M / 2
        for i, valve in enumerate(self.valves):
            x, y = valve.position_m
            if abs(x) + reach > half_w or abs(y) + reach > half_h:
                raise ScenarioError(
                    f"valves[{i}].position_m = {valve.position_m!r}: the handle "
                    f"(±{reach} m) must fit on the {self.size_m[0]} × {self.size_m[1]} m panel"
                )
        for i in range(len(self.valves)):
            for j in range(i):
                gap = math.dist(self.valves[i].position_m, self.valves[j].position_m)
                if gap < HANDLE_LENGTH_M + 0.01:
                    raise ScenarioError(
                        f"valves[{i}].position_m = {self.valves[i].position_m!r}: "
                        f"{gap:.3f} m from valves[{j}], handles would touch (need ≥ "
                        f"{HANDLE_LENGTH_M + 0.01:.2f} m)"
                    )


@dataclasses.dataclass(frozen=True)
class WorldConfig:
    """The tank and the simulation rates.

    Attributes:
        tank_size_m: Length (x), width (y), depth (z) of the tank [m] (thesis 5.1).
        timestep_s: Physics time step [s].
        hydro_update_steps: Physics steps between two hydrodynamic updates (the fluid wrench is
            held over that batch, see :mod:`scenarios.plant`).
        control_period_s: Period of sensing, task logic and control [s]; a whole number of
            hydrodynamic updates.
    """

    tank_size_m: tuple[float, float, float] = param(
        (16.0, 8.0, 5.0), lo=3.0, hi=100.0, length=3, unit="m"
    )
    timestep_s: float = param(0.002, lo=1e-4, hi=0.005, unit="s")
    hydro_update_steps: int = param(10, lo=1, hi=50)
    control_period_s: float = param(0.1, lo=0.01, hi=0.5, unit="s")

    def __post_init__(self) -> None:
        check_fields(self)
        batch = self.timestep_s * self.hydro_update_steps
        ratio = self.control_period_s / batch
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ScenarioError(
                f"control_period_s = {self.control_period_s}: must be a whole multiple of "
                f"timestep_s × hydro_update_steps = {batch:g} s"
            )
        if batch > 0.025:
            raise ScenarioError(
                f"hydro_update_steps = {self.hydro_update_steps}: the fluid wrench would be held "
                f"{batch:g} s (> 0.025 s, too coarse for the vehicle's damping time constants)"
            )

    @property
    def control_steps(self) -> int:
        """Physics steps per control period."""
        return round(self.control_period_s / self.timestep_s)


@dataclasses.dataclass(frozen=True)
class OcclusionConfig:
    """An object that hides the panel from the camera for set intervals (thesis 5.7, Fig. 5.28).

    A dark plate, visual only (nothing collides with it), parallel to the panel's face at
    ``distance_m`` in front of it while an interval lasts, out of the tank otherwise: the camera
    (rendered or modelled, through the ray-cast visibility) cannot see the panel through it.

    Attributes:
        intervals_s: (start, end) times from the episode's start [s], increasing.
        distance_m: Distance of the plate in front of the panel's face [m].
        size_m: Width and height of the plate [m] (default: larger than the panel).
    """

    intervals_s: tuple[tuple[float, float], ...] = param((), lo=0.0, hi=7200.0)
    distance_m: float = param(0.6, lo=0.05, hi=5.0, unit="m")
    size_m: tuple[float, float] = param((1.2, 0.9), lo=0.05, hi=10.0, length=2, unit="m")

    def __post_init__(self) -> None:
        check_fields(self)
        last = -math.inf
        for i, interval in enumerate(self.intervals_s):
            finite = len(interval) == 2 and all(math.isfinite(v) and v >= 0 for v in interval)
            if not finite or not interval[0] < interval[1] or interval[0] < last:
                raise ScenarioError(
                    f"intervals_s[{i}] = {list(interval)}: expected [start, end] with start < "
                    "end, after the previous interval"
                )
            last = interval[1]

    def active(self, t_s: float) -> bool:
        """Whether the plate is in front of the panel at ``t_s`` (from the episode's start)."""
        return any(start <= t_s < end for start, end in self.intervals_s)


OCCLUDER_PARKED_M = np.array([0.0, 0.0, -1000.0])
"""Where the occluding plate waits between its intervals (far below the tank)."""


def panel_transform(world: WorldConfig, panel: PanelConfig) -> np.ndarray:
    """World pose (4 × 4) of the panel frame: front-face centre, z out of the panel, y up."""
    half_x, half_y, depth = world.tank_size_m[0] / 2, world.tank_size_m[1] / 2, world.tank_size_m[2]
    if panel.depth_m + panel.size_m[1] / 2 > depth - 0.05 or panel.depth_m < panel.size_m[1] / 2:
        raise ScenarioError(
            f"panel.depth_m = {panel.depth_m}: the {panel.size_m[1]} m tall panel must be under "
            f"water and above the floor of the {depth} m deep tank"
        )
    yaw = WALL_NORMAL_YAW_RAD[panel.wall]
    rot = panel_rotation_in_world(yaw)
    normal = rot[:, 2]
    wall_half = half_y if panel.wall in ("east", "west") else half_x
    if abs(panel.offset_m) + panel.size_m[0] / 2 > wall_half:
        raise ScenarioError(
            f"panel.offset_m = {panel.offset_m}: the {panel.size_m[0]} m wide panel must fit on "
            f"the {2 * wall_half} m long {panel.wall} wall"
        )
    wall_point = -normal * np.array([half_x, half_y, 0.0]) * np.abs(normal)
    centre = wall_point + normal * PANEL_THICKNESS_M + rot[:, 0] * panel.offset_m
    centre[2] = -panel.depth_m
    return homogeneous(rot, centre)


def _rz(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def valve_base_angle_rad(valve: ValveConfig) -> float:
    """Handle angle at the valve's start stop [rad]."""
    return math.radians(valve.handle_angle_deg)


def handle_range_rad(valve: ValveConfig) -> tuple[float, float]:
    """(low, high) handle angle of a valve [rad]: its end stops (a blocked one: its start)."""
    base = valve_base_angle_rad(valve)
    if valve.blocked:
        return base, base
    travel = math.radians(valve.travel_deg) * valve.turn_direction
    return min(base, base + travel), max(base, base + travel)


def panel_geometry(panel: PanelConfig) -> PanelGeometry:
    """The panel's drawing as the robot knows it before the mission (as the thesis's template).

    Face size, valve positions, handle dimensions and each valve's end stops: a valve's range
    runs from its start stop over its travel in its turning direction.
    """
    return PanelGeometry(
        size_m=panel.size_m,
        valve_positions_m=tuple(tuple(v.position_m) for v in panel.valves),
        handle_ranges_rad=tuple(handle_range_rad(v) for v in panel.valves),
        handle_length_m=HANDLE_LENGTH_M,
        handle_width_m=HANDLE_THICKNESS_M,
        handle_height_m=HANDLE_CENTRE_HEIGHT_M,
        handle_depth_m=CROSSBAR_DEPTH_M,
    )


def target_frame(
    world: WorldConfig, panel: PanelConfig, index: int | None = None, turned_rad: float = 0.0
) -> TargetFrame:
    """The true target frame of a valve: crossbar centre, panel axes, current handle angle."""
    i = panel.target_valve if index is None else index
    angle = valve_base_angle_rad(panel.valves[i]) + turned_rad
    return panel_geometry(panel).target_frame(panel_transform(world, panel), i, angle)


def _fmt(values: np.ndarray | tuple | list) -> str:
    return " ".join(f"{float(v):.17g}" for v in values)


def _quat_wxyz(rotation: np.ndarray) -> np.ndarray:
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(rotation, dtype=float).ravel())
    return q


def _quat(rotation: np.ndarray) -> str:
    return _fmt(_quat_wxyz(rotation))


def _env_geom(parent: ET.Element, **attrs: str) -> ET.Element:
    attrs.setdefault("contype", str(ENV_CONTYPE))
    attrs.setdefault("conaffinity", str(ENV_CONAFFINITY))
    return ET.SubElement(parent, "geom", **attrs)


def _tank(worldbody: ET.Element, world: WorldConfig) -> None:
    """Floor and walls: boxes, each in its own static body.

    A static body of its own gives each wall a tight bounding box, so MuJoCo's broad phase skips
    the walls the robot is far from (a plane or a wall geom in the world body is tested against
    every robot geom at every step).
    """
    lx, ly, lz = world.tank_size_m
    t = WALL_THICKNESS_M
    rgba = "0.55 0.6 0.62 1"
    surfaces = {
        "floor": ((0, 0, -lz - t / 2), (lx / 2 + t, ly / 2 + t, t / 2)),
        "wall_east": ((lx / 2 + t / 2, 0, -lz / 2), (t / 2, ly / 2 + t, lz / 2)),
        "wall_west": ((-lx / 2 - t / 2, 0, -lz / 2), (t / 2, ly / 2 + t, lz / 2)),
        "wall_north": ((0, ly / 2 + t / 2, -lz / 2), (lx / 2, t / 2, lz / 2)),
        "wall_south": ((0, -ly / 2 - t / 2, -lz / 2), (lx / 2, t / 2, lz / 2)),
    }
    for name, (pos, half) in surfaces.items():
        body = ET.SubElement(worldbody, "body", name=name, pos=_fmt(pos))
        _env_geom(body, name=name, type="box", size=_fmt(half), rgba=rgba)


def _valve(panel_body: ET.Element, i: int, valve: ValveConfig) -> None:
    x, y = valve.position_m
    body = ET.SubElement(
        panel_body,
        "body",
        name=f"valve_{i}",
        pos=_fmt((x, y, 0.0)),
        quat=_quat(_rz(valve_base_angle_rad(valve))),
        gravcomp="1",
    )
    ET.SubElement(
        body,
        "inertial",
        pos=_fmt((0, 0, 0.06)),
        mass=f"{VALVE_MASS_KG}",
        diaginertia=_fmt((2e-4, 1e-4, 1.5e-4)),
    )
    if not valve.blocked:
        travel = math.radians(valve.travel_deg)
        lo, hi = (0.0, travel) if valve.turn_direction > 0 else (-travel, 0.0)
        ET.SubElement(
            body,
            "joint",
            name=f"valve_{i}",
            type="hinge",
            axis="0 0 1",
            range=_fmt((lo, hi)),
            limited="true",
            frictionloss=f"{valve.resistance_nm:.17g}",
            armature="0.02",
            damping="0.01",
            solreffriction="0.004 1",
            solimpfriction="0.99 0.999 0.001",
            solreflimit="0.004 1",
        )
    t = HANDLE_THICKNESS_M / 2
    stem_h = HANDLE_HEIGHT_M - CROSSBAR_DEPTH_M
    colour = "0.85 0.1 0.1 1" if valve.blocked else "0.95 0.45 0.05 1"
    _env_geom(
        body,
        name=f"valve_{i}_stem",
        type="box",
        size=_fmt((t, STEM_WIDTH_M / 2, stem_h / 2)),
        pos=_fmt((0, 0, stem_h / 2)),
        rgba=colour,
    )
    _env_geom(
        body,
        name=f"valve_{i}_crossbar",
        type="box",
        size=_fmt((t, HANDLE_LENGTH_M / 2, CROSSBAR_DEPTH_M / 2)),
        pos=_fmt((0, 0, HANDLE_CENTRE_HEIGHT_M)),
        rgba=colour,
    )
    ET.SubElement(
        body, "site", name=f"valve_{i}", pos=_fmt((0, 0, HANDLE_CENTRE_HEIGHT_M)), size="0.005"
    )


def _panel(worldbody: ET.Element, world: WorldConfig, panel: PanelConfig) -> None:
    t = panel_transform(world, panel)
    body = ET.SubElement(worldbody, "body", name="panel", pos=_fmt(t[:3, 3]), quat=_quat(t[:3, :3]))
    _env_geom(
        body,
        name="panel",
        type="box",
        size=_fmt((panel.size_m[0] / 2, panel.size_m[1] / 2, PANEL_THICKNESS_M / 2)),
        pos=_fmt((0, 0, -PANEL_THICKNESS_M / 2)),
        rgba="0.9 0.9 0.85 1",
        friction=_fmt((PANEL_FRICTION, 0.005, 0.0001)),
        priority="1",
    )
    for i, valve in enumerate(panel.valves):
        _valve(body, i, valve)
    _panel_face(body, panel)


def _panel_face(panel_body: ET.Element, panel: PanelConfig) -> None:
    """The painted face: the drawing of :mod:`uvms_opt.perception.panel_template` on a visual box.

    A static child body after the valves, so every existing geom and body keeps its id; the box
    (contype/conaffinity 0: no contacts) spans the face and stands :data:`PANEL_PAINT_M` proud
    of it. MuJoCo maps a 2-D texture on a box's +z side with image columns along +x and row 0 at
    +y, which is the drawing's convention (checked by the detector against the truth).
    """
    face = ET.SubElement(panel_body, "body", name="panel_face")
    ET.SubElement(
        face,
        "geom",
        name="panel_face",
        type="box",
        size=_fmt((panel.size_m[0] / 2, panel.size_m[1] / 2, PANEL_PAINT_M / 2)),
        pos=_fmt((0, 0, PANEL_PAINT_M / 2)),
        material="panel_face",
        contype="0",
        conaffinity="0",
        mass="0",
    )


def _panel_assets(root: ET.Element) -> None:
    asset = root.find("asset")
    if asset is None:
        asset = ET.SubElement(root, "asset")
    ET.SubElement(asset, "texture", name="panel_face", type="2d", file=str(template_path()))
    ET.SubElement(
        asset,
        "material",
        name="panel_face",
        texture="panel_face",
        specular="0.1",
        shininess="0.1",
        emission="0.4",
    )


def occluder_pose(world: WorldConfig, panel: PanelConfig, occlusion: OcclusionConfig):
    """World position (3,) and quaternion (w, x, y, z) of the plate in front of the panel."""
    t = panel_transform(world, panel)
    position = t[:3, 3] + t[:3, 2] * occlusion.distance_m
    return position, _quat_wxyz(t[:3, :3])


def _occluder(
    worldbody: ET.Element, world: WorldConfig, panel: PanelConfig, occlusion: OcclusionConfig
) -> None:
    _, quat = occluder_pose(world, panel, occlusion)
    body = ET.SubElement(
        worldbody,
        "body",
        name="occluder",
        mocap="true",
        pos=_fmt(OCCLUDER_PARKED_M),
        quat=_fmt(quat),
    )
    ET.SubElement(
        body,
        "geom",
        name="occluder",
        type="box",
        size=_fmt((occlusion.size_m[0] / 2, occlusion.size_m[1] / 2, 0.005)),
        rgba="0.15 0.15 0.18 1",
        contype="0",
        conaffinity="0",
    )


def _jet_marker(
    worldbody: ET.Element, nozzle_world: np.ndarray, direction_world: np.ndarray
) -> None:
    """Two visual-only thruster housings at the jet nozzle (thesis Fig. 5.21)."""
    x_axis = direction_world / np.linalg.norm(direction_world)
    z_axis = np.array([0.0, 0.0, 1.0])
    side = np.cross(z_axis, x_axis)
    for k, sign in enumerate((1.0, -1.0)):
        pos = nozzle_world - 0.15 * x_axis + sign * 0.18 * z_axis
        ET.SubElement(
            worldbody,
            "geom",
            name=f"perturbation_thruster_{k}",
            type="cylinder",
            size="0.07 0.12",
            pos=_fmt(pos),
            zaxis=_fmt(x_axis + 0 * side),
            contype="0",
            conaffinity="0",
            rgba="0.1 0.1 0.1 1",
        )


@dataclasses.dataclass(frozen=True)
class WorldIndex:
    """Ids and addresses in the compiled model the plant reads (never handed to controllers)."""

    vehicle_body: int
    vehicle_qpos: int
    vehicle_qvel: int
    arm_qpos: np.ndarray  # (n_arm,)
    arm_qvel: np.ndarray  # (n_arm,)
    thruster_actuators: np.ndarray  # (n_thr,)
    arm_actuators: np.ndarray  # (n_arm,)
    arm_act: np.ndarray  # (n_arm,) activation addresses of the integrated-velocity servos
    thruster_act: np.ndarray  # (n_thr,)
    ft_force_adr: int
    ft_torque_adr: int
    ft_site: int
    ee_site: int
    tool_body: int
    valve_qpos: tuple[int | None, ...]  # per valve, None when blocked
    robot_geom_mask: np.ndarray  # (ngeom,) bool
    env_geom_mask: np.ndarray  # (ngeom,) bool
    target_handle_geoms: np.ndarray  # geom ids of the target valve's handle


@dataclasses.dataclass(frozen=True)
class World:
    """A compiled world: the MuJoCo model, its XML and the frames of the panel and valves."""

    model: mujoco.MjModel
    xml: str
    config: WorldConfig
    panel: PanelConfig
    transform_panel_to_world: np.ndarray
    index: WorldIndex

    def target_frame(self, index: int | None = None, turned_rad: float = 0.0) -> TargetFrame:
        """The target frame of a valve (default: the panel's target valve)."""
        return target_frame(self.config, self.panel, index, turned_rad)

    def handle_angles_rad(self, data: mujoco.MjData) -> np.ndarray:
        """True handle angle of each valve in ``data`` [rad] (truth: for the sensors' models).

        Its start angle plus its hinge's turn (MuJoCo's signed hinge angle); a blocked valve
        stays at its start angle.
        """
        return np.array(
            [
                valve_base_angle_rad(valve) + (0.0 if adr is None else float(data.qpos[adr]))
                for valve, adr in zip(self.panel.valves, self.index.valve_qpos, strict=True)
            ]
        )


def _index(model: mujoco.MjModel, description: UvmsDescription, panel: PanelConfig) -> WorldIndex:
    arm_names = tuple(j.name for j in mounted_arm_joints(description))
    thr_names = description.thruster_names
    veh_joint = model.joint("vehicle")
    thr_act = np.array([model.actuator(n).id for n in thr_names])
    arm_act = np.array([model.actuator(n).id for n in arm_names])
    valve_qpos = []
    for i, valve in enumerate(panel.valves):
        valve_qpos.append(None if valve.blocked else int(model.joint(f"valve_{i}").qposadr[0]))
    robot_bodies = set()
    vehicle = model.body("vehicle").id
    for b in range(model.nbody):
        root = b
        while root != 0 and root != vehicle:
            root = int(model.body_parentid[root])
        if root == vehicle:
            robot_bodies.add(b)
    robot = np.array([int(model.geom_bodyid[g]) in robot_bodies for g in range(model.ngeom)])
    env = (model.geom_contype == ENV_CONTYPE) & ~robot
    k = panel.target_valve
    handle = np.array([model.geom(f"valve_{k}_stem").id, model.geom(f"valve_{k}_crossbar").id])
    return WorldIndex(
        vehicle_body=vehicle,
        vehicle_qpos=int(veh_joint.qposadr[0]),
        vehicle_qvel=int(veh_joint.dofadr[0]),
        arm_qpos=np.array([int(model.joint(n).qposadr[0]) for n in arm_names]),
        arm_qvel=np.array([int(model.joint(n).dofadr[0]) for n in arm_names]),
        thruster_actuators=thr_act,
        arm_actuators=arm_act,
        thruster_act=np.array([int(model.actuator_actadr[a]) for a in thr_act]),
        arm_act=np.array([int(model.actuator_actadr[a]) for a in arm_act]),
        ft_force_adr=int(model.sensor_adr[model.sensor("ft_force").id]),
        ft_torque_adr=int(model.sensor_adr[model.sensor("ft_torque").id]),
        ft_site=model.site("ft_sensor").id,
        ee_site=model.site("ee").id,
        tool_body=model.body("tool").id,
        valve_qpos=tuple(valve_qpos),
        robot_geom_mask=robot,
        env_geom_mask=env,
        target_handle_geoms=handle,
    )


def build_world(
    description: UvmsDescription,
    world: WorldConfig | None = None,
    panel: PanelConfig | None = None,
    jet_nozzle_world: np.ndarray | None = None,
    jet_direction_world: np.ndarray | None = None,
    occlusion: OcclusionConfig | None = None,
) -> World:
    """Build and compile the world MJCF around the robot of ``description``.

    Args:
        description: The plant's robot description (mass offsets etc. already applied).
        world: Tank and rates (defaults: thesis tank, 500 Hz physics, 10 Hz control).
        panel: Panel and valves (default: four free valves on the east wall).
        jet_nozzle_world: Where to draw the perturbation thrusters [m] (none when omitted).
        jet_direction_world: Their jet direction (3,).
        occlusion: An occluding plate (a mocap body ``occluder``, added last so that no other
            id moves), or None.
    """
    world = world or WorldConfig()
    panel = panel or PanelConfig()
    root = mjcf_element(description, world.timestep_s)
    worldbody = root.find("worldbody")
    _panel_assets(root)
    ET.SubElement(worldbody, "light", name="sun", pos="0 0 3", dir="0 0 -1", directional="true")
    _tank(worldbody, world)
    _panel(worldbody, world, panel)
    if jet_nozzle_world is not None and jet_direction_world is not None:
        _jet_marker(worldbody, np.asarray(jet_nozzle_world), np.asarray(jet_direction_world))
    if occlusion is not None and occlusion.intervals_s:
        _occluder(worldbody, world, panel, occlusion)
    ET.indent(root)
    xml = ET.tostring(root, encoding="unicode")
    try:
        model = mujoco.MjModel.from_xml_string(xml)
    except ValueError as exc:
        raise ScenarioError(f"world MJCF failed to compile: {exc}") from exc
    return World(
        model=model,
        xml=xml,
        config=world,
        panel=panel,
        transform_panel_to_world=panel_transform(world, panel),
        index=_index(model, description, panel),
    )
