"""Priorities of hqp: strict levels keep the residuals above; contradictions give least squares."""

import numpy as np
import pytest
from scipy.optimize import LinearConstraint, minimize

from uvms_opt import CommandStatus, HqpController, Reference


def reference_with(base: Reference, **changes) -> Reference:
    fields = {
        k: getattr(base, k)
        for k in ("t_s", "target", "dofs", "dof_rates", "dof_accelerations", "mask", "mode")
    }
    fields.update(changes)
    return Reference(**fields)


def inspectable(params: dict | None = None) -> HqpController:
    """Hqp on its Python assembly, which keeps each step's Problem (``last_problem``)."""
    return HqpController({**(params or {}), "assembly": "python"})


def ee_level_error(controller: HqpController) -> np.ndarray:
    a, b = controller.last_problem.levels[0].stacked(controller.last_problem.n)
    return a @ controller.last_solution.x - b


@pytest.fixture
def setup(uvms, scene):
    q = scene.start_configuration(uvms)
    v = np.zeros(uvms.nv)
    v[:6] = [0.05, -0.03, 0.02, 0.0, 0.0, 0.02]
    state = scene.state_of(uvms, q, v)
    ref = scene.hold_reference(uvms, q, mask=np.ones(10, bool))
    dofs = ref.dofs.copy()
    dofs[4] += 0.03  # tool 3 cm sideways: feasible
    return state, reference_with(ref, dofs=dofs)


def test_lower_level_targets_do_not_change_the_end_effector_level(uvms, setup):
    state, ref = setup
    base = inspectable()
    base.step(state, ref)
    e0 = ee_level_error(base)
    assert np.linalg.norm(e0) < 1e-4  # feasible (up to the ε-regularisation)
    perturbations = [
        {"tasks": {"posture": {"joint_angles_rad": [0.5, 1.0, -0.5, 2.0], "weight": 100.0}}},
        {"tasks": {"vehicle_pose": {"kp": 50.0}, "thrust_effort": {"weight": 10.0}}},
    ]
    for params in perturbations:
        c = inspectable(params)
        c.step(state, ref)
        assert np.max(np.abs(ee_level_error(c) - e0)) <= 1e-6
    # A lower level's *reference* far away: the vehicle asked to go 5 m up.
    dofs = ref.dofs.copy()
    dofs[1] += 5.0
    c = inspectable()
    c.step(state, reference_with(ref, dofs=dofs))
    assert np.max(np.abs(ee_level_error(c) - e0)) <= 1e-6


def test_contradictory_tasks_give_the_bounded_least_squares_of_a_reference(uvms, setup):
    """A tool target 30 m away: level 1 is the bounded least squares over (f, τ).

    Reference: the same least squares written in the actuation y = [f; τ] alone (v̇ eliminated
    by the equations of motion), solved by SciPy's interior-point ``trust-constr``.
    """
    state, ref = setup
    dofs = ref.dofs.copy()
    dofs[4:7] += [30.0, -20.0, 10.0]
    c = inspectable()
    cmd = c.step(state, reference_with(ref, dofs=dofs))
    assert cmd.status is CommandStatus.OK and np.all(np.isfinite(cmd.thrust_n))
    problem, lay = c.last_problem, c.layout
    a, b = problem.levels[0].stacked(problem.n)
    eom = problem.equalities[0]
    mass = eom.G[:, lay.accel]
    per_actuation = np.linalg.solve(mass, -eom.G[:, lay.nv :])  # v̇ = per_actuation y + v0
    v0 = np.linalg.solve(mass, eom.lower)
    a_y = a[:, lay.accel] @ per_actuation
    b_y = b - a[:, lay.accel] @ v0
    lo = np.concatenate([c.thrusters.min_force_n, -uvms.arm_effort_limit])
    joint = problem.inequalities[2]
    rows = np.vstack([np.eye(9), per_actuation[6:]])
    limits = LinearConstraint(
        rows,
        np.concatenate([lo, joint.lower - v0[6:]]),
        np.concatenate([-lo, joint.upper - v0[6:]]),
    )
    hess = 2 * a_y.T @ a_y
    res = minimize(
        lambda y: np.sum((a_y @ y - b_y) ** 2),
        np.zeros(9),
        jac=lambda y: 2 * a_y.T @ (a_y @ y - b_y),
        hess=lambda y: hess,
        constraints=[limits],
        method="trust-constr",
        options={"gtol": 1e-12, "xtol": 1e-14, "maxiter": 5000},
    )
    reference_residual = np.linalg.norm(a_y @ res.x - b_y)
    residual = problem.level_residual(0, c.last_solution.x)
    assert residual > 1.0  # really contradictory
    assert abs(residual - reference_residual) <= 1e-6 * reference_residual
    assert np.all(cmd.thrust_n <= c.thrusters.max_force_n)
    assert np.all(cmd.thrust_n >= c.thrusters.min_force_n)


def test_the_problem_of_a_step_can_be_inspected_saved_and_replayed(uvms, setup, tmp_path):
    from uvms_opt import Problem

    state, ref = setup
    c = HqpController()
    problem = c.build_problem(state, ref)
    assert [c.name for c in problem.equalities] == ["equations_of_motion"]
    names = [o.name for lv in problem.levels for o in lv.objectives]
    assert names[0] == "ee_pose" and "thrust_effort" in names
    assert [lv.priority for lv in problem.levels] == [1, 2, 3]
    problem.save(tmp_path / "step.npz")
    replay = c.solve(Problem.load(tmp_path / "step.npz"))
    np.testing.assert_allclose(replay.x, c.solve(problem).x, atol=1e-9)
