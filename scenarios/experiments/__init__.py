"""The experiments users run: comparisons, single runs, regression, tuning — locally or on Dask.

* :mod:`~scenarios.experiments.jobs`: one episode as plain picklable data, run without raising.
* :mod:`~scenarios.experiments.sweep`: jobs in local worker processes or on a Dask cluster,
  each finished episode saved as it arrives, resumed on a re-run.
* :mod:`~scenarios.experiments.compare`: controllers × current bands × seeded episodes
  (``uvms compare``), with :mod:`~scenarios.experiments.bands`,
  :mod:`~scenarios.experiments.stats` (per cell) and :mod:`~scenarios.experiments.paired` (exact
  McNemar per pair of controllers; :mod:`~scenarios.experiments.power` its power);
  :mod:`~scenarios.experiments.report` writes ``results.json`` (``uvms-compare/4``), CSV and
  tables, :mod:`~scenarios.experiments.plots` the figures.
* :mod:`~scenarios.experiments.tuning`: Optuna studies of controller weights
  (``uvms tune-weights``), by default on the one budget of
  :mod:`~scenarios.experiments.budget` that every compared controller gets.

Public names are imported on first use (PEP 562), as in :mod:`scenarios`.
"""

from __future__ import annotations

from robot_model.lazy_exports import lazy_attributes

_EXPORTS = {
    "Band": "scenarios.experiments.bands",
    "CompareResult": "scenarios.experiments.compare",
    "CompareSettings": "scenarios.experiments.compare",
    "DEFAULT_CONTROLLERS": "scenarios.experiments.compare",
    "DEFAULT_EPISODES": "scenarios.experiments.compare",
    "EpisodeJob": "scenarios.experiments.jobs",
    "EpisodeOutcome": "scenarios.experiments.jobs",
    "EpisodeStore": "scenarios.experiments.sweep",
    "PAIR_KEYS": "scenarios.experiments.paired",
    "ProgressPrinter": "scenarios.experiments.sweep",
    "ROW_KEYS": "scenarios.experiments.stats",
    "SCHEMA": "scenarios.experiments.report",
    "THESIS_BANDS": "scenarios.experiments.bands",
    "TUNING_BUDGET": "scenarios.experiments.budget",
    "approach_reference": "scenarios.experiments.compare",
    "approach_references": "scenarios.experiments.compare",
    "compare_jobs": "scenarios.experiments.compare",
    "mcnemar_exact": "scenarios.experiments.paired",
    "mcnemar_power": "scenarios.experiments.power",
    "pair_comparisons": "scenarios.experiments.paired",
    "parse_bands": "scenarios.experiments.bands",
    "run_compare": "scenarios.experiments.compare",
    "run_job": "scenarios.experiments.jobs",
    "run_sweep": "scenarios.experiments.sweep",
    "wilson_interval": "scenarios.experiments.stats",
}
"""Public name → the module that defines it."""

__all__ = sorted(_EXPORTS)

__getattr__, __dir__ = lazy_attributes(__name__, _EXPORTS)
