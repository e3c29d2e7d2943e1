"""The compiled assembly of hqp's QP against the Python tasks (the reference), and its fallbacks."""

import dataclasses

import numpy as np
import pytest

from robot_model.python_plant import PythonPlant
from robot_model.task_frames import TargetFrame
from uvms_opt import HqpController, Reference, ReferenceMode
from uvms_opt.hqp_assembly import CompiledAssembly
from uvms_opt.whole_body import WholeBodyModel

TOLERANCE = 1e-10
MODES = ("weighted", "strict")
TASKS = {
    # The joint limit task's margin wide enough to be active at the working posture, the thrust
    # effort on its rate form: every row type of the assembly is exercised.
    "joint_limit_distance": {"margin_rad": 0.9},
    "thrust_effort": {"target": "previous"},
}


def random_cases(uvms, scene, rng, count):
    """(state, reference, push, current) drawn around the working pose: random velocities and
    thrusts, references with random offsets, rates, masks and modes, a turned handle."""
    q0 = scene.start_configuration(uvms)
    dofs0 = scene.dofs_of(uvms, q0)
    for k in range(count):
        q = q0.copy()
        q[:3] += rng.normal(0.0, 0.1, 3)
        rpy = rng.normal(0.0, [0.05, 0.05, 0.4])
        arm = scene.WORKING_POSTURE + rng.normal(0.0, 0.4, 4)
        q = uvms.configuration(q[:3], rpy, arm)
        v = rng.normal(0.0, 0.1, uvms.nv)
        state = scene.state_of(uvms, q, v, 0.05 * k, rng.uniform(-40, 40, 5))
        target = TargetFrame(scene.TARGET.transform_target_to_world, rng.uniform(-1.5, 1.5))
        mode = ReferenceMode.CLOSED_LOOP if k % 3 == 0 else ReferenceMode.TRACKING
        ref = Reference(
            state.t_s,
            target,
            dofs0 + rng.normal(0.0, 0.05, 10),
            rng.normal(0.0, 0.1, 10),
            rng.normal(0.0, 0.3, 10),
            mask=rng.random(10) < 0.8,
            mode=mode,
            push_force_n=float(rng.choice([0.0, 40.0])),
        )
        current = None if k % 2 else rng.normal(0.0, 0.2, 3)
        yield state, ref, current


def pair(mode, **params):
    table = {"priorities": mode, "tasks": TASKS, **params}
    compiled = HqpController(table, dt_s=0.05)
    python = HqpController({**table, "assembly": "python"}, dt_s=0.05)
    assert compiled.assembly is not None and compiled.assembly.available
    assert python.assembly is None
    return compiled, python


@pytest.mark.parametrize("mode", MODES)
def test_the_compiled_qp_is_the_python_one(uvms, scene, rng, mode):
    """The scaled problem of every step equal to the Python tasks' to 1e-10, integrators and
    the observer running (each controller steps once per case)."""
    compiled, python = pair(mode)
    for state, ref, current in random_cases(uvms, scene, rng, 40):
        for c in (compiled, python):
            c.set_current_estimate(current)
        compiled.model.update(state, compiled.current_world_m_s)
        mine = compiled._assemble(ref)
        assert mine is not None
        theirs = compiled.solver.scaled(compiled.build_problem(state, ref))
        for name in ("e_mat", "e_vec", "e_y", "e_vec_y", "c_y", "row", "soft"):
            np.testing.assert_allclose(getattr(mine, name), getattr(theirs, name), atol=TOLERANCE)
        for name in ("lower", "upper"):
            np.testing.assert_allclose(
                getattr(mine.free_rows, name), getattr(theirs.free_rows, name), atol=TOLERANCE
            )
        np.testing.assert_allclose(
            np.stack(compiled.assembly.command_bounds), np.stack(compiled._command_bounds), atol=0
        )
        if mode == "weighted":
            (_, a, b), h, g = theirs.levels_y[0], *mine.weighted
            h_ref = a.T @ a + compiled.params["regularization"] * np.eye(a.shape[1])
            peak = np.abs(np.diag(h_ref)).max()
            np.testing.assert_allclose(h, h_ref / peak, atol=TOLERANCE)
            np.testing.assert_allclose(g, -(a.T @ b) / peak, atol=TOLERANCE)
        else:
            assert [lv[0] for lv in mine.levels_y] == [lv[0] for lv in theirs.levels_y]
            for (_, a, b), (_, a_ref, b_ref) in zip(mine.levels_y, theirs.levels_y, strict=True):
                np.testing.assert_allclose(a, a_ref, atol=TOLERANCE)
                np.testing.assert_allclose(b, b_ref, atol=TOLERANCE)
        # The same QP solved to proxsuite's tolerance. Its curvature is only the 1e-6
        # regularisation in some directions (an arm at its velocity bounds), where solutions
        # within tolerance differ by up to 1e-5: compare each level's optimal residual.
        a_cmd, b_cmd = compiled.step(state, ref), python.step(state, ref)
        assert a_cmd.status == b_cmd.status
        for mine_lv, ref_lv in zip(
            compiled.last_solution.levels, python.last_solution.levels, strict=True
        ):
            assert mine_lv.priority == ref_lv.priority
            assert abs(mine_lv.residual - ref_lv.residual) <= 1e-6 * (1.0 + ref_lv.residual)
        vehicle = next(t for t in compiled.tasks if t.name == "vehicle_pose")
        vehicle_ref = next(t for t in python.tasks if t.name == "vehicle_pose")
        np.testing.assert_allclose(vehicle.integral, vehicle_ref.integral, atol=TOLERANCE)


@pytest.mark.parametrize("mode", MODES)
def test_a_closed_loop_gives_the_python_commands(uvms, scene, mode):
    """On the Python plant in a current, the two paths command the same to the solver's
    rounding (the loop would amplify any difference in the assembly)."""
    compiled, python = pair(mode)
    target = scene.MovingTarget(
        scene.dofs_of(uvms, scene.start_configuration(uvms)),
        [0.3, 0.0, 0.0, 0.0, 0.2, 0.1, 0.0, 0.0, 0.0, 0.0],
        6.0,
    )
    plant = PythonPlant(uvms, dt_s=0.005)
    plant.reset(scene.start_configuration(uvms))
    for k in range(60):
        state = scene.state_of(uvms, plant.q, plant.v, 0.05 * k, plant.thrust_n)
        ref = target.reference(0.05 * k)
        a, b = compiled.step(state, ref), python.step(state, ref)
        assert compiled.last_problem is None and python.last_problem is not None
        np.testing.assert_allclose(a.thrust_n, b.thrust_n, atol=1e-6)
        np.testing.assert_allclose(a.joint_velocities_rad_s, b.joint_velocities_rad_s, atol=1e-8)
        plant.step(a.thrust_n, a.joint_velocities_rad_s, np.array([0.0, 0.3, 0.0]), 0.05)


def test_outside_the_exact_domain_the_step_takes_the_python_path(uvms, scene):
    """A tool rotation error beyond 150 degrees, and a dead thruster (a fixed variable)."""
    q = scene.start_configuration(uvms)
    state = scene.state_of(uvms, q, np.zeros(uvms.nv))
    ref = scene.hold_reference(uvms, q, mask=np.ones(10, bool))
    c = HqpController(dt_s=0.05)
    c.step(state, ref)
    assert c.last_problem is None  # compiled
    dofs = ref.dofs.copy()
    dofs[7] += np.radians(170.0)  # ee_roll half a turn away
    c.step(state, dataclasses.replace(ref, dofs=dofs))
    assert c.last_problem is not None
    c.set_thruster_health([1.0, 0.0, 1.0, 1.0, 1.0])
    cmd = c.step(state, ref)
    assert c.last_problem is not None and cmd.thrust_n[1] == 0.0


def test_a_task_without_a_twin_or_no_compiler_keeps_the_python_path(monkeypatch, tmp_path):
    c = HqpController({"tasks": {"manipulability": {"enabled": True}}}, dt_s=0.05)
    assert c.assembly is None
    monkeypatch.setattr(CompiledAssembly, "_cache", {})
    monkeypatch.setenv("CC", "false")  # a compiler that always fails
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    with pytest.warns(RuntimeWarning, match="not compiled"):
        c = HqpController({"priorities": "weighted"}, dt_s=0.05)
    assert c.assembly is None
    assert HqpController({"priorities": "weighted", "solver": "daqp"}).assembly is None


def test_the_compiled_whole_body_terms_are_the_python_ones(uvms, scene, rng):
    compiled, python = WholeBodyModel(uvms), WholeBodyModel(uvms, compiled=False)
    assert compiled._terms is not None and python._terms is None
    for state, _, current in random_cases(uvms, scene, rng, 20):
        compiled.update(state, current)
        python.update(state, current)
        np.testing.assert_allclose(compiled.mass, python.mass, rtol=0, atol=1e-12)
        np.testing.assert_allclose(compiled.bias, python.bias, rtol=0, atol=1e-10)
        np.testing.assert_allclose(
            compiled.current_body_m_s, python.current_body_m_s, rtol=0, atol=1e-15
        )
