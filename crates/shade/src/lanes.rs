//! The lane types the one shading kernel is written over: one lane (`f32`, the per-hit path),
//! four (glam's `Vec4`, SSE) or eight (`F8`, AVX). Each operation is one IEEE operation per
//! lane with the semantics of glam's SSE implementation (ordered compares except `ne`, which is
//! unordered; selects by bit mask), so a hit's result is bit for bit the same at every width.
//!
//! Three-component quantities are [`Simd::V3`]: for a group one vector per axis ([`Tri`]), so
//! every step of the kernel is one instruction for the whole group; for one lane glam's
//! `Vec3A`, one instruction for the three axes.

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

use glam::{BVec4A, Vec3, Vec3A, Vec4};

/// A vector of lanes.
pub(crate) trait Simd:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// A lane mask (all bits set or clear per lane).
    type Mask: Copy
        + BitAnd<Output = Self::Mask>
        + BitOr<Output = Self::Mask>
        + Not<Output = Self::Mask>;
    /// One `f32` per lane.
    type Array: Copy + Default + AsRef<[f32]> + AsMut<[f32]>;
    /// One index per lane.
    type Indices: Copy + Default + AsRef<[usize]> + AsMut<[usize]>;
    /// A three-component vector per lane: glam's `Vec3A` for one lane (one instruction per
    /// operation, as the per-hit path always ran), one vector per axis ([`Tri`]) for a group.
    type V3: Vector<Self>;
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
    /// `self >= other` (false for NaN).
    fn ge(self, other: Self) -> Self::Mask;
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
    /// `|self|` (the sign bit cleared).
    fn abs(self) -> Self;

    /// Whether any lane of `mask` is set.
    #[inline(always)]
    fn any(mask: Self::Mask) -> bool {
        Self::bits(mask) != 0
    }
    /// `f` of each lane: for the operations without a vector instruction of the same
    /// rounding (`powf`, and `f32::min`/`max` with their NaN rules).
    #[inline(always)]
    fn map(self, f: impl Fn(f32) -> f32) -> Self {
        let mut a = self.store();
        for x in a.as_mut() {
            *x = f(*x);
        }
        Self::load(&a)
    }
    /// `f` of each pair of lanes (see [`Simd::map`]).
    #[inline(always)]
    fn map2(self, other: Self, f: impl Fn(f32, f32) -> f32) -> Self {
        let mut a = self.store();
        let b = other.store();
        for (x, y) in a.as_mut().iter_mut().zip(b.as_ref()) {
            *x = f(*x, *y);
        }
        Self::load(&a)
    }
}

/// A three-component vector in every lane of `S`, with the operations the kernel needs, each
/// component's result the IEEE operation glam's `Vec3A` performs (dot products in glam's
/// order, `(x + y) + z`).
pub(crate) trait Vector<S: Simd>:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self>
{
    /// `v` in every lane.
    fn splat(v: Vec3) -> Self;
    /// The vector of components `x`, `y`, `z`.
    fn from_axes(axes: [S; 3]) -> Self;
    /// The components.
    fn axes(self) -> [S; 3];
    /// Each component times `f`.
    fn times(self, f: S) -> Self;
    /// Each component over `f`.
    fn over(self, f: S) -> Self;
    /// The dot product, `(x x' + y y') + z z'`.
    fn dot(self, other: Self) -> S;
    /// `if_true` where `mask`, else `if_false`.
    fn select(mask: S::Mask, if_true: Self, if_false: Self) -> Self;
    /// Each component's absolute value.
    fn abs(self) -> Self;
    /// Where any component is non-zero (or NaN): glam's `v != Vec3A::ZERO`.
    fn nonzero(self) -> S::Mask;
    /// Lane `lane`.
    fn lane(&self, lane: usize) -> Vec3;

    /// The zero vector.
    #[inline(always)]
    fn zero() -> Self {
        Self::splat(Vec3::ZERO)
    }
    /// `self * (1 / |self|)` where that factor is finite and positive, else `fallback`:
    /// glam's `normalize_or`, in its order.
    #[inline(always)]
    fn normalize_or(self, fallback: Self) -> Self {
        let rcp = S::splat(1.0) / self.dot(self).sqrt();
        let usable = rcp.finite() & rcp.gt(S::splat(0.0));
        Self::select(usable, self.times(rcp), fallback)
    }
    /// `-self` where `flip`, else `self`: a sign flip, exact.
    #[inline(always)]
    fn negate_where(self, flip: S::Mask) -> Self {
        Self::select(flip, -self, self)
    }
}

/// Three components (x, y, z), each a vector over the lanes: a group's [`Simd::V3`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct Tri<S>(pub(crate) [S; 3]);

/// `[f(0), f(1), f(2)]`, written out: `array::map` stayed an out-of-line call in the
/// shading loop, its result passed back through memory.
#[inline(always)]
pub(crate) fn per_axis<T>(mut f: impl FnMut(usize) -> T) -> [T; 3] {
    [f(0), f(1), f(2)]
}

macro_rules! tri_op {
    ($trait:ident, $method:ident) => {
        impl<S: Simd> $trait for Tri<S> {
            type Output = Tri<S>;
            #[inline(always)]
            fn $method(self, other: Tri<S>) -> Tri<S> {
                Tri(per_axis(|a| $trait::$method(self.0[a], other.0[a])))
            }
        }
    };
}
tri_op!(Add, add);
tri_op!(Sub, sub);
tri_op!(Mul, mul);

impl<S: Simd> Neg for Tri<S> {
    type Output = Tri<S>;
    #[inline(always)]
    fn neg(self) -> Tri<S> {
        Tri(per_axis(|a| -self.0[a]))
    }
}

impl<S: Simd> Vector<S> for Tri<S> {
    #[inline(always)]
    fn splat(v: Vec3) -> Self {
        Tri(per_axis(|a| S::splat(v[a])))
    }
    #[inline(always)]
    fn from_axes(axes: [S; 3]) -> Self {
        Tri(axes)
    }
    #[inline(always)]
    fn axes(self) -> [S; 3] {
        self.0
    }
    #[inline(always)]
    fn times(self, f: S) -> Self {
        Tri(per_axis(|a| self.0[a] * f))
    }
    #[inline(always)]
    fn over(self, f: S) -> Self {
        Tri(per_axis(|a| self.0[a] / f))
    }
    #[inline(always)]
    fn dot(self, other: Self) -> S {
        self.0[0] * other.0[0] + self.0[1] * other.0[1] + self.0[2] * other.0[2]
    }
    #[inline(always)]
    fn select(mask: S::Mask, if_true: Self, if_false: Self) -> Self {
        Tri(per_axis(|a| S::select(mask, if_true.0[a], if_false.0[a])))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Tri(per_axis(|a| self.0[a].abs()))
    }
    #[inline(always)]
    fn nonzero(self) -> S::Mask {
        let zero = S::splat(0.0);
        self.0[0].ne(zero) | self.0[1].ne(zero) | self.0[2].ne(zero)
    }
    #[inline(always)]
    fn lane(&self, lane: usize) -> Vec3 {
        Vec3::new(
            lane_of(self.0[0], lane),
            lane_of(self.0[1], lane),
            lane_of(self.0[2], lane),
        )
    }
}

impl Vector<f32> for Vec3A {
    #[inline(always)]
    fn splat(v: Vec3) -> Self {
        Vec3A::from(v)
    }
    #[inline(always)]
    fn from_axes([x, y, z]: [f32; 3]) -> Self {
        Vec3A::new(x, y, z)
    }
    #[inline(always)]
    fn axes(self) -> [f32; 3] {
        self.to_array()
    }
    #[inline(always)]
    fn times(self, f: f32) -> Self {
        self * f
    }
    #[inline(always)]
    fn over(self, f: f32) -> Self {
        self / f
    }
    #[inline(always)]
    fn dot(self, other: Self) -> f32 {
        Vec3A::dot(self, other)
    }
    #[inline(always)]
    fn select(mask: bool, if_true: Self, if_false: Self) -> Self {
        if mask {
            if_true
        } else {
            if_false
        }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Vec3A::abs(self)
    }
    #[inline(always)]
    fn nonzero(self) -> bool {
        self != Vec3A::ZERO
    }
    #[inline(always)]
    fn lane(&self, _: usize) -> Vec3 {
        Vec3::from(*self)
    }
    #[inline(always)]
    fn normalize_or(self, fallback: Self) -> Self {
        Vec3A::normalize_or(self, fallback)
    }
}

/// A vector's lanes stored to memory, read back one lane at a time with plain loads. For
/// per-lane work in a closure (a shadow ray per lane and light): a closure does not inherit
/// its caller's target features, so a vector intrinsic inside it is an out-of-line call
/// through memory. Store the lanes in the caller, where the intrinsics inline.
#[derive(Clone, Copy)]
pub(crate) struct Stored<S: Simd>([S::Array; 3]);

impl<S: Simd> Stored<S> {
    /// The lanes of `v`.
    #[inline(always)]
    pub(crate) fn new(v: S::V3) -> Self {
        // Not `axes().map(..)`: `array::map` is not always inlined, and outside the caller
        // its stores would be out-of-line calls again.
        let [x, y, z] = v.axes();
        Stored([x.store(), y.store(), z.store()])
    }

    /// Lane `lane`, as [`Vector::lane`].
    #[inline(always)]
    pub(crate) fn lane(&self, lane: usize) -> Vec3 {
        Vec3::new(
            self.0[0].as_ref()[lane],
            self.0[1].as_ref()[lane],
            self.0[2].as_ref()[lane],
        )
    }
}

/// Lane `lane` of `x`.
#[inline(always)]
pub(crate) fn lane_of<S: Simd>(x: S, lane: usize) -> f32 {
    x.store().as_ref()[lane]
}

/// One lane: the per-hit path, the same body as the groups'.
impl Simd for f32 {
    type Mask = bool;
    type Array = [f32; 1];
    type Indices = [usize; 1];
    type V3 = Vec3A;
    const W: usize = 1;

    #[inline(always)]
    fn splat(x: f32) -> Self {
        x
    }
    #[inline(always)]
    fn load(a: &[f32; 1]) -> Self {
        a[0]
    }
    #[inline(always)]
    fn store(self) -> [f32; 1] {
        [self]
    }
    #[inline(always)]
    fn select(mask: bool, if_true: Self, if_false: Self) -> Self {
        if mask {
            if_true
        } else {
            if_false
        }
    }
    #[inline(always)]
    fn lt(self, other: Self) -> bool {
        self < other
    }
    #[inline(always)]
    fn gt(self, other: Self) -> bool {
        self > other
    }
    #[inline(always)]
    fn ge(self, other: Self) -> bool {
        self >= other
    }
    #[inline(always)]
    fn ne(self, other: Self) -> bool {
        self != other
    }
    #[inline(always)]
    fn finite(self) -> bool {
        self.is_finite()
    }
    #[inline(always)]
    fn nan(self) -> bool {
        self.is_nan()
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f32::sqrt(self)
    }
    #[inline(always)]
    fn bits(mask: bool) -> u32 {
        u32::from(mask)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f32::abs(self)
    }
    #[inline(always)]
    fn any(mask: bool) -> bool {
        mask
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f32) -> f32) -> Self {
        f(self)
    }
    #[inline(always)]
    fn map2(self, other: Self, f: impl Fn(f32, f32) -> f32) -> Self {
        f(self, other)
    }
}

impl Simd for Vec4 {
    type Mask = BVec4A;
    type Array = [f32; 4];
    type Indices = [usize; 4];
    type V3 = Tri<Vec4>;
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
    fn ge(self, other: Self) -> BVec4A {
        self.cmpge(other)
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
    #[inline(always)]
    fn abs(self) -> Self {
        Vec4::abs(self)
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) use avx::F8;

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
    use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

    /// Eight `f32` lanes.
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct F8(__m256);

    /// A mask over eight lanes.
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct M8(__m256);

    impl Not for M8 {
        type Output = M8;
        #[inline(always)]
        fn not(self) -> M8 {
            // SAFETY: see the type's doc. All ones xor: each lane's mask inverted.
            M8(unsafe { _mm256_xor_ps(self.0, _mm256_castsi256_ps(_mm256_set1_epi32(-1))) })
        }
    }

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
        type V3 = super::Tri<F8>;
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
        fn ge(self, other: Self) -> M8 {
            self.cmp::<_CMP_GE_OQ>(other)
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
        #[inline(always)]
        fn abs(self) -> Self {
            // SAFETY: see the type's doc. The sign bit cleared, as glam's `Vec4::abs`.
            F8(unsafe { _mm256_andnot_ps(_mm256_set1_ps(-0.0), self.0) })
        }
    }
}
