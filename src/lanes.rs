//! The scalar type the physics is written over: [`Real`], implemented by `f64` (the reference,
//! libm's transcendentals, a select is an `if`) and by [`F64x4`], four f64 lanes whose element-wise
//! loops LLVM vectorises (two SSE2 registers in a default x86-64 build, one AVX2 register where
//! the caller dispatches to AVX2, `solve::advance_lanes`).
//!
//! The lanes' `exp` and `sin_cos` are not libm's: Cody-Waite range reduction and the polynomials
//! of fdlibm (Sun Microsystems, 1993; the same as musl's and FreeBSD's `e_exp.c`, `k_sin.c`,
//! `k_cos.c`), evaluated branch-free, within about 1 ulp of libm (`tests` below: max relative
//! error ≤ 4e-16 over wide ranges). Rust never contracts `a * b + c` into an FMA, so every lane
//! operation rounds the same on SSE2, AVX2 and AVX-512: a lane's result is the same bits on every
//! x86-64 and depends on that lane's inputs only, never on its neighbours.

// Index loops over the lanes are what LLVM vectorises; fdlibm's constants are kept with the digits
// it prints them with.
#![allow(clippy::needless_range_loop, clippy::excessive_precision)]

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// Number of f64 lanes of [`F64x4`].
pub const LANES: usize = 4;

/// A lane mask: the result of a comparison.
pub trait Mask: Copy {
    /// Every lane set.
    fn all(self) -> bool;
    /// Some lane set.
    fn any(self) -> bool;
    fn and(self, o: Self) -> Self;
    fn or(self, o: Self) -> Self;
}

/// Values that a mask selects between lane by lane.
pub trait Select<M>: Sized {
    /// `a` where `m` is set, `b` elsewhere.
    fn select(m: M, a: Self, b: Self) -> Self;
}

/// `a()` where `m` is set and `b()` elsewhere: for f64 an `if`, which evaluates one branch only;
/// for lanes both branches are evaluated only when the mask is mixed. Each closure is called
/// from one place, so that the optimiser inlines it.
#[inline(always)]
pub fn if_else<M: Mask, R: Select<M>>(m: M, a: impl FnOnce() -> R, b: impl FnOnce() -> R) -> R {
    let (all, none) = (m.all(), !m.any());
    let va = if none { None } else { Some(a()) };
    let vb = if all { None } else { Some(b()) };
    match (va, vb) {
        (Some(x), Some(y)) => R::select(m, x, y),
        (Some(x), None) => x,
        (None, Some(y)) => y,
        (None, None) => unreachable!("a mask is all set or not all set"),
    }
}

/// The arithmetic the physics uses: +, −, ×, ÷, negation, sqrt, exp, sin, cos, comparisons to
/// masks and [`Select`].
pub trait Real:
    Copy
    + Debug
    + PartialEq
    + Default
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + Select<Self::Mask>
{
    type Mask: Mask;
    /// x in every lane.
    fn splat(x: f64) -> Self;
    fn sqrt(self) -> Self;
    fn exp(self) -> Self;
    fn sin(self) -> Self;
    fn sin_cos(self) -> (Self, Self);
    fn le(self, o: Self) -> Self::Mask;
    fn lt(self, o: Self) -> Self::Mask;
    fn gt(self, o: Self) -> Self::Mask;
    fn ge(self, o: Self) -> Self::Mask;
}

impl Mask for bool {
    #[inline(always)]
    fn all(self) -> bool {
        self
    }
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
    #[inline(always)]
    fn and(self, o: bool) -> bool {
        self && o
    }
    #[inline(always)]
    fn or(self, o: bool) -> bool {
        self || o
    }
}

impl Select<bool> for f64 {
    #[inline(always)]
    fn select(m: bool, a: f64, b: f64) -> f64 {
        if m {
            a
        } else {
            b
        }
    }
}

impl<M: Copy, A: Select<M>, B: Select<M>> Select<M> for (A, B) {
    #[inline(always)]
    fn select(m: M, a: Self, b: Self) -> Self {
        (A::select(m, a.0, b.0), B::select(m, a.1, b.1))
    }
}

impl<M: Copy, A: Select<M>, B: Select<M>, C: Select<M>> Select<M> for (A, B, C) {
    #[inline(always)]
    fn select(m: M, a: Self, b: Self) -> Self {
        (
            A::select(m, a.0, b.0),
            B::select(m, a.1, b.1),
            C::select(m, a.2, b.2),
        )
    }
}

impl Real for f64 {
    type Mask = bool;
    #[inline(always)]
    fn splat(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn exp(self) -> f64 {
        f64::exp(self)
    }
    #[inline(always)]
    fn sin(self) -> f64 {
        f64::sin(self)
    }
    #[inline(always)]
    fn sin_cos(self) -> (f64, f64) {
        f64::sin_cos(self)
    }
    #[inline(always)]
    fn le(self, o: f64) -> bool {
        self <= o
    }
    #[inline(always)]
    fn lt(self, o: f64) -> bool {
        self < o
    }
    #[inline(always)]
    fn gt(self, o: f64) -> bool {
        self > o
    }
    #[inline(always)]
    fn ge(self, o: f64) -> bool {
        self >= o
    }
}

/// Four f64 lanes, element-wise.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(align(32))]
pub struct F64x4(pub [f64; LANES]);

/// The mask of [`F64x4`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct M4(pub [bool; LANES]);

impl Mask for M4 {
    #[inline(always)]
    fn all(self) -> bool {
        self.0[0] & self.0[1] & self.0[2] & self.0[3]
    }
    #[inline(always)]
    fn any(self) -> bool {
        self.0[0] | self.0[1] | self.0[2] | self.0[3]
    }
    #[inline(always)]
    fn and(self, o: M4) -> M4 {
        M4(std::array::from_fn(|i| self.0[i] & o.0[i]))
    }
    #[inline(always)]
    fn or(self, o: M4) -> M4 {
        M4(std::array::from_fn(|i| self.0[i] | o.0[i]))
    }
}

impl F64x4 {
    /// Lane i.
    #[inline(always)]
    pub fn lane(self, i: usize) -> f64 {
        self.0[i]
    }

    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> F64x4 {
        let mut o = [0.0; LANES];
        for i in 0..LANES {
            o[i] = f(self.0[i]);
        }
        F64x4(o)
    }

    #[inline(always)]
    fn cmp(self, o: F64x4, f: impl Fn(f64, f64) -> bool) -> M4 {
        let mut m = [false; LANES];
        for i in 0..LANES {
            m[i] = f(self.0[i], o.0[i]);
        }
        M4(m)
    }
}

impl Select<M4> for F64x4 {
    #[inline(always)]
    fn select(m: M4, a: F64x4, b: F64x4) -> F64x4 {
        let mut o = [0.0; LANES];
        for i in 0..LANES {
            o[i] = if m.0[i] { a.0[i] } else { b.0[i] };
        }
        F64x4(o)
    }
}

macro_rules! lane_op {
    ($t:ident, $f:ident, $ta:ident, $fa:ident, $o:tt) => {
        impl $t for F64x4 {
            type Output = F64x4;
            #[inline(always)]
            fn $f(self, r: F64x4) -> F64x4 {
                let mut o = [0.0; LANES];
                for i in 0..LANES {
                    o[i] = self.0[i] $o r.0[i];
                }
                F64x4(o)
            }
        }
        impl $ta for F64x4 {
            #[inline(always)]
            fn $fa(&mut self, r: F64x4) {
                *self = *self $o r;
            }
        }
    };
}
lane_op!(Add, add, AddAssign, add_assign, +);
lane_op!(Sub, sub, SubAssign, sub_assign, -);
lane_op!(Mul, mul, MulAssign, mul_assign, *);
lane_op!(Div, div, DivAssign, div_assign, /);

impl Neg for F64x4 {
    type Output = F64x4;
    #[inline(always)]
    fn neg(self) -> F64x4 {
        self.map(|x| -x)
    }
}

/// Beyond this |x| the lanes' `sin_cos` calls libm for that lane (the three-part Cody-Waite
/// reduction is exact for |x| / (π/2) below 2^20).
const TRIG_REDUCTION_MAX: f64 = 1e5;

impl Real for F64x4 {
    type Mask = M4;
    #[inline(always)]
    fn splat(x: f64) -> F64x4 {
        F64x4([x; LANES])
    }
    #[inline(always)]
    fn sqrt(self) -> F64x4 {
        self.map(f64::sqrt)
    }
    #[inline(always)]
    fn exp(self) -> F64x4 {
        exp_lanes(self)
    }
    #[inline(always)]
    fn sin(self) -> F64x4 {
        self.sin_cos().0
    }
    #[inline(always)]
    fn sin_cos(self) -> (F64x4, F64x4) {
        let (F64x4(mut s), F64x4(mut c)) = sin_cos_lanes(self);
        // Large or non-finite arguments, lane by lane: libm's (each lane its own, so a lane's
        // result still depends on that lane only).
        let far = self.cmp(F64x4::splat(0.0), |x, _| {
            x.is_nan() || x.abs() > TRIG_REDUCTION_MAX
        });
        if far.any() {
            for i in 0..LANES {
                if far.0[i] {
                    (s[i], c[i]) = self.0[i].sin_cos();
                }
            }
        }
        (F64x4(s), F64x4(c))
    }
    #[inline(always)]
    fn le(self, o: F64x4) -> M4 {
        self.cmp(o, |a, b| a <= b)
    }
    #[inline(always)]
    fn lt(self, o: F64x4) -> M4 {
        self.cmp(o, |a, b| a < b)
    }
    #[inline(always)]
    fn gt(self, o: F64x4) -> M4 {
        self.cmp(o, |a, b| a > b)
    }
    #[inline(always)]
    fn ge(self, o: F64x4) -> M4 {
        self.cmp(o, |a, b| a >= b)
    }
}

/// 1.5 · 2^52: (t + MAGIC) − MAGIC rounds t to the nearest integer (ties to even) for
/// |t| < 2^51, and the low bits of t + MAGIC hold that integer.
const MAGIC: f64 = 6_755_399_441_055_744.0;

/// Each lane's bits, operated on and made f64 again.
#[inline(always)]
fn bits(x: F64x4, f: impl Fn(u64) -> u64) -> F64x4 {
    x.map(|v| f64::from_bits(f(v.to_bits())))
}

/// 2^k for integer-valued lanes k in [−1022, 1023], from the exponent bits.
#[inline(always)]
fn pow2(k: F64x4) -> F64x4 {
    let m = MAGIC.to_bits();
    bits(k + F64x4::splat(MAGIC), |b| {
        b.wrapping_sub(m).wrapping_add(1023) << 52
    })
}

/// `a` where x > t, else `b` (lane by lane).
#[inline(always)]
fn above(x: F64x4, t: f64, a: F64x4, b: F64x4) -> F64x4 {
    F64x4::select(x.gt(F64x4::splat(t)), a, b)
}

/// exp(x), branch-free, each operation on all four lanes: fdlibm's `e_exp.c` (k = round(x / ln 2),
/// r = x − k ln 2 in two parts, exp(r) = 1 + 2r / (2 − R(r²)) with fdlibm's Remez polynomial R),
/// scaled by 2^k as two factors so that subnormal results are reached.
#[inline(always)]
fn exp_lanes(x: F64x4) -> F64x4 {
    const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;
    const INV_LN2: f64 = std::f64::consts::LOG2_E;
    const P: [f64; 5] = [
        1.666_666_666_666_660_190_37e-1,
        -2.777_777_777_701_559_338_42e-3,
        6.613_756_321_437_934_361_17e-5,
        -1.653_390_220_546_525_153_90e-6,
        4.138_136_797_057_238_460_39e-8,
    ];
    const OVER: f64 = 7.097_827_128_933_840e2;
    const UNDER: f64 = -7.451_332_191_019_412e2;
    let c = F64x4::splat;
    // NaN passes the clamps (comparisons false) and stays NaN.
    let low = F64x4::select(x.lt(c(-745.0)), c(-745.0), x);
    let xc = above(x, 709.78, c(709.78), low);
    let k = (xc * c(INV_LN2) + c(MAGIC)) - c(MAGIC);
    let hi = xc - k * c(LN2_HI);
    let lo = k * c(LN2_LO);
    let r = hi - lo;
    let t = r * r;
    let p = c(P[0]) + t * (c(P[1]) + t * (c(P[2]) + t * (c(P[3]) + t * c(P[4]))));
    let cc = r - t * p;
    let y = c(1.0) - ((lo - (r * cc) / (c(2.0) - cc)) - hi);
    let k1 = (k * c(0.5) + c(MAGIC)) - c(MAGIC);
    let e = y * pow2(k1) * pow2(k - k1);
    let e = F64x4::select(x.lt(c(UNDER)), c(0.0), e);
    above(x, OVER, c(f64::INFINITY), e)
}

/// (sin x, cos x) for |x| ≤ [`TRIG_REDUCTION_MAX`], branch-free, each operation on all four
/// lanes: n = round(x / (π/2)), r = x − n π/2 in three parts (fdlibm's `pio2_1`, `pio2_2`,
/// `pio2_2t`), fdlibm's kernels `k_sin.c` and `k_cos.c` on r, and the quadrant n mod 4.
#[inline(always)]
fn sin_cos_lanes(x: F64x4) -> (F64x4, F64x4) {
    const PIO2_1: f64 = 1.570_796_326_734_125_614_17;
    const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
    const PIO2_2T: f64 = 2.022_266_248_795_950_631_54e-21;
    const S: [f64; 6] = [
        -1.666_666_666_666_663_243_48e-1,
        8.333_333_333_322_489_461_24e-3,
        -1.984_126_982_985_794_931_34e-4,
        2.755_731_370_707_006_767_89e-6,
        -2.505_076_025_340_686_341_95e-8,
        1.589_690_995_211_550_102_21e-10,
    ];
    const C: [f64; 6] = [
        4.166_666_666_666_660_190_37e-2,
        -1.388_888_888_887_410_957_49e-3,
        2.480_158_728_947_672_941_78e-5,
        -2.755_731_435_139_066_330_35e-7,
        2.087_572_321_298_174_827_90e-9,
        -1.135_964_755_778_819_482_65e-11,
    ];
    let c = F64x4::splat;
    // Out-of-range lanes are replaced by the caller; keep their arithmetic finite here.
    let near = x.cmp(c(0.0), |v, _| v.abs() <= TRIG_REDUCTION_MAX);
    let xr = F64x4::select(near, x, c(0.0));
    let big = xr * c(std::f64::consts::FRAC_2_PI) + c(MAGIC);
    let n = big - c(MAGIC);
    let r = ((xr - n * c(PIO2_1)) - n * c(PIO2_2)) - n * c(PIO2_2T);
    let z = r * r;
    let v = z * r;
    let sr = c(S[1]) + z * (c(S[2]) + z * (c(S[3]) + z * (c(S[4]) + z * c(S[5]))));
    let ks = r + v * (c(S[0]) + z * sr);
    let w2 = z * z;
    let cr = z * (c(C[0]) + z * (c(C[1]) + z * c(C[2])))
        + w2 * w2 * (c(C[3]) + z * (c(C[4]) + z * c(C[5])));
    let hz = c(0.5) * z;
    let w = c(1.0) - hz;
    let kc = w + (((c(1.0) - w) - hz) + z * cr);
    // Quadrant q = n mod 4 (the low bits of `big`): 0 (s, c), 1 (c, −s), 2 (−s, −c), 3 (−c, s).
    let swap = big.cmp(c(0.0), |b, _| b.to_bits() & 1 == 1);
    let (s, co) = (F64x4::select(swap, kc, ks), F64x4::select(swap, ks, kc));
    let s_sign = bits(big, |q| (q & 2) << 62);
    let c_sign = bits(big, |q| (q.wrapping_add(1) & 2) << 62);
    let flip = |v: F64x4, sign: F64x4| {
        F64x4(std::array::from_fn(|i| {
            f64::from_bits(v.0[i].to_bits() ^ sign.0[i].to_bits())
        }))
    };
    (flip(s, s_sign), flip(co, c_sign))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Max relative error of `lanes` against `libm` at `n` points spread log-uniformly over
    /// ±[10^lo, 10^hi] (a fixed sequence, so the test is reproducible).
    fn max_rel(
        n: usize,
        lo: f64,
        hi: f64,
        lanes: impl Fn(F64x4) -> F64x4,
        libm: fn(f64) -> f64,
    ) -> f64 {
        let mut worst = 0.0f64;
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..n / LANES {
            let x = F64x4(std::array::from_fn(|_| {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1);
                let u = (state >> 11) as f64 / (1u64 << 53) as f64;
                let mag = 10f64.powf(lo + (hi - lo) * u);
                if state & 1 == 0 {
                    mag
                } else {
                    -mag
                }
            }));
            let got = lanes(x);
            for i in 0..LANES {
                let want = libm(x.0[i]);
                if want == 0.0 || !want.is_normal() {
                    assert!(
                        got.0[i] == want || (got.0[i] - want).abs() < 1e-300,
                        "{x:?}"
                    );
                    continue;
                }
                worst = worst.max(((got.0[i] - want) / want).abs());
            }
        }
        worst
    }

    #[test]
    fn lane_exp_is_within_4e16_of_libm() {
        let e = max_rel(400_000, -12.0, 2.85, F64x4::exp, f64::exp);
        println!("exp: max relative error {e:.3e} over ±[1e-12, 708]");
        assert!(e <= 4e-16, "{e}");
        let x = F64x4([f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 800.0]).exp();
        assert!(x.0[0].is_nan() && x.0[1] == f64::INFINITY && x.0[2] == 0.0);
        assert_eq!(x.0[3], f64::INFINITY);
        assert_eq!(F64x4([0.0, -800.0, 709.0, -709.0]).exp().0[..2], [1.0, 0.0]);
    }

    #[test]
    fn lane_sin_cos_are_within_4e16_of_libm() {
        let sin = |x: F64x4| x.sin_cos().0;
        let cos = |x: F64x4| x.sin_cos().1;
        for (lo, hi) in [(-12.0, 0.5), (0.5, 2.0), (2.0, 7.0)] {
            let (s, c) = (
                max_rel(200_000, lo, hi, sin, f64::sin),
                max_rel(200_000, lo, hi, cos, f64::cos),
            );
            println!("sin, cos: max relative error {s:.3e}, {c:.3e} over ±[1e{lo}, 1e{hi}]");
            assert!(s <= 4e-16 && c <= 4e-16, "{s} {c} on [1e{lo}, 1e{hi}]");
        }
        let x = F64x4([f64::NAN, f64::INFINITY, 0.0, -0.0]).sin_cos();
        assert!(x.0 .0[0].is_nan() && x.0 .0[1].is_nan());
        assert_eq!((x.0 .0[2], x.1 .0[2]), (0.0, 1.0));
    }

    #[test]
    fn lane_arithmetic_is_the_scalar_arithmetic() {
        let a = F64x4([0.1, -2.5, 3.0e10, 7.0]);
        let b = F64x4([0.3, 1.1, -4.0, 1e-300]);
        for i in 0..LANES {
            let (x, y) = (a.0[i], b.0[i]);
            assert_eq!((a + b).0[i].to_bits(), (x + y).to_bits());
            assert_eq!((a - b).0[i].to_bits(), (x - y).to_bits());
            assert_eq!((a * b).0[i].to_bits(), (x * y).to_bits());
            assert_eq!((a / b).0[i].to_bits(), (x / y).to_bits());
            assert_eq!(a.abs_sqrt().0[i].to_bits(), x.abs().sqrt().to_bits());
        }
    }

    impl F64x4 {
        fn abs_sqrt(self) -> F64x4 {
            self.map(f64::abs).sqrt()
        }
    }
}
