//! Ocean current, entering the dynamics through the relative velocity (Fossen 2021, Sec. 10.3).
//!
//! The current is irrotational and uniform in the earth frame, speed `V_c` towards direction
//! `beta_c` (angle from the earth x axis). In the body frame
//!
//! ```text
//! nu_c = [V_c cos(beta_c - psi), V_c sin(beta_c - psi), 0],     nu_r = nu - nu_c
//! ```
//!
//! and the dynamics (3) are written in the relative velocity, as Fossen's 3-DOF model with
//! current (exact for an irrotational, constant current when the rigid-body Coriolis matrix is
//! parametrised independently of the linear velocity, Fossen 2021, Sec. 10.3):
//!
//! ```text
//! M nu_r-dot + C(nu_r) nu_r + D(nu_r) nu_r = tau + d + tau_wind + tau_wave
//! eta-dot = R(psi) nu                                                   (1), unchanged
//! ```
//!
//! `nu` stays the velocity over ground (what the controller measures). For a current constant in
//! the earth frame `nu_c-dot = [r v_c, -r u_c, 0]` (the body frame turns under it), so the state
//! equation is `nu-dot = nu_c-dot + M^-1 (tau + ... - C(nu_r) nu_r - D(nu_r) nu_r)`. A slowly
//! varying current (first-order Gauss-Markov speed and direction, updated once per RK4 step)
//! keeps only this rotational part of `nu_c-dot`, as Fossen's simulators do: the variation is
//! assumed slow.
//!
//! With respect to the still-water model the controller is built on, the current acts as the
//! load `d_c = (C(nu) + D(nu)) nu - (C(nu_r) + D(nu_r)) nu_r + M nu_c-dot`, which the observer
//! (19) estimates.

use super::gauss_markov::GaussMarkov;
use crate::error::{finite, CoreError, CoreResult};
use nalgebra::{Vector2, Vector3};

/// A current of mean speed `speed` (m/s) towards `direction` (rad), optionally slowly varying.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Current {
    pub speed: f64,
    pub direction: f64,
    /// Variation of the speed about `speed` (the speed is kept >= 0).
    pub speed_variation: GaussMarkov,
    /// Variation of the direction about `direction`.
    pub direction_variation: GaussMarkov,
}

impl Current {
    /// A constant current.
    pub fn constant(speed: f64, direction: f64) -> Self {
        Self {
            speed,
            direction,
            speed_variation: GaussMarkov::OFF,
            direction_variation: GaussMarkov::OFF,
        }
    }

    /// Validate.
    pub fn validate(&self) -> CoreResult<()> {
        finite("current.speed", self.speed)?;
        if self.speed < 0.0 {
            return Err(CoreError::Negative {
                name: "current.speed".into(),
                value: self.speed,
            });
        }
        finite("current.direction", self.direction)?;
        self.speed_variation.validate("current.speed")?;
        self.direction_variation.validate("current.direction")
    }

    /// Earth-frame current velocity for the present values of the two variations.
    #[inline]
    pub fn earth_velocity(&self, speed_dev: f64, direction_dev: f64) -> Vector2<f64> {
        let v = (self.speed + speed_dev).max(0.0);
        let (s, c) = (self.direction + direction_dev).sin_cos();
        Vector2::new(v * c, v * s)
    }
}

/// Body-frame current `nu_c` from the earth-frame current velocity `(V_x, V_y)` at heading
/// `sin psi`, `cos psi`.
#[inline]
pub fn body_current(vc: &Vector2<f64>, sin_psi: f64, cos_psi: f64) -> Vector3<f64> {
    Vector3::new(
        vc[0] * cos_psi + vc[1] * sin_psi,
        -vc[0] * sin_psi + vc[1] * cos_psi,
        0.0,
    )
}

/// `nu_c-dot` of a current constant in the earth frame, seen from a body turning at rate `r`.
#[inline]
pub fn body_current_rate(nu_c: &Vector3<f64>, r: f64) -> Vector3<f64> {
    Vector3::new(r * nu_c[1], -r * nu_c[0], 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::rotation;

    #[test]
    fn body_current_rotates_with_heading_and_its_rate_is_the_derivative() {
        let c = Current::constant(0.4, 0.7);
        let vc = c.earth_velocity(0.0, 0.0);
        let psi: f64 = 0.3;
        let nu_c = body_current(&vc, psi.sin(), psi.cos());
        // R(psi) nu_c is the earth-frame current.
        let back = rotation(psi) * nu_c;
        assert!((back[0] - vc[0]).abs() < 1e-15 && (back[1] - vc[1]).abs() < 1e-15);
        // Finite difference along psi(t) = psi + r t.
        let (r, h) = (0.25, 1e-6);
        let p = |t: f64| body_current(&vc, (psi + r * t).sin(), (psi + r * t).cos());
        let fd = (p(h) - p(-h)) / (2.0 * h);
        assert!((fd - body_current_rate(&nu_c, r)).norm() < 1e-9);
    }

    #[test]
    fn negative_speed_is_refused() {
        let c = Current::constant(-0.1, 0.0);
        assert_eq!(
            c.validate().unwrap_err().to_string(),
            "current.speed: must be >= 0, got -0.1"
        );
    }
}
