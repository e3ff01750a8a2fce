//! Actuators between the controller's command and the plant: what force the vessel actually gets.
//!
//! - [`Actuator::Ideal`]: `tau = tau_c` (the paper's assumption).
//! - [`Actuator::Forces`]: a fully actuated vessel with per-channel magnitude limits
//!   `|tau_i| <= tau_max,i` and rate limits `|tau_i-dot| <= rate_i`.
//! - [`Actuator::WaterJet`]: the water-jet of the paper's (7),
//!   `tau = T [cos delta, -sin delta, x_delta sin delta]`, with limits on the thrust `T`, the
//!   nozzle angle `delta` and their rates, and the commanded `tau_c` allocated to `(T, delta)` by
//!   weighted least squares ([`Allocation::LeastSquares`], the default) or by the exact two-DOF
//!   inverse of (7) on surge and yaw ([`Allocation::SurgeYaw`]), and an optional first-order lag.
//!
//! # Discrete update
//! With sampled-data control the actuator is updated once per control period `T_c` and its
//! output is held (zero-order hold). For each limited quantity `a` (a force channel, `T` or
//! `delta`) with previous value `a_prev`, the admissible interval is
//! `[max(a_min, a_prev - rate T_c), min(a_max, a_prev + rate T_c)]`, so the delivered outputs
//! never leave their limits and consecutive outputs never differ by more than `rate T_c`.
//! With continuous-time control only magnitude limits apply (a rate limit has no meaning when the
//! controller is evaluated at RK4 stages; [`Actuator::validate`] says so).
//!
//! # Water-jet allocation
//! (7) maps two inputs to three outputs, so most `tau_c` cannot be realised: the delivered `tau`
//! minimises `J = sum_i w_i (tau_i(T, delta) - tau_c,i)^2`. With `f_x = T cos delta`,
//! `f_s = T sin delta`, (7) is linear in `(f_x, f_s)` and
//!
//! ```text
//! J = w_1 (f_x - a)^2 + w_s (f_s - b)^2 + const,
//! a = tau_c,1,  w_s = w_2 + w_3 x_delta^2,  b = (-w_2 tau_c,2 + w_3 x_delta tau_c,3) / w_s,
//! ```
//!
//! so the unconstrained optimum is `T = hypot(a, b)`, `delta = atan2(b, a)`; its residual
//! `tau_c - tau` is the part of the command no water-jet can produce. Inside the box of
//! admissible `(T, delta)`, `J` is quadratic in `T` for a fixed `delta`, minimised at
//! `T*(delta) = (w_1 a cos delta + w_s b sin delta) / (w_1 cos^2 delta + w_s sin^2 delta)`
//! clamped to the `T` interval; the remaining one-dimensional problem in `delta` is solved by a
//! grid scan (17 points) refined by golden-section search (40 iterations). Every candidate lies in
//! the box, so the limits hold exactly whatever the optimiser's accuracy.
//!
//! # Water-jet: the exact two-DOF inverse (`allocation = "surge_yaw"`)
//! A surge/heading law commands the two degrees of freedom the jet actuates, `X` and `N`; the
//! sway force the jet makes with them is a consequence, not a command (`tau_c,2` is ignored).
//! (7) gives `T cos delta = X` and `T sin delta = N / x_delta`, so with the target
//! `p = (X, N / x_delta)` in the plane of `(f_x, f_s) = (T cos delta, T sin delta)`:
//!
//! ```text
//! forward  (T >= 0): T =  hypot(X, N / x_delta),  delta = atan2( N / x_delta,  X)
//! reversed (T <= 0): T = -hypot(X, N / x_delta),  delta = atan2(-N / x_delta, -X)
//! ```
//! Both satisfy (7) exactly on surge and yaw; the delivered sway force is `-T sin delta =
//! -N / x_delta`, which acts on the plant. The delivered `(T, delta)` is, exactly, the
//! admissible pair nearest to `p`:
//!
//! ```text
//! J(T, delta) = (T cos delta - X)^2 + (T sin delta - N / x_delta)^2
//!             = (X_delivered - X)^2 + ((N_delivered - N) / x_delta)^2
//! ```
//! over the box `T in [T_lo, T_hi]`, `delta in [delta_lo, delta_hi]` (the magnitude limits,
//! intersected under sampled-data control with the rate limits around the previous output, as
//! above). It is found in closed form, branch by branch. On the forward branch (`T >= 0`, when
//! `T_hi >= 0`) and for any fixed `T > 0`, `J` is least where `cos(delta - phi)` is largest,
//! `phi = atan2(N / x_delta, X)`: at `phi` if it lies in the interval, else at the end of the
//! interval with the larger `p . (cos delta, sin delta)` (a cosine has no interior maximum on an
//! arc that misses its peak), the same `delta` for every `T > 0`. On that `delta`, `J` is a
//! parabola in `T` least at `T* = X cos delta + (N / x_delta) sin delta`, clamped to
//! `[max(T_lo, 0), T_hi]`. The reversed branch (`T <= 0`, when a reversing bucket,
//! `thrust_min < 0`, puts `T_lo < 0`) is the same with `-p` and `T` clamped to
//! `[T_lo, min(T_hi, 0)]`. The delivered pair is the branch with the smaller `J`, the forward
//! one on a tie. When the unconstrained solution is admissible it is delivered as written
//! above (`hypot`, `atan2`), so a realisable `(X, N)` round-trips through (7) to rounding.
//! `limited` is set when the delivered pair is not that solution.
//!
//! # Water-jet first-order lag (`time_constant`)
//! With `tau_T = time_constant > 0` the thrust and the nozzle angle follow their allocated
//! values through `a-dot = (a_cmd - a) / tau_T`. The allocation's output is held over a control
//! period `T_c` (zero-order hold), so the lag is discretised exactly at the control instants:
//!
//! ```text
//! a_k = a_{k-1} + (1 - exp(-T_c / tau_T)) (a_cmd,k - a_{k-1})
//! ```
//! for `a = T` and `a = delta`, where `a_cmd,k` is the allocation's output *after* the rate and
//! magnitude limits (computed around the previous delivered `a_{k-1}`). That order models the
//! jet's servo and engine following a set point the allocation has already made admissible, and
//! keeps the limits at the output: `a_k` is a convex combination of `a_{k-1}` and `a_cmd,k`, both
//! within the magnitude limits, and `|a_k - a_{k-1}| <= |a_cmd,k - a_{k-1}| <= rate T_c`. The
//! delivered force is (7) of the lagged `(T, delta)`. Between control instants the output is
//! held, like every sampled-data output; with continuous-time control there are no instants to
//! discretise over, and [`Actuator::validate`] refuses a lag (as it refuses rate limits).
//! `time_constant = 0` (the default) is no lag, and the output is what it was before the setting
//! existed, bit for bit.

use crate::error::{finite, CoreError, CoreResult};
use crate::schema::{self, spread3, Setting, Value};
use crate::trig;
use crate::vessel::waterjet_tau;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Per-channel force limits of a fully actuated vessel (infinite = no limit). The schema's
/// setting `actuator` of kind `"forces"` (Python: `usvcore.ForceLimits`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForceLimits {
    /// `tau_max` (N, N, N m), > 0.
    #[serde(with = "spread3")]
    pub max: Vector3<f64>,
    /// Rate limits (N/s, N/s, N m/s), > 0; default none (infinite).
    #[serde(with = "spread3", default = "no_limits")]
    pub rate: Vector3<f64>,
    /// Delivered force before the first command; default 0.
    #[serde(with = "spread3", default)]
    pub initial: Vector3<f64>,
}

fn no_limits() -> Vector3<f64> {
    Vector3::repeat(f64::INFINITY)
}

fn no_limit() -> f64 {
    f64::INFINITY
}

fn thirty_degrees() -> f64 {
    30f64.to_radians()
}

fn ones() -> Vector3<f64> {
    Vector3::repeat(1.0)
}

/// How a water-jet turns the commanded force into `(T, delta)` (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Allocation {
    /// Weighted least squares on all three components of the command (the default).
    #[default]
    LeastSquares,
    /// The exact two-DOF inverse of (7) on surge and yaw; the commanded sway is ignored.
    SurgeYaw,
}

crate::named::named_choices!(Allocation, "actuator.allocation", "least_squares" => LeastSquares, "surge_yaw" => SurgeYaw);

/// The water-jet of (7) with its limits. The schema's setting `actuator` of kind `"waterjet"`
/// (Python: `usvcore.WaterJet`, which fills `x_delta` with the vessel's when it is left open).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaterJet {
    /// Nozzle-to-CG distance `x_delta` of (7) (m); default CyberShip II's.
    #[serde(default = "crate::vessel::cybership2_x_delta")]
    pub x_delta: f64,
    /// Smallest thrust (N); default 0 (no reversing bucket).
    #[serde(default)]
    pub thrust_min: f64,
    /// Largest thrust (N), `> thrust_min`.
    pub thrust_max: f64,
    /// `|delta| <= delta_max` (rad), in (0, pi/2]; default 30 degrees.
    #[serde(default = "thirty_degrees")]
    pub delta_max: f64,
    /// `|T-dot| <= thrust_rate` (N/s); default none.
    #[serde(default = "no_limit")]
    pub thrust_rate: f64,
    /// `|delta-dot| <= delta_rate` (rad/s); default none.
    #[serde(default = "no_limit")]
    pub delta_rate: f64,
    /// Least-squares weights `w` of the allocation, > 0; default 1.
    #[serde(with = "spread3", default = "ones")]
    pub weights: Vector3<f64>,
    /// The thrust before the first command; default 0.
    #[serde(default)]
    pub initial_thrust: f64,
    /// The nozzle angle before the first command; default 0.
    #[serde(default)]
    pub initial_delta: f64,
    /// How the command is turned into `(T, delta)`; default least squares.
    #[serde(default)]
    pub allocation: Allocation,
    /// Time constant `tau_T` (s) of the first-order lag of `T` and `delta`, `>= 0`; default 0
    /// (none). Needs sampled-data control.
    #[serde(default)]
    pub time_constant: f64,
}

/// The checks of [`Actuator::validate`] (rate limits are checked against the sampling where a
/// run knows it).
impl Setting for ForceLimits {
    fn check(&self, _what: &str) -> CoreResult<()> {
        Actuator::Forces(self.clone()).validate(true)
    }
}

/// The checks of [`Actuator::validate`].
impl Setting for WaterJet {
    fn check(&self, _what: &str) -> CoreResult<()> {
        Actuator::WaterJet(self.clone()).validate(true)
    }
}

/// The actuator the settings `value` (a map with its `kind`) describe, checked.
pub fn from_settings(value: &Value) -> CoreResult<Actuator> {
    match schema::kind(value, "actuator")? {
        "forces" => Ok(Actuator::Forces(schema::read(
            value,
            "actuator",
            &["kind"],
        )?)),
        "waterjet" => Ok(Actuator::WaterJet(schema::read(
            value,
            "actuator",
            &["kind"],
        )?)),
        other => Err(CoreError::UnknownChoice {
            name: "actuator".into(),
            got: format!("'{other}'"),
            expected: schema::choices(&["forces", "waterjet"]),
        }),
    }
}

/// The actuator settings `value` checked and written back whole, `kind` first.
pub fn normalise(value: &Value) -> CoreResult<Value> {
    let kind = schema::kind(value, "actuator")?.to_string();
    let fields = match from_settings(value)? {
        Actuator::Forces(f) => schema::write(&f),
        Actuator::WaterJet(w) => schema::write(&w),
        Actuator::Ideal => Value::Map(Vec::new()),
    };
    Ok(schema::with_kind(&kind, fields))
}

/// Which actuator the plant has.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Actuator {
    #[default]
    Ideal,
    Forces(ForceLimits),
    WaterJet(WaterJet),
}

/// What the actuator delivers after an update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorOutput {
    /// Delivered body-frame force.
    pub tau: Vector3<f64>,
    /// Water-jet thrust and nozzle angle (zero for other actuators).
    pub thrust: f64,
    pub delta: f64,
    /// Whether a magnitude or rate limit was active in this update.
    pub limited: bool,
}

impl ActuatorOutput {
    pub(crate) fn forces(tau: Vector3<f64>) -> Self {
        Self {
            tau,
            thrust: 0.0,
            delta: 0.0,
            limited: false,
        }
    }
}

fn check_positive(name: impl std::fmt::Display, v: f64) -> CoreResult<()> {
    // Infinity is allowed (no limit); NaN and non-positive values are not.
    if v.is_nan() || v <= 0.0 {
        return Err(CoreError::NotPositive {
            name: name.to_string(),
            value: v,
        });
    }
    Ok(())
}

/// The interval `[lo, hi]` admissible for a value with limits `[min, max]`, previous value `prev`
/// and rate `rate` over `period` (no rate limit when `period` is `None`).
#[inline]
fn admissible(min: f64, max: f64, prev: f64, rate: f64, period: Option<f64>) -> (f64, f64) {
    match period {
        Some(h) if rate.is_finite() => {
            let step = rate * h;
            // Intersect; if the previous value lies outside [min, max] (an initial state given
            // outside the limits), move towards the limits as fast as the rate allows.
            let lo = min.max(prev - step);
            let hi = max.min(prev + step);
            if lo <= hi {
                (lo, hi)
            } else if prev > max {
                (prev - step, prev - step)
            } else {
                (prev + step, prev + step)
            }
        }
        _ => (min, max),
    }
}

impl Actuator {
    /// Whether any actuator limit is configured.
    pub fn is_active(&self) -> bool {
        !matches!(self, Self::Ideal)
    }

    /// Whether the actuator has a finite rate limit.
    pub fn has_rate_limit(&self) -> bool {
        match self {
            Self::Ideal => false,
            Self::Forces(f) => f.rate.iter().any(|r| r.is_finite()),
            Self::WaterJet(w) => w.thrust_rate.is_finite() || w.delta_rate.is_finite(),
        }
    }

    /// Validate; `sampled` says whether the loop is sampled-data (rate limits need it).
    pub fn validate(&self, sampled: bool) -> CoreResult<()> {
        match self {
            Self::Ideal => {}
            Self::Forces(f) => {
                for i in 0..3 {
                    check_positive(format_args!("actuator.max[{i}]"), f.max[i])?;
                    check_positive(format_args!("actuator.rate[{i}]"), f.rate[i])?;
                    finite(format_args!("actuator.initial[{i}]"), f.initial[i])?;
                }
            }
            Self::WaterJet(w) => {
                finite("actuator.x_delta", w.x_delta)?;
                finite("actuator.thrust_min", w.thrust_min)?;
                finite("actuator.thrust_max", w.thrust_max)?;
                if w.thrust_max <= w.thrust_min {
                    return Err(CoreError::NotAbove {
                        name: "actuator.thrust_max",
                        value: w.thrust_max,
                        other: "thrust_min",
                        bound: w.thrust_min,
                    });
                }
                check_positive("actuator.delta_max", w.delta_max)?;
                if w.delta_max > std::f64::consts::FRAC_PI_2 {
                    return Err(CoreError::AboveLimit {
                        name: "actuator.delta_max",
                        value: w.delta_max,
                        limit: "pi/2",
                    });
                }
                check_positive("actuator.thrust_rate", w.thrust_rate)?;
                check_positive("actuator.delta_rate", w.delta_rate)?;
                for i in 0..3 {
                    check_positive(format_args!("actuator.weights[{i}]"), w.weights[i])?;
                    finite(format_args!("actuator.weights[{i}]"), w.weights[i])?;
                }
                finite("actuator.initial_thrust", w.initial_thrust)?;
                finite("actuator.initial_delta", w.initial_delta)?;
                if !(w.time_constant.is_finite() && w.time_constant >= 0.0) {
                    return Err(CoreError::NotNonNegative {
                        name: "actuator.time_constant".into(),
                        value: w.time_constant,
                    });
                }
            }
        }
        if !sampled && self.has_rate_limit() {
            return Err(CoreError::RateLimitNeedsSampling);
        }
        if let Self::WaterJet(w) = self {
            if !sampled && w.time_constant > 0.0 {
                return Err(CoreError::LagNeedsSampling {
                    time_constant: w.time_constant,
                });
            }
        }
        Ok(())
    }

    /// The output before the first command.
    pub fn initial(&self) -> ActuatorOutput {
        match self {
            Self::Ideal => ActuatorOutput::forces(Vector3::zeros()),
            Self::Forces(f) => ActuatorOutput::forces(f.initial),
            Self::WaterJet(w) => ActuatorOutput {
                tau: waterjet_tau(w.initial_thrust, w.initial_delta, w.x_delta),
                thrust: w.initial_thrust,
                delta: w.initial_delta,
                limited: false,
            },
        }
    }

    /// The water-jet's `x_delta`, if the actuator is one.
    pub fn jet_x_delta(&self) -> Option<f64> {
        match self {
            Self::WaterJet(jet) => Some(jet.x_delta),
            _ => None,
        }
    }

    /// Deliver `command` given the previous output; `period` is the control period (rate limits
    /// apply) or `None` (continuous-time control: magnitude limits only).
    #[inline]
    pub fn apply(
        &self,
        command: &Vector3<f64>,
        prev: &ActuatorOutput,
        period: Option<f64>,
    ) -> ActuatorOutput {
        match self {
            Self::Ideal => ActuatorOutput::forces(*command),
            Self::Forces(f) => {
                let mut tau = *command;
                let mut limited = false;
                for i in 0..3 {
                    let (lo, hi) = admissible(-f.max[i], f.max[i], prev.tau[i], f.rate[i], period);
                    let v = command[i].clamp(lo, hi);
                    limited |= v != command[i];
                    tau[i] = v;
                }
                ActuatorOutput {
                    tau,
                    thrust: 0.0,
                    delta: 0.0,
                    limited,
                }
            }
            Self::WaterJet(w) => {
                let out = match w.allocation {
                    Allocation::LeastSquares => w.allocate(command, prev, period),
                    Allocation::SurgeYaw => w.allocate_surge_yaw(command, prev, period),
                };
                match period {
                    Some(h) if w.time_constant > 0.0 => w.lag(out, prev, h),
                    _ => out,
                }
            }
        }
    }
}

/// Golden ratio conjugate `(sqrt(5) - 1) / 2`.
const INV_PHI: f64 = 0.618_033_988_749_894_9;

impl WaterJet {
    /// The admissible intervals of `T` and `delta` after `prev` (module doc, "Discrete update").
    #[inline]
    fn intervals(&self, prev: &ActuatorOutput, period: Option<f64>) -> ((f64, f64), (f64, f64)) {
        (
            admissible(
                self.thrust_min,
                self.thrust_max,
                prev.thrust,
                self.thrust_rate,
                period,
            ),
            admissible(
                -self.delta_max,
                self.delta_max,
                prev.delta,
                self.delta_rate,
                period,
            ),
        )
    }

    /// The exact two-DOF inverse of (7) on `command[0]` (X) and `command[2]` (N), inside the
    /// limits: the admissible `(T, delta)` nearest to `(X, N / x_delta)` (module doc, "the exact
    /// two-DOF inverse"). `command[1]` is ignored. Out of line: [`Actuator::apply`], inlined
    /// in the loop, stays the size it was for the other allocations.
    #[inline(never)]
    pub fn allocate_surge_yaw(
        &self,
        command: &Vector3<f64>,
        prev: &ActuatorOutput,
        period: Option<f64>,
    ) -> ActuatorOutput {
        let xd = self.x_delta;
        let (px, ps) = (command[0], command[2] / xd);
        let ((t_lo, t_hi), (d_lo, d_hi)) = self.intervals(prev, period);
        let in_delta = |d: f64| (d_lo..=d_hi).contains(&d);
        // sqrt, not hypot: a force squared does not overflow before the run's divergence bound.
        let r = (px * px + ps * ps).sqrt();
        // The unconstrained solutions, forward first (each angle computed only if its thrust
        // is allowed: atan2 is the costliest operation here). There `T cos(delta) = X` and
        // `T sin(delta) = N / x_delta`, so (7) gives back the command's X and N and the sway
        // force `-N / x_delta` without a sin_cos.
        for sign in [1.0, -1.0] {
            let t = sign * r;
            if !(t_lo..=t_hi).contains(&t) {
                continue;
            }
            let d = trig::atan2(sign * ps, sign * px);
            if in_delta(d) {
                return ActuatorOutput {
                    tau: Vector3::new(command[0], -ps, command[2]),
                    thrust: t,
                    delta: d,
                    limited: false,
                };
            }
        }
        // One branch: `sign` +1 (T >= 0) or -1 (T <= 0), T clamped to [lo, hi].
        let branch = |sign: f64, lo: f64, hi: f64| {
            let (qx, qs) = (sign * px, sign * ps);
            let phi = trig::atan2(qs, qx);
            // (sin d, cos d) of the angle taken: at phi they are the direction of q itself
            // (|q| = r), at a limit the limit's; one sin_cos per limit at most.
            let (d, (s, c)) = if in_delta(phi) {
                let unit = if r > 0.0 {
                    (qs / r, qx / r)
                } else {
                    (0.0, 1.0)
                };
                (phi, unit)
            } else {
                let (hi_sc, lo_sc) = (trig::sin_cos(d_hi), trig::sin_cos(d_lo));
                let along = |(s, c): (f64, f64)| qx * c + qs * s;
                if along(hi_sc) > along(lo_sc) {
                    (d_hi, hi_sc)
                } else {
                    (d_lo, lo_sc)
                }
            };
            let t = (px * c + ps * s).clamp(lo, hi);
            let (ex, es) = (t * c - px, t * s - ps);
            (t, d, ex * ex + es * es)
        };
        let forward = (t_hi >= 0.0).then(|| branch(1.0, t_lo.max(0.0), t_hi));
        let reversed = (t_lo < 0.0).then(|| branch(-1.0, t_lo, t_hi.min(0.0)));
        let (thrust, delta) = match (forward, reversed) {
            (Some(f), Some(b)) if b.2 < f.2 => (b.0, b.1),
            (Some(f), _) => (f.0, f.1),
            (None, Some(b)) => (b.0, b.1),
            (None, None) => unreachable!("thrust_max > thrust_min: one branch exists"),
        };
        ActuatorOutput {
            // (7) itself, so that the delivered force is exactly (7) of the recorded T, delta.
            tau: waterjet_tau(thrust, delta, xd),
            thrust,
            delta,
            limited: true,
        }
    }

    /// The first-order lag of `T` and `delta` over one control period `h` (module doc), from
    /// the previous output `prev` towards the allocated `out` (out of line, as above).
    #[inline(never)]
    pub fn lag(&self, out: ActuatorOutput, prev: &ActuatorOutput, h: f64) -> ActuatorOutput {
        let alpha = -(-h / self.time_constant).exp_m1(); // 1 - exp(-h / tau_T)
        let thrust = prev.thrust + alpha * (out.thrust - prev.thrust);
        let delta = prev.delta + alpha * (out.delta - prev.delta);
        ActuatorOutput {
            tau: waterjet_tau(thrust, delta, self.x_delta),
            thrust,
            delta,
            limited: out.limited,
        }
    }

    /// Weighted least-squares allocation of `command` to `(T, delta)` inside the limits.
    pub fn allocate(
        &self,
        command: &Vector3<f64>,
        prev: &ActuatorOutput,
        period: Option<f64>,
    ) -> ActuatorOutput {
        let w = &self.weights;
        let xd = self.x_delta;
        let a = command[0];
        let ws = w[1] + w[2] * xd * xd;
        let b = (-w[1] * command[1] + w[2] * xd * command[2]) / ws;
        let (t_lo, t_hi) = admissible(
            self.thrust_min,
            self.thrust_max,
            prev.thrust,
            self.thrust_rate,
            period,
        );
        let (d_lo, d_hi) = admissible(
            -self.delta_max,
            self.delta_max,
            prev.delta,
            self.delta_rate,
            period,
        );
        let w1 = w[0];
        let cost = |t: f64, d: f64| {
            let (s, c) = d.sin_cos();
            let ex = t * c - a;
            let es = t * s - b;
            w1 * ex * ex + ws * es * es
        };
        let best_thrust = |d: f64| {
            let (s, c) = d.sin_cos();
            let den = w1 * c * c + ws * s * s;
            ((w1 * c * a + ws * s * b) / den).clamp(t_lo, t_hi)
        };

        // The unconstrained optimum (forward thrust, and reversed if the limits allow T < 0).
        let mut best: Option<(f64, f64)> = None;
        let r = a.hypot(b);
        for (t, d) in [(r, b.atan2(a)), (-r, (-b).atan2(-a))] {
            if (t_lo..=t_hi).contains(&t) && (d_lo..=d_hi).contains(&d) {
                best = Some((t, d));
                break;
            }
        }
        let (thrust, delta, limited) = match best {
            Some((t, d)) => (t, d, false),
            None => {
                let g = |d: f64| cost(best_thrust(d), d);
                // Grid scan, then golden section in the bracket around the best grid point.
                const N: usize = 16;
                let span = d_hi - d_lo;
                let mut k_best = 0;
                let mut g_best = f64::INFINITY;
                for k in 0..=N {
                    let d = d_lo + span * (k as f64 / N as f64);
                    let v = g(d);
                    if v < g_best {
                        g_best = v;
                        k_best = k;
                    }
                }
                let mut lo = d_lo + span * (k_best.saturating_sub(1) as f64 / N as f64);
                let mut hi = d_lo + span * ((k_best + 1).min(N) as f64 / N as f64);
                let mut x1 = hi - INV_PHI * (hi - lo);
                let mut x2 = lo + INV_PHI * (hi - lo);
                let (mut g1, mut g2) = (g(x1), g(x2));
                for _ in 0..40 {
                    if g1 <= g2 {
                        hi = x2;
                        x2 = x1;
                        g2 = g1;
                        x1 = hi - INV_PHI * (hi - lo);
                        g1 = g(x1);
                    } else {
                        lo = x1;
                        x1 = x2;
                        g1 = g2;
                        x2 = lo + INV_PHI * (hi - lo);
                        g2 = g(x2);
                    }
                }
                let d_grid = d_lo + span * (k_best as f64 / N as f64);
                let (d_gs, g_gs) = if g1 <= g2 { (x1, g1) } else { (x2, g2) };
                let d = if g_gs <= g_best { d_gs } else { d_grid };
                let d = d.clamp(d_lo, d_hi);
                (best_thrust(d), d, true)
            }
        };
        ActuatorOutput {
            tau: waterjet_tau(thrust, delta, xd),
            thrust,
            delta,
            limited,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn jet() -> WaterJet {
        WaterJet {
            x_delta: 0.6735,
            thrust_min: 0.0,
            thrust_max: 40.0,
            delta_max: 0.5,
            thrust_rate: f64::INFINITY,
            delta_rate: f64::INFINITY,
            weights: Vector3::new(1.0, 1.0, 1.0),
            initial_thrust: 0.0,
            initial_delta: 0.0,
            allocation: Allocation::LeastSquares,
            time_constant: 0.0,
        }
    }

    #[test]
    fn force_limits_clamp_magnitude_and_rate() {
        let act = Actuator::Forces(ForceLimits {
            max: Vector3::new(10.0, 5.0, f64::INFINITY),
            rate: Vector3::new(100.0, f64::INFINITY, 10.0),
            initial: Vector3::zeros(),
        });
        act.validate(true).unwrap();
        let prev = act.initial();
        let out = act.apply(&Vector3::new(50.0, -7.0, 3.0), &prev, Some(0.01));
        // surge: rate 100 N/s * 0.01 s = 1 N; sway: magnitude 5; yaw: rate 0.1.
        assert_eq!(out.tau, Vector3::new(1.0, -5.0, 0.1));
        assert!(out.limited);
        let free = act.apply(&Vector3::new(0.5, 1.0, 0.05), &prev, Some(0.01));
        assert_eq!(free.tau, Vector3::new(0.5, 1.0, 0.05));
        assert!(!free.limited);
        // The entry at fault is named (the name is formatted only then).
        let mut bad = act.clone();
        if let Actuator::Forces(f) = &mut bad {
            f.max[1] = -1.0;
        }
        assert_eq!(
            bad.validate(true).unwrap_err().to_string(),
            "actuator.max[1] must be > 0, got -1"
        );
        // Continuous-time control: magnitude only, and rate limits are refused.
        assert_eq!(
            act.validate(false).unwrap_err().to_string(),
            "actuator.rate: rate limits need sampled-data control (a control period); with \
             continuous-time control only magnitude limits apply"
        );
    }

    #[test]
    fn waterjet_realisable_command_is_exact() {
        let j = jet();
        let cmd = waterjet_tau(20.0, 0.3, j.x_delta);
        let out = j.allocate(&cmd, &Actuator::WaterJet(j.clone()).initial(), None);
        assert!((out.thrust - 20.0).abs() < 1e-12 && (out.delta - 0.3).abs() < 1e-12);
        assert!((out.tau - cmd).norm() < 1e-12);
        assert!(!out.limited);
    }

    #[test]
    fn waterjet_unconstrained_least_squares_residual_is_orthogonal() {
        // The residual of an unconstrained weighted LS fit is w-orthogonal to the tangent space
        // of the realisable set at the optimum: d tau / dT and d tau / d delta.
        let j = jet();
        let cmd = Vector3::new(10.0, 3.0, 2.0);
        let out = j.allocate(&cmd, &Actuator::WaterJet(j.clone()).initial(), None);
        let res = cmd - out.tau;
        let (s, c) = out.delta.sin_cos();
        let d_t = Vector3::new(c, -s, j.x_delta * s);
        let d_d = Vector3::new(-s, -c, j.x_delta * c) * out.thrust;
        assert!(
            res.dot(&d_t).abs() < 1e-10 && res.dot(&d_d).abs() < 1e-9,
            "{res}"
        );
        assert!(res.norm() > 0.1, "this command is not realisable");
    }

    #[test]
    fn waterjet_limits_hold_and_constrained_optimum_is_found() {
        let mut j = jet();
        j.thrust_rate = 50.0;
        j.delta_rate = 2.0;
        let act = Actuator::WaterJet(j.clone());
        act.validate(true).unwrap();
        let prev = ActuatorOutput {
            tau: waterjet_tau(10.0, 0.1, j.x_delta),
            thrust: 10.0,
            delta: 0.1,
            limited: false,
        };
        let cmd = Vector3::new(30.0, -20.0, 10.0);
        let h = 0.05;
        let out = act.apply(&cmd, &prev, Some(h));
        assert!((out.thrust - prev.thrust).abs() <= 50.0 * h + 1e-12);
        assert!((out.delta - prev.delta).abs() <= 2.0 * h + 1e-12);
        assert!(out.delta.abs() <= j.delta_max && out.thrust <= j.thrust_max);
        // Brute force over a fine grid of the admissible box finds nothing better.
        let cost = |t: f64, d: f64| {
            let e = cmd - waterjet_tau(t, d, j.x_delta);
            e.norm_squared()
        };
        let best = cost(out.thrust, out.delta);
        let (t0, t1) = (prev.thrust - 2.5, prev.thrust + 2.5);
        let (d0, d1) = (prev.delta - 0.1, prev.delta + 0.1);
        for i in 0..=200 {
            for k in 0..=200 {
                let t = t0 + (t1 - t0) * f64::from(i) / 200.0;
                let d = d0 + (d1 - d0) * f64::from(k) / 200.0;
                assert!(cost(t, d) >= best - 1e-9, "({t}, {d}) beats the allocation");
            }
        }
    }
}

#[cfg(test)]
mod tests_surge_yaw;
