"""Scenario ``[sensing]``: how the robot senses the world (rates, noise, bias, latency, dropouts).

``mode`` picks the pipeline: ``truth`` (every sensor exact at the control rate, the estimator a
pass-through: the oracle of ablations), ``modelled`` (every navigation sensor with its errors,
the vision's output drawn from the error model fitted to rendered frames) or ``rendered`` (the
same sensors, the camera rendered by MuJoCo and the OpenCV pipeline run on it). The filter,
the sensors and their dropouts are the same in ``modelled`` and ``rendered``.

Defaults are datasheet-class figures for the GIRONA 500's sensor suite (thesis 4.3.3: AHRS,
DVL, pressure sensor, camera; a USBL while submerged, 4.3.5; the arm's hall-effect encoders,
4.4.3; the wrist F/T, 4.5.3); each carries its source or "estimate" with the reasoning.
"""

from __future__ import annotations

import dataclasses

from scenarios._fields import check_fields, param


@dataclasses.dataclass(frozen=True)
class AhrsConfig:
    """Attitude and heading reference (thesis 4.3.3: attitude and angular rate, measured).

    An AHRS's attitude error is mostly slow (its fusion filter low-passes the gyros against the
    accelerometers and magnetometers), so it is modelled as a first-order Gauss–Markov error per
    axis plus a small white jitter, and a heading bias that random-walks.

    Attributes:
        roll_pitch_std_rad: Slow roll/pitch error, 1σ (estimate: MEMS/FOG AHRS class datasheets
            quote 0.1–0.3° RMS dynamic accuracy; 0.2°).
        heading_std_rad: Slow heading error, 1σ (estimate: 0.5° RMS, magnetically aided).
        error_time_constant_s: Correlation time of the slow errors (estimate: 20 s, the fusion
            filter's time constant).
        jitter_std_rad: White attitude jitter per reading (estimate: 0.02°, the output noise of
            a MEMS AHRS at 10 Hz).
        heading_bias_std_rad: Per-episode heading bias (estimate: 1° RMS residual after the
            tank's magnetic calibration).
        heading_drift_rad_sqrt_s: Heading bias random walk (estimate: 0.05°/√s, a magnetic
            heading disturbed by the steel tank walls and the thrusters).
        angular_velocity_std_rad_s: Gyro noise per reading (estimate: MEMS gyro noise density
            ~0.01°/s/√Hz over a 10 Hz bandwidth ≈ 0.03°/s).
    """

    roll_pitch_std_rad: float = param(0.0035, lo=0.0, hi=0.2, unit="rad")
    heading_std_rad: float = param(0.0087, lo=0.0, hi=0.3, unit="rad")
    error_time_constant_s: float = param(20.0, lo=0.1, hi=3600.0, unit="s")
    jitter_std_rad: float = param(0.00035, lo=0.0, hi=0.05, unit="rad")
    heading_bias_std_rad: float = param(0.017, lo=0.0, hi=0.5, unit="rad")
    heading_drift_rad_sqrt_s: float = param(0.0009, lo=0.0, hi=0.05, unit="rad/√s")
    angular_velocity_std_rad_s: float = param(0.0005, lo=0.0, hi=0.2, unit="rad/s")

    def __post_init__(self) -> None:
        check_fields(self)


@dataclasses.dataclass(frozen=True)
class DvlConfig:
    """Doppler velocity log, bottom-locked, four Janus beams (thesis 4.3.3, eq. 4.12).

    Attributes:
        rate_hz: Ping rate (estimate: 5 Hz, a 600 kHz–1.2 MHz DVL at a few metres' altitude).
        noise_std_m_s: Per-axis noise floor (RDI Explorer class datasheet: ±0.2 cm/s).
        scale_std: Per-episode scale error σ (datasheet long-term accuracy ±0.4 % of speed).
        beam_tilt_deg: Beam angle from the vertical (Janus 30°, RDI/Nortek convention).
        min_range_m: Shortest beam range that locks (estimate: 0.3 m blanking distance).
        max_range_m: Longest (estimate: 80 m for a 600 kHz unit).
        dropout_probability: Chance that a ping returns nothing, besides the geometric
            dropouts (a beam that hits the panel wall before the bottom gives no bottom lock).
    """

    rate_hz: float = param(5.0, lo=0.1, hi=50.0, unit="Hz")
    noise_std_m_s: float = param(0.002, lo=0.0, hi=0.5, unit="m/s")
    scale_std: float = param(0.004, lo=0.0, hi=0.2)
    beam_tilt_deg: float = param(30.0, lo=0.0, hi=60.0, unit="deg")
    min_range_m: float = param(0.3, lo=0.0, hi=10.0, unit="m")
    max_range_m: float = param(80.0, lo=1.0, hi=500.0, unit="m")
    dropout_probability: float = param(0.02, lo=0.0, hi=1.0)

    def __post_init__(self) -> None:
        check_fields(self)


@dataclasses.dataclass(frozen=True)
class DepthConfig:
    """Pressure depth (the SVS's sensor, thesis 4.3.3).

    Attributes:
        rate_hz: Update rate (estimate: 10 Hz).
        noise_std_m: Noise (estimate: 0.01 % of a 100 m full scale ≈ 1 cm).
        bias_std_m: Per-episode offset (estimate: 2 cm: atmospheric pressure and water density).
    """

    rate_hz: float = param(10.0, lo=0.1, hi=100.0, unit="Hz")
    noise_std_m: float = param(0.01, lo=0.0, hi=1.0, unit="m")
    bias_std_m: float = param(0.02, lo=0.0, hi=1.0, unit="m")

    def __post_init__(self) -> None:
        check_fields(self)


@dataclasses.dataclass(frozen=True)
class UsblConfig:
    """USBL position fixes (thesis 4.3.5: position while submerged).

    Attributes:
        rate_hz: Fix rate (estimate: 1 Hz, acoustic round trip plus processing).
        noise_std_m: Per-axis noise (estimate: 0.15 m; a USBL's 0.1–0.3 m at a few metres is
            degraded in a small tank by multipath off the walls).
        latency_s: Delay from measurement to arrival on the vehicle (estimate: 1 s, the fix
            is computed on the surface and sent back acoustically).
        dropout_probability: Chance a fix is lost (estimate: 0.1, multipath in the tank).
    """

    rate_hz: float = param(1.0, lo=0.01, hi=10.0, unit="Hz")
    noise_std_m: float = param(0.15, lo=0.0, hi=10.0, unit="m")
    latency_s: float = param(1.0, lo=0.0, hi=10.0, unit="s")
    dropout_probability: float = param(0.1, lo=0.0, hi=1.0)

    def __post_init__(self) -> None:
        check_fields(self)


@dataclasses.dataclass(frozen=True)
class CameraConfig:
    """The vehicle's forward camera and the vision detector (thesis 4.3.4).

    Attributes:
        rate_hz: Frames processed per second (thesis: a few Hz for the ORB detector; 2 Hz keeps
            a ``rendered`` episode near 20× real time on one core: 8 ms to render, 14 ms to
            detect a 640 × 480 frame, measured by ``benchmarks/bench_vision.py``).
        width_px: Image width (the modelled vision is fitted for 640 × 480 and 960 × 720).
        height_px: Image height.
        handle_search_distance_m: Below this tool-to-valve distance the handle-angle search is
            disabled, as in the thesis (the tool occludes the valve in the final part).
    """

    rate_hz: float = param(2.0, lo=0.1, hi=30.0, unit="Hz")
    width_px: int = param(640, lo=64, hi=4096)
    height_px: int = param(480, lo=48, hi=4096)
    handle_search_distance_m: float = param(0.3, lo=0.0, hi=5.0, unit="m")

    def __post_init__(self) -> None:
        check_fields(self)


@dataclasses.dataclass(frozen=True)
class ArmSensorsConfig:
    """Joint encoders (thesis 4.4.3, 4.4.8) and the wrist F/T sensor (4.5.3).

    Attributes:
        joint_noise_std_rad: Encoder noise (estimate: 0.05°, hall-effect quadrature).
        joint_offset_std_rad: Per-episode, per-joint calibration offset left after the
            calibration of 4.4.8 (estimate: 0.5°).
        joint_velocity_std_rad_s: Joint-rate noise (estimate: differentiated encoders, 0.3°/s).
        force_noise_std_n: F/T force noise (estimate: ATI Mini45 resolution 1/16 N, with
            vibration from the thrusters 0.2 N).
        force_bias_std_n: Per-episode force bias after taring (estimate: 0.3 N, temperature).
        torque_noise_std_nm: F/T torque noise (estimate: 0.005 N m).
        torque_bias_std_nm: Torque bias (estimate: 0.01 N m).
    """

    joint_noise_std_rad: float = param(0.0009, lo=0.0, hi=0.1, unit="rad")
    joint_offset_std_rad: float = param(0.0087, lo=0.0, hi=0.2, unit="rad")
    joint_velocity_std_rad_s: float = param(0.005, lo=0.0, hi=0.5, unit="rad/s")
    force_noise_std_n: float = param(0.2, lo=0.0, hi=20.0, unit="N")
    force_bias_std_n: float = param(0.3, lo=0.0, hi=20.0, unit="N")
    torque_noise_std_nm: float = param(0.005, lo=0.0, hi=2.0, unit="N m")
    torque_bias_std_nm: float = param(0.01, lo=0.0, hi=2.0, unit="N m")

    def __post_init__(self) -> None:
        check_fields(self)


@dataclasses.dataclass(frozen=True)
class ThrusterFeedbackConfig:
    """Thruster speed feedback converted to force by the robot's nominal map.

    Attributes:
        noise_fraction: Noise as a fraction of each thruster's force limit (estimate: 1 %,
            rpm quantisation and the force map's scatter).
    """

    noise_fraction: float = param(0.01, lo=0.0, hi=0.5)

    def __post_init__(self) -> None:
        check_fields(self)


@dataclasses.dataclass(frozen=True)
class SensingConfig:
    """Scenario ``[sensing]`` (module docstring).

    Attributes:
        mode: ``truth``, ``modelled`` or ``rendered``.
        prior_position_std_m: 1σ of the mission's prior on the panel position, per axis (a map
            from an earlier inspection; estimate: 0.2 m from a USBL-referenced survey).
        prior_rotation_std_rad: 1σ of its orientation, per axis (estimate: 3°).
        start_position_std_m: 1σ of the vehicle position the navigation filter hands over at
            the start of the attempt, per axis (estimate: the USBL's 0.15 m, filtered).
        thrust_aided_navigation: The robot's navigation filter predicts with the acceleration
            of the measured thrust's departure from its mean
            (:mod:`uvms_opt.estimation.thrust_acceleration`); off: the thesis's
            constant-velocity model.
    """

    mode: str = param("modelled", choices=("truth", "modelled", "rendered"))
    prior_position_std_m: float = param(0.2, lo=0.0, hi=5.0, unit="m")
    prior_rotation_std_rad: float = param(0.05, lo=0.0, hi=1.0, unit="rad")
    start_position_std_m: float = param(0.1, lo=0.001, hi=5.0, unit="m")
    thrust_aided_navigation: bool = param(True)
    ahrs: AhrsConfig = dataclasses.field(default_factory=AhrsConfig)
    dvl: DvlConfig = dataclasses.field(default_factory=DvlConfig)
    depth: DepthConfig = dataclasses.field(default_factory=DepthConfig)
    usbl: UsblConfig = dataclasses.field(default_factory=UsblConfig)
    camera: CameraConfig = dataclasses.field(default_factory=CameraConfig)
    arm: ArmSensorsConfig = dataclasses.field(default_factory=ArmSensorsConfig)
    thrusters: ThrusterFeedbackConfig = dataclasses.field(default_factory=ThrusterFeedbackConfig)

    def __post_init__(self) -> None:
        check_fields(self)


TRUTH = SensingConfig(mode="truth")
"""Oracle sensing: exact readings every control period (ablations only)."""

__all__ = [
    "TRUTH",
    "AhrsConfig",
    "ArmSensorsConfig",
    "CameraConfig",
    "DepthConfig",
    "DvlConfig",
    "SensingConfig",
    "ThrusterFeedbackConfig",
    "UsblConfig",
]
