//! The vocabulary: one name, one unit, one range check and one error message per concept,
//! shared by the scene file, the command-line flags and this library. A scene key and its
//! flag name the same quantity (`latitude_deg` ↔ `--lat`); an error names both, so the user
//! finds it in either place.

use std::fmt;
use std::str::FromStr;

use crate::error::{input, Error, Result};

/// A quantity with a unit and a closed range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quantity {
    /// Its scene-file key (e.g. `latitude_deg`).
    pub key: &'static str,
    /// Its command-line flag (e.g. `--lat`).
    pub flag: &'static str,
    /// The unit, as printed after a value (`°`, ` m`, or empty).
    pub unit: &'static str,
    /// Smallest value accepted.
    pub min: f64,
    /// Largest value accepted.
    pub max: f64,
}

impl Quantity {
    /// `value` if finite and within the range, else the one error message of this quantity.
    pub fn check(&self, value: f64) -> Result<f64> {
        if value.is_finite() && (self.min..=self.max).contains(&value) {
            Ok(value)
        } else {
            Err(input(format!(
                "{} ({}) {value}{u} is outside [{}{u}, {}{u}]",
                self.key,
                self.flag,
                self.min,
                self.max,
                u = self.unit
            )))
        }
    }

    /// [`Quantity::check`] for a whole number.
    pub fn check_count(&self, value: u64) -> Result<u64> {
        self.check(value as f64).map(|_| value)
    }
}

/// Adaptive sampling's target: the standard error of a pixel's mean luminance relative to
/// the mean (dimensionless; 0.01 = 1 %).
pub const ADAPTIVE_ERROR: Quantity = Quantity {
    key: "film.adaptive_error",
    flag: "--adaptive",
    unit: "",
    min: 1e-4,
    max: 1.0,
};

/// Observer latitude, degrees north-positive.
pub const LATITUDE: Quantity = Quantity {
    key: "latitude_deg",
    flag: "--lat",
    unit: "°",
    min: -90.0,
    max: 90.0,
};

/// Observer longitude, degrees east-positive.
pub const LONGITUDE: Quantity = Quantity {
    key: "longitude_deg",
    flag: "--lon",
    unit: "°",
    min: -180.0,
    max: 180.0,
};

/// Exposure adjustment before tone mapping, EV (stops). 2^±64 keeps any finite radiance a
/// scene or map may hold (≤ 10¹¹ W·m⁻²·sr⁻¹) far inside f32's range; 2^200 overflowed to
/// Inf and gave an all-black image.
pub const EXPOSURE: Quantity = Quantity {
    key: "tonemap.exposure",
    flag: "--exposure",
    unit: " EV",
    min: -64.0,
    max: 64.0,
};

/// Observer elevation above sea level, metres.
pub const ELEVATION: Quantity = Quantity {
    key: "elevation_m",
    flag: "--elevation",
    unit: " m",
    min: -500.0,
    max: 9000.0,
};

/// The scene's orientation: the compass azimuth of the scene's −z axis, degrees clockwise
/// from North (a positive angle turns −z towards East and +z from South towards West);
/// a compass azimuth φ appears in the scene at φ − orientation (docs/conventions.md).
pub const ORIENTATION: Quantity = Quantity {
    key: "orientation_deg",
    flag: "--orientation",
    unit: "°",
    min: -720.0,
    max: 720.0,
};

/// Number of frames of a sequence.
pub const FRAME_COUNT: Quantity = Quantity {
    key: "animation.frames",
    flag: "--frames",
    unit: "",
    min: 1.0,
    max: 100_000.0,
};

/// Samples per pixel.
pub const SPP: Quantity = Quantity {
    key: "film.spp",
    flag: "--spp",
    unit: "",
    min: 1.0,
    max: 1_048_576.0,
};

/// Paths a camera sample continues from its first hit (splitting,
/// [`heliodon_render::integrator::RenderSettings::splits`]).
pub const SPLITS: Quantity = Quantity {
    key: "film.splits",
    flag: "--splits",
    unit: "",
    min: 1.0,
    max: 64.0,
};

/// Light samples at a camera ray's hit
/// ([`heliodon_render::integrator::RenderSettings::light_samples`]).
pub const LIGHT_SAMPLES: Quantity = Quantity {
    key: "film.light_samples",
    flag: "--light-samples",
    unit: "",
    min: 1.0,
    max: 64.0,
};

/// Longest path, in bounces.
pub const MAX_DEPTH: Quantity = Quantity {
    key: "film.max_depth",
    flag: "--max-depth",
    unit: "",
    min: 1.0,
    max: 1024.0,
};

/// A camera exposure value at ISO 100 (EV100); a reflected-light meter with calibration
/// constant K = 12.5 cd·s/m² (ISO 2720) puts mid grey at an average luminance of
/// `12.5 · 2^EV100 / 100` cd/m².
pub const EV100: Quantity = Quantity {
    key: "tonemap.ev100",
    flag: "--ev100",
    unit: "",
    min: -20.0,
    max: 30.0,
};

/// Frames picked from a sequence: `A..B` (inclusive, 0-based) or one `N`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameRange {
    /// First frame.
    pub first: usize,
    /// Last frame (inclusive).
    pub last: usize,
}

impl FromStr for FrameRange {
    type Err = Error;

    fn from_str(text: &str) -> Result<Self> {
        let bad = || {
            input(format!(
                "--frame-range '{text}' is not A..B or N (0-based, inclusive)"
            ))
        };
        let number = |s: &str| s.trim().parse::<usize>().map_err(|_| bad());
        let (first, last) = match text.split_once("..") {
            Some((a, b)) => (number(a)?, number(b.strip_prefix('=').unwrap_or(b))?),
            None => {
                let n = number(text)?;
                (n, n)
            }
        };
        if first > last {
            return Err(input(format!(
                "--frame-range {text} is reversed: the first frame ({first}) comes after the last ({last})"
            )));
        }
        Ok(FrameRange { first, last })
    }
}

impl FrameRange {
    /// The range checked against a sequence of `count` frames.
    pub fn within(self, count: usize) -> Result<std::ops::RangeInclusive<usize>> {
        if self.last >= count {
            return Err(input(format!(
                "--frame-range {self}: the scene has frames 0..{}",
                count.saturating_sub(1)
            )));
        }
        Ok(self.first..=self.last)
    }
}

impl fmt::Display for FrameRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}..{}", self.first, self.last)
    }
}

/// One machine's share of a sequence, `I/N`: shard `I` (0-based) of `N`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard, in `0..count`.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl FromStr for Shard {
    type Err = Error;

    fn from_str(text: &str) -> Result<Self> {
        let bad = || input(format!("--shard '{text}' is not I/N (0 ≤ I < N)"));
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        Shard::new(index, count).map_err(|_| bad())
    }
}

impl Shard {
    /// Shard `index` of `count`; refused unless `index < count`.
    pub fn new(index: usize, count: usize) -> Result<Shard> {
        if count == 0 || index >= count {
            return Err(input(format!(
                "shard {index}/{count}: the index must lie in 0..{count}"
            )));
        }
        Ok(Shard { index, count })
    }

    /// The shard a batch scheduler assigned through the environment: Kubernetes Indexed
    /// Jobs' `JOB_COMPLETION_INDEX` with `JOB_COMPLETION_COUNT` (which the Job sets from
    /// its `completions`, see docs/render.md), or SLURM job arrays' `SLURM_ARRAY_TASK_ID`
    /// with `SLURM_ARRAY_TASK_COUNT` (less `SLURM_ARRAY_TASK_MIN`, so `--array=1-8`
    /// works). `None` when neither pair is set.
    pub fn from_env(var: impl Fn(&str) -> Option<String>) -> Result<Option<Shard>> {
        let number = |name: &str| -> Result<Option<usize>> {
            match var(name) {
                None => Ok(None),
                Some(v) => v
                    .trim()
                    .parse()
                    .map(Some)
                    .map_err(|_| input(format!("${name} '{v}' is not a whole number"))),
            }
        };
        if let (Some(i), Some(n)) = (
            number("JOB_COMPLETION_INDEX")?,
            number("JOB_COMPLETION_COUNT")?,
        ) {
            return Shard::new(i, n).map(Some);
        }
        if let (Some(i), Some(n)) = (
            number("SLURM_ARRAY_TASK_ID")?,
            number("SLURM_ARRAY_TASK_COUNT")?,
        ) {
            let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let index = i
                .checked_sub(min)
                .ok_or_else(|| input("$SLURM_ARRAY_TASK_ID is below $SLURM_ARRAY_TASK_MIN"))?;
            return Shard::new(index, n).map(Some);
        }
        Ok(None)
    }

    /// This shard's part of `items`: contiguous, the parts of all shards together exactly
    /// `items`, their sizes differing by at most one.
    pub fn part<'a, T>(&self, items: &'a [T]) -> &'a [T] {
        let n = items.len();
        &items[n * self.index / self.count..n * (self.index + 1) / self.count]
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quantity_names_its_key_flag_and_unit() {
        assert_eq!(LATITUDE.check(55.0).unwrap(), 55.0);
        let err = LATITUDE.check(95.0).unwrap_err().to_string();
        assert_eq!(err, "latitude_deg (--lat) 95° is outside [-90°, 90°]");
        assert!(LONGITUDE.check(f64::NAN).is_err());
    }

    #[test]
    fn frame_ranges_say_reversed_and_out_of_range() {
        assert_eq!(
            "3..5".parse::<FrameRange>().unwrap(),
            FrameRange { first: 3, last: 5 }
        );
        assert_eq!("7".parse::<FrameRange>().unwrap().within(8).unwrap(), 7..=7);
        let reversed = "5..2".parse::<FrameRange>().unwrap_err().to_string();
        assert!(reversed.contains("reversed"), "{reversed}");
        let outside = "3..20".parse::<FrameRange>().unwrap().within(12);
        assert!(outside.unwrap_err().to_string().contains("frames 0..11"));
        assert!("a..b".parse::<FrameRange>().is_err());
    }

    #[test]
    fn shards_cover_every_item_once() {
        let items: Vec<usize> = (0..13).collect();
        let mut all = Vec::new();
        for i in 0..4 {
            let part = Shard::new(i, 4).unwrap().part(&items);
            assert!((3..=4).contains(&part.len()));
            all.extend_from_slice(part);
        }
        assert_eq!(all, items);
        assert!("4/4".parse::<Shard>().is_err());
        assert_eq!("1/3".parse::<Shard>().unwrap(), Shard::new(1, 3).unwrap());
    }

    #[test]
    fn shards_from_kubernetes_and_slurm_variables() {
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |name: &str| {
                pairs
                    .iter()
                    .find(|(k, _)| *k == name)
                    .map(|(_, v)| v.to_string())
            }
        };
        let k8s = env(&[("JOB_COMPLETION_INDEX", "2"), ("JOB_COMPLETION_COUNT", "5")]);
        assert_eq!(
            Shard::from_env(k8s).unwrap(),
            Some(Shard::new(2, 5).unwrap())
        );
        let slurm = env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ]);
        assert_eq!(
            Shard::from_env(slurm).unwrap(),
            Some(Shard::new(2, 4).unwrap())
        );
        assert_eq!(Shard::from_env(env(&[])).unwrap(), None);
        let only_index = env(&[("JOB_COMPLETION_INDEX", "2")]);
        assert_eq!(Shard::from_env(only_index).unwrap(), None);
    }
}
