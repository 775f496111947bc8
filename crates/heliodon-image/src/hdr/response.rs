//! The camera response curve `g(Z) = ln f⁻¹(Z)` per channel (Debevec & Malik 1997:
//! `Z = f(E Δt)`, `g = ln f⁻¹`).
//!
//! | quantity | unit | range |
//! | --- | --- | --- |
//! | `Z` | code value | 0..=255 |
//! | `g(Z)` | natural log of relative exposure (exposure `E Δt` in an arbitrary unit) | finite |
//!
//! The scale of `f⁻¹` is arbitrary: recovery fixes it with `g(128) = 0` (Debevec & Malik)
//! or `f⁻¹(128) = 1` (Robertson et al.), the same thing.
//!
//! CSV form: a header line `z,r,g,b`, then 256 lines `Z,g_r(Z),g_g(Z),g_b(Z)` for Z = 0..=255
//! in order.

use std::fmt::Write as _;

use super::HdrError;

/// `g(Z) = ln f⁻¹(Z)` for the 256 codes of each of the three channels R, G, B.
#[derive(Clone, Debug, PartialEq)]
pub struct ResponseCurve {
    g: [[f64; 256]; 3],
}

/// Largest |g(Z)| a response file may hold: e^80 ≈ 5.5·10³⁴, within f32 (ln f32::MAX ≈ 88.7).
pub const MAX_ABS_G: f64 = 80.0;

impl ResponseCurve {
    /// Wraps three tabulated curves; every value must be finite.
    pub fn new(g: [[f64; 256]; 3]) -> Result<Self, HdrError> {
        for curve in &g {
            for &v in curve {
                if !v.is_finite() {
                    return Err(HdrError::InvalidParameter {
                        name: "g(Z)",
                        value: v,
                        reason: "every g(Z) must be finite",
                    });
                }
            }
        }
        Ok(Self { g })
    }

    /// The response of a linear sensor (raw or linearised input): `f⁻¹(Z) = Z / 255`, so
    /// `g(Z) = ln(Z / 255)`. `ln 0` is not finite, so code 0 is taken as half a code,
    /// `g(0) = ln(0.5 / 255)`, the midpoint of the quantisation interval [0, 0.5) · 1/255
    /// rounded to 0 (a bound, which merge weights zero anyway).
    pub fn linear() -> Self {
        let mut curve = [0.0; 256];
        for (z, v) in curve.iter_mut().enumerate() {
            let code = if z == 0 { 0.5 } else { z as f64 };
            *v = (code / 255.0).ln();
        }
        Self { g: [curve; 3] }
    }

    /// `g_c(Z)` for channel `c` (0 = R, 1 = G, 2 = B).
    ///
    /// # Panics
    /// If `channel > 2`.
    pub fn g(&self, channel: usize, z: u8) -> f64 {
        self.g[channel][z as usize]
    }

    /// The 256 values of channel `c`.
    ///
    /// # Panics
    /// If `channel > 2`.
    pub fn channel(&self, channel: usize) -> &[f64; 256] {
        &self.g[channel]
    }

    /// The three tabulated channels.
    pub fn curves(&self) -> &[[f64; 256]; 3] {
        &self.g
    }

    /// `f⁻¹_c(Z) = exp g_c(Z)`, the relative exposure of code `Z`.
    ///
    /// # Panics
    /// If `channel > 2`.
    pub fn exposure(&self, channel: usize, z: u8) -> f64 {
        self.g[channel][z as usize].exp()
    }

    /// The CSV text: `z,r,g,b` header, then 256 rows (module docs). Values are written with
    /// Rust's shortest round-trip formatting, so [`ResponseCurve::from_csv`] gives back the
    /// same numbers.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("z,r,g,b\n");
        for z in 0..256 {
            // Writing to a String cannot fail.
            let _ = writeln!(s, "{z},{},{},{}", self.g[0][z], self.g[1][z], self.g[2][z]);
        }
        s
    }

    /// Parses the CSV of [`ResponseCurve::to_csv`]: the header and the 256 rows must come
    /// first, in order (spaces around fields and trailing blank lines are ignored); errors
    /// give the 1-based line number.
    pub fn from_csv(text: &str) -> Result<Self, HdrError> {
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim_end_matches('\r')));
        match lines.next() {
            Some((_, header)) if header.trim() == "z,r,g,b" => {}
            Some((line, header)) => {
                return Err(HdrError::Csv {
                    line,
                    reason: format!("expected header \"z,r,g,b\", found {header:?}"),
                })
            }
            None => {
                return Err(HdrError::Csv {
                    line: 1,
                    reason: "empty file, expected header \"z,r,g,b\"".into(),
                })
            }
        }
        let mut rows = Vec::with_capacity(256);
        for z in 0..256usize {
            let mut row = [0.0f64; 3];
            let Some((line, text)) = lines.next() else {
                return Err(HdrError::Csv {
                    line: z + 2,
                    reason: format!("file ends after {z} of 256 rows"),
                });
            };
            let fields: Vec<&str> = text.split(',').map(str::trim).collect();
            if fields.len() != 4 {
                return Err(HdrError::Csv {
                    line,
                    reason: format!("{} fields, expected 4", fields.len()),
                });
            }
            if fields[0].parse::<usize>().ok() != Some(z) {
                return Err(HdrError::Csv {
                    line,
                    reason: format!("z is {:?}, expected {z}", fields[0]),
                });
            }
            for (c, slot) in row.iter_mut().enumerate() {
                let v: f64 = fields[c + 1].parse().map_err(|_| HdrError::Csv {
                    line,
                    reason: format!("column {} is {:?}, not a number", c + 2, fields[c + 1]),
                })?;
                if !v.is_finite() {
                    return Err(HdrError::Csv {
                        line,
                        reason: format!("column {} is {v}, not finite", c + 2),
                    });
                }
                *slot = v;
            }
            rows.push(row);
        }
        if let Some((line, extra)) = lines.find(|(_, l)| !l.trim().is_empty()) {
            return Err(HdrError::Csv {
                line,
                reason: format!("unexpected row {extra:?} after Z = 255"),
            });
        }
        let mut g = [[0.0; 256]; 3];
        for (z, row) in rows.iter().enumerate() {
            for (gc, v) in g.iter_mut().zip(row) {
                gc[z] = *v;
            }
        }
        // A response must rise from code 0 to 255 (a flat curve maps every code to one
        // exposure and the merge divides by zero weight sums), and f⁻¹ = e^g must fit f32
        // after division by any exposure time (|g| ≤ 80 ≪ ln f32::MAX ≈ 88.7).
        for (c, curve) in g.iter().enumerate() {
            let name = ["r", "g", "b"][c];
            if curve[255] <= curve[0] {
                return Err(HdrError::Csv {
                    line: 2,
                    reason: format!(
                        "column {name} does not rise from Z = 0 ({}) to Z = 255 ({}): not a camera response",
                        curve[0], curve[255]
                    ),
                });
            }
            if let Some(z) = curve.iter().position(|v| v.abs() > MAX_ABS_G) {
                return Err(HdrError::Csv {
                    line: z + 2,
                    reason: format!(
                        "column {name} is {}, outside [−{MAX_ABS_G}, {MAX_ABS_G}]",
                        curve[z]
                    ),
                });
            }
        }
        Ok(Self { g })
    }

    /// Writes [`ResponseCurve::to_csv`] to `path` atomically (docs/conventions.md).
    pub fn write_csv(&self, path: impl AsRef<std::path::Path>) -> Result<(), HdrError> {
        use std::io::Write as _;
        let text = self.to_csv();
        crate::write_atomic(path, |w| Ok(w.write_all(text.as_bytes())?))?;
        Ok(())
    }

    /// Reads a curve written by [`ResponseCurve::write_csv`].
    pub fn read_csv(path: impl AsRef<std::path::Path>) -> Result<Self, HdrError> {
        Self::from_csv(
            &heliodon_fs::read_to_string(path, heliodon_fs::MAX_TEXT_BYTES)
                .map_err(crate::ImageError::from)?,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_curve() -> ResponseCurve {
        let mut g = [[0.0; 256]; 3];
        for (c, curve) in g.iter_mut().enumerate() {
            for (z, v) in curve.iter_mut().enumerate() {
                *v = 2.2 * ((z as f64 + 0.5) / 128.5).ln() + 0.1 * c as f64 + 1e-13 * z as f64;
            }
        }
        ResponseCurve::new(g).unwrap()
    }

    #[test]
    fn linear_response_values() {
        let r = ResponseCurve::linear();
        assert_eq!(r.g(0, 255), 0.0);
        assert!((r.exposure(1, 51) - 0.2).abs() < 1e-15);
        assert!((r.g(2, 0) - (0.5f64 / 255.0).ln()).abs() < 1e-15);
        assert!(r.curves().iter().flatten().all(|v| v.is_finite()));
    }

    #[test]
    fn csv_round_trip_is_exact() {
        let curve = sample_curve();
        let text = curve.to_csv();
        assert_eq!(text.lines().count(), 257);
        assert!(text.starts_with("z,r,g,b\n0,"));
        assert_eq!(ResponseCurve::from_csv(&text).unwrap(), curve);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("response.csv");
        curve.write_csv(&path).unwrap();
        assert_eq!(ResponseCurve::read_csv(&path).unwrap(), curve);
    }

    fn csv_error_line(text: &str) -> usize {
        match ResponseCurve::from_csv(text) {
            Err(HdrError::Csv { line, .. }) => line,
            other => panic!("expected a CSV error, got {other:?}"),
        }
    }

    #[test]
    fn bad_csv_errors_name_the_line() {
        let good = sample_curve().to_csv();
        let lines: Vec<&str> = good.lines().collect();
        assert_eq!(csv_error_line(""), 1);
        assert_eq!(csv_error_line("z,r,g\n"), 1);
        // Truncated after 10 rows: the first missing row is line 12.
        assert_eq!(csv_error_line(&lines[..11].join("\n")), 12);
        // Row for Z = 5 (line 7) with a non-number.
        let mut bad = lines.clone();
        bad[6] = "5,0.1,abc,0.3";
        assert_eq!(csv_error_line(&bad.join("\n")), 7);
        // Out of order Z at line 20.
        let mut bad = lines.clone();
        bad[19] = "99,0,0,0";
        assert_eq!(csv_error_line(&bad.join("\n")), 20);
        // Wrong field count at line 3, NaN at line 4, trailing row at line 258.
        let mut bad = lines.clone();
        bad[2] = "1,0,0";
        assert_eq!(csv_error_line(&bad.join("\n")), 3);
        let mut bad = lines.clone();
        bad[3] = "2,NaN,0,0";
        assert_eq!(csv_error_line(&bad.join("\n")), 4);
        let mut bad = lines.clone();
        bad.push("256,0,0,0");
        assert_eq!(csv_error_line(&bad.join("\n")), 258);
    }

    #[test]
    fn new_refuses_non_finite() {
        let mut g = [[0.0; 256]; 3];
        g[1][7] = f64::INFINITY;
        assert!(ResponseCurve::new(g).is_err());
    }
}
