//! Exposure metadata from the EXIF of JPEG or TIFF files (kamadak-exif).
//!
//! | field | EXIF tag | unit |
//! | --- | --- | --- |
//! | `exposure_time_s` | `ExposureTime` (0x829A) | s |
//! | `f_number` | `FNumber` (0x829D) | dimensionless N |
//! | `iso` | `PhotographicSensitivity` (0x8827, formerly ISOSpeedRatings) | ISO arithmetic speed |
//!
//! (Tags from the Exif 2.32 specification, CIPA DC-008-2019.)

use std::io::{BufRead, Seek};
use std::path::Path;

use exif::{In, Tag, Value};

use super::HdrError;

/// The exposure settings of one photograph.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExposureInfo {
    /// Exposure time Δt (s).
    pub exposure_time_s: f64,
    /// Aperture f-number N, if recorded.
    pub f_number: Option<f64>,
    /// ISO speed, if recorded.
    pub iso: Option<f64>,
}

impl ExposureInfo {
    /// The relative exposure `Δt · (ISO / 100) / N²` (s), to use in place of `Δt` in a
    /// [`super::Bracket`] when aperture or ISO vary across the bracket.
    ///
    /// The image-plane exposure is proportional to `Δt / N²` (the camera equation: scene
    /// radiance `L` gives image irradiance `E = (π/4) L cos⁴α / N²` for a distant object,
    /// e.g. Ray, *Applied Photographic Optics*), and a camera's output scales linearly with
    /// its ISO gain (ISO 12232 speeds are arithmetic). The unit is seconds at f/1 and ISO 100. A missing
    /// f-number counts as N = 1 and a missing ISO as 100: correct only when the missing
    /// value is the same for the whole bracket (the usual exposure-time bracket).
    pub fn relative_exposure(&self) -> f64 {
        let n = self.f_number.unwrap_or(1.0);
        let gain = self.iso.unwrap_or(100.0) / 100.0;
        self.exposure_time_s * gain / (n * n)
    }
}

fn rational_value(field: &exif::Field) -> Option<f64> {
    match &field.value {
        Value::Rational(v) => v.first().map(|r| r.to_f64()),
        Value::SRational(v) => v.first().map(|r| r.to_f64()),
        Value::Float(v) => v.first().map(|&x| f64::from(x)),
        Value::Double(v) => v.first().copied(),
        _ => None,
    }
}

fn integer_value(field: &exif::Field) -> Option<f64> {
    field.value.get_uint(0).map(f64::from)
}

fn positive(x: Option<f64>) -> Option<f64> {
    x.filter(|v| *v > 0.0 && v.is_finite())
}

/// Exposure settings from parsed EXIF.
///
/// # Errors
/// [`HdrError::Exif`] when `ExposureTime` is missing, not a number, or not positive.
pub fn exposure_from_exif(exif: &exif::Exif) -> Result<ExposureInfo, HdrError> {
    let field = exif
        .get_field(Tag::ExposureTime, In::PRIMARY)
        .ok_or_else(|| HdrError::Exif("no ExposureTime (tag 0x829A) in the primary IFD".into()))?;
    let exposure_time_s = rational_value(field).ok_or_else(|| {
        HdrError::Exif(format!(
            "ExposureTime (tag 0x829A) is {:?}, not a rational number",
            field.value
        ))
    })?;
    if !(exposure_time_s > 0.0 && exposure_time_s.is_finite()) {
        return Err(HdrError::Exif(format!(
            "ExposureTime (tag 0x829A) is {exposure_time_s} s, must be positive"
        )));
    }
    let f_number = positive(
        exif.get_field(Tag::FNumber, In::PRIMARY)
            .and_then(rational_value),
    );
    let iso = positive(
        exif.get_field(Tag::PhotographicSensitivity, In::PRIMARY)
            .and_then(integer_value),
    );
    Ok(ExposureInfo {
        exposure_time_s,
        f_number,
        iso,
    })
}

/// Exposure settings from a JPEG, TIFF (or other container kamadak-exif reads) stream.
pub fn read_exposure_from<R: BufRead + Seek>(reader: &mut R) -> Result<ExposureInfo, HdrError> {
    let exif = exif::Reader::new()
        .read_from_container(reader)
        .map_err(|e| HdrError::Exif(e.to_string()))?;
    exposure_from_exif(&exif)
}

/// Exposure settings from the EXIF of the file at `path`.
pub fn read_exposure(path: impl AsRef<Path>) -> Result<ExposureInfo, HdrError> {
    let path = path.as_ref();
    let file = heliodon_fs::open_regular(path).map_err(crate::ImageError::from)?;
    read_exposure_from(&mut std::io::BufReader::new(file))
        .map_err(|e| HdrError::Exif(format!("{}: {e}", path.display())))
}

#[cfg(test)]
mod tests {
    use super::*;
    use exif::{Field, Rational};
    use std::io::Cursor;

    /// A minimal JPEG: SOI, an APP1 "Exif\0\0" segment holding the TIFF written by
    /// kamadak-exif's writer, EOI (JPEG marker layout: ITU-T T.81 Annex B; Exif APP1:
    /// CIPA DC-008).
    fn jpeg_with(fields: &[Field]) -> Vec<u8> {
        let mut writer = exif::experimental::Writer::new();
        for f in fields {
            writer.push_field(f);
        }
        let mut tiff = Cursor::new(Vec::new());
        writer.write(&mut tiff, false).unwrap();
        let tiff = tiff.into_inner();
        let mut jpeg = vec![0xFF, 0xD8, 0xFF, 0xE1];
        let len = (tiff.len() + 8) as u16;
        jpeg.extend_from_slice(&len.to_be_bytes());
        jpeg.extend_from_slice(b"Exif\0\0");
        jpeg.extend_from_slice(&tiff);
        jpeg.extend_from_slice(&[0xFF, 0xD9]);
        jpeg
    }

    fn field(tag: Tag, value: Value) -> Field {
        Field {
            tag,
            ifd_num: In::PRIMARY,
            value,
        }
    }

    #[test]
    fn reads_exposure_aperture_iso_from_a_jpeg() {
        let fields = [
            field(
                Tag::ExposureTime,
                Value::Rational(vec![Rational::from((1, 250))]),
            ),
            field(
                Tag::FNumber,
                Value::Rational(vec![Rational::from((28, 10))]),
            ),
            field(Tag::PhotographicSensitivity, Value::Short(vec![400])),
        ];
        let jpeg = jpeg_with(&fields);
        let info = read_exposure_from(&mut Cursor::new(jpeg.clone())).unwrap();
        assert_eq!(info.exposure_time_s, 0.004);
        assert_eq!(info.f_number, Some(2.8));
        assert_eq!(info.iso, Some(400.0));
        // 1/250 s · 400/100 / 2.8² = 0.016 / 7.84.
        assert!((info.relative_exposure() - 0.016 / 7.84).abs() < 1e-15);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("shot.jpg");
        std::fs::write(&path, &jpeg).unwrap();
        assert_eq!(read_exposure(&path).unwrap(), info);
    }

    #[test]
    fn missing_aperture_and_iso_default_to_f1_iso100() {
        let jpeg = jpeg_with(&[field(
            Tag::ExposureTime,
            Value::Rational(vec![Rational::from((1, 2))]),
        )]);
        let info = read_exposure_from(&mut Cursor::new(jpeg)).unwrap();
        assert_eq!((info.f_number, info.iso), (None, None));
        assert_eq!(info.relative_exposure(), 0.5);
    }

    #[test]
    fn missing_or_zero_exposure_time_is_a_clear_error() {
        let jpeg = jpeg_with(&[field(
            Tag::FNumber,
            Value::Rational(vec![Rational::from((4, 1))]),
        )]);
        let err = read_exposure_from(&mut Cursor::new(jpeg)).unwrap_err();
        assert!(err.to_string().contains("ExposureTime"), "{err}");
        let jpeg = jpeg_with(&[field(
            Tag::ExposureTime,
            Value::Rational(vec![Rational::from((0, 1))]),
        )]);
        let err = read_exposure_from(&mut Cursor::new(jpeg)).unwrap_err();
        assert!(err.to_string().contains("must be positive"), "{err}");
        // Not an image at all.
        assert!(read_exposure_from(&mut Cursor::new(b"not a jpeg".to_vec())).is_err());
    }
}
