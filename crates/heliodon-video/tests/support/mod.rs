//! Shared by the tests and the benchmark: test frames, decoding an MP4 back with
//! OpenH264's decoder, PSNR.

use std::path::Path;

use heliodon_image::RgbImage;
use openh264::decoder::Decoder;
use openh264::formats::YUVSource;
use openh264::OpenH264API;

/// A day-like frame `k`: a sky gradient, a sun disc moving right and rising, a textured
/// ground; display values in [0, 1].
pub fn frame(width: u32, height: u32, k: u32) -> RgbImage {
    let mut image = RgbImage::new(width, height);
    let horizon = f64::from(height) * 0.6;
    let (sun_x, sun_y) = (
        f64::from(width) * (0.2 + 0.1 * f64::from(k)),
        horizon - 10.0 - 8.0 * f64::from(k),
    );
    for y in 0..height {
        for x in 0..width {
            let (fx, fy) = (f64::from(x), f64::from(y));
            let rgb = if fy < horizon {
                let t = fy / horizon;
                let sun = (-((fx - sun_x).powi(2) + (fy - sun_y).powi(2)) / 200.0).exp();
                [
                    0.35 + 0.4 * t + 0.6 * sun,
                    0.5 + 0.2 * t + 0.5 * sun,
                    0.85 - 0.2 * t + 0.2 * sun,
                ]
            } else {
                let texture = 0.08 * ((0.3 * fx).sin() * (0.45 * fy).cos());
                [0.3 + texture, 0.28 + texture, 0.2 + texture]
            };
            image.set(x, y, rgb.map(|v| v.clamp(0.0, 1.0) as f32));
        }
    }
    image
}

pub fn be32(data: &[u8], at: usize) -> u32 {
    u32::from_be_bytes(data[at..at + 4].try_into().unwrap())
}

/// Decodes every sample of the file's video track to RGB bytes with OpenH264's decoder:
/// the avcC parameter sets, then each sample's length-prefixed NAL units, as Annex B.
pub fn decode(path: &Path) -> (u32, u32, Vec<Vec<u8>>) {
    let bytes = std::fs::read(path).unwrap();
    let size = bytes.len() as u64;
    let mut reader = mp4::Mp4Reader::read_header(std::io::Cursor::new(bytes), size).unwrap();
    let track = reader.tracks().get(&1).unwrap();
    let (w, h) = (u32::from(track.width()), u32::from(track.height()));
    let mut stream = Vec::new();
    for set in [
        track.sequence_parameter_set().unwrap(),
        track.picture_parameter_set().unwrap(),
    ] {
        stream.extend_from_slice(&[0, 0, 0, 1]);
        stream.extend_from_slice(set);
    }
    let count = track.sample_count();
    let mut decoder = Decoder::with_api_config(
        OpenH264API::from_source(),
        openh264::decoder::DecoderConfig::new(),
    )
    .unwrap();
    let mut frames = Vec::new();
    for i in 1..=count {
        let sample = reader.read_sample(1, i).unwrap().unwrap();
        let mut at = 0;
        while at < sample.bytes.len() {
            let n = be32(&sample.bytes, at) as usize;
            stream.extend_from_slice(&[0, 0, 0, 1]);
            stream.extend_from_slice(&sample.bytes[at + 4..at + 4 + n]);
            at += 4 + n;
        }
        if let Some(yuv) = decoder.decode(&stream).unwrap() {
            assert_eq!(yuv.dimensions(), (w as usize, h as usize));
            let mut rgb = vec![0; (w * h * 3) as usize];
            yuv.write_rgb8(&mut rgb);
            frames.push(rgb);
        }
        stream.clear();
    }
    for yuv in decoder.flush_remaining().unwrap() {
        let mut rgb = vec![0; (w * h * 3) as usize];
        yuv.write_rgb8(&mut rgb);
        frames.push(rgb);
    }
    (w, h, frames)
}

/// PSNR (dB) of 8-bit `decoded` against the top-left `w × h` of `reference`.
pub fn psnr(reference: &RgbImage, decoded: &[u8], w: u32, h: u32) -> f64 {
    let mut sum = 0.0;
    for y in 0..h {
        for x in 0..w {
            let r = reference.get(x, y);
            for c in 0..3 {
                let d = f64::from(decoded[((y * w + x) * 3 + c as u32) as usize])
                    - (f64::from(r[c]) * 255.0).round();
                sum += d * d;
            }
        }
    }
    let mse = sum / f64::from(w * h * 3);
    10.0 * (255.0f64.powi(2) / mse).log10()
}
