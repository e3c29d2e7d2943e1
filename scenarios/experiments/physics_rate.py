"""Physics-rate convergence: the same compare episodes at 2 kHz, 1 kHz, 500 Hz and 250 Hz.

Each episode of a (reduced) default comparison — the same controllers, bands, seeds, start
poses, jet draws and sensor noise — is run at each MuJoCo time step of :data:`TIMESTEPS_S` with
the fluid wrench held over the same 0.02 s (``hydro_update_steps`` scaled with the rate), so
that the current's random series, the sensors and the controllers see the same grid and only
the integration changes. Each rate is compared with the next finer one, episode by episode:

* the outcome (S/B/F) and whether the failure's reason is of the same kind (its words before
  the first colon);
* the peak contact force [N] and the final valve angle [deg], median and largest |difference|.

The finest pair (2 kHz against 1 kHz) is the floor: a closed loop with thresholds (contact,
push settled, torque at the limit) amplifies any numerical difference, so outcomes flip there
too; a coarser rate whose differences to the next finer one stay at that floor is converged
for what ``uvms compare`` reports. MuJoCo clamps a constraint's time constant to twice the time
step (``solref`` below 2Δt is stiffened no further): the valve's friction and limit (0.004 s)
are therefore softer at 250 Hz, a physical change and not only a numerical one.

``python -m scenarios.experiments.physics_rate [--episodes N] [--bands ...] [--controllers ...]
[--jobs J] [--out DIR]`` runs it (resumable: the episodes are stored in ``DIR``) and prints the
table the README quotes; ``study.json`` keeps it.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import statistics
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from scenarios.errors import ScenarioError
from scenarios.experiments.arguments import parse_controllers
from scenarios.experiments.bands import parse_bands
from scenarios.experiments.jobs import EpisodeJob, metric
from scenarios.experiments.sweep import EpisodeStore, run_sweep
from scenarios.logs import write_json
from uvms_opt.errors import ControllerError

TIMESTEPS_S = (0.0005, 0.001, 0.002, 0.004)
"""The rates of the study, finest first (2 kHz, 1 kHz, 500 Hz: the default, 250 Hz)."""
HYDRO_BATCH_S = 0.02
"""The fluid wrench's hold, the same at every rate (the default 10 steps of 2 ms)."""
METRICS = ("peak_contact_force_n", "valve_angle_deg")


def at_rate(job: EpisodeJob, timestep_s: float) -> EpisodeJob:
    """The job with the world stepped at ``timestep_s``, the fluid wrench held as before."""
    world = job.scenario.world
    steps = round(HYDRO_BATCH_S / timestep_s)
    world = dataclasses.replace(world, timestep_s=timestep_s, hydro_update_steps=steps)
    scenario = dataclasses.replace(job.scenario, world=world)
    return dataclasses.replace(
        job, key=f"{rate_label(timestep_s)}_{job.key}", scenario=scenario, keep_log=False
    )


def rate_label(timestep_s: float) -> str:
    """``"1000Hz"`` for a 1 ms step."""
    return f"{round(1.0 / timestep_s)}Hz"


def _reason_kind(summary: dict[str, Any]) -> str:
    return summary["outcome"] + ":" + summary["reason"].split(":")[0]


def compare_rates(coarse: Sequence[dict], fine: Sequence[dict]) -> dict[str, Any]:
    """Episode-by-episode differences of two rates' summaries (the same jobs, in order)."""
    if len(coarse) != len(fine):
        raise ValueError(f"{len(coarse)} coarse against {len(fine)} fine episodes")
    same_outcome = sum(c["outcome"] == f["outcome"] for c, f in zip(coarse, fine, strict=True))
    same_kind = sum(_reason_kind(c) == _reason_kind(f) for c, f in zip(coarse, fine, strict=True))
    out: dict[str, Any] = {
        "episodes": len(fine),
        "same_outcome": same_outcome,
        "same_reason_kind": same_kind,
        "success_coarse": sum(c["outcome"] == "S" for c in coarse),
        "success_fine": sum(f["outcome"] == "S" for f in fine),
        "flipped": [
            {"key": f["key"].split("_", 1)[1], "fine": f["outcome"], "coarse": c["outcome"]}
            for c, f in zip(coarse, fine, strict=True)
            if c["outcome"] != f["outcome"]
        ],
    }
    for name in METRICS:
        diffs = [abs(metric(c, name) - metric(f, name)) for c, f in zip(coarse, fine, strict=True)]
        diffs = [d for d in diffs if d == d]  # episodes that never ran have no metrics
        out[name] = {
            "median_abs_diff": statistics.median(diffs) if diffs else None,
            "max_abs_diff": max(diffs) if diffs else None,
        }
    return out


def study(
    jobs: Sequence[EpisodeJob],
    folder: str | Path,
    timesteps_s: Sequence[float] = TIMESTEPS_S,
    workers: int = 1,
) -> dict[str, Any]:
    """Run ``jobs`` at every rate (resuming from ``folder``) and compare neighbouring rates."""
    store = EpisodeStore(folder)
    all_jobs = [at_rate(job, dt) for dt in timesteps_s for job in jobs]
    summaries = run_sweep(all_jobs, store=store, workers=workers)
    n = len(jobs)
    by_rate = {dt: summaries[i * n : (i + 1) * n] for i, dt in enumerate(timesteps_s)}
    rates = []
    for dt in timesteps_s:
        cell = by_rate[dt]
        sim = sum(metric(s, "sim_time_s") for s in cell)
        wall = sum(metric(s, "wall_time_s") for s in cell)
        rates.append(
            {
                "timestep_s": dt,
                "rate": rate_label(dt),
                "success": sum(s["outcome"] == "S" for s in cell),
                "sim_s_per_wall_s": sim / wall if wall else None,
            }
        )
    pairs = [
        {"coarse": rate_label(c), "fine": rate_label(f), **compare_rates(by_rate[c], by_rate[f])}
        for f, c in itertools.pairwise(timesteps_s)
    ]
    return {"episodes_per_rate": n, "rates": rates, "pairs": pairs}


def format_study(result: dict[str, Any]) -> str:
    """The study as a Markdown table (one row per neighbouring pair of rates)."""
    speed = {r["rate"]: r["sim_s_per_wall_s"] for r in result["rates"]}
    lines = [
        "| rate vs finer | episodes | same outcome | same reason | S coarse / fine "
        "| peak contact force, abs. diff. median / max [N] "
        "| valve angle, abs. diff. median / max [deg] | sim-s/wall-s coarse / fine |",
        "|---|--:|--:|--:|--:|--:|--:|--:|",
    ]
    for p in result["pairs"]:
        force, angle = p["peak_contact_force_n"], p["valve_angle_deg"]
        lines.append(
            f"| {p['coarse']} vs {p['fine']} | {p['episodes']} | {p['same_outcome']} | "
            f"{p['same_reason_kind']} | {p['success_coarse']} / {p['success_fine']} | "
            f"{_num(force['median_abs_diff'])} / {_num(force['max_abs_diff'])} | "
            f"{_num(angle['median_abs_diff'])} / {_num(angle['max_abs_diff'])} | "
            f"{_num(speed[p['coarse']])} / {_num(speed[p['fine']])} |"
        )
    return "\n".join(lines)


def _num(value: float | None) -> str:
    return "–" if value is None else f"{value:.3g}"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the study from the command line (module docstring)."""
    from scenarios.conditions import resolve_conditions
    from scenarios.experiments.compare import (
        CompareSettings,
        approach_references,
        compare_jobs,
        default_scenario,
    )

    parser = argparse.ArgumentParser(prog="python -m scenarios.experiments.physics_rate")
    parser.add_argument("--episodes", type=int, default=4)
    parser.add_argument("--bands", default="0-20,35-50,50-70")
    parser.add_argument("--controllers", default="uncoupled,tpik,hqp,nmpc")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--conditions", default="realistic")
    parser.add_argument("--out", default="results/physics-rate")
    args = parser.parse_args(argv)
    try:
        if args.jobs < 1:
            raise ScenarioError(f"--jobs {args.jobs}: must be at least 1")
        conditions = resolve_conditions(args.conditions)
        scenario = conditions.apply(default_scenario())
        controllers = parse_controllers(args.controllers)
        settings = CompareSettings(
            scenario,
            approach_references(scenario, controllers),
            controllers,
            parse_bands(args.bands),
            args.episodes,
            0,
            conditions.describe(),
        )
    except (ScenarioError, ControllerError) as exc:
        parser.error(str(exc))  # one line, exit code 2, nothing run yet
    start = time.perf_counter()
    result = study(compare_jobs(settings), args.out, workers=args.jobs)
    result["conditions"] = settings.conditions
    result["wall_s"] = time.perf_counter() - start
    write_json(Path(args.out) / "study.json", result)
    print(format_study(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
