"""Fossen-form hydrodynamics of the vehicle, on the velocity relative to the water.

Body-frame equations (Fossen 2011), ν = [v; ω] the vehicle's velocity in the body frame (Pinocchio's
free-flyer velocity), ν_c the current's velocity in the body frame, ν_r = ν − ν_c:

    M_RB ν̇ + C_RB(ν) ν + M_A ν̇_r + C_A(ν_r) ν_r + D(ν_r) ν_r + g(η) = τ

with M_A = diag(X_u̇, Y_v̇, Z_ẇ, K_ṗ, M_q̇, N_ṙ) (positive entries as in the description),
D(ν_r) = diag(linear) + diag(quadratic) |ν_r|, and the added-mass Coriolis–centripetal term

    C_A(ν_r) ν_r = [ ω × (A_v v_r) ;  v_r × (A_v v_r) + ω × (A_ω ω) ]

(A_v, A_ω the translational and rotational diagonal blocks of M_A). The rigid-body terms and the
restoring forces g(η) of vehicle and arm come from Pinocchio (:class:`UvmsModel`); this module owns
the fluid terms. A uniform current is irrotational, so only the linear part of ν_c is non-zero.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from robot_model.description import VehicleParams
from robot_model.errors import RobotModelError


def _vec6(values: object, name: str) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.shape != (6,):
        raise RobotModelError(f"{name}: expected shape (6,), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise RobotModelError(f"{name}: non-finite value in {arr}")
    return arr


@dataclasses.dataclass(frozen=True)
class AddedMassSplit:
    """How the plant realises M_A in MuJoCo: exactly where it can, explicitly for the rest.

    An isotropic translational part and the rotational part act as rigid inertia of a weightless
    body at the vehicle origin (exact: a rigid mass reproduces the isotropic added-mass forces
    including their Coriolis terms); the anisotropic translational remainder is applied as a force
    from the measured acceleration. The isotropic part is the mid-range of the translational added
    masses, which keeps the explicit remainder below a third of the total inertia on every axis.

    A rigid body's principal inertias obey the triangle inequality (J_a + J_b ≥ J_c, which
    MuJoCo enforces), a diagonal added inertia need not: where the largest rotational term
    exceeds the sum of the other two (a per-axis mismatch draw can do that), the body carries
    that sum and the excess is applied explicitly like the translational remainder
    (``rotational_remainder_kgm2``, zero for the nominal GIRONA 500).
    """

    isotropic_kg: float
    remainder_kg: np.ndarray  # (3,)
    rotational_kgm2: np.ndarray  # (3,) on the weightless body
    rotational_remainder_kgm2: np.ndarray  # (3,) applied explicitly


def split_added_mass(added_mass: np.ndarray) -> AddedMassSplit:
    """Split diag(M_A) into the isotropic, remainder and rotational parts (see AddedMassSplit)."""
    a = _vec6(added_mass, "added_mass")
    iso = 0.5 * (a[:3].max() + a[:3].min())
    rotational = a[3:].copy()
    k = int(np.argmax(rotational))
    i, j = (m for m in range(3) if m != k)
    others = float(rotational[i] + rotational[j])  # A + B as MuJoCo checks it, bit for bit
    excess = np.zeros(3)
    if rotational[k] > others:
        excess[k] = rotational[k] - others
        rotational[k] = others
    return AddedMassSplit(iso, a[:3] - iso, rotational, excess)


class VehicleHydrodynamics:
    """The fluid terms of the vehicle's equations of motion.

    Args:
        params: Vehicle parameters (positive coefficients).
    """

    def __init__(self, params: VehicleParams) -> None:
        self.params = params
        self.added_mass_diag = _vec6(params.added_mass, "vehicle.added_mass")
        self.linear_damping = _vec6(params.linear_damping, "vehicle.linear_damping")
        self.quadratic_damping = _vec6(params.quadratic_damping, "vehicle.quadratic_damping")

    @property
    def added_mass_matrix(self) -> np.ndarray:
        """M_A (6, 6), symmetric positive definite when every coefficient is positive."""
        return np.diag(self.added_mass_diag)

    def damping_matrix(self, nu_r: np.ndarray) -> np.ndarray:
        """D(ν_r) = diag(linear) + diag(quadratic) |ν_r| (6, 6)."""
        nu_r = _vec6(nu_r, "nu_r")
        return np.diag(self.linear_damping + self.quadratic_damping * np.abs(nu_r))

    def damping_force(self, nu_r: np.ndarray) -> np.ndarray:
        """D(ν_r) ν_r (6,), the damping term on the left-hand side (ν_rᵀ D ν_r ≥ 0)."""
        nu_r = _vec6(nu_r, "nu_r")
        return (self.linear_damping + self.quadratic_damping * np.abs(nu_r)) * nu_r

    def added_mass_coriolis(self, nu_r: np.ndarray) -> np.ndarray:
        """C_A(ν_r) ν_r (6,) for diagonal M_A (left-hand side)."""
        nu_r = _vec6(nu_r, "nu_r")
        v, w = nu_r[:3], nu_r[3:]
        pv = self.added_mass_diag[:3] * v
        pw = self.added_mass_diag[3:] * w
        return np.concatenate([np.cross(w, pv), np.cross(v, pv) + np.cross(w, pw)])

    def added_mass_coriolis_matrix(self, nu_r: np.ndarray) -> np.ndarray:
        """Skew-symmetric C_A(ν_r) (6, 6) with C_A(ν_r) ν_r = :meth:`added_mass_coriolis`."""
        nu_r = _vec6(nu_r, "nu_r")
        pv = _skew(self.added_mass_diag[:3] * nu_r[:3])
        pw = _skew(self.added_mass_diag[3:] * nu_r[3:])
        c = np.zeros((6, 6))
        c[:3, 3:] = -pv
        c[3:, :3] = -pv
        c[3:, 3:] = -pw
        return c

    def fluid_force(self, nu: np.ndarray, current_body: np.ndarray) -> np.ndarray:
        """Velocity-dependent fluid terms C_A(ν_r) ν_r + D(ν_r) ν_r (left-hand side) (6,).

        The added-mass inertia term M_A ν̇_r is not included: it belongs to the mass matrix.

        Args:
            nu: Vehicle velocity ν in the body frame (6,).
            current_body: Linear current velocity in the body frame (3,).
        """
        nu_r = relative_velocity(nu, current_body)
        return self.added_mass_coriolis(nu_r) + self.damping_force(nu_r)


def relative_velocity(nu: np.ndarray, current_body: np.ndarray) -> np.ndarray:
    """ν_r = ν − [ν_c; 0] for an irrotational current given in the body frame."""
    nu = _vec6(nu, "nu")
    c = np.asarray(current_body, dtype=float)
    if c.shape != (3,) or not np.all(np.isfinite(c)):
        raise RobotModelError(f"current_body: expected finite shape (3,), got {c!r}")
    out = nu.copy()
    out[:3] -= c
    return out


def _skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
