"""The mission's outputs: ``mission.json`` (its log), ``summary.txt`` and ``timeline.png``.

The table follows thesis Tables 5.4/5.5 — one row per turning attempt: configuration, valve to
turn, whether the panel pose was unknown (a search was needed in the configuration before the
attempt), whether the panel was occluded during it (the drawn interval), the jet's power, the
outcome (S, B, F) — with the reason and the attempt's simulated time added, then one line per
configuration and the totals. The timeline draws every action over mission time, one row per
kind (legs, looks, turning attempts coloured by outcome), the configurations' spans and whether
each was reached.
"""

from __future__ import annotations

import os
from pathlib import Path

from scenarios.logs import atomic_write_bytes, write_json


def _hms(seconds: float) -> str:
    s = round(seconds)
    return f"{s // 3600:d}:{s % 3600 // 60:02d}:{s % 60:02d}"


def summary_table(log: dict) -> str:
    """The summary (module docstring) as plain text."""
    t = log["totals"]
    lines = [
        f"mission {log['mission']}: scenario {log['scenario']}, controller {log['controller']}, "
        f"seed {log['seed']}, sensing {log['sensing']}",
        f"planner: {log['planner']}",
        "",
        f"{'conf':>4}  {'valve':<6} {'to':<7} {'panel unknown':<13} {'occluded':<13} "
        f"{'jet %':>6}  {'achieved':<8} {'episode s':>9}  reason",
    ]
    for r in log["configurations"]:
        for a in r["actions"]:
            if a["name"] != "turn":
                continue
            power = a.get("jet_power_percent")
            occluded = a.get("occluded_s")
            hidden = "no" if occluded is None else f"{occluded[0]:.0f}-{occluded[1]:.0f} s"
            lines.append(
                f"{r['configuration']:>4}  v{a['valve']:<5} {a['to']:<7} "
                f"{'yes' if a.get('panel_pose_unknown') else 'no':<13} {hidden:<13} "
                f"{'–' if power is None else f'{power:.0f}':>6}  {a['outcome']:<8} "
                f"{a.get('episode_sim_time_s', 0.0):>9.1f}  {a['reason']}"
            )
    lines.append("")
    for r in log["configurations"]:
        c = r["counts"]
        looks = sum(a["name"] in ("inspect", "check_state") for a in r["actions"])
        lines.append(
            f"configuration {r['configuration']}: "
            f"{'reached' if r['reached'] else 'NOT reached (' + r['reason'] + ')'}; "
            f"target {r['target']}, final {r['final_states']}; "
            f"{len(r['actions'])} actions ({looks} looks, {r['attempts']} attempts: "
            f"S {c['S']}, B {c['B']}, F {c['F']}); {_hms(r['duration_s'])}"
        )
    lines += [
        "",
        f"totals: {t['reached']}/{t['configurations']} configurations reached, "
        f"{t['actions']} actions, {t['attempts']} turning attempts: S {t['S']}, B {t['B']}, "
        f"F {t['F']}; {t.get('panel_unknown_attempts', 0)} with the panel pose unknown, "
        f"{t.get('occluded_attempts', 0)} occluded",
        f"mission time {_hms(t['mission_time_s'])} ({t['mission_time_s']:.0f} s, of which "
        f"{t['episode_sim_time_s']:.0f} s simulated episodes; legs and looks modelled); "
        f"wall time {t['wall_time_s']:.0f} s",
    ]
    return "\n".join(lines) + "\n"


_ROWS = ("goto", "inspect", "check_state", "turn")
_ROW_LABELS = ("legs", "inspections", "valve checks", "turning attempts")
_COLOURS = {"S": "tab:green", "B": "tab:orange", "F": "tab:red"}


def timeline_figure(log: dict, path: str | os.PathLike) -> Path:
    """The mission's timeline (module docstring) as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    fig, ax = plt.subplots(figsize=(12, 3.6), layout="constrained")
    for r in log["configurations"]:
        start, end = r["start_s"] / 60, (r["start_s"] + r["duration_s"]) / 60
        ax.axvspan(start, end, color="0.93" if r["configuration"] % 2 else "0.86", zorder=0)
        mark = "✓" if r["reached"] else "✗"
        label = f"C{r['configuration']} {mark}"
        ax.text((start + end) / 2, len(_ROWS) - 0.35, label, ha="center", fontsize=8)
        for a in r["actions"]:
            row = _ROWS.index(a["name"])
            colour = _COLOURS.get(a.get("outcome"), "tab:blue" if row < 3 else "0.5")
            span = [(a["start_s"] / 60, a["duration_s"] / 60)]
            ax.broken_barh(span, (row - 0.35, 0.7), color=colour, edgecolor="none")
            if "occluded_s" in a:
                ax.plot(a["start_s"] / 60, row + 0.45, "kv", markersize=4)
            if a.get("panel_pose_unknown"):
                ax.plot(a["start_s"] / 60, row - 0.45, "m^", markersize=4)
    ax.set_yticks(range(len(_ROWS)), _ROW_LABELS)
    ax.set_ylim(-0.7, len(_ROWS) + 0.1)
    ax.set_xlabel("mission time [min]")
    t = log["totals"]
    ax.set_title(
        f"mission {log['mission']} ({log['controller']}, seed {log['seed']}): "
        f"{t['reached']}/{t['configurations']} configurations, S {t['S']} / B {t['B']} / "
        f"F {t['F']}",
        fontsize=10,
    )
    handles = [Patch(color=c, label=k) for k, c in _COLOURS.items()]
    handles += [
        plt.Line2D([], [], color="k", marker="v", linestyle="", label="occluded"),
        plt.Line2D([], [], color="m", marker="^", linestyle="", label="panel pose unknown"),
    ]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_mission(log: dict, out: str | os.PathLike) -> list[Path]:
    """Write ``mission.json``, ``summary.txt`` and ``timeline.png`` into ``out``; their paths."""
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    files = [write_json(folder / "mission.json", log)]
    files.append(atomic_write_bytes(folder / "summary.txt", summary_table(log).encode()))
    files.append(timeline_figure(log, folder / "timeline.png"))
    return files


__all__ = ["summary_table", "timeline_figure", "write_mission"]
