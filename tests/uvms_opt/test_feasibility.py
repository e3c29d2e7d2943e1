import json

import numpy as np
import pytest

from dmp import save_demonstration
from robot_model import UvmsModel
from robot_model.currents import UniformCurrent
from robot_model.description import robot_description
from uvms_opt.errors import ControllerError
from uvms_opt.feasibility import check_feasibility, current_vector, main
from uvms_opt.feasibility.samples import default_target, valve_approach


@pytest.fixture(scope="module")
def uvms():
    return UvmsModel()


def test_bands_match_the_plants_jet(uvms):
    """A band's current is the speed the scenarios' jet has at that power, along its direction."""
    currents = pytest.importorskip("scenarios.currents")
    target = default_target()
    transform = np.eye(4)
    transform[:3, :3] = target.rotation
    for power in (10.0, 60.0, 85.0):
        jet = currents.JetConfig(power_percent=power)
        field = currents.CurrentField(
            currents.CurrentConfig(jet=jet), transform, uvms.description, 0.01, 1.0,
            np.random.default_rng(0),
        )  # fmt: skip
        mine = current_vector(power, uvms.description, target.rotation)
        assert np.linalg.norm(mine) == pytest.approx(field.jet_speed_m_s, rel=1e-12)
        assert np.allclose(mine / np.linalg.norm(mine), field.jet_direction_world, atol=1e-12)


def test_a_current_model_is_evaluated_along_the_trajectory(uvms):
    demo = valve_approach(uvms, noise_std=0.0)
    uniform = check_feasibility(demo, (0.05, 0.1, 0.0), uvms=uvms)
    modelled = check_feasibility(demo, UniformCurrent((0.05, 0.1, 0.0)), uvms=uvms)
    assert np.array_equal(uniform.thrust_margin_n, modelled.thrust_margin_n)

    class Rising:
        """No water at first, then 0.4 m/s side-on from t = 5 s."""

        def velocity(self, point_world_m, t_s):
            return np.array([0.4, 0.0, 0.0]) if t_s >= 5.0 else np.zeros(3)

    rising = check_feasibility(demo, Rising(), uvms=uvms)
    calm = check_feasibility(demo, (0.0, 0.0, 0.0), uvms=uvms)
    early = rising.t_s < 5.0
    assert early.any() and not early.all()
    assert np.allclose(rising.thrust_margin_n[early], calm.thrust_margin_n[early])
    loss = calm.thrust_margin_n[~early] - rising.thrust_margin_n[~early]
    assert np.median(loss) > 5.0  # N: 0.4 m/s of water to hold against
    assert np.allclose(rising.current_world_m_s, [0.4, 0.0, 0.0])


def test_demonstration_in_calm_water_is_feasible(uvms, tmp_path):
    path = save_demonstration(valve_approach(uvms, noise_std=0.001), tmp_path / "demo.csv")
    report = check_feasibility(path, (0.0, 0.0, 0.0), uvms=uvms)
    assert report.feasible, report.text()
    assert json.loads(json.dumps(report.to_dict()))["feasible"]
    report.plot(tmp_path / "margins.png")
    assert (tmp_path / "margins.png").stat().st_size > 0


def test_current_above_calibration_names_sway_at_the_right_time(uvms):
    """75 % power: the side-on drag exceeds the sway limit once the yaw (0.6 → 0 rad) is small
    enough. Expected time from the static drag of the current's body-y component alone."""
    demo = valve_approach(uvms)
    report = check_feasibility(demo, 75.0, uvms=uvms)
    assert not report.feasible and report.failed_check == "thrust"
    assert "sway" in [b.name for b in report.binding]
    veh = uvms.description.vehicle
    c = np.linalg.norm(report.current_world_m_s)
    yaw = demo.column("auv_yaw")
    side = c * np.cos(yaw)
    drag = (veh.linear_damping[1] + veh.quadratic_damping[1] * side) * side
    expected = demo.t_s[np.flatnonzero(drag > 100.0)[0]]
    assert report.first_infeasible_s == pytest.approx(expected, abs=2.0)


def test_leaving_the_workspace_names_the_joint(uvms):
    report = check_feasibility(valve_approach(uvms, port_shift_m=0.5), uvms=uvms)
    assert not report.feasible and report.failed_check == "kinematics"
    assert report.binding[0].name in uvms.arm_joint_names
    assert 54.0 <= report.first_infeasible_s <= 72.0


def test_main_prints_json(uvms, tmp_path, capsys):
    path = save_demonstration(valve_approach(uvms), tmp_path / "demo.csv")
    assert main([str(path), "--current", "85", "--json"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert out[0]["feasible"] is False


def test_station_hold_at_the_end_informs_without_changing_the_verdict(uvms, tmp_path, capsys):
    """valve_approach ends facing the valve, side-on to the band's current (target +x)."""
    demo = valve_approach(uvms, noise_std=0.0)
    calm = check_feasibility(demo, (0.0, 0.0, 0.0), uvms=uvms, hold=True)
    strong = check_feasibility(demo, "maximum", uvms=uvms, hold=True)
    plain = check_feasibility(demo, "maximum", uvms=uvms)
    assert calm.station_hold["held"] and calm.station_hold["current_speed_m_s"] == 0.0
    hold = strong.station_hold
    assert not hold["held"] and hold["peak_fraction"] == pytest.approx(1.0)
    assert hold["station_max_speed_m_s"] < hold["current_speed_m_s"] < hold["best_max_speed_m_s"]
    assert 45.0 <= abs(hold["best_offset_deg"]) <= 135.0  # the surge pair into the flow
    # the same envelope from still water: along the target's +x, the jet's direction
    assert calm.station_hold["station_max_speed_m_s"] == pytest.approx(
        hold["station_max_speed_m_s"], abs=2e-3
    )
    assert (strong.feasible, strong.first_infeasible_s) == (
        plain.feasible,
        plain.first_infeasible_s,
    )
    assert plain.station_hold is None and "station hold" not in plain.text()
    assert "NOT held at its heading" in strong.text()
    path = save_demonstration(demo, tmp_path / "demo.csv")
    assert main([str(path), "--current", "85", "--json", "--hold"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert out[0]["station_hold"]["held"] is False


@pytest.mark.slow
def test_sqp_reaches_ipopts_closest_trajectory(uvms):
    """Check (3)'s Gauss–Newton SQP and IPOPT (exact Hessian) solve the same NLP: on a 12 s
    approach under 50 % current both converge and their deviations agree to 0.1 mm."""
    demo = valve_approach(uvms, duration_s=12.0)
    sqp = check_feasibility(demo, 50.0, uvms=uvms, optimise=True, solver="sqp")
    ipopt = check_feasibility(demo, 50.0, uvms=uvms, optimise=True, solver="ipopt")
    assert sqp.max_deviation_m["solver"].startswith("converged")
    assert ipopt.max_deviation_m["solver"] == "Solve_Succeeded"
    for part in ("ee", "vehicle"):
        assert sqp.max_deviation_m[part] == pytest.approx(ipopt.max_deviation_m[part], abs=1e-4)
    assert sqp.checks["optimisation"]["passed"]


def test_unknown_feasibility_solver_is_named(uvms):
    with pytest.raises(ControllerError, match="simplex"):
        check_feasibility(valve_approach(uvms, duration_s=5.0), optimise=True, solver="simplex")


def test_another_arm_is_refused_by_name():
    """Check (1) is the ECA's geometric IK: a UR5 is refused, not checked with the wrong arm."""
    with pytest.raises(ControllerError, match=r"geometric IK.*'ur5'"):
        check_feasibility(valve_approach(), uvms=UvmsModel(robot_description("ur5")))
