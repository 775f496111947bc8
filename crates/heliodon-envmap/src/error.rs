//! Errors of the environment-map crate.

use crate::projection::ProjectionKind;

/// What can go wrong choosing, loading, converting or sampling an environment map.
#[derive(Debug, thiserror::Error)]
pub enum EnvmapError {
    /// A projection name that [`crate::ProjectionKind`]'s `FromStr` does not know.
    #[error(
        "unknown projection \"{name}\" ({len} bytes): expected latlong (latitude-longitude), angular (probe), fisheye, mirror-ball or cross (cube-cross)"
    )]
    UnknownProjection {
        /// The name as given.
        name: String,
        /// Its length in bytes, to reveal stray whitespace.
        len: usize,
    },
    /// An image whose size does not fit the projection (see
    /// [`ProjectionKind::accepts_size`]).
    #[error(
        "a {width}×{height} image is not a {projection} map (expected {expected_width}×{expected_height} for width {width})",
        expected_width = projection.default_size(*width).0,
        expected_height = projection.default_size(*width).1
    )]
    ImageSize {
        /// The projection asked for.
        projection: ProjectionKind,
        /// Image width in pixels.
        width: u32,
        /// Image height in pixels.
        height: u32,
    },
    /// The six faces of a cube map must be square and of one size.
    #[error("cube face {face} is {width}×{height}, expected {expected}×{expected} (nonzero)")]
    CubeFaceSize {
        /// Index of the offending face in storage order.
        face: usize,
        /// Its width in pixels.
        width: u32,
        /// Its height in pixels.
        height: u32,
        /// The size of face 0.
        expected: u32,
    },
    /// An output size that cannot be made (zero, or too large to allocate).
    #[error("cannot make a {width}×{height} {projection} image: {reason}")]
    OutputSize {
        /// The projection asked for.
        projection: ProjectionKind,
        /// Requested width in pixels.
        width: u32,
        /// Resulting height in pixels.
        height: u32,
        /// Why not.
        reason: &'static str,
    },
    /// A parameter outside its documented range (name, value).
    #[error("{name} = {value} is outside its range {range}")]
    Parameter {
        /// Parameter name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The accepted range, in words.
        range: &'static str,
    },
    /// A sample (times the map's scale) beyond [`crate::environment::MAX_RADIANCE`]: an
    /// unphysical map that would overflow the sampler's sums to infinity.
    #[error("radiance {value:e} W·m⁻²·sr⁻¹ is beyond the limit of {limit:e} ({what})")]
    Radiance {
        /// The largest radiance found (scaled), W·m⁻²·sr⁻¹.
        value: f64,
        /// The limit, W·m⁻²·sr⁻¹.
        limit: f64,
        /// Where it comes from: "a pixel of the map", "scale × the brightest pixel".
        what: &'static str,
    },
    /// The image file could not be read.
    #[error("reading the environment image: {0}")]
    Image(#[from] heliodon_image::ImageError),
}
