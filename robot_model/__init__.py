"""What the robot *is*: the GIRONA 500 I-AUV with the ECA ARM 5E Micro, in one description.

Builds a Pinocchio model (:class:`UvmsModel`), an MJCF for MuJoCo (:func:`build_mjcf`) and a
CasADi graph (:mod:`robot_model.casadi_kinematics`), all from :func:`default_description`. Also
owns the vehicle's hydrodynamics, the thrusters and the arm's geometric IK.

Public names are imported on first use (PEP 562): ``import robot_model`` loads neither
Pinocchio, CasADi nor MuJoCo until a name that needs them is used, and
:class:`MujocoHydrodynamics` (the fluid wrench written into a MuJoCo plant) is the only one that
loads the simulator, so onboard code never needs it.
"""

from __future__ import annotations

from robot_model.lazy_exports import lazy_attributes

_EXPORTS = {
    "AllocationError": "robot_model.errors",
    "AllocationResult": "robot_model.thrusters",
    "ArmJoint": "robot_model.description",
    "ArmLink": "robot_model.description",
    "ArmParams": "robot_model.description",
    "ArmTarget": "robot_model.ik",
    "CasadiKinematics": "robot_model.casadi_kinematics",
    "DHRow": "robot_model.description",
    "ECA_ARM": "robot_model.arm_catalogue",
    "FRAME_NAMES": "robot_model.pinocchio_model",
    "GeometricIk": "robot_model.ik",
    "IkResult": "robot_model.ik",
    "IkStatus": "robot_model.ik",
    "MujocoHydrodynamics": "robot_model.mujoco_hydro",
    "RobotModelError": "robot_model.errors",
    "Thruster": "robot_model.description",
    "ThrusterSet": "robot_model.thrusters",
    "UvmsDescription": "robot_model.description",
    "UvmsDynamics": "robot_model.dynamics",
    "UvmsError": "robot_model.errors",
    "UvmsModel": "robot_model.pinocchio_model",
    "VehicleHydrodynamics": "robot_model.hydrodynamics",
    "VehicleParams": "robot_model.description",
    "allocation_matrix": "robot_model.thrusters",
    "arm_names": "robot_model.arm_catalogue",
    "build_mjcf": "robot_model.mjcf",
    "build_uvms": "robot_model.external_arms",
    "build_uvms_mjcf": "robot_model.external_arms",
    "default_description": "robot_model.description",
    "matrix_to_quat_xyzw": "robot_model.conventions",
    "matrix_to_rpy": "robot_model.conventions",
    "mjcf_element": "robot_model.mjcf",
    "mujoco_qpos_from_pinocchio": "robot_model.conventions",
    "mujoco_qvel_from_pinocchio": "robot_model.conventions",
    "pinocchio_q_from_mujoco": "robot_model.conventions",
    "pinocchio_v_from_mujoco": "robot_model.conventions",
    "quat_xyzw_to_matrix": "robot_model.conventions",
    "robot_description": "robot_model.description",
    "rpy_to_matrix": "robot_model.conventions",
    "split_added_mass": "robot_model.hydrodynamics",
    "wrap_angle": "robot_model.conventions",
}
"""Public name → the module that defines it."""

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = lazy_attributes(__name__, _EXPORTS)
