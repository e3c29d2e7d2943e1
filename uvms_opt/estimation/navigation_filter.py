"""The onboard navigation filter: EKF-SLAM with the sub-sea panel as landmark (thesis 4.3.5).

State (eq 4.1), world frame z up with 0 at the surface, body frame FLU::

    x = [p_world (3) [m], v_body (3) [m/s], l_world (3) [m], δθ_panel (3) [rad]]

the last six once the panel has been seen. The panel orientation is kept as a rotation matrix
R̂_wp beside the state, and the state holds its error δθ, a rotation vector in the panel frame
(R_wp = R̂_wp exp([δθ]×)), folded into R̂_wp (and reset to zero, with the reset Jacobian
I − ½[δθ]×) before each panel update and in :meth:`NavigationFilter.estimate`; between
panel updates the other updates only add small corrections to it. The thesis uses roll-pitch-yaw
[lφ lθ lψ]; its singularity (pitch ±π/2) is where the panel's x axis is vertical: a vertical
panel (x horizontal, y up, z the horizontal normal) sits at pitch 0, roll π/2, so RPY would work
there, but the error state has no singularity for any panel (tilted ones too), its innovation
log(R̂ᵀ R_meas) is always wrapped to |·| ≤ π, and the Jacobians stay the identity (no Euler-rate
matrices).

Models (eqs 4.2-4.15), attitude R = R_wb from the AHRS (not estimated, 4.3.5):

* prediction over Δt, constant velocity (4.3) with body acceleration noise n, plus an optional
  known body acceleration a held from one prediction to the next (zero in the thesis; the
  thrust's, :mod:`.thrust_acceleration`, when the caller gives it)::

      p ← p + R (v Δt + (a + n) Δt²/2),   v ← v + (a + n) Δt,   l, R̂_wp static;
      P ← A P Aᵀ + W Q Wᵀ  (4.5),   A = [[I, R Δt], [0, I]],  W = [R Δt²/2; I Δt],
      Q = diag(σ_a²) / Δt  (4.4; σ_a a noise density, so the rate of prediction does not matter);

* position (4.10-4.11): USBL z = p (H = [I 0 0]), GPS at the surface (x, y), pressure depth
  z = −depth (the z row of H alone);
* velocity (4.12-4.13): DVL bottom-track z = v_body, H = [0 I 0];
* landmark (4.14-4.15): z = [R_wbᵀ (l − p), R_wp], H = [[−R_wbᵀ, 0, R_wbᵀ, 0], [0, 0, 0, I]],
  the orientation innovation log(R̂_wpᵀ R_meas) (:mod:`.landmark_measurement` builds z and its
  covariance from a camera detection). The first detection enters the state by compounding,
  l = p + R_wb L, with the covariance of that composition (4.3.5).

Every update (eqs 4.7-4.9) is gated: the NIS νᵀ S⁻¹ ν, S = H P Hᵀ + R, is compared with the χ²
quantile of ``gate_probability`` (default 0.999: 10.83 for 1 DOF, 13.82 for 2, 16.27 for 3,
22.46 for 6); the covariance update is Joseph's, P = (I − KH) P (I − KH)ᵀ + K R Kᵀ
(symmetric to rounding, as the prediction; the estimate reports ½ (P + Pᵀ)). A panel
re-detected after a long occlusion is judged against the predicted S, which has grown with the
dead-reckoning covariance, so a correct re-detection passes and the panel estimate jumps (thesis
5.7). If ``landmark_reinit_after`` consecutive detections are gated out but agree with each
other (χ² gate on their differences), the panel has moved: it is dropped and entered again from
the latest detection.

Delayed measurements (a USBL fix ~1 s late): every event (prediction with its attitude,
measurement) is kept for ``history_s`` with the state after it. A measurement whose time of
validity is in the past rolls the filter back to the last state at or before that time,
predicts to it with the attitude of that state (as a measurement on time would), applies it and
re-applies every later event, so the result is the filter that had received it on time (tested
to 1e-12). Gate decisions of the re-applied events are taken again; a measurement older than the
history is refused (``TOO_OLD``).

Noise defaults (1σ; sources and reasoning in :class:`~uvms_opt.estimation.noise.NavigationNoise`,
"estimate:" where no datasheet fits exactly):

* acceleration noise density σ_a 0.3 m/s²/√Hz per body axis (estimate; the thesis tunes Q
  empirically; :class:`~uvms_opt.estimation.noise.NavigationNoise` gives the reasoning);
* DVL 5 mm/s + 0.4 % of speed per axis (estimate from RDI Explorer / Nortek DVL1000-class
  figures, 0.3-0.5 % ± 1-2 mm/s long-term, a single ping noisier);
* depth 2 cm (estimate: 0.01 % FS pressure sensor on 300 m);
* USBL 0.2 m per axis, fixes at 1 Hz about 1 s late (estimate: 0.1-0.3 m at ~10 m range);
* AHRS roll/pitch 0.3°, yaw 1.0° (Xsens MTi-300 datasheet-class MEMS AHRS, dynamic, typical);
* initial velocity 0.3 m/s (estimate; the thesis starts at zero velocity).

The AHRS
error enters the landmark update (its effect on h(x) through R_wbᵀ) but not the prediction,
where it moves p by δa × R v Δt per step (< 0.1 mm per step at 0.5 m/s and 100 Hz); an AHRS
heading bias makes dead reckoning drift in proportion to the distance travelled, which the USBL
and panel updates bound. Sensors are referred to the vehicle origin (no lever arms: the
description has no DVL, USBL or depth-sensor placement).
"""

from __future__ import annotations

import collections
import math
from typing import NamedTuple

import numpy as np
from scipy.linalg import lapack
from scipy.special import chdtri

from uvms_opt.estimation import _checks
from uvms_opt.estimation.errors import NavigationError
from uvms_opt.estimation.landmark_measurement import LandmarkMeasurement, compose
from uvms_opt.estimation.noise import NavigationNoise
from uvms_opt.estimation.results import NavigationEstimate, UpdateResult, UpdateStatus
from uvms_opt.estimation.rotations import exp_so3, log_so3, skew

VEHICLE_DIM = 6
"""[p_world, v_body]."""
LANDMARK_DIM = 6
"""[l_world, δθ_panel]."""
RESET_JACOBIAN_MIN_RAD = 1e-4
"""Below this orientation correction the error-state reset Jacobian I − ½[δθ]× is taken as I
(it differs from I by < 5e-5)."""

_I3 = np.eye(3)
_ZERO3 = np.zeros(3)
_ZERO3.flags.writeable = False
_ONES = {n * n: np.ones(n * n) for n in (VEHICLE_DIM, VEHICLE_DIM + LANDMARK_DIM)}
_NAN = float("nan")


class _Snapshot(NamedTuple):
    """Filter state after an event. Arrays are never modified in place, so no copies."""

    t_s: float
    x: np.ndarray
    p: np.ndarray
    rotation_panel_to_world: np.ndarray | None
    rotation_body_to_world: np.ndarray
    attitude_quat_xyzw: np.ndarray
    rejected: tuple[tuple[np.ndarray, np.ndarray, np.ndarray], ...]
    acceleration_body_m_s2: np.ndarray = _ZERO3
    """The known acceleration input held from this state on (:meth:`NavigationFilter.predict`)."""


class _Propagate(NamedTuple):
    t_s: float
    rotation_body_to_world: np.ndarray
    attitude_quat_xyzw: np.ndarray
    acceleration_body_m_s2: np.ndarray | None = None
    """The input to hold after this step (None: keep the one held)."""


class _Initialise(NamedTuple):
    t_s: float


class _DropLandmark(NamedTuple):
    t_s: float


class _Position(NamedTuple):
    t_s: float
    z: np.ndarray
    covariance: np.ndarray
    rows: tuple[int, ...]


class _Velocity(NamedTuple):
    t_s: float
    z: np.ndarray
    covariance: np.ndarray


class _Landmark(NamedTuple):
    t_s: float
    measurement: LandmarkMeasurement
    rotation_body_to_world: np.ndarray


class _Outcome(NamedTuple):
    status: UpdateStatus
    nis: float
    innovation: np.ndarray
    dof: int


_Event = _Propagate | _Initialise | _DropLandmark | _Position | _Velocity | _Landmark


class NavigationFilter:
    """EKF-SLAM of the vehicle position and velocity and the panel pose (module docstring).

    Args:
        noise: Sensor and motion-model noise (defaults with sources in ``NavigationNoise``).
        transform_camera_to_body: Pose of the camera's optical frame in the body frame (4, 4)
            [m], used by :meth:`update_panel_detection`; see :meth:`from_description`.
        gate_probability: χ² probability of the Mahalanobis gate, in (0, 1).
        history_s: How far back a delayed measurement may be applied exactly [s].
        landmark_reinit_after: Consecutive, mutually consistent gated detections after which
            the panel is taken to have moved and is re-initialised (≥ 2).
    """

    def __init__(
        self,
        noise: NavigationNoise | None = None,
        transform_camera_to_body: np.ndarray | None = None,
        gate_probability: float = 0.999,
        history_s: float = 3.0,
        landmark_reinit_after: int = 5,
    ) -> None:
        self.noise = NavigationNoise() if noise is None else noise
        if not isinstance(self.noise, NavigationNoise):
            raise NavigationError(f"noise: expected a NavigationNoise, got {type(noise).__name__}")
        self.transform_camera_to_body = (
            None
            if transform_camera_to_body is None
            else _checks.transform("transform_camera_to_body", transform_camera_to_body)
        )
        p_gate = _checks.scalar("gate_probability", gate_probability)
        if not 0.0 < p_gate < 1.0:
            raise NavigationError(f"gate_probability must be in (0, 1), got {gate_probability}")
        self.gate_probability = p_gate
        self.history_s = _checks.scalar("history_s", history_s)
        if self.history_s < 0.0:
            raise NavigationError(f"history_s must be ≥ 0, got {history_s}")
        if int(landmark_reinit_after) != landmark_reinit_after or landmark_reinit_after < 2:
            raise NavigationError(
                f"landmark_reinit_after must be an integer ≥ 2, got {landmark_reinit_after}"
            )
        self.landmark_reinit_after = int(landmark_reinit_after)
        self._gates = {dof: float(chdtri(dof, 1.0 - p_gate)) for dof in range(1, 7)}
        self._accel_var = np.square(np.asarray(self.noise.acceleration_noise_m_s2_sqrt_hz))
        self._usbl_cov = np.diag(np.square(self.noise.usbl_std_m))
        self._depth_cov = np.array([[self.noise.depth_std_m**2]])
        full = VEHICLE_DIM + LANDMARK_DIM
        dims = (VEHICLE_DIM, full)
        self._g = {n: np.hstack([np.eye(n), np.eye(n, 3, -3)]) for n in dims}
        self._m = {n: np.zeros((n + 3, n + 3)) for n in dims}
        self._q_diag = {n: (np.arange(n, n + 3), np.arange(n, n + 3)) for n in dims}
        self._q_dt = dict.fromkeys(dims, _NAN)
        self._h_landmark = np.zeros((6, full))
        self._h_landmark[3:, 9:] = _I3
        self._eye = {n: np.eye(n) for n in dims}
        self._h_rows = {
            (rows, n): np.eye(n)[list(rows)]
            for rows in ((0, 1, 2), (0, 1), (2,), (3, 4, 5))
            for n in dims
        }
        self._state: _Snapshot | None = None
        self._history: collections.deque[tuple[_Event, _Snapshot]] = collections.deque()

    @classmethod
    def from_description(cls, description: object = None, **kwargs: object) -> NavigationFilter:
        """A filter with the camera placement of a robot description (default: GIRONA 500).

        Args:
            description: A ``robot_model.description.UvmsDescription`` (None: the default one).
            **kwargs: The other constructor arguments.
        """
        from robot_model.description import default_description
        from robot_model.pinocchio_model import camera_placement

        desc = default_description() if description is None else description
        return cls(transform_camera_to_body=camera_placement(desc).homogeneous, **kwargs)

    # ---------------------------------------------------------------- life cycle

    def gate(self, dof: int) -> float:
        """χ² threshold of the NIS for a measurement of ``dof`` components (1 to 6)."""
        if dof not in self._gates:
            raise NavigationError(f"gate: dof must be 1 to 6, got {dof!r}")
        return self._gates[dof]

    @property
    def initialised(self) -> bool:
        """Whether :meth:`initialise` has been called (and no :meth:`reset` since)."""
        return self._state is not None

    @property
    def t_s(self) -> float:
        """Time of the current estimate [s]."""
        return self._require_state().t_s

    @property
    def velocity_body_m_s(self) -> np.ndarray:
        """The current body-frame velocity estimate (3,) [m/s] (a copy; no covariance work)."""
        return self._require_state().x[3:6].copy()

    def initialise(
        self,
        t_s: float,
        position_world_m: np.ndarray,
        position_covariance_m2: np.ndarray,
        attitude_quat_xyzw: np.ndarray,
    ) -> None:
        """Start the filter from a position fix, velocity zero, no landmark (thesis 4.3.5).

        Args:
            t_s: Time of the fix [s].
            position_world_m: From the USBL, or GPS (x, y) and depth (z = −depth) (3,) [m].
            position_covariance_m2: Its covariance (3, 3) [m²].
            attitude_quat_xyzw: AHRS attitude at ``t_s``, unit quaternion (x, y, z, w).
        """
        t = _checks.scalar("t_s", t_s)
        p0 = _checks.vector("position_world_m", position_world_m, 3)
        cov = _checks.covariance("position_covariance_m2", position_covariance_m2, 3)
        r, q = _checks.rotation("attitude_quat_xyzw", attitude_quat_xyzw)
        p = np.zeros((VEHICLE_DIM, VEHICLE_DIM))
        p[:3, :3] = cov
        p[3:, 3:] = self.noise.initial_velocity_std_m_s**2 * _I3
        self._state = _Snapshot(t, np.concatenate([p0, np.zeros(3)]), p, None, r, q, ())
        self._history.clear()
        self._history.append((_Initialise(t), self._state))

    def reset(self) -> None:
        """Forget everything: the filter waits for :meth:`initialise` again."""
        self._state = None
        self._history.clear()

    def reset_landmark(self) -> None:
        """Drop the panel from the state (it moved); the next detection adds it again."""
        s = self._require_state()
        self._commit_event(_DropLandmark(s.t_s), _without_landmark(s))

    # ---------------------------------------------------------------- prediction

    def predict(
        self,
        t_s: float,
        attitude_quat_xyzw: np.ndarray,
        acceleration_body_m_s2: np.ndarray | None = None,
    ) -> None:
        """Advance to ``t_s`` with the AHRS attitude at ``t_s`` (eqs 4.3-4.5).

        Args:
            t_s: New time, not before :attr:`t_s` [s].
            attitude_quat_xyzw: AHRS attitude, unit quaternion (x, y, z, w).
            acceleration_body_m_s2: A known body-frame acceleration (3,) [m/s²] to hold from
                ``t_s`` until the next prediction (the module docstring; e.g. from the thrust,
                :mod:`uvms_opt.estimation.thrust_acceleration`); ``None`` keeps the one held
                (zero unless given).

        Raises:
            NavigationError: Bad input, time going backwards, or a prediction that overflows
                (the state is then left as it was).
        """
        s = self._require_state()
        t = _checks.scalar("t_s", t_s)
        if t < s.t_s:
            raise NavigationError(
                f"predict: t_s {t!r} is before the filter time {s.t_s!r} (predictions must not "
                "go back; a measurement stamped later than the last prediction advances the "
                "filter)"
            )
        accel = (
            None
            if acceleration_body_m_s2 is None
            else _checks.vector("acceleration_body_m_s2", acceleration_body_m_s2, 3)
        )
        rot = _checks.rotation("attitude_quat_xyzw", attitude_quat_xyzw)
        event = _Propagate(t, *rot, accel)
        new = self._propagate(s, event)
        if new is None:
            raise NavigationError(
                f"predict: the prediction over {t - s.t_s!r} s overflowed; state left at "
                f"t = {s.t_s!r}"
            )
        self._commit_event(event, new)

    def _propagate(self, s: _Snapshot, e: _Propagate) -> _Snapshot | None:
        """Eqs 4.3-4.5 as one product: P ← [A W'] diag(P, Q') [A W']ᵀ, x ← A x (+ the input).

        W' = W/Δt = [R Δt/2; I; 0] and Q' = Δt² Q = diag(σ_a²) Δt, so W' Q' W'ᵀ = W Q Wᵀ.
        Like the Joseph update, it is symmetric to rounding (|P − Pᵀ| ~ 1e-19 |P| after 1e5
        steps, measured); :meth:`estimate` returns ½ (P + Pᵀ). The held acceleration input a
        adds p += R a Δt²/2, v += a Δt (it is known: P is unchanged by it).
        """
        dt = e.t_s - s.t_s
        r = e.rotation_body_to_world
        accel = (
            s.acceleration_body_m_s2
            if e.acceleration_body_m_s2 is None
            else e.acceleration_body_m_s2
        )
        if dt == 0.0:
            return s._replace(
                rotation_body_to_world=r,
                attitude_quat_xyzw=e.attitude_quat_xyzw,
                acceleration_body_m_s2=accel,
            )
        n = s.x.size
        g, m = self._g[n], self._m[n]  # scratch [A W'] (n, n + 3) and diag(P, Q') (n + 3, n + 3)
        g[:3, 3:6] = r * dt
        g[:3, n:] = r * (0.5 * dt)
        m[:n, :n] = s.p
        if dt != self._q_dt[n]:
            m[self._q_diag[n]] = self._accel_var * dt
            self._q_dt[n] = dt
        x = g[:, :n].dot(s.x)
        a = s.acceleration_body_m_s2
        if a is not _ZERO3:
            x[:3] += r.dot(a) * (0.5 * dt * dt)
            x[3:6] += a * dt
        p = g.dot(m).dot(g.T)
        if not _finite(x, p):
            return None
        return _Snapshot(
            e.t_s, x, p, s.rotation_panel_to_world, r, e.attitude_quat_xyzw, s.rejected, accel
        )

    # ---------------------------------------------------------------- updates

    def update_position(
        self, t_s: float, position_world_m: np.ndarray, covariance_m2: np.ndarray | None = None
    ) -> UpdateResult:
        """USBL fix (x, y, z), or GPS at the surface (x, y) (eqs 4.10-4.11).

        Args:
            t_s: Time of validity of the fix (may be up to ``history_s`` in the past) [s].
            position_world_m: (3,) or (2,) [m].
            covariance_m2: Its covariance [m²] (default: ``noise.usbl_std_m``).
        """
        z = np.asarray(position_world_m, dtype=float)
        if z.shape not in ((2,), (3,)):
            raise NavigationError(f"position_world_m: expected shape (3,) or (2,), got {z.shape}")
        m = z.size
        z = _checks.vector("position_world_m", z, m)
        if covariance_m2 is None:
            cov = self._usbl_cov[:m, :m]
        else:
            cov = _checks.covariance("covariance_m2", covariance_m2, m)
        return self._submit(_Position(_checks.scalar("t_s", t_s), z, cov, tuple(range(m))))

    def update_depth(self, t_s: float, depth_m: float, std_m: float | None = None) -> UpdateResult:
        """Pressure depth, z = −depth (eq 4.10 with only the z row of H).

        Args:
            t_s: Time of validity [s].
            depth_m: Depth below the surface, ≥ 0 when submerged [m].
            std_m: Its 1σ [m] (default: ``noise.depth_std_m``).
        """
        d = _checks.scalar("depth_m", depth_m)
        if std_m is None:
            cov = self._depth_cov
        else:
            std = _checks.scalar("std_m", std_m)
            if std <= 0.0:
                raise NavigationError(f"std_m must be positive, got {std_m}")
            cov = np.array([[std * std]])
        return self._submit(_Position(_checks.scalar("t_s", t_s), np.array([-d]), cov, (2,)))

    def update_velocity(
        self, t_s: float, velocity_body_m_s: np.ndarray, covariance: np.ndarray | None = None
    ) -> UpdateResult:
        """DVL bottom-track velocity in the body frame (eqs 4.12-4.13).

        Args:
            t_s: Time of validity [s].
            velocity_body_m_s: (3,) [m/s].
            covariance: (3, 3) [m²/s²] (default: ``noise.dvl_std_m_s`` at the measured speed).
        """
        z = _checks.vector("velocity_body_m_s", velocity_body_m_s, 3)
        if covariance is None:
            std = self.noise.dvl_std_m_s(math.sqrt(float(z.dot(z))))
            cov = (std * std) * _I3
        else:
            cov = _checks.covariance("covariance", covariance, 3)
        return self._submit(_Velocity(_checks.scalar("t_s", t_s), z, cov))

    def update_landmark(
        self,
        t_s: float,
        measurement: LandmarkMeasurement,
        attitude_quat_xyzw: np.ndarray | None = None,
    ) -> UpdateResult:
        """Panel observation (eqs 4.14-4.15); the first one initialises the landmark.

        Args:
            t_s: Time of validity [s].
            measurement: Relative position (body), orientation (world) and their covariance,
                which must include the AHRS error's effect (as
                :func:`~uvms_opt.estimation.landmark_measurement.landmark_measurement_from_detection`
                builds it).
            attitude_quat_xyzw: AHRS attitude at ``t_s`` (default: the latest one given).
        """
        t = _checks.scalar("t_s", t_s)
        if not isinstance(measurement, LandmarkMeasurement):
            raise NavigationError(
                f"measurement: expected a LandmarkMeasurement, got {type(measurement).__name__}"
            )
        z = LandmarkMeasurement(
            _checks.vector(
                "measurement.relative_position_body_m", measurement.relative_position_body_m, 3
            ),
            _checks.rotation_matrix(
                "measurement.rotation_panel_to_world", measurement.rotation_panel_to_world
            ),
            _checks.covariance("measurement.covariance", measurement.covariance, 6),
        )
        return self._submit(_Landmark(t, z, self._attitude_at(attitude_quat_xyzw)))

    def update_panel_detection(
        self,
        t_s: float,
        transform_panel_to_camera: np.ndarray,
        covariance_camera: np.ndarray,
        attitude_quat_xyzw: np.ndarray | None = None,
    ) -> UpdateResult:
        """The vision detector's output, composed with the camera placement and the AHRS.

        Args:
            t_s: Time of the image [s].
            transform_panel_to_camera: Panel pose in the camera's optical frame (4, 4) [m].
            covariance_camera: (6, 6) over the camera-frame error twist [δt_c [m], δθ_c [rad]],
                t_meas = t + δt_c, R_meas = exp([δθ_c]×) R (see :mod:`.landmark_measurement`).
            attitude_quat_xyzw: AHRS attitude at ``t_s`` (default: the latest one given).
        """
        if self.transform_camera_to_body is None:
            raise NavigationError(
                "update_panel_detection needs the camera placement: build the filter with "
                "transform_camera_to_body or NavigationFilter.from_description()"
            )
        t = _checks.scalar("t_s", t_s)
        t_cp = _checks.transform("transform_panel_to_camera", transform_panel_to_camera)
        sigma_c = _checks.covariance("covariance_camera", covariance_camera, 6)
        r_wb = self._attitude_at(attitude_quat_xyzw)
        yaw = math.atan2(float(r_wb[1, 0]), float(r_wb[0, 0]))
        sigma_a = self.noise.attitude_covariance_world(yaw)
        z = compose(t_cp, sigma_c, r_wb, self.transform_camera_to_body, sigma_a)
        return self._submit(_Landmark(t, z, r_wb))

    def _attitude_at(self, attitude_quat_xyzw: np.ndarray | None) -> np.ndarray:
        if attitude_quat_xyzw is None:
            return self._require_state().rotation_body_to_world
        return _checks.rotation("attitude_quat_xyzw", attitude_quat_xyzw)[0]

    # ---------------------------------------------------------------- estimate

    def estimate(self) -> NavigationEstimate:
        """The current estimate (copies; the filter keeps its own arrays)."""
        s = self._require_state()
        x, p = s.x.copy(), 0.5 * (s.p + s.p.T)
        transform = None
        if s.rotation_panel_to_world is not None:
            transform = np.eye(4)
            transform[:3, :3] = _fold_orientation(x, p, s.rotation_panel_to_world)
            transform[:3, 3] = x[6:9]
            p = 0.5 * (p + p.T)  # G P Gᵀ in two products is symmetric only to rounding
        return NavigationEstimate(
            t_s=s.t_s,
            position_world_m=x[:3],
            velocity_body_m_s=x[3:6],
            attitude_quat_xyzw=s.attitude_quat_xyzw.copy(),
            covariance=p,
            transform_panel_to_world=transform,
            landmark_covariance=None if transform is None else p[6:, 6:].copy(),
        )

    # ---------------------------------------------------------------- machinery

    def _require_state(self) -> _Snapshot:
        if self._state is None:
            raise NavigationError(
                "navigation filter not initialised: call initialise(t_s, position, covariance, "
                "attitude) with the first USBL (or GPS + depth) fix"
            )
        return self._state

    def _commit_event(self, event: _Event, state: _Snapshot) -> None:
        self._state = state
        hist = self._history
        hist.append((event, state))
        horizon = state.t_s - self.history_s
        while len(hist) > 1 and hist[1][0].t_s <= horizon:
            hist.popleft()

    def _submit(self, event: _Position | _Velocity | _Landmark) -> UpdateResult:
        s = self._require_state()
        if event.t_s >= s.t_s:
            if event.t_s > s.t_s:
                ahead = _Propagate(event.t_s, s.rotation_body_to_world, s.attitude_quat_xyzw)
                advanced = self._propagate(s, ahead)
                if advanced is None:
                    return self._result(self._failure(event))
                self._commit_event(ahead, advanced)
            new, outcome = self._apply(self._state, event)
            self._commit_event(event, new)
            return self._result(outcome)
        return self._submit_delayed(event)

    def _submit_delayed(self, event: _Position | _Velocity | _Landmark) -> UpdateResult:
        s = self._state
        hist = list(self._history)
        delay = s.t_s - event.t_s
        if event.t_s < hist[0][0].t_s:
            return self._result(self._failure(event, UpdateStatus.TOO_OLD), delay)
        j = len(hist) - 1
        while hist[j][0].t_s > event.t_s:
            j -= 1
        later = hist[j + 1 :]
        base = hist[j][1]
        rebuilt: list[tuple[_Event, _Snapshot]] = hist[: j + 1]
        if event.t_s > base.t_s:  # as a measurement on time would: with the latest attitude
            step = _Propagate(event.t_s, base.rotation_body_to_world, base.attitude_quat_xyzw)
            base = self._propagate(base, step)
            if base is None:
                return self._result(self._failure(event), delay)
            rebuilt.append((step, base))
        state, outcome = self._apply(base, event)
        rebuilt.append((event, state))
        for e, _ in later:
            if isinstance(e, _Propagate):
                nxt_state = self._propagate(state, e)
                if nxt_state is None:  # a later interval overflowed: keep the state as it was
                    return self._result(self._failure(event), delay)
                state = nxt_state
            elif isinstance(e, _DropLandmark):
                state = _without_landmark(state)
            else:
                state, _ = self._apply(state, e)
            rebuilt.append((e, state))
        self._history = collections.deque(rebuilt)
        self._state = state
        return self._result(outcome, delay, len(later))

    def _result(self, o: _Outcome, delay_s: float = 0.0, replayed: int = 0) -> UpdateResult:
        gate = self._gates.get(o.dof, _NAN)
        return UpdateResult(o.status, o.nis, o.innovation, o.dof, gate, delay_s, replayed)

    @staticmethod
    def _failure(
        event: _Position | _Velocity | _Landmark,
        status: UpdateStatus = UpdateStatus.NUMERICAL_FAILURE,
    ) -> _Outcome:
        dof = 6 if isinstance(event, _Landmark) else len(event.z)
        return _Outcome(status, _NAN, np.full(dof, _NAN), dof)

    def _apply(
        self, s: _Snapshot, e: _Position | _Velocity | _Landmark
    ) -> tuple[_Snapshot, _Outcome]:
        if isinstance(e, _Landmark):
            return self._apply_landmark(s, e)
        rows = e.rows if isinstance(e, _Position) else (3, 4, 5)
        sl = slice(rows[0], rows[-1] + 1)  # H selects these (contiguous) states
        hp = s.p[sl]  # H P, a view
        return self._kalman(
            s, self._h_rows[rows, s.x.size], e.z - s.x[sl], e.covariance, hp, hp[:, sl]
        )

    def _kalman(
        self,
        s: _Snapshot,
        h: np.ndarray,
        innovation: np.ndarray,
        r: np.ndarray,
        hp: np.ndarray,
        hph: np.ndarray,
    ) -> tuple[_Snapshot, _Outcome]:
        """Gated EKF update (eqs 4.7-4.9) with the Joseph form; ``s`` unchanged on failure.

        ``hp`` is H P (m, n) and ``hph`` H P Hᵀ (m, m), which the caller forms from H's
        structure.
        """
        dof = innovation.size
        chol, info = lapack.dpotrf(hph + r, lower=1)  # S = H P Hᵀ + R
        if info != 0:
            return s, _Outcome(UpdateStatus.NUMERICAL_FAILURE, _NAN, innovation, dof)
        w, _ = lapack.dpotrs(chol, innovation, lower=1)  # S⁻¹ ν
        nis = float(innovation.dot(w))
        if not math.isfinite(nis):
            return s, _Outcome(UpdateStatus.NUMERICAL_FAILURE, nis, innovation, dof)
        if nis > self._gates[dof]:
            return s, _Outcome(UpdateStatus.GATED, nis, innovation, dof)
        kt, _ = lapack.dpotrs(chol, hp, lower=1)  # Kᵀ = S⁻¹ H P, (m, n)
        k = kt.T
        x = s.x + hp.T.dot(w)  # x + K ν
        i_kh = self._eye[s.x.size] - k.dot(h)
        p = i_kh.dot(s.p).dot(i_kh.T) + k.dot(r).dot(kt)  # Joseph (symmetric to rounding)
        if not _finite(x, p) or min(p.diagonal().tolist()) < 0.0:
            return s, _Outcome(UpdateStatus.NUMERICAL_FAILURE, nis, innovation, dof)
        new = _Snapshot(
            s.t_s, x, p, s.rotation_panel_to_world, s.rotation_body_to_world,
            s.attitude_quat_xyzw, s.rejected, s.acceleration_body_m_s2,
        )  # fmt: skip
        return new, _Outcome(UpdateStatus.ACCEPTED, nis, innovation, dof)

    # ---------------------------------------------------------------- landmark

    def _apply_landmark(self, s: _Snapshot, e: _Landmark) -> tuple[_Snapshot, _Outcome]:
        z = e.measurement
        r_wb = e.rotation_body_to_world
        if s.rotation_panel_to_world is None:
            new = self._add_landmark(s, e)
            return new, _Outcome(UpdateStatus.LANDMARK_INITIALISED, _NAN, np.zeros(6), 6)
        original = s  # returned as it is when the detection is refused
        s = s._replace(x=s.x.copy(), p=s.p.copy())
        s = s._replace(
            rotation_panel_to_world=_fold_orientation(s.x, s.p, s.rotation_panel_to_world)
        )
        innovation = np.empty(6)
        innovation[:3] = z.relative_position_body_m - r_wb.T.dot(s.x[6:9] - s.x[:3])
        innovation[3:] = log_so3(s.rotation_panel_to_world.T.dot(z.rotation_panel_to_world))
        h = self._h_landmark.copy()
        h[:3, :3] = -r_wb.T
        h[:3, 6:9] = r_wb.T
        hp = h.dot(s.p)
        new, outcome = self._kalman(s, h, innovation, z.covariance, hp, hp.dot(h.T))
        if outcome.status is UpdateStatus.ACCEPTED:
            return new._replace(rejected=()), outcome
        if outcome.status is not UpdateStatus.GATED:
            return original, outcome
        return self._judge_rejection(original, e, outcome)

    def _add_landmark(self, s: _Snapshot, e: _Landmark) -> _Snapshot:
        """Compound the detection with the vehicle estimate: l = p + R_wb L, δθ = n_θ."""
        z = e.measurement
        r_wb = e.rotation_body_to_world
        n = VEHICLE_DIM
        x = np.concatenate([s.x[:n], s.x[:3] + r_wb.dot(z.relative_position_body_m), np.zeros(3)])
        g = np.zeros((6, 6))  # ∂[l, δθ]/∂[δL, δθ_meas]
        g[:3, :3] = r_wb
        g[3:, 3:] = _I3
        p = np.zeros((n + 6, n + 6))
        p[:n, :n] = s.p[:n, :n]
        p[n : n + 3, :n] = s.p[:3, :n]  # ∂l/∂p = I
        p[:n, n : n + 3] = s.p[:n, :3]
        p[n:, n:] = g.dot(z.covariance).dot(g.T)
        p[n : n + 3, n : n + 3] += s.p[:3, :3]
        p = 0.5 * (p + p.T)
        return s._replace(x=x, p=p, rotation_panel_to_world=z.rotation_panel_to_world, rejected=())

    def _judge_rejection(
        self, s: _Snapshot, e: _Landmark, outcome: _Outcome
    ) -> tuple[_Snapshot, _Outcome]:
        """Keep a gated detection; re-initialise when enough consecutive ones agree."""
        z = e.measurement
        r_wb = e.rotation_body_to_world
        g = np.zeros((6, 6))
        g[:3, :3] = r_wb
        g[3:, 3:] = _I3
        implied = (
            s.x[:3] + r_wb.dot(z.relative_position_body_m),
            z.rotation_panel_to_world,
            g.dot(z.covariance).dot(g.T),
        )
        agreeing = [implied]
        for other in reversed(s.rejected):
            d = np.concatenate([other[0] - implied[0], log_so3(implied[1].T.dot(other[1]))])
            c = other[2] + implied[2]
            if float(d.dot(np.linalg.solve(c, d))) > self._gates[6]:
                break
            agreeing.append(other)
        rejected = tuple(reversed(agreeing))
        if len(rejected) < self.landmark_reinit_after:
            return s._replace(rejected=rejected), outcome
        new = self._add_landmark(_without_landmark(s), e)
        return new, outcome._replace(status=UpdateStatus.LANDMARK_REINITIALISED)


def _fold_orientation(x: np.ndarray, p: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """Error-state reset: R̂ exp([δθ̂]×), δθ̂ ← 0 in ``x``, P ← G P Gᵀ in ``p`` (in place).

    G = I − ½[δθ̂]× on the orientation block, taken as I below ``RESET_JACOBIAN_MIN_RAD``.
    """
    dtheta = x[9:12].copy()
    x[9:12] = 0.0
    if max(map(abs, dtheta.tolist())) > RESET_JACOBIAN_MIN_RAD:
        g = _I3 - 0.5 * skew(dtheta)
        p[9:12] = g.dot(p[9:12])
        p[:, 9:12] = p[:, 9:12].dot(g.T)
    return rotation.dot(exp_so3(dtheta))


def _finite(x: np.ndarray, p: np.ndarray) -> bool:
    """Whether every entry of x and P is finite (one dot each: cheaper than np.isfinite)."""
    return math.isfinite(p.ravel().dot(_ONES[p.size]) + x.dot(x))


def _without_landmark(s: _Snapshot) -> _Snapshot:
    return s._replace(
        x=s.x[:VEHICLE_DIM],
        p=s.p[:VEHICLE_DIM, :VEHICLE_DIM],
        rotation_panel_to_world=None,
        rejected=(),
    )
