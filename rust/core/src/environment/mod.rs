//! The sea and the air around the vessel: ocean current, wind and waves (Fossen 2021, Ch. 10).
//! Each source is optional and they combine with each other and with the lumped disturbance of
//! (43):
//!
//! ```text
//! M nu_r-dot + C(nu_r) nu_r + D(nu_r) nu_r = tau + d(t) + tau_wind + tau_wave,  nu_r = nu - nu_c
//! ```
//!
//! - [`current`]: enters through the relative velocity `nu_r` in damping and Coriolis;
//! - [`wind`]: mean wind plus Gauss-Markov gusts, loads from wind coefficients;
//! - [`waves`]: first-order loads of a JONSWAP sea, Froude-Krylov on a box hull.
//!
//! The slowly varying parts (gusts, current speed and direction) are updated once per RK4 step
//! and held over it; wave loads are exact at the stage times (see [`waves`]). All randomness
//! comes from the run's seed through separate [`crate::rng::Stream`]s.

pub mod current;
pub mod gauss_markov;
pub mod settings;
pub mod waves;
pub mod wind;

pub use current::Current;
pub use gauss_markov::GaussMarkov;
pub use waves::{Hull, Jonswap, WaveField, WaveSpec, WaveTracker};
pub use wind::{Wind, WindCoefficients};

use crate::error::CoreResult;
use crate::rng::{Rng, Stream};
use crate::vessel::VesselDynamics;
use gauss_markov::GaussMarkovState;
use nalgebra::{Vector2, Vector3};

/// Which environmental sources a run has.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Environment {
    pub current: Option<Current>,
    pub wind: Option<Wind>,
    pub waves: Option<WaveSpec>,
}

impl Environment {
    /// Whether any source is present.
    pub fn is_active(&self) -> bool {
        self.current.is_some() || self.wind.is_some() || self.waves.is_some()
    }

    /// Validate every source.
    pub fn validate(&self) -> CoreResult<()> {
        if let Some(c) = &self.current {
            c.validate()?;
        }
        if let Some(w) = &self.wind {
            w.validate()?;
        }
        if let Some(w) = &self.waves {
            w.validate()?;
        }
        Ok(())
    }
}

/// The slowly varying environment over one RK4 step: earth-frame current and wind velocities.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EnvStep {
    pub current: Option<Vector2<f64>>,
    pub wind: Option<Vector2<f64>>,
}

/// What one RK4 stage needs from the environment.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EnvStage {
    pub step: EnvStep,
    /// Body-frame wave load at the stage time.
    pub wave: Vector3<f64>,
}

/// The environment of one run: sources, their random processes and the realised wave field.
#[derive(Debug, Clone)]
pub struct EnvRuntime {
    current: Option<(Current, GaussMarkovState, GaussMarkovState)>,
    wind: Option<(Wind, GaussMarkovState)>,
    waves: Option<(WaveField, WaveTracker)>,
    rng_current: Rng,
    rng_wind: Rng,
}

impl EnvRuntime {
    /// Set up for a run of step `dt` from `seed` (allocates the wave components: before the loop).
    pub fn new(env: &Environment, dt: f64, seed: u64) -> CoreResult<Self> {
        let mut rng_current = Rng::stream(seed, Stream::Current);
        let mut rng_wind = Rng::stream(seed, Stream::WindGust);
        let current = env.current.map(|c| {
            let s = GaussMarkovState::new(c.speed_variation, dt, &mut rng_current);
            let d = GaussMarkovState::new(c.direction_variation, dt, &mut rng_current);
            (c, s, d)
        });
        let wind = env.wind.as_ref().map(|w| {
            let g = GaussMarkovState::new(w.gust, dt, &mut rng_wind);
            (w.clone(), g)
        });
        let waves = match &env.waves {
            Some(spec) => {
                let field = WaveField::new(*spec, seed)?;
                let tracker = field.tracker();
                Some((field, tracker))
            }
            None => None,
        };
        Ok(Self {
            current,
            wind,
            waves,
            rng_current,
            rng_wind,
        })
    }

    /// The current and wind velocities held over the present step.
    #[inline]
    pub fn step_state(&self) -> EnvStep {
        EnvStep {
            current: self
                .current
                .as_ref()
                .map(|(c, s, d)| c.earth_velocity(s.value, d.value)),
            wind: self.wind.as_ref().map(|(w, g)| w.earth_velocity(g.value)),
        }
    }

    /// Advance the random processes by `h`.
    #[inline]
    pub fn advance(&mut self, h: f64) {
        if let Some((_, s, d)) = &mut self.current {
            s.advance(h, &mut self.rng_current);
            d.advance(h, &mut self.rng_current);
        }
        if let Some((_, g)) = &mut self.wind {
            g.advance(h, &mut self.rng_wind);
        }
    }

    /// Stage inputs of the step `[t, t + h]` from the pose `eta` and body velocity `nu` at its
    /// start, and the elevation there.
    #[inline]
    pub fn stages(
        &mut self,
        t: f64,
        h: f64,
        eta: &Vector3<f64>,
        nu: &Vector3<f64>,
    ) -> ([EnvStage; 3], f64) {
        let step = self.step_state();
        let (wave, zeta) = match &mut self.waves {
            Some((w, tracker)) => {
                let eta_dot = crate::kinematics::eta_dot(eta[2], nu);
                w.step_loads_tracked(tracker, t, h, eta, &eta_dot)
            }
            None => ([Vector3::zeros(); 3], 0.0),
        };
        (
            [
                EnvStage {
                    step,
                    wave: wave[0],
                },
                EnvStage {
                    step,
                    wave: wave[1],
                },
                EnvStage {
                    step,
                    wave: wave[2],
                },
            ],
            zeta,
        )
    }

    /// Wind plus wave load at a stage (body frame).
    #[inline]
    fn additive(
        &self,
        stage: &EnvStage,
        sin_psi: f64,
        cos_psi: f64,
        nu: &Vector3<f64>,
    ) -> Vector3<f64> {
        match (&self.wind, stage.step.wind) {
            (Some((w, _)), Some(vw)) => stage.wave + w.load(&vw, sin_psi, cos_psi, nu),
            _ => stage.wave,
        }
    }

    /// `nu-dot` of the plant under `force` (control plus lumped disturbance) and the environment.
    #[inline]
    pub fn acceleration<P: VesselDynamics>(
        &self,
        plant: &P,
        stage: &EnvStage,
        eta: &Vector3<f64>,
        nu: &Vector3<f64>,
        force: &Vector3<f64>,
    ) -> Vector3<f64> {
        if stage.step.current.is_none() && stage.step.wind.is_none() {
            // Waves only, or nothing: no heading-dependent term (the wave load is precomputed).
            return plant.acceleration(nu, &(force + stage.wave));
        }
        let (s, c) = eta[2].sin_cos();
        let f = force + self.additive(stage, s, c, nu);
        match stage.step.current {
            Some(vc) => {
                let nu_c = current::body_current(&vc, s, c);
                let nu_r = nu - nu_c;
                current::body_current_rate(&nu_c, nu[2]) + plant.acceleration(&nu_r, &f)
            }
            None => plant.acceleration(nu, &f),
        }
    }

    /// The environment's load on the hull relative to the still-water plant: wind plus waves plus
    /// the current's `(C(nu) + D(nu)) nu - (C(nu_r) + D(nu_r)) nu_r + M nu_c-dot`.
    pub fn load<P: VesselDynamics>(
        &self,
        plant: &P,
        stage: &EnvStage,
        eta: &Vector3<f64>,
        nu: &Vector3<f64>,
    ) -> Vector3<f64> {
        if stage.step.current.is_none() && stage.step.wind.is_none() {
            return stage.wave;
        }
        let (s, c) = eta[2].sin_cos();
        let mut f = self.additive(stage, s, c, nu);
        if let Some(vc) = stage.step.current {
            let nu_c = current::body_current(&vc, s, c);
            let nu_r = nu - nu_c;
            f += plant.velocity_forces(nu) - plant.velocity_forces(&nu_r)
                + plant.mass() * current::body_current_rate(&nu_c, nu[2]);
        }
        f
    }

    /// The realised wave field, if any.
    pub fn waves(&self) -> Option<&WaveField> {
        self.waves.as_ref().map(|(w, _)| w)
    }
}
