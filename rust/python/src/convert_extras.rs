//! Conversions of the optional stages (actuators, sampled-data control, environment) from the
//! dicts the Python layer builds (`usvcore.actuators`, `usvcore.sampling`,
//! `usvcore.environment`). Every value is checked again by the core.

use crate::convert::{err, float, item, vec3};
use crate::error::BindError;
use usvcore_core::CoreError;

const N_COMPONENTS: &str = "waves.n_components";
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyDictMethods};
use usvcore_core::actuator::{Actuator, ForceLimits, WaterJet};
use usvcore_core::environment::{
    Current, Environment, GaussMarkov, Hull, Jonswap, WaveSpec, Wind, WindCoefficients,
};
use usvcore_core::sampling::Sampling;
use usvcore_core::simulation::Extras;

/// A sub-dict that may be missing or None.
fn section<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Option<Bound<'py, PyDict>>> {
    match d.get_item(key)? {
        None => Ok(None),
        Some(v) if v.is_none() => Ok(None),
        Some(v) => {
            Ok(Some(v.cast_into::<PyDict>().map_err(|_| {
                err(CoreError::NotADict { key: key.into() })
            })?))
        }
    }
}

fn floats(d: &Bound<'_, PyDict>, what: &str, key: &str) -> PyResult<Vec<f64>> {
    item(d, what, key)?.extract().map_err(|_| {
        err(CoreError::NotFloats {
            name: format!("{what}.{key}"),
        })
    })
}

fn gauss_markov(d: &Bound<'_, PyDict>, what: &str, prefix: &str) -> PyResult<GaussMarkov> {
    Ok(GaussMarkov {
        std: float(d, what, &format!("{prefix}_std"))?,
        time_constant: float(d, what, &format!("{prefix}_time_constant"))?,
    })
}

fn actuator(d: &Bound<'_, PyDict>) -> PyResult<Actuator> {
    let what = "actuator";
    let kind: String = item(d, what, "kind")?.extract()?;
    match kind.as_str() {
        "forces" => Ok(Actuator::Forces(ForceLimits {
            max: vec3(d, what, "max")?,
            rate: vec3(d, what, "rate")?,
            initial: vec3(d, what, "initial")?,
        })),
        "waterjet" => Ok(Actuator::WaterJet(WaterJet {
            x_delta: float(d, what, "x_delta")?,
            thrust_min: float(d, what, "thrust_min")?,
            thrust_max: float(d, what, "thrust_max")?,
            delta_max: float(d, what, "delta_max")?,
            thrust_rate: float(d, what, "thrust_rate")?,
            delta_rate: float(d, what, "delta_rate")?,
            weights: vec3(d, what, "weights")?,
            initial_thrust: float(d, what, "initial_thrust")?,
            initial_delta: float(d, what, "initial_delta")?,
        })),
        other => Err(err(CoreError::UnknownKind {
            what: "actuator",
            got: other.into(),
            expected: "'forces' or 'waterjet'",
        })),
    }
}

fn sampling(d: &Bound<'_, PyDict>) -> PyResult<Sampling> {
    let what = "sampling";
    Ok(Sampling {
        period: float(d, what, "period")?,
        delay: float(d, what, "delay")?,
        noise_eta: vec3(d, what, "noise_eta")?,
        noise_nu: vec3(d, what, "noise_nu")?,
    })
}

fn current(d: &Bound<'_, PyDict>) -> PyResult<Current> {
    let what = "current";
    Ok(Current {
        speed: float(d, what, "speed")?,
        direction: float(d, what, "direction")?,
        speed_variation: gauss_markov(d, what, "speed")?,
        direction_variation: gauss_markov(d, what, "direction")?,
    })
}

fn wind(d: &Bound<'_, PyDict>) -> PyResult<Wind> {
    let what = "wind";
    let c = section(d, "coefficients")?.ok_or_else(|| {
        err(CoreError::MissingKey {
            what: "wind".into(),
            key: "coefficients".into(),
        })
    })?;
    let kind: String = item(&c, "wind.coefficients", "kind")?.extract()?;
    let coefficients = match kind.as_str() {
        "uniform" => WindCoefficients::Uniform {
            cx: float(&c, "wind.coefficients", "cx")?,
            cy: float(&c, "wind.coefficients", "cy")?,
            cn: float(&c, "wind.coefficients", "cn")?,
        },
        "table" => WindCoefficients::Table {
            gamma: floats(&c, "wind.coefficients", "gamma")?,
            cx: floats(&c, "wind.coefficients", "cx")?,
            cy: floats(&c, "wind.coefficients", "cy")?,
            cn: floats(&c, "wind.coefficients", "cn")?,
        },
        other => {
            return Err(err(CoreError::UnknownKind {
                what: "wind.coefficients",
                got: other.into(),
                expected: "'uniform' or 'table'",
            }))
        }
    };
    Ok(Wind {
        speed: float(d, what, "speed")?,
        direction: float(d, what, "direction")?,
        gust: gauss_markov(d, what, "gust")?,
        air_density: float(d, what, "air_density")?,
        frontal_area: float(d, what, "frontal_area")?,
        lateral_area: float(d, what, "lateral_area")?,
        length: float(d, what, "length")?,
        coefficients,
    })
}

/// Wave settings (also used by the standalone wave functions).
pub fn waves(d: &Bound<'_, PyDict>) -> PyResult<WaveSpec> {
    let what = "waves";
    let n: i64 = item(d, what, "n_components")?
        .extract()
        .map_err(|_| err(CoreError::NotAnInteger { name: N_COMPONENTS }))?;
    if n < 1 {
        return Err(err(CoreError::IntegerBelow {
            name: N_COMPONENTS,
            min: 1,
            got: n,
        }));
    }
    let spec = WaveSpec {
        spectrum: Jonswap {
            hs: float(d, what, "hs")?,
            tp: float(d, what, "tp")?,
            gamma: float(d, what, "gamma")?,
        },
        direction: float(d, what, "direction")?,
        n_components: usize::try_from(n)
            .map_err(|_| err(CoreError::IntegerTooLarge { name: N_COMPONENTS }))?,
        omega_min: float(d, what, "omega_min")?,
        omega_max: float(d, what, "omega_max")?,
        hull: Hull {
            length: float(d, what, "hull_length")?,
            beam: float(d, what, "hull_beam")?,
            draft: float(d, what, "hull_draft")?,
        },
    };
    spec.validate().map_err(BindError)?;
    Ok(spec)
}

/// The optional stages from `{"seed", "actuator", "sampling", "current", "wind", "waves"}`.
pub fn extras(d: &Bound<'_, PyDict>) -> PyResult<Extras> {
    let seed: u64 = match d.get_item("seed")? {
        None => 0,
        Some(v) => v.extract().map_err(|_| err(CoreError::BadSeed))?,
    };
    let environment = Environment {
        current: section(d, "current")?.map(|c| current(&c)).transpose()?,
        wind: section(d, "wind")?.map(|w| wind(&w)).transpose()?,
        waves: section(d, "waves")?.map(|w| waves(&w)).transpose()?,
    };
    Ok(Extras {
        actuator: section(d, "actuator")?
            .map(|a| actuator(&a))
            .transpose()?
            .unwrap_or_default(),
        sampling: section(d, "sampling")?.map(|s| sampling(&s)).transpose()?,
        environment,
        seed,
    })
}
