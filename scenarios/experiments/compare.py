"""``uvms compare``: controllers × current bands × N seeded episodes, and their statistics.

The sweep of thesis 5.6 (Tables 5.2 and 5.3), extended to several controllers: every controller
runs the same N episodes in every band of the perturbation jet's power. Episode ``i`` of every
cell uses seed ``seed + i``, so within a band all controllers meet the same start poses, jet
powers, turbulence and sensor noise (a paired comparison); the bands are
:mod:`scenarios.experiments.bands`, the statistics :mod:`scenarios.experiments.stats` (per
cell) and :mod:`scenarios.experiments.paired` (per pair of controllers in a band).

The approach reference is the DMP learned from a demonstration set: ``demonstrations``, else
the scenario's own ``[dmp]``, else its scripted approach; the default sweep
(:func:`default_scenario`) uses the shipped close-manipulation set and the DMP tuned on it. A
controller that declares its own ``reference_groups`` (``tpik``: the tool's six DOFs) learns
them from the same demonstrations (:mod:`scenarios.controller_dmp`); every other controller the
scenario's DMP as it is. Each distinct DMP is fitted once here (:func:`approach_references`)
and shipped with the jobs of the controllers that learn it, so workers never read the
demonstration files.

:func:`run_compare` runs the sweep (:func:`scenarios.experiments.sweep.run_sweep`, resumable
from its folder) and writes ``results.json``, ``results.csv``, the tables, ``run.json`` and the
figures.
"""

from __future__ import annotations

import dataclasses
import datetime
import hashlib
import time
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from robot_model.errors import RobotModelError
from scenarios.controller_dmp import gain_table, scenario_for_controller
from scenarios.errors import ScenarioError
from scenarios.experiments import paired, plots, provenance, report
from scenarios.experiments.arguments import (
    BAND_WORLD,
    DEFAULT_CONTROLLERS,
    DEFAULT_EPISODES,
    parse_controllers,
)
from scenarios.experiments.bands import THESIS_BANDS, Band, band_scenario
from scenarios.experiments.budget import tuned_with
from scenarios.experiments.holding import SweepHolds
from scenarios.experiments.jobs import EpisodeJob, metric
from scenarios.experiments.stats import cell_row
from scenarios.experiments.sweep import EpisodeStore, Progress, run_sweep
from scenarios.logs import atomic_write_bytes, load_log, write_json
from scenarios.references import ReferenceSource
from scenarios.runner import build_reference
from scenarios.scenario import DmpConfig, Scenario, load_catalogue, load_scenario
from uvms_opt.errors import ControllerError


def default_demonstrations() -> Path | None:
    """The shipped close-manipulation demonstration set, if this installation has one."""
    from scenarios.demos import shipped_path

    folder = shipped_path("close")
    return folder if folder.is_dir() and any(folder.glob("*.csv")) else None


def default_scenario() -> Scenario:
    """The default sweep's base scenario.

    The shipped close set's ``scenario.toml`` (its start distribution and its tuned DMP on the
    set) with the catalogue's band current (:data:`BAND_WORLD`: the perturbation jet and its
    turbulence); without a shipped set, the catalogue's :data:`BAND_WORLD` itself.
    """
    world = load_catalogue(BAND_WORLD)
    folder = default_demonstrations()
    if folder is None or not (folder / "scenario.toml").is_file():
        return world
    return dataclasses.replace(load_scenario(folder / "scenario.toml"), current=world.current)


@dataclasses.dataclass(frozen=True)
class ApproachReference:
    """The approach reference a controller's episodes of a sweep use.

    Attributes:
        source: The fitted reference shipped with each job (None: the scenario's scripted one).
        identity: A hash of what defines it (demonstration data, DMP settings).
        demonstrations: The demonstrations it was learned from (empty for a scripted one).
        description: In words, for reports.
        groups: The DOF groups the DMP learned, in its order (empty for a scripted one, which
            commands every DOF).
        config: The ``[dmp]`` table it was learned with, as a scenario file writes it (groups
            and their gains; None for a scripted one).
    """

    source: ReferenceSource | None
    identity: str
    demonstrations: tuple = ()
    description: str = "the scenario's scripted minimum-jerk approach (no demonstrations)"
    groups: tuple[tuple[str, ...], ...] = ()
    config: dict[str, Any] | None = None

    def record(self) -> dict[str, Any]:
        """What ``run.json`` keeps of it: groups, description, identity, ``[dmp]`` table."""
        return {
            "kind": "dmp" if self.groups else "scripted",
            "groups": [list(g) for g in self.groups],
            "description": self.description,
            "identity": self.identity,
            "dmp": self.config,
        }


def approach_reference(
    scenario: Scenario, demonstrations: str | Path | None = None
) -> tuple[Scenario, ApproachReference]:
    """Fit the sweep's DMP: from ``demonstrations``, else from the scenario's ``[dmp]``.

    Returns:
        The scenario (its ``[dmp]`` naming the demonstrations used) and the reference.

    Raises:
        ScenarioError: Missing or unreadable demonstrations, or a DMP that cannot be learned.
    """
    import dmp

    scenario = with_demonstrations(scenario, demonstrations)
    if scenario.dmp is None:
        return scenario, ApproachReference(None, "scripted")
    cfg = scenario.dmp
    source = build_reference(scenario, scenario.world.control_period_s)
    if cfg.kind == "parametric":  # one set and one gain table per strategy (thesis 5.8)
        sets = [(scenario.resolve(st.demonstrations), st.groups) for st in cfg.strategies]
    else:
        sets = [(scenario.resolve(cfg.demonstrations), cfg.groups)]
    digest = hashlib.sha256(repr((cfg.kind, cfg.alpha, cfg.mode)).encode())
    demos: list = []
    for path, table in sets:
        digest.update(repr(table).encode())
        for demo in dmp.load_demonstrations(path):
            demos.append(demo)
            digest.update(np.ascontiguousarray(demo.t_s).tobytes())
            digest.update(np.ascontiguousarray(demo.positions).tobytes())
            digest.update(repr((demo.dofs, demo.frame, demo.strategy, demo.parameter)).encode())
    model_groups = getattr(source.model, "groups_", None)
    if model_groups:
        groups = tuple(tuple(g.dofs) for g in model_groups)
    elif cfg.kind == "parametric":
        groups = tuple(tuple(g.dofs) for g in gain_table(cfg.strategies[0].groups))
    else:
        groups = (tuple(source.dofs),)
    learned = "; ".join("+".join(g) for g in groups)
    package = Path(str(resources.files("scenarios"))).parent.resolve()
    places = []
    for path, _ in sets:
        where = Path(path).resolve()
        places.append(str(where.relative_to(package) if where.is_relative_to(package) else where))
    if cfg.kind == "parametric":
        text = (
            f"p-DMP over {len(sets)} strategies ({', '.join(places)}; each its own gains, "
            f"{cfg.mode}; DOF groups {learned}) learned from {len(demos)} demonstrations, mixed "
            "by the current force estimated before each attempt"
        )
    else:
        gains = f"Table {cfg.groups}" if isinstance(cfg.groups, str) else "the [dmp]'s"
        text = (
            f"DMP over {learned} ({gains} gains, {cfg.mode}) learned from {len(demos)} "
            f"demonstrations in {places[0]}"
        )
    demos = tuple(demos)
    config = scenario.to_dict().get("dmp")
    return scenario, ApproachReference(source, digest.hexdigest(), demos, text, groups, config)


def with_demonstrations(scenario: Scenario, demonstrations: str | Path | None) -> Scenario:
    """The scenario with its ``[dmp]`` learning from ``demonstrations`` (None: unchanged).

    Raises:
        ScenarioError: ``demonstrations`` does not exist.
    """
    if demonstrations is None:
        return scenario
    folder = Path(demonstrations)
    if not folder.exists():
        raise ScenarioError(f"demonstrations {str(folder)!r}: no such file or folder")
    cfg = scenario.dmp or DmpConfig(demonstrations=str(folder))
    cfg = dataclasses.replace(cfg, demonstrations=str(folder.resolve()))
    return dataclasses.replace(scenario, dmp=cfg)


def approach_references(
    scenario: Scenario, controllers: Sequence[str]
) -> dict[str, ApproachReference]:
    """Each controller's approach reference, one fit per distinct DMP they learn.

    A controller's DMP is the scenario's as it runs it (:func:`scenario_for_controller`: its
    ``reference_groups``, else the scenario's own); controllers learning the same DMP share one
    fitted reference.

    Raises:
        ScenarioError: As :func:`approach_reference`.
    """
    fitted: dict[str, ApproachReference] = {}
    out = {}
    for controller in controllers:
        own = scenario_for_controller(scenario, controller)
        key = repr(own.dmp)
        if key not in fitted:
            fitted[key] = approach_reference(own)[1]
        out[controller] = fitted[key]
    return out


@dataclasses.dataclass(frozen=True)
class CompareSettings:
    """What a compare sweep runs.

    Attributes:
        scenario: The base scenario (world, start, task); the jet power is set per band.
        references: Each controller's approach reference (:func:`approach_references`).
        controllers: Controller names, in table order.
        bands: Jet power bands, in table order.
        episodes: Episodes per controller × band.
        seed: Seed of the first episode of each cell (episode i: ``seed + i``).
        conditions: What the robot senses and how far the plant is from its model, in words
            (already applied to ``scenario``, see :mod:`scenarios.conditions`).
    """

    scenario: Scenario
    references: Mapping[str, ApproachReference]
    controllers: tuple[str, ...] = DEFAULT_CONTROLLERS
    bands: tuple[Band, ...] = THESIS_BANDS
    episodes: int = DEFAULT_EPISODES
    seed: int = 0
    conditions: str = "the scenario's own"

    def __post_init__(self) -> None:
        if self.episodes < 1:
            raise ScenarioError(f"--episodes {self.episodes}: must be at least 1")
        if self.seed < 0:
            raise ScenarioError(f"--seed {self.seed}: must be a non-negative integer")
        if not self.controllers or not self.bands:
            raise ScenarioError("a comparison needs at least one controller and one band")
        missing = [c for c in self.controllers if c not in self.references]
        if missing:
            raise ScenarioError(
                f"references: no approach reference for controllers {missing} "
                "(approach_references fits one for each)"
            )

    @classmethod
    def default(cls, **overrides: Any) -> CompareSettings:
        """The default sweep (:func:`default_scenario`, the shipped demonstrations)."""
        scenario = default_scenario()
        demos = None if scenario.dmp is not None else default_demonstrations()
        scenario = with_demonstrations(scenario, demos)
        controllers = overrides.get("controllers", DEFAULT_CONTROLLERS)
        return cls(scenario, approach_references(scenario, controllers), **overrides)

    @property
    def demonstrations(self) -> tuple:
        """The demonstrations every reference was learned from (empty for scripted ones)."""
        return next(iter(self.references.values())).demonstrations

    def descriptions(self) -> dict[str, str]:
        """Each controller's approach reference in words."""
        return {c: self.references[c].description for c in self.controllers}

    def seeds(self) -> range:
        """The episode seeds of every cell."""
        return range(self.seed, self.seed + self.episodes)


def episode_key(controller: str, band: Band, seed: int) -> str:
    """File stem of one compare episode, e.g. ``hqp_20-35_seed3``."""
    return f"{controller}_{band.label}_seed{seed}"


def compare_jobs(settings: CompareSettings) -> list[EpisodeJob]:
    """The sweep's episodes, interleaved (seed, band, controller) so cells fill up evenly.

    The first episode of the first band keeps its log for every controller (the per-DOF figure).
    """
    jobs = []
    first = (settings.seed, settings.bands[0])
    for seed in settings.seeds():
        for band in settings.bands:
            scenario = band_scenario(settings.scenario, band, seed)
            for controller in settings.controllers:
                reference = settings.references[controller]
                jobs.append(
                    EpisodeJob(
                        key=episode_key(controller, band, seed),
                        scenario=scenario_for_controller(scenario, controller),
                        controller=controller,
                        seed=seed,
                        reference=reference.source,
                        reference_id=reference.identity,
                        labels={"band": band.label},
                        keep_log=(seed, band) == first,
                    )
                )
    return jobs


def station_holds(
    settings: CompareSettings, summaries: Sequence[dict[str, Any]]
) -> tuple[dict[str, str | None] | None, dict[str, Any]]:
    """Each episode's station-hold label by key (:mod:`scenarios.experiments.holding`).

    Returns:
        The labels (None for an episode that never ran; None altogether when the sweep has no
        demonstrated station) and the ``station_hold`` record of ``results.json`` (the error in
        words when there is no station).
    """
    try:
        holds = SweepHolds.of(settings.scenario, settings.demonstrations)
    except (ScenarioError, ControllerError, RobotModelError) as exc:
        return None, {"error": f"{type(exc).__name__}: {exc}"}
    labels: dict[str, str | None] = {}
    for s in summaries:
        power = metric(s, "jet_power_percent")
        band = s["labels"].get("band", "")
        labels[s["key"]] = None if np.isnan(power) else holds.label(band, s["seed"], power)
    return labels, holds.record()


def summarise(
    settings: CompareSettings,
    summaries: Sequence[dict[str, Any]],
    holds: Mapping[str, str | None] | None = None,
) -> list[dict]:
    """One row per controller × band (:data:`scenarios.experiments.stats.ROW_KEYS`).

    ``holds``: the station-hold label of each episode by key (:func:`station_holds`), or None.
    """
    rows = []
    for controller in settings.controllers:
        for band in settings.bands:
            cell = [
                s
                for s in summaries
                if s["controller"] == controller and s["labels"].get("band") == band.label
            ]
            labels = None if holds is None else [holds.get(s["key"]) for s in cell]
            rows.append(cell_row(controller, band.label, cell, labels))
    return rows


@dataclasses.dataclass(frozen=True)
class CompareResult:
    """A finished comparison.

    Attributes:
        folder: Its output folder.
        document: The ``results.json`` document.
        table: The table as plain text.
        files: Files written.
    """

    folder: Path
    document: dict[str, Any]
    table: str
    files: tuple[Path, ...]


def run_compare(
    settings: CompareSettings,
    folder: str | Path,
    *,
    workers: int = 1,
    scheduler: str | None = None,
    progress: Progress | None = None,
    command: Sequence[str] = (),
) -> CompareResult:
    """Run (or resume) the sweep in ``folder`` and write its results, tables and figures.

    Args:
        settings: What to run.
        folder: Output folder; episodes already there (same configuration) are not rerun.
        workers: Local worker processes.
        scheduler: A Dask scheduler address instead of local workers.
        progress: Called after each finished episode.
        command: The command line, recorded in ``run.json``.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    started = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    revision = report.source_revision()  # at the start: the code the episodes run
    wall0 = time.perf_counter()
    store = EpisodeStore(folder)
    jobs = compare_jobs(settings)
    summaries = run_sweep(
        jobs, store=store, workers=workers, scheduler=scheduler, progress=progress
    )
    holds, hold_record = station_holds(settings, summaries)
    rows = summarise(settings, summaries, holds)
    pairs = paired.pair_comparisons(
        settings.controllers, [b.label for b in settings.bands], summaries
    )
    document = report.results_document(
        settings.scenario.name, settings.seed, rows, pairs, hold_record
    )
    document["conditions"] = settings.conditions
    files = report.write_results(folder, document)
    table, markdown = report.format_tables(document)
    footer = (
        f"{started[:10]}, revision {revision}, {provenance.versions_line()}; conditions: "
        f"{settings.conditions}; approach references: {_references_line(settings)}"
    )
    files.append(atomic_write_bytes(folder / "table.txt", f"{table}\n\n{footer}\n".encode()))
    files.append(atomic_write_bytes(folder / "table.md", f"{markdown}\n".encode()))
    title = (
        f"{settings.scenario.name}, {settings.episodes} episodes per cell, seeds "
        f"{settings.seed}–{settings.seed + settings.episodes - 1}; {settings.conditions}"
    )
    plot_path = folder / "success_vs_current.png"
    plots.success_vs_current(plot_path, rows, settings.bands, title)
    files.append(plot_path)
    pairs_path = folder / "pairs.png"
    plots.pairs_figure(pairs_path, document["pairs"], settings.controllers, settings.bands, title)
    files.append(pairs_path)
    first = [j for j in jobs if j.keep_log and store.log_path(j.key).exists()]
    logs = [(j.controller, load_log(store.log_path(j.key))) for j in first]
    band = settings.bands[0]
    dof_path = folder / "dofs.png"
    plots.dof_figure(
        dof_path,
        settings.demonstrations,
        logs,
        f"one reproduction per controller: jet {band.interval} % ({band.name or 'custom'}), "
        f"seed {settings.seed}",
    )
    files.append(dof_path)
    record = run_record(settings, command, started, time.perf_counter() - wall0, workers, scheduler)
    record["revision"] = revision
    files.append(write_json(folder / "run.json", record))
    return CompareResult(folder, document, table, tuple(files))


def _references_line(settings: CompareSettings) -> str:
    """The distinct references and the controllers that follow each, in words."""
    users: dict[str, list[str]] = {}
    for controller, text in settings.descriptions().items():
        users.setdefault(text, []).append(controller)
    return "; ".join(f"{', '.join(names)}: {text}" for text, names in users.items())


def run_record(
    settings: CompareSettings,
    command: Sequence[str],
    started: str,
    wall_s: float,
    workers: int,
    scheduler: str | None,
) -> dict[str, Any]:
    """``run.json``: how the sweep was run (for reports and for reproducing it)."""
    env = provenance.environment()
    return {
        "command": list(command),
        "started": started,
        "wall_time_s": wall_s,
        "executor": f"dask {scheduler}" if scheduler else f"{workers} local worker processes",
        "uvms_opt": env["versions"]["uvms-opt"],
        **env,
        "scenario": settings.scenario.to_dict(),
        "references": {c: settings.references[c].record() for c in settings.controllers},
        "tuned_with": {c: tuned_with(c, settings.seeds()) for c in settings.controllers},
        "conditions": settings.conditions,
        "controllers": list(settings.controllers),
        "bands": [
            {"label": b.label, "name": b.name, "lo_percent": b.lo, "hi_percent": b.hi}
            for b in settings.bands
        ],
        "episodes_per_cell": settings.episodes,
        "seeds": list(settings.seeds()),
    }


__all__ = [
    "BAND_WORLD",
    "DEFAULT_CONTROLLERS",
    "DEFAULT_EPISODES",
    "ApproachReference",
    "CompareResult",
    "CompareSettings",
    "approach_reference",
    "approach_references",
    "compare_jobs",
    "default_demonstrations",
    "default_scenario",
    "episode_key",
    "parse_controllers",
    "run_compare",
    "run_record",
    "summarise",
    "with_demonstrations",
]
