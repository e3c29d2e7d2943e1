"""Another robot through the proving ground: ``[robot] arm`` and ``thrusters`` (issue 17, item 6).

A UR5 of example-robot-data carrying the V-tool, on the eight-thruster GIRONA 500, runs the
valve-turning task under a current with the whole-body controllers; the thesis baselines, written
for the ECA ARM 5E Micro, refuse it with a message.
"""

import dataclasses

import numpy as np
import pytest

from scenarios import (
    RobotConfig,
    ScenarioError,
    load_catalogue,
    run_episode,
    scenario_from_dict,
    with_robot,
)

UR5_JOINTS = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
NMPC_UR5 = {"arm_velocity_weight": 0.8, "contact_arm_velocity_weight": 80.0}
"""nmpc's arm effort weights are on q̇/q̇_max: the UR5's joints are 9× faster than the ECA's
(3.14 vs 0.35 rad/s), so the same absolute penalty is the defaults × 9² (with the defaults
the arm chatters at its velocity limits and the F/T's inertial reading fakes a contact)."""


def test_the_robot_section_chooses_arm_and_thrusters():
    s = load_catalogue("other_robot")
    assert s.robot == RobotConfig("ur5", "girona500_8")
    d = s.robot.description()
    assert d.mounted_arm == "ur5" and len(d.thrusters) == 8
    assert len(s.start.joint_angles_deg) == 6 and s.start.joint_half_range_deg == (2.0,) * 6
    assert "robot" in s.to_dict() and "robot" not in load_catalogue("calm").to_dict()


def test_bad_robot_values_name_the_key():
    with pytest.raises(ScenarioError, match=r"s.toml: robot.arm = 'ur55': must be one of.*ur5"):
        scenario_from_dict({"robot": {"arm": "ur55"}}, "s.toml")
    with pytest.raises(ScenarioError, match=r"robot.thrusters = 'six'.*girona500_8"):
        scenario_from_dict({"robot": {"thrusters": "six"}}, "s.toml")
    with pytest.raises(ScenarioError, match=r"expected 6 angles \(shoulder_pan_joint"):
        scenario_from_dict(
            {"robot": {"arm": "ur5"}, "start": {"joint_angles_deg": [0.0] * 4}}, "s.toml"
        )
    with pytest.raises(ScenarioError, match=r"robot.arm = 'z1': .*cannot hold the tool"):
        scenario_from_dict({"robot": {"arm": "z1"}}, "s.toml")


def test_given_start_angles_are_kept():
    given = [0.0, -90.0, 90.0, 0.0, 90.0, 0.0]
    s = scenario_from_dict({"robot": {"arm": "ur5"}, "start": {"joint_angles_deg": given}})
    assert s.start.joint_angles_deg == tuple(given)


@pytest.mark.parametrize("controller", ["uncoupled", "tpik", "extended"])
def test_the_eca_baselines_refuse_another_arm(controller):
    with pytest.raises(ScenarioError, match=rf"controller '{controller}'.*'ur5'.*use hqp or nmpc"):
        run_episode(load_catalogue("other_robot"), controller, seed=0)


def test_hqp_turns_a_valve_with_another_arm_and_layout_under_a_current():
    r = run_episode(load_catalogue("other_robot"), seed=0)
    assert r.metrics.jet_power_percent > 10.0  # the low band's jet
    assert r.outcome == "S", r.reason
    assert r.metrics.valve_angle_deg > 85.0
    log = r.log
    for joint in UR5_JOINTS:
        assert f"joint_angles_rad[{joint}]" in log.columns
    assert log.block("command_thrust_n").shape == (log.n, 8)
    assert "thrust_n[sway_bow]" in log.columns


@pytest.mark.slow
def test_nmpc_pushes_and_turns_with_another_arm_under_a_current():
    """nmpc reaches the valve and turns it (here it loses the contact in the turn, under the
    jet: recorded as it is, like every regression case)."""
    r = run_episode(load_catalogue("other_robot"), "nmpc", seed=0, controller_params=NMPC_UR5)
    assert "turn" in r.metrics.stage_times_s, r.reason
    assert "valve" in r.metrics.peak_contact_pair
    assert r.outcome in ("S", "F")


@pytest.mark.slow
def test_nmpc_turns_a_valve_with_another_arm_in_calm_water():
    s = with_robot(load_catalogue("calm"), RobotConfig("ur5"))
    r = run_episode(s, "nmpc", seed=0, controller_params=NMPC_UR5)
    assert r.outcome == "S", r.reason
    assert np.isfinite(r.metrics.ee_distance_to_demo_end_m)


def test_with_robot_gives_another_arm_its_start():
    s = with_robot(load_catalogue("calm"), RobotConfig("panda"))
    assert len(s.start.joint_angles_deg) == 7
    assert dataclasses.replace(s, robot=RobotConfig()).robot.arm == "eca_5e_micro"
