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
