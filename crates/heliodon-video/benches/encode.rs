//! Encoder speed, size and quality at 480 × 360: `cargo bench -p heliodon-video`.
//!
//! Two inputs of 24 frames at 12 fps: the tests' synthetic day (a sky gradient, a moving
//! sun, a textured ground) and a pan across the docs' tone-mapped sunrise panorama
//! (docs/images/hdr-merged-reinhard2002.png, 8 px a frame: real texture). For each, the median
//! over 5 runs of the wall time per frame of `push_frame` + `finish` (label burning, RGB →
//! YUV, H.264 encoding, muxing, the atomic write), the file size, and the PSNR of the
//! decoded frames against the labelled input (mean and worst). Prints one line per input.
//! `-- --keep DIR` keeps the two videos there (to check them with ffprobe or a browser).

#[path = "../tests/support/mod.rs"]
mod support;

use std::time::Instant;

use heliodon_image::{codec, Limits, PngTransfer, ReadOptions, RgbImage};
use heliodon_video::{burn_label, Mp4Writer};

const WIDTH: u32 = 480;
const HEIGHT: u32 = 360;
const FRAMES: u32 = 24;
const FPS: f64 = 12.0;
const RUNS: usize = 5;

fn label(k: u32) -> String {
    format!("2026-03-20 06:{:02} +01:00", 30 + k)
}

/// The `k`-th frame of a pan across `panorama`.
fn pan(panorama: &RgbImage, k: u32) -> RgbImage {
    let mut out = RgbImage::new(WIDTH, HEIGHT);
    for y in 0..HEIGHT {
        for x in 0..WIDTH {
            out.set(x, y, panorama.get(x + 8 * k, y + 80));
        }
    }
    out
}

fn main() {
    let panorama_path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../docs/images/hdr-merged-reinhard2002.png"
    );
    let options = ReadOptions {
        png: PngTransfer::Encoded,
        ..ReadOptions::default()
    };
    let panorama = codec::read_with(panorama_path, &Limits::default(), &options)
        .expect("the docs panorama")
        .image;
    let args: Vec<String> = std::env::args().collect();
    let keep = args
        .iter()
        .position(|a| a == "--keep")
        .and_then(|i| args.get(i + 1))
        .map(std::path::PathBuf::from);
    let dir = tempfile::tempdir().expect("a temporary folder");
    type Input<'a> = (&'a str, Box<dyn Fn(u32) -> RgbImage + 'a>);
    let inputs: [Input; 2] = [
        (
            "synthetic day",
            Box::new(|k| support::frame(WIDTH, HEIGHT, k)),
        ),
        ("panorama pan", Box::new(|k| pan(&panorama, k))),
    ];
    for (name, make) in inputs {
        let path = keep
            .as_deref()
            .unwrap_or(dir.path())
            .join(format!("{}.mp4", name.replace(' ', "-")));
        let frames: Vec<RgbImage> = (0..FRAMES).map(&make).collect();
        let mut times = Vec::new();
        let mut size = 0;
        for _ in 0..RUNS {
            let start = Instant::now();
            let mut video = Mp4Writer::create(&path, WIDTH, HEIGHT, FPS).expect("writer");
            for (k, f) in frames.iter().enumerate() {
                video.push_frame(f, &label(k as u32)).expect("frame");
            }
            size = video.finish().expect("finish");
            times.push(start.elapsed().as_secs_f64() / f64::from(FRAMES));
        }
        times.sort_by(f64::total_cmp);
        let (_, _, decoded) = support::decode(&path);
        let psnrs: Vec<f64> = decoded
            .iter()
            .zip(&frames)
            .enumerate()
            .map(|(k, (rgb, f))| {
                let mut expected = f.clone();
                burn_label(&mut expected, &label(k as u32));
                support::psnr(&expected, rgb, WIDTH, HEIGHT)
            })
            .collect();
        let mean = psnrs.iter().sum::<f64>() / psnrs.len() as f64;
        let worst = psnrs.iter().copied().fold(f64::INFINITY, f64::min);
        println!(
            "{name}: {WIDTH}x{HEIGHT}, {FRAMES} frames at {FPS} fps: median {:.2} ms/frame \
             (min {:.2}, max {:.2}, {RUNS} runs), {size} bytes ({:.1} kB/frame), \
             PSNR mean {mean:.2} dB, worst {worst:.2} dB ({} frames decoded)",
            1e3 * times[RUNS / 2],
            1e3 * times[0],
            1e3 * times[RUNS - 1],
            size as f64 / f64::from(FRAMES) / 1e3,
            decoded.len()
        );
    }
}
