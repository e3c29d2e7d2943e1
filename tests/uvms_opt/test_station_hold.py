"""The station-hold check: the side-on limit is the jet calibration's, headings, faults, errors."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from robot_model.currents import sway_drag_n, sway_force_limit_n
from robot_model.pinocchio_model import UvmsModel
from robot_model.thrusters import ThrusterSet
from uvms_opt.errors import ControllerError
from uvms_opt.feasibility.station_hold import Station, StationHold, hold_envelope

ARM_RAD = np.radians([0.0, 50.0, 40.0, -90.0])
SIDE_ON = np.array([0.0, -1.0, 0.0])  # world flow along −y: side-on to a vehicle at yaw 0


@pytest.fixture(scope="module")
def uvms():
    return UvmsModel()


def _hold(uvms, push=(0.0, 0.0, 0.0), health=None):
    station = Station(np.array([0.0, 0.0, -2.0]), 0.0, ARM_RAD, np.asarray(push, float))
    return StationHold(uvms, station, ThrusterSet(uvms.description, health))


def test_still_water_is_held_at_every_heading(uvms):
    hold = _hold(uvms)
    for offset in np.radians(np.arange(-180, 180, 30)):
        result = hold.hold(np.zeros(3), offset)
        assert result.held and np.all(np.abs(result.residual) <= 1.0)
        assert 0.0 <= result.peak_fraction < 0.5


def test_side_on_limit_is_where_the_sway_drag_meets_the_sway_thruster(uvms):
    hold = _hold(uvms)
    # independent: the sway damping law against the sway thrusters' force limit
    limit = sway_force_limit_n(uvms.description)
    expected = brentq(lambda u: sway_drag_n(u, uvms.description) - limit, 1e-6, 5.0)
    assert hold.max_speed(SIDE_ON) == pytest.approx(expected, abs=0.01)


def test_bisection_agrees_with_a_fine_speed_grid(uvms):
    hold = _hold(uvms, push=(-15.0, 0.0, 0.0))
    for offset in np.radians([0.0, 45.0, -90.0]):
        found = hold.max_speed(SIDE_ON, offset)
        for speed in np.arange(0.0, 1.5, 0.02):
            if abs(speed - found) > 2e-3:
                assert hold.hold(speed * SIDE_ON, offset).held == (speed < found)


def test_facing_the_flow_holds_more_than_side_on(uvms):
    envelope = hold_envelope(_hold(uvms), SIDE_ON)
    assert envelope.heading_offsets_rad.size == 72 and 0.0 in envelope.heading_offsets_rad
    assert envelope.best_max_speed_m_s > 2.0 * envelope.station_max_speed_m_s
    # the surge pair faces a side-on flow when the vehicle turns by ±90°
    assert abs(abs(envelope.best_offset_rad) - math.pi / 2) <= math.radians(20.0)


def test_a_dead_sway_thruster_leaves_only_headings_into_the_flow(uvms):
    names = ThrusterSet(uvms.description).names
    health = [0.0 if name == "sway" else 1.0 for name in names]
    healthy, dead = (
        hold_envelope(_hold(uvms), SIDE_ON),
        hold_envelope(_hold(uvms, health=health), SIDE_ON),
    )
    assert dead.station_max_speed_m_s < 0.25 * healthy.station_max_speed_m_s
    assert dead.best_max_speed_m_s > 0.5 * healthy.best_max_speed_m_s


def test_a_push_beyond_the_thrusters_is_held_nowhere(uvms):
    hold = _hold(uvms, push=(-2000.0, 0.0, 0.0))
    assert not hold.hold(np.zeros(3)).held
    assert hold.max_speed(SIDE_ON) == 0.0
    assert hold_envelope(hold, SIDE_ON, np.radians([0.0, 90.0])).best_max_speed_m_s == 0.0


def test_bad_input_is_named(uvms):
    with pytest.raises(ControllerError, match="position_m"):
        Station(np.array([0.0, np.nan, 0.0]), 0.0, ARM_RAD)
    with pytest.raises(ControllerError, match="joint_angles_rad"):
        StationHold(uvms, Station(np.zeros(3), 0.0, np.zeros(2)))
    with pytest.raises(ControllerError, match="direction"):
        hold_envelope(_hold(uvms), (0.0, 0.0, 0.0))
    with pytest.raises(ControllerError, match="push_force_n"):
        Station.pushing(np.eye(4), ARM_RAD, np.eye(3), -1.0)
    with pytest.raises(ControllerError, match="heading offsets"):
        hold_envelope(_hold(uvms), SIDE_ON, [])
