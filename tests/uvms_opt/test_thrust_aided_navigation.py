"""The navigation filter's known acceleration input and the thrust's acceleration that feeds it."""

import numpy as np
import pytest

from robot_model.conventions import matrix_to_quat_xyzw
from robot_model.description import default_description
from robot_model.task_frames import homogeneous, panel_rotation_in_world
from scenarios import load_catalogue
from scenarios.world import panel_geometry
from uvms_opt.estimation import NavigationError, NavigationFilter
from uvms_opt.estimation.onboard import FilteredEstimator, NavigationStart, PanelPrior
from uvms_opt.estimation.thrust_acceleration import ThrustAcceleration
from uvms_opt.readings import (
    ArmReading,
    AttitudeReading,
    SensorReadings,
    ThrusterReading,
    VelocityReading,
    WrenchReading,
)


def yaw_quat(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return matrix_to_quat_xyzw(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]))


def new_filter() -> NavigationFilter:
    f = NavigationFilter.from_description(default_description())
    f.initialise(0.0, [1.0, 2.0, -5.0], 0.01 * np.eye(3), yaw_quat(0.7))
    return f


def test_a_held_acceleration_is_integrated_exactly():
    """Constant body acceleration a, constant attitude R: p = p0 + R a t²/2, v = a t."""
    f = new_filter()
    a = np.array([0.3, -0.1, 0.05])
    f.predict(0.0, yaw_quat(0.7), a)  # held from t = 0 on
    for k in range(1, 21):
        f.predict(0.1 * k, yaw_quat(0.7))
    est = f.estimate()
    rot = np.array([[np.cos(0.7), -np.sin(0.7), 0], [np.sin(0.7), np.cos(0.7), 0], [0, 0, 1]])
    np.testing.assert_allclose(est.velocity_body_m_s, a * 2.0, atol=1e-12)
    np.testing.assert_allclose(
        est.position_world_m, [1.0, 2.0, -5.0] + rot @ (0.5 * a * 4.0), atol=1e-12
    )
    with pytest.raises(NavigationError, match="acceleration_body_m_s2"):
        f.predict(2.1, yaw_quat(0.7), [np.nan, 0.0, 0.0])


def test_the_input_does_not_change_the_covariance():
    aided, plain = new_filter(), new_filter()
    for k in range(1, 11):
        aided.predict(0.1 * k, yaw_quat(0.7), [0.2 * k, 0.0, -0.1])
        plain.predict(0.1 * k, yaw_quat(0.7))
    np.testing.assert_array_equal(aided.estimate().covariance, plain.estimate().covariance)


def test_a_delayed_fix_with_inputs_equals_the_fix_on_time():
    """The input held over an interval is the same whether a fix splits it on time or late."""
    rng = np.random.default_rng(3)
    inputs = rng.normal(0.0, 0.2, (31, 3))
    on_time, late = new_filter(), new_filter()
    fix = np.array([1.05, 2.02, -4.98])
    for k in range(31):
        t = 0.1 * k
        for f in (on_time, late):
            f.predict(t, yaw_quat(0.7 + 0.01 * k), inputs[k])
            f.update_velocity(t, [0.01 * k, 0.0, 0.0])
        if k == 10:
            on_time.update_position(1.0, fix)
        if k == 20:
            result = late.update_position(1.0, fix)
            assert result.delay_s == pytest.approx(1.0) and result.replayed_events > 10
    a, b = on_time.estimate(), late.estimate()
    np.testing.assert_allclose(b.position_world_m, a.position_world_m, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.velocity_body_m_s, a.velocity_body_m_s, rtol=0, atol=1e-12)


def test_the_thrust_departure_from_its_mean_accelerates():
    """At rest (v = v̄ = 0, no damping term) the departure's acceleration is A_t Δf / M_t."""
    description = default_description()
    model = ThrustAcceleration(description, time_constant_s=5.0)
    zero = np.zeros(3)
    hold = np.array([20.0, 20.0, 0.0, 0.0, 5.0])  # what the vehicle holds against
    np.testing.assert_allclose(model.update(hold, 0.1, zero, zero), zero, atol=1e-12)
    step = hold + np.array([50.0, 50.0, 0.0, 0.0, 0.0])  # both surge thrusters +50 N
    first = model.update(step, 0.1, zero, zero)
    total = model.allocation @ np.array([50.0, 50.0, 0.0, 0.0, 0.0])
    mass = description.vehicle.mass_kg + description.arm.mass_kg + description.vehicle.added_mass[0]
    expected = total[0] * (1.0 - 0.1 / 5.1) / mass
    assert first[0] == pytest.approx(expected, rel=1e-12) and first[0] > 0.3
    for _ in range(300):  # 30 s at the new thrust: the mean catches up geometrically
        last = model.update(step, 0.1, zero, zero)
    assert last[0] == pytest.approx(first[0] * (1.0 - 0.1 / 5.1) ** 300, rel=1e-9)
    # Moving and turning: the velocity's departure from its mean is damped, and −ω × v.
    w, v = np.array([0.0, 0.0, 0.5]), np.array([0.4, 0.0, 0.0])
    turning = model.update(step, 0.1, w, v)
    v_bar = model.mean_velocity_m_s
    slope = model.linear_damping + 2.0 * model.quadratic_damping * np.abs(v_bar)
    force = model.allocation @ (step - model.mean_thrust_n) - slope * (v - v_bar)
    np.testing.assert_allclose(turning, force / model.mass_kg - np.cross(w, v), rtol=1e-12)
    assert turning[0] < 0.0 and turning[1] == pytest.approx(-0.2, rel=1e-9)
    with pytest.raises(ValueError, match="time_constant_s"):
        ThrustAcceleration(description, time_constant_s=0.0)


def _estimator(thrust_aided: bool) -> FilteredEstimator:
    from robot_model import UvmsModel

    scenario = load_catalogue("band_none")
    pose = homogeneous(panel_rotation_in_world(np.pi), np.array([3.0, 0.0, -3.0]))
    prior = PanelPrior(pose, 0.2, 0.05, (0.0,) * len(scenario.panel.valves))
    start = NavigationStart(0.0, np.array([0.0, 0.0, -3.0]), 0.1)
    return FilteredEstimator(
        UvmsModel(),
        panel_geometry(scenario.panel),
        scenario.panel.target_valve,
        prior,
        start,
        thrust_aided=thrust_aided,
    )


def _readings(t_s: float, thrust_n: np.ndarray, dvl: bool = False) -> SensorReadings:
    zero = np.zeros(3)
    return SensorReadings(
        t_s=t_s,
        attitude=AttitudeReading(t_s, np.array([0.0, 0.0, 0.0, 1.0]), zero),
        velocity=VelocityReading(t_s, zero) if dvl else None,
        depth=None,
        position=None,
        panel=None,
        image=None,
        arm=ArmReading(t_s, np.radians([0.0, 40.0, 50.0, 0.0]), np.zeros(4)),
        wrench=WrenchReading(t_s, zero, zero),
        thrusters=ThrusterReading(t_s, thrust_n),
    )


@pytest.mark.parametrize("case", ["dvl lost", "in contact", "dvl locked"])
def test_the_estimator_feeds_the_thrust_in_a_dvl_outage_out_of_contact(case):
    """Dead reckoning after a surge step: the aided filter follows it, only when it should.

    With the DVL locked it reads zero velocity (a vehicle held still): the filter must keep
    the thesis's model, whose velocity the DVL pins at zero.
    """
    aided, plain = _estimator(True), _estimator(False)
    thrust = np.zeros(5)
    for k in range(1, 21):
        if k == 5:
            thrust = np.array([60.0, 60.0, 0.0, 0.0, 0.0])
        readings = _readings(0.1 * k, thrust, dvl=case == "dvl locked")
        for e in (aided, plain):
            est = e.update(readings, in_contact=case == "in contact")
    v_aided = aided.filter.estimate().velocity_body_m_s
    v_plain = plain.filter.estimate().velocity_body_m_s
    if case == "dvl lost":
        np.testing.assert_allclose(v_plain, 0.0, atol=1e-12)
        assert v_aided[0] > 0.3  # ≈ 0.8 m/s² for 1.5 s, less the mean's and damping's share
    else:
        np.testing.assert_allclose(v_aided, v_plain, rtol=0, atol=1e-12)
    assert est.state.vehicle_velocity.shape == (6,)
