//! The nonlinear disturbance observer (19)-(21).
//!
//! ```text
//! Z-dot = L (C(nu) nu + D(nu) nu - tau) - L d-hat     (19)
//! d-hat = Z + P
//! L     = H^-1 M^-1                                   (20)
//! P     = H^-1 nu                                     (21)
//! ```
//! With the plant (3) and a constant `d`, the estimation error obeys
//! `d-tilde-dot = -L d-tilde` (25), so `d-tilde(t) = exp(-L t) d-tilde(0)`.
//! `H` is any invertible matrix; the LMI (29)-(31) (Python, `usvcore.design`) chooses one.

use crate::error::{all_finite, CoreError, CoreResult};
use crate::vessel::{block_times, Vessel};
use nalgebra::{Matrix3, Vector3};

/// Observer (19)-(21) for a given nominal model and gain `H`.
#[derive(Debug, Clone, PartialEq)]
pub struct DisturbanceObserver {
    pub h: Matrix3<f64>,
    pub h_inv: Matrix3<f64>,
    /// `L = H^-1 M^-1` of (20).
    pub l: Matrix3<f64>,
    /// The estimate the observer starts from, `d-hat(0)`.
    pub d_hat0: Vector3<f64>,
    /// Whether `H` is diagonal (the paper's `0.1309 I`): then `H^-1 nu` is element-wise and `L`
    /// has the zeros of `M^-1`, and the products below skip them.
    pub diagonal: bool,
}

impl DisturbanceObserver {
    /// Build the observer; `H` must be finite and invertible.
    pub fn new(model: &Vessel, h: Matrix3<f64>, d_hat0: Vector3<f64>) -> CoreResult<Self> {
        all_finite("controller.h", h.as_slice())?;
        all_finite("controller.d_hat0", d_hat0.as_slice())?;
        // Invertible in floating point: the inverse exists, is finite and H H^-1 = I to 1e-9
        // (a determinant test would overflow or underflow for large or small H).
        let h_inv = h
            .try_inverse()
            .filter(|inv| {
                inv.iter().all(|v| v.is_finite())
                    && (h * inv - Matrix3::identity()).abs().max() < 1e-9
            })
            .ok_or_else(|| CoreError::NonInvertibleObserverGain {
                det: h.determinant(),
            })?;
        let l = h_inv * model.mass_inv;
        let diagonal = (0..3).all(|i| (0..3).all(|j| i == j || h[(i, j)] == 0.0));
        Ok(Self {
            h,
            h_inv,
            l,
            d_hat0,
            diagonal,
        })
    }

    /// `Z(0)` such that `d-hat(0) = Z(0) + H^-1 nu(0)` equals `d_hat0`.
    pub fn initial_z(&self, nu0: &Vector3<f64>) -> Vector3<f64> {
        self.d_hat0 - self.h_inv * nu0
    }

    /// `d-hat = Z + P`, `P = H^-1 nu` (19), (21).
    #[inline]
    pub fn estimate(&self, z: &Vector3<f64>, nu: &Vector3<f64>) -> Vector3<f64> {
        if self.diagonal {
            z + self.h_inv.diagonal().component_mul(nu)
        } else {
            z + self.h_inv * nu
        }
    }

    /// `Z-dot` of (19), given `(C + D) nu` of the nominal model, the applied `tau` and `d-hat`.
    #[inline]
    pub fn z_dot(
        &self,
        velocity_forces: &Vector3<f64>,
        tau: &Vector3<f64>,
        d_hat: &Vector3<f64>,
    ) -> Vector3<f64> {
        let v = velocity_forces - tau - d_hat;
        if self.diagonal {
            block_times(&self.l, &v)
        } else {
            self.l * v
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vessel::VesselParams;

    #[test]
    fn diagonal_h_products_equal_the_full_ones() {
        let model = Vessel::new(VesselParams::cybership2(), "vessel").unwrap();
        let (z, nu) = (Vector3::new(0.3, -1.0, 2.0), Vector3::new(1.2, 0.4, -0.3));
        let (vf, tau, dh) = (
            Vector3::new(1.0, 2.0, 3.0),
            Vector3::new(-0.5, 0.25, 4.0),
            Vector3::new(0.1, 0.2, 0.3),
        );
        let h = Matrix3::from_diagonal(&Vector3::new(0.2, 0.13, 0.4));
        let obs = DisturbanceObserver::new(&model, h, Vector3::zeros()).unwrap();
        assert!(obs.diagonal);
        assert_eq!(obs.estimate(&z, &nu), z + obs.h_inv * nu);
        assert_eq!(obs.z_dot(&vf, &tau, &dh), obs.l * (vf - tau - dh));
        let mut full = h;
        full[(0, 1)] = 0.01;
        assert!(
            !DisturbanceObserver::new(&model, full, Vector3::zeros())
                .unwrap()
                .diagonal
        );
    }
}
