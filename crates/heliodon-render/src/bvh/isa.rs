//! The instruction set the BVH's box tests run with, chosen at run time.
//!
//! The release build targets baseline x86-64 (SSE2), as users' machines vary, but most
//! x86-64 CPUs since 2013 also have AVX2 (x86-64-v3), which Embree uses at run time too.
//! [`Isa::detect`] checks once for it; [`crate::Bvh::traverse`] then runs compiled a second
//! time for it, through `pulp`'s safe token (its `vectorize` wraps the traversal in a
//! `#[target_feature]` function after the CPU check, so the workspace needs no `unsafe`),
//! testing an 8-wide node's boxes in one set of 256-bit operations instead of two 4-wide
//! halves. The arithmetic is the same IEEE single-precision operations in the same order
//! (no FMA; Rust never contracts `a * b + c` by itself), so both give the same hits bit for
//! bit (tested in `bvh`).

/// Which instruction set [`crate::Bvh::traverse`] runs compiled for.
#[derive(Debug, Clone, Copy, Default)]
pub enum Isa {
    /// The build's baseline (SSE2 on x86-64, NEON on aarch64).
    #[default]
    Baseline,
    /// AVX2 (x86-64-v3), found on this CPU at run time.
    #[cfg(target_arch = "x86_64")]
    Avx2(pulp::x86::V3),
}

impl Isa {
    /// The widest instruction set this CPU has that a query is compiled for.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        if let Some(v3) = pulp::x86::V3::try_new() {
            return Self::Avx2(v3);
        }
        Self::Baseline
    }

    /// A short name for reports: `"baseline"` or `"avx2"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Baseline => "baseline",
            #[cfg(target_arch = "x86_64")]
            Self::Avx2(_) => "avx2",
        }
    }
}

/// Eight-lane single-precision operations for code compiled with AVX2 (the packet
/// queries), as `#[inline(always)]` methods. Closures would not do: a closure is a function
/// of its own, compiled without the target features of the function it is written in
/// unless it is inlined first, and then each AVX intrinsic in it becomes a call.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(crate) struct Avx8(pub pulp::x86::V3);

#[cfg(target_arch = "x86_64")]
#[allow(missing_docs)]
impl Avx8 {
    #[inline(always)]
    pub fn splat(self, x: f32) -> F8 {
        self.0.avx._mm256_set1_ps(x)
    }
    #[inline(always)]
    pub fn zero(self) -> F8 {
        self.0.avx._mm256_setzero_ps()
    }
    #[inline(always)]
    pub fn add(self, a: F8, b: F8) -> F8 {
        self.0.avx._mm256_add_ps(a, b)
    }
    #[inline(always)]
    pub fn sub(self, a: F8, b: F8) -> F8 {
        self.0.avx._mm256_sub_ps(a, b)
    }
    #[inline(always)]
    pub fn mul(self, a: F8, b: F8) -> F8 {
        self.0.avx._mm256_mul_ps(a, b)
    }
    #[inline(always)]
    pub fn div(self, a: F8, b: F8) -> F8 {
        self.0.avx._mm256_div_ps(a, b)
    }
    #[inline(always)]
    pub fn min(self, a: F8, b: F8) -> F8 {
        self.0.avx._mm256_min_ps(a, b)
    }
    #[inline(always)]
    pub fn max(self, a: F8, b: F8) -> F8 {
        self.0.avx._mm256_max_ps(a, b)
    }
    /// `a < b` per lane (ordered: false where either is NaN), as a blend mask.
    #[inline(always)]
    pub fn lt(self, a: F8, b: F8) -> F8 {
        self.0
            .avx
            ._mm256_cmp_ps::<{ core::arch::x86_64::_CMP_LT_OQ }>(a, b)
    }
    #[inline(always)]
    pub fn le(self, a: F8, b: F8) -> F8 {
        self.0
            .avx
            ._mm256_cmp_ps::<{ core::arch::x86_64::_CMP_LE_OQ }>(a, b)
    }
    #[inline(always)]
    pub fn gt(self, a: F8, b: F8) -> F8 {
        self.0
            .avx
            ._mm256_cmp_ps::<{ core::arch::x86_64::_CMP_GT_OQ }>(a, b)
    }
    #[inline(always)]
    pub fn eq(self, a: F8, b: F8) -> F8 {
        self.0
            .avx
            ._mm256_cmp_ps::<{ core::arch::x86_64::_CMP_EQ_OQ }>(a, b)
    }
    /// `a ≠ b` per lane (unordered: true where either is NaN, as SSE's `cmpneq`).
    #[inline(always)]
    pub fn ne(self, a: F8, b: F8) -> F8 {
        self.0
            .avx
            ._mm256_cmp_ps::<{ core::arch::x86_64::_CMP_NEQ_UQ }>(a, b)
    }
    #[inline(always)]
    pub fn and(self, a: F8, b: F8) -> F8 {
        self.0.avx._mm256_and_ps(a, b)
    }
    #[inline(always)]
    pub fn or(self, a: F8, b: F8) -> F8 {
        self.0.avx._mm256_or_ps(a, b)
    }
    /// `!a & b`.
    #[inline(always)]
    pub fn and_not(self, a: F8, b: F8) -> F8 {
        self.0.avx._mm256_andnot_ps(a, b)
    }
    /// `b` where `mask` is set, else `a`.
    #[inline(always)]
    pub fn select(self, a: F8, b: F8, mask: F8) -> F8 {
        self.0.avx._mm256_blendv_ps(a, b, mask)
    }
    /// `|a|` (the sign bit cleared).
    #[inline(always)]
    pub fn abs(self, a: F8) -> F8 {
        self.0.avx._mm256_andnot_ps(self.splat(-0.0), a)
    }
    /// The magnitude of `a` with the sign of `b` (as `f32::copysign`).
    #[inline(always)]
    pub fn copysign(self, a: F8, b: F8) -> F8 {
        let sign = self.splat(-0.0);
        self.or(self.abs(a), self.and(b, sign))
    }
    /// `-a` (the sign bit flipped, as glam's `Neg`).
    #[inline(always)]
    pub fn neg(self, a: F8) -> F8 {
        self.0.avx._mm256_xor_ps(a, self.splat(-0.0))
    }
    /// The smallest lane.
    #[inline(always)]
    pub fn min_lane(self, a: F8) -> f32 {
        let avx = self.0.avx;
        let a = avx._mm256_min_ps(a, avx._mm256_permute2f128_ps::<1>(a, a));
        let a = avx._mm256_min_ps(a, avx._mm256_permute_ps::<0b01_00_11_10>(a));
        let a = avx._mm256_min_ps(a, avx._mm256_permute_ps::<0b10_11_00_01>(a));
        avx._mm256_cvtss_f32(a)
    }
    /// The largest lane.
    #[inline(always)]
    pub fn max_lane(self, a: F8) -> f32 {
        let avx = self.0.avx;
        let a = avx._mm256_max_ps(a, avx._mm256_permute2f128_ps::<1>(a, a));
        let a = avx._mm256_max_ps(a, avx._mm256_permute_ps::<0b01_00_11_10>(a));
        let a = avx._mm256_max_ps(a, avx._mm256_permute_ps::<0b10_11_00_01>(a));
        avx._mm256_cvtss_f32(a)
    }
    /// `[min_lane, max_lane]` of `a` and of `b` together: both folded across their 128-bit
    /// halves by one pair of shuffles, a's half then in the lower lanes and b's in the
    /// upper (7 operations a vector, where one at a time takes 11). Minima and maxima are
    /// exact, so the order of the folds does not change them.
    #[inline(always)]
    pub fn lane_ranges2(self, a: F8, b: F8) -> ([f32; 2], [f32; 2]) {
        let avx = self.0.avx;
        let lower = avx._mm256_permute2f128_ps::<0x20>(a, b);
        let upper = avx._mm256_permute2f128_ps::<0x31>(a, b);
        let mut least = avx._mm256_min_ps(lower, upper);
        let mut most = avx._mm256_max_ps(lower, upper);
        least = avx._mm256_min_ps(least, avx._mm256_permute_ps::<0b01_00_11_10>(least));
        least = avx._mm256_min_ps(least, avx._mm256_permute_ps::<0b10_11_00_01>(least));
        most = avx._mm256_max_ps(most, avx._mm256_permute_ps::<0b01_00_11_10>(most));
        most = avx._mm256_max_ps(most, avx._mm256_permute_ps::<0b10_11_00_01>(most));
        let of_b = |v: F8| self.0.sse._mm_cvtss_f32(avx._mm256_extractf128_ps::<1>(v));
        (
            [avx._mm256_cvtss_f32(least), avx._mm256_cvtss_f32(most)],
            [of_b(least), of_b(most)],
        )
    }
    /// The lanes whose bit is set in `bits` (bit `i` for lane `i`), as a blend mask.
    #[inline(always)]
    pub fn lanes(self, bits: u32) -> F8 {
        let (avx, avx2) = (self.0.avx, self.0.avx2);
        let bit = avx._mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
        let set = avx2._mm256_and_si256(avx._mm256_set1_epi32(bits as i32), bit);
        avx._mm256_castsi256_ps(avx2._mm256_cmpeq_epi32(set, bit))
    }
    /// Bit `i` set when lane `i` of the mask is.
    #[inline(always)]
    pub fn bits(self, mask: F8) -> u32 {
        self.0.avx._mm256_movemask_ps(mask) as u32
    }
}

/// Eight `f32` lanes.
#[cfg(target_arch = "x86_64")]
pub(crate) type F8 = core::arch::x86_64::__m256;

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;

    #[test]
    fn lane_ranges_of_two_vectors_are_each_ones_own() {
        // A CPU without AVX2 has no 8-lane queries to test.
        let Some(v3) = pulp::x86::V3::try_new() else {
            return;
        };
        let x8 = Avx8(v3);
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut value = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            // Values of both signs, some repeated.
            (state % 9) as f32 - 4.0
        };
        for _ in 0..256 {
            let a: [f32; 8] = std::array::from_fn(|_| value());
            let b: [f32; 8] = std::array::from_fn(|_| value());
            let range = |v: &[f32; 8]| {
                [
                    v.iter().copied().fold(f32::INFINITY, f32::min),
                    v.iter().copied().fold(f32::NEG_INFINITY, f32::max),
                ]
            };
            let (ra, rb) = x8.lane_ranges2(pulp::cast(a), pulp::cast(b));
            assert_eq!((ra, rb), (range(&a), range(&b)), "{a:?} {b:?}");
            assert_eq!(ra, [x8.min_lane(pulp::cast(a)), x8.max_lane(pulp::cast(a))]);
        }
    }
}
