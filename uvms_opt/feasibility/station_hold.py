"""Station keeping in a steady current: can the thrusters hold the vehicle still, at which heading.

At rest (v = 0, v̇ = 0) at a station q the thrusters must supply the vehicle wrench

    τ = h(q, 0, c)[:6] − (J_eeᵀ f)[:6]

with h of :class:`robot_model.UvmsDynamics` (restoring forces and the fluid force of the
relative flow, the water moving at c past a vehicle at rest) and f the force the panel exerts
on the tool tip while the tool pushes (a world force, the push's reaction, J_ee the tool tip's
world-aligned Jacobian). The station is **held** when :meth:`ThrusterSet.allocate` reproduces τ on
surge, sway, heave and yaw within :data:`~uvms_opt.feasibility.checks.WRENCH_TOLERANCE`; roll
and pitch are passive (weighted 1e-3, as in check (2) of the feasibility checker).

Headings: the whole UVMS turned rigidly about the vertical through the vehicle origin by an
offset ψ from the station's own heading (same position, same arm posture; the current and the
push fixed in the world). The **hold envelope** is, per heading, the largest current speed
along a fixed world direction that is held, found by bisection on the speed: every component
of the drag of a fixed direction's flow grows with its speed (linear plus quadratic damping).
A heading at which no speed is held (the push alone is too much) gets 0.

What it leaves out: the flow's turbulence and gusts (the check takes the mean current), the
vehicle's own motion (the controller needs margin beyond a bare hold), the arm's reach at
another heading (the tool may not reach the valve there: a hold elsewhere says that another
strategy could work, not that this one can), and the plant's mismatch (the nominal model).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from robot_model.dynamics import UvmsDynamics
from robot_model.pinocchio_model import UvmsModel
from robot_model.thrusters import ThrusterSet
from uvms_opt.errors import ControllerError
from uvms_opt.feasibility.checks import ACTUATED, ALLOCATION_WEIGHTS, WRENCH_TOLERANCE

HEADING_STEP_DEG = 5.0
"""Spacing of the heading offsets of :func:`hold_envelope` by default [deg]."""
SPEED_LIMIT_M_S = 3.0
"""Upper end of the envelope's bisection [m/s] (well beyond the strongest jet, ~0.7 m/s)."""
SPEED_TOLERANCE_M_S = 1e-3
"""Bisection tolerance of the envelope [m/s]."""


@dataclasses.dataclass(frozen=True)
class Station:
    """Where the vehicle must stay: level, at a world position and heading, the arm posed.

    Attributes:
        position_m: Vehicle origin in the world (3,).
        yaw_rad: The station's own heading (world yaw of the vehicle body x).
        joint_angles_rad: Arm joint angles (n_arm,).
        tool_force_world_n: Force the panel exerts on the tool tip, world frame (3,) [N].
    """

    position_m: np.ndarray
    yaw_rad: float
    joint_angles_rad: np.ndarray
    tool_force_world_n: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        for name in ("position_m", "joint_angles_rad", "tool_force_world_n"):
            value = np.asarray(getattr(self, name), dtype=float)
            if not np.all(np.isfinite(value)):
                raise ControllerError(f"station.{name}: non-finite value in {value}")
            object.__setattr__(self, name, value)
        if self.position_m.shape != (3,) or self.tool_force_world_n.shape != (3,):
            raise ControllerError(
                f"station: position (3,) and tool force (3,) expected, got "
                f"{self.position_m.shape} and {self.tool_force_world_n.shape}"
            )
        if not math.isfinite(self.yaw_rad):
            raise ControllerError(f"station.yaw_rad: must be finite, got {self.yaw_rad}")

    @classmethod
    def pushing(
        cls,
        vehicle_world: np.ndarray,
        joint_angles_rad: np.ndarray,
        target_rotation: np.ndarray,
        push_force_n: float,
    ) -> Station:
        """The station of a level vehicle pose (4, 4) whose tool pushes into the panel.

        The panel's reaction is ``push_force_n`` along the target's outward normal (its z).

        Raises:
            ControllerError: A negative or non-finite push.
        """
        if not (math.isfinite(push_force_n) and push_force_n >= 0.0):
            raise ControllerError(f"push_force_n: must be ≥ 0 and finite, got {push_force_n!r}")
        vehicle = np.asarray(vehicle_world, dtype=float)
        return cls(
            vehicle[:3, 3],
            math.atan2(vehicle[1, 0], vehicle[0, 0]),
            joint_angles_rad,
            push_force_n * np.asarray(target_rotation, dtype=float)[:, 2],
        )


@dataclasses.dataclass(frozen=True)
class Hold:
    """One heading's hold (module docstring).

    Fields: ``held``, the thrusters' ``forces_n`` (n,), the wrench ``residual`` on surge, sway,
    heave, yaw (4,) and the most loaded thruster's ``peak_fraction`` of its limit.
    """

    held: bool
    forces_n: np.ndarray
    residual: np.ndarray
    peak_fraction: float


@dataclasses.dataclass(frozen=True)
class HoldEnvelope:
    """The largest held current speed along ``direction_world`` per heading offset.

    Attributes:
        heading_offsets_rad: Offsets ψ from the station's heading (H,), 0 included.
        max_speed_m_s: Largest held speed at each offset (H,) (``speed_limit_m_s`` when even
            that is held, 0 when none is).
        direction_world: Unit world direction of the flow (3,).
        speed_limit_m_s: The bisection's upper end.
    """

    heading_offsets_rad: np.ndarray
    max_speed_m_s: np.ndarray
    direction_world: np.ndarray
    speed_limit_m_s: float

    @property
    def station_max_speed_m_s(self) -> float:
        """The largest speed held at the station's own heading."""
        return float(self.max_speed_m_s[int(np.argmin(np.abs(self.heading_offsets_rad)))])

    @property
    def best_max_speed_m_s(self) -> float:
        """The largest speed held at any heading."""
        return float(np.max(self.max_speed_m_s))

    @property
    def best_offset_rad(self) -> float:
        """The heading offset that holds the strongest flow (the smallest such offset on a tie)."""
        best = self.max_speed_m_s >= self.best_max_speed_m_s
        offsets = np.where(best, np.abs(self.heading_offsets_rad), np.inf)
        return float(self.heading_offsets_rad[int(np.argmin(offsets))])

    def to_dict(self) -> dict:
        """Plain data: offsets [deg], speeds [m/s], the direction and the summary speeds."""
        return {
            "heading_offsets_deg": np.degrees(self.heading_offsets_rad).round(6).tolist(),
            "max_speed_m_s": self.max_speed_m_s.round(6).tolist(),
            "direction_world": self.direction_world.tolist(),
            "station_max_speed_m_s": self.station_max_speed_m_s,
            "best_max_speed_m_s": self.best_max_speed_m_s,
            "best_offset_deg": math.degrees(self.best_offset_rad),
            "speed_limit_m_s": self.speed_limit_m_s,
        }


class StationHold:
    """The hold check of one station (module docstring).

    Args:
        uvms: Robot model.
        station: The station.
        thrusters: Thruster limits and health (the description's, healthy, by default).
    """

    def __init__(
        self, uvms: UvmsModel, station: Station, thrusters: ThrusterSet | None = None
    ) -> None:
        if station.joint_angles_rad.shape != (uvms.n_arm,):
            raise ControllerError(
                f"station.joint_angles_rad: expected {uvms.n_arm} angles, got "
                f"{station.joint_angles_rad.shape}"
            )
        self.uvms, self.station = uvms, station
        self.thrusters = thrusters or ThrusterSet(uvms.description)
        self._dynamics = UvmsDynamics(uvms)
        self._configurations: dict[float, tuple[np.ndarray, np.ndarray]] = {}

    def _at(self, offset_rad: float) -> tuple[np.ndarray, np.ndarray]:
        """The configuration at a heading offset and the push's vehicle wrench (6,) there."""
        if offset_rad not in self._configurations:
            st = self.station
            q = self.uvms.configuration(
                st.position_m, (0.0, 0.0, st.yaw_rad + offset_rad), st.joint_angles_rad
            )
            jacobian = self.uvms.frame_jacobian(q, "ee")[:3]
            self._configurations[offset_rad] = (q, (jacobian.T @ st.tool_force_world_n)[:6])
        return self._configurations[offset_rad]

    def hold(self, current_world_m_s: Sequence[float], offset_rad: float = 0.0) -> Hold:
        """The hold at a heading offset in a steady world current (3,) [m/s]."""
        q, push = self._at(float(offset_rad))
        tau = self._dynamics.bias(q, np.zeros(self.uvms.nv), np.asarray(current_world_m_s, float))
        alloc = self.thrusters.allocate(tau[:6] - push, weights=ALLOCATION_WEIGHTS)
        residual = alloc.residual[list(ACTUATED)]
        limit = np.maximum(np.abs(self.thrusters.min_force_n), np.abs(self.thrusters.max_force_n))
        with np.errstate(divide="ignore", invalid="ignore"):
            fractions = np.where(limit > 0, np.abs(alloc.forces_n) / limit, 0.0)
        return Hold(
            bool(np.all(np.abs(residual) <= np.asarray(WRENCH_TOLERANCE))),
            alloc.forces_n,
            residual,
            float(np.max(fractions)) if fractions.size else 0.0,
        )

    def max_speed(
        self,
        direction_world: Sequence[float],
        offset_rad: float = 0.0,
        speed_limit_m_s: float = SPEED_LIMIT_M_S,
        tolerance_m_s: float = SPEED_TOLERANCE_M_S,
    ) -> float:
        """The largest speed along a unit world direction held at an offset (bisection)."""
        d = np.asarray(direction_world, dtype=float)
        if not self.hold(np.zeros(3), offset_rad).held:
            return 0.0
        if self.hold(speed_limit_m_s * d, offset_rad).held:
            return speed_limit_m_s
        lo, hi = 0.0, speed_limit_m_s
        while hi - lo > tolerance_m_s:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if self.hold(mid * d, offset_rad).held else (lo, mid)
        return lo


def hold_envelope(
    hold: StationHold,
    direction_world: Sequence[float],
    heading_offsets_rad: Sequence[float] | None = None,
    speed_limit_m_s: float = SPEED_LIMIT_M_S,
) -> HoldEnvelope:
    """The hold envelope of a station for flow along ``direction_world`` (module docstring).

    Args:
        hold: The station's hold check.
        direction_world: World direction of the flow (3,), normalised here.
        heading_offsets_rad: Offsets to try (every :data:`HEADING_STEP_DEG` from −180° by
            default).
        speed_limit_m_s: The bisection's upper end.

    Raises:
        ControllerError: A zero or non-finite direction, or no offset given.
    """
    d = np.asarray(direction_world, dtype=float)
    norm = float(np.linalg.norm(d)) if d.shape == (3,) else math.nan
    if not math.isfinite(norm) or norm == 0.0:
        raise ControllerError(f"hold envelope: flow direction must be a non-zero 3-vector, got {d}")
    d = d / norm
    if heading_offsets_rad is None:
        offsets = np.radians(np.arange(-180.0, 180.0, HEADING_STEP_DEG))
    else:
        offsets = np.asarray(heading_offsets_rad, dtype=float).ravel()
    if offsets.size == 0 or not np.all(np.isfinite(offsets)):
        raise ControllerError(f"hold envelope: heading offsets must be finite, got {offsets}")
    speeds = np.array([hold.max_speed(d, float(o), speed_limit_m_s) for o in offsets])
    return HoldEnvelope(offsets, speeds, d, speed_limit_m_s)
