"""The Gauss–Newton linearisation of the tracking OCP, stage by stage, in compiled C.

For every stage k < N at the guess (x_k, u_k), z_k = [x_k; u_k], with r_k the stage residual and
F the RK4 step (:mod:`uvms_opt.nmpc.ocp`):

    H_k = J_kᵀ J_k + εI,  g_k = J_kᵀ r_k,  J_k = ∂r_k/∂z_k,   F_k = F(x_k, u_k),  ∂F_k/∂z_k,
    c_k = F_k − x_{k+1} (the gap),   cost = ½ Σ ‖r_k‖² + ½ ‖r_N‖²

and for the terminal node H_N = J_Nᵀ J_N + εI, g_N = J_Nᵀ r_N (ε = GN_REGULARISATION). The stage
and terminal functions do not depend on N; they are compiled once (:mod:`uvms_opt.codegen`),
mapped over the stages and called through zero-copy buffers on preallocated arrays.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from uvms_opt.codegen import compile_functions
from uvms_opt.nmpc.ocp import GN_REGULARISATION, N_REF, N_TARGET, N_WEIGHTS, TrackingOcp


class Linearisation:
    """The QP data of one Gauss–Newton iteration for a :class:`TrackingOcp` (module docstring).

    Inputs are written into ``states`` (N+1, nx), ``inputs`` (N, nu), ``model`` (n_param,),
    ``refs`` (N+1, N_REF), ``target`` (N_TARGET,), ``weights`` (N_WEIGHTS,); :meth:`evaluate`
    fills ``hessian`` (N, nz, nz), ``gradient`` (N, nz), ``next_states`` (N, nx),
    ``dynamics_t`` (N, nz, nx) (the transposed ∂F_k/∂z_k), ``gaps`` (N, nx),
    ``terminal_hessian`` (nx, nx), ``terminal_gradient`` (nx,) and ``cost``.

    Args:
        ocp: The OCP.
        compile: Compile the stage functions (cached on disk); False keeps the interpreter.

    Attributes:
        compiled, compile_message: Whether the stage functions run compiled, and where/why not.
    """

    def __init__(self, ocp: TrackingOcp, compile: bool = True) -> None:
        self.ocp = ocp
        n, nx, nu = ocp.n, ocp.nx, ocp.nu
        nz = nx + nu
        stage, terminal = self._stage_functions()
        if compile:
            result = compile_functions([stage, terminal], "nmpc_stage")
            stage, terminal = result.functions[stage.name()], result.functions[terminal.name()]
            self.compiled, self.compile_message = result.compiled, result.message
        else:
            self.compiled, self.compile_message = False, "not compiled (compile=False)"
        self.states = np.zeros((n + 1, nx))
        self.inputs = np.zeros((n, nu))
        self.model = np.zeros(ocp.model.n_param)
        self.refs = np.zeros((n + 1, N_REF))
        self.target = np.zeros(N_TARGET)
        self.weights = np.zeros(N_WEIGHTS)
        self.hessian = np.zeros((n, nz, nz))
        self.gradient = np.zeros((n, nz))
        self.next_states = np.zeros((n, nx))
        self.dynamics_t = np.zeros((n, nz, nx))
        self._stage_cost = np.zeros(1)
        self.terminal_hessian = np.zeros((nx, nx))
        self.terminal_gradient = np.zeros(nx)
        self._terminal_cost = np.zeros(1)
        self.gaps = np.zeros((n, nx))
        self.cost = float("nan")
        # Column-major CasADi matrices on C-order arrays: X (nx, N) is states[:N], etc.
        # p_model, target and weights shared by the stages; the costs summed.
        mapped = stage.map("nmpc_gn_stages", "serial", n, [2, 4, 5], [4])
        self._stage_buffer, self._stage_eval = mapped.buffer()
        stage_args = (self.states[:n], self.inputs, self.model, self.refs[:n])
        for i, arr in enumerate((*stage_args, self.target, self.weights)):
            self._stage_buffer.set_arg(i, memoryview(arr))
        stage_res = (
            self.hessian,
            self.gradient,
            self.next_states,
            self.dynamics_t,
            self._stage_cost,
        )
        for i, arr in enumerate(stage_res):
            self._stage_buffer.set_res(i, memoryview(arr))
        self._terminal_buffer, self._terminal_eval = terminal.buffer()
        terminal_args = (self.states[n], self.refs[n], self.target, self.weights)
        for i, arr in enumerate(terminal_args):
            self._terminal_buffer.set_arg(i, memoryview(arr))
        terminal_res = (self.terminal_hessian, self.terminal_gradient, self._terminal_cost)
        for i, arr in enumerate(terminal_res):
            self._terminal_buffer.set_res(i, memoryview(arr))

    def _stage_functions(self) -> tuple[ca.Function, ca.Function]:
        ocp = self.ocp
        nx, nu = ocp.nx, ocp.nu
        x, u = ca.SX.sym("x", nx), ca.SX.sym("u", nu)
        pm = ca.SX.sym("p_model", ocp.model.n_param)
        ref, target = ca.SX.sym("ref", N_REF), ca.SX.sym("target", N_TARGET)
        weights = ca.SX.sym("weights", N_WEIGHTS)
        z = ca.vertcat(x, u)
        r = ocp.stage_residual(x, u, ref, target, weights)
        j = ca.jacobian(r, z)  # sparse: JᵀJ costs only the structural products
        f = ocp.step(x, u, pm)
        stage = ca.Function(
            "nmpc_gn_stage",
            [x, u, pm, ref, target, weights],
            [
                ca.densify(ca.mtimes(j.T, j) + GN_REGULARISATION * ca.SX.eye(nx + nu)),
                ca.densify(ca.mtimes(j.T, r)),
                f,
                ca.densify(ca.jacobian(f, z)),
                0.5 * ca.sumsqr(r),
            ],
            ["x", "u", "p_model", "ref", "target", "weights"],
            ["H", "g", "F", "dF_dz", "cost"],
        )
        rn = ocp.terminal_residual(x, ref, target, weights)
        jn = ca.jacobian(rn, x)
        terminal = ca.Function(
            "nmpc_gn_terminal",
            [x, ref, target, weights],
            [
                ca.densify(ca.mtimes(jn.T, jn) + GN_REGULARISATION * ca.SX.eye(nx)),
                ca.densify(ca.mtimes(jn.T, rn)),
                0.5 * ca.sumsqr(rn),
            ],
            ["x", "ref", "target", "weights"],
            ["H", "g", "cost"],
        )
        return stage, terminal

    def set_parameters(
        self,
        model_params: np.ndarray,
        target: np.ndarray,
        weights: np.ndarray,
        references: np.ndarray,
    ) -> None:
        """Copy one solve's parameters into the input buffers."""
        self.model[:] = model_params
        self.target[:] = target
        self.weights[:] = weights
        self.refs[:] = references

    def evaluate_at(self, w: np.ndarray) -> None:
        """Evaluate at the decision vector ``w`` (its states and inputs into the buffers)."""
        self.states[:] = self.ocp.states(w)
        self.inputs[:] = self.ocp.inputs(w)
        self.evaluate()

    def evaluate(self) -> None:
        """Fill the outputs from the inputs (class docstring)."""
        self._stage_eval()
        self._terminal_eval()
        np.subtract(self.next_states, self.states[1:], out=self.gaps)
        self.cost = float(self._stage_cost[0] + self._terminal_cost[0])

    def finite(self) -> bool:
        """Whether every output is finite."""
        return bool(
            np.isfinite(self.cost)
            and np.all(np.isfinite(self.hessian))
            and np.all(np.isfinite(self.dynamics_t))
            and np.all(np.isfinite(self.gaps))
            and np.all(np.isfinite(self.gradient))
            and np.all(np.isfinite(self.terminal_hessian))
        )
