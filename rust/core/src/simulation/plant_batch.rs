//! Stepped plants as the Python layer makes and holds them (`usvcore.Plant`,
//! `usvcore.PlantBatch`): a plant's settings from a run's optional stages ([`plant_config`]),
//! and many plants addressed by index and stepped together ([`PlantBatch`], over
//! [`step_many`]), every index and shape checked here.

use crate::disturbance::Disturbance;
use crate::error::{CoreError, CoreResult};
use crate::simulation::plant_step::{step_many_until, PlantConfig, PlantStepper};
use crate::simulation::{OptionalStages, Status};
use crate::vessel::Vessel;
use nalgebra::Vector3;

/// The settings of a stepped plant: `vessel` under `disturbance`, sub-steps of `dt`, and the
/// actuator, environment and seed of `extras`, which cannot have sampled-data control (the
/// caller is the controller).
pub fn plant_config(
    vessel: Vessel,
    disturbance: Disturbance,
    dt: f64,
    divergence_bound: f64,
    extras: Option<OptionalStages>,
) -> CoreResult<PlantConfig> {
    let mut cfg = PlantConfig::new(vessel, disturbance, dt);
    cfg.divergence_bound = divergence_bound;
    if let Some(e) = extras {
        if e.sampling.is_some() {
            return Err(CoreError::PlantSampling);
        }
        (cfg.actuator, cfg.environment, cfg.seed) = (e.actuator, e.environment, e.seed);
    }
    Ok(cfg)
}

/// Plants of one sub-step `dt`, stepped together.
#[derive(Debug, Clone)]
pub struct PlantBatch {
    plants: Vec<PlantStepper>,
}

impl PlantBatch {
    /// A batch of `plants` (at least one).
    pub fn new(plants: Vec<PlantStepper>) -> CoreResult<Self> {
        if plants.is_empty() {
            return Err(CoreError::EmptyPlantBatch);
        }
        Ok(Self { plants })
    }

    /// The plants, in order.
    pub fn plants(&self) -> &[PlantStepper] {
        &self.plants
    }

    /// The position of plant `index` (an integer as given, maybe negative), checked.
    fn position(&self, index: i64) -> CoreResult<usize> {
        let n = self.plants.len();
        usize::try_from(index)
            .ok()
            .filter(|&k| k < n)
            .ok_or(CoreError::PlantIndex { index, n })
    }

    /// Plant `index`.
    pub fn get(&self, index: i64) -> CoreResult<&PlantStepper> {
        Ok(&self.plants[self.position(index)?])
    }

    /// Reset plant `index` as [`PlantStepper::reset`]; its error names the plant.
    pub fn reset(
        &mut self,
        index: i64,
        eta: Vector3<f64>,
        nu: Vector3<f64>,
        t: f64,
        seed: Option<u64>,
    ) -> CoreResult<()> {
        let k = self.position(index)?;
        self.plants[k]
            .reset(eta, nu, t, seed)
            .map_err(|e| CoreError::InPlant {
                index: k,
                error: Box::new(e),
            })
    }

    /// Put `plant` in place of plant `index`; its sub-step must be that plant's.
    pub fn replace(&mut self, index: i64, plant: PlantStepper) -> CoreResult<()> {
        let k = self.position(index)?;
        let (dt, batch_dt) = (plant.config().dt, self.plants[k].config().dt);
        if dt != batch_dt {
            return Err(CoreError::PlantStep { dt, batch_dt });
        }
        self.plants[k] = plant;
        Ok(())
    }

    /// Hold row `i` of `tau` (row-major, of shape `shape`, which must be `(n, 3)`) on plant `i`
    /// for `substeps` sub-steps, on `threads` threads; with `active`, only the plants flagged
    /// ([`step_many`]).
    pub fn step(
        &mut self,
        tau: &[f64],
        shape: &[usize],
        substeps: u64,
        threads: usize,
        active: Option<&[bool]>,
    ) -> CoreResult<()> {
        self.step_until(tau, shape, substeps, threads, active, true, || true)
            .map(|_| ())
    }

    /// [`PlantBatch::step`] with a `monitor` asked every tick whether to go on, and the plants
    /// in still water stepped in lanes if `in_lanes` ([`step_many_until`]); returns whether the
    /// call completed.
    #[allow(clippy::too_many_arguments)]
    pub fn step_until(
        &mut self,
        tau: &[f64],
        shape: &[usize],
        substeps: u64,
        threads: usize,
        active: Option<&[bool]>,
        in_lanes: bool,
        monitor: impl FnMut() -> bool,
    ) -> CoreResult<bool> {
        let n = self.plants.len();
        if shape != [n, 3] || tau.len() != 3 * n {
            return Err(CoreError::WrongShape {
                name: "tau".into(),
                expected: format!("({n}, 3)"),
                got: shape.to_vec(),
            });
        }
        let taus: Vec<Vector3<f64>> = tau.chunks_exact(3).map(Vector3::from_row_slice).collect();
        step_many_until(
            &mut self.plants,
            &taus,
            substeps,
            threads,
            active,
            in_lanes,
            monitor,
        )
    }

    /// The states `[eta, nu]`, row after row (`(n, 6)`).
    pub fn states(&self) -> Vec<f64> {
        self.plants.iter().flat_map(|p| p.state()).collect()
    }

    /// The plants' times.
    pub fn times(&self) -> Vec<f64> {
        self.plants.iter().map(PlantStepper::t).collect()
    }

    /// The true disturbances now, row after row (`(n, 3)`).
    pub fn disturbances(&self) -> Vec<f64> {
        let d = |p: &PlantStepper| <[f64; 3]>::from(p.disturbance());
        self.plants.iter().flat_map(d).collect()
    }

    /// Whether each plant diverged.
    pub fn diverged(&self) -> Vec<bool> {
        let diverged = |p: &PlantStepper| matches!(p.status(), Status::Diverged { .. });
        self.plants.iter().map(diverged).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vessel::VesselParams;

    fn plant(dt: f64) -> PlantStepper {
        let v = Vessel::new(VesselParams::paper(), "vessel").unwrap();
        PlantStepper::new(plant_config(v, Disturbance::paper(), dt, 1e6, None).unwrap()).unwrap()
    }

    #[test]
    fn indices_shapes_and_steps_are_checked() {
        assert_eq!(
            PlantBatch::new(vec![]).unwrap_err(),
            CoreError::EmptyPlantBatch
        );
        let mut b = PlantBatch::new(vec![plant(1e-3), plant(1e-3)]).unwrap();
        let e = b.get(-1).unwrap_err().to_string();
        assert_eq!(e, "index: -1 is not a plant of the batch (0..2)");
        assert!(b.get(2).is_err() && b.get(1).is_ok());
        let e = b.replace(0, plant(2e-3)).unwrap_err().to_string();
        assert_eq!(e, "plant: its dt = 0.002 differs from the batch's 0.001");
        let e = b.step(&[0.0; 3], &[1, 3], 1, 1, None).unwrap_err();
        assert_eq!(e.to_string(), "tau: expected shape (2, 3), got [1, 3]");
        let nan = Vector3::new(f64::NAN, 0.0, 0.0);
        let e = b.reset(1, nan, Vector3::zeros(), 0.0, None).unwrap_err();
        assert!(e.to_string().starts_with("plant 1: eta[0]"), "{e}");
    }

    #[test]
    fn a_batch_steps_each_plant_as_alone() {
        let mut alone = plant(1e-3);
        let mut b = PlantBatch::new(vec![plant(1e-3), plant(1e-3)]).unwrap();
        b.step(&[1.0, 2.0, 0.5, 0.0, 0.0, 0.0], &[2, 3], 10, 2, None)
            .unwrap();
        alone.step(&Vector3::new(1.0, 2.0, 0.5), 10).unwrap();
        assert_eq!(b.states()[..6], alone.state());
        assert_ne!(b.states()[..6], b.states()[6..]);
        assert_eq!(b.times(), vec![alone.t(); 2]);
        assert_eq!(b.diverged(), vec![false; 2]);
    }
}
