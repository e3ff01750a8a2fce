//! First-order wave loads from a JONSWAP spectrum: a sum of regular components with seeded random
//! phases (Fossen 2021, Sec. 10.2), each acting on the hull through the Froude-Krylov force of a
//! box-shaped hull.
//!
//! # Spectrum
//! JONSWAP in the form of DNV-RP-C205 (Sec. 3.5.5), peak frequency `w_p = 2 pi / T_p`:
//!
//! ```text
//! S(w) = (5/16) H_s^2 w_p^4 w^-5 exp(-5/4 (w_p / w)^4) gamma^exp(-(w - w_p)^2 / (2 sigma^2 w_p^2))
//! sigma = 0.07 (w <= w_p), 0.09 (w > w_p)
//! ```
//!
//! # Realisation (long-crested sea, propagation direction `beta`)
//! `[w_min, w_max]` (default `[0.5, 3] w_p`) is cut into `N` bins of width `dw`; component `i` has a
//! frequency drawn uniformly in its bin (so the sum does not repeat with period `2 pi / dw`), a
//! phase uniform in `[0, 2 pi)`, amplitude `A_i = sqrt(2 S(w_i) dw)` and deep-water wavenumber
//! `k_i = w_i^2 / g`. The amplitudes are then scaled so that `sum A_i^2 / 2 = (H_s / 4)^2`
//! exactly: the realisation's variance is the target `m0` and `4 sqrt(m0) = H_s`. The elevation at
//! an earth-frame point is
//!
//! ```text
//! zeta(x, y, t) = sum_i A_i cos(theta_i),   theta_i = w_i t - k_i (x cos beta + y sin beta) + phi_i
//! ```
//!
//! # Loads (Froude-Krylov, box of length L, beam B, draft T centred on the body origin)
//! Integrating the undisturbed pressure `p = rho g A e^(k z) cos(theta)` over the hull gives, for
//! a wave travelling at `chi = beta - psi` to the bow, with `f = rho g (1 - e^(-k T)) / k`,
//! `u_L = k L cos(chi) / 2`, `u_B = k B sin(chi) / 2`, `sinc u = sin u / u`,
//! `g(u) = (u cos u - sin u) / u^2`:
//!
//! ```text
//! X = -A 2 f B sinc(u_B) sin(u_L) sin(theta)
//! Y = -A 2 f L sinc(u_L) sin(u_B) sin(theta)
//! N =  A f (B^2 sin(u_L) g(u_B) - L^2 sin(u_B) g(u_L)) cos(theta)
//! ```
//!
//! (Faltinsen, *Sea Loads on Ships and Offshore Structures*, 1990, Ch. 3: the Froude-Krylov part of
//! the first-order excitation; diffraction is neglected, which is fair for waves longer than the
//! beam.) In the long-wave limit they reduce to `X = -rho g V k cos(chi) A sin(theta)`, the
//! pressure-gradient force on the displaced volume `V = L B T`, and
//! `N = rho g V k^2 cos(chi) sin(chi) (L^2 - B^2) / 12 A cos(theta)`.
//!
//! # Cost
//! Per RK4 step the relative heading is taken at the step's start and the position extrapolated
//! linearly from it, so the loads at the stage times `t, t + h/2, t + h` follow from the phase at
//! `t` by rotations through the encounter-frequency advance. The phase and the two Froude-Krylov
//! arguments of each component change little from one step to the next; a run tracks their
//! sines and cosines and rotates them by the change (a Taylor series, no transcendental call),
//! with an exact evaluation every 1024 steps or after a large change
//! ([`WaveField::step_loads_tracked`]).

use crate::error::{finite, positive, CoreError, CoreResult};
use crate::rng::{Rng, Stream};
use nalgebra::Vector3;
use std::f64::consts::TAU;

/// Acceleration of gravity (m/s^2).
pub const GRAVITY: f64 = 9.81;
/// Sea-water density (kg/m^3).
pub const RHO_WATER: f64 = 1025.0;

/// JONSWAP parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jonswap {
    /// Significant wave height `H_s` (m).
    pub hs: f64,
    /// Peak period `T_p` (s).
    pub tp: f64,
    /// Peak enhancement `gamma` (3.3 for the mean JONSWAP; 1 gives Pierson-Moskowitz).
    pub gamma: f64,
}

impl Jonswap {
    /// `S(w)` of the module docs (m^2 s / rad).
    pub fn density(&self, w: f64) -> f64 {
        if w <= 0.0 {
            return 0.0;
        }
        let wp = TAU / self.tp;
        let sigma = if w <= wp { 0.07 } else { 0.09 };
        let r = (w - wp) / (sigma * wp);
        let peak = self.gamma.powf((-0.5 * r * r).exp());
        let x = wp / w;
        5.0 / 16.0 * self.hs * self.hs * wp.powi(4) * w.powi(-5) * (-1.25 * x.powi(4)).exp() * peak
    }
}

/// The hull's underwater box (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hull {
    pub length: f64,
    pub beam: f64,
    pub draft: f64,
}

/// A wave field's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaveSpec {
    pub spectrum: Jonswap,
    /// Propagation direction in the earth frame (rad).
    pub direction: f64,
    pub n_components: usize,
    /// Band `[omega_min, omega_max]` (rad/s).
    pub omega_min: f64,
    pub omega_max: f64,
    pub hull: Hull,
}

/// Most components a wave field may have.
pub const MAX_COMPONENTS: usize = 100_000;

impl WaveSpec {
    /// Validate.
    pub fn validate(&self) -> CoreResult<()> {
        finite("waves.hs", self.spectrum.hs)?;
        if self.spectrum.hs < 0.0 {
            return Err(CoreError::Negative {
                name: "waves.hs".into(),
                value: self.spectrum.hs,
            });
        }
        positive("waves.tp", self.spectrum.tp)?;
        positive("waves.gamma", self.spectrum.gamma)?;
        finite("waves.direction", self.direction)?;
        if self.n_components == 0 || self.n_components > MAX_COMPONENTS {
            return Err(CoreError::CountOutOfRange {
                name: "waves.n_components",
                value: self.n_components,
                lo: 1,
                hi: MAX_COMPONENTS,
            });
        }
        positive("waves.omega_min", self.omega_min)?;
        positive("waves.omega_max", self.omega_max)?;
        if self.omega_max <= self.omega_min {
            return Err(CoreError::NotAbove {
                name: "waves.omega_max",
                value: self.omega_max,
                other: "omega_min",
                bound: self.omega_min,
            });
        }
        positive("waves.hull.length", self.hull.length)?;
        positive("waves.hull.beam", self.hull.beam)?;
        positive("waves.hull.draft", self.hull.draft)?;
        Ok(())
    }
}

/// One regular component.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Component {
    pub omega: f64,
    pub k: f64,
    pub amplitude: f64,
    pub phase: f64,
    /// `rho g (1 - e^(-k T)) / k`, the depth integral of the Froude-Krylov pressure.
    depth_factor: f64,
}

/// A realised wave field.
#[derive(Debug, Clone, PartialEq)]
pub struct WaveField {
    pub spec: WaveSpec,
    pub components: Vec<Component>,
    cos_beta: f64,
    sin_beta: f64,
}

/// `sin u / u`, and `(u cos u - sin u) / u^2`, with series near 0.
#[inline]
fn sinc_and_g(u: f64, s: f64, c: f64) -> (f64, f64) {
    if u.abs() < 1e-4 {
        let u2 = u * u;
        (1.0 - u2 / 6.0, -u / 3.0 + u * u2 / 30.0)
    } else {
        (s / u, (u * c - s) / (u * u))
    }
}

impl WaveField {
    /// Realise the spectrum with the phases and frequencies of `seed`'s wave stream.
    pub fn new(spec: WaveSpec, seed: u64) -> CoreResult<Self> {
        spec.validate()?;
        let mut rng = Rng::stream(seed, Stream::WavePhases);
        let n = spec.n_components;
        let dw = (spec.omega_max - spec.omega_min) / n as f64;
        let mut components = Vec::with_capacity(n);
        let mut m0 = 0.0;
        for i in 0..n {
            let omega = spec.omega_min + (i as f64 + rng.uniform()) * dw;
            let phase = TAU * rng.uniform();
            let amplitude = (2.0 * spec.spectrum.density(omega) * dw).sqrt();
            m0 += 0.5 * amplitude * amplitude;
            let k = omega * omega / GRAVITY;
            let t = spec.hull.draft;
            let depth_factor = RHO_WATER * GRAVITY * (-(-k * t).exp_m1()) / k;
            components.push(Component {
                omega,
                k,
                amplitude,
                phase,
                depth_factor,
            });
        }
        let target = (spec.spectrum.hs / 4.0).powi(2);
        let scale = if m0 > 0.0 { (target / m0).sqrt() } else { 0.0 };
        for c in &mut components {
            c.amplitude *= scale;
        }
        let (sin_beta, cos_beta) = spec.direction.sin_cos();
        Ok(Self {
            spec,
            components,
            cos_beta,
            sin_beta,
        })
    }

    /// Whether the sea is calm (`H_s = 0`).
    pub fn is_calm(&self) -> bool {
        self.spec.spectrum.hs == 0.0
    }

    #[inline]
    fn projection(&self, x: f64, y: f64) -> f64 {
        x * self.cos_beta + y * self.sin_beta
    }

    /// Elevation `zeta(x, y, t)` (m).
    pub fn elevation(&self, t: f64, x: f64, y: f64) -> f64 {
        let xi = self.projection(x, y);
        self.components
            .iter()
            .map(|c| c.amplitude * (c.omega * t - c.k * xi + c.phase).cos())
            .sum()
    }

    /// The Froude-Krylov arguments `u_L = k L cos(chi) / 2`, `u_B = k B sin(chi) / 2`.
    #[inline]
    fn arguments(&self, c: &Component, sin_chi: f64, cos_chi: f64) -> (f64, f64) {
        let h = &self.spec.hull;
        (0.5 * c.k * h.length * cos_chi, 0.5 * c.k * h.beam * sin_chi)
    }

    /// Per-component load amplitudes `(X, Y, N)` from the arguments and their sines and cosines.
    #[inline]
    fn rao_from(
        &self,
        c: &Component,
        u: (f64, f64),
        l: (f64, f64),
        b: (f64, f64),
    ) -> (f64, f64, f64) {
        let h = &self.spec.hull;
        let ((u_l, u_b), (s_l, c_l), (s_b, c_b)) = (u, l, b);
        let (sinc_l, g_l) = sinc_and_g(u_l, s_l, c_l);
        let (sinc_b, g_b) = sinc_and_g(u_b, s_b, c_b);
        let f = c.depth_factor;
        (
            2.0 * f * h.beam * sinc_b * s_l,
            2.0 * f * h.length * sinc_l * s_b,
            f * (h.beam * h.beam * s_l * g_b - h.length * h.length * s_b * g_l),
        )
    }

    /// Per-component load amplitudes `(X, Y, N)` at relative heading `chi` (sin, cos).
    #[cfg(test)]
    fn rao(&self, c: &Component, sin_chi: f64, cos_chi: f64) -> (f64, f64, f64) {
        let (u_l, u_b) = self.arguments(c, sin_chi, cos_chi);
        let (s_l, c_l) = u_l.sin_cos();
        let (s_b, c_b) = u_b.sin_cos();
        self.rao_from(c, (u_l, u_b), (s_l, c_l), (s_b, c_b))
    }

    /// A tracker for [`WaveField::step_loads_tracked`].
    pub fn tracker(&self) -> WaveTracker {
        WaveTracker {
            last: vec![[0.0; 3]; self.components.len()],
            sin_cos: vec![[(0.0, 1.0); 3]; self.components.len()],
            since_sync: 0,
            synced: false,
        }
    }

    /// Body-frame loads at `t`, `t + h/2` and `t + h` for the pose `eta` and earth-frame velocity
    /// `eta_dot` at the step's start, and the elevation at the body origin at `t`. Within the
    /// step the position is extrapolated linearly, so each component advances at its encounter
    /// frequency `w_i - k_i (x-dot cos beta + y-dot sin beta)`; the heading is held.
    pub fn step_loads(
        &self,
        t: f64,
        h: f64,
        eta: &Vector3<f64>,
        eta_dot: &Vector3<f64>,
    ) -> ([Vector3<f64>; 3], f64) {
        self.step_loads_tracked(&mut self.tracker(), t, h, eta, eta_dot)
    }

    /// [`WaveField::step_loads`] for a run that calls it step after step: the tracker keeps each
    /// component's phase and Froude-Krylov arguments with their sines and cosines, and advances
    /// them by the change since the last call through a short Taylor series when that change is
    /// below 0.02 rad (so no transcendental call in most steps), exactly otherwise and every
    /// [`RESYNC_STEPS`] calls. The loads agree with the direct evaluation to rounding.
    pub fn step_loads_tracked(
        &self,
        tracker: &mut WaveTracker,
        t: f64,
        h: f64,
        eta: &Vector3<f64>,
        eta_dot: &Vector3<f64>,
    ) -> ([Vector3<f64>; 3], f64) {
        let mut out = [Vector3::zeros(); 3];
        let mut zeta = 0.0;
        if self.is_calm() {
            return (out, zeta);
        }
        let xi = self.projection(eta[0], eta[1]);
        let xi_dot = self.projection(eta_dot[0], eta_dot[1]);
        let (sin_chi, cos_chi) = (self.spec.direction - eta[2]).sin_cos();
        let incremental = tracker.synced && tracker.since_sync < RESYNC_STEPS;
        tracker.since_sync = if incremental {
            tracker.since_sync + 1
        } else {
            0
        };
        tracker.synced = true;
        for ((c, last), sc) in self
            .components
            .iter()
            .zip(tracker.last.iter_mut())
            .zip(tracker.sin_cos.iter_mut())
        {
            let (u_l, u_b) = self.arguments(c, sin_chi, cos_chi);
            let angles = [c.omega * t - c.k * xi + c.phase, u_l, u_b];
            for j in 0..3 {
                let d = angles[j] - last[j];
                sc[j] = if incremental && d.abs() < SMALL_ANGLE {
                    let (sd, cd) = small_sin_cos(d);
                    let (s, co) = sc[j];
                    (s * cd + co * sd, co * cd - s * sd)
                } else {
                    angles[j].sin_cos()
                };
                last[j] = angles[j];
            }
            let (x_a, y_a, n_a) = self.rao_from(c, (u_l, u_b), sc[1], sc[2]);
            let (s0, c0) = sc[0];
            let (sh, ch) = small_sin_cos(0.5 * (c.omega - c.k * xi_dot) * h);
            // theta + w_e h / 2 and theta + w_e h by angle addition.
            let (s1, c1) = (s0 * ch + c0 * sh, c0 * ch - s0 * sh);
            let (s2, c2) = (s1 * ch + c1 * sh, c1 * ch - s1 * sh);
            let a = c.amplitude;
            zeta += a * c0;
            for (o, (s, co)) in out.iter_mut().zip([(s0, c0), (s1, c1), (s2, c2)]) {
                o[0] -= a * x_a * s;
                o[1] -= a * y_a * s;
                o[2] += a * n_a * co;
            }
        }
        (out, zeta)
    }

    /// Loads at one time (used for records and tests).
    pub fn loads(&self, t: f64, eta: &Vector3<f64>) -> Vector3<f64> {
        self.step_loads(t, 0.0, eta, &Vector3::zeros()).0[0]
    }

    /// [`WaveField::elevation`] at each of `times` (all finite).
    pub fn elevations(&self, times: &[f64], x: f64, y: f64) -> CoreResult<Vec<f64>> {
        if let Some(&value) = times.iter().find(|v| !v.is_finite()) {
            return Err(CoreError::NonFiniteTimes { value });
        }
        Ok(times.iter().map(|&t| self.elevation(t, x, y)).collect())
    }

    /// [`WaveField::loads`] at each of `times`, row-major `(n, 3)`.
    pub fn loads_at(&self, times: &[f64], eta: &Vector3<f64>) -> Vec<f64> {
        times
            .iter()
            .flat_map(|&t| {
                let l = self.loads(t, eta);
                [l[0], l[1], l[2]]
            })
            .collect()
    }

    /// The components as columns `[omega, amplitude, phase, k]`.
    pub fn component_columns(&self) -> [Vec<f64>; 4] {
        let col = |f: fn(&Component) -> f64| self.components.iter().map(f).collect();
        [
            col(|c| c.omega),
            col(|c| c.amplitude),
            col(|c| c.phase),
            col(|c| c.k),
        ]
    }
}

/// Largest change of an angle advanced by [`small_sin_cos`] rather than a fresh `sin_cos`.
const SMALL_ANGLE: f64 = 0.02;

/// Calls of [`WaveField::step_loads_tracked`] between two exact evaluations.
pub const RESYNC_STEPS: u32 = 1024;

/// Per-run state of [`WaveField::step_loads_tracked`] (allocated once, before the loop).
#[derive(Debug, Clone, PartialEq)]
pub struct WaveTracker {
    last: Vec<[f64; 3]>,
    sin_cos: Vec<[(f64, f64); 3]>,
    since_sync: u32,
    synced: bool,
}

/// `(sin x, cos x)`, by its Taylor series for the small phase advances of one RK4 step (error
/// below 1e-16 for |x| < 0.02) and by `sin_cos` otherwise.
#[inline]
fn small_sin_cos(x: f64) -> (f64, f64) {
    if x.abs() < SMALL_ANGLE {
        let x2 = x * x;
        (
            x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0)),
            1.0 - x2 / 2.0 * (1.0 - x2 / 12.0 * (1.0 - x2 / 30.0)),
        )
    } else {
        x.sin_cos()
    }
}

/// The default band for a peak period: `[0.5, 3] * 2 pi / T_p`.
pub fn default_band(tp: f64) -> (f64, f64) {
    let wp = TAU / tp;
    (0.5 * wp, 3.0 * wp)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(n: usize) -> WaveSpec {
        let (omega_min, omega_max) = default_band(1.2);
        WaveSpec {
            spectrum: Jonswap {
                hs: 0.04,
                tp: 1.2,
                gamma: 3.3,
            },
            direction: 0.4,
            n_components: n,
            omega_min,
            omega_max,
            hull: Hull {
                length: 1.255,
                beam: 0.29,
                draft: 0.064,
            },
        }
    }

    #[test]
    fn amplitudes_give_hs_exactly_and_seeds_reproduce() {
        let a = WaveField::new(spec(64), 5).unwrap();
        let m0: f64 = a
            .components
            .iter()
            .map(|c| 0.5 * c.amplitude * c.amplitude)
            .sum();
        assert!((4.0 * m0.sqrt() - 0.04).abs() < 1e-15);
        assert_eq!(a, WaveField::new(spec(64), 5).unwrap());
        assert_ne!(a, WaveField::new(spec(64), 6).unwrap());
    }

    #[test]
    fn long_wave_limit_of_froude_krylov_loads() {
        // One long component: compare with the pressure-gradient force on the box.
        let mut s = spec(1);
        s.omega_min = 0.05;
        s.omega_max = 0.0500001;
        let field = WaveField::new(s, 1).unwrap();
        let c = field.components[0];
        let h = s.hull;
        let v = h.length * h.beam * h.draft;
        let chi: f64 = 0.7;
        let (x_a, y_a, n_a) = field.rao(&c, chi.sin(), chi.cos());
        let x_lw = RHO_WATER * GRAVITY * v * c.k * chi.cos();
        let y_lw = RHO_WATER * GRAVITY * v * c.k * chi.sin();
        let n_lw = RHO_WATER
            * GRAVITY
            * v
            * c.k
            * c.k
            * chi.cos()
            * chi.sin()
            * (h.length * h.length - h.beam * h.beam)
            / 12.0;
        assert!((x_a / x_lw - 1.0).abs() < 1e-3, "{x_a} {x_lw}");
        assert!((y_a / y_lw - 1.0).abs() < 1e-3, "{y_a} {y_lw}");
        assert!((n_a / n_lw - 1.0).abs() < 1e-3, "{n_a} {n_lw}");
    }

    #[test]
    fn froude_krylov_matches_numerical_pressure_integration() {
        // Integrate -p n over the box surface (midpoint rule) for a short wave, oblique.
        let field = WaveField::new(spec(8), 2).unwrap();
        let h = field.spec.hull;
        let c = field.components[6];
        let chi: f64 = 0.9;
        let theta0: f64 = 0.3; // phase at the origin
        let p = |x: f64, y: f64, z: f64| {
            RHO_WATER
                * GRAVITY
                * c.amplitude
                * (c.k * z).exp()
                * (theta0 - c.k * (x * chi.cos() + y * chi.sin())).cos()
        };
        let n = 400;
        let (l, b, t) = (h.length, h.beam, h.draft);
        let (mut fx, mut fy, mut mz) = (0.0, 0.0, 0.0);
        for i in 0..n {
            for j in 0..n {
                let z = -t + (f64::from(j) + 0.5) * t / f64::from(n);
                let dz = t / f64::from(n);
                // end faces x = -l/2 (normal -x) and x = +l/2 (normal +x)
                let y = -b / 2.0 + (f64::from(i) + 0.5) * b / f64::from(n);
                let dy = b / f64::from(n);
                let df = (p(-l / 2.0, y, z) - p(l / 2.0, y, z)) * dy * dz;
                fx += df;
                mz -= y * df;
                // side faces y = -b/2 (normal -y) and y = +b/2 (normal +y)
                let x = -l / 2.0 + (f64::from(i) + 0.5) * l / f64::from(n);
                let dx = l / f64::from(n);
                let dfy = (p(x, -b / 2.0, z) - p(x, b / 2.0, z)) * dx * dz;
                fy += dfy;
                mz += x * dfy;
            }
        }
        let (x_a, y_a, n_a) = field.rao(&c, chi.sin(), chi.cos());
        let a = c.amplitude;
        let expect = Vector3::new(
            -a * x_a * theta0.sin(),
            -a * y_a * theta0.sin(),
            a * n_a * theta0.cos(),
        );
        let got = Vector3::new(fx, fy, mz);
        assert!(
            (got - expect).norm() < 1e-4 * expect.norm(),
            "{got} vs {expect}"
        );
    }

    #[test]
    fn step_loads_are_exact_in_time() {
        let field = WaveField::new(spec(16), 3).unwrap();
        let eta = Vector3::new(1.0, 2.0, 0.3);
        let eta_dot = Vector3::new(0.8, -0.5, 0.0);
        let (t, h) = (4.2, 0.01);
        let (l, zeta) = field.step_loads(t, h, &eta, &eta_dot);
        let at = |tau: f64| field.loads(t + tau, &(eta + eta_dot * tau));
        assert!((l[0] - at(0.0)).norm() < 1e-12);
        assert!((l[1] - at(h / 2.0)).norm() < 1e-12);
        assert!((l[2] - at(h)).norm() < 1e-12);
        assert!((zeta - field.elevation(t, 1.0, 2.0)).abs() < 1e-15);
        // The tracked evaluation along a moving, turning path agrees with the direct one.
        let mut tr = field.tracker();
        let (mut worst, mut scale): (f64, f64) = (0.0, 0.0);
        for i in 0..3000 {
            let ti = f64::from(i) * 1e-3;
            let e = Vector3::new(1.0 + 2.0 * ti, 2.0 - ti, 0.3 + 0.25 * ti);
            let ed = Vector3::new(2.0, -1.0, 0.25);
            let (a, za) = field.step_loads_tracked(&mut tr, ti, 1e-3, &e, &ed);
            let (b, zb) = field.step_loads(ti, 1e-3, &e, &ed);
            for k in 0..3 {
                worst = worst.max((a[k] - b[k]).norm());
                scale = scale.max(b[k].norm());
            }
            assert!((za - zb).abs() < 1e-12, "elevation {za} vs {zb}");
        }
        // Rounding accumulated over up to RESYNC_STEPS rotations, relative to the loads.
        assert!(
            worst < 1e-10 * scale,
            "tracked vs direct: {worst} (loads up to {scale})"
        );
        for x in [1e-6, 0.01, -0.019, 0.5] {
            let (s, c) = small_sin_cos(x);
            assert!(
                (s - x.sin()).abs() < 2e-16 && (c - x.cos()).abs() < 2e-16,
                "{x}"
            );
        }
    }
}
