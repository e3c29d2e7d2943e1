"""The uvms command line: help with examples, one-line usage errors (exit 2), run, regress,
tune-dmp and feasibility end to end."""

import json
import tomllib

import cv2
import pytest

from scenarios import scenario_from_dict
from scenarios.cli import main
from scenarios.experiments.samples import write_sample_demonstrations

COMMANDS = ("compare", "run", "mission", "regress", "tune-weights", "tune-dmp", "feasibility")


def _call(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def demos(tmp_path_factory):
    return write_sample_demonstrations(tmp_path_factory.mktemp("demos") / "close", 20.0)


@pytest.mark.parametrize("command", COMMANDS)
def test_help_has_examples(command, capsys):
    code, out, _ = _call([command, "--help"], capsys)
    assert code == 0
    assert out.startswith(f"usage: uvms {command}") and "examples:" in out
    assert f"  uvms {command}" in out.split("examples:")[1]


def test_top_level_help_lists_the_commands(capsys):
    code, out, _ = _call([], capsys)
    assert code == 0 and all(c in out for c in COMMANDS)


BAD = [
    (["nonsense"], "invalid choice"),
    (["compare", "--episodes", "0"], "--episodes: 0 must be at least 1"),
    (["compare", "--bands", "fast"], "'fast' is not a band"),
    (["compare", "--bands", "70-20"], "need 0 ≤ LO < HI ≤ 100"),
    (["compare", "--controllers", "uncoupled,pid"], "unknown controller 'pid'; valid:"),
    (["compare", "--seed", "-1"], "must be a non-negative integer"),
    (["compare", "--scenario", "nowhere"], "not a catalogue scenario"),
    (["compare", "--demos", "no/such/folder"], "no such file or folder"),
    (["compare", "--jobs", "two"], "'two' is not an integer"),
    (["run"], "the following arguments are required: SCENARIO"),
    (["run", "missing.toml"], "missing.toml: cannot read scenario file"),
    (["run", "calm", "--controller", "pid"], "--controller 'pid': unknown"),
    (["run", "calm", "--video", "clip.avi"], "must end in .mp4"),
    (["mission", "--config", "missing.toml"], "missing.toml: cannot read mission file"),
    (["mission", "--controller", "pid"], "--controller 'pid': unknown"),
    (["mission", "--seed", "-2"], "must be a non-negative integer"),
    (["regress", "--cases", "calm"], "'calm' is not SCENARIO#SEED"),
    (["regress", "--cases", "calm#0@pid"], "unknown controller 'pid'; valid:"),
    (["regress", "--cases", "calm#0", "--baselines", "none.json"], "none.json: unreadable"),
    (["tune-weights"], "required: --controller"),
    (["tune-weights", "--controller", "hqp", "--band", "fast"], "--band: 'fast' is not a band"),
    (["tune-weights", "--controller", "hqp", "--trials", "0"], "--trials: 0 must be at least 1"),
    (["tune-weights", "--controller", "reference", "--scenario", "calm", "--trials", "2"],
     "declares no tunable parameters; tunable: extended, hqp, nmpc, tpik, uncoupled"),
    (["tune-weights", "--controller", "hqp", "--scenario", "calm", "--trials", "2",
      "--storage", "study.db"], "expected a storage URL"),
    (["tune-dmp", "no/such/demos"], "no such file or folder"),
    (["tune-dmp", "DEMOS", "--method", "exhaustive"], "invalid choice: 'exhaustive'"),
    (["tune-dmp", "DEMOS", "--kp", "0,1"], "expected MIN,MAX,STEP"),
    (["feasibility", "DEMOS", "--current", "strong"], "give a band"),
    (["feasibility", "no/such/file.csv"], "no such file or folder"),
    (["feasibility", "DEMOS", "--hold", "--push", "-5"], "--push -5.0: must be a force ≥ 0"),
]  # fmt: skip


@pytest.mark.parametrize(("argv", "message"), BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_arguments_give_one_line_and_exit_code_2(
    argv, message, demos, tmp_path, capsys, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    argv = [str(demos) if a == "DEMOS" else a for a in argv]
    code, _, err = _call(argv, capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("uvms") and "error:" in lines[0] and message in lines[0]
    assert not (tmp_path / "results").exists()


def test_run_writes_log_figures_and_video(tmp_path, capfd):
    scenario = tmp_path / "brief.toml"
    scenario.write_text('name = "brief"\n[task]\nepisode_timeout_s = 3.0\n')
    video = tmp_path / "brief.mp4"
    code, out, err = _call(
        ["run", str(scenario), "--controller", "hqp", "--seed", "2", "--out", str(tmp_path / "o"),
         "--video", str(video)],
        capfd,
    )  # fmt: skip
    assert code == 0
    assert out.startswith("brief seed 2, controller hqp: F — timeout")
    names = sorted(p.name for p in (tmp_path / "o").iterdir())
    assert names == [
        "brief_seed2.csv",
        "brief_seed2.npz",
        "brief_seed2_dofs.png",
        "brief_seed2_ft.png",
        "brief_seed2_navigation.png",
        "brief_seed2_summary.json",
        "brief_seed2_thrust.png",
    ]
    summary = json.loads((tmp_path / "o" / "brief_seed2_summary.json").read_text())
    capture = cv2.VideoCapture(str(video))
    frames = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
    ok, frame = capture.read()
    assert ok and frame.shape == (480, 640, 3) and frame.std() > 5.0
    assert frames == round(summary["metrics"]["sim_time_s"] / 0.1)
    assert f"rendering {frames} frames to {video} (h264)" in err  # the test extra has PyAV
    fourcc = int(capture.get(cv2.CAP_PROP_FOURCC)).to_bytes(4, "little").decode()
    assert fourcc in ("avc1", "h264"), fourcc  # H.264: browsers play it


def test_video_encoder_falls_back_to_mpeg4_with_a_note(tmp_path, monkeypatch):
    import builtins

    import numpy as np

    from scenarios.experiments.video_encoder import FALLBACK_NOTE, VideoEncoder

    real_import = builtins.__import__

    def no_pyav(name, *args, **kwargs):
        if name == "av":
            raise ImportError("no PyAV here")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_pyav)
    path = tmp_path / "fallback.mp4"
    with VideoEncoder(path, 10.0, (64, 48)) as writer:
        for k in range(5):
            writer.write(np.full((48, 64, 3), 40 * k, np.uint8))
    # PyPI's OpenCV has no H.264 encoder: MPEG-4 part 2, said so
    assert (writer.codec, writer.note) in (("mpeg4", FALLBACK_NOTE), ("h264", ""))
    capture = cv2.VideoCapture(str(path))
    assert int(capture.get(cv2.CAP_PROP_FRAME_COUNT)) == 5
    with pytest.raises(ValueError, match="must be even"):
        VideoEncoder(tmp_path / "odd.mp4", 10.0, (63, 48))


def test_regress_case_with_another_controller_has_its_own_baseline(tmp_path, capsys):
    baselines = tmp_path / "baselines.json"
    args = ["regress", "--cases", "blocked_valve#1@uncoupled", "--baselines", str(baselines)]
    code, out, _ = _call([*args, "--update", "--jobs", "1"], capsys)
    assert code == 0 and "blocked_valve#1@uncoupled" in out
    stored = json.loads(baselines.read_text())
    assert list(stored) == ["blocked_valve#1@uncoupled"]
    record = stored["blocked_valve#1@uncoupled"]
    assert record["outcome"] in ("S", "B", "F") and record["reason"]
    code, out, _ = _call([*args, "--jobs", "1"], capsys)  # checked against its own baseline
    assert code == 0 and f"ok   blocked_valve#1@uncoupled: {record['outcome']}" in out


@pytest.mark.slow
def test_regress_update_then_check_names_each_regression(tmp_path, capsys):
    baselines = tmp_path / "baselines.json"
    args = ["regress", "--cases", "blocked_valve#0", "--baselines", str(baselines), "--jobs", "1"]
    code, out, _ = _call([*args, "--update"], capsys)
    assert code == 0 and "blocked_valve#0" in out
    stored = json.loads(baselines.read_text())
    outcome = stored["blocked_valve#0"]["outcome"]  # B expected; F today (collision, see notes)
    code, out, _ = _call(args, capsys)
    assert code == 0 and f"ok   blocked_valve#0: {outcome}" in out
    stored["blocked_valve#0"]["outcome"] = "S" if outcome != "S" else "F"
    stored["blocked_valve#0"]["metrics"]["valve_angle_deg"] += 90.0
    baselines.write_text(json.dumps(stored))
    code, out, _ = _call(args, capsys)
    assert code == 1
    assert "FAIL blocked_valve#0" in out and f"outcome {outcome}" in out
    assert "valve_angle_deg" in out
    assert out.strip().splitlines()[-1] == "1 of 1 cases regressed: blocked_valve#0"


def test_tune_dmp_prints_a_scenario_ready_dmp_section(demos, tmp_path, capsys):
    toml = tmp_path / "dmp.toml"
    argv = ["tune-dmp", str(demos), "--gaussians", "4,8,2", "--kp", "0.5,3,0.5", "--out", str(toml)]
    code, out, _ = _call(argv, capsys)
    assert code == 0 and "[[dmp.groups]]" in out
    data = tomllib.loads(toml.read_text())
    scenario = scenario_from_dict(data)
    assert [g.dofs for g in scenario.dmp.groups] == [
        ("auv_x", "auv_y", "auv_yaw"),
        ("auv_z",),
        ("ee_x", "ee_y", "ee_roll"),
        ("ee_z",),
    ]
    assert all(g.n_gaussians in (4, 6, 8) and g.kp_min < g.kp_max for g in scenario.dmp.groups)


def test_feasibility_reports_each_demonstration(demos, capsys):
    code, out, _ = _call(["feasibility", str(demos), "--current", "low", "--json"], capsys)
    reports = json.loads(out)
    assert code == 0 and len(reports) == 3 and all(r["feasible"] for r in reports)
    code, out, _ = _call(["feasibility", str(demos), "--current", "0,1.5,0"], capsys)
    assert code == 1 and "INFEASIBLE" in out and "binding: thruster" in out
