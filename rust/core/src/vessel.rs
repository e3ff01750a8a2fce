//! The 3-DOF vessel model: mass matrix (4), Coriolis and centripetal matrix (5), damping (6) (with
//! the nonlinear CyberShip II terms), the dynamics (3) and the water-jet mapping (7).
//!
//! `M nu-dot + C(nu) nu + D(nu) nu = tau + d`, state `nu = [u, v, r]` in the body frame.

use crate::error::{all_finite, CoreError, CoreResult, MassProblem};
use crate::schema::{self, Value};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Hydrodynamic and rigid-body parameters (SI units) in SNAME notation.
///
/// `x_absu_u` is `X_{|u|u}`, `y_absr_v` is `Y_{|r|v}`, and so on. The linear coefficients give the
/// paper's (6); the nonlinear ones are the CyberShip II terms of Skjetne et al. (2004).
///
/// The schema's setting `vessel` (Python: `usvcore.Vessel`): the linear terms are required, the
/// nonlinear ones default to 0 and `x_delta` to CyberShip II's; [`from_settings`] checks them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VesselParams {
    pub m: f64,
    pub iz: f64,
    pub xg: f64,
    pub x_udot: f64,
    pub y_vdot: f64,
    pub y_rdot: f64,
    pub n_vdot: f64,
    pub n_rdot: f64,
    pub x_u: f64,
    pub y_v: f64,
    pub y_r: f64,
    pub n_v: f64,
    pub n_r: f64,
    #[serde(default)]
    pub x_absu_u: f64,
    #[serde(default)]
    pub x_uuu: f64,
    #[serde(default)]
    pub y_absv_v: f64,
    #[serde(default)]
    pub y_absr_v: f64,
    #[serde(default)]
    pub y_absv_r: f64,
    #[serde(default)]
    pub y_absr_r: f64,
    #[serde(default)]
    pub n_absv_v: f64,
    #[serde(default)]
    pub n_absr_v: f64,
    #[serde(default)]
    pub n_absv_r: f64,
    #[serde(default)]
    pub n_absr_r: f64,
    /// Distance from the water-jet nozzle to the centre of gravity, `x_{delta_r}` of (7).
    #[serde(default = "cybership2_x_delta")]
    pub x_delta: f64,
}

/// Names of the fields of [`VesselParams`], in declaration order (used by the bindings and
/// scenario files).
pub const PARAM_NAMES: [&str; 24] = [
    "m", "iz", "xg", "x_udot", "y_vdot", "y_rdot", "n_vdot", "n_rdot", "x_u", "y_v", "y_r", "n_v",
    "n_r", "x_absu_u", "x_uuu", "y_absv_v", "y_absr_v", "y_absv_r", "y_absr_r", "n_absv_v",
    "n_absr_v", "n_absv_r", "n_absr_r", "x_delta",
];

/// Nozzle-to-CG distance used by both presets: CyberShip II is 1.255 m long with its CG 0.046 m
/// ahead of midships, so a nozzle at the transom sits 1.255/2 + 0.046 = 0.6735 m behind the CG.
pub const CYBERSHIP2_X_DELTA: f64 = 0.6735;

/// [`CYBERSHIP2_X_DELTA`], as a serde default.
pub fn cybership2_x_delta() -> f64 {
    CYBERSHIP2_X_DELTA
}

/// The names of the vessel presets, in [`VesselParams::preset`].
pub const PRESETS: [&str; 2] = ["paper", "cybership2"];

/// The vessel the settings `value` describe (its parameters, and optionally `coriolis_form` and
/// a `name` label), checked by [`Vessel::new`]; `what` names it in errors (`"vessel"`,
/// `"controller model"`).
pub fn from_settings(value: &Value, what: &str) -> CoreResult<Vessel> {
    let params: VesselParams = schema::decode_skipping(value, what, &["coriolis_form", "name"])?;
    let form = match value.get("coriolis_form") {
        None => CoriolisForm::default(),
        Some(v) => schema::decode(v, &format!("{what}.coriolis_form"))?,
    };
    Ok(Vessel::new(params, what)?.with_coriolis(form))
}

/// The vessel settings `value` checked and written back: the 24 parameters and `coriolis_form`.
pub fn normalise(value: &Value, what: &str) -> CoreResult<Value> {
    let vessel = from_settings(value, what)?;
    let mut written = schema::write(&vessel.params);
    if let Value::Map(pairs) = &mut written {
        pairs.push((
            "coriolis_form".into(),
            Value::Str(vessel.coriolis_form().name().into()),
        ));
    }
    Ok(written)
}

impl VesselParams {
    /// The preset of `name` (one of [`PRESETS`]): the one place their parameters are written
    /// (Python's `Vessel.paper()` and `Vessel.cybership2()` read them from here).
    pub fn preset(name: &str) -> Option<Self> {
        match name {
            "paper" => Some(Self::paper()),
            "cybership2" => Some(Self::cybership2()),
            _ => None,
        }
    }

    /// Table 1 of the paper exactly as printed (linear damping; `Y_rdot = N_rdot = -0.1`, so M is
    /// not symmetric).
    pub fn paper() -> Self {
        Self {
            m: 23.8,
            iz: 1.76,
            xg: 0.046,
            x_udot: -2.0,
            y_vdot: -10.0,
            y_rdot: -0.1,
            n_vdot: 0.0,
            n_rdot: -0.1,
            x_u: -0.72253,
            y_v: -0.88965,
            y_r: -7.25,
            n_v: 0.0313,
            n_r: -1.9,
            x_absu_u: 0.0,
            x_uuu: 0.0,
            y_absv_v: 0.0,
            y_absr_v: 0.0,
            y_absv_r: 0.0,
            y_absr_r: 0.0,
            n_absv_v: 0.0,
            n_absr_v: 0.0,
            n_absv_r: 0.0,
            n_absr_r: 0.0,
            x_delta: CYBERSHIP2_X_DELTA,
        }
    }

    /// The published nonlinear CyberShip II model (Skjetne, Smogeli, Fossen 2004).
    pub fn cybership2() -> Self {
        Self {
            m: 23.8,
            iz: 1.76,
            xg: 0.046,
            x_udot: -2.0,
            y_vdot: -10.0,
            y_rdot: 0.0,
            n_vdot: 0.0,
            n_rdot: -1.0,
            x_u: -0.72253,
            y_v: -0.88965,
            y_r: -7.250,
            n_v: 0.03130,
            n_r: -1.900,
            x_absu_u: -1.32742,
            x_uuu: -5.86643,
            y_absv_v: -36.47287,
            y_absr_v: -0.805,
            y_absv_r: -0.845,
            y_absr_r: -3.450,
            n_absv_v: 3.95645,
            n_absr_v: 0.130,
            n_absv_r: 0.080,
            n_absr_r: -0.750,
            x_delta: CYBERSHIP2_X_DELTA,
        }
    }

    /// The parameters as an array in [`PARAM_NAMES`] order.
    pub fn to_array(&self) -> [f64; 24] {
        [
            self.m,
            self.iz,
            self.xg,
            self.x_udot,
            self.y_vdot,
            self.y_rdot,
            self.n_vdot,
            self.n_rdot,
            self.x_u,
            self.y_v,
            self.y_r,
            self.n_v,
            self.n_r,
            self.x_absu_u,
            self.x_uuu,
            self.y_absv_v,
            self.y_absr_v,
            self.y_absv_r,
            self.y_absr_r,
            self.n_absv_v,
            self.n_absr_v,
            self.n_absv_r,
            self.n_absr_r,
            self.x_delta,
        ]
    }

    /// Build from an array in [`PARAM_NAMES`] order.
    pub fn from_array(a: &[f64; 24]) -> Self {
        Self {
            m: a[0],
            iz: a[1],
            xg: a[2],
            x_udot: a[3],
            y_vdot: a[4],
            y_rdot: a[5],
            n_vdot: a[6],
            n_rdot: a[7],
            x_u: a[8],
            y_v: a[9],
            y_r: a[10],
            n_v: a[11],
            n_r: a[12],
            x_absu_u: a[13],
            x_uuu: a[14],
            y_absv_v: a[15],
            y_absr_v: a[16],
            y_absv_r: a[17],
            y_absr_r: a[18],
            n_absv_v: a[19],
            n_absr_v: a[20],
            n_absv_r: a[21],
            n_absr_r: a[22],
            x_delta: a[23],
        }
    }

    /// Mass matrix (4), rigid body plus added mass.
    pub fn mass_matrix(&self) -> Matrix3<f64> {
        let p = self;
        Matrix3::new(
            p.m - p.x_udot,
            0.0,
            0.0,
            0.0,
            p.m - p.y_vdot,
            p.m * p.xg - p.y_rdot,
            0.0,
            p.m * p.xg - p.n_vdot,
            p.iz - p.n_rdot,
        )
    }
}

/// Which entry of M stands in C(nu) of (5), a reading the paper leaves open because its Table 1
/// makes M non-symmetric (`m23 = m xg - Y_rdot != m32 = m xg - N_vdot`).
///
/// (5) as printed is `C(nu) = [[0, 0, -a], [0, 0, b], [a, -b, 0]]` with `a = m22 v + m23 r`,
/// `b = m11 u`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CoriolisForm {
    /// `a = m22 v + m23 r`, (5) exactly as printed (the default, and the presets').
    #[default]
    Printed,
    /// `a = m22 v + (m23 + m32)/2 r`: the symmetric part of M in (5), as Skjetne's CyberShip II
    /// model has it (there `m23 = m32`, and the two readings agree).
    Symmetric,
}

crate::named::named_choices!(CoriolisForm, "vessel.coriolis_form", "printed" => Printed, "symmetric" => Symmetric);

impl CoriolisForm {
    /// The entry of M that multiplies `r` in `a` of (5).
    fn c23(self, mass: &Matrix3<f64>) -> f64 {
        match self {
            Self::Printed => mass[(1, 2)],
            Self::Symmetric => 0.5 * (mass[(1, 2)] + mass[(2, 1)]),
        }
    }
}

/// A validated vessel: parameters plus the mass matrix and its inverse, computed once.
#[derive(Debug, Clone, PartialEq)]
pub struct Vessel {
    pub params: VesselParams,
    /// M of (4).
    pub mass: Matrix3<f64>,
    /// M^-1.
    pub mass_inv: Matrix3<f64>,
    /// Whether every nonlinear damping coefficient is zero, so that D is the constant (6).
    pub linear_damping: bool,
    /// The reading of (5) ([`CoriolisForm::Printed`] unless set by [`Vessel::with_coriolis`]).
    coriolis_form: CoriolisForm,
    /// The coefficient of `r` in `a` of (5): `m23`, or `(m23 + m32)/2` (set with the form).
    c23: f64,
}

impl Vessel {
    /// Validate the parameters (all finite, `m > 0`, `I_z > 0`, M invertible with a
    /// positive-definite symmetric part) and precompute M^-1. `name` prefixes error messages.
    pub fn new(params: VesselParams, name: &str) -> CoreResult<Self> {
        let arr = params.to_array();
        for (k, v) in PARAM_NAMES.iter().zip(arr.iter()) {
            if !v.is_finite() {
                return Err(CoreError::NonFinite {
                    name: format!("{name}.{k}"),
                    value: *v,
                });
            }
        }
        all_finite(name, &arr)?;
        if params.m <= 0.0 {
            return Err(CoreError::NotPositive {
                name: format!("{name}.m"),
                value: params.m,
            });
        }
        if params.iz <= 0.0 {
            return Err(CoreError::NotPositive {
                name: format!("{name}.iz"),
                value: params.iz,
            });
        }
        let mass = params.mass_matrix();
        if let Some(i) = mass.iter().position(|v| !v.is_finite()) {
            return Err(CoreError::BadMassMatrix {
                name: name.to_string(),
                problem: MassProblem::Overflow {
                    index: i,
                    value: mass[i],
                },
            });
        }
        let min_eig = min_sym_eigenvalue(&mass);
        let threshold = 1e-12 * mass.abs().max();
        if min_eig.is_nan() || min_eig <= threshold {
            return Err(CoreError::BadMassMatrix {
                name: name.to_string(),
                problem: MassProblem::NotPositiveDefinite {
                    min_eigenvalue: min_eig,
                    threshold,
                },
            });
        }
        let mass_inv = mass.try_inverse().ok_or_else(|| CoreError::BadMassMatrix {
            name: name.to_string(),
            problem: MassProblem::Singular,
        })?;
        let p = &params;
        let linear_damping = [
            p.x_absu_u, p.x_uuu, p.y_absv_v, p.y_absr_v, p.y_absv_r, p.y_absr_r, p.n_absv_v,
            p.n_absr_v, p.n_absv_r, p.n_absr_r,
        ]
        .iter()
        .all(|c| *c == 0.0);
        Ok(Self {
            params,
            mass,
            mass_inv,
            linear_damping,
            coriolis_form: CoriolisForm::Printed,
            c23: mass[(1, 2)],
        })
    }

    /// This vessel with C(nu) of (5) read as `form`.
    pub fn with_coriolis(mut self, form: CoriolisForm) -> Self {
        self.coriolis_form = form;
        self.c23 = form.c23(&self.mass);
        self
    }

    /// The coefficient of `r` in `a` of (5) ([`Vessel::coriolis`]).
    #[inline]
    pub(crate) fn c23(&self) -> f64 {
        self.c23
    }

    /// The reading of (5) the vessel's C(nu) uses.
    pub fn coriolis_form(&self) -> CoriolisForm {
        self.coriolis_form
    }

    /// `M v`, using the zeros of (4): surge is decoupled from sway and yaw (as it is in `M^-1`).
    #[inline]
    pub fn mass_times(&self, v: &Vector3<f64>) -> Vector3<f64> {
        block_times(&self.mass, v)
    }

    /// `M^-1 v`, using the same zeros.
    #[inline]
    pub fn mass_inv_times(&self, v: &Vector3<f64>) -> Vector3<f64> {
        block_times(&self.mass_inv, v)
    }

    /// Coriolis and centripetal matrix (5), built from the entries of M: `a = m22 v + c23 r`,
    /// `b = m11 u`, with `c23 = m23` as (5) prints it or `(m23 + m32)/2`
    /// ([`Vessel::coriolis_form`]).
    #[inline]
    pub fn coriolis(&self, nu: &Vector3<f64>) -> Matrix3<f64> {
        let m = &self.mass;
        let (u, v, r) = (nu[0], nu[1], nu[2]);
        let a = m[(1, 1)] * v + self.c23 * r;
        let b = m[(0, 0)] * u;
        Matrix3::new(0.0, 0.0, -a, 0.0, 0.0, b, a, -b, 0.0)
    }

    /// Damping matrix D(nu): the paper's (6) plus the nonlinear CyberShip II terms (zero for the
    /// `paper` preset).
    #[inline]
    pub fn damping(&self, nu: &Vector3<f64>) -> Matrix3<f64> {
        let p = &self.params;
        let (u, v, r) = (nu[0], nu[1], nu[2]);
        let (au, av, ar) = (u.abs(), v.abs(), r.abs());
        let d11 = -p.x_u - p.x_absu_u * au - p.x_uuu * u * u;
        let d22 = -p.y_v - p.y_absv_v * av - p.y_absr_v * ar;
        let d23 = -p.y_r - p.y_absv_r * av - p.y_absr_r * ar;
        let d32 = -p.n_v - p.n_absv_v * av - p.n_absr_v * ar;
        let d33 = -p.n_r - p.n_absv_r * av - p.n_absr_r * ar;
        Matrix3::new(d11, 0.0, 0.0, 0.0, d22, d23, 0.0, d32, d33)
    }

    /// `C(nu) v` without forming (5): with `a = m22 v + c23 r` (`c23` as in
    /// [`Vessel::coriolis`]) and `b = m11 u`, `C(nu) v = [-a v_3, b v_3, a v_1 - b v_2]`.
    #[inline]
    pub fn coriolis_times(&self, nu: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
        let m = &self.mass;
        let a = m[(1, 1)] * nu[1] + self.c23 * nu[2];
        let b = m[(0, 0)] * nu[0];
        Vector3::new(-a * v[2], b * v[2], a * v[0] - b * v[1])
    }

    /// `D(nu) nu` without forming D: surge `d11 u`, sway and yaw `[d22 v + d23 r, d32 v + d33 r]`
    /// (the entries of [`Vessel::damping`]; D has no other non-zero entries). With
    /// [`Vessel::linear_damping`] the entries are the constants of (6).
    #[inline]
    pub fn damping_forces(&self, nu: &Vector3<f64>) -> Vector3<f64> {
        if self.linear_damping {
            let p = &self.params;
            return Vector3::new(
                -p.x_u * nu[0],
                -p.y_v * nu[1] + -p.y_r * nu[2],
                -p.n_v * nu[1] + -p.n_r * nu[2],
            );
        }
        let d = self.damping(nu);
        Vector3::new(
            d[(0, 0)] * nu[0],
            d[(1, 1)] * nu[1] + d[(1, 2)] * nu[2],
            d[(2, 1)] * nu[1] + d[(2, 2)] * nu[2],
        )
    }

    /// `(C(nu) + D(nu)) nu`, the velocity-dependent forces of (3).
    #[inline(always)]
    pub fn velocity_forces(&self, nu: &Vector3<f64>) -> Vector3<f64> {
        self.coriolis_times(nu, nu) + self.damping_forces(nu)
    }

    /// Dynamics (3) solved for the acceleration: `nu-dot = M^-1 (tau + d - C nu - D nu)`.
    #[inline(always)] // called at every RK4 stage; left out of line it costs a call and spills
    pub fn acceleration(&self, nu: &Vector3<f64>, force: &Vector3<f64>) -> Vector3<f64> {
        self.acceleration_given(&self.velocity_forces(nu), force)
    }

    /// [`Vessel::acceleration`] with `(C(nu) + D(nu)) nu` already evaluated:
    /// `M^-1 (force - velocity_forces)`.
    #[inline(always)]
    pub fn acceleration_given(
        &self,
        velocity_forces: &Vector3<f64>,
        force: &Vector3<f64>,
    ) -> Vector3<f64> {
        self.mass_inv_times(&(force - velocity_forces))
    }

    /// Whether [`Vessel::velocity_forces`] of `other` are those of this vessel for every `nu`,
    /// bit for bit: the same parameters, M, reading of (5) and damping form, compared as bit
    /// patterns (so `0.0` and `-0.0` differ). A controller whose nominal model is the plant
    /// then hands the plant the `(C + D) nu` it computed at the same `nu`.
    pub fn same_velocity_forces(&self, other: &Vessel) -> bool {
        let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        same(&self.params.to_array(), &other.params.to_array())
            && same(self.mass.as_slice(), other.mass.as_slice())
            && self.c23.to_bits() == other.c23.to_bits()
            && self.linear_damping == other.linear_damping
    }
}

/// Smallest eigenvalue of `(M + M^T)/2` for M of the structure (4) (`m12 = m13 = m21 = m31 = 0`),
/// in closed form: `m11` and the eigenvalues of the symmetric 2x2 sway-yaw block. No iteration,
/// so no input can make it loop.
fn min_sym_eigenvalue(m: &Matrix3<f64>) -> f64 {
    let (b, e) = (m[(1, 1)], m[(2, 2)]);
    let c = 0.5 * (m[(1, 2)] + m[(2, 1)]);
    let half_diff = 0.5 * (b - e);
    let lower = (0.5 * b + 0.5 * e) - half_diff.hypot(c);
    m[(0, 0)].min(lower)
}

/// `A v` for `A` with the zero pattern of (4) (and of its inverse): `a12 = a13 = a21 = a31 = 0`.
#[inline]
pub(crate) fn block_times(a: &Matrix3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(
        a[(0, 0)] * v[0],
        a[(1, 1)] * v[1] + a[(1, 2)] * v[2],
        a[(2, 1)] * v[1] + a[(2, 2)] * v[2],
    )
}

/// Water-jet mapping (7): thrust `t` and nozzle angle `delta` to `tau = [T cos d, -T sin d,
/// x_delta T sin d]`.
#[inline]
pub fn waterjet_tau(thrust: f64, delta: f64, x_delta: f64) -> Vector3<f64> {
    let (s, c) = delta.sin_cos();
    Vector3::new(thrust * c, -thrust * s, x_delta * thrust * s)
}

/// The plant stage of the closed loop ([`crate::simulation::stages`]): the body-frame dynamics
/// (3) of a 3-DOF surface vessel. A new vessel model implements this.
pub trait VesselDynamics {
    /// `nu-dot = M^-1 (force - C(nu) nu - D(nu) nu)`: [`VesselDynamics::acceleration_given`] of
    /// [`VesselDynamics::velocity_forces`], so that the loop handing a plant forces computed elsewhere
    /// gets the same numbers as this by construction.
    #[inline(always)]
    fn acceleration(&self, nu: &Vector3<f64>, force: &Vector3<f64>) -> Vector3<f64> {
        self.acceleration_given(&self.velocity_forces(nu), force)
    }
    /// `M^-1 (force - velocity_forces)`: [`VesselDynamics::acceleration`] with `(C(nu) + D(nu)) nu`
    /// given.
    fn acceleration_given(
        &self,
        velocity_forces: &Vector3<f64>,
        force: &Vector3<f64>,
    ) -> Vector3<f64>;
    /// Whether `model`'s `(C(nu) + D(nu)) nu` are this plant's, bit for bit (a controller built
    /// on `model` then computes the plant's own at the measured `nu`). Default: no.
    fn same_velocity_forces(&self, model: &Vessel) -> bool {
        let _ = model;
        false
    }
    /// `(C(nu) + D(nu)) nu`.
    fn velocity_forces(&self, nu: &Vector3<f64>) -> Vector3<f64>;
    /// The mass matrix `M` (4).
    fn mass(&self) -> &Matrix3<f64>;
}

impl VesselDynamics for Vessel {
    #[inline(always)]
    fn acceleration_given(
        &self,
        velocity_forces: &Vector3<f64>,
        force: &Vector3<f64>,
    ) -> Vector3<f64> {
        Vessel::acceleration_given(self, velocity_forces, force)
    }
    fn same_velocity_forces(&self, model: &Vessel) -> bool {
        Vessel::same_velocity_forces(self, model)
    }
    #[inline(always)]
    fn velocity_forces(&self, nu: &Vector3<f64>) -> Vector3<f64> {
        Vessel::velocity_forces(self, nu)
    }
    #[inline(always)]
    fn mass(&self) -> &Matrix3<f64> {
        &self.mass
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_mass_matrix_is_table1_as_printed() {
        let m = VesselParams::paper().mass_matrix();
        let expect = Matrix3::new(25.8, 0.0, 0.0, 0.0, 33.8, 1.1948, 0.0, 1.0948, 1.86);
        assert!((m - expect).abs().max() < 1e-12, "{m}");
        assert!(m[(1, 2)] != m[(2, 1)], "paper M must stay non-symmetric");
    }

    #[test]
    fn cybership2_mass_matrix_matches_publication() {
        let m = VesselParams::cybership2().mass_matrix();
        let expect = Matrix3::new(25.8, 0.0, 0.0, 0.0, 33.8, 1.0948, 0.0, 1.0948, 2.76);
        assert!((m - expect).abs().max() < 1e-12);
    }

    #[test]
    fn coriolis_is_skew_symmetric_property_1() {
        for params in [VesselParams::paper(), VesselParams::cybership2()] {
            let v = Vessel::new(params, "vessel").unwrap();
            let c = v.coriolis(&Vector3::new(1.3, -0.4, 0.25));
            assert!((c + c.transpose()).abs().max() < 1e-14);
            // M is constant, so M-dot - 2C = -2C is skew-symmetric (Property 1); C does no work.
            let nu = Vector3::new(0.3, 0.2, -0.7);
            assert!(nu.dot(&(v.coriolis(&nu) * nu)).abs() < 1e-14);
        }
    }

    #[test]
    fn structured_products_equal_the_matrices() {
        for (params, linear) in [
            (VesselParams::paper(), true),
            (VesselParams::cybership2(), false),
        ] {
            let v = Vessel::new(params, "vessel").unwrap();
            assert_eq!(v.linear_damping, linear);
            let x = Vector3::new(0.3, -2.0, 0.7);
            assert_eq!(v.mass_times(&x), v.mass * x);
            assert_eq!(v.mass_inv_times(&x), v.mass_inv * x);
            for (i, j) in [(0, 1), (0, 2), (1, 0), (2, 0)] {
                assert_eq!(v.mass[(i, j)], 0.0);
                assert_eq!(v.mass_inv[(i, j)], 0.0);
            }
            let nu = Vector3::new(1.3, -0.4, 0.25);
            let w = Vector3::new(-0.7, 2.0, 0.3);
            assert!((v.coriolis_times(&nu, &w) - v.coriolis(&nu) * w).norm() < 1e-13);
            assert!((v.damping_forces(&nu) - v.damping(&nu) * nu).norm() < 1e-13);
            let full = (v.coriolis(&nu) + v.damping(&nu)) * nu;
            assert!((v.velocity_forces(&nu) - full).norm() < 1e-13);
        }
    }

    #[test]
    fn coriolis_forms_of_5() {
        let printed = Vessel::new(VesselParams::paper(), "vessel").unwrap();
        assert_eq!(printed.coriolis_form(), CoriolisForm::Printed);
        let sym = printed.clone().with_coriolis(CoriolisForm::Symmetric);
        let nu = Vector3::new(1.3, -0.4, 0.25);
        // Table 1: m22 = 33.8, m23 = 1.1948, m32 = 1.0948, m11 = 25.8.
        for (v, c23) in [(&printed, 1.1948), (&sym, 0.5 * (1.1948 + 1.0948))] {
            let a = 33.8 * -0.4 + c23 * 0.25;
            let b = 25.8 * 1.3;
            let expect = Matrix3::new(0.0, 0.0, -a, 0.0, 0.0, b, a, -b, 0.0);
            assert!((v.coriolis(&nu) - expect).abs().max() < 1e-12);
            let w = Vector3::new(-0.7, 2.0, 0.3);
            assert!((v.coriolis_times(&nu, &w) - expect * w).norm() < 1e-12);
        }
        // The printed form is the default bit for bit; CyberShip II's M is symmetric, so there
        // the two forms agree.
        let again = sym.clone().with_coriolis(CoriolisForm::Printed);
        assert_eq!(again, printed);
        let cs2 = Vessel::new(VesselParams::cybership2(), "vessel").unwrap();
        let cs2s = cs2.clone().with_coriolis(CoriolisForm::Symmetric);
        assert_eq!(cs2.coriolis(&nu), cs2s.coriolis(&nu));
        for name in ["printed", "symmetric"] {
            assert_eq!(CoriolisForm::from_name(name).unwrap().name(), name);
        }
        let err = CoriolisForm::from_name("skew").unwrap_err();
        assert_eq!(
            err.to_string(),
            "vessel.coriolis_form: expected 'printed' or 'symmetric', got 'skew'"
        );
    }

    #[test]
    fn nonlinear_damping_terms() {
        let v = Vessel::new(VesselParams::cybership2(), "vessel").unwrap();
        let nu = Vector3::new(-0.5, 0.2, -0.3);
        let d = v.damping(&nu);
        let d11 = 0.72253 + 1.32742 * 0.5 + 5.86643 * 0.25;
        let d22 = 0.88965 + 36.47287 * 0.2 + 0.805 * 0.3;
        let d23 = 7.25 + 0.845 * 0.2 + 3.45 * 0.3;
        let d32 = -0.0313 - 3.95645 * 0.2 - 0.130 * 0.3;
        let d33 = 1.9 - 0.080 * 0.2 + 0.75 * 0.3;
        let expect = Matrix3::new(d11, 0.0, 0.0, 0.0, d22, d23, 0.0, d32, d33);
        assert!((d - expect).abs().max() < 1e-12);
    }

    #[test]
    fn singular_mass_is_rejected() {
        let mut p = VesselParams::paper();
        p.iz = 1e-9;
        p.n_rdot = 0.0;
        p.xg = 10.0; // m23 m32 > m22 m33: symmetric part indefinite
        let err = Vessel::new(p, "vessel").unwrap_err();
        assert!(matches!(err, CoreError::BadMassMatrix { .. }), "{err}");
        let mut p = VesselParams::paper();
        p.m = f64::NAN;
        let err = Vessel::new(p, "vessel").unwrap_err();
        assert_eq!(err.to_string(), "vessel.m must be finite, got NaN");
    }

    #[test]
    fn waterjet_mapping_7() {
        let tau = waterjet_tau(10.0, 0.0, 0.5);
        assert!((tau - Vector3::new(10.0, 0.0, 0.0)).norm() < 1e-15);
        let tau = waterjet_tau(2.0, std::f64::consts::FRAC_PI_6, 0.5);
        assert!((tau - Vector3::new(3f64.sqrt(), -1.0, 0.5)).norm() < 1e-15);
    }
}
