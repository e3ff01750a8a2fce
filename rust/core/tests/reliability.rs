//! Reliability of the core's entry points: the memory guard's exact message, divergence with
//! its time against an analytic solution, and bit-identical reruns.

use nalgebra::Vector3;
use usvcore_core::controller::{ControllerSpec, DobSmc, Pid};
use usvcore_core::disturbance::Disturbance;
use usvcore_core::reference::{RefSample, TimeGrid};
use usvcore_core::simulation::{check_record_budget, simulate, RunConfig, Status};
use usvcore_core::vessel::{Vessel, VesselParams};
use usvcore_core::CoreError;

#[test]
fn a_year_at_1khz_is_refused_with_a_record_every_that_fits() {
    let grid = TimeGrid::new(1e-3, 365.0 * 86400.0).unwrap();
    let err = check_record_budget(&grid, 1, 4 << 30).unwrap_err();
    assert_eq!(
        err.to_string(),
        "record_every: the run would record 31536000001 samples (6307200000200 bytes), over the limit of \
         4294967296 bytes (max_record_bytes); use record_every >= 1469 or a shorter t_final"
    );
    // With it the year fits: the reference is held one chunk at a time, not for 6.3e10 stages.
    assert_eq!(check_record_budget(&grid, 1469, 4 << 30), Ok(()));
    // The suggestion is right: 1469 fits the records, 1468 does not.
    let CoreError::TooLarge {
        suggested_record_every,
        ..
    } = err
    else {
        panic!()
    };
    let per_sample = 25 * 8;
    let samples = |k: u64| grid.n_steps() / k + 1 + u64::from(grid.n_steps() % k != 0);
    assert!(samples(suggested_record_every) * per_sample <= 4 << 30);
    assert!(samples(suggested_record_every - 1) * per_sample > 4 << 30);
}

#[test]
fn the_reference_counts_one_chunk_at_a_time() {
    // 10^6 steps: the records at record_every = 1000 are tiny, and of the 2000001 stage samples
    // a run holds one chunk (2 * 2^12 + 1 samples) at a time, whatever its length.
    let grid = TimeGrid::new(1e-3, 1000.0).unwrap();
    assert_eq!(check_record_budget(&grid, 1000, 10_000_000), Ok(()));
    let err = check_record_budget(&grid, 1000, 2_000_000).unwrap_err();
    assert_eq!(
        err.to_string(),
        "the run needs the reference at 8193 RK4 stage times (2359584 bytes with \
         temporaries), over the limit of 2000000 bytes (max_record_bytes) whatever \
         record_every is; use a larger dt or a shorter t_final"
    );
}

/// Surge with negative damping and no control: `u' = a u`, `a = X_u / (m - X_udot)`.
fn unstable_surge(bound: f64, dt: f64, t_final: f64) -> (RunConfig, Vec<RefSample>) {
    let mut p = VesselParams::paper();
    p.x_u = 1.0;
    let plant = Vessel::new(p, "vessel").unwrap();
    let zero = Pid {
        kp: Vector3::zeros(),
        kd: Vector3::zeros(),
        ki: Vector3::zeros(),
        ..Pid::paper()
    };
    let grid = TimeGrid::new(dt, t_final).unwrap();
    let mut cfg = RunConfig::new(
        plant,
        Disturbance::none(),
        ControllerSpec::Pid(zero),
        grid,
        Vector3::zeros(),
        Vector3::new(3.0, 0.0, 0.0),
    );
    cfg.divergence_bound = bound;
    let reference = vec![RefSample::default(); grid.n_stages() as usize];
    (cfg, reference)
}

#[test]
fn divergence_time_matches_the_exponential_solution() {
    let (bound, dt) = (1e3, 1e-2);
    let (cfg, reference) = unstable_surge(bound, dt, 100.0);
    let out = simulate(&cfg, &reference).unwrap();
    // x(t) = (3 / a) (exp(a t) - 1); the PID integral xi = -int x dt (an internal state, bounded
    // like the others) reaches the bound first, at the root t* of
    // (3 / a) ((exp(a t) - 1) / a - t) = bound.
    let a = 1.0 / 25.8;
    let xi = |t: f64| 3.0 / a * (((a * t).exp() - 1.0) / a - t);
    let (mut lo, mut hi) = (0.0, 100.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if xi(mid) > bound {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let t_star = hi;
    assert!(
        3.0 / a * ((a * t_star).exp() - 1.0) < bound,
        "x must still be inside the bound"
    );
    let Status::Diverged {
        time,
        reason,
        last_valid,
    } = out.status
    else {
        panic!("expected divergence, got {:?}", out.status)
    };
    let first_step_after = (t_star / dt).ceil() * dt;
    assert!(
        (time - first_step_after).abs() < 1e-9,
        "time {time}, t* {t_star}"
    );
    assert!((last_valid.unwrap() - (time - dt)).abs() < 1e-9);
    assert!(
        reason.starts_with("|controller state z[0]| = 1.00"),
        "{reason}"
    );
    assert!(
        reason.ends_with("exceeded the divergence bound 1e3"),
        "{reason}"
    );
    // Records stop at the last valid step and hold only finite numbers.
    assert_eq!(*out.records.t.last().unwrap(), last_valid.unwrap());
    assert!(out
        .records
        .eta
        .iter()
        .chain(&out.records.nu)
        .all(|v| v.is_finite()));
    assert!(out.records.eta.chunks(3).all(|r| r[0].abs() <= bound));
    // MIAC covers the valid part only: e = x here, so it is the mean of x over [0, last_valid].
    let tv = last_valid.unwrap();
    let mean_x = 3.0 / a * (((a * tv).exp() - 1.0) / (a * tv) - 1.0);
    assert!(
        (out.miac[0] - mean_x).abs() < 1e-3 * mean_x,
        "{} vs {mean_x}",
        out.miac[0]
    );
}

#[test]
fn negative_gain_diverges_and_reruns_are_bit_identical() {
    let plant = Vessel::new(VesselParams::paper(), "vessel").unwrap();
    let mut c = DobSmc::paper(plant.clone()).unwrap();
    c.k = Vector3::repeat(-10.0);
    let grid = TimeGrid::new(1e-3, 10.0).unwrap();
    let cfg = RunConfig::new(
        plant,
        Disturbance::paper(),
        ControllerSpec::DobSmc(c),
        grid,
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::zeros(),
    );
    let reference = vec![RefSample::default(); grid.n_stages() as usize];
    let a = simulate(&cfg, &reference).unwrap();
    assert!(
        matches!(a.status, Status::Diverged { .. }),
        "{:?}",
        a.status
    );
    let b = simulate(&cfg, &reference).unwrap();
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.records.eta), bits(&b.records.eta));
    assert_eq!(bits(&a.records.tau), bits(&b.records.tau));
    assert_eq!(a.status, b.status);
}

#[test]
fn bad_mass_and_observer_gain_are_errors_not_hangs() {
    let mut p = VesselParams::paper();
    p.m = 1e308;
    p.x_udot = -1e308; // m - X_udot overflows
    let err = Vessel::new(p, "vessel").unwrap_err();
    assert_eq!(
        err.to_string(),
        "vessel: the mass matrix M of (4) must be invertible with a positive-definite symmetric \
         part (entry 0 (column-major) of M overflows to inf)"
    );
    let plant = Vessel::new(VesselParams::paper(), "vessel").unwrap();
    for h in [1e300, 1e-300, 0.0, 1e-3] {
        let r = DobSmc::new(
            plant.clone(),
            Vector3::repeat(10.0),
            Vector3::repeat(100.0),
            0.1,
            nalgebra::Matrix3::identity() * h,
            Vector3::zeros(),
            usvcore_core::controller::dobsmc::LawForm::Exact,
        );
        // det(1e300 I) overflows and (1e-300 I)^-1 is not finite: refused, like a singular H.
        assert_eq!(r.is_ok(), h == 1e-3, "h = {h}: {:?}", r.err());
    }
}

#[test]
fn huge_record_every_with_a_tiny_budget_does_not_overflow() {
    // Found by `cargo fuzz run run_config`: the suggestion computed `record_every + 1`.
    let grid = TimeGrid::new(1e-3, 1.0).unwrap();
    let err = check_record_budget(&grid, u64::MAX, 100).unwrap_err();
    assert_eq!(
        err.to_string(),
        "max_record_bytes: must be at least 400 bytes (the first and the last sample), got 100"
    );
    let err = check_record_budget(&grid, u64::MAX, 500).unwrap_err();
    assert_eq!(
        err.to_string(),
        "the run needs the reference at 2001 RK4 stage times (576288 bytes with temporaries), \
         over the limit of 500 bytes (max_record_bytes) whatever record_every is; use a larger \
         dt or a shorter t_final"
    );
}
