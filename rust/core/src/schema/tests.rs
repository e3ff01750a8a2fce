//! The schema against plain Rust values: paths, messages, defaults and the round trip.

use super::*;
use crate::controller::{self, DobSmcSpec, PidSpec};
use crate::error::CoreError;

fn map(pairs: &[(&str, Value)]) -> Value {
    Value::Map(
        pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect(),
    )
}

fn floats(v: &[f64]) -> Value {
    Value::List(v.iter().map(|&x| Value::Float(x)).collect())
}

#[test]
fn a_scalar_gain_is_spread_and_missing_keys_take_the_paper_s_values() {
    let spec: DobSmcSpec = read(&map(&[("k", Value::Int(5))]), "controller", &[]).unwrap();
    assert_eq!(spec.k, Diag3::repeat(5.0));
    assert_eq!(spec.epsilon, DobSmcSpec::default().epsilon);
    assert_eq!(spec.h.0[(1, 1)], crate::controller::dobsmc::H_PAPER);
}

#[test]
fn every_error_names_the_setting_and_the_entry() {
    let bad = map(&[("k", floats(&[1.0, f64::NAN, 1.0]))]);
    let e = read::<DobSmcSpec>(&bad, "controller", &[]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "controller.k[1]: expected a finite number, got nan"
    );
    let e = read::<DobSmcSpec>(&map(&[("k", Value::Bool(false))]), "controller", &[]);
    assert_eq!(
        e.unwrap_err(),
        CoreError::WrongType {
            name: "controller.k".into(),
            expected: "a scalar or 3 values".into(),
            got: "False".into(),
        }
    );
    let e = read::<DobSmcSpec>(&map(&[("kk", Value::Int(1))]), "controller", &[]);
    assert_eq!(
        e.unwrap_err().to_string(),
        "controller: unknown parameter 'kk'; expected k, epsilon, h, delta, d_hat0, form"
    );
    let e = read::<PidSpec>(&map(&[("derivative", Value::Int(1))]), "controller", &[]);
    assert_eq!(
        e.unwrap_err().to_string(),
        "controller.derivative: expected 'error' or 'measurement', got 1"
    );
    let rows = Value::List(vec![floats(&[1.0, 0.0, 0.0]), floats(&[0.0, 1.0])]);
    let e = read::<DobSmcSpec>(&map(&[("h", rows)]), "controller", &[]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "controller.h[1]: expected a row of 3 values, got 2 values"
    );
}

#[test]
fn the_kind_is_read_first_and_unknown_kinds_are_listed() {
    let e = controller::normalise(&map(&[("kind", Value::Str("lqr".into()))])).unwrap_err();
    assert_eq!(
        e.to_string(),
        "controller: unknown kind 'lqr'; expected 'dobsmc', 'pid', 'adsc', 'open_loop' or 'path_following'"
    );
    let e = controller::normalise(&map(&[])).unwrap_err();
    assert_eq!(e.to_string(), "controller: missing key 'kind'");
}

#[test]
fn normalised_settings_read_back_to_the_same_settings() {
    for kind in controller::KINDS {
        let written = controller::defaults(kind).unwrap();
        assert_eq!(controller::normalise(&written).unwrap(), written, "{kind}");
    }
    let h9 = floats(&[1.0, 0.5, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 3.0]);
    let v = map(&[("kind", Value::Str("dobsmc".into())), ("h", h9)]);
    let written = controller::normalise(&v).unwrap();
    let row0 = written.get("h").and_then(|h| match h {
        Value::List(rows) => rows.first().cloned(),
        _ => None,
    });
    assert_eq!(row0, Some(floats(&[1.0, 0.5, 0.0])));
}

#[test]
fn floats_print_as_python_prints_them() {
    let cases = [
        (1.0, "1.0"),
        (0.1309, "0.1309"),
        (1e-13, "1e-13"),
        (1e-5, "1e-05"),
        (1e16, "1e+16"),
        (-2.5e300, "-2.5e+300"),
        (123.0, "123.0"),
        (f64::NAN, "nan"),
        (f64::NEG_INFINITY, "-inf"),
    ];
    for (x, text) in cases {
        assert_eq!(py_float(x), text);
    }
    assert_eq!(crate::numfmt::sig3(1e13), "1e+13");
    assert_eq!(crate::numfmt::sig3(2.5e12), "2.5e+12");
    assert_eq!(crate::numfmt::sig3(1.23456e15), "1.23e+15");
}

#[test]
fn a_vessel_reads_as_its_parameters_and_names_a_misspelt_key() {
    let params = crate::vessel::VesselParams::cybership2();
    let mut written = write(&params);
    let v = crate::vessel::from_settings(&written, "vessel").unwrap();
    assert_eq!(v, crate::vessel::Vessel::new(params, "vessel").unwrap());
    if let Value::Map(pairs) = &mut written {
        pairs[0].0 = "mass".into();
    }
    let e = crate::vessel::from_settings(&written, "vessel")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("vessel: unknown parameter 'mass'; expected m, iz, xg"),
        "{e}"
    );
    let bad = map(&[("m", Value::Str("big".into()))]);
    assert_eq!(
        crate::vessel::from_settings(&bad, "controller model").unwrap_err(),
        CoreError::WrongType {
            name: "controller model.m".into(),
            expected: "a float".into(),
            got: "'big'".into(),
        }
    );
}
