"""uvms compare end to end, reduced: schema, CSV, figures, determinism, local vs Dask."""

import json
import math

import matplotlib.image
import pytest

from scenarios.cli import main
from scenarios.experiments import PAIR_KEYS, ROW_KEYS, SCHEMA, THESIS_BANDS
from scenarios.experiments.paired import mcnemar_exact, paired_difference_interval
from scenarios.experiments.plots import pairs_figure
from scenarios.experiments.report import PAIRS_NOTE, read_csv_rows
from scenarios.experiments.samples import write_sample_demonstrations

SHORT = """name = "short"
description = "Sample 20 s demonstrations: a quick comparison for tests."
[dmp]
demonstrations = "demos"
[current.turbulence]
jet_relative_std = 0.1
correlation_time_s = 2.0
absolute_std_m_s = 0.01
"""
CONTROLLERS = ("uncoupled", "tpik")
BANDS = ("0-20", "50-70")
ARGS = ["--controllers", ",".join(CONTROLLERS), "--bands", ",".join(BANDS), "--episodes", "2"]
ARGS += ["--seed", "3", "--jobs", "2"]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def short_scenario(tmp_path_factory):
    folder = tmp_path_factory.mktemp("short")
    write_sample_demonstrations(folder / "demos", duration_s=20.0)
    path = folder / "short.toml"
    path.write_text(SHORT)
    return path


@pytest.fixture(scope="module")
def first_run(short_scenario, tmp_path_factory):
    out = tmp_path_factory.mktemp("compare") / "first"
    assert main(["compare", "--scenario", str(short_scenario), *ARGS, "--out", str(out)]) == 0
    return out


def _rows(folder):
    return json.loads((folder / "results.json").read_text())["rows"]


def _without_wall(rows):
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


def _wilson(k, n, z=1.959963984540054):
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return centre - half, centre + half


def test_results_json_follows_the_schema(first_run):
    doc = json.loads((first_run / "results.json").read_text())
    assert set(doc) == {"schema", "scenario", "seed", "rows", "pairs", "conditions", "station_hold"}
    assert doc["schema"] == SCHEMA == "uvms-compare/4"
    assert doc["scenario"] == "short" and doc["seed"] == 3
    rows = doc["rows"]
    assert [(r["controller"], r["band"]) for r in rows] == [
        (c, b) for c in CONTROLLERS for b in BANDS
    ]
    for r in rows:
        assert list(r) == list(ROW_KEYS)
        assert r["episodes"] == 2 and r["success"] + r["blocked"] + r["failed"] == 2
        assert r["success_rate"] == r["success"] / 2
        lo, hi = r["ci95"]
        assert (lo, hi) == pytest.approx(_wilson(r["success"], 2), abs=1e-12)
        assert 0.0 <= lo <= r["success_rate"] <= hi <= 1.0
        for key in ("ee_final_error_m_mean", "auv_final_error_m_mean"):
            assert r[key] is None or r[key] >= 0.0
        for key in ("ee_final_error_m_std", "auv_final_error_m_std"):
            assert r[key] is None or r[key] >= 0.0
        assert 0.0 <= r["saturation_fraction_mean"] <= 1.0
        assert r["sim_s"] > 0.0 and r["wall_s"] > 0.0


def test_rows_agree_with_the_episode_summaries(first_run):
    episodes = [json.loads(p.read_text()) for p in (first_run / "episodes").glob("*.json")]
    assert len(episodes) == len(CONTROLLERS) * len(BANDS) * 2
    assert {e["seed"] for e in episodes} == {3, 4}
    for row in _rows(first_run):
        cell = [
            e
            for e in episodes
            if e["controller"] == row["controller"] and e["labels"]["band"] == row["band"]
        ]
        assert row["success"] == sum(e["outcome"] == "S" for e in cell)
        assert row["failed"] == sum(e["outcome"] == "F" for e in cell)
        assert row["sim_s"] == pytest.approx(sum(e["metrics"]["sim_time_s"] for e in cell))
        ee = [e["metrics"]["ee_distance_to_demo_end_m"] for e in cell]
        assert row["ee_final_error_m_mean"] == pytest.approx(sum(ee) / len(ee))
        mean = sum(ee) / 2
        std = math.sqrt(sum((v - mean) ** 2 for v in ee))  # sample std of two values
        assert row["ee_final_error_m_std"] == pytest.approx(std)
    jets = {e["labels"]["band"]: [] for e in episodes}
    for e in episodes:
        jets[e["labels"]["band"]].append(e["metrics"]["jet_power_percent"])
    assert all(0.0 <= p < 20.0 for p in jets["0-20"])
    assert all(50.0 <= p < 70.0 for p in jets["50-70"])


def test_station_hold_labels_every_episode_and_the_rows_count_them(first_run):
    doc = json.loads((first_run / "results.json").read_text())
    hold = doc["station_hold"]
    assert "error" not in hold, hold
    labels = {(e["band"], e["seed"]): e["hold"] for e in hold["episodes"]}
    assert set(labels) == {(b, s) for b in BANDS for s in (3, 4)}  # one per band and seed
    assert set(labels.values()) <= {"station", "other", "none"}
    (station,) = hold["stations"]  # one strategy in the sample set
    envelope = station["envelope"]
    assert len(envelope["heading_offsets_deg"]) == len(envelope["max_speed_m_s"]) == 72
    assert envelope["best_max_speed_m_s"] >= envelope["station_max_speed_m_s"] > 0.0
    limit = envelope["station_max_speed_m_s"]
    for e in hold["episodes"]:  # the label agrees with the envelope beyond its bisection step
        (flow,) = e["flow_m_s"]
        if abs(flow - limit) > 2e-3:
            assert (e["hold"] == "station") == (flow < limit)
    episodes = [json.loads(p.read_text()) for p in (first_run / "episodes").glob("*.json")]
    for row in doc["rows"]:
        cell = [
            e
            for e in episodes
            if e["controller"] == row["controller"] and e["labels"]["band"] == row["band"]
        ]
        cell_labels = [labels[(row["band"], e["seed"])] for e in cell]
        assert row["held_elsewhere"] == cell_labels.count("other")
        assert row["unholdable"] == cell_labels.count("none")
        assert row["failed_holdable"] == sum(
            e["outcome"] == "F" and h == "station" for e, h in zip(cell, cell_labels, strict=True)
        )


def test_pairs_are_the_paired_tables_of_the_episodes(first_run):
    doc = json.loads((first_run / "results.json").read_text())
    episodes = [json.loads(p.read_text()) for p in (first_run / "episodes").glob("*.json")]
    success = {
        (e["controller"], e["labels"]["band"], e["seed"]): e["outcome"] == "S" for e in episodes
    }
    rows = {(r["controller"], r["band"]): r for r in doc["rows"]}
    pairs = doc["pairs"]
    assert [(p["band"], p["first"], p["second"]) for p in pairs] == [
        (b, *CONTROLLERS) for b in BANDS
    ]
    for p in pairs:
        assert list(p) == list(PAIR_KEYS)
        assert p["episodes"] == 2 and p["unmatched_first"] == p["unmatched_second"] == 0
        first = [success[p["first"], p["band"], s] for s in (3, 4)]
        second = [success[p["second"], p["band"], s] for s in (3, 4)]
        b = sum(x and not y for x, y in zip(first, second, strict=True))
        c = sum(y and not x for x, y in zip(first, second, strict=True))
        a = sum(x and y for x, y in zip(first, second, strict=True))
        assert (p["both"], p["only_first"], p["only_second"], p["neither"]) == (
            a,
            b,
            c,
            2 - a - b - c,
        )
        assert p["p_value"] == mcnemar_exact(b, c) and p["p_holm"] >= p["p_value"]
        assert p["difference"] == (b - c) / 2
        assert p["difference_ci95"] == pytest.approx(
            paired_difference_interval(a, b, c, 2 - a - b - c)
        )
        # All seeds matched: the paired rates are the cells' rates.
        assert p["success_rate_first"] == rows[p["first"], p["band"]]["success_rate"]
        assert p["success_rate_second"] == rows[p["second"], p["band"]]["success_rate"]


def test_tables_hold_the_pairs(first_run):
    doc = json.loads((first_run / "results.json").read_text())
    text = (first_run / "table.txt").read_text()
    lines = text.splitlines()
    head = next(i for i, line in enumerate(lines) if line.startswith("pair (1 vs 2)"))
    assert "p Holm" in lines[head] and set(lines[head + 1]) <= {"-", " "}
    body = lines[head + 2 : head + 2 + len(doc["pairs"])]
    for line, p in zip(body, doc["pairs"], strict=True):
        cells = line.split()
        assert cells[:3] == [p["first"], "vs", p["second"]]
        assert f"{p['p_value']:.3g}" in cells and ("*" in cells) == (p["p_value"] < 0.05)
    assert PAIRS_NOTE in text
    markdown = (first_run / "table.md").read_text()
    assert markdown.count("|---|---|") == 2 and "| uncoupled vs tpik |" in markdown


def test_pairs_figure_marks_the_pairs_that_differ(tmp_path):
    bands = THESIS_BANDS[:2]
    pair = {"first": "a", "second": "b", "band": bands[0].label, "difference": 0.75}
    other = {"first": "a", "second": "b", "band": bands[1].label, "difference": None}
    images = {}
    for p_value in (0.5, 0.001):
        path = tmp_path / f"p{p_value}.png"
        pairs_figure(path, [{**pair, "p_value": p_value}, {**other, "p_value": 1.0}], "ab", bands)
        assert path.read_bytes()[:8] == PNG_MAGIC
        images[p_value] = matplotlib.image.imread(path)
    assert images[0.001].shape == images[0.5].shape
    changed = (images[0.001] != images[0.5]).any(axis=2)
    assert 0 < changed.sum() < 0.05 * changed.size  # the starred labels only


def test_csv_holds_the_json_rows(first_run):
    header = (first_run / "results.csv").read_text().splitlines()[0].split(",")
    assert header[:13] == [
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
    ]
    assert header[13:15] == ["ci95_lo", "ci95_hi"]
    assert read_csv_rows(first_run / "results.csv") == _rows(first_run)


def test_figures_are_valid_pngs(first_run):
    for name in ("success_vs_current.png", "dofs.png", "pairs.png"):
        path = first_run / name
        assert path.read_bytes()[:8] == PNG_MAGIC
        image = matplotlib.image.imread(path)
        assert image.ndim == 3 and image.shape[0] > 300 and image.shape[1] > 500
        assert image.std() > 0.05  # not blank
    assert sorted(p.name for p in (first_run / "logs").iterdir()) == [
        "tpik_0-20_seed3.npz",
        "uncoupled_0-20_seed3.npz",
    ]
    table = (first_run / "table.txt").read_text()
    assert "[50-70) high" in table and "tpik" in table


def test_same_seed_same_rows_and_json_on_stdout(first_run, short_scenario, tmp_path, capsys):
    out = tmp_path / "second"
    capsys.readouterr()
    assert (
        main(["compare", "--scenario", str(short_scenario), *ARGS, "--out", str(out), "--json"])
        == 0
    )
    printed = json.loads(capsys.readouterr().out)
    assert printed == json.loads((out / "results.json").read_text())
    assert _without_wall(printed["rows"]) == _without_wall(_rows(first_run))


@pytest.mark.slow
def test_dask_cluster_gives_the_same_rows(first_run, short_scenario, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=":0"
    ) as cluster:
        out = tmp_path / "dask"
        args = ["compare", "--scenario", str(short_scenario), *ARGS, "--out", str(out)]
        assert main([*args, "--scheduler", cluster.scheduler_address]) == 0
    assert json.loads((out / "run.json").read_text())["executor"].startswith("dask")
    assert _without_wall(_rows(out)) == _without_wall(_rows(first_run))


def test_a_parametric_scenario_is_compared_with_its_p_dmp():
    """Table 5.8's run: `uvms compare --scenario scenarios/demos/parametric.toml`."""
    from scenarios.demos import shipped_path
    from scenarios.experiments.compare import approach_references, default_scenario
    from scenarios.scenario import load_scenario

    parametric = load_scenario(shipped_path("close").parent / "parametric.toml")
    reference = approach_references(parametric, ["hqp"])["hqp"]
    single = approach_references(default_scenario(), ["hqp"])["hqp"]
    assert reference.source.needs_parameter and not single.source.needs_parameter
    assert reference.description.startswith("p-DMP over 2 strategies")
    assert len(reference.demonstrations) == 12 and reference.identity != single.identity
    assert parametric.current == default_scenario().current  # the same world, another DMP
