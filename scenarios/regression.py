"""Scenario regression: a named set of episodes compared with stored baselines.

Each case runs a catalogue scenario with a fixed seed and the scenario's own controller, or the
one it names (:class:`Case`, written ``SCENARIO#SEED`` or ``SCENARIO#SEED@CONTROLLER``); its
outcome must equal the baseline's exactly and each key metric must lie within the stated
tolerance, |value − baseline| ≤ abs + rel · |baseline| (:data:`TOLERANCES`). The tolerances
absorb floating-point order, not behaviour changes.

**Reproducibility**: an episode is bitwise reproducible on one machine only with proxsuite's
baseline build, which :mod:`uvms_opt.proxsuite_build` loads: its vectorised builds gave
first commands 1e-15 N apart from one process to the next, and ``band_medium#0@hqp`` then
ended S or F, ``mismatch_noise#0@hqp`` in a 3603 N hull strike on the floor or a 319 N arm
strike on the wall (end positions 0.3 m apart). Another machine or library build still
changes the last bits, and a crash amplifies them: so an episode that ends in a crash
(:data:`CRASH_KINDS`) is compared by its outcome, the kind of its failure and when it
happened (``sim_time_s``); its end-state metrics are chaotic and are not compared.

Refresh the baselines on purpose, after a reviewed change of behaviour::

    python -m scenarios.regression --refresh          # rewrite scenarios/baselines/regression.json
    python -m scenarios.regression                    # compare, exit 1 on any difference

(:func:`refresh_baselines` and :func:`run_regression` from code.)
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import NamedTuple

from scenarios.errors import ScenarioError
from scenarios.logs import write_json


class Case(NamedTuple):
    """One regression case: a catalogue scenario, a seed and optionally another controller."""

    scenario: str
    seed: int
    controller: str | None = None

    @property
    def name(self) -> str:
        """``SCENARIO#SEED`` or ``SCENARIO#SEED@CONTROLLER`` (the baselines' key)."""
        base = f"{self.scenario}#{self.seed}"
        return base if self.controller is None else f"{base}@{self.controller}"


SUITE: tuple[Case, ...] = (
    Case("calm", 0),
    Case("blocked_valve", 0),
    Case("band_low", 1),
    Case("moved_panel", 0),
    Case("band_maximum", 0),
    Case("oracle_calm", 0),
    Case("calm", 0, "uncoupled"),
    Case("calm", 0, "tpik"),
    Case("calm", 0, "extended"),
    Case("band_medium", 0, "hqp"),
    Case("calm", 0, "nmpc"),
    Case("oracle_calm", 0, "hqp"),
    Case("oracle_calm", 0, "nmpc"),
    Case("mismatch_noise", 0, "hqp"),
    Case("fault_surge", 0, "hqp"),
    Case("fault_sway", 0, "nmpc"),
    Case("weak_heave", 0, "uncoupled"),
    Case("sensor_dropout", 0, "tpik"),
    Case("other_robot", 0),
)
"""The regression cases: every registered controller on the catalogue's close-manipulation
scenarios (realistic conditions, the catalogue's default), its oracle ablation, and the
off-nominal ones: model mismatch and noise, a dead surge or sway thruster under a current, a
weak heave thruster, frequent sensor dropouts; and another robot (a UR5 on the eight-thruster
GIRONA 500, ``hqp``). A case records what the controller does today,
failures included: a regression is a change, not a failure."""

TOLERANCES: dict[str, tuple[float, float]] = {
    "valve_angle_deg": (2.0, 0.0),
    "ee_distance_to_demo_end_m": (0.01, 0.1),
    "vehicle_distance_to_demo_end_m": (0.02, 0.1),
    "peak_thruster_saturation": (0.05, 0.1),
    "mean_push_force_n": (1.5, 0.1),
    "sim_time_s": (3.0, 0.05),
}
"""Per metric (absolute, relative) tolerance."""

CRASH_KINDS = ("collision", "divergence")
"""Failure kinds (the reason's text before ``:``) whose end state is not compared (module
docstring); ``sim_time_s`` still is."""


def baseline_path() -> Path:
    """The stored baselines (``scenarios/baselines/regression.json``)."""
    return Path(str(resources.files("scenarios") / "baselines" / "regression.json"))


@dataclasses.dataclass(frozen=True)
class CaseResult:
    """One case compared with its baseline.

    Attributes:
        name: The case's :attr:`Case.name`.
        passed: Outcome equal and every metric within tolerance.
        differences: Human-readable differences (empty when passed).
        observed: The observed outcome and metrics.
    """

    name: str
    passed: bool
    differences: tuple[str, ...]
    observed: dict


def _observe(case: Case) -> dict:
    scenario, seed, controller = case
    from scenarios.runner import run_episode
    from scenarios.scenario import load_catalogue

    result = run_episode(load_catalogue(scenario), controller, seed=seed, keep_log=False)
    metrics = dataclasses.asdict(result.metrics)
    return {
        "outcome": result.outcome,
        "reason": result.reason,
        "metrics": {k: metrics[k] for k in TOLERANCES},
    }


def _failure_kind(record: dict) -> str | None:
    """The kind of an F record's failure (its reason before ``:``), else None."""
    if record["outcome"] != "F" or not record.get("reason"):
        return None
    return record["reason"].split(":", 1)[0].strip()


def compare_with_baseline(observed: dict, baseline: dict) -> list[str]:
    """The differences of one case from its baseline, each in words (empty: it matches).

    The outcome must be the same; each metric of :data:`TOLERANCES` within
    |value − baseline| ≤ abs_tol + rel_tol·|baseline| (a missing or non-finite value only
    matches a missing baseline). A crash (:data:`CRASH_KINDS`) must be of the same kind, and
    only its ``sim_time_s`` is compared.
    """
    diffs = []
    if observed["outcome"] != baseline["outcome"]:
        diffs.append(
            f"outcome {observed['outcome']} ({observed['reason']}) != baseline "
            f"{baseline['outcome']} ({baseline['reason']})"
        )
    keys = list(TOLERANCES)
    kind = _failure_kind(baseline)
    if kind in CRASH_KINDS:
        if _failure_kind(observed) != kind:
            diffs.append(f"failure {observed['reason']!r} is not a {kind} like the baseline's")
        keys = ["sim_time_s"]
    for key in keys:
        abs_tol, rel_tol = TOLERANCES[key]
        value, ref = observed["metrics"][key], baseline["metrics"].get(key)
        if ref is None or value is None or not math.isfinite(value):
            if (ref is None) != (value is None or not math.isfinite(value)):
                diffs.append(f"{key}: {value} vs baseline {ref}")
            continue
        if abs(value - ref) > abs_tol + rel_tol * abs(ref):
            diffs.append(
                f"{key}: {value:.4g} vs baseline {ref:.4g} (tol {abs_tol} + {rel_tol}·|b|)"
            )
    return diffs


def run_regression(
    cases: Sequence[tuple] = SUITE, path: str | Path | None = None
) -> list[CaseResult]:
    """Run cases (:class:`Case`, or tuples of its fields) against the baselines file."""
    path = Path(path) if path else baseline_path()
    try:
        stored = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise ScenarioError(
            f"{path}: cannot read regression baselines ({exc}); create them with "
            "`python -m scenarios.regression --refresh`"
        ) from None
    out = []
    for case in (Case(*c) for c in cases):
        name = case.name
        if name not in stored:
            raise ScenarioError(f"{path}: no baseline for {name}; refresh the baselines")
        observed = _observe(case)
        diffs = compare_with_baseline(observed, stored[name])
        out.append(CaseResult(name, not diffs, tuple(diffs), observed))
    return out


def refresh_baselines(cases: Sequence[tuple] = SUITE, path: str | Path | None = None) -> Path:
    """Run the cases and write their outcomes and metrics as the new baselines (atomically)."""
    path = Path(path) if path else baseline_path()
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {case.name: _observe(case) for case in (Case(*c) for c in cases)}
    return write_json(path, data)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m scenarios.regression [--refresh]``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--refresh", action="store_true", help="rewrite the baselines")
    args = parser.parse_args(argv)
    if args.refresh:
        print(f"baselines written to {refresh_baselines()}")
        return 0
    results = run_regression()
    for r in results:
        print(f"{'ok  ' if r.passed else 'FAIL'} {r.name} {r.observed['outcome']}")
        for d in r.differences:
            print(f"       {d}")
    return 0 if all(r.passed for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
