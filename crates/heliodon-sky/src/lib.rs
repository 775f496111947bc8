//! Sun position, solar radiometry and analytic sky models for heliodon.
//!
//! * [`sun`]: where the sun is (the lecture's formulas and NREL SPA), solar time, the
//!   lecture's diffuse-emitter radiometry;
//! * [`SkyModel`]: the trait every sky implements — sky radiance per direction and the sun
//!   seen through the same atmosphere; [`preetham1999`] is the first model;
//! * [`hosek_wilkie`]: the Hosek & Wilkie 2012 spectral sky with its 2013 solar radiance;
//! * [`solar_disk`]: the size of the sun, shared by every model;
//! * [`haze`]: one vocabulary (visibility, τ₅₅₀ + Ångström, Preetham or Linke turbidity) mapped
//!   to every model's parameters.
//!
//! Units and frames are those of `docs/conventions.md`.
#![deny(missing_docs)]

pub mod atmosphere;
pub mod error;
pub mod haze;
pub mod hosek_wilkie;
pub mod model;
pub mod preetham1999;
pub mod solar_disk;
pub mod sun;
pub mod sun_events;
pub mod sun_path;

pub use error::SkyError;
pub use model::{SkyModel, SkyModelKind, SkyParams};
