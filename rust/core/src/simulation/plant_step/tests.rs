//! Unit tests of `plant_step.rs` (a file of their own: the module stays under 800 lines).

use super::*;
use crate::controller::ControllerSpec;
use crate::simulation::simulate;
use crate::vessel::VesselParams;

fn paper() -> PlantConfig {
    let v = Vessel::new(VesselParams::paper(), "vessel").unwrap();
    PlantConfig::new(v, Disturbance::paper(), 1e-3)
}

#[test]
fn a_constant_force_steps_as_simulate_with_open_loop_bit_for_bit() {
    let cfg = paper();
    let tau = Vector3::new(30.0, -5.0, 2.0);
    let (eta0, nu0) = (Vector3::new(1.0, -2.0, 0.3), Vector3::new(0.5, 0.1, -0.05));
    let grid = TimeGrid::new(1e-3, 0.5).unwrap();
    let run = RunConfig::new(
        cfg.vessel.clone(),
        cfg.disturbance.clone(),
        ControllerSpec::OpenLoop(OpenLoop::new(tau).unwrap()),
        grid,
        eta0,
        nu0,
    );
    let reference = vec![RefSample::default(); grid.n_stages() as usize];
    let out = simulate(&run, &reference).unwrap();
    let mut p = PlantStepper::new(cfg).unwrap();
    p.reset(eta0, nu0, 0.0, None).unwrap();
    // In pieces of 1, 99, 200 and 200 sub-steps.
    for n in [1, 99, 200, 200] {
        p.step(&tau, n).unwrap();
    }
    let last = out.records.t.len() - 1;
    let x = p.state();
    assert_eq!(&x[..3], &out.records.eta[3 * last..3 * last + 3]);
    assert_eq!(&x[3..], &out.records.nu[3 * last..3 * last + 3]);
    assert_eq!(p.t(), 0.5);
    let d = Disturbance::paper().evaluate(0.5);
    assert_eq!(p.disturbance(), d);
}

#[test]
fn a_reset_at_t0_shifts_the_disturbance() {
    let mut p = PlantStepper::new(paper()).unwrap();
    p.reset(Vector3::zeros(), Vector3::zeros(), 2.5, None)
        .unwrap();
    p.step(&Vector3::zeros(), 10).unwrap();
    assert!((p.t() - 2.51).abs() < 1e-15);
    let want = Disturbance::paper().evaluate(2.51);
    assert!((p.disturbance() - want).norm() < 1e-12);
}

#[test]
fn bad_durations_and_forces_are_named() {
    let p = PlantStepper::new(paper()).unwrap();
    assert_eq!(
        p.substeps(0.0).unwrap_err().to_string(),
        "duration: must be > 0, got 0"
    );
    assert_eq!(
        p.substeps(-0.1).unwrap_err().to_string(),
        "duration: must be > 0, got -0.1"
    );
    assert_eq!(
        p.substeps(0.0015).unwrap_err().to_string(),
        "duration: must be a whole multiple of dt = 0.001, got 0.0015 (1.5 dt)"
    );
    assert_eq!(p.substeps(0.1).unwrap(), 100);
    let mut p = p;
    let err = p.step(&Vector3::new(0.0, f64::NAN, 0.0), 1).unwrap_err();
    assert_eq!(err.to_string(), "tau[1] must be finite, got NaN");
}

#[test]
fn a_duration_is_a_multiple_of_dt_by_the_rule_of_the_control_period() {
    use crate::sampling::Sampling;
    let p = PlantStepper::new(paper()).unwrap();
    let period = |t: f64| Sampling {
        period: t,
        delay: 0.0,
        noise_eta: Vector3::zeros(),
        noise_nu: Vector3::zeros(),
    };
    // Within 1e-9 of a whole number of sub-steps (relative): both accept, with the same count.
    for t in [0.01, 0.01 * (1.0 + 5e-10), 0.1 + 0.2, 7.0 * 1e-3] {
        let n = p.substeps(t).unwrap();
        assert_eq!(period(t).schedule(1e-3).unwrap().substeps, n, "{t}");
    }
    // Beyond it: both refuse, with the one error.
    for t in [0.01 * (1.0 + 2e-9), 0.01 * (1.0 + 1e-7), 0.0105] {
        let a = p.substeps(t).unwrap_err();
        let b = period(t).schedule(1e-3).unwrap_err();
        assert!(
            matches!(
                a,
                CoreError::NotMultiple {
                    name: "duration",
                    ..
                }
            ),
            "{a}"
        );
        assert!(
            matches!(
                b,
                CoreError::NotMultiple {
                    name: "sampling.period",
                    ..
                }
            ),
            "{b}"
        );
        let (a, b) = (a.to_string(), b.to_string());
        assert_eq!(
            a.strip_prefix("duration"),
            b.strip_prefix("sampling.period")
        );
    }
}

#[test]
fn a_diverged_plant_must_be_reset() {
    let mut cfg = paper();
    cfg.divergence_bound = 10.0;
    let mut p = PlantStepper::new(cfg).unwrap();
    p.step(&Vector3::new(1e4, 0.0, 0.0), 1000).unwrap();
    assert!(matches!(p.status(), Status::Diverged { .. }));
    let t = p.t();
    assert!(t > 0.0 && t < 1.0, "{t}");
    let err = p.step(&Vector3::zeros(), 1).unwrap_err().to_string();
    assert!(err.starts_with("step: the plant diverged at t = "), "{err}");
    p.reset(Vector3::zeros(), Vector3::zeros(), 0.0, None)
        .unwrap();
    p.step(&Vector3::zeros(), 1).unwrap();
    assert_eq!(p.status(), &Status::Ok);
}

#[test]
fn the_state_a_step_ends_on_is_checked() {
    let mut p = PlantStepper::new(paper()).unwrap();
    p.step(&Vector3::new(1e308, 0.0, 0.0), 1).unwrap();
    assert_eq!(p.status().reason(), "x became non-finite (NaN)");
    assert_eq!(p.t(), 1e-3);
    let err = p.step(&Vector3::zeros(), 1).unwrap_err().to_string();
    assert!(
        err.starts_with("step: the plant diverged at t = 0.001"),
        "{err}"
    );
    p.reset(Vector3::zeros(), Vector3::zeros(), 0.0, None)
        .unwrap();
    assert_eq!(p.status(), &Status::Ok);
    let big = Vector3::new(2e8, 0.0, 0.0);
    let err = p.reset(Vector3::zeros(), big, 0.0, None).unwrap_err();
    assert!(
        err.to_string().starts_with("nu[0]: must be within"),
        "{err}"
    );
}

#[test]
fn a_stopped_step_ends_on_a_chunk_boundary_and_chunks_change_no_bit() {
    let tau = Vector3::new(30.0, -5.0, 2.0);
    let mut whole = PlantStepper::new(paper()).unwrap();
    whole.step(&tau, 3 * CHUNK_STEPS + 7).unwrap();
    let mut asked = 0;
    let mut p = PlantStepper::new(paper()).unwrap();
    let done = p
        .step_until(&tau, 3 * CHUNK_STEPS + 7, &mut || {
            asked += 1;
            asked == 2
        })
        .unwrap();
    assert!(!done);
    assert_eq!(p.steps_taken(), 2 * CHUNK_STEPS);
    let mut q = PlantStepper::new(paper()).unwrap();
    assert!(q
        .step_until(&tau, 3 * CHUNK_STEPS + 7, &mut || false)
        .unwrap());
    assert_eq!(q.state(), whole.state());
}

#[test]
fn a_call_bound_a_coarse_time_and_a_huge_dt_are_refused() {
    let p = PlantStepper::new(paper()).unwrap();
    let e = p.substeps(1e300).unwrap_err().to_string();
    assert!(e.starts_with("duration: 1e300 s is 1e303 sub-steps"), "{e}");
    assert_eq!(p.substeps(1e5).unwrap(), MAX_CALL_STEPS);
    let mut p = p;
    let e = p.reset(Vector3::zeros(), Vector3::zeros(), 1e17, None);
    assert!(matches!(e, Err(CoreError::TimeTooCoarse { name: "t", .. })));
    p.reset(
        Vector3::zeros(),
        Vector3::zeros(),
        2f64.powi(33) - 0.5,
        None,
    )
    .unwrap();
    let e = p.step(&Vector3::zeros(), 1000);
    assert!(matches!(
        e,
        Err(CoreError::TimeTooCoarse {
            name: "duration",
            ..
        })
    ));
    let mut cfg = paper();
    cfg.dt = 1e300;
    let e = PlantStepper::new(cfg).unwrap_err();
    assert!(matches!(e, CoreError::PlantStepTooLong { .. }), "{e}");
}

#[test]
fn step_many_equals_stepping_one_by_one_for_any_thread_count() {
    let mk = |i: usize| {
        let mut p = PlantStepper::new(paper()).unwrap();
        let eta = Vector3::new(i as f64, 0.0, 0.1 * i as f64);
        p.reset(eta, Vector3::zeros(), 0.0, None).unwrap();
        p
    };
    let taus: Vec<Vector3<f64>> = (0..7)
        .map(|i| Vector3::new(5.0 * i as f64, 1.0, -0.5))
        .collect();
    let mut serial: Vec<PlantStepper> = (0..7).map(mk).collect();
    for (p, tau) in serial.iter_mut().zip(&taus) {
        p.step(tau, 1000).unwrap();
    }
    for threads in [1, 2, 5] {
        let mut batch: Vec<PlantStepper> = (0..7).map(mk).collect();
        step_many(&mut batch, &taus, 1000, threads, None).unwrap();
        for (a, b) in batch.iter().zip(&serial) {
            assert_eq!(a.state(), b.state());
        }
    }
    assert_ne!(serial[1].state(), serial[2].state());
    let mut bad = taus.clone();
    bad[3][2] = f64::INFINITY;
    let err = step_many(&mut serial, &bad, 1, 1, None)
        .unwrap_err()
        .to_string();
    assert_eq!(err, "tau[3, 2] must be finite, got inf");
    // Inactive plants are neither checked nor stepped.
    let before: Vec<[f64; 6]> = serial.iter().map(PlantStepper::state).collect();
    let active = [true, true, true, false, true, true, true];
    step_many(&mut serial, &bad, 10, 2, Some(&active)).unwrap();
    assert_eq!(serial[3].state(), before[3]);
    assert_ne!(serial[4].state(), before[4]);
}
