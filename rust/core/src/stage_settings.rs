//! Readers of the optional stages (actuators, sampled-data control, environment) from settings
//! tables (see [`crate::settings`]): the dicts the Python layer builds in `usvcore.actuators`,
//! `usvcore.sampling` and `usvcore.environment`. Every value is checked again where it is used.

use crate::actuator::Actuator;
use crate::environment::{
    Current, Environment, GaussMarkov, Hull, Jonswap, WaveSpec, Wind, WindCoefficients,
};
use crate::error::{count_at_least, CoreError};
use crate::read;
use crate::sampling::Sampling;
use crate::settings::{Section, Table};
use crate::simulation::OptionalStages;

const N_COMPONENTS: &str = "waves.n_components";

/// The random process of the keys `{prefix}_std` and `{prefix}_time_constant`.
fn gauss_markov<T: Table>(s: &Section<'_, T>, prefix: &str) -> Result<GaussMarkov, T::Error> {
    Ok(GaussMarkov {
        std: s.get(&format!("{prefix}_std"))?,
        time_constant: s.get(&format!("{prefix}_time_constant"))?,
    })
}

/// The actuator from `{"kind": "forces" | "waterjet", ...}`, through the schema
/// ([`crate::actuator::from_settings`]).
pub fn actuator<T: Table>(table: &T) -> Result<Actuator, T::Error> {
    Ok(crate::actuator::from_settings(&table.value()?)?)
}

/// A sea current (speed, direction and their random variations).
fn current<T: Table>(table: &T) -> Result<Current, T::Error> {
    let s = Section::new(table, "current");
    Ok(read!(s => Current {
        speed,
        direction,
        speed_variation: gauss_markov(&s, "speed")?,
        direction_variation: gauss_markov(&s, "direction")?,
    }))
}

/// A wind (mean, gusts, the hull's areas and its load coefficients).
fn wind<T: Table>(table: &T) -> Result<Wind, T::Error> {
    let s = Section::new(table, "wind");
    Ok(read!(s => Wind {
        speed, direction, air_density, frontal_area, lateral_area, length,
        gust: gauss_markov(&s, "gust")?,
        coefficients: wind_coefficients(&s)?,
    }))
}

/// The required section `coefficients` of the wind settings.
fn wind_coefficients<T: Table>(wind: &Section<'_, T>) -> Result<WindCoefficients, T::Error> {
    let table = wind
        .section("coefficients")?
        .ok_or_else(|| wind.missing("coefficients"))?;
    let c = Section::new(&table, "wind.coefficients");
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
fn sampling<T: Table>(table: &T) -> Result<Sampling, T::Error> {
    Ok(crate::schema::read(&table.value()?, "sampling", None)?)
}

/// Wave settings (also used by the standalone wave functions).
pub fn waves<T: Table>(table: &T) -> Result<WaveSpec, T::Error> {
    let s = Section::new(table, "waves");
    let n = table
        .integer("n_components")?
        .ok_or_else(|| s.missing("n_components"))?;
    let n = n
        .ok()
        .and_then(|n| i64::try_from(n).ok())
        .ok_or(CoreError::NotAnInteger { name: N_COMPONENTS })?;
    let spec = WaveSpec {
        spectrum: read!(s => Jonswap { hs, tp, gamma }),
        direction: s.get("direction")?,
        n_components: count_at_least(N_COMPONENTS, n, 1)?,
        omega_min: s.get("omega_min")?,
        omega_max: s.get("omega_max")?,
        hull: Hull {
            length: s.get("hull_length")?,
            beam: s.get("hull_beam")?,
            draft: s.get("hull_draft")?,
        },
    };
    spec.validate()?;
    Ok(spec)
}

/// The optional stages from `{"seed", "actuator", "sampling", "current", "wind", "waves"}`
/// (each missing or null: off; `seed` missing: 0).
pub fn extras<T: Table>(table: &T) -> Result<OptionalStages, T::Error> {
    let seed = match table.integer("seed")? {
        None => 0,
        Some(n) => n
            .ok()
            .and_then(|n| u64::try_from(n).ok())
            .ok_or(CoreError::BadSeed)?,
    };
    let s = Section::new(table, "extras");
    let environment = Environment {
        current: s.section("current")?.map(|c| current(&c)).transpose()?,
        wind: s.section("wind")?.map(|w| wind(&w)).transpose()?,
        waves: s.section("waves")?.map(|w| waves(&w)).transpose()?,
    };
    Ok(OptionalStages {
        actuator: s
            .section("actuator")?
            .map(|a| actuator(&a))
            .transpose()?
            .unwrap_or_default(),
        sampling: s.section("sampling")?.map(|x| sampling(&x)).transpose()?,
        environment,
        seed,
    })
}
