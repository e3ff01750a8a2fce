//! Control laws defined outside the core: a [`CallbackLaw`] is a [`Controller`] that asks a
//! [`LawCallback`] for `tau`, the derivative of the law's own states and, optionally, a
//! disturbance estimate. Two callbacks exist: [`CFnLaw`], a C function of signature [`LawFn`]
//! (a numba `cfunc`, a ctypes or C-extension function), called directly, and the binding's
//! Python-callable law (in `rust/python/src/laws.rs`; the core knows nothing of Python).
//!
//! The law's states `z` (at most [`MAX_LAW_STATES`]) are the controller states of the loop:
//! integrated by RK4 with the plant under continuous-time control, by the sampling stage
//! otherwise, exactly like the built-in laws' states.
//!
//! A callback can fail (a Python exception), and any law can return NaN or infinity. The
//! [`Controller`] trait cannot fail, so the first failure is kept in the law
//! ([`CallbackLaw::failure`]) and the law returns NaN from then on: the loop stops at that step
//! (its divergence check), and the caller reads the failure and reports it instead of a
//! divergence. A failure is typed: [`LawFailure`] (the law, the time) over a [`LawFault`] (what
//! was wrong, as fields), whose message is built here, so a callback only says what it saw.

use super::{ControlOutput, Controller, CtrlState, Measurement, CTRL_STATES};
use crate::error::{CoreError, CoreResult};
pub use crate::error::{LawFailure, LawFault, LawValue};
use nalgebra::Vector3;
use std::any::Any;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicU8, Ordering};
use std::sync::{Arc, Mutex};

/// The most states a law may have (the loop state reserves [`CTRL_STATES`]).
pub const MAX_LAW_STATES: usize = CTRL_STATES;

/// The number of states of the law `law` as given (any integer), checked: at most
/// [`MAX_LAW_STATES`], not negative.
pub fn law_states(law: &str, n_states: i64) -> CoreResult<usize> {
    usize::try_from(n_states)
        .ok()
        .filter(|&n| n <= MAX_LAW_STATES)
        .ok_or_else(|| CoreError::LawStateCount {
            law: law.into(),
            max: MAX_LAW_STATES,
            got: n_states,
        })
}

/// The lowest address a compiled law's function may have: below it lies the null page region
/// that no process maps (Linux's default `vm.mmap_min_addr` is 65536, Windows reserves the
/// first 64 KiB, 64 KiB is also the largest page size of x86-64 and aarch64; on 64-bit macOS,
/// `__PAGEZERO` covers the first 4 GiB).
#[cfg(all(target_os = "macos", target_pointer_width = "64"))]
pub const MIN_LAW_ADDRESS: usize = 1 << 32;
#[cfg(not(all(target_os = "macos", target_pointer_width = "64")))]
pub const MIN_LAW_ADDRESS: usize = 0x1_0000;

/// The end (exclusive) of the user-space address range: the lower canonical half of x86-64
/// with 5-level paging (`2^56`; `2^47` with 4-level paging, which is not known from here), the
/// 52-bit virtual addresses of aarch64; the whole range elsewhere.
#[cfg(target_arch = "x86_64")]
pub const MAX_LAW_ADDRESS: usize = 1 << 56;
#[cfg(target_arch = "aarch64")]
pub const MAX_LAW_ADDRESS: usize = 1 << 52;
#[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
pub const MAX_LAW_ADDRESS: usize = usize::MAX;

/// Check that the law `law` is given exactly one way: a callback of the caller's
/// (`has_callback`) or the address of a C function (`address`, not null, not in the low pages,
/// within the user-space range: [`MIN_LAW_ADDRESS`], [`MAX_LAW_ADDRESS`]). An address in that
/// range may still be unmapped, or not the code of a function of signature [`LawFn`]: that
/// cannot be known here.
pub fn check_law_source(law: &str, has_callback: bool, address: usize) -> CoreResult<()> {
    match (has_callback, address) {
        (true, 0) => Ok(()),
        (true, _) => Err(CoreError::LawTwoSources),
        (false, 0) => Err(CoreError::LawNullAddress { law: law.into() }),
        (false, a) if a < MIN_LAW_ADDRESS => Err(CoreError::LawLowAddress {
            law: law.into(),
            address: a,
            min: MIN_LAW_ADDRESS,
        }),
        (false, a) if a >= MAX_LAW_ADDRESS => Err(CoreError::LawHighAddress {
            law: law.into(),
            address: a,
            max: MAX_LAW_ADDRESS,
        }),
        (false, _) => Ok(()),
    }
}

/// The C signature of a compiled law:
///
/// ```text
/// void law(double t, const double *eta /* 3 (+2) */, const double *nu /* 3 */,
///          const double *ref /* 9: eta_d, eta_d_dot, eta_d_ddot */,
///          const double *z /* n_states */, const double *params /* n_params */,
///          double *tau /* 3 */, double *z_dot /* n_states */, double *d_hat /* 3 */);
/// ```
///
/// `eta` is followed by `cos psi` and `sin psi` (`eta[3]`, `eta[4]`): the rotation `R(psi)` of
/// (2) the core computes for the plant anyway, so that a law need not call `cos` and `sin`
/// itself (a law may ignore them and read three values).
///
/// `tau` and `z_dot` arrive filled with NaN, so an output the law forgets to write is caught;
/// `d_hat` arrives filled with NaN too, and a law that leaves all three NaN has no estimate. A
/// law writes all three entries of `d_hat` at every call, or none at any call of its run: an
/// estimate at some calls only, or written in part, is a failure ([`LawFault::EstimateChanged`],
/// [`LawFault::PartialEstimate`]).
///
/// `params` holds the law's parameters and then one NaN: it is a valid pointer when there are
/// none, and a law reading one entry past them reads NaN, reported as a non-finite output if it
/// reaches one. `z` is a valid pointer with `n_states = 0` too (to the loop's controller state).
pub type LawFn = unsafe extern "C" fn(
    t: f64,
    eta: *const f64,
    nu: *const f64,
    reference: *const f64,
    z: *const f64,
    params: *const f64,
    tau: *mut f64,
    z_dot: *mut f64,
    d_hat: *mut f64,
);

/// What a law is given at one instant.
#[derive(Debug, Clone, Copy)]
pub struct LawInput<'a> {
    pub t: f64,
    /// `[x, y, psi, cos psi, sin psi]`.
    pub eta: [f64; 5],
    pub nu: [f64; 3],
    /// `[eta_d (3), eta_d-dot (3), eta_d-ddot (3)]` at `t`.
    pub reference: [f64; 9],
    /// The law's states (length `n_states`).
    pub z: &'a [f64],
}

/// What a law writes. Every entry starts as NaN (see [`LawFn`]); `z_dot` beyond `n_states` is
/// not read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawOutput {
    pub tau: [f64; 3],
    pub z_dot: [f64; MAX_LAW_STATES],
    pub d_hat: [f64; 3],
}

impl LawOutput {
    fn unset() -> Self {
        Self {
            tau: [f64::NAN; 3],
            z_dot: [f64::NAN; MAX_LAW_STATES],
            d_hat: [f64::NAN; 3],
        }
    }
}

/// A law evaluated outside the core. `Err` says what was wrong with the call (the callback may
/// keep more, such as the Python exception, for its caller).
pub trait LawCallback {
    fn call(&self, input: &LawInput<'_>, out: &mut LawOutput) -> Result<(), LawFault>;
}

/// A C function of signature [`LawFn`] with its parameter vector, and what owns its code.
#[derive(Debug, Clone)]
pub struct CFnLaw {
    f: LawFn,
    /// The parameters followed by one NaN (see [`LawFn`]).
    params: Vec<f64>,
    /// What must live as long as `f` may be called (a ctypes callback, a numba cfunc): kept by
    /// every copy of the law, so by every run that holds one.
    owner: Option<Arc<dyn Any + Send + Sync>>,
}

impl CFnLaw {
    /// # Safety
    /// `f` must have the signature [`LawFn`], read at most the entries documented there (with
    /// `params.len()` parameters and the law's `n_states`), write only `tau`, `z_dot` and
    /// `d_hat`, and be safe to call from any thread (a batch calls it on several at once); its
    /// code must live as long as the law (or be owned by the law: [`CFnLaw::owned_by`]).
    pub unsafe fn new(f: LawFn, params: Vec<f64>) -> CoreResult<Self> {
        crate::error::all_finite("params", &params)?;
        let mut params = params;
        params.push(f64::NAN);
        Ok(Self {
            f,
            params,
            owner: None,
        })
    }

    /// The law keeping `owner` (what owns the function's code) alive as long as it lives.
    pub fn owned_by(mut self, owner: Arc<dyn Any + Send + Sync>) -> Self {
        self.owner = Some(owner);
        self
    }

    /// The parameters (without the NaN that follows them).
    pub fn params(&self) -> &[f64] {
        &self.params[..self.params.len() - 1]
    }
}

impl LawCallback for CFnLaw {
    #[inline]
    fn call(&self, input: &LawInput<'_>, out: &mut LawOutput) -> Result<(), LawFault> {
        // SAFETY: the contract of `CFnLaw::new`; every pointer is to an array at least as long
        // as the signature says (`z` has `n_states` entries and points into the loop's state
        // even when empty, `params` at least one, `z_dot` MAX_LAW_STATES).
        unsafe {
            (self.f)(
                input.t,
                input.eta.as_ptr(),
                input.nu.as_ptr(),
                input.reference.as_ptr(),
                input.z.as_ptr(),
                self.params.as_ptr(),
                out.tau.as_mut_ptr(),
                out.z_dot.as_mut_ptr(),
                out.d_hat.as_mut_ptr(),
            );
        }
        Ok(())
    }
}

/// A [`Controller`] evaluating a [`LawCallback`] at every call of the loop.
#[derive(Debug)]
pub struct CallbackLaw<F> {
    callback: F,
    name: String,
    n_states: usize,
    z0: CtrlState,
    /// Set at the first failure (checked at every call; the details are in `failure`).
    failed: AtomicBool,
    failure: Mutex<Option<LawFailure>>,
    /// Whether the law gives a disturbance estimate: [`UNKNOWN`] before its first call, then
    /// [`NO_ESTIMATE`] or [`ESTIMATE`], which every later call must keep.
    estimate: AtomicU8,
    /// The time of the first call (its bits), for the message when a call breaks `estimate`.
    first_t: AtomicU64,
}

const UNKNOWN: u8 = 0;
const NO_ESTIMATE: u8 = 1;
const ESTIMATE: u8 = 2;

impl<F: LawCallback> CallbackLaw<F> {
    /// A law named `name` with `n_states` states starting at `z0`.
    pub fn new(callback: F, name: &str, n_states: usize, z0: &[f64]) -> CoreResult<Self> {
        if n_states > MAX_LAW_STATES {
            return Err(CoreError::LawStates {
                max: MAX_LAW_STATES,
                got: n_states,
            });
        }
        if z0.len() != n_states {
            return Err(CoreError::LawInitialState {
                law: name.to_string(),
                expected: n_states,
                got: z0.len(),
            });
        }
        crate::error::all_finite("initial_state", z0)?;
        let mut z = CtrlState::zeros();
        z.as_mut_slice()[..n_states].copy_from_slice(z0);
        Ok(Self {
            callback,
            name: name.to_string(),
            n_states,
            z0: z,
            failed: AtomicBool::new(false),
            failure: Mutex::new(None),
            estimate: AtomicU8::new(UNKNOWN),
            first_t: AtomicU64::new(0),
        })
    }

    /// The first failure of the law, if it failed (the run stopped there).
    pub fn failure(&self) -> Option<LawFailure> {
        let slot = self.failure.lock().unwrap_or_else(|e| e.into_inner());
        slot.clone()
    }

    /// Whether the law returned a disturbance estimate (`d_hat`): at every call, since a law
    /// that gives one at some calls only fails ([`LawFault::EstimateChanged`]).
    pub fn gave_estimate(&self) -> bool {
        self.estimate.load(Ordering::Relaxed) == ESTIMATE
    }

    /// The callback, for its caller's own failure details.
    pub fn callback(&self) -> &F {
        &self.callback
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    /// The failure of a call (an error, or an output that is not finite), out of the path of
    /// every call so that the law's evaluation stays small enough to inline.
    #[cold]
    #[inline(never)]
    fn reject(&self, t: f64, called: Result<(), LawFault>, out: &LawOutput) -> ControlOutput {
        let z_dot = &out.z_dot[..self.n_states];
        let fault = match called {
            Err(e) => e,
            Ok(()) => {
                let (value, values) = if bad(&out.tau) {
                    (LawValue::Tau, &out.tau[..])
                } else if bad(z_dot) {
                    (LawValue::ZDot, z_dot)
                } else {
                    (LawValue::DHat, &out.d_hat[..])
                };
                let values = values.to_vec();
                if value == LawValue::DHat && values.iter().any(|x| x.is_nan()) {
                    LawFault::PartialEstimate { values }
                } else {
                    LawFault::NonFinite { value, values }
                }
            }
        };
        self.fail(t, fault)
    }

    /// Record at the first call whether the law gives an estimate (`gives`); at a later call,
    /// whether it still does (`false`: it changed, and has failed).
    #[inline]
    fn keeps_estimate(&self, t: f64, gives: bool) -> bool {
        let now = if gives { ESTIMATE } else { NO_ESTIMATE };
        let was = self.estimate.load(Ordering::Relaxed);
        if was == now {
            return true;
        }
        self.estimate_changed(t, now, was)
    }

    #[cold]
    #[inline(never)]
    fn estimate_changed(&self, t: f64, now: u8, was: u8) -> bool {
        if was == UNKNOWN {
            self.estimate.store(now, Ordering::Relaxed);
            self.first_t.store(t.to_bits(), Ordering::Relaxed);
            return true;
        }
        let since = f64::from_bits(self.first_t.load(Ordering::Relaxed));
        let had = was == ESTIMATE;
        self.fail(t, LawFault::EstimateChanged { had, since });
        false
    }

    fn fail(&self, t: f64, fault: LawFault) -> ControlOutput {
        let mut slot = self.failure.lock().unwrap_or_else(|e| e.into_inner());
        self.failed.store(true, Ordering::Relaxed);
        if slot.is_none() {
            let law = self.name.clone();
            *slot = Some(LawFailure { law, t, fault });
        }
        Self::stopped()
    }

    fn stopped() -> ControlOutput {
        ControlOutput {
            tau: Vector3::repeat(f64::NAN),
            state_dot: CtrlState::repeat(f64::NAN),
            d_hat: Vector3::repeat(f64::NAN),
        }
    }
}

fn bad(v: &[f64]) -> bool {
    v.iter().any(|x| !x.is_finite())
}

/// `0 x` is (signed) zero for a finite `x` and NaN otherwise: the sum is zero exactly when all
/// are finite (no branch per entry on the path of every call).
#[inline(always)]
fn all_finite_masked(tau: &[f64; 3], z_dot: &[f64; MAX_LAW_STATES], n: usize) -> bool {
    let mut acc = 0.0 * tau[0] + 0.0 * tau[1] + 0.0 * tau[2];
    for (i, x) in z_dot.iter().enumerate() {
        acc += if i < n { 0.0 * x } else { 0.0 };
    }
    acc == 0.0
}

impl<F: LawCallback> Controller for CallbackLaw<F> {
    /// Always: the `d_hat` column is recorded, and dropped by the caller when the law never
    /// returned an estimate ([`CallbackLaw::gave_estimate`]); a law returns one at every call
    /// or at none, so the column is never partly zeros.
    fn has_observer(&self) -> bool {
        true
    }

    fn initial_state(&self, _m: &Measurement<'_>) -> CtrlState {
        self.z0
    }

    #[inline(always)] // one call site per loop: inside the stage evaluation
    fn control(&self, m: &Measurement<'_>, state: &CtrlState) -> ControlOutput {
        if self.failed.load(Ordering::Relaxed) {
            return Self::stopped();
        }
        let r = m.reference;
        let mut reference = [0.0; 9];
        reference[..3].copy_from_slice(r.eta.as_slice());
        reference[3..6].copy_from_slice(r.eta_dot.as_slice());
        reference[6..].copy_from_slice(r.eta_ddot.as_slice());
        let input = LawInput {
            t: m.t,
            eta: [m.eta[0], m.eta[1], m.eta[2], m.rot.cos, m.rot.sin],
            nu: [m.nu[0], m.nu[1], m.nu[2]],
            reference,
            z: &state.as_slice()[..self.n_states],
        };
        let mut out = LawOutput::unset();
        let called = self.callback.call(&input, &mut out);
        let n = self.n_states;
        let no_estimate = out.d_hat[0].is_nan() && out.d_hat[1].is_nan() && out.d_hat[2].is_nan();
        let estimate_ok = no_estimate || out.d_hat.iter().all(|x| x.is_finite());
        if called.is_err() || !all_finite_masked(&out.tau, &out.z_dot, n) || !estimate_ok {
            return self.reject(m.t, called, &out);
        }
        if !self.keeps_estimate(m.t, !no_estimate) {
            return Self::stopped();
        }
        let d_hat = if no_estimate {
            Vector3::zeros()
        } else {
            Vector3::from(out.d_hat)
        };
        // Fixed-size, so no call to memcpy for a handful of values.
        let state_dot = CtrlState::from_fn(|i, _| if i < n { out.z_dot[i] } else { 0.0 });
        ControlOutput {
            tau: Vector3::from(out.tau),
            state_dot,
            d_hat,
        }
    }
}

#[cfg(test)]
mod tests {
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
        assert!(
            (m.rot.cos - 0.7f64.cos()).abs() < 1e-15 && (m.rot.sin - 0.7f64.sin()).abs() < 1e-15
        );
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
}
