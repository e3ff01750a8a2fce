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

    /// The number of the law's states.
    pub fn n_states(&self) -> usize {
        self.n_states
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
mod tests;
