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
