"""Estimate of the unmodelled generalised force on the vehicle (current, model error).

From the vehicle rows of the equations of motion, M_v v̇ + h_v = A f + d, the disturbance seen over
one control step is

    d_k = M_v (v_k − v_{k−1}) / dt + h_v − A f̄,

with f̄ the thrust applied over the step (the measured thrust when the state has it, else the
previous command passed through the thrusters' first-order lag). It is low-pass filtered,
d̂ ← d̂ + (dt / (T + dt)) (d_k − d̂), and clamped to what the thrusters could ever produce, so a
bad sample cannot dominate. The controller adds d̂ to the equations of motion: the predicted
vehicle acceleration then matches the measured one, which removes the steady end-effector offset
a current otherwise leaves (the arm would be steered by a predicted vehicle motion that the
current cancels).
"""

from __future__ import annotations

import numpy as np

from robot_model.thrusters import ThrusterSet
from uvms_opt.whole_body import WholeBodyModel


class VehicleDisturbanceObserver:
    """Filtered estimate d̂ (6,) of the generalised force on the vehicle [N, N m].

    Args:
        time_constant_s: Filter time constant T [s]; 0 disables the observer (d̂ = 0).
        thrusters: The thrusters (lag and limits).
    """

    def __init__(self, time_constant_s: float, thrusters: ThrusterSet) -> None:
        self.time_constant_s = float(time_constant_s)
        self.thrusters = thrusters
        limit = np.maximum(np.abs(thrusters.nominal_min_n), np.abs(thrusters.nominal_max_n))
        self.bound = np.abs(thrusters.matrix) @ limit  # (6,) largest thruster wrench per axis
        self._neg_bound = -self.bound
        self.reset()

    def reset(self) -> None:
        """Forget the estimate and the previous samples."""
        self.estimate = np.zeros(6)
        self._previous_v: np.ndarray | None = None
        self._previous_measured: np.ndarray | None = None
        self._mean_n: np.ndarray | None = None
        self._end_n = np.zeros(self.thrusters.n)

    @property
    def enabled(self) -> bool:
        """Whether the observer runs."""
        return self.time_constant_s > 0.0

    def update(
        self, model: WholeBodyModel, measured_thrust_n: np.ndarray | None, dt_s: float
    ) -> None:
        """Add the sample of the step that just ended (call after ``model.update``).

        Args:
            model: Kinematics and dynamics at the new state.
            measured_thrust_n: Thrust measured now (n_thr,) or ``None``.
            dt_s: Length of the step that ended [s].
        """
        if not self.enabled:
            return
        if measured_thrust_n is not None:
            f = np.asarray(measured_thrust_n, dtype=float)
            prev = self._previous_measured
            applied = f if prev is None else 0.5 * (f + prev)
            self._previous_measured = f.copy()
        else:
            applied = self._mean_n
        v = model.v
        if self._previous_v is not None and applied is not None:
            accel = (v - self._previous_v) / dt_s
            sample = model.mass[:6] @ accel + model.bias[:6] - self.thrusters.matrix @ applied
            if np.isfinite(sample).all():
                gain = dt_s / (self.time_constant_s + dt_s)
                filtered = self.estimate + gain * (sample - self.estimate)
                self.estimate = np.minimum(np.maximum(filtered, self._neg_bound), self.bound)
        self._previous_v = v.copy()

    def commanded(self, thrust_n: np.ndarray, dt_s: float) -> None:
        """Record the command sent: its mean and final thrust through the lag f' = (u − f)/τ."""
        if not self.enabled:
            return
        start = self._end_n
        tau = self.thrusters.time_constant_s
        decay = np.exp(-dt_s / tau)
        mean_gain = 1.0 - tau / dt_s * (1.0 - decay)
        self._mean_n = start + mean_gain * (thrust_n - start)
        self._end_n = thrust_n + (start - thrust_n) * decay  # exact lag, as ThrusterSet.lag_step
