//! What a law, a gain form or a trajectory is made of, as data: its kind
//! and its parameters (name, value, allowed range).
//!
//! Why: the binding's `kind`/`params`, the Python registries, the parity
//! matrix and the firmware's generated matrix all need to walk every
//! variant. Without a descriptor each of them repeats a `match` (or a list
//! of names) that falls silently behind when a variant is added; with one,
//! the compiler points at the two places a new variant must fill in
//! ([`Describe::params`] and [`Describe::from_params`]) and everything else
//! follows from the data.
//!
//! Allocation-free: the parameters come in a fixed-capacity [`Params`]
//! that borrows the value it describes, so a firmware can walk them too.

use crate::error::Error;
use crate::gains::Gains;
use crate::ltv::GainTable;
use crate::real::Real;
use nalgebra::Matrix2x3;

/// The most parameters any kind has (a circle's five, with room for one more).
pub const MAX_PARAMS: usize = 6;

/// The closed list of a family's kinds, each with its stable name.
pub trait KindName: Copy + PartialEq + core::fmt::Debug + 'static {
    /// Every kind of the family, in declaration order.
    const ALL: &'static [Self];

    /// The name the Python API and the parity matrix use (`"figure_eight"`).
    fn name(self) -> &'static str;

    /// The kind called `name`, if there is one.
    fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|k| k.name() == name)
    }
}

/// The range a parameter must lie in, as the constructors check it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Allowed {
    /// Any finite number (each component, for a pair or a triple).
    Finite,
    /// Finite and strictly positive (each component).
    Positive,
    /// A damping ratio: in (0, 1].
    Damping,
    /// A yes/no choice.
    Flag,
    /// A gain form of the paper's law (see its own descriptor).
    Gains,
    /// An LTV gain table: every gain finite, the grid's steps > 0.
    GainTable,
}

impl Allowed {
    /// The range in the words of [`Error::InvalidParameter`]'s `allowed`.
    pub const fn words(self) -> &'static str {
        match self {
            Allowed::Finite => "finite",
            Allowed::Positive => "finite and > 0",
            Allowed::Damping => "in (0, 1]",
            Allowed::Flag => "true or false",
            Allowed::Gains => "a gain form of the paper's law",
            Allowed::GainTable => "a gain table with finite gains and steps > 0",
        }
    }
}

/// A parameter's value, in the shape the constructor takes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value<'a, T> {
    /// One number.
    Scalar(T),
    /// A pair, e.g. a centre (x, y).
    Pair([T; 2]),
    /// A triple, e.g. a pose (x, y, θ).
    Triple([T; 3]),
    /// A yes/no choice.
    Flag(bool),
    /// A 2×3 gain matrix (rows v, ω; columns e1, e2, e3).
    Matrix(&'a Matrix2x3<T>),
    /// A gain form of the paper's law.
    Gains(&'a Gains<T>),
    /// An LTV gain table.
    GainTable(&'a GainTable<T>),
}

/// One parameter: its name (as the Python constructor spells it), its value
/// and its allowed range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Param<'a, T> {
    /// The constructor's argument name.
    pub name: &'static str,
    /// The stored value.
    pub value: Value<'a, T>,
    /// Where the value must lie.
    pub allowed: Allowed,
}

/// Up to [`MAX_PARAMS`] parameters, in the constructor's argument order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params<'a, T> {
    items: [Option<Param<'a, T>>; MAX_PARAMS],
    len: usize,
}

impl<'a, T: Copy> Params<'a, T> {
    /// The parameters `items`, in order; at most [`MAX_PARAMS`] (a longer
    /// list is a programming error caught by the core's tests).
    pub fn of<const N: usize>(items: [Param<'a, T>; N]) -> Self {
        const { assert!(N <= MAX_PARAMS) };
        let mut out = Params {
            items: [None; MAX_PARAMS],
            len: N,
        };
        for (slot, p) in out.items.iter_mut().zip(items) {
            *slot = Some(p);
        }
        out
    }

    /// How many there are.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The parameters in order.
    pub fn iter(&self) -> impl Iterator<Item = Param<'a, T>> + '_ {
        self.items.iter().flatten().copied()
    }

    /// The values alone, in order: what [`Describe::from_params`] takes.
    pub fn values(&self) -> [Option<Value<'a, T>>; MAX_PARAMS] {
        self.items.map(|p| p.map(|p| p.value))
    }
}

/// A family whose kinds and parameters can be read and rebuilt as data.
pub trait Describe<T: Real>: Sized {
    /// The family's kinds.
    type Kind: KindName;

    /// This value's kind.
    fn kind(&self) -> Self::Kind;

    /// This value's parameters, by the constructor's argument names, in
    /// its argument order.
    fn params(&self) -> Params<'_, T>;

    /// The value of `kind` with these parameter values (in the order of
    /// [`Describe::params`]), validated by the kind's constructor:
    /// `from_params(x.kind(), &x.params().values())` gives `x` back.
    fn from_params(kind: Self::Kind, values: &[Option<Value<'_, T>>]) -> Result<Self, Error>;
}

/// The `i`-th value of a [`Describe::from_params`] list, in the shape the
/// kind expects, or an error naming the parameter.
pub(crate) struct Args<'s, 'a, T> {
    values: &'s [Option<Value<'a, T>>],
}

impl<'s, 'a, T: Real> Args<'s, 'a, T> {
    /// The values of a kind that takes `n` parameters; more or fewer is an
    /// error (a list built for another kind).
    pub(crate) fn new(values: &'s [Option<Value<'a, T>>], n: usize) -> Result<Self, Error> {
        let given = values.iter().flatten().count();
        if given != n {
            return Err(Error::invalid(
                "params",
                "as many as the kind's descriptor lists",
                given as f64,
            ));
        }
        Ok(Args { values })
    }

    fn get(&self, i: usize) -> Option<Value<'a, T>> {
        self.values.get(i).copied().flatten()
    }

    fn shape(name: &'static str, what: &'static str) -> Error {
        Error::invalid(name, what, f64::NAN)
    }

    pub(crate) fn scalar(&self, i: usize, name: &'static str) -> Result<T, Error> {
        match self.get(i) {
            Some(Value::Scalar(x)) => Ok(x),
            _ => Err(Self::shape(name, "a number")),
        }
    }

    pub(crate) fn pair(&self, i: usize, name: &'static str) -> Result<[T; 2], Error> {
        match self.get(i) {
            Some(Value::Pair(x)) => Ok(x),
            _ => Err(Self::shape(name, "a pair of numbers")),
        }
    }

    pub(crate) fn triple(&self, i: usize, name: &'static str) -> Result<[T; 3], Error> {
        match self.get(i) {
            Some(Value::Triple(x)) => Ok(x),
            _ => Err(Self::shape(name, "three numbers")),
        }
    }

    pub(crate) fn flag(&self, i: usize, name: &'static str) -> Result<bool, Error> {
        match self.get(i) {
            Some(Value::Flag(x)) => Ok(x),
            _ => Err(Self::shape(name, "true or false")),
        }
    }

    pub(crate) fn matrix(&self, i: usize, name: &'static str) -> Result<Matrix2x3<T>, Error> {
        match self.get(i) {
            Some(Value::Matrix(x)) => Ok(*x),
            _ => Err(Self::shape(name, "a 2×3 matrix")),
        }
    }

    pub(crate) fn gains(&self, i: usize, name: &'static str) -> Result<Gains<T>, Error> {
        match self.get(i) {
            Some(Value::Gains(x)) => Ok(*x),
            _ => Err(Self::shape(name, "a gain form")),
        }
    }

    pub(crate) fn table(&self, i: usize, name: &'static str) -> Result<GainTable<T>, Error> {
        match self.get(i) {
            Some(Value::GainTable(x)) => Ok(*x),
            _ => Err(Self::shape(name, "a gain table")),
        }
    }
}

/// Shorthand for a [`Param`].
pub(crate) const fn param<'a, T>(
    name: &'static str,
    value: Value<'a, T>,
    allowed: Allowed,
) -> Param<'a, T> {
    Param {
        name,
        value,
        allowed,
    }
}
