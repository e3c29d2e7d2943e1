import dataclasses
import math

import numpy as np
import pytest

from robot_model import RobotModelError, UvmsModel, default_description
from robot_model import hull_estimates as hulls
from robot_model.description import robot_description
from robot_model.sourcing import field_sources
from robot_model.thrusters import allocation_matrix

WORKING_POSTURE_RAD = np.radians([0.0, 40.0, 50.0, 0.0])


def test_every_number_has_a_source(description):
    sources = field_sources(description)
    assert len(sources) > 60
    missing = [path for path, src in sources.items() if not src]
    assert missing == []
    kinds = ("thesis", "estimate", "public", "convention", "sea water", "standard")
    for path, src in sources.items():
        assert src.lower().startswith(kinds), (path, src)


def test_thesis_numbers(description):
    veh, arm = description.vehicle, description.arm
    assert veh.mass_kg == 140.0
    assert (veh.length_m, veh.width_m, veh.height_m) == (1.5, 1.0, 1.0)
    assert [r.a_m for r in arm.dh] == [0.108, 0.264, 0.100, 0.0]
    assert arm.dh[3].d_m == 0.308
    ranges = [math.degrees(j.upper_rad - j.lower_rad) for j in arm.joints[:3]]
    assert ranges == pytest.approx([120.0, 90.0, 130.0])
    assert arm.joints[3].continuous
    assert arm.mass_kg == pytest.approx(10.0)
    assert arm.mass_kg * (1 - arm.buoyant_fraction) == pytest.approx(2.75)


def test_thrusters_converted_from_ned(description):
    by_name = {t.name: t for t in description.thrusters}
    # NED (x −0.33, y −0.26) is port: FLU y positive.
    assert by_name["surge_port"].position_m[1] > 0.25
    # Heave thrusters 0.31 m above the origin (NED z −0.31).
    assert by_name["heave_bow"].position_m[2] == pytest.approx(0.3137)
    assert by_name["heave_bow"].position_m[0] == pytest.approx(0.5347)
    assert by_name["heave_stern"].position_m[0] == pytest.approx(-0.5827)


def test_estimates_follow_from_the_hull_layout(description):
    veh = description.vehicle
    assert veh.added_mass == pytest.approx(hulls.added_mass())
    assert veh.quadratic_damping == pytest.approx(hulls.quadratic_damping())
    assert veh.inertia_kgm2 == pytest.approx(hulls.rotational_inertia_kgm2())
    # The layout puts the centre of gravity at the origin and buoyancy above it.
    assert hulls.centre_of_gravity_m() == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    assert veh.centre_of_buoyancy_m[2] > 0.05
    # Neutral: vehicle displacement carries vehicle mass + arm weight in water.
    rho = description.water_density_kg_m3
    assert rho * veh.displaced_volume_m3 == pytest.approx(veh.mass_kg + 2.75)


def test_trim_levels_the_vehicle_at_the_working_posture(uvms):
    q = uvms.configuration((0, 0, -2), (0, 0, 0), WORKING_POSTURE_RAD)
    g = uvms.restoring_generalized_force(q)
    # Static pitch = residual moment / restoring stiffness (B · BG).
    d = uvms.description
    stiffness = d.water_density_kg_m3 * d.vehicle.displaced_volume_m3 * 9.81 * 0.12
    assert abs(g[4]) / stiffness < math.radians(0.1)
    assert abs(g[2]) < 1e-6  # neutrally buoyant


@pytest.mark.parametrize(
    ("path", "value", "match"),
    [
        (("vehicle", "mass_kg"), float("nan"), "mass_kg"),
        (("vehicle", "added_mass"), (1.0, -2.0, 1.0, 1.0, 1.0, 1.0), "added_mass"),
        (("vehicle", "linear_damping"), (1.0, 1.0, float("inf"), 1.0, 1.0, 1.0), "linear_damping"),
        (("vehicle", "mass_kg"), -3.0, "positive"),
    ],
)
def test_bad_vehicle_parameters_are_rejected(path, value, match):
    d = default_description()
    vehicle = dataclasses.replace(d.vehicle, **{path[1]: value})
    with pytest.raises(RobotModelError, match=match):
        dataclasses.replace(d, vehicle=vehicle)


def test_bad_thrusters_are_rejected():
    d = default_description()
    dup = (*d.thrusters, d.thrusters[0])
    with pytest.raises(RobotModelError, match="unique"):
        dataclasses.replace(d, thrusters=dup)
    bad = dataclasses.replace(d.thrusters[0], min_force_n=10.0, max_force_n=5.0)
    with pytest.raises(RobotModelError, match="surge_port"):
        dataclasses.replace(d, thrusters=(bad, *d.thrusters[1:]))
    zero = dataclasses.replace(d.thrusters[1], direction=(0.0, 0.0, 0.0))
    with pytest.raises(RobotModelError, match="direction"):
        dataclasses.replace(d, thrusters=(d.thrusters[0], zero, *d.thrusters[2:]))


def test_bad_arm_is_rejected():
    d = default_description()
    with pytest.raises(RobotModelError, match="DH rows"):
        dataclasses.replace(d.arm, dh=d.arm.dh[:3])
    joint = dataclasses.replace(d.arm.joints[0], lower_rad=1.0, upper_rad=0.5)
    with pytest.raises(RobotModelError, match="slew"):
        dataclasses.replace(d.arm, joints=(joint, *d.arm.joints[1:]))


def test_model_builds_from_a_varied_description():
    d = default_description()
    heavier = dataclasses.replace(d, vehicle=dataclasses.replace(d.vehicle, mass_kg=150.0))
    uvms = UvmsModel(heavier)
    assert np.isclose(sum(i.mass for i in uvms.model.inertias), 160.0)


def test_eight_thruster_layout_actuates_six_dofs():
    d = robot_description(thrusters="girona500_8")
    assert len(d.thrusters) == 8 and len(set(d.thruster_names)) == 8
    assert np.linalg.matrix_rank(allocation_matrix(d.thrusters)) == 6
    assert np.linalg.matrix_rank(allocation_matrix(robot_description().thrusters)) == 5


def test_unknown_layout_and_arm_list_the_choices():
    with pytest.raises(RobotModelError, match=r"unknown thruster layout 'x'.*girona500_8"):
        robot_description(thrusters="x")
    with pytest.raises(RobotModelError, match=r"unknown arm 'ur55'.*ur5"):
        robot_description("ur55")
