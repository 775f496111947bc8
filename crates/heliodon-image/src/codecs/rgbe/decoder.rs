//! RGBE decoder: header, resolution line (all eight orientations), flat, old-RLE and new-RLE
//! scanlines. Every cause of failure is a [`RgbeDecodeError`], reported as
//! [`ImageError::Decoding`].

use std::io::{BufRead, ErrorKind, Read};

use super::encoder::RLE_WIDTHS;
use super::{RgbeAxis, RgbeDecode, RgbeHeader, RgbeOrientation, RgbePixelFormat, FORMAT_NAME};
use crate::buffer::RgbImage;
use crate::error::ImageError;
use crate::limits::Limits;

/// Largest header accepted, in bytes; real headers are a few hundred bytes, so this only
/// stops a file without newlines from being buffered whole.
const MAX_HEADER_BYTES: usize = 1 << 16;

/// The exact causes of a failed RGBE decode.
#[derive(Debug, thiserror::Error)]
enum RgbeDecodeError {
    #[error("header does not start with \"#?\" (first bytes {found:?})")]
    BadMagic { found: String },
    #[error("file ends in the header after {bytes} bytes")]
    TruncatedHeader { bytes: usize },
    #[error("header is longer than {limit} bytes")]
    HeaderTooLong { limit: usize },
    #[error("cannot parse header line {line:?}")]
    BadHeaderValue { line: String },
    #[error("{key} product {value:e} is not a positive finite number")]
    BadHeaderProduct { key: &'static str, value: f64 },
    #[error("pixel ({x}, {y}) converts to the non-finite Rec.709 value {rgb:?} (XYZE or PRIMARIES conversion overflows f32)")]
    NonFiniteConversion { x: u32, y: u32, rgb: [f32; 3] },
    #[error("cannot parse resolution line {line:?} (expected e.g. \"-Y 256 +X 512\")")]
    BadResolution { line: String },
    #[error("resolution line {line:?} declares an empty image")]
    EmptyImage { line: String },
    #[error("data ends in scanline {scanline} of {scanlines}")]
    Truncated { scanline: u32, scanlines: u32 },
    #[error(
        "scanline {scanline}: RLE header declares {declared} pixels, scanlines have {expected}"
    )]
    ScanlineLength {
        scanline: u32,
        declared: usize,
        expected: usize,
    },
    #[error("scanline {scanline}, channel {channel}: code of {count} bytes at pixel {at} overruns the {len}-pixel scanline")]
    RleOverrun {
        scanline: u32,
        channel: usize,
        count: usize,
        at: usize,
        len: usize,
    },
    #[error("scanline {scanline}, channel {channel}: zero-length RLE code at pixel {at}")]
    RleZeroLength {
        scanline: u32,
        channel: usize,
        at: usize,
    },
    #[error("scanline {scanline}: old-style repeat of {count} pixels at pixel {at} overruns the {len}-pixel scanline")]
    RepeatOverrun {
        scanline: u32,
        count: u64,
        at: usize,
        len: usize,
    },
    #[error("scanline {scanline}: old-style repeat code at pixel {at} {why}")]
    BadRepeat {
        scanline: u32,
        at: usize,
        why: &'static str,
    },
}

impl From<RgbeDecodeError> for ImageError {
    fn from(e: RgbeDecodeError) -> Self {
        ImageError::Decoding {
            format: FORMAT_NAME,
            reason: e.to_string(),
        }
    }
}

/// Reads one `\n`-terminated header line (without the line end), charging it to `budget`.
fn read_line<R: BufRead + ?Sized>(
    reader: &mut R,
    budget: &mut usize,
    consumed: &mut usize,
) -> Result<String, ImageError> {
    let mut line = Vec::new();
    let n = reader
        .take(*budget as u64 + 1)
        .read_until(b'\n', &mut line)?;
    if line.last() != Some(&b'\n') {
        return Err(if n > *budget {
            RgbeDecodeError::HeaderTooLong {
                limit: MAX_HEADER_BYTES,
            }
        } else {
            RgbeDecodeError::TruncatedHeader {
                bytes: *consumed + n,
            }
        }
        .into());
    }
    *budget -= n;
    *consumed += n;
    line.pop();
    if line.last() == Some(&b'\r') {
        line.pop();
    }
    Ok(String::from_utf8_lossy(&line).into_owned())
}

fn parse_floats<const N: usize>(value: &str, line: &str) -> Result<[f64; N], ImageError> {
    let bad = || RgbeDecodeError::BadHeaderValue {
        line: line.to_owned(),
    };
    let mut out = [0.0; N];
    let mut words = value.split_whitespace();
    for slot in &mut out {
        *slot = words
            .next()
            .and_then(|w| w.parse::<f64>().ok())
            .filter(|v| v.is_finite())
            .ok_or_else(bad)?;
    }
    if words.next().is_some() {
        return Err(bad().into());
    }
    Ok(out)
}

/// Parses `±A n ±B m` into (orientation, width, height).
fn parse_resolution(line: &str) -> Result<(RgbeOrientation, u32, u32), ImageError> {
    let bad = || RgbeDecodeError::BadResolution {
        line: line.to_owned(),
    };
    let words: Vec<&str> = line.split_whitespace().collect();
    let [first, n_first, second, n_second] = words[..] else {
        return Err(bad().into());
    };
    let axis = |w: &str| match w {
        "-Y" => Some((RgbeAxis::Y, false)),
        "+Y" => Some((RgbeAxis::Y, true)),
        "-X" => Some((RgbeAxis::X, false)),
        "+X" => Some((RgbeAxis::X, true)),
        _ => None,
    };
    let (major_axis, major_increasing) = axis(first).ok_or_else(bad)?;
    let (minor_axis, minor_increasing) = axis(second).ok_or_else(bad)?;
    if major_axis == minor_axis {
        return Err(bad().into());
    }
    let n_major: u32 = n_first.parse().map_err(|_| bad())?;
    let n_minor: u32 = n_second.parse().map_err(|_| bad())?;
    if n_major == 0 || n_minor == 0 {
        return Err(RgbeDecodeError::EmptyImage {
            line: line.to_owned(),
        }
        .into());
    }
    let (width, height) = match major_axis {
        RgbeAxis::Y => (n_minor, n_major),
        RgbeAxis::X => (n_major, n_minor),
    };
    let orientation = RgbeOrientation {
        major_axis,
        major_increasing,
        minor_increasing,
    };
    Ok((orientation, width, height))
}

/// Reads a Radiance header up to and including the resolution line, leaving `reader` at the
/// first scanline. Unknown variables and comment lines are skipped; a missing `FORMAT=` line
/// means RGBE, as in Radiance.
pub fn read_header<R: BufRead + ?Sized>(reader: &mut R) -> Result<RgbeHeader, ImageError> {
    let mut budget = MAX_HEADER_BYTES;
    let mut consumed = 0;
    let magic = read_line(reader, &mut budget, &mut consumed)?;
    if !magic.starts_with("#?") {
        return Err(RgbeDecodeError::BadMagic {
            found: magic.chars().take(16).collect(),
        }
        .into());
    }
    let mut pixel_format = RgbePixelFormat::Rgbe;
    let mut exposure = 1.0;
    let mut color_correction = [1.0; 3];
    let mut primaries = None;
    let mut software = None;
    loop {
        let line = read_line(reader, &mut budget, &mut consumed)?;
        if line.trim().is_empty() {
            break;
        }
        let Some((name, value)) = line.split_once('=') else {
            continue; // comments and command lines
        };
        match name.trim() {
            "FORMAT" => {
                pixel_format = match value.trim() {
                    "32-bit_rle_rgbe" => RgbePixelFormat::Rgbe,
                    "32-bit_rle_xyze" => RgbePixelFormat::Xyze,
                    other => {
                        return Err(ImageError::Unsupported {
                            format: FORMAT_NAME,
                            reason: format!("FORMAT={other}"),
                        })
                    }
                }
            }
            "EXPOSURE" => {
                let [e] = parse_floats::<1>(value, &line)?;
                if e <= 0.0 {
                    return Err(RgbeDecodeError::BadHeaderValue { line }.into());
                }
                exposure *= e;
            }
            "COLORCORR" => {
                let c = parse_floats::<3>(value, &line)?;
                for (acc, c) in color_correction.iter_mut().zip(c) {
                    *acc *= c;
                }
            }
            "PRIMARIES" => primaries = Some(parse_floats::<8>(value, &line)?),
            "SOFTWARE" => software = Some(value.trim().to_owned()),
            _ => {}
        }
    }
    // Products of many lines may overflow or vanish (EXPOSURE=1e300 twice), and a zero
    // COLORCORR factor cannot be undone: both make the file's values meaningless.
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !positive(exposure) {
        return Err(RgbeDecodeError::BadHeaderProduct {
            key: "EXPOSURE",
            value: exposure,
        }
        .into());
    }
    if let Some(&c) = color_correction.iter().find(|&&c| !positive(c)) {
        return Err(RgbeDecodeError::BadHeaderProduct {
            key: "COLORCORR",
            value: c,
        }
        .into());
    }
    let resolution = read_line(reader, &mut budget, &mut consumed)?;
    let (orientation, width, height) = parse_resolution(&resolution)?;
    Ok(RgbeHeader {
        width,
        height,
        orientation,
        pixel_format,
        exposure,
        color_correction,
        primaries,
        primaries_converted: false,
        software,
    })
}

/// Reads one scanline of `buf.len()` pixels: new RLE if it starts with `2 2 hi lo` and has a
/// length in 8..=32767, flat or old RLE otherwise (Radiance `freadcolrs`).
fn read_scanline<R: Read + ?Sized>(
    reader: &mut R,
    buf: &mut [[u8; 4]],
    scanline: u32,
) -> Result<(), ImageError> {
    let len = buf.len();
    if !RLE_WIDTHS.contains(&len) {
        return read_old_scanline(reader, buf, None, scanline);
    }
    let mut first = [0u8; 4];
    reader.read_exact(&mut first)?;
    if first[0] != 2 || first[1] != 2 || first[2] & 0x80 != 0 {
        return read_old_scanline(reader, buf, Some(first), scanline);
    }
    let declared = (usize::from(first[2]) << 8) | usize::from(first[3]);
    if declared != len {
        return Err(RgbeDecodeError::ScanlineLength {
            scanline,
            declared,
            expected: len,
        }
        .into());
    }
    let mut literal = [0u8; 128];
    for channel in 0..4 {
        let mut at = 0;
        while at < len {
            let mut code = [0u8; 1];
            reader.read_exact(&mut code)?;
            let (count, run) = if code[0] > 128 {
                (usize::from(code[0] - 128), true)
            } else {
                (usize::from(code[0]), false)
            };
            if count == 0 {
                return Err(RgbeDecodeError::RleZeroLength {
                    scanline,
                    channel,
                    at,
                }
                .into());
            }
            if at + count > len {
                return Err(RgbeDecodeError::RleOverrun {
                    scanline,
                    channel,
                    count,
                    at,
                    len,
                }
                .into());
            }
            let bytes = &mut literal[..count];
            if run {
                let mut value = [0u8; 1];
                reader.read_exact(&mut value)?;
                bytes.fill(value[0]);
            } else {
                reader.read_exact(bytes)?;
            }
            for (pixel, &b) in buf[at..at + count].iter_mut().zip(bytes.iter()) {
                pixel[channel] = b;
            }
            at += count;
        }
    }
    Ok(())
}

/// Flat pixels, where `1 1 1 n` repeats the previous pixel `n · 256^k` times, `k` the
/// number of repeat codes directly before (Radiance `oldreadcolrs`).
fn read_old_scanline<R: Read + ?Sized>(
    reader: &mut R,
    buf: &mut [[u8; 4]],
    mut pending: Option<[u8; 4]>,
    scanline: u32,
) -> Result<(), ImageError> {
    let len = buf.len();
    let mut at = 0;
    let mut shift = 0u32;
    while at < len {
        let pixel = match pending.take() {
            Some(p) => p,
            None => {
                let mut p = [0u8; 4];
                reader.read_exact(&mut p)?;
                p
            }
        };
        if pixel[..3] != [1, 1, 1] {
            buf[at] = pixel;
            at += 1;
            shift = 0;
            continue;
        }
        let bad = |why| RgbeDecodeError::BadRepeat { scanline, at, why };
        if at == 0 {
            return Err(bad("has no previous pixel").into());
        }
        if shift > 24 {
            return Err(bad("follows too many repeat codes").into());
        }
        let count = u64::from(pixel[3]) << shift;
        if count == 0 {
            return Err(bad("repeats zero times").into());
        }
        if count > (len - at) as u64 {
            return Err(RgbeDecodeError::RepeatOverrun {
                scanline,
                count,
                at,
                len,
            }
            .into());
        }
        let previous = buf[at - 1];
        let count = count as usize;
        buf[at..at + count].fill(previous);
        at += count;
        shift += 8;
    }
    Ok(())
}

/// One component value from its mantissa and the shared exponent byte.
fn component(mantissa: u8, exponent: u8, decode: RgbeDecode) -> f32 {
    if exponent == 0 {
        return 0.0;
    }
    // 2^(E − 128 − 8): the /256 folded into the exponent; exact in f64.
    let scale = f64::from_bits(((i64::from(exponent) - 136 + 1023) as u64) << 52);
    let m = f64::from(mantissa);
    let value = match decode {
        RgbeDecode::Lecture => (m + 0.5) * scale,
        RgbeDecode::Plain => m * scale,
    };
    value as f32
}

/// Decodes a linear RGB pixel.
pub(crate) fn decode_pixel(p: [u8; 4], decode: RgbeDecode) -> [f32; 3] {
    [
        component(p[0], p[3], decode),
        component(p[1], p[3], decode),
        component(p[2], p[3], decode),
    ]
}

/// Decodes a Radiance RGBE file into a top-row-first linear image and its header.
///
/// The declared size is checked against `limits` before anything is allocated. XYZE pixels
/// are converted to linear Rec.709 (see the module documentation).
pub fn decode_rgbe<R: BufRead + ?Sized>(
    reader: &mut R,
    limits: &Limits,
    decode: RgbeDecode,
) -> Result<(RgbImage, RgbeHeader), ImageError> {
    let mut header = read_header(reader)?;
    let to_rgb = match header.pixel_format {
        RgbePixelFormat::Rgbe => {
            let matrix = super::primaries::to_rec709(&header)?;
            header.primaries_converted = matrix.is_some();
            matrix
        }
        RgbePixelFormat::Xyze => Some(heliodon_color::xyz_to_srgb_exact()),
    };
    let (width, height) = (header.width, header.height);
    let mut image = RgbImage::try_new(width, height, limits)?;
    let o = header.orientation;
    let (scanlines, scan_len) = match o.major_axis {
        RgbeAxis::Y => (height, width),
        RgbeAxis::X => (width, height),
    };
    let mut buf = vec![[0u8; 4]; scan_len as usize];
    for i in 0..scanlines {
        read_scanline(reader, &mut buf, i).map_err(|e| match e {
            ImageError::Io(io) if io.kind() == ErrorKind::UnexpectedEof => {
                RgbeDecodeError::Truncated {
                    scanline: i,
                    scanlines,
                }
                .into()
            }
            other => other,
        })?;
        for (j, &pixel) in (0..scan_len).zip(buf.iter()) {
            // '-Y' runs top to bottom (row 0 first), '+X' left to right.
            let (x, y) = match o.major_axis {
                RgbeAxis::Y => (
                    if o.minor_increasing { j } else { width - 1 - j },
                    if o.major_increasing {
                        height - 1 - i
                    } else {
                        i
                    },
                ),
                RgbeAxis::X => (
                    if o.major_increasing { i } else { width - 1 - i },
                    if o.minor_increasing {
                        height - 1 - j
                    } else {
                        j
                    },
                ),
            };
            let value = decode_pixel(pixel, decode);
            let rgb = match &to_rgb {
                None => value,
                Some(m) => {
                    let rgb = m.mul_vec(value.map(f64::from)).map(|v| v as f32);
                    if !rgb.iter().all(|v| v.is_finite()) {
                        return Err(RgbeDecodeError::NonFiniteConversion { x, y, rgb }.into());
                    }
                    rgb
                }
            };
            image.set(x, y, rgb);
        }
    }
    Ok((image, header))
}

#[cfg(test)]
mod tests {
    use super::super::encoder::{encode_pixel, encode_rgbe, encode_scanline};
    use super::super::RgbeEncodeOptions;
    use super::*;
    use std::io::Cursor;

    const HEADER: &[u8] = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n";

    fn decode(bytes: &[u8], decode: RgbeDecode) -> Result<(RgbImage, RgbeHeader), ImageError> {
        decode_rgbe(&mut Cursor::new(bytes), &Limits::default(), decode)
    }

    fn file(resolution: &str, data: &[u8]) -> Vec<u8> {
        let mut f = HEADER.to_vec();
        f.extend_from_slice(resolution.as_bytes());
        f.push(b'\n');
        f.extend_from_slice(data);
        f
    }

    /// Deterministic pseudo-random numbers in [0, 1) (64-bit LCG, Knuth MMIX constants).
    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn round_trip_within_relative_precision() {
        let (w, h) = (40, 5);
        let mut image = RgbImage::new(w, h);
        let mut state = 1;
        for v in image.data_mut() {
            // Log-uniform over 1e-30 .. 1e30.
            *v = 10f64.powf(-30.0 + 60.0 * lcg(&mut state)) as f32;
        }
        let mut bytes = Vec::new();
        encode_rgbe(&mut bytes, &image, &RgbeEncodeOptions::default()).unwrap();
        let (back, header) = decode(&bytes, RgbeDecode::Lecture).unwrap();
        assert_eq!((header.width, header.height), (w, h));
        for (a, b) in image.pixels().zip(back.pixels()) {
            // Shared exponent: each component is accurate to 1/128 of the pixel's largest
            // component (Ward 1991: 1% relative accuracy of the brightest primary).
            let max = a[0].max(a[1]).max(a[2]) as f64;
            for c in 0..3 {
                let err = (a[c] as f64 - b[c] as f64).abs() / max;
                assert!(err < 1.0 / 128.0, "{a:?} vs {b:?}");
            }
        }
    }

    #[test]
    fn rle_bytes_round_trip_exactly() {
        // Scanlines with runs, literals, a run of 127+ and noise, width 300.
        let width = 300;
        let mut state = 7;
        let mut image = RgbImage::new(width, 3);
        for x in 0..width {
            image.set(x, 0, [1.0, 0.5, 0.25]);
            let n = lcg(&mut state) as f32;
            image.set(x, 1, [n, 2.0 * n, if x % 5 == 0 { 3.0 } else { 0.1 }]);
            image.set(x, 2, [(x / 4) as f32, 0.0, 1e-3]);
        }
        let mut first = Vec::new();
        encode_rgbe(&mut first, &image, &RgbeEncodeOptions::default()).unwrap();
        let (decoded, _) = decode(&first, RgbeDecode::Plain).unwrap();
        let mut second = Vec::new();
        encode_rgbe(&mut second, &decoded, &RgbeEncodeOptions::default()).unwrap();
        assert_eq!(first, second);
        // And the decoded pixels are exactly the encoded bytes.
        for y in 0..3 {
            for x in 0..width {
                let p = encode_pixel(image.get(x, y));
                assert_eq!(encode_pixel(decoded.get(x, y)), p);
            }
        }
    }

    #[test]
    fn hand_built_rle_file() {
        // One scanline of 8 pixels: R run of 8 × 128, G literal 0..=7, B run of 8 × 64,
        // E run of 8 × 129 (2^(129−128) = 2).
        let mut data = vec![2, 2, 0, 8];
        data.extend_from_slice(&[128 + 8, 128]);
        data.push(8);
        data.extend(0..8u8);
        data.extend_from_slice(&[128 + 8, 64, 128 + 8, 129]);
        let (image, _) = decode(&file("-Y 1 +X 8", &data), RgbeDecode::Plain).unwrap();
        for x in 0..8 {
            // m/256 · 2: R = 128/128 = 1, G = x/128, B = 64/128.
            assert_eq!(image.get(x, 0), [1.0, x as f32 / 128.0, 0.5]);
        }
        let (image, _) = decode(&file("-Y 1 +X 8", &data), RgbeDecode::Lecture).unwrap();
        // (m + 0.5)/256 · 2.
        assert_eq!(image.get(3, 0), [128.5 / 128.0, 3.5 / 128.0, 64.5 / 128.0]);
    }

    #[test]
    fn old_style_rle_file() {
        // Width 300: pixel P, repeat 43 (1 1 1 43), then repeat 1 · 256 (shift 8): 300 pixels.
        let p = [128, 64, 32, 129];
        let mut data = p.to_vec();
        data.extend_from_slice(&[1, 1, 1, 43, 1, 1, 1, 1]);
        // Second scanline: flat, alternating Q and black.
        let q = [10, 20, 30, 130];
        for x in 0..300 {
            data.extend_from_slice(if x % 2 == 0 { &q } else { &[0, 0, 0, 0] });
        }
        let (image, _) = decode(&file("-Y 2 +X 300", &data), RgbeDecode::Plain).unwrap();
        for x in 0..300 {
            assert_eq!(image.get(x, 0), [1.0, 0.5, 0.25]);
            // Q: m/256 · 2² = m/64.
            let expected = if x % 2 == 0 {
                [10.0 / 64.0, 20.0 / 64.0, 30.0 / 64.0]
            } else {
                [0.0; 3]
            };
            assert_eq!(image.get(x, 1), expected);
        }
    }

    #[test]
    fn plain_and_lecture_differ_by_half_a_step() {
        for e in [1u8, 100, 128, 136, 200, 255] {
            for m in [0u8, 1, 127, 255] {
                let lecture = component(m, e, RgbeDecode::Lecture) as f64;
                let plain = component(m, e, RgbeDecode::Plain) as f64;
                // 0.5/256 · 2^(E−128), exact in f64.
                let step = 0.5 / 256.0 * 2f64.powi(i32::from(e) - 128);
                assert_eq!(lecture - plain, step, "m {m} E {e}");
            }
        }
        assert_eq!(component(200, 0, RgbeDecode::Lecture), 0.0);
    }

    #[test]
    fn all_eight_orientations() {
        // A 3×2 image with distinct pixels p(x, y) = 16·(y·3 + x + 1)/256 · 2^0 (E = 128).
        let value = |x: u32, y: u32| [16 * (y as u8 * 3 + x as u8 + 1), 0, 0, 128];
        let (w, h) = (3u32, 2u32);
        for (line, scans_y, major_inc, minor_inc) in [
            ("-Y 2 +X 3", true, false, true),
            ("-Y 2 -X 3", true, false, false),
            ("+Y 2 +X 3", true, true, true),
            ("+Y 2 -X 3", true, true, false),
            ("+X 3 -Y 2", false, true, false),
            ("+X 3 +Y 2", false, true, true),
            ("-X 3 -Y 2", false, false, false),
            ("-X 3 +Y 2", false, false, true),
        ] {
            // Write the pixels in the scan order the line describes ("+Y" runs upwards,
            // i.e. from the bottom row; "-X" from the right column).
            let mut data = Vec::new();
            let (n_major, n_minor) = if scans_y { (h, w) } else { (w, h) };
            for i in 0..n_major {
                for j in 0..n_minor {
                    let (x, y) = if scans_y {
                        (
                            if minor_inc { j } else { w - 1 - j },
                            if major_inc { h - 1 - i } else { i },
                        )
                    } else {
                        (
                            if major_inc { i } else { w - 1 - i },
                            if minor_inc { h - 1 - j } else { j },
                        )
                    };
                    data.extend_from_slice(&value(x, y));
                }
            }
            let (image, header) = decode(&file(line, &data), RgbeDecode::Plain).unwrap();
            assert_eq!((header.width, header.height), (w, h), "{line}");
            for y in 0..h {
                for x in 0..w {
                    let m = f32::from(value(x, y)[0]);
                    assert_eq!(image.get(x, y), [m / 256.0, 0.0, 0.0], "{line} ({x}, {y})");
                }
            }
        }
    }

    #[test]
    fn header_values_are_reported() {
        let text = b"#?RADIANCE\n# a comment\nFORMAT=32-bit_rle_rgbe\nEXPOSURE=2\nEXPOSURE=0.25\n\
COLORCORR=1 2 3\nPRIMARIES=0.64 0.33 0.3 0.6 0.15 0.06 0.3127 0.329\nSOFTWARE=test 1\n\n-Y 1 +X 1\n\
\x80\x40\x20\x81";
        let (image, header) = decode(text, RgbeDecode::Plain).unwrap();
        assert_eq!(header.exposure, 0.5);
        assert_eq!(header.color_correction, [1.0, 2.0, 3.0]);
        assert_eq!(header.primaries.unwrap()[6], 0.3127);
        assert_eq!(header.software.as_deref(), Some("test 1"));
        // EXPOSURE is not applied.
        assert_eq!(image.get(0, 0), [1.0, 0.5, 0.25]);
    }

    #[test]
    fn xyze_is_converted_to_rec709() {
        // XYZ of the D65 white with Y = 1 (x, y = 0.3127, 0.3290): X = 0.950455, Z = 1.089057.
        // Encoded by hand with E = 129 (2^1): mantissas ⌊X · 128⌋ = 121, 128, ⌊Z · 128⌋ = 139.
        let text = b"#?RADIANCE\nFORMAT=32-bit_rle_xyze\n\n-Y 1 +X 1\n\x79\x80\x8b\x81";
        let header = read_header(&mut Cursor::new(&text[..])).unwrap();
        assert_eq!(header.pixel_format, RgbePixelFormat::Xyze);
        let (image, _) = decode(text, RgbeDecode::Plain).unwrap();
        // Plain decode gives XYZ = (121, 128, 139)/128; D65 white maps to equal RGB, so the
        // result is close to (1, 1, 1), off by the quantisation of X and Z (< 1/128).
        let rgb = image.get(0, 0);
        for c in rgb {
            assert!((c - 1.0).abs() < 0.02, "{rgb:?}");
        }
        // The exact conversion of the decoded XYZ with heliodon-color's matrix.
        let xyz = [121.0 / 128.0, 1.0, 139.0 / 128.0];
        let expected = heliodon_color::xyz_to_srgb_exact().mul_vec(xyz);
        for c in 0..3 {
            assert!((f64::from(rgb[c]) - expected[c]).abs() < 1e-6);
        }
    }

    #[test]
    fn malformed_files_are_errors() {
        let mut good = Vec::new();
        let mut image = RgbImage::new(16, 2);
        image.data_mut().fill(0.3);
        encode_rgbe(&mut good, &image, &RgbeEncodeOptions::default()).unwrap();
        assert!(decode(&good, RgbeDecode::Plain).is_ok());
        // Every truncation is an error, never a panic.
        for cut in 0..good.len() {
            assert!(
                decode(&good[..cut], RgbeDecode::Plain).is_err(),
                "cut {cut}"
            );
        }
        let cases: Vec<(&str, Vec<u8>)> = vec![
            (
                "garbage",
                b"\x00\xffGIF89a not a radiance file\n\n".to_vec(),
            ),
            ("no newline", vec![b'#'; 100_000]),
            ("bad resolution", file("-Y 2 +Y 3", &[])),
            ("text resolution", file("-Y two +X 3", &[])),
            ("empty", file("-Y 0 +X 3", &[])),
            ("huge", file("-Y 100000000 +X 100000000", &[0; 64])),
            ("overflowing number", file("-Y 99999999999 +X 2", &[])),
            (
                "bad exposure",
                b"#?RADIANCE\nEXPOSURE=-1\n\n-Y 1 +X 1\n\0\0\0\0".to_vec(),
            ),
            (
                "unknown format",
                b"#?RADIANCE\nFORMAT=jpeg\n\n-Y 1 +X 1\n\0\0\0\0".to_vec(),
            ),
            // RLE header length 9 for an 8-pixel scanline.
            ("wrong length", file("-Y 1 +X 8", &[2, 2, 0, 9])),
            // A run of 9 in an 8-pixel scanline.
            ("overlong run", file("-Y 1 +X 8", &[2, 2, 0, 8, 128 + 9, 0])),
            // A literal of 9.
            (
                "overlong literal",
                file("-Y 1 +X 8", &[2, 2, 0, 8, 9, 0, 0, 0, 0, 0, 0, 0, 0, 0]),
            ),
            ("zero-length code", file("-Y 1 +X 8", &[2, 2, 0, 8, 0])),
            ("zero-length run", file("-Y 1 +X 8", &[2, 2, 0, 8, 128, 5])),
            ("repeat first", file("-Y 1 +X 3", &[1, 1, 1, 2])),
            (
                "repeat overrun",
                file("-Y 1 +X 3", &[5, 5, 5, 130, 1, 1, 1, 3]),
            ),
            (
                "repeat zero",
                file("-Y 1 +X 3", &[5, 5, 5, 130, 1, 1, 1, 0, 5, 5, 5, 130]),
            ),
        ];
        for (name, bytes) in cases {
            let result = decode(&bytes, RgbeDecode::Plain);
            assert!(result.is_err(), "{name} decoded");
        }
        let err = decode(&file("-Y 100000000 +X 100000000", &[]), RgbeDecode::Plain).unwrap_err();
        assert!(matches!(err, ImageError::Limits { .. }), "{err}");
        let err = decode(
            &file("-Y 1 +X 8", &[2, 2, 0, 8, 128 + 9, 0]),
            RgbeDecode::Plain,
        )
        .unwrap_err();
        assert!(err.to_string().contains("overruns"), "{err}");
    }

    #[test]
    fn flat_scanlines_for_narrow_images() {
        let pixels = [[1, 2, 3, 130]; 5];
        let mut out = Vec::new();
        encode_scanline(&pixels, &mut out);
        assert_eq!(out.len(), 20);
        let (image, _) = decode(&file("-Y 1 +X 5", &out), RgbeDecode::Plain).unwrap();
        assert_eq!(image.get(4, 0), [1.0 / 64.0, 2.0 / 64.0, 3.0 / 64.0]);
    }

    #[test]
    fn pmndrs_sky_matches_opencv() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../../shared/data/hdri/pmndrs_sky_512x256.hdr"
        );
        let Ok(bytes) = std::fs::read(path) else {
            eprintln!("SKIPPED pmndrs_sky_matches_opencv: {path} not found");
            return;
        };
        let (image, header) = decode(&bytes, RgbeDecode::Plain).unwrap();
        assert_eq!((header.width, header.height), (512, 256));
        // Reference: OpenCV 5.1.0 `cv2.imread(path, cv2.IMREAD_UNCHANGED)` (plain m/256·2^(E−128)
        // decode, BGR reordered to RGB), statistics over float64 copies of the samples.
        let reference_min = [0.0, 0.0, 0.0];
        let reference_max = [22656.0, 22656.0, 20224.0];
        let reference_mean = [0.7152624204754829, 0.7622648738324642, 0.867605596780777];
        for c in 0..3 {
            let values = image
                .data()
                .iter()
                .skip(c)
                .step_by(3)
                .map(|&v| f64::from(v));
            let (min, max, sum) = values.fold((f64::MAX, f64::MIN, 0.0), |(lo, hi, s), v| {
                (lo.min(v), hi.max(v), s + v)
            });
            let mean = sum / (512.0 * 256.0);
            assert_eq!(min, reference_min[c]);
            assert_eq!(max, reference_max[c]);
            assert!(
                (mean - reference_mean[c]).abs() < 1e-9 * reference_mean[c],
                "{mean}"
            );
        }
        // Three pixels from the same reader at (x, y) = (0, 0), (100, 37), (511, 255); its values
        // are exact multiples of 2^-17 (e.g. 0.123046875 = 16128 / 2^17).
        let exact = |v: [f32; 3]| v.map(|m| m / 131_072.0);
        assert_eq!(image.get(0, 0), exact([16128.0, 23296.0, 42240.0]));
        assert_eq!(image.get(100, 37), exact([13056.0, 18432.0, 35072.0]));
        assert_eq!(image.get(511, 255), exact([18048.0, 19840.0, 26624.0]));

        // Re-encoding the lecture decode reproduces every RGBE pixel of the file (the
        // quantisation interval's centre encodes back to its own mantissa); checked also with
        // OpenCV reading the re-encoded file (maximum difference 0).
        let (lecture, _) = decode(&bytes, RgbeDecode::Lecture).unwrap();
        let mut encoded = Vec::new();
        encode_rgbe(&mut encoded, &lecture, &RgbeEncodeOptions::default()).unwrap();
        let (again, _) = decode(&encoded, RgbeDecode::Plain).unwrap();
        assert_eq!(again, image);
    }
}
