//! The optional stages (actuators, sampled-data control, environment) from a run's settings
//! table (see [`crate::settings`]): each section is read through the schema
//! ([`crate::schema`]), where its fields, defaults and checks are.

use crate::actuator::Actuator;
use crate::environment::settings::{CurrentSettings, WavesSettings, WindSettings};
use crate::environment::{Current, Environment, WaveSpec, Wind};
use crate::error::CoreError;
use crate::sampling::Sampling;
use crate::schema;
use crate::settings::{Section, Table};
use crate::simulation::OptionalStages;

/// The actuator from `{"kind": "forces" | "waterjet", ...}`, through the schema
/// ([`crate::actuator::from_settings`]).
pub fn actuator<T: Table>(table: &T) -> Result<Actuator, T::Error> {
    Ok(crate::actuator::from_settings(&table.value()?)?)
}

/// A sea current, through the schema ([`crate::environment::settings::CurrentSettings`]).
fn current<T: Table>(table: &T) -> Result<Current, T::Error> {
    let s: CurrentSettings = schema::read(&table.value()?, "current", None)?;
    Ok(s.current())
}

/// A wind, through the schema ([`crate::environment::settings::WindSettings`]).
fn wind<T: Table>(table: &T) -> Result<Wind, T::Error> {
    let s: WindSettings = schema::read(&table.value()?, "wind", None)?;
    Ok(s.wind()?)
}

/// Sampled-data control: period, delay and measurement noise.
fn sampling<T: Table>(table: &T) -> Result<Sampling, T::Error> {
    Ok(crate::schema::read(&table.value()?, "sampling", None)?)
}

/// Wave settings (also used by the standalone wave functions), through the schema
/// ([`crate::environment::settings::WavesSettings`]).
pub fn waves<T: Table>(table: &T) -> Result<WaveSpec, T::Error> {
    let s: WavesSettings = schema::read(&table.value()?, "waves", None)?;
    Ok(s.spec()?)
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
