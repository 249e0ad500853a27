"""Type stubs for the Rust extension ``ddmr._core`` (see crates/ddmr-py)."""

from collections.abc import Iterator, Sequence
from typing import Any, Literal, final, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ddmr.simulation import SimResult

__all__ = [
    "DEFAULT_TS",
    "DEFAULT_V_MIN",
    "CanCodecError",
    "ControlStep",
    "Controller",
    "DriveTrain",
    "Encoder",
    "Gains",
    "GroundTruth",
    "Law",
    "Odometry",
    "Robot",
    "RunSpec",
    "Trajectory",
    "VelocityLoop",
    "WheelPair",
    "__version__",
    "body_to_wheels",
    "body_to_wheels_one",
    "can_decode",
    "can_encode",
    "can_enums",
    "can_layout",
    "can_messages",
    "can_set_input_vel",
    "controller_step",
    "controller_step_at",
    "describe",
    "dtype_name",
    "gain_kinds",
    "gains_at",
    "law_command",
    "law_kinds",
    "law_ltv",
    "law_ltv_lqr",
    "libm_atan2",
    "libm_cos",
    "libm_log",
    "libm_sin",
    "ltv_lqr",
    "odometry_track",
    "plan_waypoints",
    "run_metrics",
    "sampled_derive",
    "sampled_path",
    "saturate",
    "simulate",
    "simulate_batch",
    "simulate_starts",
    "supervise",
    "tracking_error",
    "tracking_error_one",
    "trajectory_kinds",
    "trajectory_sample",
    "trajectory_sample_clock",
    "unicycle_rk4",
    "unicycle_rk4_one",
    "wheels_to_body",
    "wheels_to_body_one",
    "wrap_angle",
]

__version__: str
DEFAULT_TS: float
DEFAULT_V_MIN: float

_DType = Literal["float64", "float32"]
_Array = NDArray[np.floating[Any]]

@final
class Robot:
    def __new__(
        cls,
        wheel_radius: float,
        half_track: float | None = None,
        max_wheel_speed: float | None = None,
        *,
        wheel_separation: float | None = None,
    ) -> Robot: ...
    @property
    def wheel_separation(self) -> float: ...
    @staticmethod
    def turtlebot3_burger() -> Robot: ...
    @property
    def wheel_radius(self) -> float: ...
    @property
    def half_track(self) -> float: ...
    @property
    def max_wheel_speed(self) -> float | None: ...
    def with_wheel_radius(self, wheel_radius: float) -> Robot: ...
    def unlimited(self) -> Robot: ...

@final
class Gains:
    @staticmethod
    def explicit(k1: float, k2: float, k3: float) -> Gains: ...
    @staticmethod
    def pole_placement(zeta: float, omega_n: float, v_min: float | None = ...) -> Gains: ...
    @staticmethod
    def scheduled(zeta: float, g: float) -> Gains: ...
    def at(self, v_r: float, w_r: float) -> tuple[float, float, float]: ...
    @staticmethod
    def make(kind: str, **params: Any) -> Gains: ...
    @property
    def kind(self) -> str: ...
    @property
    def params(self) -> dict[str, float]: ...

@final
class Trajectory:
    @staticmethod
    def line(speed: float, heading: float, start: tuple[float, float]) -> Trajectory: ...
    @overload
    def sample(self, t: float) -> tuple[float, float, float, float, float]: ...
    @overload
    def sample(self, t: ArrayLike) -> NDArray[np.float64]: ...
    @staticmethod
    def make(kind: str, **params: Any) -> Trajectory: ...
    @property
    def kind(self) -> str: ...
    @property
    def params(self) -> dict[str, Any]: ...

def describe() -> dict[str, dict[str, list[dict[str, Any]]]]: ...
def dtype_name(dtype: object) -> _DType: ...
def law_kinds() -> list[str]: ...
def gain_kinds() -> list[str]: ...
def trajectory_kinds() -> list[str]: ...
def libm_sin(x: _Array, dtype: _DType) -> _Array: ...
def libm_cos(x: _Array, dtype: _DType) -> _Array: ...
def libm_atan2(y: _Array, x: _Array, dtype: _DType) -> _Array: ...
def wrap_angle(a: _Array, dtype: _DType) -> _Array: ...
def tracking_error(q_ref: _Array, q: _Array, dtype: _DType) -> _Array: ...
def unicycle_rk4(q: _Array, u: _Array, dt: _Array, dtype: _DType) -> _Array: ...
def body_to_wheels(robot: Robot, u: _Array, dtype: _DType) -> _Array: ...
def wheels_to_body(robot: Robot, wheels: _Array, dtype: _DType) -> _Array: ...

# One row of plain numbers, checked in the binding (see ddmr.primitives).
def unicycle_rk4_one(
    q: Sequence[float], v: float, w: float, dt: float, dtype: _DType
) -> _Array: ...
def tracking_error_one(q_ref: Sequence[float], q: Sequence[float], dtype: _DType) -> _Array: ...
def body_to_wheels_one(robot: Robot, u: Sequence[float], dtype: _DType) -> _Array: ...
def wheels_to_body_one(robot: Robot, wheels: Sequence[float], dtype: _DType) -> _Array: ...
def saturate(robot: Robot, wheels: _Array, dtype: _DType) -> tuple[_Array, list[bool]]: ...
def gains_at(gains: Gains, v_r: _Array, w_r: _Array, dtype: _DType) -> _Array: ...
def law_command(law: Gains | Law, e: _Array, v_r: _Array, w_r: _Array, dtype: _DType) -> _Array: ...
def trajectory_sample(trajectory: Trajectory, t: _Array, dtype: _DType) -> _Array: ...
def trajectory_sample_clock(trajectory: Trajectory, t: _Array, dtype: _DType) -> _Array:
    """Rows at float64 clock times ``t`` (k·Ts), the phase wrapped in float64 first."""

def controller_step(
    robot: Robot,
    law: Gains | Law,
    trajectory: Trajectory,
    dt: float,
    q: _Array,
    t: _Array,
    dtype: _DType,
) -> dict[str, Any]: ...
def controller_step_at(
    robot: Robot,
    law: Gains | Law,
    trajectory: Trajectory,
    dt: float,
    q: _Array,
    k: _Array,
    dtype: _DType,
) -> dict[str, Any]:
    """``controller_step`` at loop steps ``k`` (uint64): the reference at the exact clock k·dt."""

def simulate(
    trajectory: Trajectory,
    law: Gains | Law,
    robot: Robot,
    q0: tuple[float, float, float],
    samples: int,
    dt: float,
    dtype: _DType,
    plant: Robot | None = None,
) -> SimResult:
    """Raises ``ddmr.errors.SimulationError`` (with the samples before it) for a refused step."""

@final
class Law:
    @staticmethod
    def linear(gains: Gains) -> Law: ...
    @staticmethod
    def make(kind: str, **params: Any) -> Law: ...
    @property
    def kind(self) -> str: ...
    @property
    def params(self) -> dict[str, Any]: ...

def law_ltv(
    v_start: float,
    v_step: float,
    v_nodes: int,
    w_start: float,
    w_step: float,
    w_nodes: int,
    k: list[list[list[float]]],
) -> Law: ...
def law_ltv_lqr(
    qelems: Sequence[float],
    relems: Sequence[float],
    dt: float,
    v_start: float,
    v_step: float,
    v_nodes: int,
    w_start: float,
    w_step: float,
    w_nodes: int,
) -> Law: ...
def ltv_lqr(
    v_r: float, w_r: float, qelems: Sequence[float], relems: Sequence[float], dt: float
) -> dict[str, Any]: ...

# Batches of scored runs: crates/ddmr-py/src/runspec.rs, batch.rs

@final
class RunSpec:
    def __new__(
        cls,
        trajectory: Trajectory,
        law: Gains | Law,
        robot: Robot,
        q0: Sequence[float],
        plant: Robot | None = None,
        encoder_cpr: float | None = None,
        encoder_noise_counts: float = 0.0,
        encoder_seed: int = 0,
    ) -> RunSpec: ...

def simulate_batch(
    runs: list[RunSpec],
    samples: int,
    dt: float,
    dtype: _DType,
    settle_frac: float = 0.02,
    settle_floor: float = 1e-9,
) -> dict[str, Any]: ...
def simulate_starts(
    template: RunSpec,
    starts: _Array,
    samples: int,
    dt: float,
    dtype: _DType,
    settle_frac: float = 0.02,
    settle_floor: float = 1e-9,
    poses: bool = False,
    workers: int | None = None,
    plants: _Array | None = None,
    encoder_seeds: _Array | None = None,
) -> dict[str, Any]: ...
def run_metrics(
    t: _Array,
    e: _Array,
    q_ref: _Array,
    q: _Array,
    wheel: _Array,
    saturated: list[bool],
    dt: float,
    dtype: _DType,
    settle_frac: float = 0.02,
    settle_floor: float = 1e-9,
) -> dict[str, Any]: ...

# The incremental encoder: crates/ddmr-py/src/encoder.rs

@final
class Encoder:
    def __new__(
        cls, cpr: float, noise_counts: float | None = None, seed: int | None = None
    ) -> Encoder: ...
    def count(self, position_rev: float) -> float: ...
    def read(self, position_rev: float) -> float: ...
    @property
    def cpr(self) -> float: ...
    @property
    def noise_counts(self) -> float: ...
    @property
    def seed(self) -> int: ...

def libm_log(x: NDArray[np.float64]) -> NDArray[np.float64]: ...

# CAN (ODrive CAN Simple, firmware 0.6): crates/ddmr-py/src/can.rs

class CanCodecError(ValueError): ...

_Wire = tuple[int, bytes, bool, int]  # (arbitration_id, data, is_remote, dlc)

def can_encode(
    name: str, node: int, fields: dict[str, Any] | None = None, rtr: bool = False
) -> _Wire: ...
def can_set_input_vel(
    node: int, wheel_rad_s: float, torque_ff: float = 0.0, dtype: _DType = "float64"
) -> _Wire: ...
def can_decode(
    arbitration_id: int, data: bytes, is_remote: bool, is_extended: bool = False
) -> tuple[int, str, bool, dict[str, Any]]: ...
def can_messages() -> list[tuple[str, int, int, bool]]: ...

# (field, dbc_signal, start_bit, bits, is_signed, is_float, scale, unit)
_SignalRow = tuple[str, str, int, int, bool, bool, float, str]

def can_layout() -> list[tuple[str, int, list[_SignalRow]]]: ...
def can_enums() -> list[tuple[str, bool, list[tuple[str, int]]]]: ...

@final
class VelocityLoop:
    def __new__(
        cls,
        *,
        vel_gain: float,
        vel_integrator_gain: float,
        torque_constant: float,
        rotor_inertia: float,
        wheel_inertia: float,
        gear_ratio: float,
        substep: float,
    ) -> VelocityLoop: ...
    def step(self, vel_setpoint: float, dt: float, load: float, current_limit: float) -> float: ...
    def reset(self) -> None: ...
    @property
    def inertia(self) -> float: ...
    vel: float
    pos: float
    integrator: float
    torque: float
    limited: bool

@final
class GroundTruth:
    def __new__(
        cls, robot: Robot, start: Sequence[float], radius_scale: Sequence[float]
    ) -> GroundTruth: ...
    def advance(self, w_right: float, w_left: float, dt: float) -> None: ...
    @property
    def pose(self) -> tuple[float, float, float]: ...
    @property
    def distance(self) -> float: ...

@final
class DriveTrain:
    def __new__(
        cls,
        right: VelocityLoop | None,
        left: VelocityLoop | None,
        truth: GroundTruth,
        gear_ratio: float,
        directions: tuple[int, int],
    ) -> DriveTrain: ...
    def tick(
        self,
        right_setpoint: float,
        right_armed: bool,
        right_current_limit: float,
        left_setpoint: float,
        left_armed: bool,
        left_current_limit: float,
        dt: float,
    ) -> tuple[float, float, float, float]: ...
    def flush(self) -> None: ...

# Odometry: crates/ddmr-py/src/odometry.rs

@final
class Odometry:
    def __new__(cls, robot: Robot, q0: Sequence[float] | None = None) -> Odometry: ...
    def update(self, right_rev: float, left_rev: float) -> tuple[float, float, float]: ...
    def reset(self, q: Sequence[float]) -> None: ...
    @property
    def pose(self) -> tuple[float, float, float]: ...
    @property
    def last_positions(self) -> tuple[float, float] | None: ...

def odometry_track(
    robot: Robot, q0: tuple[float, float, float], positions: _Array, dtype: _DType
) -> _Array: ...
def supervise(
    dt: float,
    vel_limit: float,
    stale_ticks: int,
    follow_tolerance: float,
    follow_ticks: int,
    jump_margin: float,
    heartbeat_ticks: int,
    ticks: Sequence[tuple[Sequence[tuple[str, int, Any, Any]], tuple[float, float] | None]],
) -> tuple[int, int, int] | None: ...

@final
class WheelPair:
    """A wheel pair, right wheel first (rad/s)."""

    def __new__(cls, right: float, left: float) -> WheelPair: ...
    @property
    def right(self) -> float: ...
    @property
    def left(self) -> float: ...
    def __len__(self) -> int: ...
    def __getitem__(self, key: int, /) -> float: ...
    def __iter__(self) -> Iterator[float]: ...

@final
class ControlStep:
    """One control step: the wheel command and what a firmware would log."""

    @property
    def t(self) -> float: ...
    @property
    def q_ref(self) -> tuple[float, float, float]: ...
    @property
    def u_ref(self) -> tuple[float, float]: ...
    @property
    def e(self) -> tuple[float, float, float]: ...
    @property
    def u_cmd(self) -> tuple[float, float]: ...
    @property
    def wheel(self) -> WheelPair: ...
    @property
    def u(self) -> tuple[float, float]: ...
    @property
    def saturated(self) -> bool: ...

@final
class Controller:
    """A tracking controller for the caller's own loop."""

    def __new__(
        cls,
        robot: Robot,
        law: Gains | Law,
        trajectory: Trajectory,
        dt: float | None = None,
        dtype: object = None,
    ) -> Controller: ...
    def step(self, pose: Sequence[float], t: float | None = None) -> ControlStep: ...
    def step_many(self, poses: ArrayLike, t: ArrayLike) -> dict[str, Any]: ...
    def reset(self) -> None: ...
    @property
    def k(self) -> int: ...
    @property
    def last(self) -> ControlStep | None: ...
    @property
    def dt(self) -> float: ...
    @property
    def dtype(self) -> _DType: ...
    @property
    def robot(self) -> Robot: ...
    @property
    def law(self) -> Gains | Law: ...
    @property
    def trajectory(self) -> Trajectory: ...

def sampled_path(
    t: ArrayLike, x: ArrayLike, y: ArrayLike, theta: ArrayLike, v: ArrayLike, w: ArrayLike
) -> Trajectory: ...
def sampled_derive(
    t: ArrayLike,
    x: ArrayLike,
    y: ArrayLike,
    theta: ArrayLike | None,
    need_v: bool,
    need_w: bool,
    dtype: _DType,
) -> dict[str, _Array]: ...
def plan_waypoints(
    x: ArrayLike,
    y: ArrayLike,
    robot: Robot,
    max_speed: float,
    max_accel: float,
    wheel_fraction: float,
    samples: int,
    dtype: _DType,
) -> dict[str, _Array]: ...
