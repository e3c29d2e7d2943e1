"""Euler-angle kinematics used by the angle tasks and the references.

* Vehicle attitude, roll–pitch–yaw R = Rz(ψ) Ry(θ) Rx(φ) (:mod:`robot_model.conventions`), with the
  body angular velocity ω_b:  [φ̇, θ̇, ψ̇] = E(φ, θ) ω_b  and  [φ̈, θ̈, ψ̈] = E ω̇_b + Ė ω_b.
* Tool angles of the thesis DOFs, R = G Rz(roll) Ry(pitch) Rx(yaw) (:mod:`robot_model.task_frames`),
  with the angular velocity in G's parent frame
  ω = G [e_z ṙ + Rz e_y ṗ + Rz Ry e_x ẏ] and its derivative (:func:`tool_motion`).

Scalar trigonometry uses :mod:`math` (these run every control step).
"""

from __future__ import annotations

import math

import numpy as np

from robot_model.task_frames import TargetFrame


def rpy_of(rotation: np.ndarray) -> tuple[float, float, float]:
    """(roll, pitch, yaw) of R = Rz(yaw) Ry(pitch) Rx(roll), as ``matrix_to_rpy``."""
    pitch = math.asin(min(1.0, max(-1.0, -float(rotation[2, 0]))))
    roll = math.atan2(float(rotation[2, 1]), float(rotation[2, 2]))
    yaw = math.atan2(float(rotation[1, 0]), float(rotation[0, 0]))
    return roll, pitch, yaw


def euler_rate_matrix(roll: float, pitch: float) -> np.ndarray:
    """E (3, 3) with [φ̇, θ̇, ψ̇] = E ω_body (singular at θ = ±π/2)."""
    sr, cr = math.sin(roll), math.cos(roll)
    cp, tp = math.cos(pitch), math.tan(pitch)
    return np.array([[1.0, sr * tp, cr * tp], [0.0, cr, -sr], [0.0, sr / cp, cr / cp]])


def euler_rate_matrix_dot(roll: float, pitch: float, omega_body: np.ndarray) -> np.ndarray:
    """Ė (3, 3), the time derivative of :func:`euler_rate_matrix` along ω_body."""
    sr, cr = math.sin(roll), math.cos(roll)
    sp, cp = math.sin(pitch), math.cos(pitch)
    tp = sp / cp
    w1, w2, w3 = float(omega_body[0]), float(omega_body[1]), float(omega_body[2])
    droll = w1 + sr * tp * w2 + cr * tp * w3
    dpitch = cr * w2 - sr * w3
    c2 = cp * cp
    return np.array(
        [
            [0.0, cr * tp * droll + sr * dpitch / c2, -sr * tp * droll + cr * dpitch / c2],
            [0.0, -sr * droll, -cr * droll],
            [
                0.0,
                cr * droll / cp + sr * sp * dpitch / c2,
                -sr * droll / cp + cr * sp * dpitch / c2,
            ],
        ]
    )


def tool_motion(
    angles: np.ndarray, rates: np.ndarray, accelerations: np.ndarray, target: TargetFrame
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(R, ω, ω̇) of the tool angles in the target frame.

    R = G Rz(r) Ry(p) Rx(y);  ω = G [e_z ṙ + a_y ṗ + a_x ẏ];
    ω̇ = G [e_z r̈ + a_y p̈ + a_x ÿ + ṙ e_z × a_y ṗ + ω_zy × a_x ẏ], with a_y = Rz e_y,
    a_x = Rz Ry e_x and ω_zy = e_z ṙ + a_y ṗ (the angular velocity of Rz Ry). Written out in
    scalars (Rz Ry = [a_x, a_y, a_z] column-wise, e_z × a_y = −Rz e_x), then one product with G.
    """
    z, y, x = np.asarray(angles, dtype=float).tolist()
    dz, dy, dx = np.asarray(rates, dtype=float).tolist()
    az, ay, ax = np.asarray(accelerations, dtype=float).tolist()
    cz, sz, cy, sy = math.cos(z), math.sin(z), math.cos(y), math.sin(y)
    cx, sx = math.cos(x), math.sin(x)
    a_x = (cz * cy, sz * cy, -sy)
    a_y = (-sz, cz, 0.0)
    a_z = (cz * sy, sz * sy, cy)
    w_zy = (-sz * dy, cz * dy, dz)
    w_cross = (
        w_zy[1] * a_x[2] - w_zy[2] * a_x[1],
        w_zy[2] * a_x[0] - w_zy[0] * a_x[2],
        w_zy[0] * a_x[1] - w_zy[1] * a_x[0],
    )
    e_z_cross = (-cz, -sz, 0.0)
    e_z = (0.0, 0.0, 1.0)
    local = np.array(
        [
            [
                a_x[i],
                cx * a_y[i] + sx * a_z[i],
                cx * a_z[i] - sx * a_y[i],
                e_z[i] * dz + a_y[i] * dy + a_x[i] * dx,
                e_z[i] * az + a_y[i] * ay + a_x[i] * ax + e_z_cross[i] * dz * dy + w_cross[i] * dx,
            ]
            for i in range(3)
        ]
    )
    out = target.grasp_rotation_in_target @ local  # [R | ω | ω̇]
    return out[:, :3], out[:, 3], out[:, 4]


def tool_angular_velocity(angles: np.ndarray, rates: np.ndarray, target: TargetFrame) -> np.ndarray:
    """ω (3,) in the target frame of the tool angles (roll, pitch, yaw) moving at ``rates``."""
    return tool_motion(angles, rates, np.zeros(3), target)[1]


def tool_angular_acceleration(
    angles: np.ndarray, rates: np.ndarray, accelerations: np.ndarray, target: TargetFrame
) -> np.ndarray:
    """ω̇ (3,) in the target frame (see :func:`tool_motion`)."""
    return tool_motion(angles, rates, accelerations, target)[2]
