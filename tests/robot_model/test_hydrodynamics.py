import dataclasses

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from robot_model import (
    MujocoHydrodynamics,
    UvmsModel,
    VehicleHydrodynamics,
    build_mjcf,
    default_description,
    split_added_mass,
)
from robot_model.conventions import (
    mujoco_qpos_from_pinocchio,
    mujoco_qvel_from_pinocchio,
    pinocchio_q_from_mujoco,
    quat_xyzw_to_matrix,
)
from robot_model.python_plant import PythonPlant

WORKING_POSTURE_RAD = np.radians([0.0, 40.0, 50.0, 0.0])
velocity6 = arrays(np.float64, 6, elements=st.floats(-5.0, 5.0, allow_nan=False))


@pytest.fixture(scope="module")
def hydro():
    return VehicleHydrodynamics(default_description().vehicle)


@given(velocity6)
def test_damping_dissipates_energy_for_every_velocity(nu_r):
    hydro = VehicleHydrodynamics(default_description().vehicle)
    power = nu_r @ hydro.damping_force(nu_r)
    assert power >= 0.0
    if np.linalg.norm(nu_r) > 1e-6:
        assert power > 0.0


@given(velocity6)
def test_added_mass_coriolis_is_workless(nu_r):
    hydro = VehicleHydrodynamics(default_description().vehicle)
    c = hydro.added_mass_coriolis_matrix(nu_r)
    assert np.allclose(c, -c.T)
    assert np.allclose(c @ nu_r, hydro.added_mass_coriolis(nu_r), atol=1e-9)
    assert abs(nu_r @ hydro.added_mass_coriolis(nu_r)) < 1e-9


def test_added_mass_is_symmetric_positive_definite(hydro):
    m = hydro.added_mass_matrix
    assert np.allclose(m, m.T)
    assert np.linalg.eigvalsh(m).min() > 0


@pytest.mark.parametrize(("axis", "index"), [(0, 3), (1, 4)])
def test_restoring_moment_brings_roll_and_pitch_back(axis, index):
    uvms = UvmsModel()
    for tilt in (-0.4, -0.1, 0.1, 0.4):
        rpy = [0.0, 0.0, 0.0]
        rpy[axis] = tilt
        level = uvms.restoring_generalized_force(
            uvms.configuration((0, 0, -2), (0, 0, 0), WORKING_POSTURE_RAD)
        )
        g = uvms.restoring_generalized_force(
            uvms.configuration((0, 0, -2), rpy, WORKING_POSTURE_RAD)
        )
        # g is on the left-hand side: the righting moment is −g, opposite to the tilt.
        assert np.sign(-(g[index] - level[index])) == -np.sign(tilt)


def _mujoco_run(description, q0, v0, current, duration_s):
    model = mujoco.MjModel.from_xml_string(build_mjcf(description))
    data = mujoco.MjData(model)
    uvms = UvmsModel(description)
    data.qpos[:] = mujoco_qpos_from_pinocchio(q0, uvms.arm_continuous)
    data.qvel[:] = mujoco_qvel_from_pinocchio(v0, q0[3:7])
    data.act[len(description.thrusters) :] = uvms.joint_angles(q0)
    mujoco.mj_forward(model, data)
    hydro = MujocoHydrodynamics(model, description)
    samples = []
    while data.time < duration_s - 1e-9:
        hydro.apply(data, current)
        mujoco.mj_step(model, data)
        samples.append(pinocchio_q_from_mujoco(data.qpos, uvms.arm_continuous))
    assert data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number == 0
    return np.array(samples)


def _rotational_added_mass_beyond_a_rigid_body():
    """A mismatch draw of ±20 % per axis that breaks J_x + J_y ≥ J_z (0.8, 0.8, 1.2 ×)."""
    d = default_description()
    a = np.asarray(d.vehicle.added_mass) * [1, 1, 1, 0.8, 0.8, 1.2]
    assert a[3] + a[4] < a[5]
    return dataclasses.replace(d, vehicle=dataclasses.replace(d.vehicle, added_mass=tuple(a)))


def test_rotational_added_inertia_a_rigid_body_cannot_carry_is_split_off():
    d = _rotational_added_mass_beyond_a_rigid_body()
    a = np.asarray(d.vehicle.added_mass)
    split = split_added_mass(a)
    body = split.rotational_kgm2
    assert body[0] + body[1] >= body[2]
    np.testing.assert_allclose(body + split.rotational_remainder_kgm2, a[3:], rtol=1e-12)
    assert split.rotational_remainder_kgm2[2] > 0
    mujoco.MjModel.from_xml_string(build_mjcf(d))  # compiles (it did not before)
    nominal = split_added_mass(np.asarray(default_description().vehicle.added_mass))
    assert not nominal.rotational_remainder_kgm2.any()


def test_the_split_holds_bit_for_bit_where_mujoco_checks_it():
    """A drawn plant (mission attempt seed 782541189) whose clamped yaw inertia came out
    7e-15 above roll + pitch when computed as sum − yaw: MuJoCo refused the MJCF."""
    rotational = (13.75706822663871, 22.45732803447466, 36.21439626111338 + 1.0)
    split = split_added_mass(np.array([10.0, 10.0, 10.0, *rotational]))
    a, b, c = split.rotational_kgm2
    assert a + b >= c


@pytest.mark.slow
@pytest.mark.parametrize("case", ["nominal", "rotational remainder"])
def test_free_decay_in_mujoco_agrees_with_the_python_model(case):
    """Tolerance: 1 cm in position and 5 mrad in attitude over 20 s of decay from 0.5 m/s.

    The Python plant uses diag(M_A) whole; MuJoCo carries part of it as rigid inertia and applies
    the rest explicitly, so the second case checks the explicit rotational remainder.
    """
    d = default_description() if case == "nominal" else _rotational_added_mass_beyond_a_rigid_body()
    uvms = UvmsModel(d)
    q0 = uvms.configuration((0, 0, -2), (0.15, -0.1, 0.0), WORKING_POSTURE_RAD)
    v0 = np.zeros(uvms.nv)
    v0[:6] = [0.5, 0.2, -0.1, 0.1, 0.05, 0.2]
    current = np.array([0.1, -0.05, 0.0])
    duration = 20.0
    mj = _mujoco_run(d, q0, v0, current, duration)
    plant = PythonPlant(uvms, dt_s=0.002)
    plant.reset(q0, v0)
    py = []
    for _ in range(len(mj) // 50):
        plant.step(np.zeros(5), np.zeros(4), current, 0.1)
        py.append(plant.q.copy())
    py = np.array(py)
    mj = mj[49::50][: len(py)]
    assert np.abs(py[-1, :3] - q0[:3]).max() > 1.0  # it did travel
    assert np.abs(mj[:, :3] - py[:, :3]).max() < 0.01
    for a, b in zip(mj, py, strict=True):
        r = quat_xyzw_to_matrix(a[3:7]).T @ quat_xyzw_to_matrix(b[3:7])
        assert np.linalg.norm(pin.log3(r)) < 5e-3


def test_neutral_configuration_drifts_less_than_5_mm_in_60_s():
    d = default_description()
    uvms = UvmsModel(d)
    q0 = uvms.configuration((0, 0, -2), (0, 0, 0), WORKING_POSTURE_RAD)
    samples = _mujoco_run(d, q0, np.zeros(uvms.nv), np.zeros(3), 60.0)
    drift = np.linalg.norm(samples[:, :3] - q0[:3], axis=1).max()
    assert drift < 0.005


def test_buoyancy_offset_makes_the_vehicle_rise():
    """Control for the drift test: a 1 % buoyancy excess is not neutral and is detected."""
    d = default_description()
    positive = dataclasses.replace(
        d,
        vehicle=dataclasses.replace(
            d.vehicle, displaced_volume_m3=d.vehicle.displaced_volume_m3 * 1.01
        ),
    )
    uvms = UvmsModel(positive)
    q0 = uvms.configuration((0, 0, -2), (0, 0, 0), WORKING_POSTURE_RAD)
    samples = _mujoco_run(positive, q0, np.zeros(uvms.nv), np.zeros(3), 10.0)
    assert samples[-1, 2] - q0[2] > 0.05
