"""The valve-turning state machine with the reference controller: S, B and every failure path."""

import dataclasses

import numpy as np
import pytest

from robot_model.mujoco_hydro import MujocoHydrodynamics
from scenarios import Stage, load_catalogue, run_episode
from scenarios.conditions import resolve_conditions
from uvms_opt.baselines.reference import ReferenceController
from uvms_opt.types import Command


@pytest.fixture(scope="module")
def calm_result():
    return run_episode(load_catalogue("calm"), seed=0)


def test_unblocked_valve_in_calm_water_is_turned(calm_result):
    r = calm_result
    assert r.outcome == "S", r.reason
    m = r.metrics
    assert m.valve_angle_deg >= 85.0
    stages = m.stage_times_s
    for name in ("approach", "contact", "push", "turn", "release", "done"):
        assert name in stages
    assert stages["contact"] < stages["push"] < stages["turn"] < stages["release"]
    assert m.mean_push_force_n == pytest.approx(15.0, abs=3.0)
    assert 0.0 < m.peak_thruster_saturation <= 1.0
    assert all(np.isnan(v) or v > 0 for v in m.joint_limit_margins_rad)
    assert m.physics_steps == round(m.sim_time_s / 0.002)
    stage_log = r.log.block("stage")[:, 0]
    assert set(np.unique(stage_log)) >= {Stage.APPROACH, Stage.PUSH, Stage.TURN, Stage.RELEASE}


def test_turn_respects_the_torque_limit(calm_result):
    log = calm_result.log
    turning = log.block("stage")[:, 0] == Stage.TURN
    torque = np.abs(log.block("ft_torque_nm")[turning, 2])
    limit = 0.5 + 0.5
    assert np.median(torque) <= limit * 1.05


def test_turn_ends_stalled_at_the_end_stop(calm_result):
    """The turn ends when the wrist stalls at the handle's end stop (90°): over its last 0.5 s
    the wrist rolled less than ``stall_rotation_deg``, with the handle at the stop."""
    log = calm_result.log
    t = log.block("t_s")[:, 0]
    turning = np.flatnonzero(log.block("stage")[:, 0] == Stage.TURN)
    last = turning[t[turning] >= t[turning[-1]] - 0.5]
    valve_deg = np.degrees(np.abs(log.block("true_valve_angle_rad")[last, 0]))
    wrist_deg = np.degrees(log.block("joint_angles_rad")[last, 3])
    assert valve_deg[-1] == pytest.approx(90.0, abs=0.5)
    assert np.ptp(wrist_deg) < 1.0


def test_blocked_valve_is_reported_blocked():
    r = run_episode(_short("blocked_valve"), seed=0, keep_log=False)
    assert r.outcome == "B", r.reason
    assert r.reason.startswith("blocked")
    assert r.metrics.valve_angle_deg == 0.0
    assert "release" in r.metrics.stage_times_s


def _short(name="calm", **changes):
    """A catalogue scenario under oracle conditions (these tests are about the state machine)."""
    s = resolve_conditions("truth").apply(load_catalogue(name))
    for section, values in changes.items():
        s = dataclasses.replace(s, **{section: dataclasses.replace(getattr(s, section), **values)})
    return s


def test_failure_timeout_without_contact():
    s = _short(
        approach={
            "duration_s": 20.0,
            "vehicle_goal": (0.0, -0.02, 1.86, 0.0),
            "ee_goal": (0.0, 0.0, 0.5, 0.0, 0.0, 0.0),
        },
        task={"search_distance_m": 0.02},
    )
    r = run_episode(s, seed=0, keep_log=False)
    assert r.outcome == "F" and r.reason.startswith("timeout: no contact"), r.reason


def test_failure_joint_limit():
    s = _short(
        start={"joint_angles_deg": (0.0, 25.0, 70.0, 0.0), "joint_half_range_deg": (0, 0, 0, 0)}
    )
    r = run_episode(s, seed=0, keep_log=False)
    assert r.outcome == "F" and r.reason.startswith("joint limit"), r.reason


def test_failure_collision_above_damage_limit():
    s = _short(task={"damage_force_n": 10.0})
    r = run_episode(s, seed=0, keep_log=False)
    assert r.outcome == "F" and r.reason.startswith("collision"), r.reason
    assert r.metrics.peak_contact_force_n > 10.0


class _BackOff(ReferenceController):
    """Follows the reference until ``backs_off`` says so, then holds the tool 0.1 m off the
    valve (beyond the pressing reference's depth) where the reference was then, not pushing."""

    def __init__(self):
        super().__init__()
        self.held = None

    def backs_off(self, state, reference):
        raise NotImplementedError

    def step(self, state, reference):
        if self.held is None and reference.push_force_n > 0 and self.backs_off(state, reference):
            self.held = reference.dofs.copy()
            self.held[6] += 0.1
        if self.held is not None:
            reference = dataclasses.replace(reference, dofs=self.held, push_force_n=0.0)
        return super().step(state, reference)


class _NoPush(_BackOff):
    """Pushes until the turn has started (the reference rolls the wrist), then backs off.

    (Lost contact is counted once the push has settled: before, the V may still be sliding
    onto the crossbar.)
    """

    def backs_off(self, state, reference):
        return reference.dof_rates[7] != 0.0


def test_failure_lost_contact():
    r = run_episode(_short(), controller=_NoPush(), seed=0, keep_log=False)
    assert r.outcome == "F" and r.reason.startswith("lost contact"), r.reason


class _NeverPush(_BackOff):
    """Backs off as soon as the contact is made: the push force is never reached."""

    def backs_off(self, state, reference):
        return True


def test_push_never_reached_times_out():
    """No force after the contact is a push that was never reached (the V may be seating),
    not a lost contact: the push timeout ends it."""
    r = run_episode(_short(), controller=_NeverPush(), seed=0, keep_log=False)
    assert r.outcome == "F" and r.reason.startswith("timeout: push force"), r.reason


class _Raises(ReferenceController):
    def step(self, state, reference):
        if state.t_s > 1.0:
            raise RuntimeError("solver exploded")
        return super().step(state, reference)


def test_failure_controller_error_is_recorded_not_raised():
    r = run_episode(load_catalogue("calm"), controller=_Raises(), seed=0)
    assert r.outcome == "F" and "controller error: RuntimeError: solver exploded" in r.reason
    assert r.log.n >= 10  # what was computed is kept


class _BadShape(ReferenceController):
    def step(self, state, reference):
        return Command(thrust_n=np.zeros(3), joint_velocities_rad_s=np.zeros(4))


def test_failure_bad_command_shape():
    r = run_episode(load_catalogue("calm"), controller=_BadShape(), seed=0, keep_log=False)
    assert r.outcome == "F" and "command shapes" in r.reason


def _explode_after(monkeypatch, t_s, value):
    original = MujocoHydrodynamics.apply

    def exploding(self, data, current):
        wrench = original(self, data, current)
        if data.time > t_s:
            data.xfrc_applied[self.body_id] = value
        return wrench

    monkeypatch.setattr(MujocoHydrodynamics, "apply", exploding)


def test_failure_divergence_is_detected_not_reset(monkeypatch):
    """A 1e20 N push diverges: F (divergence) with the last sane state, never a dead process.

    With MuJoCo's autoreset disabled, the velocity grows to 1e234 within three steps and the
    positions become NaN; MuJoCo 4.1.0's capsule–box collision then recurses without end (a stack
    overflow in ``mjraw_CapsuleBox``) and kills the process. 4.0.1 and older return no contact.
    Minimal reproducer (segfaults on 4.1.0)::

        import mujoco
        m = mujoco.MjModel.from_xml_string(
            '<mujoco><worldbody><body><freejoint/><geom type="capsule" size="0.05 0.2"/>'
            '</body><geom type="box" size="0.5 0.5 0.5"/></worldbody></mujoco>')
        d = mujoco.MjData(m)
        d.qpos[:3] = float("nan")
        mujoco.mj_forward(m, d)

    The plant keeps MuJoCo's own pre-step check (autoreset) on, so the NaN never reaches the
    collision stage, and restores the state saved at the start of the control period.
    """
    _explode_after(monkeypatch, 2.0, 1e20)
    r = run_episode(load_catalogue("calm"), seed=0)
    assert r.outcome == "F" and r.reason.startswith("divergence: MuJoCo warning"), r.reason
    assert "from t = 2.0" in r.reason, r.reason
    assert r.metrics.sim_time_s < 3.0
    position = r.log.block("vehicle_position_m")
    assert np.all(np.isfinite(position))
    # The approach-end errors are measured on the restored state, not MuJoCo's reset one.
    assert r.metrics.vehicle_distance_to_demo_end_m < 3.0


def test_failure_non_finite_fluid_wrench_is_caught_before_the_step(monkeypatch):
    original = MujocoHydrodynamics.apply

    def nan_wrench(self, data, current):
        wrench = original(self, data, current)
        return wrench * np.nan if data.time > 1.0 else wrench

    monkeypatch.setattr(MujocoHydrodynamics, "apply", nan_wrench)
    r = run_episode(load_catalogue("calm"), seed=0)
    assert r.outcome == "F" and r.reason.startswith("divergence: non-finite fluid wrench"), r.reason
    assert 1.0 < r.metrics.sim_time_s < 1.5


def test_failure_left_the_water():
    s = _short(start={"vehicle_dofs": (0.0, 2.7, 2.3, 0.0), "vehicle_half_range": (0, 0, 0, 0)})
    r = run_episode(s, seed=0, keep_log=False)
    assert r.outcome == "F" and r.reason.startswith("left the water"), r.reason


def test_failure_episode_timeout():
    s = _short(task={"episode_timeout_s": 3.0})
    r = run_episode(s, seed=0, keep_log=False)
    assert r.outcome == "F" and r.reason.startswith("timeout: episode"), r.reason


def test_maximum_band_is_infeasible_for_the_vehicle():
    """Thesis 5.6: at ≥ 70 % the vehicle cannot hold its pose in front of the panel."""
    r = run_episode(load_catalogue("band_maximum"), seed=0, keep_log=False)
    assert r.outcome == "F"
    assert r.metrics.peak_thruster_saturation == pytest.approx(1.0, abs=1e-6)


@pytest.mark.slow
def test_a_ringing_push_settles_on_its_low_passed_force():
    """hqp, realistic conditions, no jet, seed 4: the contact force rings at about 5 Hz around
    17 N; sampled once a period it never stayed within 15 ± 4 N for 1 s (push timeout), its
    0.5 s low-pass does and the valve is turned."""
    s = resolve_conditions("realistic").apply(load_catalogue("band_none"))
    raw = dataclasses.replace(s, task=dataclasses.replace(s.task, push_force_filter_s=0.0))
    unfiltered = run_episode(raw, "hqp", seed=4, keep_log=False)
    assert unfiltered.outcome == "F" and "push force" in unfiltered.reason
    filtered = run_episode(s, "hqp", seed=4)
    assert "turn" in filtered.metrics.stage_times_s, filtered.reason
    push = filtered.log.block("stage")[:, 0] == 3
    force = -filtered.log.block("true_ft_force_n")[push, 2]
    assert force.std() > 3.0  # the ringing is still there: the filter judges, it does not damp
