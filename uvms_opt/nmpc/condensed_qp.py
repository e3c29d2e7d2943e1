"""The Gauss–Newton QP of one SQP iteration, condensed to the inputs and solved by proxsuite dense.

The multiple-shooting QP in Δz_k = [Δx_k; Δu_k] (:mod:`uvms_opt.nmpc.linearisation`)

    min Σ_k ½ Δz_kᵀ H_k Δz_k + g_kᵀ Δz_k + ½ Δx_Nᵀ H_N Δx_N + g_Nᵀ Δx_N
    s.t. Δx_0 = 0,  Δx_{k+1} = A_k Δx_k + B_k Δu_k + c_k,  lb − w ≤ Δw ≤ ub − w

has Δx_0 = 0 (x_0 = x̂ in the guess and the bounds), so the states are Δx_k = Γ_k Δu + e_k with

    Γ_{k+1} = A_k Γ_k + B_k E_k,  e_{k+1} = A_k e_k + c_k,  Γ_0 = 0, e_0 = 0

(E_k selects Δu_k from Δu = [Δu_0; …; Δu_{N−1}]). With H_k = [Q_k, S_kᵀ; S_k, R_k] and
g_k = [q_k; r_k] the same QP in Δu alone is

    min ½ Δuᵀ H̄ Δu + ḡᵀ Δu   s.t.  lb_u − u ≤ Δu ≤ ub_u − u,  lb_x − x − e ≤ Γ Δu ≤ ub_x − x − e

whose blocks come from one backward sweep, Λ_N = Q_N Γ_N, λ_N = Q_N e_N + q_N and for i < N

    H̄_ij = B_iᵀ Λ_{i+1} E_jᵀ + S_i Γ_i E_jᵀ + [i = j] R_i   (j ≤ i; H̄ symmetric)
    ḡ_i = B_iᵀ λ_{i+1} + S_i e_i + r_i,
    Λ_i = Q_i Γ_i + A_iᵀ Λ_{i+1},  λ_i = Q_i e_i + q_i + A_iᵀ λ_{i+1}.

Every bound of the sparse QP holds at the solution, so both QPs have the same solution: the rows
Γ Δu of the bounded arm joints (the state bounds that bind) are always in the QP; every other
state bound (the thrust states, implied by the command bounds through the lag; the finite
envelopes of :mod:`uvms_opt.nmpc.ocp`) is checked on the solution and, if violated beyond
ROW_TOLERANCE, added and the QP solved again (a constraint-generation loop that ends when none is
violated; the optimum of a relaxation that is feasible for the full QP is its optimum). The
inputs are scaled by their limits (Δu = D y, D = diag(f_max, q̇_max)), which makes
the solver's tolerances dimensionless: proxsuite dense with box constraints, ``eps_abs``
:data:`EPS_ABS`, ``eps_rel`` 0, at most :data:`MAX_ITERATIONS` iterations, one problem object
reused across steps and warm-started from the previous step's primal–dual solution; its
primal/dual infeasibility certificates need EPS_INFEASIBLE (proxsuite's default 1e-4 declared
feasible problems infeasible).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import proxsuite

from uvms_opt.nmpc.linearisation import Linearisation
from uvms_opt.nmpc.ocp import Bounds, TrackingOcp

EPS_ABS = 1e-8
EPS_INFEASIBLE = 1e-12
ROW_TOLERANCE = 1e-6
"""Violation of a state bound left out of the QP that adds it [state units]; the input box holds
to EPS_ABS × f_max = 1e-6 N, and the thrust states follow it through the lag."""
MAX_ITERATIONS = 200
_SOLVED = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED


@dataclasses.dataclass(frozen=True)
class QpStep:
    """A QP's answer.

    Fields: the step ``dw`` (n_w,), ``success``, the solver's ``status`` in words and its
    ``iterations``.
    """

    dw: np.ndarray
    success: bool
    status: str
    iterations: int


class CondensedQp:
    """The condensed QP of a :class:`TrackingOcp` with its proxsuite solver (module docstring).

    Args:
        ocp: The OCP (its horizon and sizes fix the QP's).
    """

    def __init__(self, ocp: TrackingOcp) -> None:
        self.ocp = ocp
        n, nx, nu = ocp.n, ocp.nx, ocp.nu
        self.n_var = n * nu
        self._augmented = np.zeros((n + 1, nx, 1 + self.n_var))  # [e_k, Γ_k]; e_0 = 0, Γ_0 = 0
        self._hessian = np.zeros((self.n_var, self.n_var))
        self._gradient = np.zeros(self.n_var)
        scale = np.concatenate([ocp.thrust_scale_n, ocp.arm_scale_rad_s])
        self._scale = np.tile(scale, n)
        self._scale_outer = np.outer(self._scale, self._scale)
        self._scaled_hessian = np.zeros((self.n_var, self.n_var))  # D H̄ D
        kept = np.zeros((n, nx), dtype=bool)
        kept[:, 12:16] = ocp.model.uvms.arm_bounded
        self._kept = kept.ravel()
        self._qp: proxsuite.proxqp.dense.QP | None = None
        self.lazy_rows_added = 0

    def reset(self) -> None:
        """Forget the previous step's solution (the next QP starts cold)."""
        self._qp = None

    def _new_qp(self, n_rows: int) -> proxsuite.proxqp.dense.QP:
        qp = proxsuite.proxqp.dense.QP(self.n_var, 0, n_rows, True)
        settings = qp.settings
        settings.eps_abs, settings.eps_rel = EPS_ABS, 0.0
        settings.eps_primal_inf = settings.eps_dual_inf = EPS_INFEASIBLE
        settings.max_iter, settings.verbose = MAX_ITERATIONS, False
        settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        return qp

    def condense(self, lin: Linearisation) -> None:
        """Γ, e, H̄ and ḡ of the linearisation (module docstring), in input units.

        e_k rides along as column 0 of [e_k, Γ_k] (and λ_i of [λ_i, Λ_i]), so every recursion
        step is one matrix product; the backward sweep takes [A_iᵀ; B_iᵀ] [λ, Λ]_{i+1} and
        [Q_i; S_i] [e_i, Γ_i] as one product each.
        """
        ocp = self.ocp
        n, nx, nu = ocp.n, ocp.nx, ocp.nu
        dynamics_t, hessian = lin.dynamics_t, lin.hessian  # [A_kᵀ; B_kᵀ], [Q_k, S_kᵀ; S_k, R_k]
        gq, gr = lin.gradient[:, :nx], lin.gradient[:, nx:]
        aug, h, g = self._augmented, self._hessian, self._gradient
        for k in range(n):
            c = 1 + k * nu
            np.matmul(dynamics_t[k, :nx].T, aug[k, :, :c], out=aug[k + 1, :, :c])
            aug[k + 1, :, 0] += lin.gaps[k]
            aug[k + 1, :, c : c + nu] = dynamics_t[k, nx:].T
        lam = lin.terminal_hessian @ aug[n]
        lam[:, 0] += lin.terminal_gradient
        for i in range(n - 1, -1, -1):
            m, c = i * nu, (i + 1) * nu
            swept = dynamics_t[i] @ lam[:, : 1 + c]  # [A_iᵀ λ, A_iᵀ Λ; B_iᵀ λ, B_iᵀ Λ]
            row = swept[nx:]
            if i:
                coupled = hessian[i, :, :nx] @ aug[i, :, : 1 + m]  # [Q_i; S_i] [e_i, Γ_i]
                row[:, : 1 + m] += coupled[nx:]
                lam = coupled[:nx] + swept[:nx, : 1 + m]
                lam[:, 0] += gq[i]
            g[m:c] = row[:, 0] + gr[i]
            h[m:c, :m] = row[:, 1 : 1 + m]
            h[:m, m:c] = row[:, 1 : 1 + m].T
            diagonal = row[:, 1 + m :] + hessian[i, nx:, nx:]
            h[m:c, m:c] = 0.5 * (diagonal + diagonal.T)

    def solve(self, lin: Linearisation, w: np.ndarray, bounds: Bounds) -> QpStep:
        """The step Δw (n_w,) of the QP at the guess ``w`` within ``bounds`` (module docstring)."""
        ocp = self.ocp
        n, nu = ocp.n, ocp.nu
        self.condense(lin)
        scale = self._scale
        hessian = np.multiply(self._hessian, self._scale_outer, out=self._scaled_hessian)
        gradient = self._gradient * scale
        states = ocp.states(w)[1:]
        lo_x = (ocp.states(bounds.lower)[1:] - states).ravel()
        hi_x = (ocp.states(bounds.upper)[1:] - states).ravel()
        inputs = ocp.inputs(w)
        lo_box = (ocp.inputs(bounds.lower) - inputs).ravel() / scale
        hi_box = (ocp.inputs(bounds.upper) - inputs).ravel() / scale
        augmented = self._augmented[1:].reshape(n * ocp.nx, 1 + self.n_var)  # [e, Γ] rows
        rows = self._kept
        iterations = 0
        while True:
            selected = augmented[rows]
            c = selected[:, 1:] * scale
            lo, hi = lo_x[rows] - selected[:, 0], hi_x[rows] - selected[:, 0]
            if rows is self._kept and self._qp is not None:
                qp = self._qp
                qp.update(H=hessian, g=gradient, C=c, l=lo, u=hi, l_box=lo_box, u_box=hi_box)
            else:
                qp = self._new_qp(int(np.count_nonzero(rows)))
                qp.init(hessian, gradient, None, None, c, lo, hi, lo_box, hi_box)
                if rows is self._kept:
                    self._qp = qp
            qp.solve()
            info = qp.results.info
            iterations += int(info.iter)
            du = qp.results.x * scale
            if info.status != _SOLVED or not np.all(np.isfinite(du)):
                if rows is self._kept:
                    self._qp = None  # no warm start from a failed solve
                return QpStep(np.zeros(ocp.n_w), False, info.status.name, iterations)
            dx = augmented @ np.concatenate([[1.0], du])
            violated = (dx < lo_x - ROW_TOLERANCE) | (dx > hi_x + ROW_TOLERANCE)
            if not np.any(violated & ~rows):
                break
            rows = rows | violated
            self.lazy_rows_added += int(np.count_nonzero(violated))
        dx_all = np.vstack([np.zeros(ocp.nx), dx.reshape(n, -1)])
        return QpStep(ocp.pack(dx_all, du.reshape(n, nu)), True, info.status.name, iterations)
