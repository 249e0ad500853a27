//! What a law, a gain form or a trajectory is made of, as data: its kind,
//! the static description of the kind's parameters (name, shape, allowed
//! range, default) and a value's parameters.
//!
//! Why: the binding's generic constructors and `kind`/`params`, the Python
//! tables (CLI names, defaults, the reference's validation, test
//! strategies), the parity matrix and the firmware's generated matrix all
//! need to walk every variant. Without a descriptor each of them repeats a
//! `match` (or a list of names and ranges) that falls silently behind when
//! a variant is added; with one, the compiler points at the three places a
//! new variant must fill in ([`Describe::spec`], [`Describe::params`] and
//! [`Describe::from_params`]) and everything else follows from the data.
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

/// A family's kinds: the enum, its [`KindName::ALL`] and each kind's name,
/// from one list, so that a kind cannot be declared and left out of `ALL`.
macro_rules! kinds {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident {
            $($(#[$vmeta:meta])* $variant:ident = $text:literal,)+
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        $vis enum $name {
            $($(#[$vmeta])* $variant,)+
        }

        impl $crate::descriptor::KindName for $name {
            const ALL: &'static [Self] = &[$($name::$variant,)+];

            fn name(self) -> &'static str {
                match self {
                    $($name::$variant => $text,)+
                }
            }
        }
    };
}
pub(crate) use kinds;

/// The range a parameter must lie in, as the constructors check it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Allowed {
    /// Any finite number (each component, for a pair or a triple).
    Finite,
    /// Finite and strictly positive (each component).
    Positive,
    /// A fraction of a whole: in (0, 1] (a damping ratio, a share of the
    /// wheel limit).
    Fraction,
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
            Allowed::Fraction => "in (0, 1]",
            Allowed::Flag => "true or false",
            Allowed::Gains => "a gain form of the paper's law",
            Allowed::GainTable => "a gain table with finite gains and steps > 0",
        }
    }

    /// `x` if it lies in this range, else the error naming `name` and the
    /// range in [`Allowed::words`]: the one check behind every scalar
    /// parameter's constructor and [`Describe::from_params`], so that a
    /// kind whose parameters need no more than their stated ranges needs
    /// no constructor of its own. The ranges of non-scalar values (a flag,
    /// a gain form, a table) are their own constructors' and pass here.
    ///
    /// ```
    /// use ddmr_core::descriptor::Allowed;
    /// assert_eq!(Allowed::Fraction.check("zeta", 0.9), Ok(0.9));
    /// let e = Allowed::Positive.check("k1", 0.0_f32).unwrap_err();
    /// assert_eq!(e.to_string(), "k1 must be finite and > 0, got 0");
    /// ```
    pub fn check<T: Real>(self, name: &'static str, x: T) -> Result<T, Error> {
        let ok = match self {
            Allowed::Finite => x.finite(),
            Allowed::Positive => x.finite() && x > T::ZERO,
            Allowed::Fraction => x.finite() && x > T::ZERO && x <= T::ONE,
            Allowed::Flag | Allowed::Gains | Allowed::GainTable => true,
        };
        if ok {
            Ok(x)
        } else {
            Err(Error::invalid(name, self.words(), x.widen()))
        }
    }
}

/// The shape of a parameter's value: which [`Value`] variant it takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// [`Value::Scalar`].
    Scalar,
    /// [`Value::Pair`].
    Pair,
    /// [`Value::Triple`].
    Triple,
    /// [`Value::Flag`].
    Flag,
    /// [`Value::Matrix`].
    Matrix,
    /// [`Value::Gains`].
    Gains,
    /// [`Value::GainTable`].
    GainTable,
}

impl Shape {
    /// The shape's stable name, as the binding's description spells it.
    pub const fn name(self) -> &'static str {
        match self {
            Shape::Scalar => "scalar",
            Shape::Pair => "pair",
            Shape::Triple => "triple",
            Shape::Flag => "flag",
            Shape::Matrix => "matrix",
            Shape::Gains => "gains",
            Shape::GainTable => "gain_table",
        }
    }
}

impl Allowed {
    /// The range's stable name (`"positive"`), for code that checks or
    /// draws values by range rather than printing it.
    pub const fn name(self) -> &'static str {
        match self {
            Allowed::Finite => "finite",
            Allowed::Positive => "positive",
            Allowed::Fraction => "fraction",
            Allowed::Flag => "flag",
            Allowed::Gains => "gains",
            Allowed::GainTable => "gain_table",
        }
    }
}

/// A parameter's default, in `f64` as a Python caller or a file gives it
/// (rounded to the run's type, and validated there, like any value).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DefaultValue {
    /// One number.
    Scalar(f64),
    /// A pair.
    Pair([f64; 2]),
    /// A triple.
    Triple([f64; 3]),
    /// A yes/no choice.
    Flag(bool),
}

impl DefaultValue {
    /// The default as a [`Value`] of type `T` (each number rounded once).
    pub fn value<T: Real>(self) -> Value<'static, T> {
        let c = T::of_f64;
        match self {
            DefaultValue::Scalar(x) => Value::Scalar(c(x)),
            DefaultValue::Pair([x, y]) => Value::Pair([c(x), c(y)]),
            DefaultValue::Triple([x, y, z]) => Value::Triple([c(x), c(y), c(z)]),
            DefaultValue::Flag(b) => Value::Flag(b),
        }
    }

    /// The shape the default has.
    pub const fn shape(self) -> Shape {
        match self {
            DefaultValue::Scalar(_) => Shape::Scalar,
            DefaultValue::Pair(_) => Shape::Pair,
            DefaultValue::Triple(_) => Shape::Triple,
            DefaultValue::Flag(_) => Shape::Flag,
        }
    }
}

/// The static description of one parameter of a kind: what a caller may
/// pass, known from the kind alone (no value needed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSpec {
    /// The constructor's argument name.
    pub name: &'static str,
    /// The shape of its value.
    pub shape: Shape,
    /// Where the value must lie (what the kind's constructor enforces).
    pub allowed: Allowed,
    /// The value a caller who omits it gets, if the kind has one.
    pub default: Option<DefaultValue>,
}

impl ParamSpec {
    /// A parameter without a default.
    pub const fn new(name: &'static str, shape: Shape, allowed: Allowed) -> Self {
        ParamSpec {
            name,
            shape,
            allowed,
            default: None,
        }
    }

    /// The same parameter with a default.
    pub const fn or(self, default: DefaultValue) -> Self {
        ParamSpec {
            default: Some(default),
            ..self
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

impl<T> Value<'_, T> {
    /// The value's shape.
    pub const fn shape(&self) -> Shape {
        match self {
            Value::Scalar(_) => Shape::Scalar,
            Value::Pair(_) => Shape::Pair,
            Value::Triple(_) => Shape::Triple,
            Value::Flag(_) => Shape::Flag,
            Value::Matrix(_) => Shape::Matrix,
            Value::Gains(_) => Shape::Gains,
            Value::GainTable(_) => Shape::GainTable,
        }
    }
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
    /// The values of the parameters `spec` describes, in its order: each
    /// value takes its name and range from the spec, so they are stated
    /// once. At most [`MAX_PARAMS`]; a list whose length or shapes differ
    /// from the spec's is a programming error caught by the core's tests.
    pub fn of<const N: usize>(spec: &'static [ParamSpec], values: [Value<'a, T>; N]) -> Self {
        const { assert!(N <= MAX_PARAMS) };
        debug_assert_eq!(spec.len(), N, "a value for each described parameter");
        let mut out = Params {
            items: [None; MAX_PARAMS],
            len: N,
        };
        for ((slot, v), s) in out.items.iter_mut().zip(values).zip(spec) {
            *slot = Some(Param {
                name: s.name,
                value: v,
                allowed: s.allowed,
            });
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

    /// The parameters every value of `kind` has, in the constructor's
    /// argument order, with their shapes, ranges and defaults.
    fn spec(kind: Self::Kind) -> &'static [ParamSpec];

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
    spec: &'static [ParamSpec],
}

impl<'s, 'a, T: Real> Args<'s, 'a, T> {
    /// The values of a kind described by `spec`; more or fewer is an error
    /// (a list built for another kind).
    pub(crate) fn new(
        values: &'s [Option<Value<'a, T>>],
        spec: &'static [ParamSpec],
    ) -> Result<Self, Error> {
        let given = values.iter().flatten().count();
        if given != spec.len() {
            return Err(Error::invalid(
                "params",
                "as many as the kind's descriptor lists",
                given as f64,
            ));
        }
        Ok(Args { values, spec })
    }

    fn get(&self, i: usize) -> Option<Value<'a, T>> {
        self.values.get(i).copied().flatten()
    }

    fn name(&self, i: usize) -> &'static str {
        self.spec.get(i).map_or("params", |s| s.name)
    }

    fn shape(name: &'static str, what: &'static str) -> Error {
        Error::invalid(name, what, f64::NAN)
    }

    /// The `i`-th value as a number, for the kind's constructor to check.
    pub(crate) fn scalar(&self, i: usize) -> Result<T, Error> {
        match self.get(i) {
            Some(Value::Scalar(x)) => Ok(x),
            _ => Err(Self::shape(self.name(i), "a number")),
        }
    }

    /// The `i`-th value as a number in its stated range
    /// ([`Allowed::check`]): a kind whose parameters are numbers in their
    /// stated ranges needs no constructor of its own, its `from_params`
    /// arm builds the variant from these (in the spec's order, so that the
    /// first parameter out of range is the one named).
    pub(crate) fn number(&self, i: usize) -> Result<T, Error> {
        let x = self.scalar(i)?;
        self.spec[i].allowed.check(self.name(i), x)
    }

    /// The `i`-th value as a pair; its components' ranges are its kind's
    /// constructor's to check, which names them (`center.x`).
    pub(crate) fn pair(&self, i: usize) -> Result<[T; 2], Error> {
        match self.get(i) {
            Some(Value::Pair(x)) => Ok(x),
            _ => Err(Self::shape(self.name(i), "a pair of numbers")),
        }
    }

    /// The `i`-th value as a triple; as [`Args::pair`].
    pub(crate) fn triple(&self, i: usize) -> Result<[T; 3], Error> {
        match self.get(i) {
            Some(Value::Triple(x)) => Ok(x),
            _ => Err(Self::shape(self.name(i), "three numbers")),
        }
    }

    pub(crate) fn flag(&self, i: usize) -> Result<bool, Error> {
        match self.get(i) {
            Some(Value::Flag(x)) => Ok(x),
            _ => Err(Self::shape(self.name(i), "true or false")),
        }
    }

    pub(crate) fn matrix(&self, i: usize) -> Result<Matrix2x3<T>, Error> {
        match self.get(i) {
            Some(Value::Matrix(x)) => Ok(*x),
            _ => Err(Self::shape(self.name(i), "a 2×3 matrix")),
        }
    }

    pub(crate) fn gains(&self, i: usize) -> Result<Gains<T>, Error> {
        match self.get(i) {
            Some(Value::Gains(x)) => Ok(*x),
            _ => Err(Self::shape(self.name(i), "a gain form")),
        }
    }

    pub(crate) fn table(&self, i: usize) -> Result<GainTable<T>, Error> {
        match self.get(i) {
            Some(Value::GainTable(x)) => Ok(*x),
            _ => Err(Self::shape(self.name(i), "a gain table")),
        }
    }
}

/// Shorthand for [`ParamSpec::new`], for the kinds' `spec` tables.
pub(crate) const fn param(name: &'static str, shape: Shape, allowed: Allowed) -> ParamSpec {
    ParamSpec::new(name, shape, allowed)
}

/// One parameter value of a [`Spec`], in the shape of a [`Value`], written
/// as a constant (a nested gain form by reference).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Arg {
    /// A number.
    S(f64),
    /// A pair.
    P([f64; 2]),
    /// A triple.
    T([f64; 3]),
    /// A flag.
    F(bool),
    /// A 2×3 matrix, by rows.
    M([[f64; 3]; 2]),
    /// A nested descriptor (the linear law's gain form).
    G(&'static Spec),
}

/// A law's, gain form's or trajectory's kind and parameter values as
/// constants: what a generated firmware configuration holds in flash, so
/// that the firmware rebuilds (and validates) the value with the kind's own
/// constructor ([`Spec::build`]). Why here: both firmware crates and their
/// generators share it, and it is the descriptor's own data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spec {
    /// The kind's name, as [`KindName::name`] spells it.
    pub kind: &'static str,
    /// Its parameter values, in the descriptor's order.
    pub args: &'static [Arg],
}

impl Spec {
    /// The value this describes, rebuilt by [`Describe::from_params`]; an
    /// unknown kind or too many values is an [`Error`] naming `kind`.
    ///
    /// ```
    /// use ddmr_core::descriptor::{Arg, Spec};
    /// use ddmr_core::Trajectory;
    /// const LINE: Spec = Spec { kind: "constant", args: &[Arg::S(0.1), Arg::S(0.0), Arg::T([0.0; 3])] };
    /// let t: Trajectory<f64> = LINE.build().unwrap();
    /// assert_eq!(t.sample(1.0).pose.x, 0.1);
    /// ```
    pub fn build<D: Describe<f64>>(&self) -> Result<D, Error> {
        let bad = || Error::invalid("kind", "a kind of the core's descriptors", f64::NAN);
        let kind = D::Kind::from_name(self.kind).ok_or_else(bad)?;
        if self.args.len() > MAX_PARAMS {
            return Err(bad());
        }
        // Matrices and gain forms are passed by reference: built here first.
        let mut mats = [Matrix2x3::zeros(); MAX_PARAMS];
        let mut gains: [Option<Gains<f64>>; MAX_PARAMS] = [None; MAX_PARAMS];
        for (i, a) in self.args.iter().enumerate() {
            match a {
                Arg::M(k) => mats[i] = matrix_of_rows(k),
                Arg::G(g) => gains[i] = Some(g.build::<Gains<f64>>()?),
                _ => {}
            }
        }
        let mut values: [Option<Value<'_, f64>>; MAX_PARAMS] = [None; MAX_PARAMS];
        for (i, a) in self.args.iter().enumerate() {
            values[i] = Some(match a {
                Arg::S(x) => Value::Scalar(*x),
                Arg::P(p) => Value::Pair(*p),
                Arg::T(t) => Value::Triple(*t),
                Arg::F(f) => Value::Flag(*f),
                Arg::M(_) => Value::Matrix(&mats[i]),
                Arg::G(_) => Value::Gains(gains[i].as_ref().ok_or_else(bad)?),
            });
        }
        D::from_params(kind, &values)
    }
}

/// A 2×3 matrix from its rows.
pub fn matrix_of_rows(k: &[[f64; 3]; 2]) -> Matrix2x3<f64> {
    Matrix2x3::new(k[0][0], k[0][1], k[0][2], k[1][0], k[1][1], k[1][2])
}

/// `kind:a,b,…` with each argument as Rust prints it (shortest round trip),
/// pairs and triples joined by `/`, a nested gain form as `(kind:…)`: what a
/// firmware says it runs, compared by the tests with the host's descriptors.
impl core::fmt::Display for Spec {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{}:", self.kind)?;
        for (i, a) in self.args.iter().enumerate() {
            if i > 0 {
                f.write_str(",")?;
            }
            match a {
                Arg::S(x) => write!(f, "{x:?}")?,
                Arg::P([a, b]) => write!(f, "{a:?}/{b:?}")?,
                Arg::T([a, b, c]) => write!(f, "{a:?}/{b:?}/{c:?}")?,
                Arg::F(b) => write!(f, "{b}")?,
                Arg::M(k) => write!(f, "{k:?}")?,
                Arg::G(g) => write!(f, "({g})")?,
            }
        }
        Ok(())
    }
}
