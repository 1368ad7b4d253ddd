//! Four contacts at a time: the lane arithmetic of the batched contact law ([`super::batch`]).
//!
//! [`Lanes`] is four `f64` lanes with exactly the IEEE operations the scalar law uses — add,
//! subtract, multiply, divide, square root, negation, absolute value, ordered comparisons and
//! select — and nothing else: no fused multiply-add, no approximate reciprocal or square root, no
//! reassociation. Each of these operations is correctly rounded (or exact), so a lane computes the
//! bits the scalar law computes from the same inputs, whichever implementation runs it:
//!
//! - [`Avx`]: one 256-bit AVX register, used where the CPU has AVX2 (detected at run time);
//! - [`Portable`]: four `f64` in an array, on every CPU (the compiler may pack it into SSE2).
//!
//! A comparison gives a [`Lanes::Mask`]; NaN compares false, as in Rust's `<`, `>`, `<=`, `==`.

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// Lanes in a batch.
pub(crate) const W: usize = 4;

/// Four `f64` lanes (see the module docs).
pub(crate) trait Lanes:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// A per-lane truth value.
    type Mask: Copy
        + BitAnd<Output = Self::Mask>
        + BitOr<Output = Self::Mask>
        + Not<Output = Self::Mask>;
    /// Every lane `v`.
    fn splat(v: f64) -> Self;
    /// The lanes of an array.
    fn load(a: &[f64; W]) -> Self;
    /// Into an array.
    fn store(self, a: &mut [f64; W]);
    /// √x, correctly rounded.
    fn sqrt(self) -> Self;
    /// |x| (the sign bit cleared).
    fn abs(self) -> Self;
    /// self > o.
    fn gt(self, o: Self) -> Self::Mask;
    /// self < o.
    fn lt(self, o: Self) -> Self::Mask;
    /// self ≤ o.
    fn le(self, o: Self) -> Self::Mask;
    /// self == o.
    fn eq(self, o: Self) -> Self::Mask;
    /// `a` where the mask holds, else `b`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// True when any lane of the mask holds.
    fn any(m: Self::Mask) -> bool;
    /// The mask, lane by lane.
    fn bools(m: Self::Mask) -> [bool; W];
}

/// A 3-vector of lanes, with glam's `DVec3` operations in glam's order (component by component;
/// `dot` summed x, y, z; `cross` as `DVec3::cross`), so each lane gets `DVec3`'s bits.
#[derive(Clone, Copy)]
pub(crate) struct V3<L> {
    pub x: L,
    pub y: L,
    pub z: L,
}

impl<L: Lanes> V3<L> {
    /// Lane l from `a[idx[l]]` (four loads into one register), without bounds checks.
    ///
    /// # Safety
    /// Every `idx[l] < a.len()`.
    #[inline(always)]
    pub unsafe fn gather(a: &[glam::DVec3], idx: &[usize; W]) -> Self {
        // SAFETY: the caller's
        let at = |l: usize| unsafe { *crate::step::at(a, idx[l]) };
        let (p, q, r, s) = (at(0), at(1), at(2), at(3));
        V3 {
            x: L::load(&[p.x, q.x, r.x, s.x]),
            y: L::load(&[p.y, q.y, r.y, s.y]),
            z: L::load(&[p.z, q.z, r.z, s.z]),
        }
    }
    #[inline(always)]
    pub fn store(self, a: &mut [[f64; W]; 3]) {
        self.x.store(&mut a[0]);
        self.y.store(&mut a[1]);
        self.z.store(&mut a[2]);
    }
    #[inline(always)]
    pub fn splat(v: L) -> Self {
        V3 { x: v, y: v, z: v }
    }
    /// `v * self` (f64 × DVec3).
    #[inline(always)]
    pub fn scale(self, v: L) -> Self {
        V3 {
            x: v * self.x,
            y: v * self.y,
            z: v * self.z,
        }
    }
    /// `self / v` (DVec3 / f64).
    #[inline(always)]
    pub fn div(self, v: L) -> Self {
        V3 {
            x: self.x / v,
            y: self.y / v,
            z: self.z / v,
        }
    }
    #[inline(always)]
    pub fn dot(self, o: Self) -> L {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        V3 {
            x: self.y * o.z - o.y * self.z,
            y: self.z * o.x - o.z * self.x,
            z: self.x * o.y - o.x * self.y,
        }
    }
    #[inline(always)]
    pub fn select(m: L::Mask, a: Self, b: Self) -> Self {
        V3 {
            x: L::select(m, a.x, b.x),
            y: L::select(m, a.y, b.y),
            z: L::select(m, a.z, b.z),
        }
    }
}

impl<L: Lanes> std::ops::Add for V3<L> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        V3 {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
}

impl<L: Lanes> std::ops::Sub for V3<L> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        V3 {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
}

impl<L: Lanes> std::ops::Neg for V3<L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        V3 {
            x: -self.x,
            y: -self.y,
            z: -self.z,
        }
    }
}

/// Lane l from `a[idx[l]]`, without bounds checks.
///
/// # Safety
/// Every `idx[l] < a.len()`.
#[inline(always)]
pub(crate) unsafe fn gather<L: Lanes>(a: &[f64], idx: &[usize; W]) -> L {
    // SAFETY: the caller's
    let at = |l: usize| unsafe { *crate::step::at(a, idx[l]) };
    L::load(&[at(0), at(1), at(2), at(3)])
}

/// Four lanes in an array: every CPU.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Portable([f64; W]);

/// The portable lanes' mask.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PortableMask([bool; W]);

macro_rules! portable_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for Portable {
            type Output = Portable;
            #[inline(always)]
            fn $f(self, o: Portable) -> Portable {
                Portable(std::array::from_fn(|l| self.0[l] $op o.0[l]))
            }
        }
    };
}
portable_op!(Add, add, +);
portable_op!(Sub, sub, -);
portable_op!(Mul, mul, *);
portable_op!(Div, div, /);

impl Neg for Portable {
    type Output = Portable;
    #[inline(always)]
    fn neg(self) -> Portable {
        Portable(self.0.map(|x| -x))
    }
}

impl BitAnd for PortableMask {
    type Output = PortableMask;
    #[inline(always)]
    fn bitand(self, o: PortableMask) -> PortableMask {
        PortableMask(std::array::from_fn(|l| self.0[l] & o.0[l]))
    }
}

impl BitOr for PortableMask {
    type Output = PortableMask;
    #[inline(always)]
    fn bitor(self, o: PortableMask) -> PortableMask {
        PortableMask(std::array::from_fn(|l| self.0[l] | o.0[l]))
    }
}

impl Not for PortableMask {
    type Output = PortableMask;
    #[inline(always)]
    fn not(self) -> PortableMask {
        PortableMask(self.0.map(|b| !b))
    }
}

impl Lanes for Portable {
    type Mask = PortableMask;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        Portable([v; W])
    }
    #[inline(always)]
    fn load(a: &[f64; W]) -> Self {
        Portable(*a)
    }
    #[inline(always)]
    fn store(self, a: &mut [f64; W]) {
        *a = self.0;
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Portable(self.0.map(f64::sqrt))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Portable(self.0.map(f64::abs))
    }
    #[inline(always)]
    fn gt(self, o: Self) -> PortableMask {
        PortableMask(std::array::from_fn(|l| self.0[l] > o.0[l]))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> PortableMask {
        PortableMask(std::array::from_fn(|l| self.0[l] < o.0[l]))
    }
    #[inline(always)]
    fn le(self, o: Self) -> PortableMask {
        PortableMask(std::array::from_fn(|l| self.0[l] <= o.0[l]))
    }
    #[inline(always)]
    fn eq(self, o: Self) -> PortableMask {
        PortableMask(std::array::from_fn(|l| self.0[l] == o.0[l]))
    }
    #[inline(always)]
    fn select(m: PortableMask, a: Self, b: Self) -> Self {
        Portable(std::array::from_fn(
            |l| if m.0[l] { a.0[l] } else { b.0[l] },
        ))
    }
    #[inline(always)]
    fn any(m: PortableMask) -> bool {
        m.0.iter().any(|&b| b)
    }
    #[inline(always)]
    fn bools(m: PortableMask) -> [bool; W] {
        m.0
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) use avx::Avx;

#[cfg(target_arch = "x86_64")]
mod avx {
    //! One AVX register. Every method is `#[inline(always)]` and is only ever inlined into a
    //! function compiled with `#[target_feature(enable = "avx2")]` and called after
    //! `is_x86_feature_detected!("avx2")` (`step::pairs`): that is what makes the intrinsics sound.
    use super::{Lanes, W};
    use std::arch::x86_64::*;
    use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

    /// Four lanes in one AVX register.
    #[derive(Debug, Clone, Copy)]
    pub(crate) struct Avx(__m256d);

    /// The AVX lanes' mask: all bits set in a lane that holds.
    #[derive(Debug, Clone, Copy)]
    pub(crate) struct AvxMask(__m256d);

    macro_rules! avx_op {
        ($tr:ident, $f:ident, $intr:ident, $ty:ident) => {
            impl $tr for $ty {
                type Output = $ty;
                #[inline(always)]
                fn $f(self, o: $ty) -> $ty {
                    // SAFETY: AVX is present (module docs).
                    $ty(unsafe { $intr(self.0, o.0) })
                }
            }
        };
    }
    avx_op!(Add, add, _mm256_add_pd, Avx);
    avx_op!(Sub, sub, _mm256_sub_pd, Avx);
    avx_op!(Mul, mul, _mm256_mul_pd, Avx);
    avx_op!(Div, div, _mm256_div_pd, Avx);
    avx_op!(BitAnd, bitand, _mm256_and_pd, AvxMask);
    avx_op!(BitOr, bitor, _mm256_or_pd, AvxMask);

    impl Neg for Avx {
        type Output = Avx;
        #[inline(always)]
        fn neg(self) -> Avx {
            // SAFETY: AVX is present (module docs).
            Avx(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
        }
    }

    impl Not for AvxMask {
        type Output = AvxMask;
        #[inline(always)]
        fn not(self) -> AvxMask {
            // SAFETY: AVX is present (module docs).
            unsafe {
                let ones = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
                AvxMask(_mm256_xor_pd(self.0, ones))
            }
        }
    }

    macro_rules! avx_cmp {
        ($f:ident, $pred:ident) => {
            #[inline(always)]
            fn $f(self, o: Self) -> AvxMask {
                // SAFETY: AVX is present (module docs).
                AvxMask(unsafe { _mm256_cmp_pd::<$pred>(self.0, o.0) })
            }
        };
    }

    impl Lanes for Avx {
        type Mask = AvxMask;
        #[inline(always)]
        fn splat(v: f64) -> Self {
            // SAFETY: AVX is present (module docs).
            Avx(unsafe { _mm256_set1_pd(v) })
        }
        #[inline(always)]
        fn load(a: &[f64; W]) -> Self {
            // SAFETY: AVX is present; `a` holds four f64 (unaligned load).
            Avx(unsafe { _mm256_loadu_pd(a.as_ptr()) })
        }
        #[inline(always)]
        fn store(self, a: &mut [f64; W]) {
            // SAFETY: AVX is present; `a` holds four f64 (unaligned store).
            unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) }
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            // SAFETY: AVX is present (module docs).
            Avx(unsafe { _mm256_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn abs(self) -> Self {
            // SAFETY: AVX is present (module docs).
            Avx(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
        }
        // ordered, quiet compares: NaN gives false, as Rust's `>`, `<`, `<=`, `==`
        avx_cmp!(gt, _CMP_GT_OQ);
        avx_cmp!(lt, _CMP_LT_OQ);
        avx_cmp!(le, _CMP_LE_OQ);
        avx_cmp!(eq, _CMP_EQ_OQ);
        #[inline(always)]
        fn select(m: AvxMask, a: Self, b: Self) -> Self {
            // SAFETY: AVX is present; blendv takes its second operand where the mask's sign is set.
            Avx(unsafe { _mm256_blendv_pd(b.0, a.0, m.0) })
        }
        #[inline(always)]
        fn any(m: AvxMask) -> bool {
            // SAFETY: AVX is present (module docs).
            unsafe { _mm256_movemask_pd(m.0) != 0 }
        }
        #[inline(always)]
        fn bools(m: AvxMask) -> [bool; W] {
            // SAFETY: AVX is present (module docs).
            let bits = unsafe { _mm256_movemask_pd(m.0) };
            std::array::from_fn(|l| bits & (1 << l) != 0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each operation of the portable lanes equals the scalar one bit for bit, NaN and signed zeros
    /// included; on an AVX2 machine the AVX lanes too.
    #[test]
    fn lanes_compute_the_scalar_bits() {
        let xs = [1.5, -0.0, f64::NAN, 3e-310, 0.1, -7.25, f64::INFINITY, 2.0];
        let ys = [0.3, 0.0, 1.0, -3e-310, 0.1, 1e300, 4.0, -2.0];
        for c in 0..2 {
            let a: [f64; W] = std::array::from_fn(|l| xs[c * W + l]);
            let b: [f64; W] = std::array::from_fn(|l| ys[c * W + l]);
            check::<Portable>(a, b);
            #[cfg(target_arch = "x86_64")]
            if is_x86_feature_detected!("avx2") {
                check::<Avx>(a, b);
            }
        }
    }

    fn check<L: Lanes>(a: [f64; W], b: [f64; W]) {
        let (x, y) = (L::load(&a), L::load(&b));
        let get = |v: L| {
            let mut o = [0.0; W];
            v.store(&mut o);
            o.map(f64::to_bits)
        };
        let want = |f: fn(f64, f64) -> f64| -> [u64; W] {
            std::array::from_fn(|l| f(a[l], b[l]).to_bits())
        };
        assert_eq!(get(x + y), want(|p, q| p + q));
        assert_eq!(get(x - y), want(|p, q| p - q));
        assert_eq!(get(x * y), want(|p, q| p * q));
        assert_eq!(get(x / y), want(|p, q| p / q));
        assert_eq!(get(-x), want(|p, _| -p));
        assert_eq!(get(x.sqrt()), want(|p, _| p.sqrt()));
        assert_eq!(get(x.abs()), want(|p, _| p.abs()));
        let m = |mask: L::Mask, f: fn(f64, f64) -> bool| {
            assert_eq!(L::bools(mask), std::array::from_fn(|l| f(a[l], b[l])));
        };
        m(x.gt(y), |p, q| p > q);
        m(x.lt(y), |p, q| p < q);
        m(x.le(y), |p, q| p <= q);
        m(x.eq(y), |p, q| p == q);
        // NaN is neither greater nor not-NaN: the mask algebra keeps it apart
        m(!x.gt(y) & y.le(y), |p, q| {
            p.partial_cmp(&q) != Some(std::cmp::Ordering::Greater) && !q.is_nan()
        });
        m(
            x.gt(y) | x.lt(y),
            |p, q| matches!(p.partial_cmp(&q), Some(o) if o.is_ne()),
        );
        assert_eq!(
            get(L::select(x.gt(y), x, y)),
            want(|p, q| if p > q { p } else { q })
        );
        assert_eq!(L::any(x.gt(y)), (0..W).any(|l| a[l] > b[l]));
    }
}
