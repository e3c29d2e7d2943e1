import functools
import importlib.metadata

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from robot_model import RobotModelError, UvmsModel, build_mjcf, split_added_mass
from robot_model.arm_catalogue import ECA_ARM, EXTERNAL_ARMS, arm_names
from robot_model.casadi_kinematics import CasadiKinematics
from robot_model.conventions import mujoco_qpos_from_pinocchio, quat_xyzw_to_matrix
from robot_model.dynamics import UvmsDynamics
from robot_model.external_arms import build_uvms, build_uvms_mjcf, example_robot_data_dir

ARMS = arm_names()
FRAMES = ("ee", "ft_sensor", "arm_base", "camera")


@functools.cache
def built(name):
    uvms = build_uvms(name)
    return uvms, mujoco.MjModel.from_xml_string(build_uvms_mjcf(name))


def random_configuration(uvms, rng):
    lo = np.where(uvms.arm_bounded, uvms.arm_lower_rad, -np.pi)
    hi = np.where(uvms.arm_bounded, uvms.arm_upper_rad, np.pi)
    angles = rng.uniform(lo, hi)
    rpy = rng.uniform([-np.pi, -1.5, -np.pi], [np.pi, 1.5, np.pi])
    return uvms.configuration(rng.uniform(-5, 5, 3), rpy, angles), angles


def urdf_chain_mass(name):
    arm = EXTERNAL_ARMS[name]
    full = pin.buildModelFromUrdf(str(example_robot_data_dir() / arm.urdf))
    return full, sum(full.inertias[j].mass for j in range(full.njoints))


def test_example_robot_data_is_located():
    folder = example_robot_data_dir()
    assert folder.is_dir()
    for arm in EXTERNAL_ARMS.values():
        assert (folder / arm.urdf).is_file()


def test_missing_example_robot_data_says_how_to_install(monkeypatch):
    def missing(name):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "distribution", missing)
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    monkeypatch.delenv("CMAKE_PREFIX_PATH", raising=False)
    with pytest.raises(RobotModelError, match="pip install example-robot-data"):
        example_robot_data_dir.__wrapped__()


def test_eca_by_name_is_the_reference_model(uvms):
    by_name = build_uvms(ECA_ARM)
    assert (by_name.nq, by_name.nv, by_name.arm_joint_names) == (
        uvms.nq,
        uvms.nv,
        uvms.arm_joint_names,
    )
    q = uvms.configuration((1, 2, 3), (0.1, 0.2, 0.3), (0.2, 0.5, 0.1, 1.0))
    assert by_name.frame_placement(q, "ee").isApprox(uvms.frame_placement(q, "ee"), 1e-15)
    assert build_uvms_mjcf(ECA_ARM) == build_mjcf()


@pytest.mark.parametrize("name", ARMS)
def test_model_builds_with_the_uvms_api(name, rng):
    uvms, mj_model = built(name)
    assert set(uvms.frame_names) == {"vehicle", "arm_base", "camera", "ft_sensor", "ee"}
    assert uvms.nv == 6 + uvms.n_arm == mj_model.nv
    assert uvms.nq == 7 + uvms.n_arm + sum(uvms.arm_continuous)
    if name != ECA_ARM:
        full, _ = urdf_chain_mass(name)
        revolute = [
            full.names[j]
            for j in range(1, full.njoints)
            if full.joints[j].shortname().startswith("JointModelR")
        ]
        assert set(uvms.arm_joint_names) <= set(revolute)
        assert uvms.n_arm >= 6
    q, angles = random_configuration(uvms, rng)
    assert np.allclose(uvms.joint_angles(q), angles)
    assert mj_model.nu == 5 + uvms.n_arm


@pytest.mark.parametrize("name", ARMS)
def test_mujoco_frames_match_pinocchio(name, rng):
    uvms, mj_model = built(name)
    data = mujoco.MjData(mj_model)
    worst = 0.0
    for _ in range(50):
        q, _ = random_configuration(uvms, rng)
        data.qpos[:] = mujoco_qpos_from_pinocchio(q, uvms.arm_continuous)
        mujoco.mj_kinematics(mj_model, data)
        pin.framesForwardKinematics(uvms.model, uvms.data, q)
        for frame in FRAMES:
            pose = uvms.data.oMf[uvms.frame_id(frame)]
            site = data.site(frame)
            worst = max(worst, np.abs(site.xpos - pose.translation).max())
            worst = max(worst, np.abs(site.xmat.reshape(3, 3) - pose.rotation).max())
    assert worst < 1e-9


@pytest.mark.parametrize("name", ARMS)
def test_mujoco_inertia_and_restoring_forces_match_pinocchio(name, rng, description):
    uvms, mj_model = built(name)
    data = mujoco.MjData(mj_model)
    dyn = UvmsDynamics(uvms)
    remainder = split_added_mass(np.asarray(description.vehicle.added_mass)).remainder_kg
    for _ in range(5):
        q, _ = random_configuration(uvms, rng)
        data.qpos[:] = mujoco_qpos_from_pinocchio(q, uvms.arm_continuous)
        data.qvel[:] = 0.0
        mujoco.mj_forward(mj_model, data)
        m_mj = np.zeros((mj_model.nv, mj_model.nv))
        mujoco.mj_fullM(mj_model, data, m_mj)
        # MuJoCo's free-joint linear velocity is in the world frame: v_mj = T v_pin.
        t = np.eye(uvms.nv)
        t[:3, :3] = quat_xyzw_to_matrix(q[3:7])
        m_pin_coords = t.T @ m_mj @ t
        m_pin_coords[:3, :3] += np.diag(remainder)
        assert np.abs(m_pin_coords - dyn.mass_matrix(q)).max() < 1e-6
        # Weight minus buoyancy: MuJoCo's gravity bias less its gravcomp forces.
        restoring_mj = t.T @ (data.qfrc_bias - data.qfrc_gravcomp)
        # (1e-4 N: MuJoCo carries the vehicle's buoyancy as a 1e-6 kg body's gravcomp ≈ 1e9.)
        assert np.abs(restoring_mj - uvms.restoring_generalized_force(q)).max() < 1e-4


@pytest.mark.parametrize("name", sorted(EXTERNAL_ARMS))
def test_masses_ballast_and_limits(name, description):
    uvms, mj_model = built(name)
    _, urdf_mass = urdf_chain_mass(name)
    arm_mass = pin.computeTotalMass(uvms.model) - description.vehicle.mass_kg
    chain_mass = arm_mass - description.arm.tool.mass_kg
    # The chain without grippers or fingers; the UR URDFs have nothing else with mass.
    assert 0 < chain_mass <= urdf_mass + 1e-9
    if name.startswith("ur"):
        assert chain_mass == pytest.approx(urdf_mass)
    buoyant_arm = pin.computeTotalMass(uvms.buoyancy_model) - (
        description.water_density_kg_m3 * description.vehicle.displaced_volume_m3
    )
    assert arm_mass - buoyant_arm == pytest.approx(description.arm.mass_in_water_kg)
    mj_mass = sum(mj_model.body_mass) - mj_model.body("vehicle_added_mass").mass[0]
    assert mj_mass == pytest.approx(description.vehicle.mass_kg + arm_mass)
    for joint in uvms.arm_joints:
        j = mj_model.joint(joint.name)
        assert bool(j.limited[0]) == (not joint.continuous)
        if not joint.continuous:
            assert np.allclose(j.range, [joint.lower_rad, joint.upper_rad])
        act = mj_model.actuator(joint.name)
        assert np.allclose(act.ctrlrange, [-joint.velocity_limit_rad_s, joint.velocity_limit_rad_s])
        assert np.allclose(act.forcerange, [-joint.effort_limit_nm, joint.effort_limit_nm])


@pytest.mark.parametrize("name", ["ur5", "kinova"])
def test_casadi_graph_of_an_external_arm(name, rng):
    uvms, _ = built(name)
    kin = CasadiKinematics(uvms)
    for _ in range(20):
        q, _ = random_configuration(uvms, rng)
        values = kin.evaluate(q)
        pose = uvms.frame_placement(q, "ee")
        assert np.abs(values["ee_position"].ravel() - pose.translation).max() < 1e-10
        assert np.abs(values["ee_rotation"] - pose.rotation).max() < 1e-10
        assert np.abs(values["ee_jacobian"] - uvms.frame_jacobian(q, "ee")).max() < 1e-10


def test_external_arm_steps_in_mujoco():
    uvms, mj_model = built("ur5")
    data = mujoco.MjData(mj_model)
    q = uvms.configuration(joint_angles_rad=(0.3, -1.0, 1.2, 0.0, 0.5, 0.0))
    data.qpos[:] = mujoco_qpos_from_pinocchio(q, uvms.arm_continuous)
    data.act[5:] = data.qpos[7:]  # servo references start at the pose
    for _ in range(200):
        mujoco.mj_step(mj_model, data)
    assert np.all(np.isfinite(data.qpos))
    assert (
        np.abs(data.qpos[7:] - mujoco_qpos_from_pinocchio(q, uvms.arm_continuous)[7:]).max() < 0.05
    )


def test_unknown_arm_lists_the_choices():
    with pytest.raises(RobotModelError, match=r"unknown arm 'ur42'.*eca_5e_micro.*panda.*ur5"):
        build_uvms("ur42")
    with pytest.raises(RobotModelError, match=r"unknown arm 'ur42'.*kinova.*z1"):
        build_uvms_mjcf("ur42")


def test_from_models_checks_the_frames(description):
    uvms = UvmsModel(description)
    model = pin.Model()
    model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "vehicle")
    with pytest.raises(RobotModelError, match=r"missing frames.*ee"):
        UvmsModel.from_models(description, model, model, uvms.arm_joints)
