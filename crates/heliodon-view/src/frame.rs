//! The binary frame message: a 32-byte header and the image in RGBE (Ward 1991, "Real
//! Pixels", Graphics Gems II: a shared 8-bit exponent, 8-bit mantissas), which keeps the
//! sun disk (10⁷ W·m⁻²·sr⁻¹) and a shadow (10⁻² W·m⁻²·sr⁻¹) in 4 bytes a pixel, each channel
//! to 0.4 % of the pixel's brightest, so the page can tone map linear radiance itself.
//!
//! Header, little-endian `u32`s: `b"HLDN"`, version 1, generation, width, height, samples
//! per pixel accumulated (0 for the quick first look), flags (bit 0: quick first look at
//! reduced resolution), reserved 0.

use heliodon_image::RgbImage;

/// The message's first four bytes.
pub const MAGIC: &[u8; 4] = b"HLDN";
/// Bytes before the pixels.
pub const HEADER_BYTES: usize = 32;
/// Flag: a quick first look at reduced resolution.
pub const FLAG_PREVIEW: u32 = 1;

/// The frame message of `image` (linear RGB radiance, W·m⁻²·sr⁻¹).
pub fn encode_frame(image: &RgbImage, generation: u32, spp: u32, preview: bool) -> Vec<u8> {
    let pixels = image.width() as usize * image.height() as usize;
    let mut out = Vec::with_capacity(HEADER_BYTES + 4 * pixels);
    out.extend_from_slice(MAGIC);
    let flags = if preview { FLAG_PREVIEW } else { 0 };
    for word in [1, generation, image.width(), image.height(), spp, flags, 0] {
        out.extend_from_slice(&word.to_le_bytes());
    }
    for p in image.data().chunks_exact(3) {
        out.extend_from_slice(&rgbe([p[0], p[1], p[2]]));
    }
    out
}

/// One pixel in RGBE: `(m, e) = frexp(max)`, each channel `⌊c · 256 · m / max⌋`, exponent
/// byte `e + 128` (Ward 1991); negative and non-finite channels are 0. `frexp` and the
/// scale `2^(8 − e)` come from the `f32`'s bits (no `log2`, `exp2`: this runs for every
/// pixel of every frame).
pub fn rgbe(rgb: [f32; 3]) -> [u8; 4] {
    let c = rgb.map(|v| if v.is_finite() && v > 0.0 { v } else { 0.0 });
    let max = c[0].max(c[1]).max(c[2]);
    if max < 1e-32 {
        return [0; 4];
    }
    // max ≥ 1e-32 is a normal f32: max = m · 2^e with m in [0.5, 1) for e = biased − 126.
    let exponent = ((max.to_bits() >> 23) & 0xff) as i32 - 126;
    // 2^(8 − e), a normal f32 for e in [−105, 129] (1e-32 to f32::MAX).
    let scale = f32::from_bits(((8 - exponent + 127) as u32) << 23);
    let byte = |v: f32| (v * scale).clamp(0.0, 255.0) as u8;
    [
        byte(c[0]),
        byte(c[1]),
        byte(c[2]),
        (exponent + 128).clamp(0, 255) as u8,
    ]
}

/// The inverse of [`rgbe`] at the middle of each mantissa step (what the page computes).
pub fn rgbe_decode(p: [u8; 4]) -> [f32; 3] {
    if p[3] == 0 {
        return [0.0; 3];
    }
    let f = (f32::from(p[3]) - 136.0).exp2();
    [0, 1, 2].map(|i| (f32::from(p[i]) + 0.5) * f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rgbe_keeps_the_scene_range_to_half_a_percent_of_the_brightest_channel() {
        // Ward 1991: each channel to half a mantissa step, 1/512 of the exponent's 2^e, and
        // the brightest channel is at least 2^(e-1): within 1/256 of it.
        for v in [0.013f32, 0.5, 1.0, 7.3, 2.1e6, 1.6e7] {
            let back = rgbe_decode(rgbe([v, v * 0.5, v * 0.25]));
            for (b, want) in back.iter().zip([v, v * 0.5, v * 0.25]) {
                assert!((b - want).abs() <= v / 256.0, "{v}: {b} vs {want}");
            }
        }
        assert_eq!(rgbe([0.0, -1.0, f32::NAN]), [0; 4]);
        // frexp exactly: just below a power of two the mantissa is 255, not the next
        // exponent's 127 (what a rounded log2 gives), and powers of two are 128.
        let below = f32::from_bits(1_048_576f32.to_bits() - 1);
        assert_eq!(rgbe([below, 0.0, 0.0]), [255, 0, 0, 128 + 20]);
        assert_eq!(rgbe([0.25, 0.0, 0.0]), [128, 0, 0, 128 - 1]);
        assert_eq!(rgbe([f32::MAX, 0.0, 1.0]), [255, 0, 0, 255]);
        assert_eq!(rgbe_decode([0; 4]), [0.0; 3]);
    }

    #[test]
    fn the_header_says_what_follows() {
        let mut image = RgbImage::new(3, 2);
        image.data_mut().fill(1.0);
        let msg = encode_frame(&image, 7, 5, false);
        assert_eq!(&msg[..4], MAGIC);
        let word = |i: usize| u32::from_le_bytes(msg[4 * i..4 * i + 4].try_into().unwrap());
        assert_eq!(
            (word(1), word(2), word(3), word(4), word(5)),
            (1, 7, 3, 2, 5)
        );
        assert_eq!(msg.len(), HEADER_BYTES + 3 * 2 * 4);
        // 1.0 = 0.5 · 2¹: mantissa 128, exponent byte 129.
        assert_eq!(&msg[HEADER_BYTES..HEADER_BYTES + 4], &[128, 128, 128, 129]);
    }
}
