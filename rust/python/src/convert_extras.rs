//! Conversions of the optional stages (actuators, sampled-data control, environment) from the
//! dicts the Python layer builds (`usvcore.actuators`, `usvcore.sampling`,
//! `usvcore.environment`). Every value is checked again by the core.

use crate::convert::{read, Dict};
use crate::error::BindResult;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use usvcore_core::actuator::{Actuator, ForceLimits, WaterJet};
use usvcore_core::environment::{
    Current, Environment, GaussMarkov, Hull, Jonswap, WaveSpec, Wind, WindCoefficients,
};
use usvcore_core::error::count_at_least;
use usvcore_core::sampling::Sampling;
use usvcore_core::simulation::Extras;
use usvcore_core::CoreError;

const N_COMPONENTS: &str = "waves.n_components";

/// The random process of the keys `{prefix}_std` and `{prefix}_time_constant`.
fn gauss_markov(d: &Dict<'_, '_>, prefix: &str) -> BindResult<GaussMarkov> {
    Ok(GaussMarkov {
        std: d.get(&format!("{prefix}_std"))?,
        time_constant: d.get(&format!("{prefix}_time_constant"))?,
    })
}

/// The actuator from `{"kind": "forces" | "waterjet", ...}`.
pub fn actuator(d: &Bound<'_, PyDict>) -> BindResult<Actuator> {
    let d = Dict::new(d, "actuator");
    Ok(match d.get::<String>("kind")?.as_str() {
        "forces" => Actuator::Forces(read!(d => ForceLimits { max, rate, initial })),
        "waterjet" => Actuator::WaterJet(read!(d => WaterJet {
            x_delta, thrust_min, thrust_max, delta_max, thrust_rate, delta_rate, weights,
            initial_thrust, initial_delta,
        })),
        other => {
            return Err(CoreError::UnknownKind {
                what: "actuator",
                got: other.into(),
                expected: "'forces' or 'waterjet'",
            }
            .into())
        }
    })
}

/// A sea current (speed, direction and their random variations).
fn current(d: &Bound<'_, PyDict>) -> BindResult<Current> {
    let d = Dict::new(d, "current");
    Ok(read!(d => Current {
        speed,
        direction,
        speed_variation: gauss_markov(&d, "speed")?,
        direction_variation: gauss_markov(&d, "direction")?,
    }))
}

/// A wind (mean, gusts, the hull's areas and its load coefficients).
fn wind(d: &Bound<'_, PyDict>) -> BindResult<Wind> {
    let d = Dict::new(d, "wind");
    Ok(read!(d => Wind {
        speed, direction, air_density, frontal_area, lateral_area, length,
        gust: gauss_markov(&d, "gust")?,
        coefficients: wind_coefficients(&d)?,
    }))
}

/// The required section `coefficients` of the wind settings.
fn wind_coefficients(wind: &Dict<'_, '_>) -> BindResult<WindCoefficients> {
    let c = wind
        .section("coefficients")?
        .ok_or_else(|| CoreError::MissingKey {
            what: "wind".into(),
            key: "coefficients".into(),
        })?;
    let c = Dict::new(&c, "wind.coefficients");
    Ok(match c.get::<String>("kind")?.as_str() {
        "uniform" => read!(c => WindCoefficients::Uniform { cx, cy, cn }),
        "table" => read!(c => WindCoefficients::Table { gamma, cx, cy, cn }),
        other => {
            return Err(CoreError::UnknownKind {
                what: "wind.coefficients",
                got: other.into(),
                expected: "'uniform' or 'table'",
            }
            .into())
        }
    })
}

/// Sampled-data control: period, delay and measurement noise.
fn sampling(d: &Bound<'_, PyDict>) -> BindResult<Sampling> {
    let d = Dict::new(d, "sampling");
    Ok(read!(d => Sampling { period, delay, noise_eta, noise_nu }))
}

/// Wave settings (also used by the standalone wave functions).
pub fn waves(d: &Bound<'_, PyDict>) -> BindResult<WaveSpec> {
    let d = Dict::new(d, "waves");
    let n: i64 = d
        .item("n_components")?
        .extract()
        .map_err(|_| CoreError::NotAnInteger { name: N_COMPONENTS })?;
    let spec = WaveSpec {
        spectrum: read!(d => Jonswap { hs, tp, gamma }),
        direction: d.get("direction")?,
        n_components: count_at_least(N_COMPONENTS, n, 1)?,
        omega_min: d.get("omega_min")?,
        omega_max: d.get("omega_max")?,
        hull: Hull {
            length: d.get("hull_length")?,
            beam: d.get("hull_beam")?,
            draft: d.get("hull_draft")?,
        },
    };
    spec.validate()?;
    Ok(spec)
}

/// The optional stages from `{"seed", "actuator", "sampling", "current", "wind", "waves"}`.
pub fn extras(d: &Bound<'_, PyDict>) -> BindResult<Extras> {
    let seed: u64 = match d.get_item("seed")? {
        None => 0,
        Some(v) => v.extract().map_err(|_| CoreError::BadSeed)?,
    };
    let d = Dict::new(d, "extras");
    let environment = Environment {
        current: d.section("current")?.map(|c| current(&c)).transpose()?,
        wind: d.section("wind")?.map(|w| wind(&w)).transpose()?,
        waves: d.section("waves")?.map(|w| waves(&w)).transpose()?,
    };
    Ok(Extras {
        actuator: d
            .section("actuator")?
            .map(|a| actuator(&a))
            .transpose()?
            .unwrap_or_default(),
        sampling: d.section("sampling")?.map(|s| sampling(&s)).transpose()?,
        environment,
        seed,
    })
}
