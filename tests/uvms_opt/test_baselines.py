"""Each thesis baseline reproduces its equation on a hand-checked example."""

import math

import numpy as np
import pinocchio as pin
import pytest

from robot_model import GeometricIk, ThrusterSet
from uvms_opt import CommandStatus, ControllerError, Reference, ReferenceMode, make_controller
from uvms_opt.baselines import (
    CascadedVehicleController,
    clamped_task_priority,
    joint_limit_criterion,
    pose_error_body,
    weighted_task_priority,
)
from uvms_opt.baselines.arm_control import check_joint_command
from uvms_opt.baselines.common import BASELINE_PARAMS, VelocityCommand
from uvms_opt.params import parse_table


def test_pose_error_in_the_body_frame_eqs_4_17_to_4_19():
    e = pose_error_body(
        np.array([1.0, 2.0, -5.0]), math.pi / 2, np.array([2.0, 2.0, -4.0]), -math.pi + 0.1
    )
    # d = (1, 0, 1); R(π/2)ᵀ d_xy = (0, −1); e_ψ = wrap(−π + 0.1 − π/2) = π/2 + 0.1
    np.testing.assert_allclose(e, [0.0, -1.0, 1.0, math.pi / 2 + 0.1], atol=1e-12)


def test_velocity_controller_is_pid_plus_model_feedforward_eq_4_20(uvms):
    params = parse_table(
        "t",
        {
            "velocity_kp": [100.0, 200.0, 300.0, 40.0],
            "velocity_ki": [10.0, 20.0, 30.0, 4.0],
        },
        BASELINE_PARAMS,
    )
    veh = uvms.description.vehicle
    ctl = CascadedVehicleController(params, veh, ThrusterSet(uvms.description))
    request = np.array([0.2, -0.1, 0.05, 0.1])
    nu = np.array([0.1, 0.0, 0.0, 0.3, -0.2, 0.05])
    wrench = ctl.wrench(request, nu, 0.1)
    e = np.array([0.1, -0.1, 0.05, 0.05])
    pid = np.array([100, 200, 300, 40]) * e + np.array([10, 20, 30, 4]) * e * 0.1
    lin = np.array(veh.linear_damping)[[0, 1, 2, 5]]
    quad = np.array(veh.quadratic_damping)[[0, 1, 2, 5]]
    model = (lin + quad * np.abs(request)) * request
    np.testing.assert_allclose(wrench[[0, 1, 2, 5]], pid + model, rtol=1e-12)
    assert wrench[3] == 0.0 and wrench[4] == 0.0
    # Surge by hand: 10 + 0.1 + (31.1 + 103.667·0.2)·0.2 with the description's coefficients.
    assert wrench[0] == pytest.approx(10.1 + (lin[0] + quad[0] * 0.2) * 0.2)


def test_allocation_scales_uniformly_into_the_limits(uvms):
    ctl = CascadedVehicleController(
        parse_table("t", {}, BASELINE_PARAMS),
        uvms.description.vehicle,
        ThrusterSet(uvms.description),
    )
    wrench = np.array([300.0, 0.0, 0.0, 0.0, 0.0, 20.0])
    result, demand = ctl.allocate(wrench)
    assert np.max(np.abs(demand)) > 100.0
    np.testing.assert_allclose(result.forces_n, demand / (np.max(np.abs(demand)) / 100.0))
    assert np.max(np.abs(result.forces_n)) == pytest.approx(100.0)


def arm_rows_by_finite_differences(uvms, q, target_rotation):
    """x, y, z (target frame) and roll (tool z) rates per arm joint, by FK differences."""
    eps = 1e-7
    base = uvms.frame_placement(q, "ee")
    cols = []
    for k in range(4):
        dv = np.zeros(uvms.nv)
        dv[6 + k] = eps
        moved = uvms.frame_placement(pin.integrate(uvms.model, q, dv), "ee")
        lin = target_rotation.T @ (moved.translation - base.translation) / eps
        ang = pin.log3(base.rotation.T @ moved.rotation) / eps
        cols.append([*lin, ang[2]])
    return np.array(cols).T


def test_uncoupled_arm_is_the_jacobian_pseudo_inverse_eq_4_31(uvms, scene):
    q = scene.start_configuration(uvms)
    state = scene.state_of(uvms, q, np.zeros(uvms.nv))
    dofs = scene.dofs_of(uvms, q)
    rates = np.zeros(10)
    rates[4:8] = [0.01, -0.005, 0.004, 0.05]  # ee x, y, z, roll
    ref = Reference(
        0.0,
        scene.TARGET,
        dofs,
        rates,
        np.zeros(10),
        mask=scene.THESIS_MASK,
        mode=ReferenceMode.TRACKING,
    )
    c = make_controller("uncoupled")
    cmd = c.step(state, ref)
    jac = arm_rows_by_finite_differences(uvms, q, scene.TARGET.rotation)
    np.testing.assert_allclose(
        cmd.joint_velocities_rad_s, np.linalg.solve(jac, rates[4:8]), atol=1e-5
    )
    # The vehicle's commanded velocity is subtracted: ask the vehicle for 0.1 m/s along
    # target x (the tool rides along): the arm's request drops by the same 0.1 m/s.
    rates[0] = 0.1
    ref2 = Reference(
        0.0,
        scene.TARGET,
        dofs,
        rates,
        np.zeros(10),
        mask=scene.THESIS_MASK,
        mode=ReferenceMode.TRACKING,
    )
    cmd2 = make_controller("uncoupled").step(state, ref2)
    np.testing.assert_allclose(cmd2.info["arm_request"], rates[4:8] - [0.1, 0, 0, 0], atol=1e-9)


def test_joint_limit_check_stops_the_whole_arm_4_4_7(uvms):
    q = np.radians([0.0, 40.0, 69.9, 0.0])
    cmd, message = check_joint_command(uvms, q, np.array([0.1, -0.2, 0.3, 0.5]), 0.05)
    assert np.all(cmd == 0.0) and "elbow" in message
    ok, message = check_joint_command(uvms, q, np.array([0.1, -0.2, -0.3, 0.5]), 0.05)
    assert message == "" and np.all(ok != 0.0)
    fast, _ = check_joint_command(uvms, np.radians([0, 40, 30, 0]), np.array([0, 0, 0.7, 0]), 0.05)
    np.testing.assert_allclose(fast, [0, 0, 0.35, 0])  # scaled to the velocity limit


def test_weighted_task_priority_eq_4_33_by_hand():
    jac, k = np.array([[1.0, 1.0]]), np.array([1.0, 4.0])
    np.testing.assert_allclose(
        weighted_task_priority(jac, np.array([1.0625]), k, np.zeros(2), 0.0), [1.0, 0.0625]
    )
    # Null-space term: K⁻¹ (I − J_K⁺ J_K) ξ with ξ = (1, 0): (1/17, −1/17).
    qd = weighted_task_priority(jac, np.array([1.0625]), k, np.array([1.0, 0.0]), 1.0)
    np.testing.assert_allclose(qd, [1.0 + 1 / 17, 0.0625 - 1 / 17])
    assert jac @ qd == pytest.approx(1.0625)


def test_joint_limit_criterion_eq_4_34_by_hand():
    value, grad = joint_limit_criterion(np.array([0.5, 0.5]), np.zeros(2), np.array([1.0, 2.0]))
    assert value == pytest.approx(0.25 * 0.75)
    np.testing.assert_allclose(grad, [0.0, 0.25])


def test_tpik_realises_the_requested_tool_velocity(uvms, scene):
    q = scene.start_configuration(uvms)
    state = scene.state_of(uvms, q, np.zeros(uvms.nv))
    dofs = scene.dofs_of(uvms, q)
    rates = np.zeros(10)
    rates[4:8] = [0.01, -0.005, 0.004, 0.02]
    mask = np.zeros(10, bool)
    mask[4:8] = True
    ref = Reference(
        0.0, scene.TARGET, dofs, rates, np.zeros(10), mask=mask, mode=ReferenceMode.TRACKING
    )
    c = make_controller("tpik", {"criterion_gain": 0.0})
    cmd = c.step(state, ref)
    qdot = cmd.info["uvms_velocity"]
    v = np.zeros(uvms.nv)
    v[[0, 1, 2, 5, 6, 7, 8, 9]] = qdot
    jac = uvms.frame_jacobian(q, "ee")
    ee = uvms.frame_placement(q, "ee")
    achieved = np.concatenate([scene.TARGET.rotation.T @ jac[:3] @ v, ee.rotation.T @ jac[3:] @ v])
    np.testing.assert_allclose(achieved[[0, 1, 2, 5]], rates[4:8], atol=1e-9)
    # Vehicle weights 10× the arm's: the arm does most of the work (thesis 5.5).
    assert np.linalg.norm(qdot[:4]) < 0.2 * np.linalg.norm(qdot[4:])


def test_tpik_clamps_a_joint_at_its_margin_and_the_vehicle_takes_its_motion():
    """A 2-row task on [vehicle x, joint]: eq. 4.33 alone moves the cheap joint past its bound;
    clamped, the joint stops and the vehicle realises the task velocity."""
    jac = np.array([[1.0, 1.0], [0.0, 0.0]])
    request = np.array([0.1, 0.0])
    weights = np.array([10.0, 1.0])
    free, _ = clamped_task_priority(
        jac, request, weights, np.zeros(2), 0.0, np.array([0.0]), [-1.0], [1.0], 0.1
    )
    # Unclamped: q̇ = K⁻¹ (J K⁻¹)⁺ ẋ = K⁻² Jᵀ ẋ / (J K⁻² Jᵀ), the joint does 100/101 of it.
    np.testing.assert_allclose(free, [0.001 / 1.01, 0.1 / 1.01], atol=1e-12)
    at_bound, clamped = clamped_task_priority(
        jac, request, weights, np.zeros(2), 0.0, np.array([0.995]), [-1.0], [1.0], 0.1
    )
    np.testing.assert_allclose(at_bound, [0.1, 0.0], atol=1e-12)
    assert clamped.tolist() == [True]
    # Moving inward from the bound is not clamped.
    inward, clamped = clamped_task_priority(
        jac, -request, weights, np.zeros(2), 0.0, np.array([0.995]), [-1.0], [1.0], 0.1
    )
    np.testing.assert_allclose(inward, [-0.001 / 1.01, -0.1 / 1.01], atol=1e-12)
    assert clamped.tolist() == [False]


def test_extended_uses_the_arm_when_reachable_and_the_vehicle_otherwise(uvms, scene):
    q = scene.start_configuration(uvms)
    state = scene.state_of(uvms, q, np.zeros(uvms.nv))
    dofs = scene.dofs_of(uvms, q)
    near = dofs.copy()
    near[4] += 0.02
    ref = Reference(
        0.0,
        scene.TARGET,
        near,
        np.zeros(10),
        np.zeros(10),
        mask=scene.THESIS_MASK,
        mode=ReferenceMode.TRACKING,
    )
    c = make_controller("extended", {"joint_kp": 1.0})
    cmd = c.step(state, ref)
    assert cmd.info["ik_status"] == "solved"
    ik = GeometricIk(uvms.description).solve_world(
        scene.TARGET.to_world(near[4:7]), 0.0, state.vehicle_position_m, state.vehicle_quat_xyzw
    )
    expected = ik.joint_angles_rad - state.joint_angles_rad
    np.testing.assert_allclose(cmd.joint_velocities_rad_s, expected, atol=1e-9)  # 4.30, K_p = 1
    np.testing.assert_allclose(cmd.info["velocity_request"], 0.0, atol=1e-12)  # vehicle holds
    far = dofs.copy()
    far[6] -= 1.0  # 1 m further into the panel: out of reach
    ref = Reference(
        0.0,
        scene.TARGET,
        far,
        np.zeros(10),
        np.zeros(10),
        mask=scene.THESIS_MASK,
        mode=ReferenceMode.TRACKING,
    )
    c = make_controller("extended", {"vehicle_gain": 0.5})
    cmd = c.step(state, ref)
    assert cmd.info["ik_status"] == "unreachable"
    assert np.all(cmd.joint_velocities_rad_s[:3] == 0.0)
    ee = uvms.frame_placement(q, "ee").translation
    want = 0.5 * (scene.TARGET.to_world(far[4:7]) - ee)  # body = world here (level, heading 0)
    np.testing.assert_allclose(cmd.info["velocity_request"], [*want, 0.0], atol=1e-9)
    assert cmd.status in (CommandStatus.OK, CommandStatus.DEGRADED)


def test_parameters_are_validated_with_the_valid_keys_listed():
    with pytest.raises(ControllerError, match=r"valid keys: .*velocity_kp"):
        make_controller("uncoupled", {"velocity_gain": 1.0})
    with pytest.raises(ControllerError, match="expected 4 numbers"):
        make_controller("uncoupled", {"pose_kp": [1.0, 2.0]})
    with pytest.raises(ControllerError, match=r"valid keys: .*ee_pose"):
        make_controller("hqp", {"tasks": {"end_effector": {}}})
    with pytest.raises(ControllerError, match="valid choices: strict, weighted"):
        make_controller("hqp", {"priorities": "lexicographic"})
    with pytest.raises(ControllerError, match="valid keys: model, dt_s"):
        make_controller("tpik", None, horizon=3)
    with pytest.raises(ControllerError, match=r"valid controllers: .*hqp"):
        make_controller("qp")


def test_closed_loop_velocity_command_integrates_the_acceleration_with_anti_windup():
    cmd = VelocityCommand(lead_limit=0.2)
    rates = np.array([0.1, 0.0])
    np.testing.assert_allclose(cmd.step(rates, np.array([1.0, -1.0]), 0.1), [0.2, -0.1])
    # The robot did not follow: the command keeps what it has not achieved (no re-basing).
    np.testing.assert_allclose(cmd.step(rates, np.array([1.0, -1.0]), 0.1), [0.3, -0.2])
    # Its lead over the measured rate is bounded ...
    np.testing.assert_allclose(cmd.step(rates, np.array([1.0, -1.0]), 0.1), [0.3, -0.2])
    # ... and a held DOF's lead may shrink but not grow.
    held = cmd.step(rates, np.array([1.0, 1.0]), 0.1, hold=np.array([True, True]))
    np.testing.assert_allclose(held, [0.3, -0.1])
    cmd.reset()
    np.testing.assert_allclose(cmd.step(rates, np.zeros(2), 0.1), rates)


def test_velocity_pid_integrates_only_towards_zero_while_the_thrusters_saturate(uvms):
    ctl = CascadedVehicleController(
        parse_table("t", {}, BASELINE_PARAMS),
        uvms.description.vehicle,
        ThrusterSet(uvms.description),
    )
    pid = ctl.velocity_pid
    pid(np.array([0.1, 0.0, 0.0, 0.0]), 1.0)
    pid(np.array([0.1, -0.1, 0.0, 0.0]), 1.0, hold=True)
    np.testing.assert_allclose(pid.integral, [0.1, -0.1, 0.0, 0.0])
    pid(np.array([-0.05, -0.1, 0.0, 0.0]), 1.0, hold=True)
    np.testing.assert_allclose(pid.integral, [0.05, -0.1, 0.0, 0.0])
    ctl.allocate(np.array([30.0, 0.0, 0.0, 0.0, 0.0, 0.0]))
    assert not ctl.saturated
    ctl.allocate(np.array([0.0, 150.0, 0.0, 0.0, 0.0, 0.0]))  # one sway thruster of 100 N
    assert ctl.saturated


def test_extended_closed_loop_carries_the_tool_at_the_dmp_velocity(uvms, scene):
    q = scene.start_configuration(uvms)
    state = scene.state_of(uvms, q, np.zeros(uvms.nv))
    dofs = scene.dofs_of(uvms, q)
    acc = np.zeros(10)
    acc[4:7] = [0.2, -0.1, 0.1]  # ee x, y, z [m/s²]: from rest, the command is ẍ dt
    ref = Reference(0.0, scene.TARGET, dofs, np.zeros(10), acc, mask=scene.THESIS_MASK)
    c = make_controller("extended", dt_s=0.1)
    cmd = c.step(state, ref)
    assert cmd.info["arm_reaches"]
    jac = arm_rows_by_finite_differences(uvms, q, scene.TARGET.rotation)
    np.testing.assert_allclose(jac[:3] @ cmd.joint_velocities_rad_s, acc[4:7] * 0.1, atol=1e-3)


def test_extended_hands_over_to_the_vehicle_before_a_joint_stop(uvms, scene):
    q = uvms.configuration(scene.VEHICLE_START, (0.0, 0.0, 0.0), np.radians([0.0, 40.0, 69.0, 0.0]))
    state = scene.state_of(uvms, q, np.zeros(uvms.nv))
    dofs = scene.dofs_of(uvms, q)
    ref = Reference(
        0.0,
        scene.TARGET,
        dofs,
        np.zeros(10),
        np.zeros(10),
        mask=scene.THESIS_MASK,
        mode=ReferenceMode.TRACKING,
    )
    cmd = make_controller("extended").step(state, ref)
    assert cmd.info["ik_status"] == "solved"  # the elbow's 69° is within its 70° limit ...
    assert not cmd.info["arm_reaches"]  # ... but inside the 2° margin: the vehicle moves
    assert np.all(cmd.joint_velocities_rad_s[:3] == 0.0)
    reach = make_controller("extended", {"workspace_margin_deg": 0.5}).step(state, ref)
    assert reach.info["arm_reaches"]
