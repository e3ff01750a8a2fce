//! Chunked runs: one chunk or many give the same result bit for bit.

use super::*;
use crate::controller::ControllerSpec;
use crate::controller::{DobSmc, Pid};
use crate::disturbance::Disturbance;
use crate::reference::RefColumns;
use crate::reference::{RefSample, TimeGrid};
use crate::vessel::Vessel;
use crate::vessel::VesselParams;
use nalgebra::Vector3;
use std::f64::consts::PI;

/// A circle of radius 15 m at 3 m/s (SET2's first piece): smooth, every channel moving.
fn circle(t: f64) -> RefSample {
    let (w, a) = (0.2, 0.2 * t);
    let (s, c) = a.sin_cos();
    RefSample {
        eta: Vector3::new(15.0 * s, -15.0 + 15.0 * c, -a),
        eta_dot: Vector3::new(3.0 * c, -3.0 * s, -w),
        eta_ddot: Vector3::new(-0.6 * s, -0.6 * c, 0.0),
    }
}

fn config(controller: &str, t_final: f64, record_every: u64) -> RunConfig {
    let plant = Vessel::new(VesselParams::paper(), "vessel").unwrap();
    let spec = match controller {
        "dobsmc" => ControllerSpec::DobSmc(DobSmc::paper(plant.clone()).unwrap()),
        _ => ControllerSpec::Pid(Pid::paper()),
    };
    let mut cfg = RunConfig::new(
        plant,
        Disturbance::paper(),
        spec,
        TimeGrid::new(1e-3, t_final).unwrap(),
        Vector3::new(0.5, 0.0, 0.1),
        Vector3::new(3.0, 0.0, 0.0),
    );
    cfg.record_every = record_every;
    cfg
}

fn reference(cfg: &RunConfig) -> Vec<RefSample> {
    cfg.grid.stage_times().into_iter().map(circle).collect()
}

#[test]
fn chunked_runs_equal_one_chunk_bit_for_bit() {
    for ctrl in ["dobsmc", "pid"] {
        // 1234.5 steps: a last partial step, chunk edges inside record intervals.
        let cfg = config(ctrl, 1.2345, 7);
        let r = reference(&cfg);
        let whole = simulate(&cfg, &r).unwrap();
        assert_eq!(whole.status, Status::Ok);
        assert_eq!(whole.steps, 1235);
        for m in [1usize, 2, 100, 617, 1234] {
            let mut run = Run::new(cfg.clone()).unwrap();
            run.advance(&r[..2 * m + 1]).unwrap();
            let mut k = 2 * m + 1;
            while k < r.len() {
                let end = (k + 2 * m).min(r.len());
                run.advance(&r[k..end]).unwrap();
                k = end;
            }
            assert_eq!(run.stages_received(), r.len() as u64);
            let out = run.finish().unwrap();
            assert_eq!(out, whole, "{ctrl}, chunks of {m} steps");
        }
    }
}

#[test]
fn columns_in_place_equal_samples() {
    let cfg = config("dobsmc", 0.3, 1);
    let r = reference(&cfg);
    let flat = |f: fn(&RefSample) -> Vector3<f64>| -> Vec<f64> {
        r.iter()
            .flat_map(|s| f(s).iter().copied().collect::<Vec<_>>())
            .collect()
    };
    let (a, b, c) = (flat(|s| s.eta), flat(|s| s.eta_dot), flat(|s| s.eta_ddot));
    let mut run = Run::new(cfg.clone()).unwrap();
    run.advance(&RefColumns::new(&a[..3 * 101], &b[..3 * 101], &c[..3 * 101]).unwrap())
        .unwrap();
    run.advance(&RefColumns::new(&a[3 * 101..], &b[3 * 101..], &c[3 * 101..]).unwrap())
        .unwrap();
    assert_eq!(run.finish().unwrap(), simulate(&cfg, &r).unwrap());
    let err = RefColumns::new(&a[..6], &b[..3], &c[..6]).unwrap_err();
    assert_eq!(
        err.to_string(),
        "reference: eta_d, eta_d_dot and eta_d_ddot must be (m, 3) arrays of one length, \
         got 6, 3 and 6 values"
    );
}

#[test]
fn records_every_k_and_indices() {
    let cfg = config("dobsmc", 0.01, 3);
    let out = simulate(&cfg, &reference(&cfg)).unwrap();
    // steps 0, 3, 6, 9 and t_final = 10 dt
    let expect: Vec<f64> = [0.0, 3.0, 6.0, 9.0]
        .iter()
        .map(|i| i * 1e-3)
        .chain([0.01])
        .collect();
    assert_eq!(out.records.t, expect);
    assert_eq!(out.records.d_hat.len(), 15);
    let m = out.metrics;
    assert_eq!(m.miac, out.miac);
    // The initial error is (0.5, 0, 0.1); over 10 ms it can only shrink a little.
    assert!(
        m.peak_error[0] >= 0.5 && m.peak_error[0] < 0.51,
        "{:?}",
        m.peak_error
    );
    assert!((m.peak_error[2] - 0.1).abs() < 1e-2);
    let dh = &out.records.d_hat[12..15];
    let d = &out.records.disturbance[12..15];
    let oe = m.observer_error.unwrap();
    for j in 0..3 {
        assert_eq!(oe[j], d[j] - dh[j]);
    }
    let pid = simulate(&config("pid", 0.01, 3), &reference(&cfg)).unwrap();
    assert_eq!(pid.metrics.observer_error, None);
    assert!(pid.metrics.control_effort.iter().all(|v| *v > 0.0));
}

#[test]
fn bad_chunks_and_early_finish_are_refused() {
    let cfg = config("pid", 0.01, 1);
    let r = reference(&cfg);
    let mut run = Run::new(cfg.clone()).unwrap();
    let err = run.advance(&r[..2]).unwrap_err();
    assert_eq!(
        err.to_string(),
        "reference: a chunk of 2 stage samples after 0 of 21 does not end on a step boundary \
         (the first chunk has 2 m + 1 samples, later ones 2 m)"
    );
    run.advance(&r[..5]).unwrap();
    assert_eq!(run.steps_taken(), 2);
    assert!(run.advance(&r[5..20]).is_err());
    let err = run.clone().finish().unwrap_err();
    assert_eq!(
        err.to_string(),
        "reference: the run has taken 2 of its 10 steps; give it the remaining stage samples before finishing"
    );
    run.advance(&r[5..]).unwrap();
    assert_eq!(run.finish().unwrap(), simulate(&cfg, &r).unwrap());
}

#[test]
fn divergence_stops_the_run_and_later_chunks_are_ignored() {
    let mut cfg = config("pid", 2.0, 1);
    cfg.divergence_bound = 4.0; // x (from 0.5 m at about 3 m/s) passes 4 m after about 1.2 s
    let r = reference(&cfg);
    let mut run = Run::new(cfg.clone()).unwrap();
    run.advance(&r[..3001]).unwrap();
    let Status::Diverged { time, reason, .. } = run.status().clone() else {
        panic!("expected divergence")
    };
    assert!(reason.starts_with("|x| = 4.00"), "{reason}");
    assert!(
        reason.ends_with("exceeded the divergence bound 4e0"),
        "{reason}"
    );
    assert!(time > 1.0 && time < 1.4, "{time}");
    run.advance(&r[3001..]).unwrap();
    let out = run.finish().unwrap();
    assert_eq!(out.t_end, time);
    assert_eq!(out, simulate(&cfg, &r).unwrap());
    assert_eq!(*out.records.t.last().unwrap(), time - 1e-3);
}

#[test]
fn heading_offset_of_a_full_turn_is_no_error() {
    let cfg = config("dobsmc", 0.5, 1);
    let mut turned = cfg.clone();
    turned.eta0[2] += 2.0 * PI;
    let (a, b) = (
        simulate(&cfg, &reference(&cfg)).unwrap(),
        simulate(&turned, &reference(&cfg)).unwrap(),
    );
    assert!(a.metrics.peak_error[2] > 0.09, "{:?}", a.metrics.peak_error);
    for j in 0..3 {
        assert!((a.metrics.peak_error[j] - b.metrics.peak_error[j]).abs() < 1e-12);
        assert!((a.metrics.miac[j] - b.metrics.miac[j]).abs() < 1e-12);
    }
}
