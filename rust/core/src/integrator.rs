//! The integration schemes of the core's closed loop ([`Integrator`]): the classic fourth-order
//! Runge-Kutta method for systems with a time-sampled input (the default, and the one of every
//! result the paper's tables are compared with), and the explicit Euler method as an option.
//!
//! # RK4 (global error of order 4)
//!
//! | c   | a                 |
//! |-----|-------------------|
//! | 0   |                   |
//! | 1/2 | 1/2               |
//! | 1/2 | 0    1/2          |
//! | 1   | 0    0    1       |
//! | b   | 1/6  1/3  1/3 1/6 |
//!
//! The stages are evaluated at `t`, `t + h/2` (twice) and `t + h`, so an input known at the
//! step's start, midpoint and end (the reference trajectory) is exact at every stage. The state
//! is a fixed-size `SVector`: no heap in the hot loop. (Kutta 1901; Hairer, Norsett, Wanner,
//! *Solving ODEs I*, table 1.2.)
//!
//! # One stage ahead (an option of the method, not a second method)
//! A system may ask for something computed from each stage's state one stage early
//! ([`System::Ahead`]). The vessel's is `R(psi)` of (2): the heading entry of `f` is the yaw rate
//! `r`, itself a state, so stage `j + 1`'s heading `psi_0 + c h r_j` is fixed once stage `j`'s
//! state is. Computed there, each `sin_cos` runs alongside the stage before instead of heading
//! the chain of dependent operations of its own stage (the loop's speed is that chain's length).
//! A system without the option is an [`Ode`] (`Ahead = ()`). The tableau is the same either
//! way, and so is every bit of the result (a test of [`crate::simulation`] checks it).
//!
//! # Explicit Euler (global error of order 1)
//! `x_{n+1} = x_n + h f(t_n, x_n, input(t_n))`: one evaluation per step, at the step's start
//! (the first RK4 stage, which the loop evaluates and records either way), so an input known at
//! the step's start is all it reads; midpoint and end samples go unused. Its local error is
//! `O(h^2)` and its global error `O(h)` (Hairer, Norsett, Wanner, *Solving ODEs I*, section
//! II.3). Offered to test how much of a result is the integration scheme: halving `h` halves
//! Euler's error and divides RK4's by 16.

use nalgebra::SVector;

/// The scheme the closed loop integrates with (a run setting; RK4 by default).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Integrator {
    /// The classic RK4 ([`rk4_step_from_k1`]): four evaluations per step, order 4.
    #[default]
    Rk4,
    /// Explicit Euler ([`euler_step_from_k1`]): one evaluation per step, order 1.
    Euler,
}

crate::named::named_choices!(Integrator, "integrator", "rk4" => Rk4, "euler" => Euler);

impl Integrator {
    /// The order of the scheme's global error.
    pub fn order(self) -> u32 {
        match self {
            Self::Rk4 => 4,
            Self::Euler => 1,
        }
    }
}

/// A system `x-dot = f(t, x, input)`.
pub trait System<const N: usize> {
    /// What the system needs besides time and state at each stage (for example the reference).
    type Input;
    /// What the integrator computes for a stage one stage early (`()` for nothing).
    type Ahead: Copy;
    /// `f(t, x, input)`, with `ahead` the [`System::Ahead`] of this stage's state `x`.
    fn derivative(
        &self,
        t: f64,
        x: &SVector<f64, N>,
        input: &Self::Input,
        ahead: Self::Ahead,
    ) -> SVector<f64, N>;
    /// The `Ahead` of the state `x` itself (the first stage of a step).
    fn ahead(&self, x: &SVector<f64, N>) -> Self::Ahead;
    /// The `Ahead` of the stage state `x0 + a k`, where `k = f(xs)` is the derivative at the
    /// previous stage's state `xs`, before `k` is known.
    fn ahead_of_stage(&self, x0: &SVector<f64, N>, xs: &SVector<f64, N>, a: f64) -> Self::Ahead;
    /// The `Ahead` of the step's result `x0 + (k1 + 2 k2 + 2 k3 + k4) b` before `k4` is known
    /// (`x4` is the fourth stage's state).
    fn ahead_of_result(
        &self,
        x0: &SVector<f64, N>,
        k: [&SVector<f64, N>; 3],
        x4: &SVector<f64, N>,
        b: f64,
    ) -> Self::Ahead;
}

/// A system that computes nothing a stage ahead: `x-dot = f(t, x, input)`. Every `Ode` is a
/// [`System`] with `Ahead = ()`.
pub trait Ode<const N: usize> {
    type Input;
    /// `f(t, x, input)`.
    fn f(&self, t: f64, x: &SVector<f64, N>, input: &Self::Input) -> SVector<f64, N>;
}

impl<S: Ode<N>, const N: usize> System<N> for S {
    type Input = S::Input;
    type Ahead = ();
    #[inline]
    fn derivative(&self, t: f64, x: &SVector<f64, N>, input: &S::Input, _: ()) -> SVector<f64, N> {
        self.f(t, x, input)
    }
    #[inline]
    fn ahead(&self, _: &SVector<f64, N>) {}
    #[inline]
    fn ahead_of_stage(&self, _: &SVector<f64, N>, _: &SVector<f64, N>, _: f64) {}
    #[inline]
    fn ahead_of_result(
        &self,
        _: &SVector<f64, N>,
        _: [&SVector<f64, N>; 3],
        _: &SVector<f64, N>,
        _: f64,
    ) {
    }
}

/// One RK4 step of length `h` from `(t, x)`, given `k1 = f(t, x, start)` already evaluated (the
/// loop records quantities computed there) and `ahead2`, the [`System::Ahead`] of the second
/// stage (`sys.ahead_of_stage(x, x, h / 2)`, computable before `k1`), and the inputs at the
/// midpoint and the end. Returns the new state and its [`System::Ahead`].
#[inline]
pub fn rk4_step_from_k1<S: System<N>, const N: usize>(
    sys: &S,
    t: f64,
    h: f64,
    x: &SVector<f64, N>,
    (k1, ahead2): (&SVector<f64, N>, S::Ahead),
    mid: &S::Input,
    end: &S::Input,
) -> (SVector<f64, N>, S::Ahead) {
    let half = 0.5 * h;
    let x2 = x + k1 * half;
    let ahead3 = sys.ahead_of_stage(x, &x2, half);
    let k2 = sys.derivative(t + half, &x2, mid, ahead2);
    let x3 = x + k2 * half;
    let ahead4 = sys.ahead_of_stage(x, &x3, h);
    let k3 = sys.derivative(t + half, &x3, mid, ahead3);
    let x4 = x + k3 * h;
    let ahead_next = sys.ahead_of_result(x, [k1, &k2, &k3], &x4, h / 6.0);
    let k4 = sys.derivative(t + h, &x4, end, ahead4);
    (x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0), ahead_next)
}

/// One RK4 step of length `h` from `(t, x)` with inputs at the start, midpoint and end.
#[inline]
pub fn rk4_step<S: System<N>, const N: usize>(
    sys: &S,
    t: f64,
    h: f64,
    x: &SVector<f64, N>,
    inputs: [&S::Input; 3],
) -> SVector<f64, N> {
    let k1 = sys.derivative(t, x, inputs[0], sys.ahead(x));
    let ahead2 = sys.ahead_of_stage(x, x, 0.5 * h);
    rk4_step_from_k1(sys, t, h, x, (&k1, ahead2), inputs[1], inputs[2]).0
}

/// One explicit Euler step of length `h` from `x`, given `k1 = f(t, x, start)` already evaluated
/// (as for [`rk4_step_from_k1`]): `x + h k1`.
#[inline]
pub fn euler_step_from_k1<const N: usize>(
    h: f64,
    x: &SVector<f64, N>,
    k1: &SVector<f64, N>,
) -> SVector<f64, N> {
    x + k1 * h
}

/// One explicit Euler step of length `h` from `(t, x)` with the input at the start.
#[inline]
pub fn euler_step<S: System<N>, const N: usize>(
    sys: &S,
    t: f64,
    h: f64,
    x: &SVector<f64, N>,
    start: &S::Input,
) -> SVector<f64, N> {
    euler_step_from_k1(h, x, &sys.derivative(t, x, start, sys.ahead(x)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    /// Harmonic oscillator with a time-varying forcing: x'' = -x + cos(2t), smooth and non-trivial.
    struct Forced;
    impl Ode<2> for Forced {
        type Input = ();
        fn f(&self, t: f64, x: &Vector2<f64>, _: &()) -> Vector2<f64> {
            Vector2::new(x[1], -x[0] + (2.0 * t).cos())
        }
    }

    fn exact(t: f64) -> Vector2<f64> {
        // x(0) = 1, x'(0) = 0: x = (4/3) cos t - (1/3) cos 2t.
        Vector2::new(
            4.0 / 3.0 * t.cos() - (2.0 * t).cos() / 3.0,
            -4.0 / 3.0 * t.sin() + 2.0 / 3.0 * (2.0 * t).sin(),
        )
    }

    fn global_error(h: f64, tf: f64) -> f64 {
        let n = (tf / h).round() as usize;
        let mut x = Vector2::new(1.0, 0.0);
        for i in 0..n {
            x = rk4_step(&Forced, i as f64 * h, h, &x, [&(), &(), &()]);
        }
        (x - exact(tf)).norm()
    }

    fn euler_global_error(h: f64, tf: f64) -> f64 {
        let n = (tf / h).round() as usize;
        let mut x = Vector2::new(1.0, 0.0);
        for i in 0..n {
            x = euler_step(&Forced, i as f64 * h, h, &x, &());
        }
        (x - exact(tf)).norm()
    }

    #[test]
    fn euler_is_first_order() {
        let e1 = euler_global_error(1e-3, 5.0);
        let e2 = euler_global_error(5e-4, 5.0);
        let e3 = euler_global_error(2.5e-4, 5.0);
        let (r1, r2) = (e1 / e2, e2 / e3);
        assert!((1.9..2.1).contains(&r1), "ratio {r1}");
        assert!((1.95..2.05).contains(&r2), "ratio {r2}");
    }

    #[test]
    fn euler_step_is_x_plus_h_f() {
        let x = Vector2::new(0.3, -0.7);
        let (t, h) = (0.4, 0.01);
        let expect = x + Forced.f(t, &x, &()) * h;
        assert_eq!(euler_step(&Forced, t, h, &x, &()), expect);
    }

    #[test]
    fn integrator_names() {
        for s in [Integrator::Rk4, Integrator::Euler] {
            assert_eq!(Integrator::from_name(s.name()), Ok(s));
        }
        assert_eq!(Integrator::default(), Integrator::Rk4);
        assert_eq!((Integrator::Rk4.order(), Integrator::Euler.order()), (4, 1));
        let err = Integrator::from_name("rk45").unwrap_err();
        assert_eq!(
            err.to_string(),
            "integrator: expected 'rk4' or 'euler', got 'rk45'"
        );
    }

    #[test]
    fn rk4_is_fourth_order() {
        let e1 = global_error(0.1, 5.0);
        let e2 = global_error(0.05, 5.0);
        let e3 = global_error(0.025, 5.0);
        let (r1, r2) = (e1 / e2, e2 / e3);
        assert!((14.0..18.0).contains(&r1), "ratio {r1}");
        assert!((14.0..18.0).contains(&r2), "ratio {r2}");
    }

    /// `x' = x` with the value `1 + x` "computed ahead": the option hands each stage the value of
    /// its own state, and leaves the tableau alone.
    struct Growth;
    impl System<1> for Growth {
        type Input = ();
        type Ahead = f64;
        fn derivative(&self, _: f64, x: &SVector<f64, 1>, _: &(), ahead: f64) -> SVector<f64, 1> {
            assert_eq!(
                ahead,
                1.0 + x[0],
                "the ahead value belongs to this stage's state"
            );
            *x
        }
        fn ahead(&self, x: &SVector<f64, 1>) -> f64 {
            1.0 + x[0]
        }
        fn ahead_of_stage(&self, x0: &SVector<f64, 1>, xs: &SVector<f64, 1>, a: f64) -> f64 {
            1.0 + (x0[0] + xs[0] * a)
        }
        fn ahead_of_result(
            &self,
            x0: &SVector<f64, 1>,
            k: [&SVector<f64, 1>; 3],
            x4: &SVector<f64, 1>,
            b: f64,
        ) -> f64 {
            1.0 + (x0[0] + (k[0][0] + (k[1][0] + k[2][0]) * 2.0 + x4[0]) * b)
        }
    }

    #[test]
    fn ahead_values_are_those_of_each_stage_and_of_the_result() {
        let mut x = SVector::<f64, 1>::new(1.0);
        let h = 0.1;
        let mut ahead = Growth.ahead(&x);
        for i in 0..10 {
            let t = i as f64 * h;
            let k1 = Growth.derivative(t, &x, &(), ahead);
            let a2 = Growth.ahead_of_stage(&x, &x, 0.5 * h);
            (x, ahead) = rk4_step_from_k1(&Growth, t, h, &x, (&k1, a2), &(), &());
            assert_eq!(ahead, 1.0 + x[0]);
        }
        // e^1 to RK4's accuracy at h = 0.1 (error about 2e-6).
        assert!((x[0] - 1f64.exp()).abs() < 1e-5, "{}", x[0]);
    }
}
