//! `sin` and `cos` of one angle together, for the rotation `R(psi)` of (2) at every RK4 stage.
//!
//! The loop needs `(sin psi, cos psi)` once per stage. [`sin_cos`] is the classic fdlibm
//! algorithm (FreeBSD `e_rem_pio2.c`, `k_sin.c`, `k_cos.c`; Sun Microsystems 1993, freely
//! redistributable), specialised to what the loop sees:
//!
//! 1. reduction `x = n pi/2 + y`, `|y| <= pi/4` (a little more after rounding), with `n` the
//!    nearest integer of `x 2/pi` and `pi/2` split into 33-bit pieces so that `n pio2_1` and
//!    `n pio2_2` are exact for `|n| < 2^20`: `y` as the pair `y0 + y1`, good to 85 bits after one
//!    round and to 118 bits after the second, taken when the first cancelled more than 16 bits
//!    (next to a multiple of `pi/2`);
//! 2. the minimax polynomials of `k_sin` (degree 13) and `k_cos` (degree 14) on `y0 + y1`, each
//!    within 1 ulp on `[-pi/4, pi/4]`, evaluated by Estrin's scheme rather than Horner's rule;
//! 3. the quadrant `n mod 4` swaps and negates them.
//!
//! Why not libm: the RK4 stages of the loop form one chain of dependent operations (each stage
//! needs the state of the one before), so the loop's speed is the latency of that chain, and
//! `sin_cos(psi)` was about 40% of it. Inlined, with the shorter polynomial chains, the C3 run
//! of SET1 takes about 12% less time than with glibc's `sincos` (`cargo bench -p usvcore-core
//! --bench core`, BENCHMARKS.md).
//!
//! Arguments with `|x| >= 2^19 pi/2` (about 8.2e5 rad), and non-finite ones, go to the standard
//! library's `sin_cos` unchanged. Tests find the result within 1 ulp of glibc's on dense and
//! random sets of arguments, the doubles next to multiples of `pi/2` included.

use std::f64::consts::{FRAC_2_PI, FRAC_PI_2};

// The constants are fdlibm's, given by their bit patterns as its sources print them.

/// First 33 bits of `pi / 2`.
const PIO2_1: f64 = f64::from_bits(0x3FF921FB_54400000);
/// `pi / 2 - PIO2_1`.
const PIO2_1T: f64 = f64::from_bits(0x3DD0B461_1A626331);
/// Second 33 bits of `pi / 2`.
const PIO2_2: f64 = f64::from_bits(0x3DD0B461_1A600000);
/// `pi / 2 - PIO2_1 - PIO2_2`.
const PIO2_2T: f64 = f64::from_bits(0x3BA3198A_2E037073);
/// Adding and subtracting this rounds a double below 2^51 to the nearest integer.
const ROUND: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52
/// Below this `sin x = x` and `cos x = 1` in double precision.
const TINY: f64 = 1.0 / 134_217_728.0; // 2^-27
/// Beyond this the reduction with three pieces of `pi/2` is no longer exact.
const REDUCTION_LIMIT: f64 = 524_288.0 * FRAC_PI_2; // 2^19 pi / 2, about 8.2e5

const S1: f64 = f64::from_bits(0xBFC55555_55555549);
const S2: f64 = f64::from_bits(0x3F811111_1110F8A6);
const S3: f64 = f64::from_bits(0xBF2A01A0_19C161D5);
const S4: f64 = f64::from_bits(0x3EC71DE3_57B1FE7D);
const S5: f64 = f64::from_bits(0xBE5AE5E6_8A2B9CEB);
const S6: f64 = f64::from_bits(0x3DE5D93A_5ACFD57C);

const C1: f64 = f64::from_bits(0x3FA55555_5555554C);
const C2: f64 = f64::from_bits(0xBF56C16C_16C15177);
const C3: f64 = f64::from_bits(0x3EFA01A0_19CB1590);
const C4: f64 = f64::from_bits(0xBE927E4F_809C52AD);
const C5: f64 = f64::from_bits(0x3E21EE9E_BDB4B1C4);
const C6: f64 = f64::from_bits(0xBDA8FAE9_BE8838D4);

/// `sin(y0 + y1)` for `|y0 + y1| <~ pi/4`, `|y1|` below an ulp of `y0`: fdlibm's `k_sin`
/// polynomial, `y0 + y0^3 (S1 + z r(z)) + y1 (1 - z/2)` with `z = y0^2`, with `r` by Estrin's
/// scheme and the small terms summed before `y0` is added (a shorter dependency chain than
/// Horner's rule: the loop waits on this at every stage).
#[inline(always)]
fn kernel_sin(y0: f64, y1: f64) -> f64 {
    let z = y0 * y0;
    let w = z * z;
    let v = z * y0;
    let r = (S2 + z * S3) + w * (S4 + z * S5) + (w * w) * S6;
    let tail = (v * S1 + (z * v) * r) + (y1 - (0.5 * z) * y1);
    y0 + tail
}

/// `cos(y0 + y1)` for `|y0 + y1| <~ pi/4` (fdlibm `k_cos`, its polynomial by Estrin's scheme).
#[inline(always)]
fn kernel_cos(y0: f64, y1: f64) -> f64 {
    let z = y0 * y0;
    let w = z * z;
    let r = z * ((C1 + z * C2) + w * (C3 + z * C4)) + (w * w) * (z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - y0 * y1))
}

/// Exponent field of `x`.
#[inline(always)]
fn exponent(x: f64) -> i64 {
    ((x.to_bits() >> 52) & 0x7ff) as i64
}

/// `(sin x, cos x)`, within 1 ulp of the true values (see the module docs).
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    // One test sends the rare arguments (NaN, |x| >= REDUCTION_LIMIT, |x| < TINY) out of line.
    let ax = x.abs();
    if !(TINY..REDUCTION_LIMIT).contains(&ax) {
        return sin_cos_rare(x);
    }
    // The nearest integer n of x 2/pi (round-to-nearest mode): `shifted` has ulp 1 and mantissa
    // 2^51 + n, so its low bits are those of n (two's complement) and give n mod 4 with no
    // float-to-integer conversion; `f` is n as a double.
    let shifted = x * FRAC_2_PI + ROUND;
    let f = shifted - ROUND;
    let quadrant = shifted.to_bits() & 3;
    // Cody-Waite reduction, fdlibm's "medium" case: a first round good to 85 bits, and a second
    // one (to 118 bits) only when the first cancelled more than 16 bits, near a multiple of pi/2.
    let r = x - f * PIO2_1;
    let w = f * PIO2_1T;
    let mut y0 = r - w;
    let (mut r, mut w) = (r, w);
    if exponent(x) - exponent(y0) > 16 {
        let t = r;
        w = f * PIO2_2;
        r = t - w;
        w = f * PIO2_2T - ((t - r) - w);
        y0 = r - w;
    }
    let y1 = (r - y0) - w;
    let (s, c) = (kernel_sin(y0, y1), kernel_cos(y0, y1));
    match quadrant {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// [`sin_cos`] of NaN and of `|x| >= REDUCTION_LIMIT` (the standard library's), and of
/// `|x| < TINY`, where `x - x^3/6` rounds to `x` and `1 - x^2/2` to 1 (-0 keeps its sign).
#[cold]
#[inline(never)]
fn sin_cos_rare(x: f64) -> (f64, f64) {
    if x.abs() < TINY {
        (x, 1.0)
    } else {
        x.sin_cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;
    use std::f64::consts::{FRAC_PI_2, PI};

    /// Units in the last place of `b` between `a` and `b` (0 for equal values; counted on the
    /// ordered bit patterns, so it is right across zero and powers of two).
    fn ulps(a: f64, b: f64) -> u64 {
        let key = |x: f64| {
            let i = x.to_bits() as i64;
            if i < 0 {
                i64::MIN - i
            } else {
                i
            }
        };
        key(a).abs_diff(key(b))
    }

    /// Largest ulp distance from the standard library's `sin_cos` over `xs`, as (sin, cos).
    /// Near a zero of sin or cos an ulp of the result is tiny, so an absolute error under
    /// 2^-60 also passes (the rotation never sees the difference).
    fn worst(xs: impl Iterator<Item = f64>) -> (u64, u64, f64) {
        let (mut ws, mut wc, mut worst_x) = (0, 0, 0.0);
        for x in xs {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            let us = if (s - s0).abs() < f64::EPSILON / 16.0 / 256.0 {
                0
            } else {
                ulps(s, s0)
            };
            let uc = if (c - c0).abs() < f64::EPSILON / 16.0 / 256.0 {
                0
            } else {
                ulps(c, c0)
            };
            if us.max(uc) > ws.max(wc) {
                worst_x = x;
            }
            ws = ws.max(us);
            wc = wc.max(uc);
        }
        (ws, wc, worst_x)
    }

    #[test]
    fn within_one_ulp_of_libm_on_a_dense_grid() {
        // Every 1e-5 rad over [-20, 20]: the headings a simulation sees, 4 million points.
        let (ws, wc, x) = worst((-2_000_000..=2_000_000).map(|i| i as f64 * 1e-5));
        assert!(ws <= 1 && wc <= 1, "sin {ws} ulp, cos {wc} ulp at x = {x}");
    }

    #[test]
    fn within_one_ulp_of_libm_on_random_arguments_of_every_scale() {
        let mut rng = Rng::new(7);
        let xs = (0..2_000_000).map(move |_| {
            let u = rng.uniform();
            let scale = 10f64.powf(rng.uniform() * 14.0 - 8.0); // 1e-8 .. 1e6
            (2.0 * u - 1.0) * scale
        });
        let (ws, wc, x) = worst(xs);
        assert!(ws <= 1 && wc <= 1, "sin {ws} ulp, cos {wc} ulp at x = {x}");
    }

    #[test]
    fn near_multiples_of_half_pi_the_reduction_keeps_its_accuracy() {
        // The doubles next to k pi/2 are where a one-piece reduction cancels.
        let xs = (-4000..=4000).flat_map(|k| {
            let c = k as f64 * FRAC_PI_2;
            let mut v = vec![c];
            let (mut lo, mut hi) = (c, c);
            for _ in 0..8 {
                lo = lo.next_down();
                hi = hi.next_up();
                v.extend([lo, hi]);
            }
            v
        });
        let (ws, wc, x) = worst(xs);
        assert!(ws <= 1 && wc <= 1, "sin {ws} ulp, cos {wc} ulp at x = {x}");
        // sin(pi) and cos(pi/2) are the tiny remainders, not rounded to zero.
        assert_eq!(sin_cos(PI).0, PI.sin());
        assert_eq!(sin_cos(FRAC_PI_2).1, FRAC_PI_2.cos());
    }

    #[test]
    fn special_values_and_the_fallback() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0f64).to_bits());
        assert_eq!(sin_cos(1e-300), (1e-300, 1.0));
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan());
        }
        for x in [REDUCTION_LIMIT, -REDUCTION_LIMIT, 1e7, 1e300] {
            assert_eq!(sin_cos(x), x.sin_cos());
        }
        // Just inside the limit the reduction is still exact.
        let x = REDUCTION_LIMIT.next_down();
        let (ws, wc, _) = worst([x, -x].into_iter());
        assert!(ws <= 1 && wc <= 1);
    }

    /// The quadrant read from the bits of `x 2/pi + ROUND` is `n mod 4` of the rounded `n`,
    /// for negative `n` too, over the whole reduction range.
    #[test]
    fn quadrant_bits_are_n_mod_4() {
        let mut rng = Rng::new(11);
        let edges = [
            REDUCTION_LIMIT.next_down(),
            -REDUCTION_LIMIT.next_down(),
            TINY,
            -TINY,
        ];
        let xs = (0..1_000_000)
            .map(|_| (2.0 * rng.uniform() - 1.0) * REDUCTION_LIMIT)
            .chain((-4000..=4000).map(|k| k as f64 * FRAC_PI_2 * 0.5))
            .chain(edges);
        for x in xs {
            let shifted = x * FRAC_2_PI + ROUND;
            let n = (shifted - ROUND) as i64;
            assert_eq!(shifted.to_bits() & 3, (n & 3) as u64, "x = {x}, n = {n}");
        }
    }
}
