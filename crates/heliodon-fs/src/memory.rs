//! The process-wide memory budget: one figure for every command (render film, meshes and
//! their BVH, merge samples, sky renders, tone mapping), set once from
//! `--max-memory-mib` / `HELIODON_MAX_MEMORY_MIB` and checked before each large allocation.
//!
//! The budget is an estimate check, not an allocator: a job adds up the buffers it is about to
//! make and asks [`check`] whether they fit. It keeps a command from asking the system for
//! 15 GB it does not have, which would abort the process ("memory allocation failed") rather
//! than return an error.

use std::sync::atomic::{AtomicU64, Ordering};

use crate::MIB;

/// The default budget: 4096 MiB. Enough for a 16K × 8K float panorama and its tone-mapped
/// copy (about 3 GiB together), small enough to fit the machines heliodon runs on.
pub const DEFAULT_BUDGET_MIB: u64 = 4096;

/// The environment variable that sets the budget, MiB (the `--max-memory-mib` flag wins).
pub const BUDGET_ENV: &str = "HELIODON_MAX_MEMORY_MIB";

static BUDGET_BYTES: AtomicU64 = AtomicU64::new(DEFAULT_BUDGET_MIB * MIB);

/// A job that would need more memory than the budget allows.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "{what} needs about {} MiB, more than the memory budget of {} MiB \
     (raise it with --max-memory-mib or {BUDGET_ENV})",
    mib_ceil(*.needed_bytes), .budget_bytes / MIB
)]
pub struct MemoryError {
    /// What was to be allocated ("a 16384 × 16384 film", …).
    pub what: String,
    /// The estimate, bytes (saturated at `u64::MAX`).
    pub needed_bytes: u64,
    /// The budget in force, bytes.
    pub budget_bytes: u64,
}

fn mib_ceil(bytes: u64) -> u64 {
    bytes.div_ceil(MIB)
}

/// Sets the budget, MiB (≥ 1). Returns the previous one, MiB.
pub fn set_budget_mib(mib: u64) -> u64 {
    BUDGET_BYTES.swap(mib.max(1).saturating_mul(MIB), Ordering::Relaxed) / MIB
}

/// The budget in force, bytes.
pub fn budget_bytes() -> u64 {
    BUDGET_BYTES.load(Ordering::Relaxed)
}

/// Checks that a job needing `bytes` fits the budget; `what` names it for the error.
pub fn check(what: impl FnOnce() -> String, bytes: u64) -> Result<(), MemoryError> {
    let budget = budget_bytes();
    if bytes > budget {
        return Err(MemoryError {
            what: what(),
            needed_bytes: bytes,
            budget_bytes: budget,
        });
    }
    Ok(())
}

/// `count × bytes_each`, saturating: the size of an array of `count` elements, for
/// [`check`] (a saturated product is always over budget).
pub fn array_bytes(count: u64, bytes_each: u64) -> u64 {
    count.saturating_mul(bytes_each)
}

/// The bytes of a `width × height` image with `channels` `f32` channels.
pub fn image_bytes(width: u64, height: u64, channels: u64) -> u64 {
    array_bytes(width.saturating_mul(height), channels.saturating_mul(4))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn over_budget_names_the_figures_and_the_flag() {
        let err = check(
            || "a 16384 × 16384 film".into(),
            image_bytes(16384, 16384, 14),
        )
        .unwrap_err();
        let text = err.to_string();
        assert!(text.contains("16384 × 16384 film"), "{text}");
        assert!(text.contains("14336 MiB"), "{text}"); // 16384² × 56 B = 14 GiB
        assert!(text.contains("--max-memory-mib"), "{text}");
        assert!(check(|| "small".into(), 1 << 20).is_ok());
        assert_eq!(array_bytes(u64::MAX, 8), u64::MAX);
    }
}
