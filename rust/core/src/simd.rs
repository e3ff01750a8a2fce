//! Lanes: [`F64s`], `N` doubles operated on together, for stepping `N` runs at once
//! ([`crate::simulation::lanes`]).
//!
//! Each operation is the scalar operation applied to every lane (`out[i] = a[i] + b[i]`), written
//! as a loop over a fixed-size array that the compiler turns into packed instructions: two lanes
//! to an SSE2 register (the baseline of x86-64), four to an AVX2 register inside a function
//! compiled for AVX2 (chosen at run time, [`crate::simulation::lanes`]). A lane therefore
//! computes exactly what scalar code computes with the same operations in the same order, bit
//! for bit: Rust never contracts a multiplication and an addition into a fused multiply-add, in
//! either form, so enabling FMA changes nothing.
//!
//! No crate is used for this. `wide` picks its instructions when it is compiled (its `f64x4` is
//! two SSE2 halves unless the whole build targets AVX2), so it cannot follow a run-time choice;
//! `pulp` can, but the loops here need only `+ - * /`, negation, `abs`, `clamp` and a few bit
//! operations, which plain arrays give the compiler to vectorise in any target-feature context.
//!
//! [`Real`] is what the polynomial kernels of [`crate::trig`] are written over, so that the
//! scalar `sin_cos` and the lane one share their polynomials, term for term.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// `N` doubles, one per run of a group stepped together.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(transparent)]
pub struct F64s<const N: usize>(pub [f64; N]);

/// A number the polynomial kernels can be evaluated on: `f64`, or lanes of them.
pub trait Real:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self>
{
    /// `x` in every lane.
    fn splat(x: f64) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
}

impl<const N: usize> Real for F64s<N> {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        Self([x; N])
    }
}

impl<const N: usize> F64s<N> {
    /// Lanes from a function of the lane index.
    #[inline(always)]
    pub fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        // A plain loop, not `std::array::from_fn`: that one is not always inlined, and every
        // operation of the lanes goes through here.
        let mut out = [0.0; N];
        for (i, o) in out.iter_mut().enumerate() {
            *o = f(i);
        }
        Self(out)
    }

    /// `f` applied to every lane.
    #[inline(always)]
    pub fn map(self, mut f: impl FnMut(f64) -> f64) -> Self {
        Self::from_fn(|i| f(self.0[i]))
    }

    /// `|x|` in every lane.
    #[inline(always)]
    pub fn abs(self) -> Self {
        self.map(f64::abs)
    }

    /// `x.clamp(lo, hi)` in every lane (NaN stays NaN, as `f64::clamp` has it).
    #[inline(always)]
    pub fn clamp(self, lo: f64, hi: f64) -> Self {
        self.map(|x| x.clamp(lo, hi))
    }

    /// Whether `pred` holds in every lane (every lane is tested: no early exit, so the test
    /// vectorises).
    #[inline(always)]
    pub fn all(self, pred: impl Fn(f64) -> bool) -> bool {
        self.0.iter().fold(true, |acc, &x| acc & pred(x))
    }
}

macro_rules! lane_op {
    ($trait:ident, $method:ident, $op:tt) => {
        impl<const N: usize> $trait for F64s<N> {
            type Output = Self;
            #[inline(always)]
            fn $method(self, rhs: Self) -> Self {
                Self::from_fn(|i| self.0[i] $op rhs.0[i])
            }
        }
    };
}

lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl<const N: usize> Neg for F64s<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|x| -x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_lane_is_the_scalar_operation() {
        let a = F64s([1.5, -0.0, f64::INFINITY, 3e-310]);
        let b = F64s([0.1, 0.0, 2.0, -7.25]);
        for i in 0..4 {
            let (x, y) = (a.0[i], b.0[i]);
            assert_eq!((a + b).0[i].to_bits(), (x + y).to_bits());
            assert_eq!((a - b).0[i].to_bits(), (x - y).to_bits());
            assert_eq!((a * b).0[i].to_bits(), (x * y).to_bits());
            assert_eq!((a / b).0[i].to_bits(), (x / y).to_bits());
            assert_eq!((-a).0[i].to_bits(), (-x).to_bits());
            assert_eq!(a.abs().0[i].to_bits(), x.abs().to_bits());
        }
        assert_eq!(
            F64s([-3.0, 0.5, f64::NAN]).clamp(-1.0, 1.0).0[..2],
            [-1.0, 0.5]
        );
        assert!(F64s([-3.0, 0.5, f64::NAN]).clamp(-1.0, 1.0).0[2].is_nan());
        assert!(!a.all(f64::is_finite) && !a.all(|x| !x.is_infinite()));
        assert!(b.all(f64::is_finite) && b.all(|x| !x.is_nan()));
    }
}
