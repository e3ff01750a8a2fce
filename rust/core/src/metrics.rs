//! Performance indices.
//!
//! MIAC (44): `MIAC_j = 1/(t_f - t_0) * integral_{t_0}^{t_f} |e_j| dt`, accumulated by the
//! trapezoidal rule over every step of the run (not only the recorded samples).
//!
//! A run also keeps, over every step ([`Summary`]): the peak `max |e_j|`, the control effort
//! `1/(t_f - t_0) * integral |tau_j| dt` (mean absolute control, the same trapezoid as MIAC), and
//! the observer error `d - d-hat` at the last time.

use nalgebra::Vector3;

/// Running trapezoidal integral of `|e|` per channel (mean absolute value over the time span).
#[derive(Debug, Clone, Copy, Default)]
pub struct Miac {
    t0: Option<f64>,
    last_t: f64,
    last_abs: Vector3<f64>,
    integral: Vector3<f64>,
}

impl Miac {
    /// Empty accumulator.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add the error at time `t` (times must increase).
    #[inline]
    pub fn add(&mut self, t: f64, e: &Vector3<f64>) {
        let a = e.abs();
        if self.t0.is_some() {
            self.integral += (a + self.last_abs) * (0.5 * (t - self.last_t));
        } else {
            self.t0 = Some(t);
        }
        self.last_t = t;
        self.last_abs = a;
    }

    /// The index for each channel; zero before two samples were added.
    pub fn value(&self) -> [f64; 3] {
        match self.t0 {
            Some(t0) if self.last_t > t0 => {
                let v = self.integral / (self.last_t - t0);
                [v[0], v[1], v[2]]
            }
            _ => [0.0; 3],
        }
    }
}

/// The per-run indices a [`Summary`] ends with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    /// MIAC (44) of x, y, psi.
    pub miac: [f64; 3],
    /// `max |e_j|` over every step.
    pub peak_error: [f64; 3],
    /// `1/(t_f - t_0) * integral |tau_j| dt` (trapezoid over every step).
    pub control_effort: [f64; 3],
    /// `d - d-hat` at the last time reached; `None` for controllers without an observer.
    pub observer_error: Option<[f64; 3]>,
}

/// Accumulates [`Metrics`] step by step.
#[derive(Debug, Clone, Copy, Default)]
pub struct Summary {
    miac: Miac,
    effort: Miac,
    peak: Vector3<f64>,
    observer_error: Option<Vector3<f64>>,
}

impl Summary {
    /// Empty accumulator.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add the error `e`, the control `tau` and (with an observer) `d - d-hat` at time `t`, if
    /// every one of them and every index after adding them is finite; otherwise leave the
    /// indices as they were and say what would not be ([`Summary::problem`] names it). The
    /// accumulators only grow, so the first sample that overflows one is the one refused.
    #[inline(always)]
    pub fn add(
        &mut self,
        t: f64,
        e: &Vector3<f64>,
        tau: &Vector3<f64>,
        observer_error: Option<Vector3<f64>>,
    ) -> bool {
        let mut miac = self.miac;
        let mut effort = self.effort;
        miac.add(t, e);
        effort.add(t, tau);
        let peak = self.peak.zip_map(e, |p, ei| p.max(ei.abs()));
        let oe = observer_error.unwrap_or_default();
        let fine = [&miac.integral, &effort.integral, &peak, e, tau, &oe]
            .iter()
            .fold(true, |ok, v| {
                ok & v.iter().fold(true, |a, x| a & x.is_finite())
            });
        if fine {
            self.miac = miac;
            self.effort = effort;
            self.peak = peak;
            self.observer_error = observer_error;
        }
        fine
    }

    /// Why [`Summary::add`] refused a sample (the first non-finite value, in the order the
    /// error, the control, the observer error, then the indices): cold path, for the message.
    #[cold]
    pub fn problem(
        &self,
        t: f64,
        e: &Vector3<f64>,
        tau: &Vector3<f64>,
        observer_error: Option<Vector3<f64>>,
    ) -> String {
        const POSE: [&str; 3] = ["x", "y", "psi"];
        const FORCE: [&str; 3] = ["X", "Y", "N"];
        let first = |v: &Vector3<f64>| v.iter().position(|x| !x.is_finite());
        if let Some(j) = first(e) {
            return format!(
                "the tracking error of {} became non-finite ({})",
                POSE[j],
                crate::numfmt::short(e[j])
            );
        }
        if let Some(j) = first(tau) {
            return format!(
                "the control tau_{} became non-finite ({})",
                FORCE[j],
                crate::numfmt::short(tau[j])
            );
        }
        if let Some(o) = observer_error {
            if let Some(j) = first(&o) {
                return format!(
                    "the observer error d - d_hat of {} became non-finite ({})",
                    FORCE[j],
                    crate::numfmt::short(o[j])
                );
            }
        }
        let (mut miac, mut effort) = (self.miac, self.effort);
        miac.add(t, e);
        effort.add(t, tau);
        if let Some(j) = first(&miac.integral) {
            return format!(
                "the MIAC (44) integral of {} overflowed (|e_{}| = {})",
                POSE[j],
                POSE[j],
                crate::numfmt::short(e[j].abs())
            );
        }
        if let Some(j) = first(&effort.integral) {
            return format!(
                "the control effort integral of {} overflowed (|tau_{}| = {})",
                FORCE[j],
                FORCE[j],
                crate::numfmt::short(tau[j].abs())
            );
        }
        "an index of the run became non-finite".to_string()
    }

    /// The indices so far.
    pub fn value(&self) -> Metrics {
        Metrics {
            miac: self.miac.value(),
            peak_error: self.peak.into(),
            control_effort: self.effort.value(),
            observer_error: self.observer_error.map(Into::into),
        }
    }
}

/// MIAC (44) of sampled errors by the trapezoidal rule; `t` increasing, `e` of the same length.
pub fn miac(t: &[f64], e: &[Vector3<f64>]) -> [f64; 3] {
    let mut acc = Miac::new();
    for (ti, ei) in t.iter().zip(e) {
        acc.add(*ti, ei);
    }
    acc.value()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn miac_of_linear_and_sign_changing_errors() {
        // |e| = t on [0, 2] has mean 1; the trapezoid is exact for piecewise-linear data.
        let t: Vec<f64> = (0..=20).map(|i| f64::from(i) * 0.1).collect();
        let e: Vec<Vector3<f64>> = t.iter().map(|&ti| Vector3::new(ti, -ti, 3.0)).collect();
        let m = miac(&t, &e);
        assert!(
            (m[0] - 1.0).abs() < 1e-14 && (m[1] - 1.0).abs() < 1e-14 && (m[2] - 3.0).abs() < 1e-14
        );
    }

    #[test]
    fn summary_peak_effort_and_last_observer_error() {
        // e = (t, -2t, sin-like bump), tau = (1, -t^2 sampled, 0) on [0, 1].
        let mut s = Summary::new();
        for i in 0..=10 {
            let t = f64::from(i) * 0.1;
            let e = Vector3::new(t, -2.0 * t, if i == 3 { 5.0 } else { 0.0 });
            let tau = Vector3::new(1.0, -t, 0.0);
            assert!(s.add(t, &e, &tau, Some(Vector3::new(t, 0.0, -t))));
        }
        let m = s.value();
        assert_eq!(m.peak_error, [1.0, 2.0, 5.0]);
        assert!((m.control_effort[0] - 1.0).abs() < 1e-15);
        assert!((m.control_effort[1] - 0.5).abs() < 1e-15); // mean of |-t| on [0, 1], trapezoid exact
        assert_eq!(m.control_effort[2], 0.0);
        assert_eq!(m.observer_error, Some([1.0, 0.0, -1.0]));
        assert!((m.miac[0] - 0.5).abs() < 1e-15 && (m.miac[1] - 1.0).abs() < 1e-15);
    }

    #[test]
    fn summary_refuses_a_sample_that_would_overflow_an_index() {
        let mut s = Summary::new();
        let zero = Vector3::zeros();
        let big = Vector3::new(1.7e308, 0.0, 0.0);
        assert!(s.add(0.0, &zero, &big, None));
        let before = s.value();
        // (|tau_0| + |tau_1|) / 2 dt overflows: refused, the indices stay as they were.
        assert!(!s.add(1.0, &zero, &big, None));
        assert_eq!(s.value(), before);
        assert_eq!(
            s.problem(1.0, &zero, &big, None),
            "the control effort integral of X overflowed (|tau_X| = 1.7e308)"
        );
        let e = Vector3::new(0.0, f64::INFINITY, 0.0);
        assert!(!s.add(1.0, &e, &zero, None));
        assert_eq!(
            s.problem(1.0, &e, &zero, None),
            "the tracking error of y became non-finite (inf)"
        );
        let o = Some(Vector3::new(0.0, 0.0, f64::NAN));
        assert!(!s.add(1.0, &zero, &zero, o));
        assert_eq!(
            s.problem(1.0, &zero, &zero, o),
            "the observer error d - d_hat of N became non-finite (NaN)"
        );
        assert!(s.add(1.0, &zero, &zero, None));
    }
}
