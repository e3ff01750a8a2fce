//! The optional stages (actuators, sampled-data control, environment) from a run's settings:
//! each section is read through the schema ([`crate::schema`]), where its fields, defaults and
//! checks are.

use crate::actuator::Actuator;
use crate::environment::settings::{CurrentSettings, WavesSettings, WindSettings};
use crate::environment::{Environment, WaveSpec};
use crate::error::{CoreError, CoreResult};
use crate::sampling::Sampling;
use crate::schema::{self, Value};
use crate::simulation::OptionalStages;

/// Wave settings (also used by the standalone wave functions).
pub fn waves(value: &Value) -> CoreResult<WaveSpec> {
    schema::read::<WavesSettings>(value, "waves", &[])?.spec()
}

/// The section `key` of `value`; missing or None: `None`.
fn section<'a>(value: &'a Value, key: &str) -> Option<&'a Value> {
    value.get(key).filter(|v| **v != Value::Null)
}

/// The optional stages from `{"seed", "actuator", "sampling", "current", "wind", "waves"}`
/// (each missing or None: off; `seed` missing: 0).
pub fn optional_stages(value: &Value) -> CoreResult<OptionalStages> {
    let seed = match value.get("seed") {
        None => 0,
        Some(Value::Int(n)) => u64::try_from(*n).map_err(|_| CoreError::BadSeed)?,
        Some(_) => return Err(CoreError::BadSeed),
    };
    let environment = Environment {
        current: section(value, "current")
            .map(|c| {
                Ok::<_, CoreError>(schema::read::<CurrentSettings>(c, "current", &[])?.current())
            })
            .transpose()?,
        wind: section(value, "wind")
            .map(|w| schema::read::<WindSettings>(w, "wind", &[])?.wind())
            .transpose()?,
        waves: section(value, "waves").map(waves).transpose()?,
    };
    Ok(OptionalStages {
        actuator: section(value, "actuator")
            .map(crate::actuator::from_settings)
            .transpose()?
            .unwrap_or(Actuator::Ideal),
        sampling: section(value, "sampling")
            .map(|s| schema::read::<Sampling>(s, "sampling", &[]))
            .transpose()?,
        environment,
        seed,
    })
}
