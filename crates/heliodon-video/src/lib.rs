//! H.264 video in MP4 for heliodon sequences, encoded in-process: no system ffmpeg.
//!
//! [`Mp4Writer`] takes display-referred frames (a tone mapper's output: sRGB-encoded values in
//! [0, 1], as written to PNG), burns a label (e.g. the local time) into each, encodes them
//! with OpenH264 (Cisco's encoder, built from the source bundled in the `openh264` crate,
//! BSD-2-Clause) and muxes them with the `mp4` crate into an MP4 a browser plays:
//!
//! - H.264 Constrained Baseline profile, 4:2:0 (`yuv420p`), limited range, BT.601 matrix
//!   (what OpenH264's RGB → YUV conversion computes, and what the stream's VUI says), sRGB
//!   primaries and transfer;
//! - even dimensions, as 4:2:0 needs: an odd last column or row is cropped (dropped), so a
//!   1001 × 601 sequence gives a 1000 × 600 video;
//! - the SPS and PPS in the `avcC` box of the `avc1` sample entry, samples as 4-byte
//!   length-prefixed NAL units (ISO/IEC 14496-15 §5.3);
//! - one timescale (90 kHz) for movie and track; frame `i` starts at `round(i · 90000 /
//!   fps)` ticks, so the durations add up to `frames / fps` seconds exactly to the tick;
//! - an IDR frame every second (seeking), no skipped frames, no rate control: every frame at
//!   OpenH264's base quantiser, QP 26 (a day sequence's frames differ much and are few, so a
//!   constant quality suits it better than a bitrate; the encoder also warns on stderr when
//!   rate control runs without frame skipping, and nothing below the CLI prints). About
//!   41 dB PSNR and 0.9 kB a frame on a smooth synthetic day, 35 dB and 2 kB a frame on a
//!   detailed panorama, at 480 × 360 (`cargo bench -p heliodon-video`).
//!
//! The encoded stream stays in memory (tens of kB per 480 × 360 frame) until
//! [`Mp4Writer::finish`] writes the file atomically (a temporary file beside it, renamed:
//! [`heliodon_image::write_atomic`]); a writer dropped without `finish` writes nothing.
//! The `moov` box follows the `mdat` (no "fast start"): browsers play such files from disk
//! or any server that answers range requests.
//!
//! ```no_run
//! use heliodon_image::RgbImage;
//! use heliodon_video::Mp4Writer;
//! let mut video = Mp4Writer::create("day.mp4", 480, 360, 4.0)?;
//! for hour in 6..19 {
//!     let frame = RgbImage::new(480, 360); // a tone-mapped frame
//!     video.push_frame(&frame, &format!("2026-03-20 {hour:02}:00 +01:00"))?;
//! }
//! video.finish()?;
//! # Ok::<(), heliodon_video::VideoError>(())
//! ```

mod annexb;
mod label;
mod mp4_writer;

pub use label::{burn_label, label_size};
pub use mp4_writer::{Mp4Writer, MAX_FPS, MAX_HEIGHT, MAX_WIDTH, MIN_SIZE, TIMESCALE};

/// Something in writing a video failed; each variant names the problem and its numbers.
#[derive(Debug, thiserror::Error)]
pub enum VideoError {
    /// The video size is outside what is encoded.
    #[error("video size {width}×{height}: {reason}")]
    InvalidSize {
        /// Width asked for (px).
        width: u32,
        /// Height asked for (px).
        height: u32,
        /// Why it is refused.
        reason: &'static str,
    },
    /// The frame rate is not a positive number up to [`MAX_FPS`].
    #[error("frame rate {fps} fps: must be finite, above 0 and at most {max}", max = MAX_FPS)]
    InvalidFps {
        /// Frame rate asked for (frames per second).
        fps: f64,
    },
    /// A frame's size differs from the video's.
    #[error("frame {frame} is {width}×{height}, the video {expected_width}×{expected_height}")]
    FrameSize {
        /// Index of the frame (0-based).
        frame: u64,
        /// Its width (px).
        width: u32,
        /// Its height (px).
        height: u32,
        /// The video's width given to [`Mp4Writer::create`] (px).
        expected_width: u32,
        /// The video's height given to [`Mp4Writer::create`] (px).
        expected_height: u32,
    },
    /// A frame holds a sample that is not a display value in [0, 1] (NaN, or scene-linear
    /// radiance not tone mapped).
    #[error(
        "frame {frame}: sample {index} is {value}, not a display value in [0, 1] (tone map first)"
    )]
    BadSample {
        /// Index of the frame (0-based).
        frame: u64,
        /// Index of the sample in the interleaved RGB data.
        index: usize,
        /// The sample.
        value: f32,
    },
    /// [`Mp4Writer::finish`] without any frame: an empty MP4 does not play.
    #[error("no frames were given")]
    NoFrames,
    /// The encoder refused its settings or a frame.
    #[error("H.264 encoder: {0}")]
    Encoder(String),
    /// The encoder's first frame lacked a sequence or picture parameter set.
    #[error("H.264 encoder gave no {0} with the first frame")]
    MissingParameterSet(&'static str),
    /// The MP4 muxer failed.
    #[error("MP4 muxer: {0}")]
    Mux(#[from] mp4::Error),
    /// Writing the file failed.
    #[error(transparent)]
    Output(#[from] heliodon_image::ImageError),
}

impl From<openh264::Error> for VideoError {
    fn from(e: openh264::Error) -> Self {
        VideoError::Encoder(e.to_string())
    }
}
