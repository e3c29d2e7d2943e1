"""The proving ground: the MuJoCo panel world, scenarios, the task state machine, the runner.

The names below are imported on first use (PEP 562), so ``import scenarios`` (and the ``uvms``
command line, which parses its arguments before anything heavy) loads neither MuJoCo nor
matplotlib until they are needed. On a Linux machine without a display it sets ``MUJOCO_GL=egl``
(unless already set) before anything imports MuJoCo, so the camera renders headless.
"""

from __future__ import annotations

import os
import sys

# MuJoCo picks its OpenGL back-end when it is imported: without a display, default to EGL
# (offscreen rendering: scenarios.sensors.camera), unless the caller chose one.
if sys.platform.startswith("linux") and not (
    os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
):
    os.environ.setdefault("MUJOCO_GL", "egl")

from robot_model.lazy_exports import lazy_attributes

# Imported, not lazy: the function ``catalogue`` must win over the data sub-package of the same
# name, which any ``resources.files("scenarios.catalogue")`` would otherwise bind here.
from scenarios.catalogue import catalogue as catalogue
from scenarios.catalogue import catalogue_path as catalogue_path

_EXPORTS = {
    "ApproachConfig": "scenarios.scenario",
    "BANDS_PERCENT": "robot_model.currents",
    "ControllerConfig": "scenarios.scenario",
    "CurrentConfig": "scenarios.currents",
    "CurrentField": "scenarios.currents",
    "DmpConfig": "scenarios.scenario",
    "DmpReference": "scenarios.references",
    "DofMeasurement": "uvms_opt.dofs",
    "DofObserver": "uvms_opt.dofs",
    "EpisodeLog": "scenarios.logs",
    "EpisodeMetrics": "scenarios.runner",
    "EpisodeResult": "scenarios.runner",
    "JetConfig": "scenarios.currents",
    "MismatchConfig": "scenarios.mismatch",
    "PanelConfig": "scenarios.world",
    "Plant": "scenarios.plant",
    "PlantConfig": "scenarios.plant",
    "ReferenceController": "uvms_opt.baselines.reference",
    "ReferenceControllerParams": "uvms_opt.baselines.reference",
    "ReferenceSource": "scenarios.references",
    "RobotConfig": "scenarios.scenario",
    "Scenario": "scenarios.scenario",
    "ScenarioError": "scenarios.errors",
    "ScriptedApproach": "scenarios.references",
    "SensingConfig": "scenarios.sensors.config",
    "SensorSuite": "scenarios.sensors.suite",
    "Stage": "scenarios.task",
    "StartConfig": "scenarios.scenario",
    "TaskConfig": "scenarios.task",
    "Truth": "scenarios.plant",
    "TurbulenceConfig": "scenarios.currents",
    "ValveConfig": "scenarios.world",
    "ValveTurningTask": "scenarios.task",
    "World": "scenarios.world",
    "WorldConfig": "scenarios.world",
    "band_of": "robot_model.currents",
    "band_range": "robot_model.currents",
    "build_world": "scenarios.world",
    "calibrate_jet_speed": "robot_model.currents",
    "load_catalogue": "scenarios.scenario",
    "load_log": "scenarios.logs",
    "load_scenario": "scenarios.scenario",
    "plant_description": "scenarios.plant",
    "run_episode": "scenarios.runner",
    "scenario_for_controller": "scenarios.controller_dmp",
    "scenario_from_dict": "scenarios.scenario",
    "sway_drag_n": "robot_model.currents",
    "sway_force_limit_n": "robot_model.currents",
    "with_robot": "scenarios.scenario",
}
"""Public name → the module that defines it."""

__all__ = sorted([*_EXPORTS, "catalogue", "catalogue_path"])

__getattr__, __dir__ = lazy_attributes(__name__, _EXPORTS)
