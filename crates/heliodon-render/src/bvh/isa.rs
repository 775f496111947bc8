//! The instruction set ray queries run with, chosen at run time.
//!
//! The release build targets baseline x86-64 (SSE2), as users' machines vary, but most
//! x86-64 CPUs since 2013 also have AVX2 and FMA (x86-64-v3), which Embree uses at run time
//! too. [`Isa::detect`] checks once for them; [`crate::Bvh::traverse`] then runs compiled a
//! second time for them, through `pulp`'s safe token (its `vectorize` wraps the traversal in
//! a `#[target_feature]` function after the CPU check, so the workspace needs no `unsafe`).
//! Everything the query inlines (the traversal loop, the box test, the triangle packet
//! test) is compiled with the VEX encoding (three-operand, no register copies); the
//! arithmetic is the same IEEE single-precision operations in the same order (Rust never
//! contracts `a * b + c` into an FMA by itself), so both versions give the same hits bit
//! for bit (tested in `lib.rs`).

/// Which instruction set [`crate::Bvh::traverse`] runs compiled for.
#[derive(Debug, Clone, Copy)]
pub enum Isa {
    /// The build's baseline (SSE2 on x86-64, NEON on aarch64).
    Baseline,
    /// AVX2 + FMA (x86-64-v3), found on this CPU at run time.
    #[cfg(target_arch = "x86_64")]
    Avx2Fma(pulp::x86::V3),
}

impl Isa {
    /// The widest instruction set this CPU has that a query is compiled for.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        if let Some(v3) = pulp::x86::V3::try_new() {
            return Self::Avx2Fma(v3);
        }
        Self::Baseline
    }

    /// A short name for reports: `"baseline"` or `"avx2+fma"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Baseline => "baseline",
            #[cfg(target_arch = "x86_64")]
            Self::Avx2Fma(_) => "avx2+fma",
        }
    }
}
