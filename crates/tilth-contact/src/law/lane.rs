//! Four f64 lanes, as the batched law ([`super::batch`]) needs them: IEEE arithmetic,
//! square root, ordered comparisons to all-ones/zero masks, bitwise mask logic and a select.
//!
//! Two implementations, chosen at run time: `wide::f64x4` (two SSE2 registers, the x86-64
//! baseline, or the portable fallback elsewhere), and on x86-64 CPUs with AVX one 256-bit
//! register ([`Avx`]). Both round every operation as scalar f64 code does, so the law gives
//! the same bits on either.

use std::ops::{Add, BitAnd, BitOr, BitXor, Div, Mul, Sub};

use wide::{f64x4, CmpEq, CmpGe, CmpGt, CmpLt};

/// Four f64 lanes. A comparison returns a mask (all bits set where true, zero where false;
/// false for NaN, as scalar `>`, `>=`, `<`, `==`), and `mask.blend(t, f)` takes `t` where the
/// mask is set.
pub(crate) trait Lane:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + BitAnd<Output = Self>
    + BitOr<Output = Self>
    + BitXor<Output = Self>
{
    fn splat(x: f64) -> Self;
    fn new(a: [f64; 4]) -> Self;
    fn to_array(self) -> [f64; 4];
    fn sqrt(self) -> Self;
    fn cmp_gt(self, o: Self) -> Self;
    fn cmp_ge(self, o: Self) -> Self;
    fn cmp_lt(self, o: Self) -> Self;
    fn cmp_eq(self, o: Self) -> Self;
    fn blend(self, t: Self, f: Self) -> Self;

    #[inline(always)]
    fn zero() -> Self {
        Self::splat(0.0)
    }
}

impl Lane for f64x4 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        f64x4::splat(x)
    }
    #[inline(always)]
    fn new(a: [f64; 4]) -> Self {
        f64x4::new(a)
    }
    #[inline(always)]
    fn to_array(self) -> [f64; 4] {
        f64x4::to_array(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64x4::sqrt(self)
    }
    #[inline(always)]
    fn cmp_gt(self, o: Self) -> Self {
        CmpGt::cmp_gt(self, o)
    }
    #[inline(always)]
    fn cmp_ge(self, o: Self) -> Self {
        CmpGe::cmp_ge(self, o)
    }
    #[inline(always)]
    fn cmp_lt(self, o: Self) -> Self {
        CmpLt::cmp_lt(self, o)
    }
    #[inline(always)]
    fn cmp_eq(self, o: Self) -> Self {
        CmpEq::cmp_eq(self, o)
    }
    #[inline(always)]
    fn blend(self, t: Self, f: Self) -> Self {
        f64x4::blend(self, t, f)
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) use avx::Avx;

#[cfg(target_arch = "x86_64")]
mod avx {
    //! One AVX register. Its operations are `#[inline(always)]` wrappers of the intrinsics;
    //! they are only ever inlined into a function compiled with `#[target_feature(enable =
    //! "avx")]` and called after `is_x86_feature_detected!("avx")` (see `batch`).
    use super::Lane;
    use std::arch::x86_64::*;
    use std::ops::{Add, BitAnd, BitOr, BitXor, Div, Mul, Sub};

    #[derive(Clone, Copy)]
    pub(crate) struct Avx(__m256d);

    macro_rules! binary {
        ($tr:ident, $f:ident, $intr:ident) => {
            impl $tr for Avx {
                type Output = Avx;
                #[inline(always)]
                fn $f(self, o: Avx) -> Avx {
                    // SAFETY: only reached inside an AVX-enabled function on a CPU with AVX
                    Avx(unsafe { $intr(self.0, o.0) })
                }
            }
        };
    }
    binary!(Add, add, _mm256_add_pd);
    binary!(Sub, sub, _mm256_sub_pd);
    binary!(Mul, mul, _mm256_mul_pd);
    binary!(Div, div, _mm256_div_pd);
    binary!(BitAnd, bitand, _mm256_and_pd);
    binary!(BitOr, bitor, _mm256_or_pd);
    binary!(BitXor, bitxor, _mm256_xor_pd);

    // SAFETY (every method): only reached inside an AVX-enabled function on a CPU with AVX.
    impl Lane for Avx {
        #[inline(always)]
        fn splat(x: f64) -> Self {
            Avx(unsafe { _mm256_set1_pd(x) })
        }
        #[inline(always)]
        fn new(a: [f64; 4]) -> Self {
            Avx(unsafe { _mm256_loadu_pd(a.as_ptr()) })
        }
        #[inline(always)]
        fn to_array(self) -> [f64; 4] {
            let mut a = [0.0; 4];
            unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) };
            a
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            Avx(unsafe { _mm256_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn cmp_gt(self, o: Self) -> Self {
            Avx(unsafe { _mm256_cmp_pd::<_CMP_GT_OQ>(self.0, o.0) })
        }
        #[inline(always)]
        fn cmp_ge(self, o: Self) -> Self {
            Avx(unsafe { _mm256_cmp_pd::<_CMP_GE_OQ>(self.0, o.0) })
        }
        #[inline(always)]
        fn cmp_lt(self, o: Self) -> Self {
            Avx(unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(self.0, o.0) })
        }
        #[inline(always)]
        fn cmp_eq(self, o: Self) -> Self {
            Avx(unsafe { _mm256_cmp_pd::<_CMP_EQ_OQ>(self.0, o.0) })
        }
        #[inline(always)]
        fn blend(self, t: Self, f: Self) -> Self {
            Avx(unsafe { _mm256_blendv_pd(f.0, t.0, self.0) })
        }
    }
}
