//! `sin` and `cos` of one angle together, for the rotation `R(psi)` of (2) at every RK4 stage,
//! and `atan` and `atan2`, for the path follower's line-of-sight guidance and closest points.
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
//!
//! [`atan`] and [`atan2`] are fdlibm's `s_atan.c` and `e_atan2.c` in the same way (inlined, the
//! polynomial by Estrin's scheme): the path follower's guidance `psi_d = pi_p - atan(e / Delta)`
//! and, on an arc, the closest point's angle `atan2` are on the same chain at every stage. Tests
//! find them within 1 ulp (`atan`) and 2 ulp (`atan2`) of glibc's; zeros, infinities and NaN go
//! to the standard library.

use crate::simd::{F64s, Real};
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
///
/// Written over [`Real`], so that [`sin_cos`] and [`sin_cos_lanes`] evaluate the same
/// expression, term for term.
#[inline(always)]
fn kernel_sin<T: Real>(y0: T, y1: T) -> T {
    let c = T::splat;
    let z = y0 * y0;
    let w = z * z;
    let v = z * y0;
    let r = (c(S2) + z * c(S3)) + w * (c(S4) + z * c(S5)) + (w * w) * c(S6);
    let tail = (v * c(S1) + (z * v) * r) + (y1 - (c(0.5) * z) * y1);
    y0 + tail
}

/// `cos(y0 + y1)` for `|y0 + y1| <~ pi/4` (fdlibm `k_cos`, its polynomial by Estrin's scheme).
#[inline(always)]
fn kernel_cos<T: Real>(y0: T, y1: T) -> T {
    let c = T::splat;
    let z = y0 * y0;
    let w = z * z;
    let r =
        z * ((c(C1) + z * c(C2)) + w * (c(C3) + z * c(C4))) + (w * w) * (z * (c(C5) + z * c(C6)));
    let hz = c(0.5) * z;
    let w = c(1.0) - hz;
    w + (((c(1.0) - w) - hz) + (z * r - y0 * y1))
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

/// [`sin_cos`] of every lane of `x`, bit for bit (`N` runs' headings at once,
/// [`crate::simulation::lanes`]).
///
/// The lanes take [`sin_cos`]'s path together: the reduction's first round, its second round
/// where a lane needs it (next to a multiple of `pi/2`: computed for every lane, kept in those),
/// the kernels (the same generic code) and the quadrant's swap and signs as bit operations
/// (`-s` is `s` with its sign bit flipped, here and in the scalar `match`). If any lane holds a
/// rare argument (tiny, huge or not finite), every lane is computed by [`sin_cos`] itself.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // the lane index reads several arrays
pub fn sin_cos_lanes<const N: usize>(x: F64s<N>) -> (F64s<N>, F64s<N>) {
    let c = F64s::<N>::splat;
    if !x.all(|v| (TINY..REDUCTION_LIMIT).contains(&v.abs())) {
        return scalar_lanes(x);
    }
    let shifted = x * c(FRAC_2_PI) + c(ROUND);
    let f = shifted - c(ROUND);
    let r = x - f * c(PIO2_1);
    let w = f * c(PIO2_1T);
    let mut y0 = r - w;
    let mut second = [false; N];
    for (i, b) in second.iter_mut().enumerate() {
        *b = exponent(x.0[i]) - exponent(y0.0[i]) > 16;
    }
    let (mut r, mut w) = (r, w);
    if second.iter().any(|&b| b) {
        // The second round in every lane, kept in the lanes that take it.
        let t = r;
        let w2 = f * c(PIO2_2);
        let r2 = t - w2;
        let w2 = f * c(PIO2_2T) - ((t - r2) - w2);
        let y2 = r2 - w2;
        for i in 0..N {
            if second[i] {
                (r.0[i], w.0[i], y0.0[i]) = (r2.0[i], w2.0[i], y2.0[i]);
            }
        }
    }
    let y1 = (r - y0) - w;
    let (s, co) = (kernel_sin(y0, y1), kernel_cos(y0, y1));
    // Quadrant n mod 4: odd swaps sin and cos; sin is negated for 2 and 3, cos for 1 and 2.
    let mut sin = F64s([0.0; N]);
    let mut cos = F64s([0.0; N]);
    for i in 0..N {
        let q = shifted.0[i].to_bits() & 3;
        let (a, b) = if q & 1 == 0 {
            (s.0[i], co.0[i])
        } else {
            (co.0[i], s.0[i])
        };
        sin.0[i] = f64::from_bits(a.to_bits() ^ ((q & 2) << 62));
        cos.0[i] = f64::from_bits(b.to_bits() ^ (((q + 1) & 2) << 62));
    }
    (sin, cos)
}

/// [`sin_cos`] lane by lane: the path of [`sin_cos_lanes`] for rare arguments.
#[cold]
#[inline(never)]
fn scalar_lanes<const N: usize>(x: F64s<N>) -> (F64s<N>, F64s<N>) {
    let pairs: [(f64, f64); N] = std::array::from_fn(|i| sin_cos(x.0[i]));
    (F64s::from_fn(|i| pairs[i].0), F64s::from_fn(|i| pairs[i].1))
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

// ---- atan and atan2 -------------------------------------------------------------------------
//
// fdlibm's `s_atan.c` and `e_atan2.c` (Sun Microsystems 1993, freely redistributable): the
// argument reduced to `|t| <= 7/16` by one of four identities around 1/2, 1, 3/2 and infinity,
// `atan(a) = atan(c) + atan((a - c) / (1 + a c))`, then an odd minimax polynomial of degree 23
// in `t`, within 1 ulp. The polynomial is split in two in `t^4` (as fdlibm does) and each half
// evaluated by Estrin's scheme, so that its dependency chain is short (the path follower waits on
// `atan(e / Delta)` at every RK4 stage, and on an arc on `atan2` for the closest point).

/// `atan(c)` for the reduction points `c` = 1/2, 1, 3/2 and infinity, as a high part...
const ATAN_HI: [f64; 4] = [
    f64::from_bits(0x3FDDAC67_0561BB4F),
    f64::from_bits(0x3FE921FB_54442D18),
    f64::from_bits(0x3FEF730B_D281F69B),
    f64::from_bits(0x3FF921FB_54442D18),
];
/// ... and its low part.
const ATAN_LO: [f64; 4] = [
    f64::from_bits(0x3C7A2B7F_222F65E2),
    f64::from_bits(0x3C81A626_33145C07),
    f64::from_bits(0x3C700788_7AF0CBBD),
    f64::from_bits(0x3C91A626_33145C07),
];
const AT: [f64; 11] = [
    f64::from_bits(0x3FD55555_5555550D),
    f64::from_bits(0xBFC99999_9998EBC4),
    f64::from_bits(0x3FC24924_920083FF),
    f64::from_bits(0xBFBC71C6_FE231671),
    f64::from_bits(0x3FB745CD_C54C206E),
    f64::from_bits(0xBFB3B0F2_AF749A6D),
    f64::from_bits(0x3FB10D66_A0D03D51),
    f64::from_bits(0xBFADDE2D_52DEFD9A),
    f64::from_bits(0x3FA97B4B_24760DEB),
    f64::from_bits(0xBFA2B444_2C6A6C2F),
    f64::from_bits(0x3F90AD3A_E322DA11),
];
/// `pi - ATAN_HI[3] * 2`, the low part of `pi`.
const PI_LO: f64 = f64::from_bits(0x3CA1A626_33145C07);
/// Below this `atan x = x` in double precision.
const ATAN_TINY: f64 = 1.0 / 134_217_728.0; // 2^-27
/// At and beyond this `atan x` rounds to `pi/2`.
const ATAN_HUGE: f64 = f64::from_bits(0x44100000_00000000); // 2^66

/// `t - t^3 p(t^2)`, the kernel of [`atan`] for `|t| <= 7/16`: fdlibm's polynomial, its even and
/// odd halves in `w = t^4` by Estrin's scheme.
#[inline(always)]
fn atan_kernel(t: f64) -> f64 {
    let z = t * t;
    let w = z * z;
    let w2 = w * w;
    let w4 = w2 * w2;
    let s1 = z * ((AT[0] + w * AT[2]) + w2 * (AT[4] + w * AT[6]) + w4 * (AT[8] + w * AT[10]));
    let s2 = w * ((AT[1] + w * AT[3]) + w2 * (AT[5] + w * AT[7]) + w4 * AT[9]);
    t * (s1 + s2)
}

/// `atan x` in `[-pi/2, pi/2]`, within 1 ulp (fdlibm's algorithm; NaN gives NaN).
#[inline(always)]
pub fn atan(x: f64) -> f64 {
    let a = x.abs();
    if a < 0.4375 {
        if a < ATAN_TINY {
            return x;
        }
        return x - atan_kernel(x);
    }
    if a >= ATAN_HUGE || a.is_nan() {
        return atan_rare(x);
    }
    let (id, t) = if a < 1.1875 {
        if a < 0.6875 {
            (0, (2.0 * a - 1.0) / (2.0 + a))
        } else {
            (1, (a - 1.0) / (a + 1.0))
        }
    } else if a < 2.4375 {
        (2, (a - 1.5) / (1.0 + 1.5 * a))
    } else {
        (3, -1.0 / a)
    };
    let z = ATAN_HI[id] - ((atan_kernel(t) - ATAN_LO[id]) - t);
    z.copysign(x)
}

/// [`atan`] of NaN and of `|x| >= 2^66`.
#[cold]
#[inline(never)]
fn atan_rare(x: f64) -> f64 {
    if x.is_nan() {
        x
    } else {
        (ATAN_HI[3] + ATAN_LO[3]).copysign(x)
    }
}

/// `atan2(y, x)`, the angle of the point `(x, y)` in `(-pi, pi]`, within 2 ulp (fdlibm's
/// algorithm: `atan(|y / x|)` placed in the quadrant of `(x, y)`). Zeros, infinities and NaN go
/// to the standard library's `atan2` (IEEE 754's special cases), as do `x = 1`'s.
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    // One test for the ordinary case: both finite and nonzero.
    let ordinary = ax > 0.0 && ay > 0.0 && ax < f64::INFINITY && ay < f64::INFINITY;
    if !ordinary {
        return atan2_rare(y, x);
    }
    let k = exponent(y) - exponent(x);
    if k > 60 {
        // |y / x| > 2^60: the angle is pi/2 to the last bit.
        return (ATAN_HI[3] + 0.5 * PI_LO).copysign(y);
    }
    // |y| << |x| with x < 0: pi - tiny, below.
    let z = if x < 0.0 && k < -60 {
        0.0
    } else {
        atan(ay / ax)
    };
    match (x < 0.0, y < 0.0) {
        (false, false) => z,
        (false, true) => -z,
        (true, false) => std::f64::consts::PI - (z - PI_LO),
        (true, true) => (z - PI_LO) - std::f64::consts::PI,
    }
}

/// [`atan2`] of zeros, infinities and NaN: the standard library's.
#[cold]
#[inline(never)]
fn atan2_rare(y: f64, x: f64) -> f64 {
    y.atan2(x)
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

    /// The lanes give the scalar bits in every lane, whatever the other lanes hold: dense
    /// headings, every quadrant, the doubles next to multiples of pi/2 (the second round),
    /// rare arguments (tiny, huge, NaN, infinite) mixed in with usual ones.
    #[test]
    fn lanes_are_the_scalar_sin_cos_bit_for_bit() {
        let mut rng = Rng::new(11);
        let mut xs: Vec<f64> = (-40_000..40_000).map(|i| f64::from(i) * 3.1e-4).collect();
        for k in [1.0, 2.0, 3.0, -1.0, 7.0, 1e4] {
            let m = k * FRAC_PI_2;
            xs.extend([m, m.next_up(), m.next_down(), m + 1e-12, m - 3e-9]);
        }
        xs.extend([
            0.0,
            -0.0,
            1e-300,
            -1e-9,
            1e6,
            -9e5,
            f64::NAN,
            f64::INFINITY,
            1e300,
        ]);
        xs.extend((0..20_000).map(|_| (rng.uniform() - 0.5) * 40.0));
        let check = |lanes: [f64; 4]| {
            let (s, c) = sin_cos_lanes(F64s(lanes));
            for (i, &x) in lanes.iter().enumerate() {
                let (s0, c0) = sin_cos(x);
                assert_eq!(s.0[i].to_bits(), s0.to_bits(), "sin {x:e} in {lanes:?}");
                assert_eq!(c.0[i].to_bits(), c0.to_bits(), "cos {x:e} in {lanes:?}");
            }
        };
        for w in xs.windows(4) {
            check([w[0], w[1], w[2], w[3]]);
        }
        let (s, c) = sin_cos_lanes(F64s([0.3, -2.0]));
        assert_eq!((s.0[1], c.0[1]), sin_cos(-2.0));
        assert_eq!((s.0[0], c.0[0]), sin_cos(0.3));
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
    /// Largest ulp distance of `f` from `g` over `xs`, and where.
    fn worst_of(
        xs: impl Iterator<Item = f64>,
        f: impl Fn(f64) -> f64,
        g: impl Fn(f64) -> f64,
    ) -> (u64, f64) {
        let (mut w, mut at) = (0, 0.0);
        for x in xs {
            let u = ulps(f(x), g(x));
            if u > w {
                (w, at) = (u, x);
            }
        }
        (w, at)
    }

    #[test]
    fn atan_within_one_ulp_of_libm_on_a_dense_grid_and_across_its_breakpoints() {
        // Every 1e-5 over [-20, 20] (the e / Delta a path follower sees), and the doubles next to
        // the reduction's breakpoints 7/16, 11/16, 19/16, 39/16 and 2^-27.
        let grid = (-2_000_000..=2_000_000).map(|i| i as f64 * 1e-5);
        let edges = [0.4375, 0.6875, 1.1875, 2.4375, ATAN_TINY]
            .into_iter()
            .flat_map(|c: f64| {
                let (mut lo, mut hi) = (c, c);
                let mut v = vec![c, -c];
                for _ in 0..64 {
                    lo = lo.next_down();
                    hi = hi.next_up();
                    v.extend([lo, hi, -lo, -hi]);
                }
                v
            });
        let (w, x) = worst_of(grid.chain(edges), atan, f64::atan);
        assert!(w <= 1, "atan {w} ulp at x = {x}");
    }

    #[test]
    fn atan_within_one_ulp_of_libm_on_random_arguments_of_every_scale() {
        let mut rng = Rng::new(13);
        let xs = (0..2_000_000).map(move |_| {
            let scale = 10f64.powf(rng.uniform() * 44.0 - 22.0); // 1e-22 .. 1e22
            (2.0 * rng.uniform() - 1.0) * scale
        });
        let (w, x) = worst_of(xs, atan, f64::atan);
        assert!(w <= 1, "atan {w} ulp at x = {x}");
    }

    #[test]
    fn atan_special_values() {
        assert_eq!(atan(0.0).to_bits(), 0f64.to_bits());
        assert_eq!(atan(-0.0).to_bits(), (-0f64).to_bits());
        assert_eq!(atan(1e-300), 1e-300);
        assert_eq!(atan(1.0), std::f64::consts::FRAC_PI_4);
        assert_eq!(atan(f64::INFINITY), FRAC_PI_2);
        assert_eq!(atan(f64::NEG_INFINITY), -FRAC_PI_2);
        assert_eq!(atan(ATAN_HUGE), FRAC_PI_2);
        assert_eq!(atan(-1e300), -FRAC_PI_2);
        assert!(atan(f64::NAN).is_nan());
    }

    #[test]
    fn atan2_within_two_ulp_of_libm_in_every_quadrant_and_scale() {
        let mut rng = Rng::new(17);
        let (mut w, mut at) = (0, (0.0, 0.0));
        for _ in 0..2_000_000 {
            let mut pick = || {
                let scale = 10f64.powf(rng.uniform() * 40.0 - 20.0); // 1e-20 .. 1e20
                (2.0 * rng.uniform() - 1.0) * scale
            };
            let (y, x) = (pick(), pick());
            let u = ulps(atan2(y, x), y.atan2(x));
            if u > w {
                (w, at) = (u, (y, x));
            }
        }
        assert!(w <= 2, "atan2 {w} ulp at (y, x) = {at:?}");
        // The unit circle, every 1e-5 rad: the closest-point angles of an arc.
        let (mut w, mut at) = (0, 0.0);
        for i in -314_160..=314_160 {
            let a = i as f64 * 1e-5;
            let (s, c) = a.sin_cos();
            let u = ulps(atan2(s, c), s.atan2(c));
            if u > w {
                (w, at) = (u, a);
            }
        }
        assert!(w <= 2, "atan2 {w} ulp on the unit circle at angle {at}");
    }

    #[test]
    fn atan2_special_values_are_the_standard_librarys() {
        let vals = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            1e-310,
            -1e-310,
            1e300,
            -1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for y in vals {
            for x in vals {
                let (a, b) = (atan2(y, x), y.atan2(x));
                assert!(
                    a.to_bits() == b.to_bits() || ulps(a, b) <= 2 || (a.is_nan() && b.is_nan()),
                    "atan2({y}, {x}) = {a}, std {b}"
                );
            }
        }
        // The axes exactly, and the far ends of the exponent-difference shortcuts.
        assert_eq!(atan2(1.0, 0.0), FRAC_PI_2);
        assert_eq!(atan2(0.0, -1.0), PI);
        assert_eq!(atan2(-0.0, -1.0), -PI);
        assert_eq!(atan2(1e200, 1e-200), FRAC_PI_2);
        assert_eq!(atan2(-1e200, -1e-200), -FRAC_PI_2);
        assert_eq!(atan2(1e-200, -1e200), PI);
        assert_eq!(atan2(-1e-200, -1e200), -PI);
        assert_eq!(atan2(1e-200, 1e200), 1e-200f64.atan2(1e200));
    }
}
