"""Statistics of a cell of episodes (one controller in one band): the rows of ``uvms compare``.

Per cell: episodes, S/B/F counts, success rate with its 95 % Wilson score interval, mean ±
sample standard deviation of the final end-effector and vehicle distances to the average
demonstration's end (thesis Table 5.2's measure, taken when the approach ends), the mean
saturation fraction (per episode the mean over control periods of the most loaded thruster's
|f| / f_max, then averaged over the episodes) and the summed simulated and wall-clock seconds of
the episode loops. Episodes that never ran (an error, a worker crash) count as F and add no
distances.

The evaluator knows which valve is truly blocked: a B on a free valve is a **false block**
(``false_blocked``), an S or F on a blocked one a **missed block** (``missed_blocked``), both
counted apart from the outcomes they are in; ``turned_failed`` counts the F episodes whose valve
was turned through the success angle anyway (failed on release or after the turn).

With the station-hold labels of :mod:`scenarios.experiments.holding` (one per episode: held at
the demonstrated heading, only at another heading, at none) a row counts the cell's episodes
that only another heading could hold (``held_elsewhere``) and that no heading could hold
(``unholdable``), and its F episodes whose jet the demonstrated heading could hold
(``failed_holdable``: the failures the jet does not explain); all three are null without labels.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from scenarios.experiments.jobs import metric

Z_95 = 1.959963984540054
"""Two-sided 95 % standard normal quantile."""

ROW_KEYS = (
    "controller",
    "band",
    "episodes",
    "success",
    "blocked",
    "failed",
    "false_blocked",
    "missed_blocked",
    "turned_failed",
    "held_elsewhere",
    "unholdable",
    "failed_holdable",
    "success_rate",
    "ci95",
    "ee_final_error_m_mean",
    "ee_final_error_m_std",
    "auv_final_error_m_mean",
    "auv_final_error_m_std",
    "saturation_fraction_mean",
    "sim_s",
    "wall_s",
)
"""Keys of a ``uvms-compare/4`` row, in order (``/3`` added the three block/turn counts, ``/4``
the three station-hold counts)."""


def wilson_interval(successes: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (``(0, 1)`` when n = 0)."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return lo, hi


def _mean_std(values: Sequence[float]) -> tuple[float | None, float | None]:
    finite = np.array([v for v in values if math.isfinite(v)])
    if finite.size == 0:
        return None, None
    std = float(np.std(finite, ddof=1)) if finite.size > 1 else None
    return float(np.mean(finite)), std


def cell_row(
    controller: str,
    band: str,
    summaries: Sequence[dict[str, Any]],
    holds: Sequence[str | None] | None = None,
) -> dict[str, Any]:
    """The row (keys :data:`ROW_KEYS`) of one cell's episode summaries.

    ``holds``: each summary's station-hold label (None where an episode has none), or None.
    """
    n = len(summaries)
    counts = {k: sum(s["outcome"] == k for s in summaries) for k in "SBF"}
    blocked = [bool(metric(s, "target_valve_blocked") == 1.0) for s in summaries]
    false_blocked = sum(
        s["outcome"] == "B" and not b for s, b in zip(summaries, blocked, strict=True)
    )
    missed_blocked = sum(s["outcome"] != "B" and b for s, b in zip(summaries, blocked, strict=True))
    turned_failed = sum(
        s["outcome"] == "F" and metric(s, "valve_angle_deg") >= metric(s, "success_angle_deg")
        for s in summaries
    )
    if holds is None:
        held_elsewhere = unholdable = failed_holdable = None
    else:
        held_elsewhere = sum(h == "other" for h in holds)
        unholdable = sum(h == "none" for h in holds)
        failed_holdable = sum(
            s["outcome"] == "F" and h == "station" for s, h in zip(summaries, holds, strict=True)
        )
    ee_mean, ee_std = _mean_std([metric(s, "ee_distance_to_demo_end_m") for s in summaries])
    auv_mean, auv_std = _mean_std([metric(s, "vehicle_distance_to_demo_end_m") for s in summaries])
    saturation, _ = _mean_std([metric(s, "mean_thruster_saturation") for s in summaries])
    lo, hi = wilson_interval(counts["S"], n)
    return {
        "controller": controller,
        "band": band,
        "episodes": n,
        "success": counts["S"],
        "blocked": counts["B"],
        "failed": counts["F"],
        "false_blocked": false_blocked,
        "missed_blocked": missed_blocked,
        "turned_failed": turned_failed,
        "held_elsewhere": held_elsewhere,
        "unholdable": unholdable,
        "failed_holdable": failed_holdable,
        "success_rate": counts["S"] / n if n else None,
        "ci95": [lo, hi],
        "ee_final_error_m_mean": ee_mean,
        "ee_final_error_m_std": ee_std,
        "auv_final_error_m_mean": auv_mean,
        "auv_final_error_m_std": auv_std,
        "saturation_fraction_mean": saturation,
        "sim_s": float(np.nansum([metric(s, "sim_time_s") for s in summaries] or [0.0])),
        "wall_s": float(np.nansum([metric(s, "wall_time_s") for s in summaries] or [0.0])),
    }


__all__ = ["ROW_KEYS", "Z_95", "cell_row", "wilson_interval"]
