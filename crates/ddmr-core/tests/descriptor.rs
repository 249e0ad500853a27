//! The descriptors tell the truth: every kind has one, the parameters give
//! the value back through its constructor, a value's parameters are what its
//! kind's spec describes, every default is a value the constructor accepts,
//! and each stated range is the range that constructor enforces.

use ddmr_core::descriptor::{Allowed, Describe, KindName, Value, MAX_PARAMS};
use ddmr_core::ltv::{Axis, GainTable};
use ddmr_core::{Error, Gains, Law, Pose, Trajectory};
use nalgebra::Matrix2x3;

fn hand_gains() -> [Gains<f64>; 3] {
    [
        Gains::explicit(2.4, 0.8, 2.4).unwrap(),
        Gains::pole_placement_with_guard(0.6, 2.0, 1e-3).unwrap(),
        Gains::scheduled(0.9, 85.0).unwrap(),
    ]
}

fn table() -> GainTable<f64> {
    let k = [Matrix2x3::new(1.0, 0.0, 0.0, 0.0, 2.0, 3.0); 4];
    let axis = |start, n| Axis {
        start,
        step: 0.1,
        n,
    };
    GainTable::new(axis(-0.2, 2), axis(-1.0, 2), &k).unwrap()
}

fn hand_laws() -> [Law<f64>; 5] {
    [
        Law::Linear(hand_gains()[1]),
        Law::kanayama(10.0, 64.0, 16.0).unwrap(),
        Law::ramsete(2.0, 0.7).unwrap(),
        Law::matrix_gain(Matrix2x3::new(1.5, 0.3, -0.2, 0.1, 4.0, 2.5)).unwrap(),
        Law::Ltv(table()),
    ]
}

fn hand_trajectories() -> [Trajectory<f64>; 4] {
    [
        Trajectory::constant(0.1, -0.2, Pose::new(1.0, 2.0, 0.5)).unwrap(),
        Trajectory::circle(1.5, -0.2, 0.3, -0.4, 0.7, true).unwrap(),
        Trajectory::figure_eight(1.1, 0.9, 0.7, 0.5, 30.0).unwrap(),
        Trajectory::lemniscate(1.0, 40.0, 0.2, -0.1).unwrap(),
    ]
}

/// The hand-written samples, and one value of each kind whose every
/// parameter has a default, built from its defaults: a kind with defaults
/// needs no sample written here (one without gets "no sample of kind").
fn with_defaults<D: Describe<f64>>(hand: impl IntoIterator<Item = D>) -> Vec<D> {
    let mut out: Vec<D> = hand.into_iter().collect();
    for &k in <D::Kind as KindName>::ALL {
        let spec = D::spec(k);
        if spec.iter().all(|p| p.default.is_some()) {
            let mut values = [None; MAX_PARAMS];
            for (v, p) in values.iter_mut().zip(spec) {
                *v = p.default.map(|d| d.value());
            }
            match D::from_params(k, &values) {
                Ok(d) => out.push(d),
                Err(e) => panic!("{}: its defaults are refused: {e:?}", k.name()),
            }
        }
    }
    out
}

fn gains() -> Vec<Gains<f64>> {
    with_defaults(hand_gains())
}

fn laws() -> Vec<Law<f64>> {
    with_defaults(hand_laws())
}

fn trajectories() -> Vec<Trajectory<f64>> {
    with_defaults(hand_trajectories())
}

/// Every kind of the family occurs among `samples` (a new kind without a
/// sample fails), and each sample comes back from its own parameters.
fn complete_and_round_trips<D: Describe<f64> + PartialEq + core::fmt::Debug>(samples: &[D]) {
    let kinds: Vec<_> = samples.iter().map(Describe::kind).collect();
    for k in <D::Kind as KindName>::ALL {
        assert!(kinds.contains(k), "no sample of kind {}", k.name());
        assert_eq!(<D::Kind as KindName>::from_name(k.name()), Some(*k));
    }
    for s in samples {
        let all = <D::Kind as KindName>::ALL;
        assert!(
            all.contains(&s.kind()),
            "{:?} is missing from ALL",
            s.kind()
        );
        let p = s.params();
        assert!(p.len() <= MAX_PARAMS);
        let names: Vec<_> = p.iter().map(|p| p.name).collect();
        let mut unique = names.clone();
        unique.dedup();
        assert_eq!(names, unique, "repeated parameter name");
        assert_eq!(D::from_params(s.kind(), &p.values()).as_ref(), Ok(s));
    }
}

/// Each sample's parameters are its kind's spec: the same names, in the
/// same order, with the spec's shapes and ranges; every kind's spec has
/// distinct names and fits in [`MAX_PARAMS`].
fn params_follow_the_spec<D: Describe<f64>>(samples: &[D]) {
    for k in <D::Kind as KindName>::ALL {
        let spec = D::spec(*k);
        assert!(spec.len() <= MAX_PARAMS, "{}", k.name());
        for (i, a) in spec.iter().enumerate() {
            assert!(
                spec[..i].iter().all(|b| b.name != a.name),
                "{}: {} twice",
                k.name(),
                a.name
            );
        }
    }
    for s in samples {
        let spec = D::spec(s.kind());
        let p = s.params();
        assert_eq!(p.len(), spec.len(), "{}", s.kind().name());
        for (param, described) in p.iter().zip(spec) {
            assert_eq!(param.name, described.name);
            assert_eq!(param.value.shape(), described.shape, "{}", param.name);
            assert_eq!(param.allowed, described.allowed, "{}", param.name);
        }
    }
}

#[test]
fn every_value_has_the_parameters_its_kind_describes() {
    params_follow_the_spec(&gains());
    params_follow_the_spec(&laws());
    params_follow_the_spec(&trajectories());
}

/// Every default has its parameter's shape and is accepted by the kind's
/// constructor: put into a sample in place of the sample's value, and (for
/// a kind whose every parameter has one) all together.
fn defaults_are_accepted<D: Describe<f64> + core::fmt::Debug>(samples: &[D]) {
    for s in samples {
        let kind = s.kind();
        let spec = D::spec(kind);
        let mut all = [None; MAX_PARAMS];
        for (i, described) in spec.iter().enumerate() {
            let Some(d) = described.default else {
                continue;
            };
            assert_eq!(d.shape(), described.shape, "{}", described.name);
            let mut values = s.params().values();
            values[i] = Some(d.value());
            all[i] = Some(d.value());
            assert!(
                D::from_params(kind, &values).is_ok(),
                "{} = {d:?}",
                described.name
            );
        }
        if spec.iter().all(|p| p.default.is_some()) {
            assert!(D::from_params(kind, &all).is_ok(), "{}", kind.name());
        }
    }
}

#[test]
fn every_default_is_a_value_the_constructor_accepts() {
    defaults_are_accepted(&gains());
    defaults_are_accepted(&laws());
    defaults_are_accepted(&trajectories());
}

#[test]
fn every_kind_is_described_and_rebuilt_from_its_params() {
    complete_and_round_trips(&gains());
    complete_and_round_trips(&laws());
    complete_and_round_trips(&trajectories());
}

/// A value just outside `allowed` (for each component of a pair or triple).
fn outside(allowed: Allowed) -> Option<f64> {
    match allowed {
        Allowed::Finite => Some(f64::NAN),
        Allowed::Positive => Some(0.0),
        Allowed::Fraction => Some(1.0 + f64::EPSILON),
        Allowed::Flag | Allowed::Gains | Allowed::GainTable => None,
    }
}

/// Each number parameter, set just outside the range its kind's spec
/// states, is refused by the constructor with that range's words and the
/// parameter's name (a pair's or triple's component as `name.x`, `name.y`,
/// `name.theta`).
fn ranges_are_enforced<D: Describe<f64>>(samples: &[D]) {
    for s in samples {
        let p = s.params();
        let spec = D::spec(s.kind());
        for (i, (param, described)) in p.iter().zip(spec).enumerate() {
            let Some(bad) = outside(described.allowed) else {
                continue;
            };
            let variants: Vec<Value<'_, f64>> = match param.value {
                Value::Scalar(_) => vec![Value::Scalar(bad)],
                Value::Pair([x, y]) => vec![Value::Pair([bad, y]), Value::Pair([x, bad])],
                Value::Triple([x, y, t]) => vec![
                    Value::Triple([bad, y, t]),
                    Value::Triple([x, bad, t]),
                    Value::Triple([x, y, bad]),
                ],
                Value::Matrix(_) => continue, // checked in laws.rs (every entry finite)
                _ => unreachable!("a number parameter"),
            };
            for v in variants {
                let mut values = p.values();
                values[i] = Some(v);
                match D::from_params(s.kind(), &values) {
                    Err(Error::InvalidParameter { name, allowed, .. }) => {
                        assert!(name.starts_with(param.name), "{name} for {}", param.name);
                        assert_eq!(allowed, described.allowed.words(), "{name}");
                    }
                    other => panic!("{} = {bad}: {:?}", param.name, other.is_ok()),
                }
            }
        }
    }
}

#[test]
fn stated_ranges_are_the_constructors_ranges() {
    ranges_are_enforced(&gains());
    ranges_are_enforced(&laws());
    ranges_are_enforced(&trajectories());
}

#[test]
fn a_list_for_another_kind_is_refused_by_name() {
    let circle = trajectories()[1];
    let err = Trajectory::from_params(
        ddmr_core::TrajectoryKind::Constant,
        &circle.params().values(),
    );
    assert!(matches!(
        err,
        Err(Error::InvalidParameter { name: "params", .. })
    ));
    let lemniscate = trajectories()[3];
    let err = Trajectory::from_params(
        ddmr_core::TrajectoryKind::FigureEight,
        &lemniscate.params().values(),
    );
    assert!(matches!(err, Err(Error::InvalidParameter { .. })));
}

/// With every number parameter outside its range at once, the constructor
/// names the first one its kind's spec lists (a pair's or triple's first
/// component): constructors check in the spec's order, which the NumPy
/// reference, checking by the spec, relies on to raise the same error.
fn checked_in_the_specs_order<D: Describe<f64>>(samples: &[D]) {
    for s in samples {
        let spec = D::spec(s.kind());
        let mut values = s.params().values();
        let mut first = None;
        for (i, d) in spec.iter().enumerate() {
            let Some(bad) = outside(d.allowed) else {
                continue;
            };
            let v = match values[i] {
                Some(Value::Scalar(_)) => Value::Scalar(bad),
                Some(Value::Pair(_)) => Value::Pair([bad; 2]),
                Some(Value::Triple(_)) => Value::Triple([bad; 3]),
                _ => continue,
            };
            values[i] = Some(v);
            first.get_or_insert(d.name);
        }
        let Some(first) = first else {
            continue;
        };
        match D::from_params(s.kind(), &values) {
            Err(Error::InvalidParameter { name, .. }) => {
                assert!(
                    name.starts_with(first),
                    "{name}, not {first}, refused first"
                );
                assert!(!name.ends_with(".y") && !name.ends_with(".theta"), "{name}");
            }
            other => panic!("{}: {:?}", s.kind().name(), other.is_ok()),
        }
    }
}

#[test]
fn constructors_check_in_the_specs_order() {
    checked_in_the_specs_order(&gains());
    checked_in_the_specs_order(&laws());
    checked_in_the_specs_order(&trajectories());
}
