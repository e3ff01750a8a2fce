//! How the core prints a float in its messages ([`Short`]): shared by the errors of
//! [`crate::error`] and the refusals of [`crate::metrics`].

/// A float as every message of the core prints it: the shortest digits that read back as the
/// same value, positional for `1e-4 <= |v| < 1e16` (`0.001`, `2`, `12.5`) and in exponent form
/// outside it (`1e300`, `1e-300`, `-2.5e-7`), as Python's `repr` switches; `inf`, `NaN` as is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Short(pub f64);

impl std::fmt::Display for Short {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = self.0;
        let a = v.abs();
        if !v.is_finite() || v == 0.0 || (1e-4..1e16).contains(&a) {
            write!(f, "{v}")
        } else {
            write!(f, "{v:e}")
        }
    }
}

/// [`Short`] of `v` (by value or reference, as the error attributes hand fields over).
pub fn short(v: impl std::borrow::Borrow<f64>) -> Short {
    Short(*v.borrow())
}

/// A float with 3 significant digits as Python's `format(v, ".3g")` prints it in exponent form
/// (`1e+13`, `2.5e+12`), for numbers of `1e3` or more (a condition number over a bound).
pub fn sig3(v: f64) -> String {
    let s = format!("{v:.2e}");
    let Some((mantissa, exponent)) = s.split_once('e') else {
        return s;
    };
    let mantissa = if mantissa.contains('.') {
        mantissa.trim_end_matches('0').trim_end_matches('.')
    } else {
        mantissa
    };
    match exponent.strip_prefix('-') {
        Some(e) => format!("{mantissa}e-{e:0>2}"),
        None => format!("{mantissa}e+{exponent:0>2}"),
    }
}

/// A float as Python's `repr` prints it (`1.0`, `1e-13`, `1e+16`, `nan`, `inf`).
pub fn py_float(x: f64) -> String {
    if x.is_nan() {
        return "nan".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf" } else { "-inf" }.into();
    }
    let a = x.abs();
    if a == 0.0 || (1e-4..1e16).contains(&a) {
        let s = format!("{x:?}");
        if s.contains('.') || s.contains('e') {
            s
        } else {
            format!("{s}.0")
        }
    } else {
        let s = format!("{x:e}");
        match s.split_once('e') {
            Some((m, e)) if !e.starts_with('-') => format!("{m}e+{e:0>2}"),
            Some((m, e)) => format!("{m}e-{:0>2}", &e[1..]),
            None => s,
        }
    }
}
