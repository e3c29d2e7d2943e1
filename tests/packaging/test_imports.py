"""The onboard packages load without the simulator or a plotting library (issue 12)."""

import subprocess
import sys

import pytest

HEAVY = ("mujoco", "matplotlib")


@pytest.mark.parametrize("package", ["robot_model", "dmp", "uvms_opt"])
def test_onboard_package_imports_neither_mujoco_nor_matplotlib(package):
    code = (
        f"import sys, {package}\n"
        f"print(','.join(sorted(m for m in {HEAVY!r} if m in sys.modules)))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    assert out.stdout.strip() == "", f"import {package} loaded {out.stdout.strip()}"


def test_mujoco_hydrodynamics_still_importable_from_the_package():
    import robot_model

    assert robot_model.MujocoHydrodynamics.__name__ == "MujocoHydrodynamics"
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        _ = robot_model.nope


def test_the_registry_is_whole_after_import_uvms_opt_alone():
    """Every controller is registered inside uvms_opt: importing scenarios adds none."""
    code = (
        "import uvms_opt\n"
        "before = uvms_opt.available_controllers()\n"
        "import scenarios.runner\n"
        "print(before == uvms_opt.available_controllers(), ','.join(before))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    same, names = out.stdout.split()
    assert same == "True" and "reference" in names.split(",")
