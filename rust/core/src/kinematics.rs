//! Kinematics (1)-(2): `eta-dot = R(psi) nu`, and the angle wrapping used wherever an error is formed.

use nalgebra::{Matrix3, Vector3};

/// Rotation from the body frame {b} to the earth frame {i}, equation (2).
#[inline]
pub fn rotation(psi: f64) -> Matrix3<f64> {
    let (s, c) = psi.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Time derivative of (2) along a motion with yaw rate `r`: `R-dot = r dR/dpsi`.
#[inline]
pub fn rotation_dot(psi: f64, r: f64) -> Matrix3<f64> {
    let (s, c) = psi.sin_cos();
    Matrix3::new(-s * r, -c * r, 0.0, c * r, -s * r, 0.0, 0.0, 0.0, 0.0)
}

/// `R(psi)` of (2) held as its cosine and sine, for products that skip the zeros of the matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotation {
    pub cos: f64,
    pub sin: f64,
}

impl Rotation {
    #[inline]
    pub fn new(psi: f64) -> Self {
        let (sin, cos) = crate::trig::sin_cos(psi);
        Self { cos, sin }
    }

    /// `R v`.
    #[inline]
    pub fn apply(&self, v: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(
            self.cos * v[0] - self.sin * v[1],
            self.sin * v[0] + self.cos * v[1],
            v[2],
        )
    }

    /// `R^T v` (`R^-1 = R^T`).
    #[inline]
    pub fn apply_transpose(&self, v: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(
            self.cos * v[0] + self.sin * v[1],
            -self.sin * v[0] + self.cos * v[1],
            v[2],
        )
    }
}

/// `R-dot nu` along the motion, from `R nu` and the yaw rate `r = nu[2]`: `R-dot = r dR/dpsi`
/// and `dR/dpsi nu = [-(R nu)_2, (R nu)_1, 0]`, so no second product is needed.
#[inline]
pub fn rotation_dot_times(r_nu: &Vector3<f64>, r: f64) -> Vector3<f64> {
    Vector3::new(-r * r_nu[1], r * r_nu[0], 0.0)
}

/// Kinematics (1): `eta-dot = R(psi) nu`.
#[inline]
pub fn eta_dot(psi: f64, nu: &Vector3<f64>) -> Vector3<f64> {
    Rotation::new(psi).apply(nu)
}

/// Wrap an angle to (-pi, pi].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if a > -PI && a <= PI {
        a // already in range (the usual case of a tracking error): exact, and no fmod
    } else {
        PI - (PI - a).rem_euclid(TAU)
    }
}

/// `a` wrapped to (-pi, pi] without `fmod`: `a - 2 pi k` for the whole number of turns `k`
/// (rounded), corrected by one turn at the ends. For the path-following code, whose headings
/// (the vessel's, unwrapped over many turns) leave the range at most stages; it agrees with
/// [`wrap_angle`] to a few ulps of `a` (its subtraction of `2 pi k` rounds once more), and is
/// exact for `a` in range.
#[inline(always)]
pub fn wrap_turns(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if a > -PI && a <= PI {
        return a;
    }
    let r = a - TAU * (a / TAU).round();
    if r > PI {
        r - TAU
    } else if r <= -PI {
        r + TAU
    } else {
        r
    }
}

/// `eta - eta_d` with the heading component wrapped to (-pi, pi].
#[inline]
pub fn pose_error(eta: &Vector3<f64>, eta_d: &Vector3<f64>) -> Vector3<f64> {
    let mut e = eta - eta_d;
    e[2] = wrap_angle(e[2]);
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn wrap_turns_agrees_with_wrap_angle_and_stays_in_range() {
        let mut worst = 0.0f64;
        for i in -20_000..=20_000 {
            let a = i as f64 * 0.0123 + 1e-7 * (i % 7) as f64; // up to +-246 rad, ~39 turns
            let (fast, exact) = (wrap_turns(a), wrap_angle(a));
            assert!(fast > -PI && fast <= PI, "a = {a}: {fast}");
            // a few ulps of |a|: the subtraction of 2 pi k rounds once more than fmod
            let d = (fast - exact).abs();
            let gap = d.min((d - 2.0 * PI).abs()); // the same angle across +-pi counts as equal
            worst = worst.max(gap / (a.abs().max(1.0) * f64::EPSILON));
        }
        assert!(worst <= 8.0, "{worst} ulps of |a|");
        for a in [PI, -PI + 1e-15, 0.3, -3.1] {
            assert_eq!(wrap_turns(a), a); // in range: unchanged
        }
        assert_eq!(wrap_turns(-PI), PI);
        assert_eq!(wrap_turns(3.0 * PI), PI);
    }

    #[test]
    fn rotation_is_orthogonal_with_unit_determinant() {
        for &psi in &[-3.0, -1.0, 0.0, 0.3, 1.7, 2.9, 10.0] {
            let r = rotation(psi);
            let err = (r.transpose() * r - Matrix3::identity()).abs().max();
            assert!(err < 1e-15, "psi={psi}: R^T R - I = {err}");
            assert!((r.determinant() - 1.0).abs() < 1e-15);
        }
    }

    #[test]
    fn rotation_dot_matches_central_difference() {
        let (psi, r, h) = (0.7, -0.4, 1e-6);
        // psi(t) = psi + r t, so dR/dt = (R(psi + r h) - R(psi - r h)) / 2h.
        let fd = (rotation(psi + r * h) - rotation(psi - r * h)) / (2.0 * h);
        let err = (fd - rotation_dot(psi, r)).abs().max();
        assert!(err < 1e-9, "R-dot error {err}");
    }

    #[test]
    fn structured_rotation_products_equal_the_matrices() {
        let v = Vector3::new(0.4, -1.1, 0.3);
        for &psi in &[-2.5, 0.0, 0.7, 3.1] {
            let rot = Rotation::new(psi);
            assert!((rot.apply(&v) - rotation(psi) * v).norm() < 1e-15);
            assert!((rot.apply_transpose(&v) - rotation(psi).transpose() * v).norm() < 1e-15);
            let r = -0.45;
            let rd = rotation_dot_times(&rot.apply(&v), r);
            assert!((rd - rotation_dot(psi, r) * v).norm() < 1e-15);
        }
    }

    #[test]
    fn wrap_angle_range_and_identity() {
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert!((wrap_angle(-7.0 * PI + 0.1) - (-PI + 0.1)).abs() < 1e-12);
        for i in -100..100 {
            let a = f64::from(i) * 0.37;
            let w = wrap_angle(a);
            assert!(w > -PI && w <= PI);
            let k = (a - w) / (2.0 * PI);
            assert!((k - k.round()).abs() < 1e-12);
        }
    }
}
