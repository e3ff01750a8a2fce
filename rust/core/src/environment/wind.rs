//! Wind loads (Fossen 2021, Sec. 10.1): a mean wind plus first-order Gauss-Markov gusts, acting
//! through the relative wind on user-chosen wind coefficients.
//!
//! Wind of speed `V_w = V_mean + g(t)` (kept >= 0, `g` a Gauss-Markov gust updated once per RK4
//! step) blowing towards `beta_w` in the earth frame. Relative to the hull (velocity over ground
//! `nu`):
//!
//! ```text
//! u_rw = u - V_w cos(beta_w - psi),   v_rw = v - V_w sin(beta_w - psi)
//! V_rw = sqrt(u_rw^2 + v_rw^2),       gamma_rw = -atan2(v_rw, u_rw)   (0: wind from ahead)
//! tau_wind = 1/2 rho_a V_rw^2 [C_X(gamma_rw) A_Fw, C_Y(gamma_rw) A_Lw, C_N(gamma_rw) A_Lw L_oa]
//! ```
//!
//! Coefficients: either Fossen's uniform-flow form `C_X = -c_x cos(gamma)`, `C_Y = c_y sin(gamma)`,
//! `C_N = c_n sin(2 gamma)` (he gives `c_x` in 0.50-0.90, `c_y` 0.70-0.95, `c_n` 0.05-0.20), or a
//! table `gamma -> (C_X, C_Y, C_N)` interpolated linearly (for measured or Blendermann/Isherwood
//! coefficients).
//!
//! CyberShip-scale default (Python `usvcore.Wind`): `L_oa = 1.255 m`; the above-water
//! projections are not published, and are taken as `A_Fw = 0.029 m^2` (beam 0.29 m x 0.10 m
//! freeboard and superstructure) and `A_Lw = 0.126 m^2` (1.255 m x 0.10 m), with `c_x = 0.7`,
//! `c_y = 0.8`, `c_n = 0.1` (mid-range) and `rho_a = 1.226 kg/m^3`.

use super::gauss_markov::GaussMarkov;
use crate::error::{finite, positive, CoreError, CoreResult};
use nalgebra::{Vector2, Vector3};

/// How the wind coefficients depend on the relative wind angle.
#[derive(Debug, Clone, PartialEq)]
pub enum WindCoefficients {
    /// `C_X = -cx cos g`, `C_Y = cy sin g`, `C_N = cn sin 2g`.
    Uniform { cx: f64, cy: f64, cn: f64 },
    /// Linear interpolation in `gamma` (increasing, covering [-pi, pi]).
    Table {
        gamma: Vec<f64>,
        cx: Vec<f64>,
        cy: Vec<f64>,
        cn: Vec<f64>,
    },
}

/// Wind and the vessel's above-water geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct Wind {
    /// Mean speed (m/s), >= 0.
    pub speed: f64,
    /// Direction the wind blows towards, earth frame (rad).
    pub direction: f64,
    pub gust: GaussMarkov,
    /// Air density (kg/m^3).
    pub air_density: f64,
    /// Frontal projected area `A_Fw` (m^2).
    pub frontal_area: f64,
    /// Lateral projected area `A_Lw` (m^2).
    pub lateral_area: f64,
    /// Length overall `L_oa` (m).
    pub length: f64,
    pub coefficients: WindCoefficients,
}

impl Wind {
    /// Validate.
    pub fn validate(&self) -> CoreResult<()> {
        finite("wind.speed", self.speed)?;
        if self.speed < 0.0 {
            return Err(CoreError::Negative {
                name: "wind.speed".into(),
                value: self.speed,
            });
        }
        finite("wind.direction", self.direction)?;
        self.gust.validate("wind.gust")?;
        positive("wind.air_density", self.air_density)?;
        positive("wind.frontal_area", self.frontal_area)?;
        positive("wind.lateral_area", self.lateral_area)?;
        positive("wind.length", self.length)?;
        match &self.coefficients {
            WindCoefficients::Uniform { cx, cy, cn } => {
                finite("wind.cx", *cx)?;
                finite("wind.cy", *cy)?;
                finite("wind.cn", *cn)?;
            }
            WindCoefficients::Table { gamma, cx, cy, cn } => {
                let n = gamma.len();
                if n < 2 || cx.len() != n || cy.len() != n || cn.len() != n {
                    return Err(CoreError::WindTableLengths {
                        gamma: n,
                        cx: cx.len(),
                        cy: cy.len(),
                        cn: cn.len(),
                    });
                }
                for (name, v) in [("gamma", gamma), ("cx", cx), ("cy", cy), ("cn", cn)] {
                    crate::error::all_finite(&format!("wind.coefficients.{name}"), v)?;
                }
                if gamma.windows(2).any(|w| w[1] <= w[0]) {
                    return Err(CoreError::WindAnglesNotIncreasing);
                }
                let pi = std::f64::consts::PI;
                if gamma[0] > -pi + 1e-9 || gamma[n - 1] < pi - 1e-9 {
                    return Err(CoreError::WindAnglesNotCovering {
                        first: gamma[0],
                        last: gamma[n - 1],
                    });
                }
            }
        }
        Ok(())
    }

    /// Earth-frame wind velocity for gust value `gust`.
    #[inline]
    pub fn earth_velocity(&self, gust: f64) -> Vector2<f64> {
        let v = (self.speed + gust).max(0.0);
        let (s, c) = self.direction.sin_cos();
        Vector2::new(v * c, v * s)
    }

    /// `(C_X, C_Y, C_N)` at the relative wind angle given by `cos gamma`, `sin gamma`.
    #[inline]
    fn coefficients_at(&self, cos_g: f64, sin_g: f64) -> (f64, f64, f64) {
        match &self.coefficients {
            WindCoefficients::Uniform { cx, cy, cn } => {
                (-cx * cos_g, cy * sin_g, cn * 2.0 * sin_g * cos_g)
            }
            WindCoefficients::Table { gamma, cx, cy, cn } => {
                let g = sin_g.atan2(cos_g);
                let j = gamma.partition_point(|&x| x <= g).clamp(1, gamma.len() - 1);
                let (g0, g1) = (gamma[j - 1], gamma[j]);
                let w = ((g - g0) / (g1 - g0)).clamp(0.0, 1.0);
                let lerp = |v: &[f64]| v[j - 1] + w * (v[j] - v[j - 1]);
                (lerp(cx), lerp(cy), lerp(cn))
            }
        }
    }

    /// Body-frame wind load for earth-frame wind velocity `vw`, heading `(sin psi, cos psi)` and
    /// velocity over ground `nu`.
    #[inline]
    pub fn load(
        &self,
        vw: &Vector2<f64>,
        sin_psi: f64,
        cos_psi: f64,
        nu: &Vector3<f64>,
    ) -> Vector3<f64> {
        let u_w = vw[0] * cos_psi + vw[1] * sin_psi;
        let v_w = -vw[0] * sin_psi + vw[1] * cos_psi;
        let u_rw = nu[0] - u_w;
        let v_rw = nu[1] - v_w;
        let v2 = u_rw * u_rw + v_rw * v_rw;
        if v2 == 0.0 {
            return Vector3::zeros();
        }
        let v_rw_abs = v2.sqrt();
        // gamma = -atan2(v_rw, u_rw): cos gamma = u_rw / V, sin gamma = -v_rw / V.
        let (cx, cy, cn) = self.coefficients_at(u_rw / v_rw_abs, -v_rw / v_rw_abs);
        let q = 0.5 * self.air_density * v2;
        Vector3::new(
            q * cx * self.frontal_area,
            q * cy * self.lateral_area,
            q * cn * self.lateral_area * self.length,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn wind(coefficients: WindCoefficients) -> Wind {
        Wind {
            speed: 2.0,
            direction: PI, // towards -x
            gust: GaussMarkov::OFF,
            air_density: 1.226,
            frontal_area: 0.029,
            lateral_area: 0.126,
            length: 1.255,
            coefficients,
        }
    }

    #[test]
    fn head_wind_is_pure_drag_and_beam_wind_pushes_sideways() {
        let w = wind(WindCoefficients::Uniform {
            cx: 0.7,
            cy: 0.8,
            cn: 0.1,
        });
        let vw = w.earth_velocity(0.0);
        // Heading 0 at 1 m/s into a 2 m/s head wind: V_rw = 3, gamma = 0.
        let tau = w.load(&vw, 0.0, 1.0, &Vector3::new(1.0, 0.0, 0.0));
        let q = 0.5 * 1.226 * 9.0;
        assert!(
            (tau[0] + q * 0.7 * 0.029).abs() < 1e-12
                && tau[1].abs() < 1e-12
                && tau[2].abs() < 1e-12
        );
        // Heading pi/2 (wind now from starboard... towards -x earth = towards +y body): at rest.
        let tau = w.load(&vw, 1.0, 0.0, &Vector3::zeros());
        let q = 0.5 * 1.226 * 4.0;
        assert!(tau[0].abs() < 1e-12, "{tau}");
        assert!((tau[1] - q * 0.8 * 0.126).abs() < 1e-12, "{tau}");
    }

    #[test]
    fn table_reproduces_uniform_coefficients_at_nodes() {
        let gamma: Vec<f64> = (0..=72).map(|i| -PI + f64::from(i) * PI / 36.0).collect();
        let cx = gamma.iter().map(|g| -0.7 * g.cos()).collect();
        let cy = gamma.iter().map(|g| 0.8 * g.sin()).collect();
        let cn = gamma.iter().map(|g| 0.1 * (2.0 * g).sin()).collect();
        let table = wind(WindCoefficients::Table { gamma, cx, cy, cn });
        table.validate().unwrap();
        let uniform = wind(WindCoefficients::Uniform {
            cx: 0.7,
            cy: 0.8,
            cn: 0.1,
        });
        let vw = uniform.earth_velocity(0.0);
        for k in 0..40 {
            let psi = -3.0 + 0.15 * f64::from(k);
            let nu = Vector3::new(0.5, -0.2, 0.1);
            let a = table.load(&vw, psi.sin(), psi.cos(), &nu);
            let b = uniform.load(&vw, psi.sin(), psi.cos(), &nu);
            // Linear interpolation on a 5-degree grid: error below (5 deg)^2 / 8 of the curvature.
            assert!(
                (a - b).norm() < 5e-3 * b.norm().max(1e-3),
                "psi {psi}: {a} vs {b}"
            );
        }
    }
}
