"""An episode as an MP4: its log replayed in the MuJoCo world, rendered offscreen.

The log holds, per control period, the vehicle pose, the arm joints and the target valve's turn;
each row is set into a fresh copy of the scenario's world (``mj_forward``), rendered by MuJoCo's
offscreen renderer from a camera beside the vehicle looking at the panel, labelled with the time
and stage, and encoded at the control rate, so the video plays in real time: H.264 where an
encoder is installed, else MPEG-4 part 2 with a note on stderr
(:mod:`scenarios.experiments.video_encoder`). Progress goes to stderr every few seconds. The
vehicle pose is the logged *measured* one (exact unless the scenario adds navigation noise).

MuJoCo picks its OpenGL backend when it is imported, so the rendering runs in a separate
(spawned) process with ``MUJOCO_GL=egl`` unless the caller set ``MUJOCO_GL``: headless machines
need no display.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import sys
import time
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from scenarios.errors import ScenarioError
from scenarios.scenario import Scenario

CAMERA_DISTANCE_M = 4.0
CAMERA_ELEVATION_DEG = -20.0
CAMERA_SIDE_DEG = 55.0
"""The camera looks at the panel from this angle off the panel's normal [deg]."""


def render_video(
    path: str | os.PathLike,
    scenario: Scenario,
    log: Mapping[str, np.ndarray],
    width: int = 640,
    height: int = 480,
) -> Path:
    """Render an episode log to an MP4 file (module docstring); returns the path.

    Raises:
        ScenarioError: The renderer or the encoder failed (the message says why).
    """
    path = Path(path)
    if path.suffix.lower() != ".mp4":
        raise ScenarioError(f"--video {str(path)!r}: the file name must end in .mp4")
    path.parent.mkdir(parents=True, exist_ok=True)
    os.environ.setdefault("MUJOCO_GL", "egl")
    ctx = multiprocessing.get_context("spawn")
    parent, child = ctx.Pipe(duplex=False)
    blocks = {k: np.asarray(log[k]) for k in _BLOCKS}
    process = ctx.Process(target=_render, args=(child, str(path), scenario, blocks, width, height))
    process.start()
    child.close()
    try:
        error, note = parent.recv() if parent.poll(None) else ("no answer", "")
    except EOFError:
        error, note = f"the rendering process exited with code {process.exitcode}", ""
    process.join()
    if error:
        raise ScenarioError(f"--video {path}: {error}")
    if note:
        print(f"uvms run: note: {note}", file=sys.stderr)
    return path


_BLOCKS = (
    "t_s",
    "stage",
    "vehicle_position_m",
    "vehicle_quat_xyzw",
    "joint_angles_rad",
    "true_valve_angle_rad",
)


def _render(conn, path: str, scenario: Scenario, log: dict, width: int, height: int) -> None:
    """Child process: replay, render, encode; sends (error or "", the encoder's note)."""
    try:
        note = _encode(path, scenario, log, width, height)
    except Exception as exc:  # reported to the parent as one line
        conn.send((f"{type(exc).__name__}: {exc}", ""))
    else:
        conn.send(("", note))


def _encode(path: str, scenario: Scenario, log: dict, width: int, height: int) -> str:
    import cv2
    import mujoco

    from scenarios.experiments.video_encoder import VideoEncoder
    from scenarios.plant import plant_description
    from scenarios.task import Stage
    from scenarios.world import build_world

    world = build_world(
        plant_description(scenario.robot.description(), scenario.plant),
        scenario.world,
        scenario.panel,
    )
    model, ix = world.model, world.index
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    data = mujoco.MjData(model)
    valve = ix.valve_qpos[scenario.panel.target_valve]
    sign = float(scenario.panel.valves[scenario.panel.target_valve].turn_direction)
    target = world.target_frame()
    normal = world.transform_panel_to_world[:3, 2]
    heading = math.degrees(math.atan2(-normal[1], -normal[0]))
    camera = mujoco.MjvCamera()
    camera.distance, camera.elevation = CAMERA_DISTANCE_M, CAMERA_ELEVATION_DEG
    camera.azimuth = heading + CAMERA_SIDE_DEG
    fps = 1.0 / scenario.world.control_period_s
    n = log["t_s"].shape[0]
    last_report = time.monotonic()
    with VideoEncoder(path, fps, (width, height)) as writer:
        print(f"uvms run: rendering {n} frames to {path} ({writer.codec})", file=sys.stderr)
        with mujoco.Renderer(model, height, width) as renderer:
            for k in range(n):
                if time.monotonic() - last_report > 5.0:
                    last_report = time.monotonic()
                    print(f"uvms run: video frame {k}/{n}", file=sys.stderr, flush=True)
                q = log["vehicle_quat_xyzw"][k]
                data.qpos[ix.vehicle_qpos : ix.vehicle_qpos + 3] = log["vehicle_position_m"][k]
                data.qpos[ix.vehicle_qpos + 3 : ix.vehicle_qpos + 7] = (q[3], q[0], q[1], q[2])
                data.qpos[ix.arm_qpos] = log["joint_angles_rad"][k]
                if valve is not None:
                    data.qpos[valve] = sign * float(log["true_valve_angle_rad"][k].item())
                mujoco.mj_forward(model, data)
                vehicle = data.xpos[ix.vehicle_body]
                camera.lookat[:] = 0.5 * (vehicle + target.transform_target_to_world[:3, 3])
                renderer.update_scene(data, camera)
                frame = np.ascontiguousarray(renderer.render()[:, :, ::-1])
                stage = Stage(int(log["stage"][k].item())).name.lower()
                label = f"t = {float(log['t_s'][k].item()):5.1f} s  {stage}"
                cv2.putText(frame, label, (10, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255,) * 3, 1)
                writer.write(frame)
    return writer.note


__all__ = ["render_video"]
