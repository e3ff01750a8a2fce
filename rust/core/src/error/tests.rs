//! Unit tests of `error.rs` (a file of their own: the module stays under 800 lines).

use super::*;

#[test]
fn floats_print_short() {
    let cases = [
        (1e300, "1e300"),
        (1e-300, "1e-300"),
        (-2.5e-7, "-2.5e-7"),
        (1e16, "1e16"),
        (9999999999999998.0, "9999999999999998"),
        (0.0001, "0.0001"),
        (0.001, "0.001"),
        (2.0, "2"),
        (-12.5, "-12.5"),
        (0.0, "0"),
        (f64::INFINITY, "inf"),
        (f64::NAN, "NaN"),
    ];
    for (v, text) in cases {
        assert_eq!(short(v).to_string(), text);
    }
    let e = at_least("threads", 0, 1).unwrap_err();
    assert_eq!(
        e.to_string(),
        "threads: must be an integer >= 1 (and < 2**64), got 0"
    );
    assert_eq!(
        count_at_least("n", 0, 1).unwrap_err().to_string(),
        "n: must be >= 1, got 0"
    );
    let e = CoreError::NotPositive {
        name: "dt".into(),
        value: -1e300,
    };
    assert_eq!(e.to_string(), "dt must be > 0, got -1e300");
}

/// Errors of many kinds, as the core makes them.
fn samples() -> Vec<CoreError> {
    use CoreError as E;
    vec![
        positive("dt", -1.0).unwrap_err(),
        finite(format_args!("tau[{}, {}]", 2, 1), f64::NAN).unwrap_err(),
        E::Negative {
            name: "sampling.delay".into(),
            value: -1.0,
        },
        E::NotAbove {
            name: "max",
            value: 1.0,
            other: "min",
            bound: 2.0,
        },
        E::CountOutOfRange {
            name: "n",
            value: 9,
            lo: 1,
            hi: 3,
        },
        E::BadChannel {
            index: 1,
            channel: 4.0,
        },
        E::NotMultiple {
            name: "duration",
            value: 0.0015,
            unit: 0.001,
            unit_name: "dt",
            ratio: 1.5,
        },
        E::NoSubStep,
        E::DurationNotPositive { duration: 0.0 },
        E::PlantStepTooLong {
            dt: 1e300,
            max: 1e290,
            max_steps: 10,
        },
        E::SteppedAfterDivergence {
            plant: Some(3),
            time: 1.0,
            reason: "x".into(),
        },
        E::SteppedAfterDivergence {
            plant: None,
            time: 1.0,
            reason: "x".into(),
        },
        E::PerPlantCount {
            name: "tau",
            what: "forces",
            expected: 4,
            got: 2,
        },
        E::PlantIndex { index: -1, n: 2 },
        E::ControllerStateDiverged {
            index: 0,
            value: f64::NAN,
            time: 1.0,
        },
        E::PeriodBelowStep {
            period: 1e-4,
            dt: 1e-3,
        },
        E::NonInvertibleObserverGain { det: 0.0 },
        E::SingularObserverGain {
            name: "controller.h".into(),
            singular_values: "[0.0, 0.0, 0.0]".into(),
            h: "[[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]".into(),
        },
        E::IllConditionedObserverGain {
            name: "controller.h".into(),
            condition: 1e13,
            singular_values: "[1.0, 1.0, 1e-13]".into(),
            h: "[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1e-13]]".into(),
        },
        E::BadSetting {
            name: "controller.k".into(),
            expected: "a scalar or 3 values".into(),
            got: "2 values".into(),
        },
        E::UnknownChoice {
            name: "controller".into(),
            got: "'lqr'".into(),
            expected: "'dobsmc' or 'pid'".into(),
        },
        E::Setting {
            name: "controller.k".into(),
            detail: "a fault".into(),
        },
        E::ZeroInputGain { index: 2 },
        E::WindAnglesNotIncreasing,
        E::UnusedChunk { reference: 1 },
        E::GridMismatch {
            run: 2,
            reference: 0,
        },
        E::RunClosed,
        E::WrongType {
            name: "dt".into(),
            expected: "a float".into(),
            got: "str".into(),
        },
        E::WrongLength {
            name: "initial_state".into(),
            expected: 6,
            got: 5,
        },
        E::MissingKey {
            what: "controller".into(),
            key: "kind".into(),
        },
        E::WrongShape {
            name: "tau".into(),
            expected: "(2, 3)".into(),
            got: vec![1, 3],
        },
        E::IntegerBelow {
            name: "record_every",
            min: 1,
            got: 0,
        },
        E::BadSeed,
        E::ZeroRecordEvery,
        E::TooLarge {
            samples: 10,
            bytes: 1000,
            limit: 10,
            suggested_record_every: 100,
            note: BudgetNote::None,
        },
        E::LawStates { max: 6, got: 7 },
        E::LawNullAddress { law: "l".into() },
        E::LawTwoSources,
    ]
}

#[test]
fn every_parameter_heads_its_message_and_the_reason_is_the_rest() {
    for e in samples() {
        let message = e.to_string();
        let reason = e.reason();
        let p = e
            .parameter()
            .unwrap_or_else(|| panic!("{message}: no parameter"));
        let sep = if message.starts_with(&format!("{p}: ")) {
            ": "
        } else {
            " "
        };
        assert_eq!(format!("{p}{sep}{reason}"), message, "{}", e.kind());
    }
}

#[test]
fn errors_give_their_kind_value_and_expectation() {
    let e = positive("dt", -1.0).unwrap_err();
    assert_eq!(
        (e.kind().as_str(), e.parameter().as_deref()),
        ("NotPositive", Some("dt"))
    );
    assert_eq!((e.got(), e.expected()), (Some(Field::Float(-1.0)), None));
    assert_eq!(e.reason(), "must be > 0, got -1");
    let e = CoreError::WrongShape {
        name: "tau".into(),
        expected: "(2, 3)".into(),
        got: vec![1, 3],
    };
    assert_eq!(e.got(), Some(Field::Shape(vec![1, 3])));
    assert_eq!(e.expected(), Some(Field::Text("(2, 3)".into())));
    assert_eq!(CoreError::NoSubStep.kind(), "NoSubStep");
    // A plant's error in a batch: the plant's own fields, the whole message as the reason.
    let inner = finite("eta[0]", f64::NAN).unwrap_err();
    let e = CoreError::InPlant {
        index: 1,
        error: Box::new(inner.clone()),
    };
    assert_eq!(
        (e.kind().as_str(), e.parameter()),
        ("InPlant", inner.parameter())
    );
    assert_eq!(e.reason(), e.to_string());
    // A law's failure: the output at fault, with its shape as given and as expected.
    let e = CoreError::Law(Box::new(LawFailure {
        law: "mine".into(),
        t: 0.5,
        fault: LawFault::WrongLength {
            value: LawValue::Tau,
            got: 2,
            expected: 3,
        },
    }));
    assert_eq!(
        (e.kind().as_str(), e.parameter().as_deref()),
        ("Law", Some("tau"))
    );
    assert_eq!(
        (e.got(), e.expected()),
        (Some(Field::UInt(2)), Some(Field::UInt(3)))
    );
    let e = CoreError::Internal { what: "x".into() };
    assert_eq!(
        (e.parameter(), e.got(), e.reason()),
        (None, None, e.to_string())
    );
}
