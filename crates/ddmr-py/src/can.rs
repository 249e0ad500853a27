//! The core's CAN Simple codec, for `ddmr.can`.
//!
//! Messages cross as `(name, fields dict)` so that Python needs no class per
//! message; every byte is produced and read by `ddmr_core::drivers::odrive`. Codec
//! errors raise `CanCodecError` (a `ValueError`).

use crate::arrays::dispatch;
use ddmr_core::can::CodecError;
use ddmr_core::drivers::odrive::signals::{Kind, Signal, Value, MAX_SIGNALS};
use ddmr_core::drivers::odrive::{enums, CmdId, Message, MAX_NODE_ID};
use ddmr_core::Real;
use pyo3::create_exception;
use pyo3::exceptions::{PyOverflowError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict};

create_exception!(
    _core,
    CanCodecError,
    PyValueError,
    "A CAN frame that does not fit the CAN Simple protocol."
);

fn codec(e: CodecError) -> PyErr {
    CanCodecError::new_err(e.to_string())
}

/// A Python int (anything with `__index__` but a bool) as a `T`, or the
/// codec's error naming `name` and its range. Taken as any object, not as a
/// fixed-width int: pyo3 would raise `OverflowError` for an int beyond `i64`
/// (`node=2**70`) or a negative one for a `u32` before the range could be
/// checked and named.
fn int_arg<T: TryFrom<i128>>(v: &Bound<'_, PyAny>, name: &str, range: &str) -> PyResult<T> {
    let out = || CanCodecError::new_err(format!("{name} must be in {range}, got {v}"));
    let n: i128 = match v.extract() {
        Ok(n) if !v.is_instance_of::<PyBool>() => n,
        Err(e) if e.is_instance_of::<PyOverflowError>(v.py()) => return Err(out()),
        _ => {
            return Err(PyTypeError::new_err(format!(
                "{name} must be an integer in {range}, got {}",
                v.repr()?
            )))
        }
    };
    T::try_from(n).map_err(|_| out())
}

fn node_id(node: &Bound<'_, PyAny>) -> PyResult<u8> {
    let range = format!("0..={MAX_NODE_ID}");
    match int_arg::<u8>(node, "node_id", &range)? {
        n if n <= MAX_NODE_ID => Ok(n),
        _ => Err(CanCodecError::new_err(format!(
            "node_id must be in {range}, got {node}"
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
    node: &Bound<'py, PyAny>,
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
#[pyo3(
    signature = (node, wheel_rad_s, torque_ff=0.0, dtype=crate::dtype::Dtype::F64),
    text_signature = "(node, wheel_rad_s, torque_ff=0.0, dtype='float64')"
)]
fn can_set_input_vel<'py>(
    py: Python<'py>,
    node: &Bound<'py, PyAny>,
    wheel_rad_s: f64,
    torque_ff: f64,
    dtype: crate::dtype::Dtype,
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
    arbitration_id: &Bound<'py, PyAny>,
    data: &[u8],
    is_remote: bool,
    is_extended: bool,
) -> PyResult<(u8, &'static str, bool, Bound<'py, PyDict>)> {
    let arbitration_id: u32 = int_arg(arbitration_id, "arbitration_id", "0..=0xFFFFFFFF")?;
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

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("CanCodecError", m.py().get_type::<CanCodecError>())?;
    m.add_function(wrap_pyfunction!(can_encode, m)?)?;
    m.add_function(wrap_pyfunction!(can_set_input_vel, m)?)?;
    m.add_function(wrap_pyfunction!(can_decode, m)?)?;
    m.add_function(wrap_pyfunction!(can_messages, m)?)?;
    m.add_function(wrap_pyfunction!(can_layout, m)?)?;
    m.add_function(wrap_pyfunction!(can_enums, m)?)?;
    Ok(())
}
