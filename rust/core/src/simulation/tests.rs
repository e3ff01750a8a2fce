//! Tests of the closed loop on the paper's configuration.

use super::closed_loop::{StageIn, StageSystem};
use super::records::Row;
use super::stages::{
    ActuatorStage, Continuous, EnvironmentStage, Ideal, SamplingStage, StillWater, VesselDynamics,
};
use super::*;
use crate::controller::dobsmc::LawForm;
use crate::controller::{ControllerSpec, DobSmc, Pid};
use crate::disturbance::Disturbance;
use crate::integrator::{rk4_step, rk4_step_from_k1, Ode, System};
use crate::kinematics::Rotation;
use crate::reference::TimeGrid;
use crate::vessel::{Vessel, VesselParams};
use nalgebra::{Matrix3, Vector3};

/// A straight line at 1 m/s along x, sampled on the stage grid.
fn line_reference(grid: &TimeGrid) -> Vec<RefSample> {
    (0..grid.n_stages())
        .map(|k| {
            let t = grid.stage_time(k);
            RefSample {
                eta: Vector3::new(t, 0.0, 0.0),
                eta_dot: Vector3::new(1.0, 0.0, 0.0),
                eta_ddot: Vector3::zeros(),
            }
        })
        .collect()
}

fn paper_vessel() -> Vessel {
    Vessel::new(VesselParams::paper(), "vessel").unwrap()
}

fn run_with(controller: ControllerSpec, d: Disturbance, dt: f64, tf: f64) -> RunOutput {
    let grid = TimeGrid::new(dt, tf).unwrap();
    let reference = line_reference(&grid);
    let cfg = RunConfig::new(
        paper_vessel(),
        d,
        controller,
        grid,
        Vector3::new(0.5, -0.3, 0.2),
        Vector3::new(1.0, 0.0, 0.0),
    );
    simulate(&cfg, &reference).unwrap()
}

fn row(v: &[f64], i: usize) -> Vector3<f64> {
    Vector3::new(v[3 * i], v[3 * i + 1], v[3 * i + 2])
}

#[test]
fn observer_error_follows_exp_minus_lt_with_constant_d() {
    // (25): d-tilde-dot = -L d-tilde for constant d, whatever tau does.
    let d = Vector3::new(4.0, -3.0, 2.0);
    let h = Matrix3::new(0.2, 0.03, 0.0, -0.01, 0.15, 0.02, 0.0, 0.01, 0.3);
    let c = DobSmc::new(
        paper_vessel(),
        Vector3::repeat(10.0),
        Vector3::repeat(100.0),
        0.1,
        h,
        Vector3::new(1.0, 1.0, -1.0),
        LawForm::Exact,
    )
    .unwrap();
    let l = c.observer.l;
    let out = run_with(
        ControllerSpec::DobSmc(c),
        Disturbance::constant(d),
        1e-3,
        3.0,
    );
    let rec = &out.records;
    let dt0 = d - row(&rec.d_hat, 0);
    let mut worst: f64 = 0.0;
    for i in (0..rec.len()).step_by(250) {
        let t = rec.t[i];
        let expected = (-l * t).exp() * dt0;
        let got = row(&rec.disturbance, i) - row(&rec.d_hat, i);
        worst = worst.max((got - expected).norm());
    }
    assert!(
        worst < 1e-6,
        "max |d-tilde - exp(-Lt) d-tilde(0)| = {worst:e}"
    );
}

fn dobsmc(k: Vector3<f64>, form: LawForm) -> ControllerSpec {
    ControllerSpec::DobSmc(
        DobSmc::new(
            paper_vessel(),
            k,
            Vector3::repeat(100.0),
            0.1,
            Matrix3::identity() * 0.1309,
            Vector3::zeros(),
            form,
        )
        .unwrap(),
    )
}

fn max_tau_difference(a: &RunOutput, b: &RunOutput) -> f64 {
    a.records
        .tau
        .iter()
        .zip(&b.records.tau)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn printed_and_exact_forms_of_17_agree_for_scalar_gains() {
    let k = Vector3::repeat(10.0);
    let a = run_with(dobsmc(k, LawForm::Exact), Disturbance::paper(), 1e-3, 2.0);
    let b = run_with(dobsmc(k, LawForm::Printed), Disturbance::paper(), 1e-3, 2.0);
    let diff = max_tau_difference(&a, &b);
    assert!(diff < 1e-9, "tau differs by {diff:e}");
}

#[test]
fn forms_of_17_differ_for_unequal_k() {
    // With K = diag(2, 5, 9) the printed form leaves (K R - R K) nu in s-dot of (16).
    let k = Vector3::new(2.0, 5.0, 9.0);
    let a = run_with(dobsmc(k, LawForm::Exact), Disturbance::none(), 1e-3, 2.0);
    let b = run_with(dobsmc(k, LawForm::Printed), Disturbance::none(), 1e-3, 2.0);
    let diff = max_tau_difference(&a, &b);
    assert!(
        diff > 1e-3,
        "forms should differ for unequal K, differ by {diff:e}"
    );
}

/// The loop's right-hand side computing `R(psi)` itself at every stage: an [`Ode`], which the
/// integrator steps without the one-stage-ahead option.
struct Plain<'a, S>(&'a S);

impl<P, C, A, M, E> Ode<N_STATE> for Plain<'_, StageSystem<'_, P, C, A, M, E>>
where
    P: VesselDynamics,
    C: Controller,
    A: ActuatorStage,
    M: SamplingStage,
    E: EnvironmentStage,
{
    type Input = StageIn<E::Stage>;
    fn f(&self, t: f64, x: &State, input: &Self::Input) -> State {
        self.0.evaluate(t, x, input, Rotation::new(x[2])).0
    }
}

fn the_ahead_option_is_bit_for_bit_for<C: Controller>(c: &C) {
    let plant = paper_vessel();
    let sys = StageSystem {
        plant: &plant,
        controller: c,
        actuator: &Ideal,
        idle: Ideal.initial(),
        sampling: &Continuous,
        env: &StillWater,
        shared_forces: super::closed_loop::shares_velocity_forces(&plant, c),
    };
    let mut x = State::zeros();
    // Headings near a quadrant boundary and far from zero, a large yaw rate.
    for (i, v) in [3.0, -1.0, 1.57, 0.4, -0.2, 2.5, 0.1, -0.3, 0.2]
        .iter()
        .enumerate()
    {
        x[i] = *v;
    }
    let r = |t: f64| crate::trajectory::PaperPath::Set2.sample(t);
    let input = |t: f64, d: [f64; 3]| StageIn {
        reference: r(t),
        d: Vector3::from(d),
        env: (),
    };
    let (start, mid, end) = (
        input(0.3, [1.0, -2.0, 0.5]),
        input(0.35, [1.1, -2.1, 0.4]),
        input(0.4, [1.2, -2.2, 0.3]),
    );
    let h = 2e-3; // RK4 is stable at the paper's gains for h below about 5e-3
    let mut xa = x;
    let mut xb = x;
    let mut rot = Rotation::new(x[2]);
    for step in 0..500 {
        let t = 0.3 + step as f64 * h;
        xa = rk4_step(&Plain(&sys), t, h, &xa, [&start, &mid, &end]);
        let rot2 = sys.ahead_of_stage(&xb, &xb, 0.5 * h);
        let k1b = sys.evaluate(t, &xb, &start, rot).0;
        (xb, rot) = rk4_step_from_k1(&sys, t, h, &xb, (&k1b, rot2), &mid, &end);
        assert!(xb.iter().all(|v| v.is_finite()));
        assert_eq!(rot, Rotation::new(xb[2]));
        let bits = |v: &State| v.iter().map(|e| e.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&xa), bits(&xb), "step {step}");
    }
}

#[test]
fn the_one_stage_ahead_rotation_is_the_plain_step_bit_for_bit() {
    let c3 = DobSmc::new(
        paper_vessel(),
        Vector3::new(2.0, 5.0, 9.0),
        Vector3::repeat(100.0),
        0.1,
        Matrix3::identity() * 0.1309,
        Vector3::zeros(),
        LawForm::Exact,
    )
    .unwrap();
    the_ahead_option_is_bit_for_bit_for(&c3);
    the_ahead_option_is_bit_for_bit_for(&Pid::paper());
}

/// `push` tracks the one value of a row the recorder's `keep` has not checked before it,
/// `eta_d-dot` (the rest is checked there and by the divergence check).
#[test]
fn records_know_whether_every_value_is_finite() {
    let mut rec = Records::with_capacity(2, true).unwrap();
    let v = Vector3::new(1.0, 2.0, 3.0);
    let row = |reference| Row {
        t: 0.5,
        eta: v,
        nu: v,
        reference,
        error: v,
        tau: v,
        d: v,
        d_hat: Some(v),
    };
    let good = RefSample::default();
    rec.push(&row(&good));
    assert!(rec.is_finite());
    let bad = RefSample {
        eta_dot: Vector3::new(0.0, f64::NAN, 0.0),
        ..RefSample::default()
    };
    rec.push(&row(&bad));
    assert!(!rec.is_finite());
    assert_eq!(rec.len(), 2);
    assert_eq!(rec.d_hat.len(), 6);
}

#[test]
fn records_hold_endpoints_and_record_every() {
    let out = run_with(
        ControllerSpec::Pid(Pid::paper()),
        Disturbance::none(),
        1e-2,
        1.005,
    );
    // 100 full steps + a 0.005 s step: 101 steps, 102 samples.
    assert_eq!(out.steps, 101);
    assert_eq!(out.records.len(), 102);
    assert_eq!(*out.records.t.last().unwrap(), 1.005);
    let grid = TimeGrid::new(1e-2, 1.005).unwrap();
    let mut cfg = RunConfig::new(
        paper_vessel(),
        Disturbance::none(),
        ControllerSpec::Pid(Pid::paper()),
        grid,
        Vector3::zeros(),
        Vector3::zeros(),
    );
    cfg.record_every = 10;
    let sub = simulate(&cfg, &line_reference(&grid)).unwrap();
    // steps 0, 10, ..., 100 and the final time.
    assert_eq!(sub.records.t.len(), 12);
    assert!((sub.records.t[10] - 1.0).abs() < 1e-12);
}

#[test]
fn too_large_is_refused_before_running() {
    let grid = TimeGrid::new(1e-3, 365.0 * 86400.0).unwrap();
    let cfg = RunConfig::new(
        paper_vessel(),
        Disturbance::none(),
        ControllerSpec::Pid(Pid::paper()),
        grid,
        Vector3::zeros(),
        Vector3::zeros(),
    );
    match cfg.validate() {
        Err(CoreError::TooLarge {
            suggested_record_every,
            ..
        }) => {
            // The suggestion fits the records, and that is all a year at 1 kHz needs: the
            // reference comes in chunks, so its 6.3e10 stages are never held at once.
            let mut ok = cfg.clone();
            ok.record_every = suggested_record_every;
            assert_eq!(ok.validate(), Ok(()));
        }
        other => panic!("expected TooLarge, got {other:?}"),
    }
}

#[test]
fn negative_gain_diverges_with_time() {
    let pid = Pid {
        kp: Vector3::repeat(-100.0),
        kd: Vector3::repeat(100.0),
        ki: Vector3::zeros(),
        ..Pid::paper()
    };
    let out = run_with(ControllerSpec::Pid(pid), Disturbance::none(), 1e-3, 200.0);
    match out.status {
        Status::Diverged { time, .. } => {
            assert!(time > 0.0 && time < 200.0);
            assert!(out.records.eta.iter().all(|v| v.is_finite()));
            assert!(*out.records.t.last().unwrap() <= time);
        }
        Status::Ok => panic!("expected divergence"),
    }
}

/// A run whose state stays within the bound but whose sample or indices would not be finite
/// ends as diverged at that step, with the indices of the steps before it (issue 15).
fn open_loop_from(x0: f64, tau: Vector3<f64>) -> RunOutput {
    let grid = TimeGrid::new(1e-3, 0.01).unwrap();
    let reference = line_reference(&grid);
    let mut cfg = RunConfig::new(
        paper_vessel(),
        Disturbance::none(),
        ControllerSpec::OpenLoop(crate::controller::OpenLoop { tau }),
        grid,
        Vector3::new(x0, 0.0, 0.0),
        Vector3::zeros(),
    );
    cfg.divergence_bound = 1.7e308;
    simulate(&cfg, &reference).unwrap()
}

#[test]
fn an_overflowing_index_ends_the_run_as_diverged() {
    // |e_x| = 1.7e308 at t = 0 and t = h: (|e_0| + |e_1|) / 2 h overflows at the second step.
    let out = open_loop_from(1.7e308, Vector3::zeros());
    assert_eq!(
        out.status,
        Status::Diverged {
            time: 1e-3,
            reason: "the MIAC (44) integral of x overflowed (|e_x| = 1.7e308)".into(),
            last_valid: Some(0.0),
        }
    );
    assert_eq!((out.records.len(), out.steps), (1, 1));
    assert!(out.is_finite());
    // A force of 1e308: finite, and so is the plant's state over 10 ms, but the effort's
    // trapezoid (|tau_0| + |tau_1|) / 2 is not.
    let out = open_loop_from(0.0, Vector3::new(1e308, 0.0, 0.0));
    match &out.status {
        Status::Diverged { time, reason, .. } => {
            assert_eq!(*time, 1e-3);
            assert_eq!(
                reason,
                "the control effort integral of X overflowed (|tau_X| = 1e308)"
            );
        }
        s => panic!("expected a divergence, got {s:?}"),
    }
    assert!(out.is_finite());
    // Within the limits: the run goes through.
    let out = open_loop_from(1e307, Vector3::new(1e300, 0.0, 0.0));
    assert_eq!(out.status, Status::Ok);
    assert!(out.is_finite());
}

/// A controller whose nominal model is the plant hands the plant the `(C + D) nu` it computed:
/// the stage derivative is the same, bit for bit, as when the plant computes them itself, for
/// the paper's linear damping and CyberShip II's nonlinear one. Any difference in the model
/// (another vessel, the other reading of (5)) turns the sharing off.
#[test]
fn shared_velocity_forces_are_the_plants_own_bit_for_bit() {
    use super::closed_loop::shares_velocity_forces as shares;
    use crate::vessel::CoriolisForm;
    let cs2 = || Vessel::new(VesselParams::cybership2(), "vessel").unwrap();
    for plant in [paper_vessel(), cs2()] {
        let c3 = DobSmc::paper(plant.clone()).unwrap();
        assert!(shares(&plant, &c3));
        let sys = |shared_forces| StageSystem {
            plant: &plant,
            controller: &c3,
            actuator: &Ideal,
            idle: Ideal.initial(),
            sampling: &Continuous,
            env: &StillWater,
            shared_forces,
        };
        let mut rng = crate::rng::Rng::new(5);
        for i in 0..2000 {
            let mut x = State::zeros();
            for v in x.iter_mut().take(9) {
                *v = 4.0 * rng.uniform() - 2.0;
            }
            let t = 0.01 * i as f64;
            let input = StageIn {
                reference: crate::trajectory::PaperPath::Set1.sample(t),
                d: Vector3::new(rng.uniform(), -rng.uniform(), 0.5 * rng.uniform()),
                env: (),
            };
            let rot = Rotation::new(x[2]);
            let (a, fa) = sys(true).evaluate(t, &x, &input, rot);
            let (b, fb) = sys(false).evaluate(t, &x, &input, rot);
            let bits = |v: &State| v.iter().map(|e| e.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a), bits(&b), "state {i}");
            let nu = Vector3::new(x[3], x[4], x[5]);
            assert_eq!(fa.model_forces, Some(plant.velocity_forces(&nu)));
            assert_eq!(fb.model_forces, fa.model_forces);
        }
    }
    let paper_c3 = DobSmc::paper(paper_vessel()).unwrap();
    assert!(!shares(&cs2(), &paper_c3));
    let symmetric = paper_vessel().with_coriolis(CoriolisForm::Symmetric);
    assert!(!shares(&symmetric, &paper_c3));
    assert!(!shares(&paper_vessel(), &Pid::paper()));
}
