"""Another arm's start posture: the tool where the ECA holds it (robot_model.arm_posture)."""

import numpy as np
import pytest

from robot_model import RobotModelError, UvmsModel
from robot_model.arm_posture import posture_like_eca, tool_in_vehicle
from robot_model.description import robot_description

ECA_START_RAD = np.radians([5.0, 25.0, 35.0, 0.0])


def test_the_eca_keeps_its_angles():
    d = robot_description()
    assert np.array_equal(posture_like_eca(d, ECA_START_RAD), ECA_START_RAD)


@pytest.mark.parametrize("arm", ["ur5", "panda"])
def test_another_arm_holds_the_tool_as_the_eca_does(arm):
    d = robot_description(arm)
    q = posture_like_eca(d, ECA_START_RAD)
    uvms = UvmsModel(d)
    assert q.shape == (uvms.n_arm,)
    b = uvms.arm_bounded
    assert np.all(q[b] >= uvms.arm_lower_rad[b]) and np.all(q[b] <= uvms.arm_upper_rad[b])
    want = tool_in_vehicle(UvmsModel(robot_description()), ECA_START_RAD)
    got = tool_in_vehicle(uvms, q)
    assert np.linalg.norm(got.translation - want.translation) < 2e-3
    assert np.allclose(got.rotation, want.rotation, atol=2e-3)


def test_an_arm_that_cannot_reach_says_so():
    with pytest.raises(RobotModelError, match=r"'z1': cannot hold the tool.*joint_angles_deg"):
        posture_like_eca(robot_description("z1"), ECA_START_RAD)
