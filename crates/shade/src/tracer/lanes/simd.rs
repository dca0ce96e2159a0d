//! The vector operations the lanes shade with, over four lanes (glam's `Vec4`, SSE) or eight
//! (`F8`, AVX). Each is one IEEE operation per lane with the semantics of glam's SSE
//! implementation (ordered compares except `ne`, which is unordered; selects by bit mask), so
//! a sample comes out bit for bit the same at either width.

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Sub};

use glam::{BVec4A, Vec4};

/// A vector of lanes.
pub(super) trait Simd:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// A lane mask (all bits set or clear per lane).
    type Mask: Copy + BitAnd<Output = Self::Mask> + BitOr<Output = Self::Mask>;
    /// One `f32` per lane.
    type Array: Copy + Default + AsRef<[f32]> + AsMut<[f32]>;
    /// One index per lane.
    type Indices: Copy + Default + AsRef<[usize]> + AsMut<[usize]>;
    /// The number of lanes.
    const W: usize;

    /// `x` in every lane.
    fn splat(x: f32) -> Self;
    /// The lanes of `a`.
    fn load(a: &Self::Array) -> Self;
    /// The lanes as an array.
    fn store(self) -> Self::Array;
    /// `if_true` where `mask` is set, else `if_false`.
    fn select(mask: Self::Mask, if_true: Self, if_false: Self) -> Self;
    /// `self < other` (false for NaN).
    fn lt(self, other: Self) -> Self::Mask;
    /// `self > other` (false for NaN).
    fn gt(self, other: Self) -> Self::Mask;
    /// `self != other` (true for NaN).
    fn ne(self, other: Self) -> Self::Mask;
    /// `|self| < inf` (false for NaN).
    fn finite(self) -> Self::Mask;
    /// `self` is NaN.
    fn nan(self) -> Self::Mask;
    /// Square root, correctly rounded (as `f32::sqrt`).
    fn sqrt(self) -> Self;
    /// Bit `i` set where lane `i` of `mask` is.
    fn bits(mask: Self::Mask) -> u32;
}

impl Simd for Vec4 {
    type Mask = BVec4A;
    type Array = [f32; 4];
    type Indices = [usize; 4];
    const W: usize = 4;

    #[inline(always)]
    fn splat(x: f32) -> Self {
        Vec4::splat(x)
    }
    #[inline(always)]
    fn load(a: &[f32; 4]) -> Self {
        Vec4::from_array(*a)
    }
    #[inline(always)]
    fn store(self) -> [f32; 4] {
        self.to_array()
    }
    #[inline(always)]
    fn select(mask: BVec4A, if_true: Self, if_false: Self) -> Self {
        Vec4::select(mask, if_true, if_false)
    }
    #[inline(always)]
    fn lt(self, other: Self) -> BVec4A {
        self.cmplt(other)
    }
    #[inline(always)]
    fn gt(self, other: Self) -> BVec4A {
        self.cmpgt(other)
    }
    #[inline(always)]
    fn ne(self, other: Self) -> BVec4A {
        self.cmpne(other)
    }
    #[inline(always)]
    fn finite(self) -> BVec4A {
        self.is_finite_mask()
    }
    #[inline(always)]
    fn nan(self) -> BVec4A {
        self.is_nan_mask()
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: SSE is part of x86-64. `sqrtps` rounds correctly, as `f32::sqrt` does.
            Vec4::from(unsafe { std::arch::x86_64::_mm_sqrt_ps(self.into()) })
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let [x, y, z, w] = self.to_array();
            Vec4::new(x.sqrt(), y.sqrt(), z.sqrt(), w.sqrt())
        }
    }
    #[inline(always)]
    fn bits(mask: BVec4A) -> u32 {
        mask.bitmask()
    }
}

#[cfg(target_arch = "x86_64")]
pub(super) use avx::F8;

/// Eight lanes in one AVX register.
///
/// Only ever made and used inside functions compiled with `#[target_feature(enable =
/// "avx2")]` and called where the CPU has it: every method is `#[inline(always)]`, so the
/// intrinsics land in those functions. That is the invariant the `unsafe` blocks below rest
/// on; nothing outside the lanes' AVX2 entry point names this type.
#[cfg(target_arch = "x86_64")]
mod avx {
    use super::Simd;
    use std::arch::x86_64::*;
    use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Sub};

    /// Eight `f32` lanes.
    #[derive(Clone, Copy, Debug)]
    pub(in crate::tracer) struct F8(__m256);

    /// A mask over eight lanes.
    #[derive(Clone, Copy, Debug)]
    pub(in crate::tracer) struct M8(__m256);

    macro_rules! binary {
        ($trait:ident, $method:ident, $op:ident) => {
            impl $trait for F8 {
                type Output = F8;
                #[inline(always)]
                fn $method(self, other: F8) -> F8 {
                    // SAFETY: see the type's doc.
                    F8(unsafe { $op(self.0, other.0) })
                }
            }
        };
    }
    binary!(Add, add, _mm256_add_ps);
    binary!(Sub, sub, _mm256_sub_ps);
    binary!(Mul, mul, _mm256_mul_ps);
    binary!(Div, div, _mm256_div_ps);

    impl Neg for F8 {
        type Output = F8;
        #[inline(always)]
        fn neg(self) -> F8 {
            // SAFETY: see the type's doc. A sign flip, as glam's `Vec4::neg`.
            F8(unsafe { _mm256_xor_ps(self.0, _mm256_set1_ps(-0.0)) })
        }
    }

    impl BitAnd for M8 {
        type Output = M8;
        #[inline(always)]
        fn bitand(self, other: M8) -> M8 {
            // SAFETY: see the type's doc.
            M8(unsafe { _mm256_and_ps(self.0, other.0) })
        }
    }

    impl BitOr for M8 {
        type Output = M8;
        #[inline(always)]
        fn bitor(self, other: M8) -> M8 {
            // SAFETY: see the type's doc.
            M8(unsafe { _mm256_or_ps(self.0, other.0) })
        }
    }

    impl F8 {
        #[inline(always)]
        fn cmp<const OP: i32>(self, other: F8) -> M8 {
            // SAFETY: see the type's doc.
            M8(unsafe { _mm256_cmp_ps::<OP>(self.0, other.0) })
        }
    }

    impl Simd for F8 {
        type Mask = M8;
        type Array = [f32; 8];
        type Indices = [usize; 8];
        const W: usize = 8;

        #[inline(always)]
        fn splat(x: f32) -> Self {
            // SAFETY: see the type's doc.
            F8(unsafe { _mm256_set1_ps(x) })
        }
        #[inline(always)]
        fn load(a: &[f32; 8]) -> Self {
            // SAFETY: see the type's doc; `a` holds eight floats.
            F8(unsafe { _mm256_loadu_ps(a.as_ptr()) })
        }
        #[inline(always)]
        fn store(self) -> [f32; 8] {
            let mut a = [0.0; 8];
            // SAFETY: see the type's doc; `a` holds eight floats.
            unsafe { _mm256_storeu_ps(a.as_mut_ptr(), self.0) };
            a
        }
        #[inline(always)]
        fn select(mask: M8, if_true: Self, if_false: Self) -> Self {
            // SAFETY: see the type's doc. Masks are all ones or all zeros per lane, so the
            // blend is glam's and/andnot/or select.
            F8(unsafe { _mm256_blendv_ps(if_false.0, if_true.0, mask.0) })
        }
        #[inline(always)]
        fn lt(self, other: Self) -> M8 {
            self.cmp::<_CMP_LT_OQ>(other)
        }
        #[inline(always)]
        fn gt(self, other: Self) -> M8 {
            self.cmp::<_CMP_GT_OQ>(other)
        }
        #[inline(always)]
        fn ne(self, other: Self) -> M8 {
            self.cmp::<_CMP_NEQ_UQ>(other)
        }
        #[inline(always)]
        fn finite(self) -> M8 {
            // SAFETY: see the type's doc. `|x| < inf`, as glam's `is_finite_mask`.
            let abs = F8(unsafe { _mm256_andnot_ps(_mm256_set1_ps(-0.0), self.0) });
            abs.cmp::<_CMP_LT_OQ>(Self::splat(f32::INFINITY))
        }
        #[inline(always)]
        fn nan(self) -> M8 {
            self.cmp::<_CMP_UNORD_Q>(self)
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            // SAFETY: see the type's doc. `vsqrtps` rounds correctly.
            F8(unsafe { _mm256_sqrt_ps(self.0) })
        }
        #[inline(always)]
        fn bits(mask: M8) -> u32 {
            // SAFETY: see the type's doc.
            unsafe { _mm256_movemask_ps(mask.0) as u32 }
        }
    }
}
