//! Ozone absorption: spectral coefficients (Iqbal 1983) and the layer profile (Bruneton 2017).
//!
//! | quantity | unit | value |
//! | --- | --- | --- |
//! | absorption coefficient `k_o(λ)` | cm⁻¹ per atm-cm of column | Iqbal 1983 p. 127, 300–790 nm (`data/README.md`) |
//! | total column | Dobson units (1 DU = 10⁻³ atm-cm) | default 300 |
//! | profile | – | tent: 0 at 10 km, 1 at 25 km, 0 at 40 km |
//!
//! The vertical optical depth of a column of `l` atm-cm is `k_o l` (Iqbal 1983 eq. 5.4.2;
//! Preetham et al. 1999 Appendix A). The tent profile of Bruneton 2017 (§4, after the
//! ozone density of the US Standard Atmosphere) has the area 15 km, so the absorption
//! coefficient at the peak is `k_o l / 15 km`. `k_o` is zero between 355 and 445 nm in the
//! table; it is interpolated linearly and zero outside 300–790 nm.

use std::sync::OnceLock;

use crate::error::AtmosphereError;

static IQBAL_KO_CSV: &str = include_str!("../../data/iqbal1983_ozone_ko.csv");

/// Bottom of the tent profile, m.
pub const LAYER_BOTTOM_M: f64 = 10_000.0;
/// Altitude of the density peak, m.
pub const LAYER_PEAK_M: f64 = 25_000.0;
/// Top of the tent profile, m.
pub const LAYER_TOP_M: f64 = 40_000.0;
/// Integral of the tent profile over altitude, m.
pub const LAYER_THICKNESS_M: f64 = 0.5 * (LAYER_TOP_M - LAYER_BOTTOM_M);

/// Relative ozone density (1 at 25 km) of the tent profile at `altitude_m`.
pub fn relative_density(altitude_m: f64) -> f64 {
    if altitude_m <= LAYER_BOTTOM_M || altitude_m >= LAYER_TOP_M {
        0.0
    } else if altitude_m < LAYER_PEAK_M {
        (altitude_m - LAYER_BOTTOM_M) / (LAYER_PEAK_M - LAYER_BOTTOM_M)
    } else {
        (LAYER_TOP_M - altitude_m) / (LAYER_TOP_M - LAYER_PEAK_M)
    }
}

fn parse(text: &str) -> Result<Vec<(f64, f64)>, AtmosphereError> {
    parse_table(text, "Iqbal 1983 ozone k_o")
}

/// The rows `(wavelength nm, coefficient ≥ 0)` of a two-column CSV table with one header
/// line and increasing wavelengths; `table` names it in errors.
pub(crate) fn parse_table(
    text: &str,
    table: &'static str,
) -> Result<Vec<(f64, f64)>, AtmosphereError> {
    let mut rows: Vec<(f64, f64)> = Vec::new();
    for (n, raw) in text.lines().enumerate().skip(1) {
        let line = raw.trim();
        if line.is_empty() {
            continue;
        }
        let error = |reason: String| AtmosphereError::Data {
            table,
            line: n + 1,
            reason,
        };
        let mut it = line.split(',').map(|f| f.trim().parse::<f64>());
        let (Some(Ok(l)), Some(Ok(k)), None) = (it.next(), it.next(), it.next()) else {
            return Err(error(format!("{line:?} is not two numbers")));
        };
        if !(l.is_finite() && k.is_finite() && k >= 0.0) || rows.last().is_some_and(|r| l <= r.0) {
            return Err(error(format!("{line:?}: bad or non-increasing values")));
        }
        rows.push((l, k));
    }
    if rows.len() < 2 {
        return Err(AtmosphereError::Data {
            table,
            line: 1,
            reason: "fewer than 2 data lines".to_string(),
        });
    }
    Ok(rows)
}

fn table() -> Result<&'static [(f64, f64)], AtmosphereError> {
    static TABLE: OnceLock<Result<Vec<(f64, f64)>, AtmosphereError>> = OnceLock::new();
    TABLE
        .get_or_init(|| parse(IQBAL_KO_CSV))
        .as_ref()
        .map(Vec::as_slice)
        .map_err(Clone::clone)
}

/// Iqbal's ozone absorption coefficient `k_o` (cm⁻¹, per atm-cm of column) at
/// `wavelength_nm`, linearly interpolated; zero outside 300–790 nm.
pub fn absorption_coefficient_per_cm(wavelength_nm: f64) -> Result<f64, AtmosphereError> {
    Ok(interpolate_table(table()?, wavelength_nm))
}

/// The table's coefficient at `wavelength_nm`, linearly interpolated; zero outside it.
pub(crate) fn interpolate_table(t: &[(f64, f64)], wavelength_nm: f64) -> f64 {
    if !(t[0].0..=t[t.len() - 1].0).contains(&wavelength_nm) {
        return 0.0;
    }
    let i = t
        .partition_point(|r| r.0 <= wavelength_nm)
        .clamp(1, t.len() - 1)
        - 1;
    let s = (wavelength_nm - t[i].0) / (t[i + 1].0 - t[i].0);
    t[i].1 + s * (t[i + 1].1 - t[i].1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iqbal_values_and_profile() {
        // Iqbal 1983 p. 127 (data/iqbal1983_ozone_ko.csv): k_o(600 nm) = 0.125,
        // k_o(550 nm) = 0.085 cm⁻¹; interpolated half-way 600–605: 0.1275.
        assert_eq!(absorption_coefficient_per_cm(600.0).unwrap(), 0.125);
        assert!((absorption_coefficient_per_cm(602.5).unwrap() - 0.1275).abs() < 1e-12);
        assert_eq!(absorption_coefficient_per_cm(850.0).unwrap(), 0.0);
        // The tent integrates to 15 km (midpoint rule).
        let area: f64 = (0..5000)
            .map(|i| relative_density(10.0 * i as f64 + 5.0) * 10.0)
            .sum();
        assert!((area - LAYER_THICKNESS_M).abs() < 1.0, "{area}");
        // Cross-section σ = k_o / Loschmidt (2.6868 × 10¹⁹ cm⁻³) at the Chappuis peak
        // ≈ 4.7 × 10⁻²¹ cm², as Serdyuchenko et al. 2014 give (≈ 5 × 10⁻²¹ cm² at 600 nm).
        let sigma = absorption_coefficient_per_cm(600.0).unwrap() / 2.6868e19;
        assert!(sigma > 4.0e-21 && sigma < 5.5e-21, "{sigma}");
    }

    #[test]
    fn malformed_tables_are_errors() {
        for bad in [
            "h\n1\n2,3\n",
            "h\n500,1\n400,1\n",
            "h\n500,-1\n600,1\n",
            "h\n",
        ] {
            assert!(parse(bad).is_err(), "{bad:?}");
        }
    }
}
