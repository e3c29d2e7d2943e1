"""The vehicle's acceleration from its thrust, a known input for the navigation filter's prediction.

The filter's constant-velocity model (thesis eq 4.3) knows no thrust. Near the panel the DVL's
forward beams hit the wall and the tool hides the panel from the camera, so the velocity is
dead-reckoned for seconds; a controller that then commands full thrust accelerates the vehicle
at ~0.5 m/s² while the filter keeps its velocity (measured: a 0.7 m navigation error in 1.3 s
and a collision, the cause of most of ``nmpc``'s calm-water failures at revision ``ee79458``).
The onboard estimator (:class:`~uvms_opt.estimation.onboard.FilteredEstimator`) gives the
filter this acceleration during a DVL outage, out of contact.

The thrust the vehicle holds against the forces the filter does not model (the current's drag,
the contact's reaction, the trim, model error) changes slowly; what departs from it accelerates
the vehicle, and the water damps the velocity's departure from its own mean. Linearised about
the means f̄, v̄ over ``time_constant_s`` of the measured thrust f (thruster feedback) and of the
filter's velocity v, per body axis (surge, sway, heave):

    a = M_t⁻¹ [A_t (f − f̄) − D_t (v − v̄)] − ω × v,
    f̄ ← f̄ + Δt / (T + Δt) (f − f̄),   v̄ ← v̄ + Δt / (T + Δt) (v − v̄),

A_t the translational rows of the allocation matrix, M_t = m_vehicle + m_arm + M_A,ii the
rigid and added mass on each axis, D_t = d_lin + 2 d_quad |v̄| the slope of Fossen's damping
(d_lin + d_quad |v|) v at v̄ (the nominal description), ω × v the body frame's rotation.
Neglected: the arm's reaction and the Coriolis terms of the added mass.
"""

from __future__ import annotations

import numpy as np

from robot_model.description import UvmsDescription
from robot_model.thrusters import allocation_matrix

DEFAULT_TIME_CONSTANT_S = 5.0
"""Mean of the holding thrust (estimate: longer than a thrust manoeuvre, ~1-2 s, shorter than a
change of the current or of the push, 10 s and more)."""


class ThrustAcceleration:
    """Body-frame translational acceleration of the thrust's departure from its mean.

    Args:
        description: The nominal robot (allocation, masses).
        time_constant_s: T of the holding-thrust mean [s].
    """

    def __init__(
        self, description: UvmsDescription, time_constant_s: float = DEFAULT_TIME_CONSTANT_S
    ) -> None:
        if not np.isfinite(time_constant_s) or time_constant_s <= 0.0:
            raise ValueError(f"time_constant_s must be positive, got {time_constant_s}")
        self.time_constant_s = float(time_constant_s)
        vehicle = description.vehicle
        rigid = vehicle.mass_kg + description.arm.mass_kg
        self.mass_kg = rigid + np.asarray(vehicle.added_mass[:3], dtype=float)  # M_t (3,)
        self.linear_damping = np.asarray(vehicle.linear_damping[:3], dtype=float)
        self.quadratic_damping = np.asarray(vehicle.quadratic_damping[:3], dtype=float)
        self.allocation = allocation_matrix(description.thrusters)[:3]  # A_t (3, n)
        self.mean_thrust_n: np.ndarray | None = None
        self.mean_velocity_m_s: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the means (the next sample starts them)."""
        self.mean_thrust_n = self.mean_velocity_m_s = None

    def update(
        self,
        thrust_n: np.ndarray,
        dt_s: float,
        angular_velocity_body_rad_s: np.ndarray,
        velocity_body_m_s: np.ndarray,
    ) -> np.ndarray:
        """A (3,) [m/s²] from the measured thrust and the velocity, after advancing the means."""
        f = np.asarray(thrust_n, dtype=float)
        v = np.asarray(velocity_body_m_s, dtype=float)
        if self.mean_thrust_n is None or self.mean_velocity_m_s is None:
            self.mean_thrust_n, self.mean_velocity_m_s = f.copy(), v.copy()
        else:
            gain = dt_s / (self.time_constant_s + dt_s)
            self.mean_thrust_n = self.mean_thrust_n + gain * (f - self.mean_thrust_n)
            self.mean_velocity_m_s = self.mean_velocity_m_s + gain * (v - self.mean_velocity_m_s)
        v_bar = self.mean_velocity_m_s
        slope = self.linear_damping + 2.0 * self.quadratic_damping * np.abs(v_bar)
        force = self.allocation @ (f - self.mean_thrust_n) - slope * (v - v_bar)
        w = np.asarray(angular_velocity_body_rad_s, dtype=float)
        return force / self.mass_kg - np.cross(w, v)
