"""The files of a compare sweep: ``results.json`` (``uvms-compare/4``), CSV, tables, run record.

``results.json``::

    {"schema": "uvms-compare/4", "scenario": NAME, "seed": SEED, "conditions": TEXT,
     "rows": [{"controller", "band", "episodes", "success", "blocked", "failed",
               "false_blocked", "missed_blocked", "turned_failed", "held_elsewhere",
               "unholdable", "failed_holdable", "success_rate",
               "ci95": [lo, hi], "ee_final_error_m_mean", "ee_final_error_m_std",
               "auv_final_error_m_mean", "auv_final_error_m_std", "saturation_fraction_mean",
               "sim_s", "wall_s"}, ...],
     "pairs": [{"first", "second", "band", "episodes", "unmatched_first", "unmatched_second",
                "success_first", "success_second", "success_rate_first", "success_rate_second",
                "both", "only_first", "only_second", "neither", "difference",
                "difference_ci95": [lo, hi], "p_value", "p_holm"}, ...],
     "station_hold": {"station", "envelope", "episodes"} | {"error": TEXT}}

``band`` is the jet power range ``"LO-HI"`` [%]; distances in metres (null when no episode of
the cell has one; a standard deviation needs two); ``sim_s``/``wall_s`` are the cell's summed
simulated and wall-clock seconds of the episode loops. ``results.csv`` holds the same rows
(``ci95`` as ``ci95_lo``, ``ci95_hi``; null as an empty field). ``pairs``
(:mod:`scenarios.experiments.paired`): per band, every pair of controllers on the seeds both
have (``episodes``; seeds only one has are the ``unmatched_*`` counts), the paired table
(``both`` = a, ``only_first`` = b, ``only_second`` = c, ``neither`` = d), the difference
p₁ − p₂ = (b − c)/n with Newcombe's 95 % interval, the exact McNemar p-value and its Holm
adjustment over all the pairs of the run. Schema ``uvms-compare/2`` was ``uvms-compare/1`` with
``pairs`` added; ``/3`` adds ``conditions`` (what the robot sensed, how far the plant was from
its model) and the rows' ``false_blocked``, ``missed_blocked``, ``turned_failed``
(:mod:`scenarios.experiments.stats`); ``/4`` adds ``station_hold``
(:mod:`scenarios.experiments.holding`: the demonstrated station, the strongest jet held per
heading, each episode's label; or why it could not be checked) and the rows' ``held_elsewhere``,
``unholdable``, ``failed_holdable``. Keys keep the order above; everything is written
atomically.
"""

from __future__ import annotations

import csv
import io
import json
import math
import subprocess
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from scenarios.experiments.bands import band_from_text
from scenarios.experiments.paired import ALPHA, PAIR_KEYS, PairedComparison
from scenarios.experiments.stats import ROW_KEYS
from scenarios.logs import atomic_write_bytes

SCHEMA = "uvms-compare/4"


def results_document(
    scenario: str,
    seed: int,
    rows: Sequence[dict],
    pairs: Sequence[PairedComparison] = (),
    station_hold: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The ``results.json`` document of a sweep of ``scenario`` from ``seed``."""
    return {
        "schema": SCHEMA,
        "scenario": scenario,
        "seed": seed,
        "rows": [{k: row[k] for k in ROW_KEYS} for row in rows],
        "pairs": [{k: pair[k] for k in PAIR_KEYS} for pair in (p.row() for p in pairs)],
        "station_hold": station_hold,
    }


def write_results(folder: Path, document: dict[str, Any]) -> list[Path]:
    """Write ``results.json`` and ``results.csv``."""
    text = json.dumps(document, indent=2, allow_nan=False) + "\n"
    paths = [atomic_write_bytes(folder / "results.json", text.encode())]
    text = io.StringIO()
    columns = [k for k in ROW_KEYS if k != "ci95"]
    columns.insert(columns.index("success_rate") + 1, "ci95_lo")
    columns.insert(columns.index("ci95_lo") + 1, "ci95_hi")
    writer = csv.DictWriter(text, columns, lineterminator="\n")
    writer.writeheader()
    for row in document["rows"]:
        flat = {k: v for k, v in row.items() if k != "ci95"}
        flat["ci95_lo"], flat["ci95_hi"] = row["ci95"]
        writer.writerow({k: "" if flat[k] is None else _csv_value(flat[k]) for k in columns})
    paths.append(atomic_write_bytes(folder / "results.csv", text.getvalue().encode()))
    return paths


def _csv_value(value: Any) -> Any:
    return repr(value) if isinstance(value, float) else value


def read_csv_rows(path: str | Path) -> list[dict[str, Any]]:
    """Read ``results.csv`` back into rows shaped as in ``results.json``."""
    rows = []
    with open(path, encoding="utf-8", newline="") as handle:
        for raw in csv.DictReader(handle):
            row: dict[str, Any] = {}
            for key, value in raw.items():
                if key in ("controller", "band"):
                    row[key] = value
                elif value == "":
                    row[key] = None
                elif key in (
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
                ):
                    row[key] = int(value)
                else:
                    row[key] = float(value)
            row["ci95"] = [row.pop("ci95_lo"), row.pop("ci95_hi")]
            rows.append({k: row[k] for k in ROW_KEYS})
    return rows


def _distance(mean: float | None, std: float | None) -> str:
    if mean is None:
        return "–"
    return f"{mean:.3f} ± {std:.3f}" if std is not None else f"{mean:.3f}"


def _count(value: int | None) -> str:
    return "–" if value is None else str(value)


def table_cells(rows: Sequence[dict]) -> tuple[list[str], list[list[str]]]:
    """The compare table as header and text cells (one row per controller × band)."""
    header = [
        "controller",
        "jet power [%]",
        "episodes",
        "S",
        "B",
        "F",
        "false B",
        "missed B",
        "turned, F",
        "hold elsewhere",
        "no hold",
        "F, holdable",
        "success [95 % CI]",
        "EE final [m]",
        "AUV final [m]",
        "saturation",
        "sim-s/wall-s",
    ]
    cells = []
    for r in rows:
        band = band_from_text(r["band"])
        lo, hi = r["ci95"]
        rate = "–" if r["success_rate"] is None else f"{100 * r['success_rate']:.0f} %"
        sat = r["saturation_fraction_mean"]
        speed = r["sim_s"] / r["wall_s"] if r["wall_s"] else math.nan
        cells.append(
            [
                r["controller"],
                f"{band.interval} {band.name}".strip(),
                str(r["episodes"]),
                str(r["success"]),
                str(r["blocked"]),
                str(r["failed"]),
                str(r["false_blocked"]),
                str(r["missed_blocked"]),
                str(r["turned_failed"]),
                _count(r["held_elsewhere"]),
                _count(r["unholdable"]),
                _count(r["failed_holdable"]),
                f"{rate} [{100 * lo:.0f}, {100 * hi:.0f}]",
                _distance(r["ee_final_error_m_mean"], r["ee_final_error_m_std"]),
                _distance(r["auv_final_error_m_mean"], r["auv_final_error_m_std"]),
                "–" if sat is None else f"{sat:.2f}",
                "–" if math.isnan(speed) else f"{speed:.1f}",
            ]
        )
    return header, cells


def _percent(rate: float | None) -> str:
    return "–" if rate is None else f"{100 * rate:.0f} %"


def pair_cells(pairs: Sequence[dict]) -> tuple[list[str], list[list[str]]]:
    """The pairs table (``results.json`` ``pairs`` entries) as header and text cells."""
    header = [
        "pair (1 vs 2)",
        "jet power [%]",
        "episodes",
        "unmatched",
        "success 1",
        "success 2",
        "b",
        "c",
        "1 − 2 [95 % CI]",
        "p",
        "p Holm",
        f"p < {ALPHA:g}",
    ]
    cells = []
    for p in pairs:
        band = band_from_text(p["band"])
        lo, hi = p["difference_ci95"]
        diff = p["difference"]
        cells.append(
            [
                f"{p['first']} vs {p['second']}",
                f"{band.interval} {band.name}".strip(),
                str(p["episodes"]),
                str(p["unmatched_first"] + p["unmatched_second"]),
                _percent(p["success_rate_first"]),
                _percent(p["success_rate_second"]),
                str(p["only_first"]),
                str(p["only_second"]),
                "–" if diff is None else f"{100 * diff:+.0f} [{100 * lo:+.0f}, {100 * hi:+.0f}]",
                f"{p['p_value']:.3g}",
                f"{p['p_holm']:.3g}",
                "*" if p["p_value"] < ALPHA else "",
            ]
        )
    return header, cells


PAIRS_NOTE = (
    "b: episodes (same seed) only controller 1 succeeded in, c: only controller 2; p: two-sided "
    f"exact McNemar test of equal success rates, * when p < {ALPHA:g} (one test); p Holm: "
    "adjusted over all the pairs of the run; 1 − 2: paired difference of the success rates "
    "[percentage points] with Newcombe's interval"
)
"""The legend printed under the pairs table."""


def _aligned(header: Sequence[str], cells: Sequence[Sequence[str]], left: set[int]) -> str:
    widths = [max(len(h), *(len(c[i]) for c in cells)) for i, h in enumerate(header)]

    def line(values: Sequence[str]) -> str:
        return "  ".join(
            v.ljust(w) if i in left else v.rjust(w)
            for i, (v, w) in enumerate(zip(values, widths, strict=True))
        ).rstrip()

    out = [line(header), line(["-" * w for w in widths])]
    out += [line(c) for c in cells]
    return "\n".join(out)


def _markdown(header: Sequence[str], cells: Sequence[Sequence[str]]) -> str:
    align = ["---", "---"] + ["--:"] * (len(header) - 2)
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(align) + "|"]
    lines += ["| " + " | ".join(c) + " |" for c in cells]
    return "\n".join(lines)


def format_table(rows: Sequence[dict]) -> str:
    """The compare table as aligned plain text."""
    return _aligned(*table_cells(rows), left={0, 1})


def format_markdown(rows: Sequence[dict]) -> str:
    """The compare table as a Markdown table (as pasted into the README)."""
    return _markdown(*table_cells(rows))


def format_pairs_table(pairs: Sequence[dict]) -> str:
    """The pairs table as aligned plain text, with its legend (empty without pairs)."""
    if not pairs:
        return ""
    return _aligned(*pair_cells(pairs), left={0, 1, 11}) + "\n" + PAIRS_NOTE


def format_pairs_markdown(pairs: Sequence[dict]) -> str:
    """The pairs table as Markdown, with its legend (empty without pairs)."""
    if not pairs:
        return ""
    return _markdown(*pair_cells(pairs)) + "\n\n" + PAIRS_NOTE


def format_tables(document: dict[str, Any]) -> tuple[str, str]:
    """(plain text, Markdown) of a ``results.json`` document: the rows, then the pairs table."""
    rows, pairs = document["rows"], document["pairs"]
    text = [format_table(rows), format_pairs_table(pairs)]
    markdown = [format_markdown(rows), format_pairs_markdown(pairs)]
    return "\n\n".join(t for t in text if t), "\n\n".join(m for m in markdown if m)


def source_revision() -> str:
    """The git commit of the package source (``+dirty`` with uncommitted changes), if known."""
    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            cwd=here,
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=here,
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return f"{head}+dirty" if dirty else head


__all__ = [
    "PAIRS_NOTE",
    "SCHEMA",
    "format_markdown",
    "format_pairs_markdown",
    "format_pairs_table",
    "format_table",
    "format_tables",
    "pair_cells",
    "read_csv_rows",
    "results_document",
    "source_revision",
    "table_cells",
    "write_results",
]
