//! Issue 20's measurement of what SIMD lanes give a bit-identical step: the residual and torque
//! of one muscle-tendon unit, in the operations of `src/muscle` (eqs. 4.7-4.13, the asymmetric
//! Gaussian f_l) but with fixed illustrative constants and every branch as a select, evaluated
//! (a) in scalar f64, (b) in 4 lanes of `[f64; 4]` with the same order of operations and libm's
//! `exp` and `sin_cos` called per lane, which the test at the end finds bit-identical to (a),
//! and (c) in 4 lanes with the transcendentals replaced by one multiply, the price of the
//! arithmetic alone. It is a measurement, not the model: the model's residual is
//! `Model::residual`.
//!
//! Run with `RUSTFLAGS="-C target-cpu=native" cargo bench --bench lanes` (AVX2 where the CPU
//! has it; without the flag the lanes are SSE2's two).
use std::hint::black_box;
use std::ops::{Add, Div, Mul, Neg, Sub};
use std::time::Instant;

trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    type M: Copy;
    fn c(x: f64) -> Self;
    fn sqrt(self) -> Self;
    fn exp(self) -> Self;
    fn sin_cos(self) -> (Self, Self);
    fn le(self, o: Self) -> Self::M;
    fn gt(self, o: Self) -> Self::M;
    fn sel(m: Self::M, a: Self, b: Self) -> Self;
}
impl Real for f64 {
    type M = bool;
    #[inline(always)]
    fn c(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        f64::exp(self)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self <= o
    }
    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn sel(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
}
#[derive(Clone, Copy)]
#[repr(align(32))]
struct L([f64; 4]);
macro_rules! op { ($t:ident, $f:ident, $o:tt) => {
    impl $t for L { type Output = L; #[inline(always)] fn $f(self, r: L) -> L { let mut o = [0.0; 4]; for i in 0..4 { o[i] = self.0[i] $o r.0[i]; } L(o) } }
}; }
op!(Add, add, +);
op!(Sub, sub, -);
op!(Mul, mul, *);
op!(Div, div, /);
impl Neg for L {
    type Output = L;
    #[inline(always)]
    fn neg(self) -> L {
        L(self.0.map(|x| -x))
    }
}
impl Real for L {
    type M = [bool; 4];
    #[inline(always)]
    fn c(x: f64) -> Self {
        L([x; 4])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        L(self.0.map(f64::sqrt))
    }
    #[inline(always)]
    fn exp(self) -> Self {
        L(self.0.map(f64::exp))
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        let mut s = [0.0; 4];
        let mut c = [0.0; 4];
        for i in 0..4 {
            (s[i], c[i]) = self.0[i].sin_cos();
        }
        (L(s), L(c))
    }
    #[inline(always)]
    fn le(self, o: Self) -> [bool; 4] {
        std::array::from_fn(|i| self.0[i] <= o.0[i])
    }
    #[inline(always)]
    fn gt(self, o: Self) -> [bool; 4] {
        std::array::from_fn(|i| self.0[i] > o.0[i])
    }
    #[inline(always)]
    fn sel(m: [bool; 4], a: Self, b: Self) -> Self {
        L(std::array::from_fn(|i| if m[i] { a.0[i] } else { b.0[i] }))
    }
}

#[derive(Clone, Copy)]
#[repr(align(32))]
struct N4([f64; 4]);
macro_rules! opn { ($t:ident, $f:ident, $o:tt) => {
    impl $t for N4 { type Output = N4; #[inline(always)] fn $f(self, r: N4) -> N4 { let mut o = [0.0; 4]; for i in 0..4 { o[i] = self.0[i] $o r.0[i]; } N4(o) } }
}; }
opn!(Add, add, +);
opn!(Sub, sub, -);
opn!(Mul, mul, *);
opn!(Div, div, /);
impl Neg for N4 {
    type Output = N4;
    #[inline(always)]
    fn neg(self) -> N4 {
        N4(self.0.map(|x| -x))
    }
}
/// 4 lanes with the transcendentals replaced by one multiply (prices the arithmetic alone)
impl Real for N4 {
    type M = [bool; 4];
    #[inline(always)]
    fn c(x: f64) -> Self {
        N4([x; 4])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        N4(self.0.map(f64::sqrt))
    }
    #[inline(always)]
    fn exp(self) -> Self {
        N4(self.0.map(|x| 1.0 + x * 1.0001))
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        (
            N4(self.0.map(|x| x * 0.5)),
            N4(self.0.map(|x| 1.0 - x * 0.1)),
        )
    }
    #[inline(always)]
    fn le(self, o: Self) -> [bool; 4] {
        std::array::from_fn(|i| self.0[i] <= o.0[i])
    }
    #[inline(always)]
    fn gt(self, o: Self) -> [bool; 4] {
        std::array::from_fn(|i| self.0[i] > o.0[i])
    }
    #[inline(always)]
    fn sel(m: [bool; 4], a: Self, b: Self) -> Self {
        N4(std::array::from_fn(|i| if m[i] { a.0[i] } else { b.0[i] }))
    }
}

/// residual and torque of one unit (eqs. 4.7-4.13 as src/muscle writes them; all branches as selects)
#[inline(always)]
fn unit<T: Real>(theta: T, lm: T, v: T, a: T) -> (T, T) {
    let (d0, di, psi0) = (0.04, 0.45, 1.2);
    let (lm0, lt0, h) = (0.05, 0.39, 0.05 * 0.3);
    let (sin_max, cos_max) = (0.9, 0.43);
    let (eps_t, ft_toe, k1, k2, kte) =
        (0.0203, 0.33, 51.0, 0.33 / (3f64.exp() - 1.0), 3.0 / 0.0203);
    let (af, flen, vmax) = (0.25, 1.4, 0.5);
    let c = [0.144, 2.437, 2.041 / 2.052, 0.474 / 2.052, 0.200];
    let (pk1, pk2) = (1.0 / (4f64.exp() - 1.0), 4.0 / 0.6);
    // geometry
    let (s, co) = (T::c(psi0) + theta).sin_cos();
    let dd = d0 * di;
    let length = (T::c(d0 * d0 + di * di) - T::c(2.0 * dd) * co).sqrt();
    let r = T::c(dd) * s / length;
    // pennation
    let clamp = (lm * T::c(sin_max)).le(T::c(h));
    let proj = (lm * lm - T::c(h * h)).sqrt();
    let cos = T::sel(clamp, T::c(cos_max), proj / lm);
    let lt = length - lm * cos;
    let eps = lt / T::c(lt0) - T::c(1.0);
    let toe = T::c(k2) * ((T::c(kte) * eps).exp() - T::c(1.0));
    let lin = T::c(k1) * (eps - T::c(eps_t)) + T::c(ft_toe);
    let ft = T::sel(
        eps.le(T::c(0.0)),
        T::c(0.0),
        T::sel(eps.gt(T::c(eps_t)), lin, toe),
    );
    let ln = lm / T::c(lm0);
    let w = T::c(c[3]) + T::c(c[4]) * ln;
    let z = (ln - T::c(c[2])) / w;
    let f = -T::c(c[0]) + T::c(c[1]) * (-z * z).exp();
    let fl = T::sel(f.le(T::c(0.0)), T::c(0.0), f);
    let fp = T::sel(
        ln.le(T::c(1.0)),
        T::c(0.0),
        T::c(pk1) * ((T::c(pk2) * (ln - T::c(1.0))).exp() - T::c(1.0)),
    );
    let sv = (T::c(af) + T::c(1.0 - af) * a) * T::c(vmax);
    let short = (v + sv) / (sv - v / T::c(af));
    let k = 2.0 * (1.0 + 1.0 / af);
    let long =
        (T::c(k) * v * T::c(flen) + T::c(flen - 1.0) * sv) / (T::c(k) * v + T::c(flen - 1.0) * sv);
    let fv = T::sel(v.le(T::c(0.0)), short, long);
    let fiber = a * fl * fv + fp + T::c(0.1 / vmax) * v;
    (ft - fiber * cos, T::c(2000.0) * ft * r)
}

/// A lane type built from four scalars and read back.
trait Lanes: Real {
    fn from(x: [f64; 4]) -> Self;
    fn lanes(self) -> [f64; 4];
}
impl Lanes for L {
    fn from(x: [f64; 4]) -> Self {
        L(x)
    }
    fn lanes(self) -> [f64; 4] {
        self.0
    }
}
impl Lanes for N4 {
    fn from(x: [f64; 4]) -> Self {
        N4(x)
    }
    fn lanes(self) -> [f64; 4] {
        self.0
    }
}

/// ns per env of `reps` passes over `st` four envs at a time, the results in `out`.
fn time_lanes<T: Lanes>(st: &[[f64; 4]], out: &mut [(f64, f64)], reps: usize) -> f64 {
    let t = Instant::now();
    for _ in 0..reps {
        for (o, s) in out.chunks_mut(4).zip(st.chunks(4)) {
            let g = |j: usize| T::from(std::array::from_fn(|i| s[i][j]));
            let (r, q) = unit(black_box(g(0)), g(1), g(2), g(3));
            let (r, q) = (r.lanes(), q.lanes());
            for (i, o) in o.iter_mut().enumerate() {
                *o = (r[i], q[i]);
            }
        }
        black_box(&*out);
    }
    t.elapsed().as_secs_f64() * 1e9 / (reps * st.len()) as f64
}

fn main() {
    // 4096 states in the range a standing step visits: θ, l_m, l̇_m, a.
    let n = 4096;
    let st: Vec<[f64; 4]> = (0..n)
        .map(|i| {
            let x = i as f64 / n as f64;
            let lm = 0.05 * (0.95 + 0.1 * ((i * 37) % 101) as f64 / 101.0);
            let v = 0.01 * (((i * 13) % 17) as f64 - 8.0) / 8.0;
            [0.02 * (x - 0.3), lm, v, 0.1 + 0.4 * x]
        })
        .collect();
    let reps = 400;
    for _ in 0..3 {
        let mut out_s = vec![(0.0, 0.0); n];
        let t = Instant::now();
        for _ in 0..reps {
            for (o, s) in out_s.iter_mut().zip(&st) {
                *o = unit(black_box(s[0]), s[1], s[2], s[3]);
            }
            black_box(&out_s);
        }
        let scalar = t.elapsed().as_secs_f64() * 1e9 / (reps * n) as f64;
        let mut out_l = vec![(0.0, 0.0); n];
        let nolibm = time_lanes::<N4>(&st, &mut out_l, reps);
        let lanes = time_lanes::<L>(&st, &mut out_l, reps);
        let same = out_s
            .iter()
            .zip(&out_l)
            .all(|(a, b)| a.0.to_bits() == b.0.to_bits() && a.1.to_bits() == b.1.to_bits());
        assert!(same, "the lane path differs from the scalar path");
        println!(
            "unit residual, ns per env: scalar {scalar:.1}; 4 lanes, libm per lane {lanes:.1} \
             (bit-identical, {:.2}x); 4 lanes without libm {nolibm:.1} ({:.2}x)",
            scalar / lanes,
            scalar / nolibm
        );
    }
}
