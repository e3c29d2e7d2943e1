"""The decision variables of the whole-body problem: x = [v̇ (nv); f (n_thr); τ (n_arm)]."""

from __future__ import annotations

import dataclasses
import functools


@dataclasses.dataclass(frozen=True)
class VariableLayout:
    """Where each block of the decision vector lives (the sizes and slices, computed once).

    Attributes:
        nv: Generalised accelerations v̇ = [ν̇ (6, body frame); q̈ (n_arm)].
        n_thr: Thruster force commands f [N].
        n_arm: Arm joint torques τ [N m].
    """

    nv: int
    n_thr: int
    n_arm: int

    @functools.cached_property
    def n(self) -> int:
        """Number of decision variables."""
        return self.nv + self.n_thr + self.n_arm

    @functools.cached_property
    def accel(self) -> slice:
        """v̇ (nv,)."""
        return slice(0, self.nv)

    @functools.cached_property
    def vehicle_accel(self) -> slice:
        """ν̇ (6,)."""
        return slice(0, 6)

    @functools.cached_property
    def arm_accel(self) -> slice:
        """q̈ (n_arm,)."""
        return slice(6, self.nv)

    @functools.cached_property
    def thrust(self) -> slice:
        """F (n_thr,)."""
        return slice(self.nv, self.nv + self.n_thr)

    @functools.cached_property
    def torque(self) -> slice:
        """τ (n_arm,)."""
        return slice(self.nv + self.n_thr, self.n)

    def names(self, thruster_names: tuple[str, ...], joint_names: tuple[str, ...]) -> tuple:
        """Variable names, e.g. ``accel_surge``, ``thrust_heave_bow``, ``torque_elbow``."""
        vehicle = ("surge", "sway", "heave", "roll", "pitch", "yaw")
        return (
            tuple(f"accel_{a}" for a in vehicle)
            + tuple(f"accel_{j}" for j in joint_names)
            + tuple(f"thrust_{t}" for t in thruster_names)
            + tuple(f"torque_{j}" for j in joint_names)
        )
