//! Tests of the optional stages: actuators, sampled-data control, environment.

use super::*;
use crate::actuator::Actuator;
use crate::actuator::ForceLimits;
use crate::controller::ControllerSpec;
use crate::controller::{DobSmc, Pid};
use crate::disturbance::Disturbance;
use crate::reference::RefSample;
use crate::reference::TimeGrid;
use crate::sampling::Sampling;
use crate::vessel::{Vessel, VesselParams};
use nalgebra::Vector3;

/// A straight line along x at 1 m/s, sampled on the stage grid.
fn line(grid: &TimeGrid) -> Vec<RefSample> {
    grid.stage_times()
        .iter()
        .map(|&t| RefSample {
            eta: Vector3::new(t, 0.0, 0.0),
            eta_dot: Vector3::new(1.0, 0.0, 0.0),
            eta_ddot: Vector3::zeros(),
        })
        .collect()
}

fn config(controller: ControllerSpec, t_final: f64) -> RunConfig {
    config_dt(controller, t_final, 1e-3)
}

fn config_dt(controller: ControllerSpec, t_final: f64, dt: f64) -> RunConfig {
    let plant = Vessel::new(VesselParams::paper(), "vessel").unwrap();
    RunConfig::new(
        plant,
        Disturbance::paper(),
        controller,
        TimeGrid::new(dt, t_final).unwrap(),
        Vector3::new(0.5, -0.3, 0.1),
        Vector3::new(1.0, 0.0, 0.0),
    )
}

fn controllers() -> Vec<ControllerSpec> {
    let model = Vessel::new(VesselParams::paper(), "model").unwrap();
    vec![
        ControllerSpec::DobSmc(DobSmc::paper(model).unwrap()),
        ControllerSpec::Pid(Pid::paper()),
    ]
}

#[test]
fn infinite_limits_reproduce_the_paper_path_bit_for_bit() {
    for c in controllers() {
        let base = config(c, 2.0);
        let reference = line(&base.grid);
        let a = simulate(&base, &reference).unwrap();
        let mut ext = base.clone();
        ext.optional_stages.actuator = Actuator::Forces(ForceLimits {
            max: Vector3::repeat(f64::INFINITY),
            rate: Vector3::repeat(f64::INFINITY),
            initial: Vector3::zeros(),
        });
        let b = simulate(&ext, &reference).unwrap();
        assert!(a.extras.is_none() && b.extras.is_some());
        assert_eq!(a.records, b.records);
        assert_eq!(a.miac, b.miac);
    }
}

#[test]
fn sampled_data_converges_to_continuous_at_first_order() {
    for c in controllers() {
        let base = config_dt(c, 2.0, 2.5e-4);
        let reference = line(&base.grid);
        let cont = simulate(&base, &reference).unwrap();
        let n = cont.records.t.len();
        let end = |r: &RunOutput| {
            Vector3::new(
                r.records.eta[3 * n - 3],
                r.records.eta[3 * n - 2],
                r.records.eta[3 * n - 1],
            )
        };
        let mut errors = Vec::new();
        for period in [0.002, 0.001, 0.0005] {
            let mut cfg = base.clone();
            cfg.optional_stages.sampling = Some(Sampling {
                period,
                delay: 0.0,
                noise_eta: Vector3::zeros(),
                noise_nu: Vector3::zeros(),
            });
            let out = simulate(&cfg, &reference).unwrap();
            assert_eq!(out.status, Status::Ok);
            let miac_err = (0..3)
                .map(|j| (out.miac[j] - cont.miac[j]).abs())
                .sum::<f64>();
            errors.push((miac_err, (end(&out) - end(&cont)).norm()));
        }
        for w in errors.windows(2) {
            // Halving T_c about halves the deviation (first order): ratio in [1.6, 2.6].
            let r_miac = w[0].0 / w[1].0;
            assert!(
                (1.6..2.6).contains(&r_miac),
                "MIAC deviation ratio {r_miac}: {errors:?}"
            );
        }
    }
}

#[test]
fn force_limits_hold_in_the_records() {
    let c = controllers().remove(0);
    let mut cfg = config(c, 3.0);
    let reference = line(&cfg.grid);
    let (max, rate, period) = (
        Vector3::new(20.0, 25.0, 15.0),
        Vector3::new(200.0, 300.0, 100.0),
        0.01,
    );
    cfg.optional_stages.actuator = Actuator::Forces(ForceLimits {
        max,
        rate,
        initial: Vector3::zeros(),
    });
    cfg.optional_stages.sampling = Some(Sampling {
        period,
        delay: 0.02,
        noise_eta: Vector3::repeat(0.01),
        noise_nu: Vector3::repeat(0.01),
    });
    let out = simulate(&cfg, &reference).unwrap();
    let tau = &out.records.tau;
    let ext = out.extras.unwrap();
    assert!(
        ext.limited_updates > 0,
        "the limits should be active at the start"
    );
    for i in 0..out.records.t.len() {
        for j in 0..3 {
            assert!(tau[3 * i + j].abs() <= max[j]);
            if i > 0 {
                let step = (tau[3 * i + j] - tau[3 * i - 3 + j]).abs();
                assert!(
                    step <= rate[j] * period * (1.0 + 1e-12),
                    "rate exceeded at {i}: {step}"
                );
            }
        }
    }
    // Same seed, same run; another seed, another noise.
    let again = simulate(&cfg, &reference).unwrap();
    assert_eq!(again.records, out.records);
    cfg.optional_stages.seed = 1;
    let other = simulate(&cfg, &reference).unwrap();
    assert_ne!(other.records.eta, out.records.eta);
}

#[test]
fn chunks_give_the_one_chunk_result_bit_for_bit() {
    use crate::environment::{Current, Hull, Jonswap, WaveSpec};
    for sampled in [false, true] {
        let c = controllers().remove(0);
        let mut cfg = config(c, 1.0);
        cfg.optional_stages.environment.current = Some(Current::constant(0.2, 1.0));
        cfg.optional_stages.environment.waves = Some(WaveSpec {
            spectrum: Jonswap {
                hs: 0.03,
                tp: 1.0,
                gamma: 3.3,
            },
            direction: 0.5,
            n_components: 8,
            omega_min: 3.0,
            omega_max: 18.0,
            hull: Hull {
                length: 1.255,
                beam: 0.29,
                draft: 0.064,
            },
        });
        if sampled {
            cfg.optional_stages.sampling = Some(Sampling {
                period: 0.005,
                delay: 0.005,
                noise_eta: Vector3::repeat(0.01),
                noise_nu: Vector3::repeat(0.01),
            });
        }
        let reference = line(&cfg.grid);
        let whole = simulate(&cfg, &reference).unwrap();
        let mut run = Run::new(cfg.clone()).unwrap();
        // Chunks of 1 + 2*37 samples, then 2*37, ..., and the rest.
        let mut at = 0;
        let mut first = true;
        while at < reference.len() {
            let len = if first { 75 } else { 74 }.min(reference.len() - at);
            run.advance(&reference[at..at + len]).unwrap();
            at += len;
            first = false;
        }
        let chunked = run.finish().unwrap();
        assert_eq!(chunked, whole, "sampled = {sampled}");
        // A chunk that does not end on a step boundary is refused.
        let mut bad = Run::new(cfg).unwrap();
        assert!(bad.advance(&reference[..4]).is_err());
    }
}

#[test]
fn the_papers_stages_are_zero_sized() {
    use crate::simulation::stages::{Continuous, Ideal, StillWater};
    assert_eq!(std::mem::size_of::<Ideal>(), 0);
    assert_eq!(std::mem::size_of::<Continuous>(), 0);
    assert_eq!(std::mem::size_of::<StillWater>(), 0);
}

#[test]
fn errors_carry_their_values_as_fields() {
    use crate::error::CoreError;
    let smp = Sampling {
        period: 0.0025,
        delay: 0.0,
        noise_eta: Vector3::zeros(),
        noise_nu: Vector3::zeros(),
    };
    match smp.schedule(1e-3) {
        Err(CoreError::NotMultiple {
            name, value, unit, ..
        }) => {
            assert_eq!((name, value, unit), ("sampling.period", 0.0025, 1e-3));
        }
        other => panic!("expected NotMultiple, got {other:?}"),
    }
    // Rate limits with continuous-time control: refused by the core, before the loop.
    let mut cfg = config(controllers().remove(1), 0.1);
    cfg.optional_stages.actuator = Actuator::Forces(ForceLimits {
        max: Vector3::repeat(10.0),
        rate: Vector3::repeat(1.0),
        initial: Vector3::zeros(),
    });
    assert_eq!(
        Run::new(cfg).unwrap_err(),
        CoreError::RateLimitNeedsSampling
    );
}
