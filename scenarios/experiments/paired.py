"""Paired comparison of two controllers on the same seeds: exact McNemar test and Newcombe interval.

Episode i of every controller × band cell of ``uvms compare`` uses seed ``seed + i``, so two
controllers in one band meet the same start poses, jet powers, turbulence and noise: their
outcomes are paired. Over the n seeds both have, with S = success and F = anything else
(B or F)::

                 second S   second F
    first S         a          b
    first F         c          d

* **Exact McNemar test** of H₀: P(first S) = P(second S). Under H₀, conditional on the
  n_d = b + c discordant pairs, b ~ Binomial(n_d, ½); the two-sided p-value is
  p = min(1, 2 Σ_{k ≤ min(b, c)} C(n_d, k) 2^−n_d) (1 when n_d = 0), computed in integers.
  Concordant pairs carry no information on the difference.
* **Paired difference** θ̂ = p̂₁ − p̂₂ = (b − c) / n, with the 95 % interval of Newcombe (1998,
  "Improved confidence intervals for the difference between binomial proportions based on
  paired data", Stat. Med. 17:2635, method 10): the Wilson score limits (l₁, u₁), (l₂, u₂) of
  the two marginal rates combined by square-and-add with the correlation of the pairs,
  L = θ̂ − √((p̂₁ − l₁)² − 2 φ (p̂₁ − l₁)(u₂ − p̂₂) + (u₂ − p̂₂)²),
  U = θ̂ + √((p̂₂ − l₂)² − 2 φ (p̂₂ − l₂)(u₁ − p̂₁) + (u₁ − p̂₁)²),
  φ = C / √((a + b)(c + d)(a + c)(b + d)) with C = ad − bc − n/2 if ad − bc > n/2, 0 if
  0 ≤ ad − bc ≤ n/2, ad − bc if negative (φ = 0 when a margin is empty). It needs no
  iteration, stays within [−1, 1], and its coverage is close to nominal down to small n
  (an asymptotic interval, not an exact one: the test, not the interval, is exact).

With every pair in every band tested, a run makes many tests (6 pairs × 5 bands = 30 by
default): each pair also carries its Holm (1979) step-down adjusted p-value over all the pairs
of the run, p_(i) ↦ max_{j ≤ i} min(1, (m − j + 1) p_(j)) for the m p-values in increasing
order, which keeps the chance of any false "differs" at most α over the whole run.

Seeds that one controller has and the other has not (an episode missing on one side) are
left out of the pair and counted. An episode that never ran (a worker crash) is an F, as in the
cell rows (:mod:`scenarios.experiments.stats`).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from scenarios.experiments.stats import Z_95, wilson_interval

ALPHA = 0.05
"""Significance level of the marker in the pairs table and figure."""

PAIR_KEYS = (
    "first",
    "second",
    "band",
    "episodes",
    "unmatched_first",
    "unmatched_second",
    "success_first",
    "success_second",
    "success_rate_first",
    "success_rate_second",
    "both",
    "only_first",
    "only_second",
    "neither",
    "difference",
    "difference_ci95",
    "p_value",
    "p_holm",
)
"""Keys of a ``pairs`` entry of ``results.json`` (``uvms-compare/4``), in order."""


def mcnemar_exact(only_first: int, only_second: int) -> float:
    """Two-sided exact McNemar p-value from the discordant counts b, c (see the module doc)."""
    if only_first < 0 or only_second < 0:
        raise ValueError(f"discordant counts must be non-negative, got {only_first}, {only_second}")
    n = only_first + only_second
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, k) for k in range(min(only_first, only_second) + 1))
    return min(1.0, 2 * tail / 2**n)


def paired_difference_interval(
    both: int, only_first: int, only_second: int, neither: int, z: float = Z_95
) -> tuple[float, float]:
    """Newcombe's (1998, method 10) interval of p₁ − p₂ from the paired table a, b, c, d.

    Returns:
        (lower, upper) within [−1, 1]; (−1, 1) for an empty table.
    """
    a, b, c, d = both, only_first, only_second, neither
    n = a + b + c + d
    if n == 0:
        return -1.0, 1.0
    p1, p2 = (a + b) / n, (a + c) / n
    l1, u1 = wilson_interval(a + b, n, z)
    l2, u2 = wilson_interval(a + c, n, z)
    margins = (a + b) * (c + d) * (a + c) * (b + d)
    cross = a * d - b * c
    corrected = cross - n / 2 if cross > n / 2 else (0.0 if cross >= 0 else cross)
    phi = corrected / math.sqrt(margins) if margins else 0.0
    theta = p1 - p2
    below = (p1 - l1) ** 2 - 2 * phi * (p1 - l1) * (u2 - p2) + (u2 - p2) ** 2
    above = (p2 - l2) ** 2 - 2 * phi * (p2 - l2) * (u1 - p1) + (u1 - p1) ** 2
    return max(-1.0, theta - math.sqrt(max(below, 0.0))), min(
        1.0, theta + math.sqrt(max(above, 0.0))
    )


@dataclasses.dataclass(frozen=True)
class PairedComparison:
    """Two controllers over the seeds they share in one band.

    Attributes:
        first, second: Controller names.
        band: Jet power band label ``"LO-HI"`` [%].
        episodes: Matched seeds n = a + b + c + d.
        unmatched_first, unmatched_second: Seeds only the first (second) has, left out.
        both, only_first, only_second, neither: The paired table a, b, c, d.
        p_value: Exact McNemar two-sided p-value.
        difference_ci95: Newcombe's 95 % interval of p₁ − p₂.
        p_holm: Holm-adjusted p-value over the family the pair was tested in (its own
            p-value when tested alone).
    """

    first: str
    second: str
    band: str
    episodes: int
    unmatched_first: int
    unmatched_second: int
    both: int
    only_first: int
    only_second: int
    neither: int
    p_value: float
    difference_ci95: tuple[float, float]
    p_holm: float

    @property
    def success_first(self) -> int:
        """Successes of the first controller on the matched seeds (a + b)."""
        return self.both + self.only_first

    @property
    def success_second(self) -> int:
        """Successes of the second controller on the matched seeds (a + c)."""
        return self.both + self.only_second

    @property
    def difference(self) -> float | None:
        """θ̂ = (b − c) / n (None without matched seeds)."""
        return (self.only_first - self.only_second) / self.episodes if self.episodes else None

    def row(self) -> dict[str, Any]:
        """The ``pairs`` entry of ``results.json`` (keys :data:`PAIR_KEYS`)."""
        n = self.episodes
        return {
            "first": self.first,
            "second": self.second,
            "band": self.band,
            "episodes": n,
            "unmatched_first": self.unmatched_first,
            "unmatched_second": self.unmatched_second,
            "success_first": self.success_first,
            "success_second": self.success_second,
            "success_rate_first": self.success_first / n if n else None,
            "success_rate_second": self.success_second / n if n else None,
            "both": self.both,
            "only_first": self.only_first,
            "only_second": self.only_second,
            "neither": self.neither,
            "difference": self.difference,
            "difference_ci95": list(self.difference_ci95),
            "p_value": self.p_value,
            "p_holm": self.p_holm,
        }


def compare_pair(
    first: str,
    second: str,
    band: str,
    first_success: Mapping[int, bool],
    second_success: Mapping[int, bool],
) -> PairedComparison:
    """Pair two controllers' outcomes by seed ({seed: succeeded}) and test them."""
    shared = first_success.keys() & second_success.keys()
    table = {(s1, s2): 0 for s1 in (True, False) for s2 in (True, False)}
    for seed in shared:
        table[bool(first_success[seed]), bool(second_success[seed])] += 1
    a, b = table[True, True], table[True, False]
    c, d = table[False, True], table[False, False]
    p_value = mcnemar_exact(b, c)
    return PairedComparison(
        first,
        second,
        band,
        len(shared),
        len(first_success.keys() - shared),
        len(second_success.keys() - shared),
        a,
        b,
        c,
        d,
        p_value,
        paired_difference_interval(a, b, c, d),
        p_value,
    )


def holm_adjust(p_values: Sequence[float]) -> list[float]:
    """Holm's step-down adjusted p-values, in the order given (see the module docstring)."""
    m = len(p_values)
    adjusted = [0.0] * m
    running = 0.0
    for rank, i in enumerate(sorted(range(m), key=lambda k: p_values[k])):
        running = max(running, min(1.0, (m - rank) * p_values[i]))
        adjusted[i] = running
    return adjusted


def successes_by_seed(summaries: Iterable[dict[str, Any]]) -> dict[tuple[str, str], dict]:
    """{(controller, band label): {seed: outcome is S}} of episode summaries.

    Raises:
        ValueError: Two summaries of one controller, band and seed.
    """
    cells: dict[tuple[str, str], dict[int, bool]] = {}
    for s in summaries:
        cell = cells.setdefault((s["controller"], s["labels"].get("band")), {})
        if s["seed"] in cell:
            raise ValueError(
                f"two episodes of {s['controller']} in band {s['labels'].get('band')} "
                f"with seed {s['seed']}"
            )
        cell[s["seed"]] = s["outcome"] == "S"
    return cells


def pair_comparisons(
    controllers: Sequence[str], bands: Sequence[str], summaries: Iterable[dict[str, Any]]
) -> list[PairedComparison]:
    """Every pair of controllers (table order) in every band, on the seeds they share.

    Ordered by band, then pair (``controllers[i]`` against ``controllers[j]``, i < j); the Holm
    adjustment is over all of them.
    """
    cells = successes_by_seed(summaries)
    pairs = [
        compare_pair(
            first, second, band, cells.get((first, band), {}), cells.get((second, band), {})
        )
        for band in bands
        for first, second in itertools.combinations(controllers, 2)
    ]
    holm = holm_adjust([p.p_value for p in pairs])
    return [dataclasses.replace(p, p_holm=h) for p, h in zip(pairs, holm, strict=True)]


__all__ = [
    "ALPHA",
    "PAIR_KEYS",
    "PairedComparison",
    "compare_pair",
    "holm_adjust",
    "mcnemar_exact",
    "pair_comparisons",
    "paired_difference_interval",
    "successes_by_seed",
]
