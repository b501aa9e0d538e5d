//! Fast sine/cosine and arctangent kernels for the kinematics hot paths.
//!
//! The forward kinematics needs six sine/cosine pairs and the inverse
//! kinematics twenty arctangents plus up to eight verifying forward
//! kinematics per pose; the platform's `libm` spends about 10 ns on each
//! call, which alone would exceed the inverse kinematics' time budget. These
//! kernels are branch-light and accurate to a few units in the last place
//! (the test `kernels_match_std` bounds them against `std` over millions of
//! arguments); the kinematics' accuracy target, 1e-10, is five orders of
//! magnitude coarser.
//!
//! Arguments outside the fast path's range (|x| > (2²⁰ − 2)·π/8 for `sin_cos`,
//! non-finite values for both) are handed to `std`, so the functions are
//! total and agree with `std` on special values — signed zeros included for
//! `atan2`, where they pick the branch; `sin_cos` returns +0 for ±0.

use std::f64::consts::{FRAC_1_SQRT_2, FRAC_PI_2, FRAC_PI_4, FRAC_PI_8, PI};

/// π/2 split in three parts for Cody–Waite argument reduction: `HI` keeps
/// the top 33 significant bits, so `n·HI` is exact for |n| < 2²⁰; `MID` is
/// the rest of the f64 nearest to π/2 (20 bits, so `n·MID` is exact too);
/// `LO` is π/2 − `FRAC_PI_2` rounded (the classic 6.123e-17).
const PIO2_HI: f64 = f64::from_bits(FRAC_PI_2.to_bits() & !((1u64 << 20) - 1));
const PIO2_MID: f64 = FRAC_PI_2 - PIO2_HI;
const PIO2_LO: f64 = 6.123_233_995_736_766e-17;
/// The same split of π/8 (a quarter of each part: exact).
const PIO8_HI: f64 = PIO2_HI * 0.25;
const PIO8_MID: f64 = PIO2_MID * 0.25;
const PIO8_LO: f64 = PIO2_LO * 0.25;
/// π − `PI` rounded.
const PI_LO: f64 = 1.224_646_799_147_353_2e-16;
/// The largest |n| (multiples of π/8) of the fast reduction path.
const MAX_EIGHTH: f64 = 1_048_575.0;

/// sin(jπ/8) for j = 0…15, correctly rounded (computed to 60 digits; the
/// test `sine_table` checks them against `std` and each other); cos(jπ/8)
/// is entry (j + 4) mod 16.
const SIN_EIGHTHS: [f64; 16] = [
    0.0,
    0.382_683_432_365_089_8,
    FRAC_1_SQRT_2,
    0.923_879_532_511_286_7,
    1.0,
    0.923_879_532_511_286_7,
    FRAC_1_SQRT_2,
    0.382_683_432_365_089_8,
    0.0,
    -0.382_683_432_365_089_8,
    -FRAC_1_SQRT_2,
    -0.923_879_532_511_286_7,
    -1.0,
    -0.923_879_532_511_286_7,
    -FRAC_1_SQRT_2,
    -0.382_683_432_365_089_8,
];

// Taylor coefficients (−1)ᵏ/(2k+1)! and (−1)ᵏ/(2k)!; on |h| ≤ π/16 the
// truncation errors are below 1.1e-19 (sin) and 7e-18 (cos).
const S3: f64 = -1.0 / 6.0;
const S5: f64 = 1.0 / 120.0;
const S7: f64 = -1.0 / 5040.0;
const S9: f64 = 1.0 / 362_880.0;
const S11: f64 = -1.0 / 39_916_800.0;
const C4: f64 = 1.0 / 24.0;
const C6: f64 = -1.0 / 720.0;
const C8: f64 = 1.0 / 40_320.0;
const C10: f64 = -1.0 / 3_628_800.0;

/// `floor(x)` for |x| < 2⁶², without a `libm` call (the baseline x86-64
/// target has no rounding instruction, so `f64::floor` is a function call).
/// Callers guarantee the range; NaN maps to 0.
#[inline]
pub fn floor_small(x: f64) -> f64 {
    // The cast truncates toward zero.
    let t = x as i64 as f64;
    if t > x { t - 1.0 } else { t }
}

/// `ceil(x)` for |x| < 2⁶² (see [`floor_small`]).
#[inline]
pub fn ceil_small(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t < x { t + 1.0 } else { t }
}

/// Nearest integer (halves rounded up) for |x| < 2⁶² (see [`floor_small`]).
#[inline]
pub fn round_small(x: f64) -> f64 {
    floor_small(x + 0.5)
}

/// 1.5·2⁵²: adding it rounds a double of magnitude below 2⁵¹ to an integer
/// (round-to-nearest-even) and leaves that integer, offset by 2⁵¹, in the
/// low mantissa bits.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

/// The reduced argument h = x − n·π/8 ∈ [−π/16, π/16] and n mod 16 (|x|
/// within range).
#[inline(always)]
fn reduce(x: f64) -> (f64, usize) {
    let t = x * (8.0 / PI) + ROUNDER;
    let n = t - ROUNDER;
    let h = ((x - n * PIO8_HI) - n * PIO8_MID) - n * PIO8_LO;
    // The mantissa holds 2⁵¹ + n, which is n modulo 16 in its low bits.
    (h, (t.to_bits() & 15) as usize)
}

/// sin and cos of h by short Taylor polynomials (Estrin's scheme), rotated
/// by jπ/8 from the table: no quadrant fix-up, and no cancellation near the
/// zeros of sin and cos (there the table entry is 0 and ±1, and the result
/// is ±sin h or ±cos h itself).
#[inline(always)]
fn kernel(h: f64, j: usize) -> (f64, f64) {
    let z = h * h;
    let z2 = z * z;
    let ps = (S3 + S5 * z) + z2 * ((S7 + S9 * z) + z2 * S11);
    // cos h = 1 − z/2 + z²·pc.
    let pc = (C4 + C6 * z) + z2 * (C8 + C10 * z);
    let sin_h = h + h * z * ps;
    // cos h − 1, kept small so that the table value is added last.
    let cos_h_m1 = z * (-0.5 + z * pc);
    let (sj, cj) = (SIN_EIGHTHS[j], SIN_EIGHTHS[(j + 4) & 15]);
    (
        sj + (cj * sin_h + sj * cos_h_m1),
        cj + (cj * cos_h_m1 - sj * sin_h),
    )
}

/// Arguments up to this magnitude take the fast path (|n| < 2²⁰, so that
/// `n·PIO8_HI` and `n·PIO8_MID` are exact).
const FAST_LIMIT: f64 = (MAX_EIGHTH - 1.0) * FRAC_PI_8;

/// `(sin x, cos x)`.
///
/// Cody–Waite reduction to h ∈ [−π/16, π/16] around the nearest multiple
/// jπ/8, short Taylor polynomials of sin h and cos h (Estrin's scheme, short
/// dependency chains), and the rotation by the tabulated sin and cos of
/// jπ/8.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    // NaN fails the comparison and goes to std too.
    if x.abs() <= FAST_LIMIT {
        let (r, q) = reduce(x);
        kernel(r, q)
    } else {
        x.sin_cos()
    }
}

/// `sin_cos` of `N` arguments at once (see [`sin_cos6`]).
#[inline(always)]
pub fn sin_cos_batch<const N: usize>(x: &[f64; N]) -> ([f64; N], [f64; N]) {
    let mut s = [0.0; N];
    let mut c = [0.0; N];
    if x.iter().all(|v| v.abs() <= FAST_LIMIT) {
        for i in 0..N {
            let (r, q) = reduce(x[i]);
            (s[i], c[i]) = kernel(r, q);
        }
    } else {
        for i in 0..N {
            (s[i], c[i]) = sin_cos(x[i]);
        }
    }
    (s, c)
}

/// `sin_cos` of six arguments at once (one forward kinematics' worth).
#[inline(always)]
pub fn sin_cos6(x: &[f64; 6]) -> ([f64; 6], [f64; 6]) {
    sin_cos_batch(x)
}

/// atan(k/16) for k = 0…16, correctly rounded (computed to 60 digits;
/// the test `atan_table_matches_std` checks them against `std`), padded to
/// 32 entries so that a 5-bit index needs no bounds check (the padding is
/// never read: k ≤ 16).
const ATAN_SIXTEENTHS: [f64; 32] = [
    0.0,
    0.062_418_809_995_957_35,
    0.124_354_994_546_761_44,
    0.185_347_949_995_694_76,
    0.244_978_663_126_864_14,
    0.302_884_868_374_971_4,
    0.358_770_670_270_572_25,
    0.412_410_441_597_387_3,
    0.463_647_609_000_806_1,
    0.512_389_460_310_737_7,
    0.558_599_315_343_562_4,
    0.602_287_346_134_964_2,
    0.643_501_108_793_284_4,
    0.682_316_554_874_748_1,
    0.718_829_999_621_624_5,
    0.753_151_280_962_194_4,
    FRAC_PI_4,
    f64::NAN,
    f64::NAN,
    f64::NAN,
    f64::NAN,
    f64::NAN,
    f64::NAN,
    f64::NAN,
    f64::NAN,
    f64::NAN,
    f64::NAN,
    f64::NAN,
    f64::NAN,
    f64::NAN,
    f64::NAN,
    f64::NAN,
];

/// `atan2(y, x)`, the angle of the vector `(x, y)` in [−π, π].
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    if x.is_finite() && y.is_finite() {
        atan2_finite(y, x)
    } else {
        // Infinities and NaN keep std's conventions.
        y.atan2(x)
    }
}

/// `atan2` of several vectors at once: one straight loop of independent
/// evaluations, which the processor overlaps.
#[inline(always)]
pub fn atan2_batch<const N: usize>(y: &[f64; N], x: &[f64; N]) -> [f64; N] {
    let mut out = [0.0; N];
    // One sum tells whether every argument is finite (a NaN or an infinity
    // makes it non-finite; finite values this large cannot overflow it in
    // the kinematics, and if they did the scalar path is merely taken).
    let mut sum = 0.0;
    for i in 0..N {
        sum += x[i].abs() + y[i].abs();
    }
    if sum.is_finite() {
        for i in 0..N {
            out[i] = atan2_finite(y[i], x[i]);
        }
    } else {
        for i in 0..N {
            out[i] = atan2(y[i], x[i]);
        }
    }
    out
}

/// atan2 for finite `y` and `x`, zeros included, with std's signed-zero
/// answers (x = ±0 takes the steep branch and gives ±π/2, or ±0/±π when y
/// is zero too).
#[inline(always)]
fn atan2_finite(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    let steep = ay > ax;
    let n = if steep { ax } else { ay };
    let d = if steep { ay } else { ax };
    // d = 0 only when both are zero: then t = 0 and the quadrant fix-up
    // below turns it into ±0 or ±π by the signs, as std does.
    let t = if d > 0.0 { n / d } else { 0.0 };
    atan2_tail(t, steep, x, y)
}

/// atan(t) for t = n/d ∈ [0, 1], then the octant and quadrant fix-ups.
#[inline(always)]
fn atan2_tail(t: f64, steep: bool, x: f64, y: f64) -> f64 {
    // t = n/d ∈ [0, 1]: atan(t) = atan(c) + atan(u), u = (t − c)/(1 + t·c),
    // with c = k/16 the sixteenth nearest to t, so that |u| ≤ 1/32 and five
    // odd Taylor terms leave a truncation error below 2.5e-18 (relative to
    // the result, below 8e-17 even for k = 0, where the result is ≈ t). The
    // two divisions are serial within one call, but the batched callers
    // have many independent calls in flight.
    // 16t rounded to an integer k ∈ 0..=16 (ties to even) by the ROUNDER
    // trick: k is in the low mantissa bits, and the mask keeps the table
    // index in bounds without a check.
    let rounded = t * 16.0 + ROUNDER;
    let k = (rounded.to_bits() & 31) as usize;
    let c = (rounded - ROUNDER) * 0.0625;
    let u = (t - c) / (1.0 + t * c);
    let z = u * u;
    let z2 = z * z;
    let p = (1.0 / 3.0 - z * (1.0 / 5.0)) + z2 * (1.0 / 7.0 - z * (1.0 / 9.0));
    let a = ATAN_SIXTEENTHS[k] + (u - u * z * p);
    let a = if steep {
        (PIO2_HI - a) + PIO2_MID + PIO2_LO
    } else {
        a
    };
    // x = −0 belongs to the left half-plane only when y is zero too (not
    // steep): atan2(±0, −0) = ±π, but atan2(y, −0) = ±π/2.
    let a = if x < 0.0 || (x.is_sign_negative() && !steep) {
        (PI - a) + PI_LO
    } else {
        a
    };
    // a ≥ 0 here: give it the sign of y (−0.0 included, as std does).
    f64::from_bits(a.to_bits() | (y.to_bits() & (1u64 << 63)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic xorshift generator.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn ulps(a: f64, b: f64) -> f64 {
        // Error in units of the last place of the larger magnitude, with a
        // floor at the subnormal-free ulp of 1e-300 for values near zero.
        let scale = a.abs().max(b.abs()).max(1e-300);
        let ulp = f64::from_bits(scale.to_bits() + 1) - scale;
        (a - b).abs() / ulp
    }

    #[test]
    fn small_rounding_matches_std() {
        let mut rng = Rng(42);
        for i in 0..200_000 {
            let x = match i % 3 {
                0 => (rng.next() - 0.5) * 40.0,
                1 => ((rng.next() - 0.5) * 40.0).round() + [0.0, 0.5, -0.5, 1e-12, -1e-12][i % 5],
                _ => (rng.next() - 0.5) * 1e15,
            };
            assert_eq!(floor_small(x), x.floor(), "floor {x}");
            assert_eq!(ceil_small(x), x.ceil(), "ceil {x}");
            assert_eq!(round_small(x), (x + 0.5).floor(), "round {x}");
        }
        assert_eq!(floor_small(-0.5), -1.0);
        assert_eq!(ceil_small(-0.5), 0.0);
        assert_eq!(round_small(2.5), 3.0);
    }

    #[test]
    fn reduction_constants() {
        assert_eq!(PIO2_HI + PIO2_MID, FRAC_PI_2);
        assert_eq!(PIO2_HI.to_bits() & ((1u64 << 20) - 1), 0);
        assert_eq!(PIO2_LO, FRAC_PI_2.cos());
        assert_eq!(PI_LO, PI.sin());
    }

    #[test]
    fn sine_table() {
        assert_eq!(PIO8_HI + PIO8_MID, FRAC_PI_8);
        for (j, &v) in SIN_EIGHTHS.iter().enumerate() {
            let x = j as f64 * FRAC_PI_8;
            if j % 4 == 0 {
                // Exact zeros and ones at the multiples of π/2.
                assert_eq!(v, [0.0, 1.0, 0.0, -1.0][j / 4], "sin({j}π/8)");
            } else {
                // jπ/8 is not a double: std's sine of the rounded argument
                // differs from the true sine by up to |cos|·ulp(x)/2.
                assert!((v - x.sin()).abs() <= x * f64::EPSILON, "sin({j}π/8) = {v}");
            }
            // Every entry is ± one of three values, as symmetry demands.
            assert_eq!(v.abs(), SIN_EIGHTHS[[0, 1, 2, 3, 4, 3, 2, 1][j % 8]].abs());
        }
        assert_eq!(
            SIN_EIGHTHS[1] * SIN_EIGHTHS[1] + SIN_EIGHTHS[3] * SIN_EIGHTHS[3],
            1.0
        );
        assert!(((2.0 - std::f64::consts::SQRT_2).sqrt() / 2.0 - SIN_EIGHTHS[1]).abs() <= 6e-17);
        // (Zeros come out as +0 whatever the argument's sign; std keeps the
        // sign of −0. Nothing here depends on it.)
        assert_eq!(sin_cos(-0.0), (0.0, 1.0));
    }

    #[test]
    fn atan_table_matches_std() {
        for (k, &v) in ATAN_SIXTEENTHS.iter().enumerate().take(17) {
            assert_eq!(v, (k as f64 / 16.0).atan(), "atan({k}/16)");
        }
    }

    #[test]
    fn kernels_match_std() {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        let (mut worst_sin, mut worst_cos, mut worst_atan) = (0.0f64, 0.0f64, 0.0f64);
        let (mut abs_sc, mut abs_atan) = (0.0f64, 0.0f64);
        let mut checked = 0usize;
        for i in 0..1_000_000 {
            // Angles over ±8π, plus points crowded at multiples of π/4.
            let x = match i % 4 {
                0 => (rng.next() - 0.5) * 16.0 * PI,
                1 => ((rng.next() * 64.0).round() - 32.0) * FRAC_PI_8 + (rng.next() - 0.5) * 1e-6,
                2 => (rng.next() - 0.5) * 1e-3,
                _ => (rng.next() - 0.5) * 2e5,
            };
            let (s, c) = sin_cos(x);
            let (rs, rc) = x.sin_cos();
            worst_sin = worst_sin.max(ulps(s, rs));
            worst_cos = worst_cos.max(ulps(c, rc));
            abs_sc = abs_sc.max((s - rs).abs()).max((c - rc).abs());
            let (y, xx) = match i % 3 {
                0 => ((rng.next() - 0.5) * 4.0, (rng.next() - 0.5) * 4.0),
                1 => ((rng.next() - 0.5) * 1e-9, (rng.next() - 0.5) * 2.0),
                _ => ((rng.next() - 0.5) * 2.0, (rng.next() - 0.5) * 1e-12),
            };
            let a = atan2(y, xx);
            let ra = y.atan2(xx);
            worst_atan = worst_atan.max(ulps(a, ra));
            abs_atan = abs_atan.max((a - ra).abs());
            checked += 1;
        }
        assert_eq!(checked, 1_000_000, "nothing was tested");
        // Absolute errors matter for the kinematics; ulps near zero crossings
        // of sin/cos are not meaningful, so both are bounded.
        assert!(abs_sc <= 4.5e-16, "sin/cos abs error {abs_sc:e}");
        assert!(abs_atan <= 4.5e-16, "atan2 abs error {abs_atan:e}");
        assert!(worst_atan <= 2.0, "atan2 error {worst_atan} ulp");
        // sin and cos near their zeros: the reduced argument is exact to
        // ~1e-32, so relative errors stay small there too.
        assert!(
            worst_sin <= 2.0 && worst_cos <= 2.0,
            "sin {worst_sin} ulp, cos {worst_cos} ulp"
        );
    }

    #[test]
    fn batches_match_scalars() {
        let mut rng = Rng(77);
        for _ in 0..10_000 {
            let y: [f64; 5] = std::array::from_fn(|_| (rng.next() - 0.5) * 3.0);
            let x: [f64; 5] = std::array::from_fn(|_| (rng.next() - 0.5) * 3.0);
            let a = atan2_batch(&y, &x);
            for i in 0..5 {
                assert_eq!(a[i], atan2(y[i], x[i]));
            }
            let q: [f64; 6] = std::array::from_fn(|_| (rng.next() - 0.5) * 20.0);
            let (s, c) = sin_cos6(&q);
            for i in 0..6 {
                assert_eq!((s[i], c[i]), sin_cos(q[i]));
            }
        }
        // Zeros stay on the fast path and keep std's signed-zero answers.
        let ys = [1.0, 0.0, -0.0, 0.0, -0.0, -1.0, 0.0, -0.0, 2.0];
        let xs = [0.0, -1.0, -0.0, 0.0, 0.0, -0.0, 3.0, -5.0, -0.0];
        let a = atan2_batch(&ys, &xs);
        for i in 0..ys.len() {
            assert_eq!(
                a[i].to_bits(),
                ys[i].atan2(xs[i]).to_bits(),
                "atan2({}, {})",
                ys[i],
                xs[i]
            );
        }
        // Special values route the whole batch through the scalar path.
        let a = atan2_batch(&[1.0, 0.0, f64::NAN], &[0.0, -1.0, 1.0]);
        assert_eq!(a[0], std::f64::consts::FRAC_PI_2);
        assert_eq!(a[1], PI);
        assert!(a[2].is_nan());
        let (s, _) = sin_cos6(&[0.0, 1.0, 2.0, 3.0, 4.0, f64::INFINITY]);
        assert!(s[5].is_nan());
        assert_eq!(s[1], 1f64.sin());
    }

    #[test]
    fn special_values_follow_std() {
        for &(y, x) in &[
            (0.0, 0.0),
            (-0.0, 0.0),
            (0.0, -0.0),
            (-0.0, -0.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (-1.0, -0.0),
            (f64::INFINITY, 1.0),
            (1.0, f64::NEG_INFINITY),
        ] {
            assert_eq!(
                atan2(y, x).to_bits(),
                y.atan2(x).to_bits(),
                "atan2({y}, {x})"
            );
        }
        assert!(atan2(f64::NAN, 1.0).is_nan());
        assert!(sin_cos(f64::NAN).0.is_nan());
        assert!(sin_cos(f64::INFINITY).1.is_nan());
        assert_eq!(sin_cos(1e300), 1e300f64.sin_cos());
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(atan2(1.0, 1.0), FRAC_PI_4);
        assert_eq!(atan2(1.0, -1.0), 3.0 * FRAC_PI_4);
        assert_eq!(atan2(0.0, -1.0), PI);
        assert_eq!(atan2(1.0, 0.0), FRAC_PI_2);
    }
}
