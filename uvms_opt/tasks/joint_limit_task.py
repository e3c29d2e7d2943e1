"""Joint-limit distance task: push bounded joints back inside a margin from their limits.

For a bounded joint closer than ``margin_rad`` to a limit the error is the distance to the
margin's edge, e_i = (q_min + m − q_i) > 0 or (q_max − m − q_i) < 0, with a* = k_p e − k_d q̇ on
those joints only (J = selection of the arm joint). The hard bounds of
:mod:`uvms_opt.limits.joint_limits` guarantee the limits; this task keeps a distance from them.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from robot_model.pinocchio_model import UvmsModel
from uvms_opt.params import Param
from uvms_opt.tasks.base import StepInputs, Task, TaskTerms


class JointLimitDistanceTask(Task):
    """Keep bounded joints ``margin_rad`` away from their limits."""

    PARAMS: ClassVar[dict[str, Param]] = {
        "kp": Param(4.0, minimum=0.0, doc="stiffness [1/s²]"),
        "kd": Param(4.0, minimum=0.0, doc="damping [1/s]"),
        "margin_rad": Param(0.1, strictly_positive=True, doc="distance kept from a limit [rad]"),
    }

    def __init__(self, name: str, params: dict, uvms: UvmsModel) -> None:
        super().__init__(name, params, uvms)
        self.margin = float(params["margin_rad"])
        self.bounded = np.asarray(uvms.arm_bounded, dtype=bool)
        # The margin's edges; ±∞ for the continuous joints, which never leave them.
        self.lower = np.where(self.bounded, uvms.arm_lower_rad + self.margin, -np.inf)
        self.upper = np.where(self.bounded, uvms.arm_upper_rad - self.margin, np.inf)
        self._jacobian = np.zeros((uvms.n_arm, uvms.nv))  # [0 | I]
        self._jacobian[:, 6:] = np.eye(uvms.n_arm)

    def evaluate(self, inputs: StepInputs) -> TaskTerms:
        """E = clip(q, edges) − q (distance to the edge inside the margin, else 0); J = [0 | I]."""
        q = inputs.model.joint_angles_rad
        err = np.minimum(np.maximum(q, self.lower), self.upper) - q
        zero = np.zeros(q.size)
        return TaskTerms(self._jacobian, err, zero, zero, zero)

    def selected_rows(self, inputs: StepInputs, terms: TaskTerms) -> np.ndarray:
        """Joints inside the margin."""
        return np.flatnonzero(terms.error != 0.0)
