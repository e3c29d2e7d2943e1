"""The experiment commands of ``uvms``: compare, run, mission, regress, tune-*, feasibility.

:func:`register` adds them to the ``uvms`` parser (:mod:`scenarios.cli`); each sets
``handler(args) -> exit code``. Bad input (an unknown controller, band or scenario, a missing
file, an unusable storage) raises :class:`robot_model.errors.UvmsError` or ``dmp.DmpError``
before anything runs, which the entry point prints as one line with exit code 2. Ctrl-C keeps
what has finished and says how to resume (exit code 130).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import sys
import textwrap
from pathlib import Path
from typing import TYPE_CHECKING, Any

from scenarios.conditions import resolve_conditions
from scenarios.errors import ScenarioError
from scenarios.experiments.arguments import DEFAULT_CONTROLLERS, DEFAULT_EPISODES, parse_controllers
from scenarios.experiments.bands import THESIS_BANDS, parse_bands
from scenarios.experiments.sweep import EpisodeStore, ProgressPrinter, open_executor, run_sweep
from scenarios.experiments.toml_out import controller_section, dmp_section
from scenarios.logs import atomic_write_bytes

if TYPE_CHECKING:
    from scenarios.scenario import Scenario

INTERRUPTED = 130
"""Exit code after Ctrl-C (128 + SIGINT)."""


def _cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None


def _positive(text: str) -> int:
    value = _integer(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value} must be at least 1")
    return value


def _non_negative(text: str) -> int:
    value = _integer(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"{value} must be a non-negative integer")
    return value


def scenario_argument(text: str) -> Scenario:
    """A scenario file (``.toml``) or a catalogue name.

    Raises:
        ScenarioError: Neither an existing file nor a catalogue scenario (names listed).
    """
    from scenarios.catalogue import catalogue

    if Path(text).suffix == ".toml" or Path(text).exists():
        from scenarios.scenario import load_scenario

        return load_scenario(text)
    if text in catalogue():
        from scenarios.scenario import load_catalogue

        return load_catalogue(text)
    raise ScenarioError(
        f"scenario {text!r}: no such .toml file and not a catalogue scenario "
        f"({', '.join(catalogue())})"
    )


def _fresh_folder(name: str) -> Path:
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    folder = Path("results") / f"{name}-{stamp}"
    k = 1
    while folder.exists():
        k += 1
        folder = Path("results") / f"{name}-{stamp}-{k}"
    return folder


def _parser(sub: Any, name: str, summary: str, description: str, examples: str):
    return sub.add_parser(
        name,
        help=summary,
        description=textwrap.fill(description, 88),
        epilog="examples:\n" + examples,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )


def _conditions_option(parser: argparse.ArgumentParser, default: str | None) -> None:
    parser.add_argument(
        "--conditions",
        default=default,
        metavar="realistic|truth|FILE",
        help="realistic: modelled sensing and a per-episode model mismatch; truth: the oracle "
        "ablation; or a TOML file with [sensing] and/or [mismatch] tables (default: "
        + (default or "the scenario's own")
        + ")",
    )


def _executor_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--jobs",
        type=_positive,
        default=_cpu_count(),
        metavar="J",
        help="local worker processes (default: the CPUs available, %(default)s here)",
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDR",
        help="run the episodes on this dask.distributed scheduler (tcp://HOST:PORT) instead",
    )


def _count(n: int, noun: str) -> str:
    """``1 band``, ``5 bands``."""
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def _where(args: argparse.Namespace) -> str:
    return f"Dask scheduler {args.scheduler}" if args.scheduler else f"{args.jobs} local workers"


# ----- compare -------------------------------------------------------------------------------
_BAND_NAMES = ",".join(b.name for b in THESIS_BANDS)


def _add_compare(sub: Any) -> None:
    p = _parser(
        sub,
        "compare",
        "controllers × current bands × seeded episodes: the thesis Tables 5.2/5.3 comparison",
        "Run the valve-turning task with each controller in each band of the perturbation "
        f"jet's power (thesis Table 5.3), {DEFAULT_EPISODES} seeded episodes per cell by "
        "default, learning the approach DMP from the shipped close-manipulation "
        "demonstrations (the scenario's DOF groups, thesis Table 5.1; a controller that "
        "declares its own learns those from the same demonstrations: tpik the tool's six "
        "DOFs, thesis 5.5), and print one row per controller × band: episodes, S/B/F counts, "
        "success rate with its 95 % Wilson interval, mean ± std final end-effector and "
        "vehicle distance to the average demonstration's end, mean saturation fraction and "
        "sim-seconds per wall-second; then, per band, each pair of controllers on the same "
        "seeds with the exact McNemar test. Episode i of every cell uses seed SEED + i, so all "
        "controllers meet the same conditions. Writes results.json (uvms-compare/4), "
        "results.csv, table.txt/.md, run.json (with the DOF groups each controller's DMP "
        "learned and what its defaults were tuned with: the one uvms tune-weights budget, on "
        "seeds no comparison from seed 0 reports), episodes/*.json and the figures "
        "success_vs_current.png and dofs.png. Every finished episode is saved at once: after "
        "Ctrl-C, the same command with the same --out resumes. With no options it runs "
        f"{len(DEFAULT_CONTROLLERS)} controllers × 5 bands × {DEFAULT_EPISODES} episodes "
        "and takes under 10 minutes on 2 cores.",
        "  uvms compare\n"
        "  uvms compare --controllers uncoupled,hqp --bands 0-20,50-70 --episodes 10\n"
        "  uvms compare --out results/main --jobs 4          # re-run to resume\n"
        "  uvms compare --scheduler tcp://10.0.0.5:8786 --episodes 50 --json > results.json",
    )
    p.add_argument(
        "--controllers",
        default=",".join(DEFAULT_CONTROLLERS),
        metavar="LIST",
        help="comma-separated controller names (default: %(default)s)",
    )
    p.add_argument(
        "--bands",
        default=_BAND_NAMES,
        metavar="LIST",
        help="jet power bands: thesis names or LO-HI percent ranges, comma-separated "
        "(default: the five of Table 5.3, 0-20,20-35,35-50,50-70,70-100)",
    )
    p.add_argument(
        "--episodes",
        type=_positive,
        default=DEFAULT_EPISODES,
        metavar="N",
        help="episodes per controller × band (default: %(default)s)",
    )
    p.add_argument(
        "--seed", type=_non_negative, default=0, help="seed of episode 0 (default: %(default)s)"
    )
    p.add_argument(
        "--scenario",
        metavar="NAME|FILE",
        help="base scenario, a catalogue name or a .toml file; the jet power is set per band "
        "(default: the shipped close set's scenario with the band_none current)",
    )
    p.add_argument(
        "--demos",
        metavar="DIR",
        help="demonstration set to learn the approach DMP from, for every controller "
        "(default: the scenario's [dmp], else the shipped close-manipulation set)",
    )
    p.add_argument("--out", metavar="DIR", help="output folder (default: a new results/compare-*)")
    p.add_argument("--json", action="store_true", help="print results.json to stdout")
    _conditions_option(p, "realistic")
    _executor_options(p)
    p.set_defaults(handler=_compare)


def _compare(args: argparse.Namespace) -> int:
    from scenarios.demonstrations.cli import demonstrations_argument

    controllers = parse_controllers(args.controllers)
    bands = parse_bands(args.bands)
    demos = None if args.demos is None else demonstrations_argument(args.demos, "--demos")
    conditions = resolve_conditions(args.conditions)
    scenario = None if args.scenario is None else scenario_argument(args.scenario)
    from scenarios.experiments.compare import (
        CompareSettings,
        approach_references,
        compare_jobs,
        default_demonstrations,
        default_scenario,
        run_compare,
        with_demonstrations,
    )

    scenario = conditions.apply(scenario or default_scenario())
    if demos is None and scenario.dmp is None:
        demos = default_demonstrations()
    scenario = with_demonstrations(scenario, demos)
    references = approach_references(scenario, controllers)
    if scenario.dmp is None:
        print(
            "uvms compare: note: no demonstration set (pass --demos DIR); the approach is the "
            "scenario's scripted minimum-jerk motion",
            file=sys.stderr,
        )
    settings = CompareSettings(
        scenario, references, controllers, bands, args.episodes, args.seed, conditions.describe()
    )
    out = Path(args.out) if args.out else _fresh_folder("compare")
    store = EpisodeStore(out)
    total = len(compare_jobs(settings))
    kept = store.count()
    print(
        f"uvms compare: {_count(len(controllers), 'controller')} × {_count(len(bands), 'band')} "
        f"× {_count(args.episodes, 'episode')} = {_count(total, 'episode')} on {_where(args)} "
        f"→ {out}" + (f" (resuming: {kept} already there)" if kept else ""),
        file=sys.stderr,
    )
    try:
        result = run_compare(
            settings,
            out,
            workers=args.jobs,
            scheduler=args.scheduler,
            progress=ProgressPrinter("compare"),
            command=["uvms", *args.argv],
        )
    except KeyboardInterrupt:
        print(
            f"\nuvms compare: interrupted; {store.count()} of {total} episodes are saved in "
            f"{out}; run the same command with --out {out} to resume",
            file=sys.stderr,
        )
        return INTERRUPTED
    if args.json:
        print(json.dumps(result.document, indent=2))
    else:
        print(result.table)
        names = sorted({Path(f).name for f in result.files} | {"episodes/"})
        print(f"\nresults in {out}: {', '.join(names)}")
    return 0


# ----- run ----------------------------------------------------------------------------------
def _add_run(sub: Any) -> None:
    p = _parser(
        sub,
        "run",
        "one episode: summary, log, figures, optionally a video",
        "Run one valve-turning episode of a scenario (a .toml file or a catalogue name) and "
        "print its outcome (S, B or F with the reason) and metrics. Writes the log "
        "(<scenario>_seed<seed>.npz/.csv), its summary JSON and the figures _dofs.png "
        "(per-DOF trajectories against the demonstrations), _thrust.png and _ft.png (F/T by "
        "stage) to --out; --video renders the episode offscreen to an MP4 (MuJoCo's EGL "
        "renderer: no display needed).",
        "  uvms run calm\n"
        "  uvms run far_manipulation --controller hqp --seed 3 --out results/hqp3\n"
        "  uvms run band_high --controller tpik --video results/tpik_high.mp4",
    )
    p.add_argument("scenario", metavar="SCENARIO", help="a scenario .toml file or catalogue name")
    p.add_argument(
        "--controller", metavar="NAME", help="controller (default: the scenario's [controller])"
    )
    p.add_argument("--seed", type=_non_negative, default=0, help="episode seed (default: 0)")
    p.add_argument("--out", metavar="DIR", help="output folder (default: a new results/run-*)")
    p.add_argument("--video", metavar="FILE.mp4", help="render the episode to this MP4 file")
    _conditions_option(p, None)
    p.set_defaults(handler=_run)


def _run(args: argparse.Namespace) -> int:
    from uvms_opt.registry import available_controllers

    if args.controller is not None and args.controller not in available_controllers():
        valid = ", ".join(available_controllers())
        raise ScenarioError(f"--controller {args.controller!r}: unknown; valid: {valid}")
    if args.video is not None and Path(args.video).suffix.lower() != ".mp4":
        raise ScenarioError(f"--video {args.video!r}: the file name must end in .mp4")
    conditions = None if args.conditions is None else resolve_conditions(args.conditions)
    scenario = scenario_argument(args.scenario)
    if conditions is not None:
        scenario = conditions.apply(scenario)
    from scenarios.controller_dmp import scenario_for_controller
    from scenarios.experiments.single import format_summary, run_single

    out = Path(args.out) if args.out else _fresh_folder(f"run-{scenario.name}-seed{args.seed}")
    controller = args.controller or scenario.controller.name
    scenario = scenario_for_controller(scenario, controller)
    print(f"uvms run: {scenario.name}, seed {args.seed}, {controller} → {out}", file=sys.stderr)
    try:
        result, files = run_single(scenario, args.controller, args.seed, out, video=args.video)
    except KeyboardInterrupt:
        print("\nuvms run: interrupted; nothing was written", file=sys.stderr)
        return INTERRUPTED
    print(format_summary(result))
    print(f"\nfiles: {', '.join(str(f) for f in files)}")
    return 0


# ----- mission ------------------------------------------------------------------------------
def _add_mission(sub: Any) -> None:
    p = _parser(
        sub,
        "mission",
        "a long-term mission: find the panel, reach N valve configurations",
        "Run a long-term mission (thesis 5.7): a STRIPS/A* planner inspects the tank from "
        "inspection points 2-3 m from the walls, finds the panel (moved between configurations "
        "to places the robot is not told), reads the valves with the camera and turns valves "
        "until each requested configuration holds. Every turning attempt is a closed-loop "
        "episode (S, B or F with its reason); a failed attempt is recorded and the planner "
        "replans. Legs and looks are modelled (durations, navigation errors), the frames are "
        "rendered and read by the robot's detector. Writes mission.json, summary.txt (the "
        "thesis's Tables 5.4/5.5), timeline.png and every attempt's summary and log "
        "(episodes/, logs/) to --out; run again with the same --out after Ctrl-C, it resumes "
        "(the attempts already there are not run again).",
        "  uvms mission\n"
        "  uvms mission --config my_mission.toml --controller hqp --seed 2 --out results/m2",
    )
    p.add_argument(
        "--config",
        metavar="FILE",
        help="a mission .toml file with a [mission] table (default: the shipped "
        "nine-configuration mission)",
    )
    p.add_argument(
        "--controller", metavar="NAME", help="controller (default: the scenario's [controller])"
    )
    p.add_argument(
        "--seed", type=_non_negative, help="mission seed (default: the file's [mission] seed)"
    )
    p.add_argument("--out", metavar="DIR", help="output folder (default: a new results/mission-*)")
    p.set_defaults(handler=_mission)


def _mission(args: argparse.Namespace) -> int:
    import dataclasses

    from uvms_opt.registry import available_controllers

    if args.controller is not None and args.controller not in available_controllers():
        valid = ", ".join(available_controllers())
        raise ScenarioError(f"--controller {args.controller!r}: unknown; valid: {valid}")
    from scenarios.mission.config import (
        check_against,
        default_mission_path,
        load_base_scenario,
        load_mission,
    )

    config = load_mission(args.config or default_mission_path())
    if args.seed is not None:
        config = dataclasses.replace(config, seed=args.seed)
    scenario = load_base_scenario(config)
    check_against(config, scenario)
    from scenarios.experiments.sweep import EpisodeStore
    from scenarios.mission.execute import run_mission
    from scenarios.mission.report import summary_table, write_mission

    out = Path(args.out) if args.out else _fresh_folder(f"mission-{config.name}")
    controller = args.controller or scenario.controller.name
    n = len(config.configurations) + config.draws.configurations
    store = EpisodeStore(out)
    print(
        f"uvms mission: {config.name}, {n} configurations, seed {config.seed}, {controller} → "
        f"{out}",
        file=sys.stderr,
    )
    if store.count():
        print(
            f"uvms mission: resuming: {store.count()} attempts already in {out} are taken "
            "from there",
            file=sys.stderr,
        )

    def progress(line: str) -> None:
        print(line, file=sys.stderr, flush=True)

    try:
        log = run_mission(config, scenario, args.controller, progress, store)
    except KeyboardInterrupt:
        print(
            f"\nuvms mission: interrupted; {store.count()} attempts are saved in {out}: run the "
            "same command with --out to resume",
            file=sys.stderr,
        )
        return INTERRUPTED
    files = write_mission(log, out)
    print(summary_table(log))
    print(f"files: {', '.join(str(f) for f in files)}")
    return 0


# ----- regress ------------------------------------------------------------------------------
def _add_regress(sub: Any) -> None:
    from scenarios.regression import SUITE

    cases = ",".join(case.name for case in SUITE)
    p = _parser(
        sub,
        "regress",
        "the scenario regression set against its stored baselines",
        "Run each regression case (a catalogue scenario with a fixed seed and its own "
        "controller, or the one named after @) and compare its outcome (exactly) and key "
        "metrics (within the tolerances of scenarios.regression) with the stored baselines. "
        "Exits 1 naming every regression. --update rewrites the baselines on purpose, after a "
        "reviewed change of behaviour.",
        "  uvms regress\n"
        "  uvms regress --cases calm#0,blocked_valve#0,band_medium#0@hqp\n"
        "  uvms regress --update            # then review and commit the baselines",
    )
    p.add_argument("--update", action="store_true", help="rewrite the baselines")
    p.add_argument(
        "--baselines",
        metavar="FILE",
        help="baselines file (default: the package's scenarios/baselines/regression.json)",
    )
    p.add_argument(
        "--cases",
        default=cases,
        metavar="LIST",
        help="SCENARIO#SEED[@CONTROLLER] cases (default: %(default)s)",
    )
    _executor_options(p)
    p.set_defaults(handler=_regress)


def _parse_cases(text: str) -> list:
    from scenarios.catalogue import catalogue
    from scenarios.regression import Case
    from uvms_opt.registry import available_controllers

    cases = []
    names = catalogue()
    controllers = available_controllers()
    for token in (t.strip() for t in text.split(",")):
        head, _, controller = token.partition("@")
        name, _, seed = head.partition("#")
        if name not in names or not seed.isdigit():
            raise ScenarioError(
                f"--cases: {token!r} is not SCENARIO#SEED[@CONTROLLER] with a catalogue scenario "
                f"({', '.join(names)}) and a non-negative seed"
            )
        if "@" in token and controller not in controllers:
            raise ScenarioError(
                f"--cases: {token!r}: unknown controller {controller!r}; valid: "
                f"{', '.join(controllers)}"
            )
        cases.append(Case(name, int(seed), controller or None))
    return cases


def _regress(args: argparse.Namespace) -> int:
    from scenarios.experiments.jobs import EpisodeJob
    from scenarios.logs import write_json
    from scenarios.regression import TOLERANCES, baseline_path, compare_with_baseline

    cases = _parse_cases(args.cases)
    from scenarios.scenario import load_catalogue

    path = Path(args.baselines) if args.baselines else baseline_path()
    stored: dict = {}
    if path.exists() or not args.update:
        try:
            stored = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise ScenarioError(f"{path}: unreadable baselines ({exc}); run --update") from None
    missing = [case.name for case in cases if case.name not in stored]
    if missing and not args.update:
        raise ScenarioError(f"{path}: no baseline for {', '.join(missing)}; run --update")
    from scenarios.controller_dmp import scenario_for_controller

    jobs = []
    for case in cases:
        scenario = load_catalogue(case.scenario)
        controller = case.controller or scenario.controller.name
        scenario = scenario_for_controller(scenario, controller)
        jobs.append(EpisodeJob(case.name, scenario, controller, case.seed))
    print(f"uvms regress: {len(jobs)} cases on {_where(args)}", file=sys.stderr)
    try:
        summaries = run_sweep(
            jobs, workers=args.jobs, scheduler=args.scheduler, progress=ProgressPrinter("regress")
        )
    except KeyboardInterrupt:
        print("\nuvms regress: interrupted; no baseline was changed", file=sys.stderr)
        return INTERRUPTED
    observed = {}
    for s in summaries:
        metrics = s["metrics"] or {}
        observed[s["key"]] = {
            "outcome": s["outcome"],
            "reason": s["reason"],
            "metrics": {k: metrics.get(k) for k in TOLERANCES},
        }
    if args.update:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_json(path, {**stored, **observed})
        print(f"baselines of {', '.join(observed)} written to {path}")
        return 0
    regressions = []
    for key, obs in observed.items():
        diffs = compare_with_baseline(obs, stored[key])
        print(f"{'ok  ' if not diffs else 'FAIL'} {key}: {obs['outcome']} — {obs['reason']}")
        for d in diffs:
            print(f"       {d}")
        if diffs:
            regressions.append(key)
    if regressions:
        print(f"{len(regressions)} of {len(observed)} cases regressed: {', '.join(regressions)}")
        return 1
    print(f"all {len(observed)} cases match their baselines")
    return 0


# ----- tune-weights -------------------------------------------------------------------------
def _add_tune_weights(sub: Any) -> None:
    from scenarios.experiments.budget import TUNING_BUDGET as B

    p = _parser(
        sub,
        "tune-weights",
        "tune a controller's weights and gains with Optuna over seeded episodes",
        "An Optuna (TPE) study of the controller's task weights and gains: each trial runs "
        "the scenario for --episodes seeds and scores J = (1 − S/N) + (½ min(ē/0.1 m, 1) + "
        "½ ū)/(N + 1) — success first, then the mean final end-effector error ē and the "
        "effort ū (mean saturation fraction). Trial 0 is the baseline (the scenario's "
        "parameters, else the defaults). With no options but --controller it spends the one "
        f"budget every controller gets: {B.trials} trials × {B.episodes} episodes of the "
        f"compare's default scenario (the controller's own DMP on the shipped close set) under "
        f"{B.conditions} conditions, the jet power drawn in {B.band} % on seeds {B.seed}–"
        f"{B.seed + B.episodes - 1}, which no comparison from seed 0 reports (uvms compare "
        "records in run.json what each controller's defaults were tuned with). Another "
        "--scenario keeps its own current unless --band is given. The study is stored in "
        "--storage (default: sqlite:///OUT/study.db); --trials is the number of finished trials "
        "the study should have, so the same command resumes an interrupted study. Prints the "
        "best weights as a scenario-ready [controller] TOML section and writes best.toml, "
        "trials.csv and pareto.png (error vs effort). The controller says what may be tuned "
        "and in which range (its class's tunable_parameters); of the built-in ones, all but "
        "reference.",
        "  uvms tune-weights --controller tpik                 # the budget\n"
        "  uvms tune-weights --controller hqp --scenario band_high --trials 40\n"
        "  uvms tune-weights --controller tpik --trials 30 --storage sqlite:///tpik.db "
        "--scheduler tcp://10.0.0.5:8786",
    )
    p.add_argument("--controller", required=True, metavar="NAME", help="the tuned controller")
    p.add_argument(
        "--scenario",
        metavar="NAME|FILE",
        help="scenario of every trial (default: the compare's default scenario)",
    )
    p.add_argument(
        "--band",
        metavar="LO-HI|NAME",
        help="jet power range each episode draws its power in from its seed (default: "
        f"{B.band} with the default scenario, else the --scenario's own current)",
    )
    p.add_argument(
        "--trials",
        type=_positive,
        default=B.trials,
        metavar="N",
        help="finished trials (default: %(default)s)",
    )
    p.add_argument(
        "--episodes",
        type=_positive,
        default=B.episodes,
        metavar="N",
        help="episodes per trial (default: %(default)s)",
    )
    p.add_argument(
        "--seed",
        type=_non_negative,
        default=B.seed,
        help="first episode seed and TPE seed (default: %(default)s)",
    )
    p.add_argument("--storage", metavar="URL", help="Optuna storage (sqlite:///FILE)")
    p.add_argument("--study-name", metavar="NAME", help="default: <controller>-<scenario>")
    p.add_argument("--out", metavar="DIR", help="output folder (default: a new results/tune-*)")
    _conditions_option(p, B.conditions)
    _executor_options(p)
    p.set_defaults(handler=_tune_weights)


def _tune_weights(args: argparse.Namespace) -> int:
    from scenarios.experiments import tuning
    from scenarios.experiments.bands import band_from_text
    from scenarios.experiments.budget import TUNING_BUDGET as B

    if len(parse_controllers(args.controller, "--controller")) != 1:
        raise ScenarioError(f"--controller {args.controller!r}: tune one controller at a time")
    tuning.check_tunable(args.controller)
    if args.storage is not None and "://" not in args.storage:
        raise ScenarioError(
            f"--storage {args.storage!r}: expected a storage URL such as sqlite:///study.db"
        )
    band_text = args.band if args.band is not None else B.band if args.scenario is None else None
    band = None if band_text is None else band_from_text(band_text, "--band")
    conditions = resolve_conditions(args.conditions)
    from scenarios.experiments.compare import (
        approach_references,
        default_demonstrations,
        default_scenario,
        with_demonstrations,
    )

    if args.scenario is None:
        scenario = default_scenario()
        if scenario.dmp is None:
            scenario = with_demonstrations(scenario, default_demonstrations())
    else:
        scenario = scenario_argument(args.scenario)
    scenario = conditions.apply(scenario)
    reference = approach_references(scenario, [args.controller])[args.controller]
    settings = tuning.TuningSettings(
        scenario,
        args.controller,
        args.trials,
        args.episodes,
        args.seed,
        band=band,
        reference=reference if reference.source is not None else None,
    )
    out = Path(args.out) if args.out else _fresh_folder(f"tune-{args.controller}-{scenario.name}")
    out.mkdir(parents=True, exist_ok=True)
    storage = args.storage or f"sqlite:///{out / 'study.db'}"

    def report(number: int, total: int, trial: tuning.Score, best: tuning.Score) -> None:
        print(
            f"tune-weights [{number}/{total}] J = {trial.value:.4f} ({trial.outcomes}, EE "
            f"{trial.ee_error_m:.3f} m, effort {trial.effort:.3f}); best J = {best.value:.4f}",
            file=sys.stderr,
            flush=True,
        )

    print(
        f"uvms tune-weights: {args.controller} on {scenario.name} ("
        f"{'its own current' if band is None else f'jet {band.interval} %'}, "
        f"{conditions.describe()}), {args.trials} trials × {args.episodes} episodes (seeds "
        f"{args.seed}–{args.seed + args.episodes - 1}) on {_where(args)}, study in {storage}",
        file=sys.stderr,
    )
    try:
        with open_executor(args.jobs, args.scheduler) as executor:
            result = tuning.tune_weights(settings, storage, executor, args.study_name, report)
    except KeyboardInterrupt:
        print(
            f"\nuvms tune-weights: interrupted; finished trials are stored in {storage}; run "
            f"the same command with --storage {storage} to continue",
            file=sys.stderr,
        )
        return INTERRUPTED
    snippet = controller_section(args.controller, result.best_params)

    atomic_write_bytes(out / "best.toml", snippet.encode())
    tuning.write_trials_csv(out / "trials.csv", result)
    tuning.pareto_plot(out / "pareto.png", result, f"{args.controller} on {scenario.name}")
    b, r = result.baseline, result.best
    print(
        f"baseline: J = {b.value:.4f} (success {100 * b.success_rate:.0f} %, EE "
        f"{b.ee_error_m:.3f} m, effort {b.effort:.3f})\n"
        f"best:     J = {r.value:.4f} (success {100 * r.success_rate:.0f} %, EE "
        f"{r.ee_error_m:.3f} m, effort {r.effort:.3f}) after {result.trials} trials\n"
    )
    print(snippet)
    print(f"files in {out}: best.toml, trials.csv, pareto.png; study in {storage}")
    return 0


# ----- tune-dmp -----------------------------------------------------------------------------
def _add_tune_dmp(sub: Any) -> None:
    p = _parser(
        sub,
        "tune-dmp",
        "auto-tune the DMP's Gaussians and stiffness per DOF group (thesis 3.4.4)",
        "Search K (Gaussians), K^P_min and K^P_max per DOF group (thesis algorithm 3.1, Table "
        "5.9 search space by default) on a demonstration set, and print the best per group "
        "and a scenario-ready [dmp] TOML section. --method fast (default) scores every "
        "combination in vectorised batches and re-checks its best ones with the grid's own "
        "evaluation; --method grid is algorithm 3.1 itself (38,610 combinations by default: "
        "slow).",
        "  uvms tune-dmp close\n"
        "  uvms tune-dmp close --method grid --gaussians 5,15,1 --kp 0.5,4,0.5\n"
        "  uvms tune-dmp high_current --groups 5.6 --out high_current_dmp.toml --json",
    )
    p.add_argument(
        "demos",
        metavar="DEMOS",
        help="a demonstration file or folder (uvms-demo/1), or a shipped set (close, far, "
        "high_current)",
    )
    p.add_argument("--method", choices=("fast", "grid"), default="fast", help="default: fast")
    p.add_argument(
        "--groups",
        choices=("5.1", "5.6", "5.7"),
        default="5.1",
        help="the thesis table whose DOF groups are tuned (default: 5.1)",
    )
    p.add_argument("--gaussians", metavar="MIN,MAX,STEP", help="K range (default: 3,20,1)")
    p.add_argument("--kp", metavar="MIN,MAX,STEP", help="K^P range (default: 0,6.5,0.1)")
    p.add_argument("--dt", type=float, default=0.1, metavar="S", help="control period [s]")
    p.add_argument("--out", metavar="FILE.toml", help="write the [dmp] section to this file")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.set_defaults(handler=_tune_dmp)


def _triple(option: str, text: str | None, default: tuple) -> tuple:
    if text is None:
        return default
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 3:
        raise ScenarioError(f"{option} {text!r}: expected MIN,MAX,STEP (three numbers)")
    return values


def _tune_dmp(args: argparse.Namespace) -> int:
    import dmp
    from scenarios.demonstrations.cli import demonstrations_argument

    demos_path = demonstrations_argument(args.demos, "DEMOS")
    if not (args.dt > 0):
        raise ScenarioError(f"--dt {args.dt}: must be positive")
    gaussians = _triple("--gaussians", args.gaussians, dmp.THESIS_GAUSSIANS)
    gaussians = tuple(int(v) if i < 2 else v for i, v in enumerate(gaussians))
    kp = _triple("--kp", args.kp, dmp.THESIS_KP)
    demos = dmp.load_demonstrations(demos_path)
    available = set(demos[0].dofs)
    groups = [g for g in dmp.thesis_groups(args.groups) if set(g.dofs) <= available]
    if not groups:
        raise ScenarioError(f"{args.demos}: no thesis DOF group is fully present in the demos")
    tuner = dmp.tune_fast if args.method == "fast" else dmp.tune_grid
    n = dmp.n_combinations(gaussians, kp)
    print(
        f"uvms tune-dmp: {args.method} search of {n} combinations per group, "
        f"{len(groups)} groups, {len(demos)} demonstrations",
        file=sys.stderr,
    )
    try:
        results = tuner(
            demos,
            groups,
            gaussians=gaussians,
            kp=kp,
            dt_s=args.dt,
            progress=dmp.print_progress("tune-dmp"),
        )
    except KeyboardInterrupt:
        print("\nuvms tune-dmp: interrupted; nothing was written", file=sys.stderr)
        return INTERRUPTED
    section = dmp_section(args.demos, results.values())
    if args.out:
        atomic_write_bytes(Path(args.out), section.encode())
    if args.json:
        print(json.dumps([r._asdict() for r in results.values()], indent=2))
        return 0
    print(
        f"{'group':<12} {'K':>3} {'KP_min':>7} {'KP_max':>7} {'error':>9} {'evals':>7} {'wall':>7}"
    )
    for r in results.values():
        print(
            f"{r.group:<12} {r.n_gaussians:>7} {r.kp_min:>7.2f} {r.kp_max:>7.2f} "
            f"{r.error:>7.4f} {r.evaluations:>7} {r.wall_time_s:>6.1f}s"
        )
    print()
    print(section)
    return 0


# ----- feasibility --------------------------------------------------------------------------
def _add_feasibility(sub: Any) -> None:
    p = _parser(
        sub,
        "feasibility",
        "offline check: can the robot follow this trajectory under this current?",
        "Check each demonstration of a file or folder offline (uvms_opt.feasibility): (1) "
        "kinematics, the geometric IK within the joint limits; (2) thrust, the wrench the "
        "trajectory needs under the current within the thrusters' limits; with --optimise "
        "(3) the closest trajectory the robot can follow (a whole-trajectory NLP). Names the "
        "first infeasible time and the binding joint, thruster or workspace limit. Exits 0 "
        "when every trajectory is feasible, 1 otherwise.",
        "  uvms feasibility close\n"
        "  uvms feasibility close --current high --plot margins.png\n"
        "  uvms feasibility far --current 0.0,-0.3,0.0 --optimise --json\n"
        "  uvms feasibility close --current maximum --hold",
    )
    p.add_argument(
        "path",
        metavar="PATH",
        help="a demonstration file or folder (uvms-demo/1), or a shipped set (close, far, "
        "high_current)",
    )
    p.add_argument(
        "--current",
        default="0,0,0",
        metavar="SPEC",
        help="a thesis band name, a jet power in percent, or a world vector X,Y,Z [m/s] "
        "(default: 0,0,0)",
    )
    p.add_argument("--optimise", action="store_true", help="also run check (3), the NLP")
    p.add_argument(
        "--solver",
        choices=("sqp", "ipopt", "fatrop"),
        default="sqp",
        help="check (3)'s NLP solver: Gauss-Newton SQP (default) or CasADi's exact-Hessian ones",
    )
    p.add_argument("--json", action="store_true", help="print the reports as JSON")
    p.add_argument("--plot", metavar="FILE.png", help="margins of the first trajectory")
    p.add_argument(
        "--hold",
        action="store_true",
        help="also check the station hold at each trajectory's end: the vehicle at rest, the "
        "tool pushing with --push into the panel (held at its heading? the strongest flow "
        "along the current held there and at the best heading); informs, the exit code stays "
        "the trajectory's",
    )
    p.add_argument(
        "--push",
        type=float,
        default=None,
        metavar="N",
        help="the push of --hold [N] (default: the task's push_force_n, 15 N)",
    )
    p.set_defaults(handler=_feasibility)


def _current_spec(text: str) -> str | float | list[float]:
    names = [b.name for b in THESIS_BANDS]
    if text in names:
        return text
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) == 1:
        return values[0]
    if len(values) == 3:
        return values
    raise ScenarioError(
        f"--current {text!r}: give a band ({', '.join(names)}), a jet power in percent or "
        "a vector X,Y,Z in m/s"
    )


def _feasibility(args: argparse.Namespace) -> int:
    from scenarios.demonstrations.cli import demonstrations_argument
    from scenarios.task import TaskConfig
    from uvms_opt.feasibility.checker import print_reports

    spec = _current_spec(args.current)
    path = demonstrations_argument(args.path, "PATH")
    push = TaskConfig().push_force_n if args.push is None else args.push
    if not (push >= 0.0 and push < float("inf")):
        raise ScenarioError(f"--push {args.push!r}: must be a force ≥ 0 in newtons")
    return print_reports(
        path, spec, args.optimise, args.solver, args.json, args.plot, args.hold, push
    )


# ----- registration -------------------------------------------------------------------------
def register(subparsers: Any) -> None:
    """Add the experiment commands to the ``uvms`` sub-command parsers."""
    for add in (
        _add_compare,
        _add_run,
        _add_mission,
        _add_regress,
        _add_tune_weights,
        _add_tune_dmp,
        _add_feasibility,
    ):
        add(subparsers)


__all__ = ["INTERRUPTED", "register", "scenario_argument"]
