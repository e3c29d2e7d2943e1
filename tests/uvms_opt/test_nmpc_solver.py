"""The NMPC's solver pieces: compiled linearisation, condensed QP against HPIPM, C cache."""

import casadi as ca
import numpy as np
import pytest

import uvms_opt.nmpc.ocp as ocp_module
from uvms_opt.codegen import compile_functions
from uvms_opt.nmpc import NmpcController
from uvms_opt.nmpc.linearisation import Linearisation
from uvms_opt.nmpc.ocp import (
    GN_REGULARISATION,
    node_references,
    residual_weights,
    target_parameters,
)
from uvms_opt.nmpc.rti import RtiSolver
from uvms_opt.nmpc.samples import lateral_shift_problem

QP_OBJECTIVE_RTOL = 1e-6
"""The QP solvers stop at 1e-6..1e-8 residuals; their optimal values agree to this."""
QP_SOLVERS = ("proxsuite", "daqp", "hpipm")


@pytest.fixture(scope="module")
def problem(uvms):
    return lateral_shift_problem(uvms)


@pytest.fixture(scope="module")
def controller(problem):
    return NmpcController(model=problem.uvms, current_world_m_s=problem.current_world_m_s)


def _qp_inputs(ctrl, problem, t_s, rng):
    """A guess near a mid-shift state (the thrust commands spread over their range)."""
    ocp = ctrl.ocp
    state = problem.initial_state()
    reference = problem.reference(t_s, 2.0, 0.1)
    x0 = ctrl.model.state_from(state)
    states = np.repeat(x0[None, :], ocp.n + 1, axis=0)
    states[1:, :12] += rng.normal(0.0, 0.01, (ocp.n, 12))
    inputs = np.zeros((ocp.n, ocp.nu))
    inputs[:, :5] = rng.uniform(-60.0, 60.0, (ocp.n, 5))
    args = (
        ctrl.model.parameters(problem.current_world_m_s, state.joint_angles_rad),
        target_parameters(reference.target),
        residual_weights(ctrl.params, reference.mask),
        node_references(reference, t_s, 0.1, ocp.n),
        ocp.bounds(x0, ctrl.thrusters.min_force_n, ctrl.thrusters.max_force_n),
    )
    return ocp.pack(states, inputs), args


def _fill(lin, ocp, w, args):
    lin.states[:], lin.inputs[:] = ocp.states(w), ocp.inputs(w)
    lin.model[:], lin.target[:], lin.weights[:], lin.refs[:] = args[:4]
    lin.evaluate()


def test_compiled_linearisation_matches_the_ocp_functions(controller, problem, rng):
    """H_k = J_kᵀ J_k + εI, g_k = J_kᵀ r_k, F_k and ∂F_k/∂z_k against the OCP's own functions,
    compiled and interpreted."""
    ocp = controller.ocp
    compiled, interpreted = Linearisation(ocp), Linearisation(ocp, compile=False)
    assert compiled.compiled and not interpreted.compiled
    w, args = _qp_inputs(controller, problem, 2.5, rng)
    for lin in (compiled, interpreted):
        _fill(lin, ocp, w, args)
    x, u = ca.SX.sym("x", ocp.nx), ca.SX.sym("u", ocp.nu)
    z = ca.vertcat(x, u)
    states, inputs = ocp.states(w), ocp.inputs(w)
    for k in (0, 9, ocp.n - 1):
        r = ocp.stage_residual(x, u, args[3][k], args[1], args[2])
        f = ocp.step(x, u, args[0])
        fun = ca.Function("check", [x, u], [r, ca.jacobian(r, z), f, ca.jacobian(f, z)])
        r_k, j_k, f_k, df_k = (np.asarray(v) for v in fun(states[k], inputs[k]))
        hessian = j_k.T @ j_k + GN_REGULARISATION * np.eye(ocp.nx + ocp.nu)
        for lin in (compiled, interpreted):
            np.testing.assert_allclose(lin.hessian[k], hessian, rtol=1e-10, atol=1e-8)
            np.testing.assert_allclose(
                lin.gradient[k], (j_k.T @ r_k).ravel(), rtol=1e-10, atol=1e-8
            )
            np.testing.assert_allclose(lin.next_states[k], f_k.ravel(), rtol=0, atol=1e-12)
            np.testing.assert_allclose(lin.dynamics_t[k], df_k.T, rtol=0, atol=1e-12)
            np.testing.assert_allclose(lin.gaps[k], f_k.ravel() - states[k + 1], atol=1e-12)
    sparse_cost = 0.5 * float(np.sum(np.asarray(ocp.residual(w, ocp.parameters(*args[:4]))) ** 2))
    assert compiled.cost == pytest.approx(sparse_cost, rel=1e-12)


def _sparse_objective(lin, ocp, dw):
    dx, du = ocp.states(dw), ocp.inputs(dw)
    value = 0.0
    for k in range(ocp.n):
        z = np.concatenate([dx[k], du[k]])
        value += 0.5 * z @ lin.hessian[k] @ z + lin.gradient[k] @ z
        np.testing.assert_allclose(
            lin.dynamics_t[k].T @ z + lin.gaps[k], dx[k + 1], rtol=0, atol=1e-9
        )
    return value + 0.5 * dx[-1] @ lin.terminal_hessian @ dx[-1] + lin.terminal_gradient @ dx[-1]


@pytest.mark.parametrize("t_s", [0.0, 2.5, 4.0])
def test_condensed_qp_equals_the_sparse_hpipm_qp(controller, problem, rng, t_s):
    """Same step (proxsuite, DAQP, HPIPM): same optimal value of the sparse QP, dynamics and
    every bound satisfied."""
    ocp = controller.ocp
    w, args = _qp_inputs(controller, problem, t_s, rng)
    bounds = args[-1]
    steps = {}
    for name in QP_SOLVERS:
        solver = RtiSolver(ocp, name)
        lin = solver.linearisation
        _fill(lin, ocp, w, args)
        step = solver.qp.solve(lin, w, bounds)
        assert step.success, step.status
        assert np.all(w + step.dw >= bounds.lower - 1e-6)
        assert np.all(w + step.dw <= bounds.upper + 1e-6)
        steps[name] = _sparse_objective(lin, ocp, step.dw)
    assert steps["proxsuite"] == pytest.approx(steps["hpipm"], rel=QP_OBJECTIVE_RTOL)
    assert steps["daqp"] == pytest.approx(steps["hpipm"], rel=QP_OBJECTIVE_RTOL)


def test_bounds_left_out_of_the_qp_are_added_when_violated(controller, problem, rng, monkeypatch):
    """An envelope tight enough to bind (0.02 m/s on the body velocity) is enforced by the
    constraint-generation loop and gives HPIPM's optimum."""
    monkeypatch.setattr(ocp_module, "LINEAR_SPEED_ENVELOPE_M_S", 0.02)
    ocp = controller.ocp
    w, args = _qp_inputs(controller, problem, 2.5, rng)
    bounds = args[-1]
    w = np.clip(w, bounds.lower, bounds.upper)
    values = {}
    for name in QP_SOLVERS:
        solver = RtiSolver(ocp, name)
        _fill(solver.linearisation, ocp, w, args)
        step = solver.qp.solve(solver.linearisation, w, bounds)
        assert step.success, step.status
        speeds = ocp.states(w + step.dw)[:, 6:9]
        assert np.max(np.abs(speeds)) <= 0.02 + 1e-6
        values[name] = _sparse_objective(solver.linearisation, ocp, step.dw)
        if name != "hpipm":
            assert solver.qp.lazy_rows_added > 0
    assert values["proxsuite"] == pytest.approx(values["hpipm"], rel=QP_OBJECTIVE_RTOL)
    assert values["daqp"] == pytest.approx(values["hpipm"], rel=QP_OBJECTIVE_RTOL)


def test_closed_loop_with_either_qp_solver_is_the_same(problem):
    """Ten RTI steps at the same state with each QP (the same time, so the observer takes no
    sample): the same commands within the QP tolerances."""
    thrust = {}
    for name in QP_SOLVERS:
        ctrl = NmpcController({"qp_solver": name}, model=problem.uvms)
        state = problem.initial_state()
        thrust[name] = [
            ctrl.step(state, problem.reference(1.5 + 0.1 * k, 2.0, 0.1)).thrust_n for k in range(10)
        ]
    np.testing.assert_allclose(thrust["proxsuite"], thrust["hpipm"], rtol=0, atol=1e-2)
    np.testing.assert_allclose(thrust["daqp"], thrust["hpipm"], rtol=0, atol=1e-2)


def test_compiled_functions_are_cached_and_fall_back_cleanly(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    x = ca.SX.sym("x", 3)
    f = ca.Function("uvms_test_f", [x], [ca.sin(x) * ca.sumsqr(x)])
    first = compile_functions([f], "test_cache")
    assert first.compiled, first.message
    libraries = list((tmp_path / "uvms-opt").glob("test_cache-*.so"))
    assert len(libraries) == 1
    stamp = libraries[0].stat().st_mtime_ns
    again = compile_functions([f], "test_cache")
    assert again.compiled and libraries[0].stat().st_mtime_ns == stamp  # loaded, not rebuilt
    value = np.array([0.3, -1.2, 2.0])
    np.testing.assert_allclose(
        np.asarray(again.functions["uvms_test_f"](value)), np.asarray(f(value)), atol=1e-15
    )
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "fresh"))
    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    with pytest.warns(RuntimeWarning, match="interpreter"):
        fallback = compile_functions([f], "test_cache")
    assert not fallback.compiled and "no-such-compiler" in fallback.message
    np.testing.assert_allclose(
        np.asarray(fallback.functions["uvms_test_f"](value)), np.asarray(f(value)), atol=0
    )
