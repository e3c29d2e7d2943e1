"""The NMPC's state and input layout, derived once from the robot description.

    x = [p (3) world [m], η = (φ, θ, ψ) [rad], ν = [v; ω] body (6), q_arm (n_arm) [rad],
         f (n_thr) thruster forces [N]]
    u = [f_cmd (n_thr) [N], q̇_cmd (n_arm) [rad/s]]

n_arm and n_thr (and the joint and thruster names, in chain and allocation order) come from the
:class:`~robot_model.description.UvmsDescription` that the
:class:`~robot_model.pinocchio_model.UvmsModel` was built from: for the reference robot (4 joints,
5 thrusters) nx = 21 and nu = 9. Every slice of a state or an input in :mod:`uvms_opt.nmpc` (and
the feasibility NLP that reuses its OCP) is taken from here.
"""

from __future__ import annotations

import dataclasses

from robot_model.pinocchio_model import UvmsModel
from uvms_opt.errors import ControllerError

N_VEHICLE = 12
"""The vehicle's part of the state: position (3), roll–pitch–yaw (3), body velocity (6)."""
YAW = 5
"""Index of the yaw ψ in the state."""
YAW_RATE = 11
"""Index of the body yaw rate r in the state."""


@dataclasses.dataclass(frozen=True)
class StateLayout:
    """Named slices of the NMPC's state x and input u (module docstring).

    Args:
        joint_names: The arm joints, in chain order (n_arm of them).
        thruster_names: The thrusters, in allocation order (n_thr of them).
    """

    joint_names: tuple[str, ...]
    thruster_names: tuple[str, ...]

    position = slice(0, 3)
    rpy = slice(3, 6)
    roll_pitch = slice(3, 5)
    velocity = slice(6, 12)
    linear_velocity = slice(6, 9)
    angular_velocity = slice(9, 12)

    def __post_init__(self) -> None:
        if not self.thruster_names:
            raise ControllerError(
                "nmpc: the robot description has no thrusters; the prediction model needs at "
                "least one to act on the vehicle"
            )
        if not self.joint_names:
            raise ControllerError(
                "nmpc: the robot description has no arm joints; the OCP tracks the tool of an arm"
            )

    @classmethod
    def of(cls, uvms: UvmsModel) -> StateLayout:
        """The layout of a robot model (its arm's joints, its description's thrusters)."""
        return cls(tuple(uvms.arm_joint_names), tuple(uvms.description.thruster_names))

    @property
    def n_arm(self) -> int:
        """Arm joints."""
        return len(self.joint_names)

    @property
    def n_thr(self) -> int:
        """Thrusters."""
        return len(self.thruster_names)

    @property
    def nx(self) -> int:
        """State size, 12 + n_arm + n_thr."""
        return N_VEHICLE + self.n_arm + self.n_thr

    @property
    def nu(self) -> int:
        """Input size, n_thr + n_arm."""
        return self.n_thr + self.n_arm

    @property
    def q_arm(self) -> slice:
        """The arm's joint angles in x."""
        return slice(N_VEHICLE, N_VEHICLE + self.n_arm)

    @property
    def thrust(self) -> slice:
        """The achieved thruster forces in x."""
        return slice(N_VEHICLE + self.n_arm, self.nx)

    @property
    def thrust_command(self) -> slice:
        """The thruster force commands in u."""
        return slice(0, self.n_thr)

    @property
    def arm_rate_command(self) -> slice:
        """The arm's joint velocity commands in u."""
        return slice(self.n_thr, self.nu)

    @property
    def state_labels(self) -> tuple[str, ...]:
        """One label per entry of x, e.g. ``q_arm[slew]``, ``thrust[sway]`` (for messages)."""
        vehicle = ("x", "y", "z", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r")
        return (
            *vehicle,
            *(f"q_arm[{n}]" for n in self.joint_names),
            *(f"thrust[{n}]" for n in self.thruster_names),
        )

    @property
    def input_labels(self) -> tuple[str, ...]:
        """One label per entry of u."""
        return (
            *(f"thrust_command[{n}]" for n in self.thruster_names),
            *(f"arm_rate_command[{n}]" for n in self.joint_names),
        )

    def split_state(self, x):
        """Named views of a state vector (CasADi or NumPy): position, rpy, nu, q_arm, thrust."""
        return {
            "position": x[self.position],
            "rpy": x[self.rpy],
            "nu": x[self.velocity],
            "q_arm": x[self.q_arm],
            "thrust": x[self.thrust],
        }

    def split_input(self, u):
        """Named views of an input vector: thrust_command, arm_rate_command."""
        return {
            "thrust_command": u[self.thrust_command],
            "arm_rate_command": u[self.arm_rate_command],
        }
