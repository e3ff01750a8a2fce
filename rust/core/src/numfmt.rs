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
