//! The core's CAN Simple codec and wheel odometry, for `ddmr.can`.
//!
//! Messages cross as `(name, fields dict)` so that Python needs no class per
//! message; every byte is produced and read by `ddmr_core::drivers::odrive`. Codec
//! errors raise `CanCodecError` (a `ValueError`).

use crate::arrays::{dispatch, read_rows, rows_to_array};
use crate::classes::Robot;
use crate::errors::IntoPy;
use ddmr_core::can::CodecError;
use ddmr_core::drivers::odrive::signals::{Kind, Signal, Value, MAX_SIGNALS};
use ddmr_core::drivers::odrive::{enums, CmdId, Message, MAX_NODE_ID};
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
        Ok(n) if n <= MAX_NODE_ID => Ok(n),
        _ => Err(CanCodecError::new_err(format!(
            "node_id must be in 0..={MAX_NODE_ID}, got {node}"
        ))),
    }
}

fn cmd_by_name(name: &str) -> PyResult<CmdId> {
    CmdId::by_name(name).ok_or_else(|| {
        let names: Vec<&str> = CmdId::ALL.iter().map(|c| c.name()).collect();
        PyValueError::new_err(format!(
            "message must be one of {}, got {name:?}",
            names.join(", ")
        ))
    })
}

/// The largest finite f32, as the binding's range for float fields.
const F32_MAX: f64 = f32::MAX as f64;

/// One field of `fields` as the signal's value: integers checked against the
/// width, floats rounded once to the bus's f32 (nearest-even). NaN and
/// infinities pass through to the core, which refuses them by field name.
fn value_of(d: Option<&Bound<'_, PyDict>>, message: &str, s: &Signal) -> PyResult<Value> {
    let key = s.field;
    let v = d
        .and_then(|d| d.get_item(key).ok().flatten())
        .ok_or_else(|| PyValueError::new_err(format!("{message} needs field {key:?}")))?;
    match s.kind {
        Kind::F32 | Kind::Milli16 => {
            let x: f64 = v
                .extract()
                .map_err(|_| PyValueError::new_err(format!("{key} must be a number")))?;
            if x.is_finite() && x.abs() > F32_MAX {
                return Err(PyValueError::new_err(format!(
                    "{key} must be in -{F32_MAX:e}..={F32_MAX:e} (float32), got {x:e}"
                )));
            }
            Ok(Value::Float(x as f32))
        }
        k => {
            let max = k.max_int();
            let n: i128 = v.extract().map_err(|_| {
                PyValueError::new_err(format!("{key} must be an integer in 0..={max}"))
            })?;
            if !(0..=max as i128).contains(&n) {
                return Err(PyValueError::new_err(format!(
                    "{key} must be in 0..={max}, got {n}"
                )));
            }
            Ok(Value::Int(n as u64))
        }
    }
}

fn message_from(cmd: CmdId, fields: Option<&Bound<'_, PyDict>>, rtr: bool) -> PyResult<Message> {
    let spec = cmd.spec();
    let signals: &[Signal] = if rtr { &[] } else { spec.signals };
    let mut values = [Value::Int(0); MAX_SIGNALS];
    for (slot, s) in values.iter_mut().zip(signals) {
        *slot = value_of(fields, spec.name, s)?;
    }
    let given = fields.map_or(0, |d| d.len());
    if given != signals.len() {
        let keys: Vec<String> = fields
            .map(|d| d.keys().iter().map(|k| k.to_string()).collect())
            .unwrap_or_default();
        return Err(PyValueError::new_err(format!(
            "{} got unexpected fields among {keys:?}",
            spec.name
        )));
    }
    Ok(if rtr {
        Message::Request(cmd)
    } else {
        Message::from_values(cmd, &values[..signals.len()])
    })
}

fn fields_of<'py>(py: Python<'py>, m: &Message) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let (values, n) = m.values();
    for (s, v) in m.cmd().spec().signals.iter().zip(values.iter().take(n)) {
        match *v {
            Value::Int(x) => d.set_item(s.field, x)?,
            Value::Float(x) => d.set_item(s.field, x as f64)?,
        }
    }
    Ok(d)
}

type Wire<'py> = (u16, Bound<'py, PyBytes>, bool, u8);

fn wire<'py>(py: Python<'py>, m: &Message, node: u8) -> PyResult<Wire<'py>> {
    let f = m.encode(node).map_err(codec)?;
    // ODrive frames are 11-bit: the id fits a u16.
    Ok((
        f.raw_id() as u16,
        PyBytes::new(py, f.payload()),
        f.is_remote(),
        f.dlc(),
    ))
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

/// `(node, name, is_remote, fields)` of a frame; `is_remote` is true for a
/// request (a remote frame or an empty data frame on a Get_* id).
#[pyfunction]
#[pyo3(signature = (arbitration_id, data, is_remote, is_extended=false))]
fn can_decode<'py>(
    py: Python<'py>,
    arbitration_id: u32,
    data: &[u8],
    is_remote: bool,
    is_extended: bool,
) -> PyResult<(u8, &'static str, bool, Bound<'py, PyDict>)> {
    let (node, m) =
        Message::decode_raw(arbitration_id, is_extended, data, is_remote).map_err(codec)?;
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

type SignalRow = (
    &'static str,
    &'static str,
    u8,
    u8,
    bool,
    bool,
    f64,
    &'static str,
);

/// name → `(min_len, [(field, dbc_signal, start, bits, signed, float, scale, unit)])`:
/// the core's table, for the DBC file and the tests.
#[pyfunction]
fn can_layout() -> Vec<(&'static str, u8, Vec<SignalRow>)> {
    CmdId::ALL
        .iter()
        .map(|c| {
            let spec = c.spec();
            let rows = spec
                .signals
                .iter()
                .map(|s| {
                    let k = s.kind;
                    (
                        s.field,
                        s.dbc,
                        s.start,
                        k.bits(),
                        k.signed(),
                        k.float(),
                        k.scale(),
                        s.unit,
                    )
                })
                .collect();
            (spec.name, spec.min_len, rows)
        })
        .collect()
}

type EnumRow = (&'static str, bool, Vec<(&'static str, u32)>);

/// `(name, is_flag, [(member, value)])` of ODrive's enums, from the core.
#[pyfunction]
fn can_enums() -> Vec<EnumRow> {
    enums::ALL
        .iter()
        .map(|t| (t.name, t.flags, t.members.to_vec()))
        .collect()
}

/// Streaming wheel odometry in float64 (the bus's f32 positions widen exactly).
#[pyclass(module = "ddmr._core", name = "Odometry")]
pub struct Odometry(ddmr_core::Odometry<f64>);

#[pymethods]
impl Odometry {
    #[new]
    #[pyo3(signature = (robot, q0=None))]
    fn new(robot: &Bound<'_, PyAny>, q0: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let robot: PyRef<'_, Robot> = robot.extract().map_err(|_| {
            pyo3::exceptions::PyTypeError::new_err(format!(
                "robot must be a ddmr.Robot, got {}",
                robot
                    .get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_default()
            ))
        })?;
        let [x, y, th] = match q0 {
            Some(q) if !q.is_none() => crate::args::finite_n::<3>(q, "q0")?,
            _ => [0.0; 3],
        };
        Ok(Odometry(
            ddmr_core::Odometry::new(robot.0, Pose::new(x, y, th)).py()?,
        ))
    }

    /// Advances with absolute wheel positions (rev; right, left); returns the pose.
    fn update(
        &mut self,
        right_rev: &Bound<'_, PyAny>,
        left_rev: &Bound<'_, PyAny>,
    ) -> PyResult<(f64, f64, f64)> {
        let r = crate::args::finite(right_rev, "right_rev")?;
        let l = crate::args::finite(left_rev, "left_rev")?;
        let q = self.0.update(r, l).py()?;
        Ok((q[0], q[1], q[2]))
    }

    fn reset(&mut self, q: &Bound<'_, PyAny>) -> PyResult<()> {
        let [x, y, th] = crate::args::finite_n::<3>(q, "q")?;
        self.0.reset(Pose::new(x, y, th)).py()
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
            .map_err(|e| crate::errors::to_py_at(i, e))?;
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
    m.add_function(wrap_pyfunction!(can_layout, m)?)?;
    m.add_function(wrap_pyfunction!(can_enums, m)?)?;
    m.add_function(wrap_pyfunction!(odometry_track, m)?)?;
    m.add_class::<Odometry>()?;
    Ok(())
}
