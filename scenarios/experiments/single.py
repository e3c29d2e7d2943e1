"""``uvms run``: one episode with its log, summary, figures and optionally a video.

Files in the output folder: the runner's ``<scenario>_seed<seed>.npz`` / ``.csv`` log and
``..._summary.json``, and the figures ``..._dofs.png`` (thesis Figs. 5.23/5.25 against the
scenario's demonstrations when it has a ``[dmp]``), ``..._thrust.png``, ``..._ft.png``
(thesis Fig. 5.24) and ``..._navigation.png`` (the robot's estimates against the truth).
"""

from __future__ import annotations

import os
from pathlib import Path

from scenarios.experiments import plots
from scenarios.experiments.video import render_video
from scenarios.runner import EpisodeResult, run_episode
from scenarios.scenario import Scenario


def run_single(
    scenario: Scenario,
    controller: str | None,
    seed: int,
    folder: str | os.PathLike,
    video: str | os.PathLike | None = None,
) -> tuple[EpisodeResult, list[Path]]:
    """Run one episode into ``folder``; returns the result and the files written.

    Raises:
        ScenarioError: Bad scenario or controller (before the episode starts), or a failed
            video.
    """
    folder = Path(folder)
    result = run_episode(scenario, controller, seed, log_dir=folder)
    files = [Path(f) for f in result.files]
    log = result.log.arrays()
    stem = folder / f"{scenario.name}_seed{seed}"
    title = f"{scenario.name}, seed {seed}, {result.controller}: {result.outcome}"
    demos = []
    if scenario.dmp is not None:
        import dmp

        demos = dmp.load_demonstrations(scenario.resolve(scenario.dmp.demonstrations))
    figures = {
        "dofs": lambda p: plots.dof_figure(p, demos, [(result.controller, log)], title),
        "thrust": lambda p: plots.thrust_figure(p, log, *_thrusters(scenario), title),
        "ft": lambda p: plots.ft_figure(p, log, title),
        "navigation": lambda p: plots.navigation_figure(p, log, title),
    }
    for name, draw in figures.items():
        path = Path(f"{stem}_{name}.png")
        draw(path)
        files.append(path)
    if video is not None:
        files.append(render_video(video, scenario, log))
    return result, files


def _thrusters(scenario: Scenario) -> tuple[list[str], list[tuple[float, float]]]:
    desc = scenario.robot.description()
    return list(desc.thruster_names), [(t.min_force_n, t.max_force_n) for t in desc.thrusters]


def format_summary(result: EpisodeResult) -> str:
    """A few lines about an episode for the terminal."""
    m = result.metrics
    stages = ", ".join(f"{k} {v:.1f} s" for k, v in m.stage_times_s.items())
    lines = [
        f"{result.scenario} seed {result.seed}, controller {result.controller}: "
        f"{result.outcome} — {result.reason}",
        f"  distance to the average demonstration's end when the approach ended: end-effector "
        f"{m.ee_distance_to_demo_end_m:.3f} m, vehicle {m.vehicle_distance_to_demo_end_m:.3f} m",
        f"  thrusters: peak saturation {m.peak_thruster_saturation:.2f}, mean "
        f"{m.mean_thruster_saturation:.2f}; jet power {m.jet_power_percent:.1f} %",
        f"  contact: peak {m.peak_contact_force_n:.1f} N ({m.peak_contact_pair or '–'}), mean "
        f"push {m.mean_push_force_n:.1f} N, peak wrist torque {m.peak_wrist_torque_nm:.2f} N m",
        f"  valve turned {m.valve_angle_deg:.1f}° (final {m.final_valve_angle_deg:.1f}°)",
        f"  stages entered: {stages}",
        f"  {m.sim_time_s:.1f} s simulated in {m.wall_time_s:.1f} s wall "
        f"({m.real_time_factor:.1f}× real time)",
    ]
    return "\n".join(lines)


__all__ = ["format_summary", "run_single"]
