//! Round trips through the MP4 writer: encode, parse the boxes, decode with OpenH264's
//! decoder and compare with what went in.

mod support;

use std::path::Path;

use heliodon_video::{burn_label, Mp4Writer, VideoError, TIMESCALE};
use support::{be32, decode, frame, psnr};

fn label(k: u32) -> String {
    format!("2026-03-20 {:02}:44 +01:00", 6 + k)
}

/// A box: its type and its payload (after the 8-byte header).
fn boxes(data: &[u8]) -> Vec<([u8; 4], &[u8])> {
    let mut out = Vec::new();
    let mut rest = data;
    while rest.len() >= 8 {
        let size = u32::from_be_bytes(rest[..4].try_into().unwrap()) as usize;
        assert!(size >= 8 && size <= rest.len(), "box size {size}");
        out.push((rest[4..8].try_into().unwrap(), &rest[8..size]));
        rest = &rest[size..];
    }
    assert!(rest.is_empty(), "{} stray bytes", rest.len());
    out
}

fn child<'a>(data: &'a [u8], kind: &[u8; 4]) -> &'a [u8] {
    boxes(data)
        .into_iter()
        .find(|(k, _)| k == kind)
        .unwrap_or_else(|| panic!("no {} box", String::from_utf8_lossy(kind)))
        .1
}

fn write(path: &Path, width: u32, height: u32, fps: f64, frames: u32, labelled: bool) -> u64 {
    let mut video = Mp4Writer::create(path, width, height, fps).unwrap();
    for k in 0..frames {
        let text = if labelled { label(k) } else { String::new() };
        video.push_frame(&frame(width, height, k), &text).unwrap();
    }
    assert!(!path.exists(), "nothing is written before finish");
    video.finish().unwrap()
}

#[test]
fn frames_survive_the_round_trip_with_their_labels() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("day.mp4");
    let (w, h) = (160, 120);
    let size = write(&path, w, h, 4.0, 6, true);
    assert_eq!(std::fs::metadata(&path).unwrap().len(), size);
    let (dw, dh, decoded) = decode(&path);
    assert_eq!((dw, dh), (w, h));
    assert_eq!(decoded.len(), 6);
    // Scale 1 on 120 px: the label box is 2 · 3 + 8 = 14 px high, 26 · 8 + 6 = 214 px
    // wide (clipped at 160), white text on black.
    let box_rows = (h - 14 + 2)..(h - 2);
    for (k, rgb) in decoded.iter().enumerate() {
        let mut expected = frame(w, h, k as u32);
        burn_label(&mut expected, &label(k as u32));
        let quality = psnr(&expected, rgb, w, h);
        assert!(quality > 34.0, "frame {k}: PSNR {quality:.1} dB");
        let luma: Vec<u8> = box_rows
            .clone()
            .flat_map(|y| (3..150).map(move |x| rgb[((y * w + x) * 3 + 1) as usize]))
            .collect();
        let bright = luma.iter().filter(|&&v| v > 180).count();
        let dark = luma.iter().filter(|&&v| v < 50).count();
        assert!(bright > 200, "frame {k}: {bright} bright label pixels");
        assert!(dark > luma.len() / 2, "frame {k}: {dark} dark label pixels");
    }
    // Without a label the same corner is the textured ground, never black or white.
    let bare = dir.path().join("bare.mp4");
    write(&bare, w, h, 4.0, 2, false);
    let (_, _, decoded) = decode(&bare);
    for rgb in &decoded {
        let extreme = box_rows
            .clone()
            .flat_map(|y| (3..150).map(move |x| rgb[((y * w + x) * 3 + 1) as usize]))
            .filter(|&v| !(50..=180).contains(&v))
            .count();
        assert_eq!(extreme, 0);
    }
}

#[test]
fn boxes_durations_and_even_sizes() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("odd.mp4");
    // 101 × 61 is cropped to 100 × 60; 7 frames at 3 fps last 7/3 s.
    write(&path, 101, 61, 3.0, 7, true);
    let data = std::fs::read(&path).unwrap();
    let top: Vec<[u8; 4]> = boxes(&data).iter().map(|(k, _)| *k).collect();
    assert_eq!(top, [*b"ftyp", *b"mdat", *b"moov"]);
    assert_eq!(&child(&data, b"ftyp")[..4], b"isom");
    let moov = child(&data, b"moov");
    let mvhd = child(moov, b"mvhd");
    assert_eq!(mvhd[0], 0, "version 0");
    assert_eq!(be32(mvhd, 12), TIMESCALE);
    assert_eq!(be32(mvhd, 16), 7 * TIMESCALE / 3);
    let trak = child(moov, b"trak");
    let tkhd = child(trak, b"tkhd");
    assert_eq!(
        be32(tkhd, 20),
        7 * TIMESCALE / 3,
        "track duration, movie ticks"
    );
    // Width and height in 16.16 fixed point at the end of tkhd.
    assert_eq!(be32(tkhd, tkhd.len() - 8) >> 16, 100);
    assert_eq!(be32(tkhd, tkhd.len() - 4) >> 16, 60);
    let mdia = child(trak, b"mdia");
    let mdhd = child(mdia, b"mdhd");
    assert_eq!(be32(mdhd, 12), TIMESCALE);
    assert_eq!(be32(mdhd, 16), 7 * TIMESCALE / 3);
    assert_eq!(&child(mdia, b"hdlr")[8..12], b"vide");
    let stbl = child(child(mdia, b"minf"), b"stbl");
    // stsd: version/flags, entry count, then the avc1 sample entry.
    let stsd = child(stbl, b"stsd");
    assert_eq!(be32(stsd, 4), 1);
    let entries = boxes(&stsd[8..]);
    assert_eq!(entries[0].0, *b"avc1");
    let avc1 = entries[0].1;
    assert_eq!(u16::from_be_bytes([avc1[24], avc1[25]]), 100);
    assert_eq!(u16::from_be_bytes([avc1[26], avc1[27]]), 60);
    // avcC after the 78 bytes of the visual sample entry: version 1, profile, 4-byte
    // lengths, one SPS (NAL type 7), one PPS (type 8).
    let avcc = child(&avc1[78..], b"avcC");
    assert_eq!(avcc[0], 1);
    assert_eq!(avcc[1], 66, "Baseline profile");
    assert_eq!(avcc[4] & 3, 3, "4-byte NAL lengths");
    assert_eq!(avcc[5] & 0x1f, 1);
    let sps_len = usize::from(u16::from_be_bytes([avcc[6], avcc[7]]));
    assert_eq!(avcc[8] & 0x1f, 7);
    assert_eq!(avcc[8 + sps_len], 1);
    assert_eq!(avcc[8 + sps_len + 3] & 0x1f, 8);
    // Every frame a sample, each lasting 30 000 ticks (1/3 s): one stts run.
    let stts = child(stbl, b"stts");
    assert_eq!(
        (be32(stts, 4), be32(stts, 8), be32(stts, 12)),
        (1, 7, 30_000)
    );
    assert_eq!(be32(child(stbl, b"stsz"), 8), 7);
    // The first sample is a sync sample (IDR).
    let stss = child(stbl, b"stss");
    assert_eq!(be32(stss, 8), 1);
    let (w, h, decoded) = decode(&path);
    assert_eq!((w, h, decoded.len()), (100, 60, 7));
}

#[test]
fn bad_input_is_refused_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.mp4");
    assert!(matches!(
        Mp4Writer::create(&path, 15, 100, 4.0),
        Err(VideoError::InvalidSize { .. })
    ));
    assert!(matches!(
        Mp4Writer::create(&path, 8192, 100, 4.0),
        Err(VideoError::InvalidSize { .. })
    ));
    for fps in [0.0, -1.0, f64::NAN, f64::INFINITY, 1000.0] {
        assert!(matches!(
            Mp4Writer::create(&path, 64, 64, fps),
            Err(VideoError::InvalidFps { .. })
        ));
    }
    let mut video = Mp4Writer::create(&path, 64, 48, 4.0).unwrap();
    let err = video.push_frame(&frame(64, 40, 0), "").unwrap_err();
    assert!(
        matches!(err, VideoError::FrameSize { height: 40, .. }),
        "{err}"
    );
    let mut linear = frame(64, 48, 0);
    linear.set(3, 0, [2.5, 0.0, 0.0]);
    let err = video.push_frame(&linear, "").unwrap_err();
    assert!(
        matches!(err, VideoError::BadSample { index: 9, .. }),
        "{err}"
    );
    assert_eq!(video.frame_count(), 0);
    assert!(matches!(video.finish(), Err(VideoError::NoFrames)));
    // A writer dropped before finish leaves no file either.
    let mut video = Mp4Writer::create(&path, 64, 48, 4.0).unwrap();
    video.push_frame(&frame(64, 48, 0), "x").unwrap();
    drop(video);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}
