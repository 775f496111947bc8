//! [`Mp4Writer`]: frames in, an H.264 MP4 out (crate docs).

use std::io::{Cursor, Write};
use std::path::{Path, PathBuf};

use heliodon_image::RgbImage;
use mp4::{AvcConfig, FourCC, MediaConfig, Mp4Config, Mp4Sample, TrackConfig, TrackType};
use openh264::encoder::{
    ColorPrimaries, Encoder, EncoderConfig, FrameRate, FrameType, IntraFramePeriod,
    MatrixCoefficients, RateControlMode, TransferCharacteristics, VuiConfig,
};
use openh264::formats::{RgbSliceU8, YUVBuffer};
use openh264::OpenH264API;

use crate::annexb::{nal_type, nal_units, push_length_prefixed, NAL_PPS, NAL_SPS};
use crate::label::burn_label;
use crate::VideoError;

/// Ticks per second of the movie and of its track: 90 kHz, the MPEG convention, divisible
/// by the usual frame rates (24, 25, 30, 50, 60, and 1 to 6, 8, 10, 12, 15).
pub const TIMESCALE: u32 = 90_000;
/// Smallest video side after cropping to even sizes (px): below one macroblock, encoders
/// and players misbehave.
pub const MIN_SIZE: u32 = 16;
/// Largest video width (px): H.264 level 5.1 allows 36 864 macroblocks a frame, 4096 × 2304.
pub const MAX_WIDTH: u32 = 4096;
/// Largest video height (px), with [`MAX_WIDTH`].
pub const MAX_HEIGHT: u32 = 2304;
/// Largest frame rate (frames per second).
pub const MAX_FPS: f64 = 240.0;

/// Writes display-referred frames as an H.264 MP4 (crate docs).
pub struct Mp4Writer {
    path: PathBuf,
    /// Size the frames must have (px).
    frame_size: (u32, u32),
    /// Size of the video: the frame size made even by cropping (px).
    video_size: (u32, u32),
    fps: f64,
    encoder: Encoder,
    muxer: mp4::Mp4Writer<Cursor<Vec<u8>>>,
    /// Whether the track exists (it needs the SPS and PPS of the first frame).
    track_added: bool,
    frames: u64,
}

impl std::fmt::Debug for Mp4Writer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mp4Writer")
            .field("path", &self.path)
            .field("frame_size", &self.frame_size)
            .field("video_size", &self.video_size)
            .field("fps", &self.fps)
            .field("frames", &self.frames)
            .finish_non_exhaustive()
    }
}

impl Mp4Writer {
    /// A writer of `width × height` frames at `fps` frames per second to `path`, which is
    /// written by [`Mp4Writer::finish`] only. Odd sizes are cropped by one column or row
    /// (crate docs); sizes outside [`MIN_SIZE`] to [`MAX_WIDTH`] × [`MAX_HEIGHT`] and rates
    /// outside (0, [`MAX_FPS`]] are refused.
    pub fn create(
        path: impl AsRef<Path>,
        width: u32,
        height: u32,
        fps: f64,
    ) -> Result<Self, VideoError> {
        let video_size = (width & !1, height & !1);
        let size_error = |reason| VideoError::InvalidSize {
            width,
            height,
            reason,
        };
        if video_size.0 < MIN_SIZE || video_size.1 < MIN_SIZE {
            return Err(size_error("each side at least 16 px"));
        }
        if video_size.0 > MAX_WIDTH || video_size.1 > MAX_HEIGHT {
            return Err(size_error("at most 4096×2304 px (H.264 level 5.1)"));
        }
        if !(fps.is_finite() && fps > 0.0 && fps <= MAX_FPS) {
            return Err(VideoError::InvalidFps { fps });
        }
        let config = EncoderConfig::new()
            .max_frame_rate(FrameRate::from_hz(fps as f32))
            .rate_control_mode(RateControlMode::Off)
            .skip_frames(false)
            .intra_frame_period(IntraFramePeriod::from_num_frames(fps.ceil() as u32))
            .vui(
                VuiConfig::new()
                    .color_primaries(ColorPrimaries::Bt709)
                    .transfer_characteristics(TransferCharacteristics::Srgb)
                    .matrix_coefficients(MatrixCoefficients::Smpte170M)
                    .full_range(false),
            );
        let encoder = Encoder::with_api_config(OpenH264API::from_source(), config)?;
        let muxer = mp4::Mp4Writer::write_start(
            Cursor::new(Vec::new()),
            &Mp4Config {
                major_brand: FourCC::from(*b"isom"),
                minor_version: 512,
                compatible_brands: ["isom", "iso2", "avc1", "mp41"]
                    .iter()
                    .map(|b| b.parse().expect("four ASCII characters"))
                    .collect(),
                timescale: TIMESCALE,
            },
        )?;
        Ok(Self {
            path: path.as_ref().to_path_buf(),
            frame_size: (width, height),
            video_size,
            fps,
            encoder,
            muxer,
            track_added: false,
            frames: 0,
        })
    }

    /// The video's size (px): the frame size cropped to even sides.
    pub fn video_size(&self) -> (u32, u32) {
        self.video_size
    }

    /// Frames pushed so far.
    pub fn frame_count(&self) -> u64 {
        self.frames
    }

    /// Appends `frame` (display-referred, sRGB-encoded values in [0, 1], the size given to
    /// [`Mp4Writer::create`]) with `label` burnt in ([`crate::burn_label`]; empty: none).
    pub fn push_frame(&mut self, frame: &RgbImage, label: &str) -> Result<(), VideoError> {
        let index = self.frames;
        if (frame.width(), frame.height()) != self.frame_size {
            return Err(VideoError::FrameSize {
                frame: index,
                width: frame.width(),
                height: frame.height(),
                expected_width: self.frame_size.0,
                expected_height: self.frame_size.1,
            });
        }
        if let Some((i, &value)) = frame
            .data()
            .iter()
            .enumerate()
            .find(|(_, v)| !(0.0..=1.0).contains(*v))
        {
            return Err(VideoError::BadSample {
                frame: index,
                index: i,
                value,
            });
        }
        let mut labelled = frame.clone();
        burn_label(&mut labelled, label);
        let rgb = self.quantise_cropped(&labelled);
        let (w, h) = (self.video_size.0 as usize, self.video_size.1 as usize);
        let yuv = YUVBuffer::from_rgb8_source(RgbSliceU8::new(&rgb, (w, h)));
        let bitstream = self.encoder.encode(&yuv)?;
        let sync = matches!(bitstream.frame_type(), FrameType::IDR | FrameType::I);
        let stream = bitstream.to_vec();
        let units = nal_units(&stream);
        if !self.track_added {
            let find = |kind: u8, name| {
                units
                    .iter()
                    .find(|u| nal_type(u) == kind)
                    .map(|u| u.to_vec())
                    .ok_or(VideoError::MissingParameterSet(name))
            };
            let seq_param_set = find(NAL_SPS, "sequence parameter set")?;
            let pic_param_set = find(NAL_PPS, "picture parameter set")?;
            self.muxer.add_track(&TrackConfig {
                track_type: TrackType::Video,
                timescale: TIMESCALE,
                language: "und".to_owned(),
                media_conf: MediaConfig::AvcConfig(AvcConfig {
                    width: self.video_size.0 as u16,
                    height: self.video_size.1 as u16,
                    seq_param_set,
                    pic_param_set,
                }),
            })?;
            self.track_added = true;
        }
        // Parameter sets live in avcC (they are the same at every IDR: constant ids).
        let mut sample = Vec::with_capacity(stream.len());
        for unit in units
            .iter()
            .filter(|u| !matches!(nal_type(u), NAL_SPS | NAL_PPS))
        {
            push_length_prefixed(&mut sample, unit);
        }
        if sample.is_empty() {
            return Err(VideoError::Encoder(format!(
                "frame {index} produced no picture data"
            )));
        }
        let start = self.tick(index);
        let duration = u32::try_from(self.tick(index + 1) - start)
            .map_err(|_| VideoError::InvalidFps { fps: self.fps })?;
        self.muxer.write_sample(
            1,
            &Mp4Sample {
                start_time: start,
                duration,
                rendering_offset: 0,
                is_sync: sync,
                bytes: sample.into(),
            },
        )?;
        self.frames += 1;
        Ok(())
    }

    /// Writes the MP4 atomically and returns its size in bytes; with no frame pushed, writes
    /// nothing and fails with [`VideoError::NoFrames`].
    pub fn finish(mut self) -> Result<u64, VideoError> {
        if self.frames == 0 {
            return Err(VideoError::NoFrames);
        }
        self.muxer.write_end()?;
        let bytes = self.muxer.into_writer().into_inner();
        heliodon_image::write_atomic(&self.path, |w| Ok(w.write_all(&bytes)?))?;
        Ok(bytes.len() as u64)
    }

    /// Start of frame `i` in [`TIMESCALE`] ticks, `round(i · TIMESCALE / fps)`.
    fn tick(&self, i: u64) -> u64 {
        (i as f64 * f64::from(TIMESCALE) / self.fps).round() as u64
    }

    /// 8-bit codes `round(255 v)` of the video-sized top-left part of `image`.
    fn quantise_cropped(&self, image: &RgbImage) -> Vec<u8> {
        let (w, h) = (self.video_size.0 as usize, self.video_size.1 as usize);
        let stride = image.width() as usize * 3;
        let mut out = Vec::with_capacity(w * h * 3);
        for row in image.data().chunks_exact(stride).take(h) {
            out.extend(row[..w * 3].iter().map(|&v| (v * 255.0).round() as u8));
        }
        out
    }
}
