"""The physics-rate study: jobs re-stepped on the same hydrodynamic grid, rates compared."""

import pytest

from scenarios.experiments.compare import CompareSettings, compare_jobs
from scenarios.experiments.physics_rate import (
    HYDRO_BATCH_S,
    at_rate,
    compare_rates,
    format_study,
    study,
)


def _summary(key, outcome, reason, force, angle):
    metrics = {"peak_contact_force_n": force, "valve_angle_deg": angle}
    return {"key": key, "outcome": outcome, "reason": reason, "metrics": metrics}


def test_a_job_at_another_rate_keeps_the_hydrodynamic_grid_and_the_draws():
    job = compare_jobs(CompareSettings.default(controllers=("hqp",), episodes=1))[0]
    fine = at_rate(job, 0.0005)
    world = fine.scenario.world
    assert world.timestep_s == 0.0005 and world.hydro_update_steps == 40
    assert world.timestep_s * world.hydro_update_steps == pytest.approx(HYDRO_BATCH_S)
    assert world.control_steps == 200
    assert fine.key == f"2000Hz_{job.key}" and fine.seed == job.seed
    assert fine.scenario.current == job.scenario.current  # the same jet and turbulence
    assert fine.fingerprint() != job.fingerprint()


def test_rates_are_compared_episode_by_episode():
    fine = [
        _summary("1000Hz_a", "S", "turned 90°", 30.0, 90.0),
        _summary("1000Hz_b", "F", "collision: 200 N", 200.0, 10.0),
        _summary("1000Hz_c", "F", "joint limit: arm joint 0", 20.0, 0.0),
    ]
    coarse = [
        _summary("500Hz_a", "S", "turned 90°", 32.0, 89.5),
        _summary("500Hz_b", "S", "turned 90°", 40.0, 90.0),
        _summary("500Hz_c", "F", "lost contact: 0.2 N", 21.0, 0.0),
    ]
    out = compare_rates(coarse, fine)
    assert (out["episodes"], out["same_outcome"], out["same_reason_kind"]) == (3, 2, 1)
    assert (out["success_coarse"], out["success_fine"]) == (2, 1)
    assert out["flipped"] == [{"key": "b", "fine": "F", "coarse": "S"}]
    assert out["peak_contact_force_n"] == {"median_abs_diff": 2.0, "max_abs_diff": 160.0}
    assert out["valve_angle_deg"]["max_abs_diff"] == 80.0
    with pytest.raises(ValueError, match="2 coarse against 3 fine"):
        compare_rates(coarse[:2], fine)


def test_study_runs_each_rate_and_tables_the_neighbours(tmp_path, monkeypatch):
    import scenarios.experiments.physics_rate as pr

    ran = []

    def fake_sweep(jobs, store, workers):
        ran.extend(j.key for j in jobs)
        return [
            _summary(j.key, "S", "turned", 30.0 + j.scenario.world.timestep_s * 1e3, 90.0)
            | {
                "metrics": {
                    "sim_time_s": 100.0,
                    "wall_time_s": 4.0,
                    "valve_angle_deg": 90.0,
                    "peak_contact_force_n": 30.0 + j.scenario.world.timestep_s * 1e3,
                }
            }
            for j in jobs
        ]

    monkeypatch.setattr(pr, "run_sweep", fake_sweep)
    jobs = compare_jobs(CompareSettings.default(controllers=("hqp",), episodes=1))[:2]
    result = study(jobs, tmp_path, (0.001, 0.002))
    assert ran == [f"1000Hz_{j.key}" for j in jobs] + [f"500Hz_{j.key}" for j in jobs]
    (pair,) = result["pairs"]
    assert (pair["coarse"], pair["fine"], pair["same_outcome"]) == ("500Hz", "1000Hz", 2)
    assert pair["peak_contact_force_n"]["max_abs_diff"] == pytest.approx(1.0)
    assert [r["sim_s_per_wall_s"] for r in result["rates"]] == [25.0, 25.0]
    table = format_study(result).splitlines()
    assert len(table) == 3 and table[2].startswith("| 500Hz vs 1000Hz | 2 | 2 | 2 | 2 / 2 |")
    assert all(line.count("|") == 9 for line in table)  # eight columns, no stray bars


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--episodes", "0"], "--episodes 0: must be at least 1"),
        (["--controllers", "pid"], "unknown controller 'pid'"),
        (["--jobs", "0"], "--jobs 0: must be at least 1"),
    ],
)
def test_bad_arguments_are_named_before_anything_runs(argv, message, tmp_path, capsys):
    from scenarios.experiments.physics_rate import main

    with pytest.raises(SystemExit) as exit_info:
        main([*argv, "--out", str(tmp_path / "study")])
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "study").exists()
