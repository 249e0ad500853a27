//! The core's descriptors across the boundary: one generic constructor per
//! family (`Law.make(kind, **params)`) and one description of every kind.
//!
//! Why: the Python package derives its constructors, CLI names, defaults,
//! the reference's validation and the tests' strategies from these, so a
//! kind the core gains is reachable from Python without a line here. The
//! binding only converts: each argument to the shape the kind's spec names
//! (with an error naming it), then the core's `from_params`, which
//! validates.

use crate::args::{finite_n, flag, real};
use crate::classes::Gains;
use crate::errors::{parameter, parameter_obj, IntoPy};
use ddmr_core::descriptor::{DefaultValue, Describe, KindName, ParamSpec, Shape, Value};
use ddmr_core::ltv::{Axis, GainTable};
use ddmr_core::{Gains as CoreGains, Law as CoreLaw, Trajectory as CoreTrajectory};
use nalgebra::Matrix2x3;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// The keys an LTV gain table is given by (and `Law.params` shows it by).
pub const TABLE_KEYS: [&str; 7] = [
    "v_start", "v_step", "v_nodes", "w_start", "w_step", "w_nodes", "K",
];

/// One converted argument, owned so that a [`Value`] can borrow it.
#[allow(clippy::large_enum_variant)]
enum Owned {
    Scalar(f64),
    Pair([f64; 2]),
    Triple([f64; 3]),
    Flag(bool),
    Matrix(Matrix2x3<f64>),
    Gains(CoreGains<f64>),
    Table(GainTable<f64>),
}

impl Owned {
    fn value(&self) -> Value<'_, f64> {
        match self {
            Owned::Scalar(x) => Value::Scalar(*x),
            Owned::Pair(x) => Value::Pair(*x),
            Owned::Triple(x) => Value::Triple(*x),
            Owned::Flag(x) => Value::Flag(*x),
            Owned::Matrix(k) => Value::Matrix(k),
            Owned::Gains(g) => Value::Gains(g),
            Owned::Table(t) => Value::GainTable(t),
        }
    }

    fn of_default(d: DefaultValue) -> Self {
        match d {
            DefaultValue::Scalar(x) => Owned::Scalar(x),
            DefaultValue::Pair(x) => Owned::Pair(x),
            DefaultValue::Triple(x) => Owned::Triple(x),
            DefaultValue::Flag(x) => Owned::Flag(x),
        }
    }
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map_or_else(|_| "?".into(), |n| n.to_string())
}

/// A 2×3 matrix from two rows of three finite numbers.
fn matrix(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Matrix2x3<f64>> {
    let rows: Vec<Bound<'_, PyAny>> = obj.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "{name} must be a 2×3 matrix of finite numbers, got {obj}"
        ))
    })?;
    if rows.len() != 2 {
        return Err(PyValueError::new_err(format!(
            "{name} must be a 2×3 matrix of finite numbers, got {} rows",
            rows.len()
        )));
    }
    let [a, b] = [
        finite_n::<3>(&rows[0], name)?,
        finite_n::<3>(&rows[1], name)?,
    ];
    Ok(Matrix2x3::new(a[0], a[1], a[2], b[0], b[1], b[2]))
}

/// A gain table from its grid and gains, given by [`TABLE_KEYS`].
fn table<'py>(get: &dyn Fn(&str) -> Option<Bound<'py, PyAny>>) -> PyResult<GainTable<f64>> {
    let need = |key: &str| {
        get(key).ok_or_else(|| {
            parameter(
                format!("an LTV gain table needs {key}"),
                key,
                "given",
                None,
                None,
            )
        })
    };
    let axis = |p: &str| -> PyResult<Axis<f64>> {
        let n = need(&format!("{p}_nodes"))?;
        Ok(Axis {
            start: real(&need(&format!("{p}_start"))?, &format!("{p}_start"))?,
            step: real(&need(&format!("{p}_step"))?, &format!("{p}_step"))?,
            n: n.extract().map_err(|_| {
                PyTypeError::new_err(format!("{p}_nodes must be an int, got {}", type_name(&n)))
            })?,
        })
    };
    let (v, w) = (axis("v")?, axis("w")?);
    let k: Vec<Matrix2x3<f64>> = need("K")?
        .try_iter()?
        .map(|m| matrix(&m?, "K"))
        .collect::<PyResult<_>>()?;
    GainTable::new(v, w, &k).py()
}

/// `obj` in the shape `spec` names, or an error naming the parameter.
fn convert(spec: &ParamSpec, obj: &Bound<'_, PyAny>) -> PyResult<Owned> {
    let name = spec.name;
    Ok(match spec.shape {
        Shape::Scalar => Owned::Scalar(real(obj, name)?),
        Shape::Pair => Owned::Pair(finite_n::<2>(obj, name)?),
        Shape::Triple => Owned::Triple(finite_n::<3>(obj, name)?),
        Shape::Flag => Owned::Flag(flag(obj, name)?),
        Shape::Matrix => Owned::Matrix(matrix(obj, name)?),
        Shape::Gains => Owned::Gains(
            obj.cast::<Gains>()
                .map_err(|_| {
                    PyTypeError::new_err(format!(
                        "{name} must be a ddmr.Gains, got {}",
                        type_name(obj)
                    ))
                })?
                .get()
                .0,
        ),
        Shape::GainTable => unreachable!("a gain table is read from its keys"),
    })
}

/// The value of `kind` from its arguments, looked up by name (`get`); an
/// argument not given takes the spec's default, or is an error naming it.
pub fn build<'py, D: Describe<f64>>(
    kind: D::Kind,
    get: &dyn Fn(&str) -> Option<Bound<'py, PyAny>>,
) -> PyResult<D> {
    let spec = D::spec(kind);
    let mut owned = Vec::with_capacity(spec.len());
    for s in spec {
        let v = if s.shape == Shape::GainTable {
            Owned::Table(table(get)?)
        } else {
            match (get(s.name), s.default) {
                (Some(obj), _) => convert(s, &obj)?,
                (None, Some(d)) => Owned::of_default(d),
                (None, None) => {
                    return Err(parameter(
                        format!("{} needs {} ({})", kind.name(), s.name, s.allowed.words()),
                        s.name,
                        s.allowed.words(),
                        None,
                        None,
                    ))
                }
            }
        };
        owned.push(v);
    }
    let mut values = [None; ddmr_core::descriptor::MAX_PARAMS];
    for (slot, o) in values.iter_mut().zip(&owned) {
        *slot = Some(o.value());
    }
    D::from_params(kind, &values).py()
}

/// [`build`] from positional arguments in the spec's order (an argument
/// not passed, `None` here, takes the default; a Python `None` passed for a
/// parameter with no default is refused by its conversion), for the named
/// constructors (`Gains.explicit(k1, k2, k3)`).
pub fn positional<'py, D: Describe<f64>>(
    kind: D::Kind,
    args: &[Option<&Bound<'py, PyAny>>],
) -> PyResult<D> {
    let spec = D::spec(kind);
    build(kind, &|name| {
        let i = spec.iter().position(|s| s.name == name)?;
        args.get(i).copied().flatten().cloned()
    })
}

/// The names a caller may pass for `spec` (a gain table by its keys).
fn keys(spec: &[ParamSpec]) -> Vec<&'static str> {
    spec.iter()
        .flat_map(|s| match s.shape {
            Shape::GainTable => TABLE_KEYS.to_vec(),
            _ => vec![s.name],
        })
        .collect()
}

/// `Family.make(kind, **params)`: the kind by its name, every parameter by
/// its name; unknown kinds and parameters are refused by name.
pub fn make<'py, D: Describe<f64>>(
    kind: &Bound<'py, PyAny>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<D> {
    let names: Vec<&str> = <D::Kind as KindName>::ALL
        .iter()
        .map(|k| k.name())
        .collect();
    let k = kind
        .extract::<String>()
        .ok()
        .and_then(|s| <D::Kind as KindName>::from_name(&s));
    let Some(k) = k else {
        let allowed = format!("one of {}", names.join(", "));
        return Err(parameter_obj(
            format!("kind must be {allowed}, got {}", kind.repr()?),
            "kind",
            &allowed,
            kind,
        ));
    };
    let accepted = keys(D::spec(k));
    if let Some(p) = params {
        for key in p.keys() {
            let key: String = key.extract()?;
            if !accepted.contains(&key.as_str()) {
                let allowed = format!("one of {}", accepted.join(", "));
                return Err(parameter(
                    format!("{} takes {}, not {key}", k.name(), accepted.join(", ")),
                    &key,
                    &allowed,
                    None,
                    None,
                ));
            }
        }
    }
    build(k, &|name| p_get(params, name))
}

fn p_get<'py>(params: Option<&Bound<'py, PyDict>>, name: &str) -> Option<Bound<'py, PyAny>> {
    params?.get_item(name).ok().flatten()
}

/// A default as plain Python data.
fn default_obj<'py>(py: Python<'py>, d: Option<DefaultValue>) -> PyResult<Bound<'py, PyAny>> {
    Ok(match d {
        None => py.None().into_bound(py),
        Some(DefaultValue::Scalar(x)) => x.into_pyobject(py)?.into_any(),
        Some(DefaultValue::Pair([x, y])) => (x, y).into_pyobject(py)?.into_any(),
        Some(DefaultValue::Triple([x, y, z])) => (x, y, z).into_pyobject(py)?.into_any(),
        Some(DefaultValue::Flag(b)) => b.into_pyobject(py)?.to_owned().into_any(),
    })
}

/// `{kind: [{name, shape, allowed, words, default}, ...]}` for one family.
fn family<'py, D: Describe<f64>>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    for &k in <D::Kind as KindName>::ALL {
        let list = PyList::empty(py);
        for s in D::spec(k) {
            let d = PyDict::new(py);
            d.set_item("name", s.name)?;
            d.set_item("shape", s.shape.name())?;
            d.set_item("allowed", s.allowed.name())?;
            d.set_item("words", s.allowed.words())?;
            d.set_item("default", default_obj(py, s.default)?)?;
            list.append(d)?;
        }
        out.set_item(k.name(), list)?;
    }
    Ok(out)
}

/// describe() -> dict
///
/// Every kind of every family the core has, as plain data:
/// {"gains" | "law" | "trajectory": {kind: [parameter, ...]}}, each
/// parameter a dict with its name (the constructor's argument), shape
/// ("scalar", "pair", "triple", "flag", "matrix", "gains", "gain_table"),
/// allowed range ("finite", "positive", "fraction", ...), the range in words
/// (as a ParameterError's allowed field says it) and its default (None if
/// it has none). Kinds and parameters in the core's order.
#[pyfunction]
fn describe(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("gains", family::<CoreGains<f64>>(py)?)?;
    d.set_item("law", family::<CoreLaw<f64>>(py)?)?;
    d.set_item("trajectory", family::<CoreTrajectory<f64>>(py)?)?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(describe, m)?)?;
    Ok(())
}
