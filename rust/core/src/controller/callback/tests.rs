//! Unit tests of `controller/callback.rs` (a file of their own: the module stays under 800 lines).

use super::*;
use crate::reference::RefSample;

unsafe extern "C" fn pd(
    _t: f64,
    eta: *const f64,
    nu: *const f64,
    reference: *const f64,
    z: *const f64,
    params: *const f64,
    tau: *mut f64,
    z_dot: *mut f64,
    d_hat: *mut f64,
) {
    *d_hat = *eta.add(3);
    *d_hat.add(1) = *eta.add(4);
    *d_hat.add(2) = 0.0;
    for i in 0..3 {
        let e = *reference.add(i) - *eta.add(i);
        *tau.add(i) = *params * e - *params.add(1) * *nu.add(i) + *z.add(i);
        *z_dot.add(i) = e;
    }
}

unsafe extern "C" fn forgets_tau(
    _t: f64,
    _eta: *const f64,
    _nu: *const f64,
    _reference: *const f64,
    _z: *const f64,
    _params: *const f64,
    _tau: *mut f64,
    _z_dot: *mut f64,
    _d_hat: *mut f64,
) {
}

fn sample() -> RefSample {
    RefSample {
        eta: Vector3::new(1.0, 2.0, 0.5),
        eta_dot: Vector3::zeros(),
        eta_ddot: Vector3::zeros(),
    }
}

#[test]
fn a_c_function_is_called_with_the_documented_layout() {
    let f = unsafe { CFnLaw::new(pd, vec![2.0, 0.5]) }.unwrap();
    let law = CallbackLaw::new(f, "pd", 3, &[0.1, 0.2, 0.3]).unwrap();
    let r = sample();
    let m = Measurement::new(
        0.0,
        Vector3::new(0.5, 1.0, 0.7),
        Vector3::new(1.0, 0.0, 0.0),
        &r,
    );
    let z = law.initial_state(&m);
    let out = law.control(&m, &z);
    // tau_i = 2 (ref_i - eta_i) - 0.5 nu_i + z_i
    assert_eq!(
        out.tau,
        Vector3::new(2.0 * 0.5 - 0.5 + 0.1, 2.0 + 0.2, 2.0 * (0.5 - 0.7) + 0.3)
    );
    assert_eq!(out.state_dot.as_slice()[..3], [0.5, 1.0, 0.5 - 0.7]);
    assert_eq!(out.state_dot.as_slice()[3..], [0.0; 3]);
    // eta is followed by cos psi, sin psi of the core's R(psi).
    assert_eq!(out.d_hat, Vector3::new(m.rot.cos, m.rot.sin, 0.0));
    assert!((m.rot.cos - 0.7f64.cos()).abs() < 1e-15 && (m.rot.sin - 0.7f64.sin()).abs() < 1e-15);
    assert!(law.gave_estimate());
    assert!(law.failure().is_none());
}

#[test]
fn an_output_left_unwritten_is_a_failure_naming_the_law_and_t() {
    let f = unsafe { CFnLaw::new(forgets_tau, vec![]) }.unwrap();
    let law = CallbackLaw::new(f, "lazy", 0, &[]).unwrap();
    let r = sample();
    let m = Measurement::new(1.25, Vector3::zeros(), Vector3::zeros(), &r);
    let out = law.control(&m, &CtrlState::zeros());
    assert!(out.tau[0].is_nan());
    let fail = law.failure().unwrap();
    assert_eq!(fail.t, 1.25);
    let message = fail.to_string();
    assert!(message.starts_with("law \"lazy\" returned a non-finite tau [NaN"));
    assert!(message.ends_with("at t = 1.25"), "{message}");
    let LawFault::NonFinite { value, values } = &fail.fault else {
        panic!("{:?}", fail.fault);
    };
    assert_eq!(*value, LawValue::Tau);
    assert!(values.len() == 3 && values.iter().all(|x| x.is_nan()));
}

#[test]
fn each_fault_reads_as_documented() {
    let cases = [
        (LawFault::Raised { repr: None }, "raised ?"),
        (
            LawFault::WrongLength {
                value: LawValue::ZDot,
                got: 3,
                expected: 2,
            },
            "returned z_dot of shape (3,), expected (2,)",
        ),
        (
            LawFault::WrongArray {
                value: LawValue::Tau,
                shape: vec![3, 1],
                dtype: "float64".into(),
                expected: 3,
            },
            "returned tau of shape [3, 1] and dtype float64, expected (3,) floats",
        ),
        (
            LawFault::NotAnArray {
                value: LawValue::DHat,
                type_name: Some("str".into()),
                expected: 3,
            },
            "returned d_hat of type str, expected an array of 3 floats",
        ),
        (
            LawFault::TauAlone { n_states: 2 },
            "returned tau alone, expected (tau, z_dot) with z_dot of shape (2,) (n_states = 2)",
        ),
    ];
    for (fault, text) in cases {
        assert_eq!(fault.to_string(), text);
    }
}

#[test]
fn bad_parameters_are_refused() {
    assert_eq!(law_states("x", 6), Ok(6));
    let e = law_states("x", -1).unwrap_err().to_string();
    assert_eq!(e, "n_states: law \"x\": expected 0 to 6 states, got -1");
    assert!(law_states("x", 7).is_err());
    assert_eq!(check_law_source("x", true, 0), Ok(()));
    assert_eq!(check_law_source("x", false, 0x10_0000), Ok(()));
    assert_eq!(
        check_law_source("x", true, 8),
        Err(CoreError::LawTwoSources)
    );
    let e = check_law_source("x", false, 0).unwrap_err().to_string();
    assert_eq!(
        e,
        "fn: law \"x\": the function address is 0 (a null pointer)"
    );
    let e = CallbackLaw::new(
        unsafe { CFnLaw::new(pd, vec![]) }.unwrap(),
        "x",
        7,
        &[0.0; 7],
    );
    assert!(e
        .unwrap_err()
        .to_string()
        .starts_with("n_states: at most 6"));
    let e = CallbackLaw::new(unsafe { CFnLaw::new(pd, vec![]) }.unwrap(), "x", 2, &[0.0]);
    assert!(e.unwrap_err().to_string().starts_with("initial_state:"));
    let e = unsafe { CFnLaw::new(pd, vec![f64::NAN]) }.unwrap_err();
    assert_eq!(e.to_string(), "params[0] must be finite, got NaN");
}

unsafe extern "C" fn reads_params_and_z(
    _t: f64,
    _eta: *const f64,
    _nu: *const f64,
    _reference: *const f64,
    z: *const f64,
    params: *const f64,
    tau: *mut f64,
    _z_dot: *mut f64,
    _d_hat: *mut f64,
) {
    // params[0] and z[0] with no params and no states: valid pointers, NaN and 0.
    *tau = *params;
    *tau.add(1) = *z;
    *tau.add(2) = 0.0;
}

/// Writes `d_hat` at `t < 1` only (`params[0] > 0`: from `t >= 1` only; `params[0] == 0`:
/// only `d_hat[0]`).
unsafe extern "C" fn some_estimates(
    t: f64,
    _eta: *const f64,
    _nu: *const f64,
    _reference: *const f64,
    _z: *const f64,
    params: *const f64,
    tau: *mut f64,
    _z_dot: *mut f64,
    d_hat: *mut f64,
) {
    for i in 0..3 {
        *tau.add(i) = 0.0;
    }
    let mode = *params;
    let n = if mode == 0.0 {
        1
    } else if (t < 1.0) == (mode < 0.0) {
        3
    } else {
        0
    };
    for i in 0..n {
        *d_hat.add(i) = 1.0;
    }
}

fn call_at(law: &CallbackLaw<CFnLaw>, t: f64) -> ControlOutput {
    let r = sample();
    let m = Measurement::new(t, Vector3::zeros(), Vector3::zeros(), &r);
    law.control(&m, &CtrlState::zeros())
}

#[test]
fn empty_params_and_z_are_valid_pointers_to_nan_and_zero() {
    let f = unsafe { CFnLaw::new(reads_params_and_z, vec![]) }.unwrap();
    assert!(f.params().is_empty());
    let law = CallbackLaw::new(f, "reads", 0, &[]).unwrap();
    let out = call_at(&law, 0.5);
    assert!(out.tau[0].is_nan());
    let fail = law.failure().unwrap();
    assert_eq!(
        fail.to_string(),
        "law \"reads\" returned a non-finite tau [NaN, 0.0, 0.0] at t = 0.5"
    );
    // One past the last parameter is NaN too.
    let f = unsafe { CFnLaw::new(reads_params_and_z, vec![2.0]) }.unwrap();
    assert_eq!(f.params(), [2.0]);
    let out = call_at(&CallbackLaw::new(f, "reads", 0, &[]).unwrap(), 0.5);
    assert_eq!(out.tau, Vector3::new(2.0, 0.0, 0.0));
}

#[test]
fn an_estimate_at_some_calls_only_is_a_failure_either_way() {
    for (mode, had, message) in [
        (-1.0, true, "returned no d_hat (it returned one at every call from t = 0.5 on; a law returns d_hat at every call or at none)"),
        (1.0, false, "returned a d_hat (it returned none at every call from t = 0.5 on; a law returns d_hat at every call or at none)"),
    ] {
        let f = unsafe { CFnLaw::new(some_estimates, vec![mode]) }.unwrap();
        let law = CallbackLaw::new(f, "some", 0, &[]).unwrap();
        assert!(call_at(&law, 0.5).tau[0] == 0.0);
        assert!(call_at(&law, 0.75).tau[0] == 0.0);
        assert_eq!(law.gave_estimate(), had);
        assert!(call_at(&law, 1.0).tau[0].is_nan());
        let fail = law.failure().unwrap();
        assert_eq!(fail.fault, LawFault::EstimateChanged { had, since: 0.5 });
        assert_eq!(fail.to_string(), format!("law \"some\" {message} at t = 1"));
        // Stopped from then on.
        assert!(call_at(&law, 0.5).tau[0].is_nan());
    }
}

#[test]
fn an_estimate_written_in_part_is_a_failure() {
    let f = unsafe { CFnLaw::new(some_estimates, vec![0.0]) }.unwrap();
    let law = CallbackLaw::new(f, "part", 0, &[]).unwrap();
    assert!(call_at(&law, 0.0).tau[0].is_nan());
    assert_eq!(
        law.failure().unwrap().to_string(),
        "law \"part\" returned a d_hat with NaN in part [1.0, NaN, NaN] (an entry left \
         unwritten or not finite; a law writes all 3 entries of d_hat at every call, or \
         none at any) at t = 0"
    );
}

#[test]
fn the_owner_of_the_code_lives_as_long_as_every_copy_of_the_law() {
    let owner: Arc<dyn Any + Send + Sync> = Arc::new(String::from("code"));
    let f = unsafe { CFnLaw::new(pd, vec![1.0, 2.0]) }
        .unwrap()
        .owned_by(owner.clone());
    let copy = f.clone();
    assert_eq!(Arc::strong_count(&owner), 3);
    let law = CallbackLaw::new(f, "pd", 3, &[0.0; 3]).unwrap();
    drop(copy);
    assert_eq!(Arc::strong_count(&owner), 2);
    drop(law);
    assert_eq!(Arc::strong_count(&owner), 1);
}

#[test]
fn addresses_no_process_maps_are_refused() {
    let e = check_law_source("x", false, 12345).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "fn: law \"x\": the function address 0x3039 is in the null page region (below \
             {MIN_LAW_ADDRESS:#x}), which no process maps"
        )
    );
    assert!(check_law_source("x", false, MIN_LAW_ADDRESS - 1).is_err());
    assert_eq!(check_law_source("x", false, MIN_LAW_ADDRESS), Ok(()));
    assert_eq!(check_law_source("x", false, MAX_LAW_ADDRESS - 1), Ok(()));
    let e = check_law_source("x", false, MAX_LAW_ADDRESS).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "fn: law \"x\": the function address {MAX_LAW_ADDRESS:#x} is beyond the \
             user-space address range (below {MAX_LAW_ADDRESS:#x})"
        )
    );
    assert!(check_law_source("x", false, usize::MAX).is_err());
}

/// C3 behind the callback interface: the loop must give what it gives the built-in law.
struct ViaCallback(crate::controller::DobSmc, f64);

impl LawCallback for ViaCallback {
    fn call(&self, input: &LawInput<'_>, out: &mut LawOutput) -> Result<(), LawFault> {
        let r = &input.reference;
        let sample = RefSample {
            eta: Vector3::new(r[0], r[1], r[2]),
            eta_dot: Vector3::new(r[3], r[4], r[5]),
            eta_ddot: Vector3::new(r[6], r[7], r[8]),
        };
        let eta = Vector3::new(input.eta[0], input.eta[1], input.eta[2]);
        let m = Measurement::new(input.t, eta, input.nu.into(), &sample);
        let mut z = CtrlState::zeros();
        z.as_mut_slice()[..3].copy_from_slice(input.z);
        let o = self.0.control(&m, &z);
        if input.t > self.1 {
            let repr = Some("GiveUp()".into());
            return Err(LawFault::Raised { repr });
        }
        out.tau.copy_from_slice(o.tau.as_slice());
        out.z_dot[..3].copy_from_slice(&o.state_dot.as_slice()[..3]);
        out.d_hat.copy_from_slice(o.d_hat.as_slice());
        Ok(())
    }
}

fn paper_run() -> (
    crate::simulation::RunConfig,
    Vec<RefSample>,
    crate::controller::DobSmc,
) {
    use crate::controller::{ControllerSpec, DobSmc};
    use crate::disturbance::Disturbance;
    use crate::reference::TimeGrid;
    use crate::trajectory::PaperPath;
    use crate::vessel::{Vessel, VesselParams};
    let v = Vessel::new(VesselParams::paper(), "vessel").unwrap();
    let c3 = DobSmc::paper(v.clone()).unwrap();
    let grid = TimeGrid::new(1e-3, 5.0).unwrap();
    let path = PaperPath::from_name("SET1").unwrap();
    let reference: Vec<RefSample> = (0..grid.n_stages())
        .map(|k| path.sample(grid.stage_time(k)))
        .collect();
    let r0 = reference[0];
    let cfg = crate::simulation::RunConfig::new(
        v,
        Disturbance::paper(),
        ControllerSpec::DobSmc(c3.clone()),
        grid,
        r0.eta,
        Vector3::zeros(),
    );
    (cfg, reference, c3)
}

#[test]
fn a_law_through_the_callback_runs_bit_for_bit_as_the_built_in_one() {
    let (cfg, reference, c3) = paper_run();
    let builtin = crate::simulation::simulate(&cfg, &reference).unwrap();
    let r0 = reference[0];
    let m0 = Measurement::new(0.0, cfg.eta0, cfg.nu0, &r0);
    let z0 = c3.initial_state(&m0);
    let law =
        CallbackLaw::new(ViaCallback(c3, f64::INFINITY), "c3", 3, &z0.as_slice()[..3]).unwrap();
    let out = crate::simulation::simulate_with(&cfg, &law, &reference).unwrap();
    assert!(law.failure().is_none() && law.gave_estimate());
    assert_eq!(out.records.eta, builtin.records.eta);
    assert_eq!(out.records.tau, builtin.records.tau);
    assert_eq!(out.records.d_hat, builtin.records.d_hat);
    assert_eq!(out.miac, builtin.miac);
}

#[test]
fn a_failing_callback_stops_the_run_at_its_step() {
    let (cfg, reference, c3) = paper_run();
    let law = CallbackLaw::new(ViaCallback(c3, 3.0), "quits", 3, &[0.0; 3]).unwrap();
    let out = crate::simulation::simulate_with(&cfg, &law, &reference).unwrap();
    let fail = law.failure().unwrap();
    assert!(fail.t > 3.0 && fail.t < 3.0 + 1e-3 + 1e-12, "{}", fail.t);
    assert_eq!(
        fail.to_string(),
        format!("law \"quits\" raised GiveUp() at t = {}", fail.t)
    );
    let crate::simulation::Status::Diverged { last_valid, .. } = out.status else {
        panic!("the run went on: {:?}", out.status);
    };
    assert!(last_valid.is_some_and(|t| t <= fail.t && t > fail.t - 1e-3));
    assert!(out.records.is_finite());
}
