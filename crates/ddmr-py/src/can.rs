//! The core's CAN Simple codec and wheel odometry, for `ddmr.can`.
//!
//! Messages cross as `(name, fields dict)` so that Python needs no class per
//! message; every byte is produced and read by `ddmr_core::can`. Codec
//! errors raise `CanCodecError` (a `ValueError`).

use crate::arrays::{dispatch, read_rows, rows_to_array};
use crate::classes::Robot;
use crate::errors::IntoPy;
use ddmr_core::can::{CmdId, CodecError, Message};
use ddmr_core::{Pose, Real};
use numpy::Element;
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

create_exception!(
    _core,
    CanCodecError,
    PyValueError,
    "A CAN frame that does not fit the CAN Simple protocol."
);

fn codec(e: CodecError) -> PyErr {
    CanCodecError::new_err(e.to_string())
}

fn node_id(node: i64) -> PyResult<u8> {
    match u8::try_from(node) {
        Ok(n) if n <= ddmr_core::can::MAX_NODE_ID => Ok(n),
        _ => Err(CanCodecError::new_err(format!(
            "node_id must be in 0..={}, got {node}",
            ddmr_core::can::MAX_NODE_ID
        ))),
    }
}

fn cmd_by_name(name: &str) -> PyResult<CmdId> {
    CmdId::ALL
        .into_iter()
        .find(|c| c.name() == name)
        .ok_or_else(|| {
            let names: Vec<&str> = CmdId::ALL.iter().map(|c| c.name()).collect();
            PyValueError::new_err(format!(
                "message must be one of {}, got {name:?}",
                names.join(", ")
            ))
        })
}

/// Reads the named fields out of `fields`, refusing missing and extra keys.
struct Fields<'a, 'py> {
    dict: Option<&'a Bound<'py, PyDict>>,
    message: &'static str,
    used: usize,
}

impl<'py> Fields<'_, 'py> {
    fn get(&mut self, key: &str) -> PyResult<Bound<'py, PyAny>> {
        let v = self.dict.and_then(|d| d.get_item(key).ok().flatten());
        match v {
            Some(v) => {
                self.used += 1;
                Ok(v)
            }
            None => Err(PyValueError::new_err(format!(
                "{} needs field {key:?}",
                self.message
            ))),
        }
    }

    fn int(&mut self, key: &str, max: u64) -> PyResult<u64> {
        let v = self.get(key)?;
        let n: i128 = v
            .extract()
            .map_err(|_| PyValueError::new_err(format!("{key} must be an integer in 0..={max}")))?;
        if !(0..=max as i128).contains(&n) {
            return Err(PyValueError::new_err(format!(
                "{key} must be in 0..={max}, got {n}"
            )));
        }
        Ok(n as u64)
    }

    fn u32(&mut self, key: &str) -> PyResult<u32> {
        Ok(self.int(key, u32::MAX as u64)? as u32)
    }

    fn u8(&mut self, key: &str) -> PyResult<u8> {
        Ok(self.int(key, u8::MAX as u64)? as u8)
    }

    /// A float field, rounded once to the bus's f32.
    fn f32(&mut self, key: &str) -> PyResult<f32> {
        let v = self.get(key)?;
        let x: f64 = v
            .extract()
            .map_err(|_| PyValueError::new_err(format!("{key} must be a number")))?;
        Ok(x as f32)
    }

    fn finish(self) -> PyResult<()> {
        let n = self.dict.map_or(0, |d| d.len());
        if n != self.used {
            let keys: Vec<String> = self
                .dict
                .map(|d| d.keys().iter().map(|k| k.to_string()).collect())
                .unwrap_or_default();
            return Err(PyValueError::new_err(format!(
                "{} got unexpected fields among {keys:?}",
                self.message
            )));
        }
        Ok(())
    }
}

fn message_from(cmd: CmdId, fields: Option<&Bound<'_, PyDict>>, rtr: bool) -> PyResult<Message> {
    let mut f = Fields {
        dict: fields,
        message: cmd.name(),
        used: 0,
    };
    let m = if rtr {
        Message::Request(cmd)
    } else {
        match cmd {
            CmdId::Heartbeat => Message::Heartbeat {
                axis_error: f.u32("axis_error")?,
                axis_state: f.u8("axis_state")?,
                procedure_result: f.u8("procedure_result")?,
                trajectory_done: f.int("trajectory_done", 1)? == 1,
            },
            CmdId::Estop => Message::Estop,
            CmdId::GetError => Message::Error {
                active_errors: f.u32("active_errors")?,
                disarm_reason: f.u32("disarm_reason")?,
            },
            CmdId::SetAxisState => Message::SetAxisState {
                state: f.u32("state")?,
            },
            CmdId::GetEncoderEstimates => Message::EncoderEstimates {
                pos: f.f32("pos")?,
                vel: f.f32("vel")?,
            },
            CmdId::SetControllerMode => Message::SetControllerMode {
                control_mode: f.u32("control_mode")?,
                input_mode: f.u32("input_mode")?,
            },
            CmdId::SetInputVel => Message::SetInputVel {
                vel: f.f32("vel")?,
                torque_ff: f.f32("torque_ff")?,
            },
            CmdId::SetLimits => Message::SetLimits {
                vel_limit: f.f32("vel_limit")?,
                current_limit: f.f32("current_limit")?,
            },
            CmdId::GetBusVoltageCurrent => Message::BusVoltageCurrent {
                voltage: f.f32("voltage")?,
                current: f.f32("current")?,
            },
            CmdId::ClearErrors => Message::ClearErrors {
                identify: f.u8("identify")?,
            },
        }
    };
    f.finish()?;
    Ok(m)
}

fn fields_of<'py>(py: Python<'py>, m: &Message) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    match *m {
        Message::Heartbeat {
            axis_error,
            axis_state,
            procedure_result,
            trajectory_done,
        } => {
            d.set_item("axis_error", axis_error)?;
            d.set_item("axis_state", axis_state)?;
            d.set_item("procedure_result", procedure_result)?;
            d.set_item("trajectory_done", trajectory_done as u8)?;
        }
        Message::Estop | Message::Request(_) => {}
        Message::Error {
            active_errors,
            disarm_reason,
        } => {
            d.set_item("active_errors", active_errors)?;
            d.set_item("disarm_reason", disarm_reason)?;
        }
        Message::SetAxisState { state } => d.set_item("state", state)?,
        Message::EncoderEstimates { pos, vel } => {
            d.set_item("pos", pos as f64)?;
            d.set_item("vel", vel as f64)?;
        }
        Message::SetControllerMode {
            control_mode,
            input_mode,
        } => {
            d.set_item("control_mode", control_mode)?;
            d.set_item("input_mode", input_mode)?;
        }
        Message::SetInputVel { vel, torque_ff } => {
            d.set_item("vel", vel as f64)?;
            d.set_item("torque_ff", torque_ff as f64)?;
        }
        Message::SetLimits {
            vel_limit,
            current_limit,
        } => {
            d.set_item("vel_limit", vel_limit as f64)?;
            d.set_item("current_limit", current_limit as f64)?;
        }
        Message::BusVoltageCurrent { voltage, current } => {
            d.set_item("voltage", voltage as f64)?;
            d.set_item("current", current as f64)?;
        }
        Message::ClearErrors { identify } => d.set_item("identify", identify)?,
    }
    Ok(d)
}

type Wire<'py> = (u16, Bound<'py, PyBytes>, bool, u8);

fn wire<'py>(py: Python<'py>, m: &Message, node: u8) -> PyResult<Wire<'py>> {
    let f = m.encode(node).map_err(codec)?;
    Ok((f.id, PyBytes::new(py, f.payload()), f.rtr, f.len))
}

/// `(arbitration_id, data, is_remote, dlc)` of message `name` for axis `node`;
/// a remote frame (a `Get_*` request) when `rtr`.
#[pyfunction]
#[pyo3(signature = (name, node, fields=None, rtr=false))]
fn can_encode<'py>(
    py: Python<'py>,
    name: &str,
    node: i64,
    fields: Option<&Bound<'py, PyDict>>,
    rtr: bool,
) -> PyResult<Wire<'py>> {
    let node = node_id(node)?;
    let m = message_from(cmd_by_name(name)?, fields, rtr)?;
    wire(py, &m, node)
}

fn set_input_vel_t<T: Real>(wheel_rad_s: f64, torque_ff: f64) -> PyResult<Message> {
    Ok(Message::set_input_vel_rad(
        T::of_f64(wheel_rad_s),
        torque_ff as f32,
    ))
}

/// Set_Input_Vel for a wheel speed in rad/s: rev/s computed in `dtype`
/// (the controller's scalar), rounded once to f32.
#[pyfunction]
#[pyo3(signature = (node, wheel_rad_s, torque_ff=0.0, dtype="float64"))]
fn can_set_input_vel<'py>(
    py: Python<'py>,
    node: i64,
    wheel_rad_s: f64,
    torque_ff: f64,
    dtype: &str,
) -> PyResult<Wire<'py>> {
    let node = node_id(node)?;
    let m = dispatch!(dtype, set_input_vel_t(wheel_rad_s, torque_ff))?;
    wire(py, &m, node)
}

/// `(node, name, is_remote, fields)` of a frame.
#[pyfunction]
fn can_decode<'py>(
    py: Python<'py>,
    arbitration_id: u32,
    data: &[u8],
    is_remote: bool,
) -> PyResult<(u8, &'static str, bool, Bound<'py, PyDict>)> {
    let (node, m) = Message::decode_parts(arbitration_id, data, is_remote).map_err(codec)?;
    let rtr = matches!(m, Message::Request(_));
    Ok((node, m.cmd().name(), rtr, fields_of(py, &m)?))
}

/// `(name, cmd_id, data_len, requestable)` of every message the codec speaks.
#[pyfunction]
fn can_messages() -> Vec<(&'static str, u8, u8, bool)> {
    CmdId::ALL
        .iter()
        .map(|c| (c.name(), *c as u8, c.data_len(), c.requestable()))
        .collect()
}

/// Streaming wheel odometry in float64 (the bus's f32 positions widen exactly).
#[pyclass(module = "ddmr._core", name = "Odometry")]
pub struct Odometry(ddmr_core::Odometry<f64>);

#[pymethods]
impl Odometry {
    #[new]
    #[pyo3(signature = (robot, q0=(0.0, 0.0, 0.0)))]
    fn new(robot: PyRef<'_, Robot>, q0: (f64, f64, f64)) -> PyResult<Self> {
        Ok(Odometry(
            ddmr_core::Odometry::new(robot.0, Pose::new(q0.0, q0.1, q0.2)).py()?,
        ))
    }

    /// Advances with absolute wheel positions (rev; right, left); returns the pose.
    fn update(&mut self, right_rev: f64, left_rev: f64) -> PyResult<(f64, f64, f64)> {
        let q = self.0.update(right_rev, left_rev).py()?;
        Ok((q[0], q[1], q[2]))
    }

    fn reset(&mut self, q: (f64, f64, f64)) -> PyResult<()> {
        self.0.reset(Pose::new(q.0, q.1, q.2)).py()
    }

    #[getter]
    fn pose(&self) -> (f64, f64, f64) {
        let q = self.0.pose();
        (q[0], q[1], q[2])
    }

    #[getter]
    fn last_positions(&self) -> Option<(f64, f64)> {
        self.0.last_positions()
    }
}

fn odometry_track_t<'py, T: Real + Element>(
    py: Python<'py>,
    robot: &Robot,
    q0: (f64, f64, f64),
    positions: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let c = T::of_f64;
    let mut odo = ddmr_core::Odometry::new(
        robot.0.cast::<T>().py()?,
        Pose::new(c(q0.0), c(q0.1), c(q0.2)),
    )
    .py()?;
    let rows = read_rows::<T, 2>(positions, "positions")?;
    let mut out = Vec::with_capacity(rows.len());
    for (i, p) in rows.iter().enumerate() {
        let q = odo
            .update(p[0], p[1])
            .map_err(|e| PyValueError::new_err(format!("row {i}: {e}")))?;
        out.push(q);
    }
    rows_to_array(py, &out)
}

/// Poses after each row of absolute wheel positions (rev; right, left).
#[pyfunction]
fn odometry_track<'py>(
    py: Python<'py>,
    robot: PyRef<'py, Robot>,
    q0: (f64, f64, f64),
    positions: &Bound<'py, PyAny>,
    dtype: &str,
) -> PyResult<Bound<'py, PyAny>> {
    dispatch!(dtype, odometry_track_t(py, &robot, q0, positions))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("CanCodecError", m.py().get_type::<CanCodecError>())?;
    m.add_function(wrap_pyfunction!(can_encode, m)?)?;
    m.add_function(wrap_pyfunction!(can_set_input_vel, m)?)?;
    m.add_function(wrap_pyfunction!(can_decode, m)?)?;
    m.add_function(wrap_pyfunction!(can_messages, m)?)?;
    m.add_function(wrap_pyfunction!(odometry_track, m)?)?;
    m.add_class::<Odometry>()?;
    Ok(())
}
