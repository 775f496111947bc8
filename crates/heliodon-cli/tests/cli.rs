//! Integration tests: run the `heliodon` binary as a user would and check what it prints
//! and writes.

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;

fn heliodon(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_heliodon"))
        .args(args)
        .output()
        .expect("the heliodon binary runs")
}

/// Runs a command that must succeed and print JSON.
fn json(args: &[&str]) -> Value {
    let out = heliodon(args);
    assert!(
        out.status.success(),
        "heliodon {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("no number {key} in {v}"))
}

fn assert_near(actual: f64, expected: f64, tol: f64, what: &str) {
    assert!(
        (actual - expected).abs() <= tol,
        "{what}: {actual} vs {expected} (tolerance {tol})"
    );
}

#[test]
fn sun_reproduces_the_nrel_spa_test_case() {
    // Reda & Andreas 2004, Table A5.1: topocentric zenith 50.11162° (refracted) and azimuth
    // 194.34024°; geocentric declination −9.31434°.
    let v = json(&[
        "sun",
        "--lat",
        "39.742476",
        "--lon",
        "-105.1786",
        "--time",
        "2003-10-17T12:30:30-07:00",
        "--elevation",
        "1830.14",
        "--pressure",
        "820",
        "--temperature",
        "11",
        "--delta-t",
        "67",
        "--json",
    ]);
    assert_near(num(&v, "apparent_zenith_deg"), 50.11162, 1e-5, "zenith");
    assert_near(num(&v, "azimuth_deg"), 194.34024, 1e-5, "azimuth");
    assert_near(num(&v, "declination_deg"), -9.31434, 1e-5, "declination");
    // The true zenith is larger: refraction lifts the sun.
    assert!(num(&v, "zenith_deg") > num(&v, "apparent_zenith_deg"));
}

#[test]
fn sun_lecture_mode_takes_day_and_solar_time() {
    // Midsummer noon at 55.78° N: δ = 0.4093 sin(2π·91/368) rad = 23.4477°, zenith ℓ − δ.
    let v = json(&[
        "sun",
        "--lat",
        "55.78",
        "--day",
        "172",
        "--solar-time",
        "12",
        "--algorithm",
        "lecture",
        "--json",
    ]);
    let delta = (0.4093 * (2.0 * std::f64::consts::PI * 91.0 / 368.0).sin()).to_degrees();
    assert_near(num(&v, "declination_deg"), delta, 1e-9, "declination");
    assert_near(num(&v, "zenith_deg"), 55.78 - delta, 1e-9, "zenith");
    assert_near(num(&v, "azimuth_deg"), 180.0, 1e-9, "azimuth (due South)");
}

#[test]
fn sun_with_turbidity_reports_the_direct_sun() {
    let v = json(&[
        "sun",
        "--lat",
        "55.78",
        "--lon",
        "12.52",
        "--time",
        "2026-06-21T13:00:00+02:00",
        "--turbidity",
        "3",
        "--json",
    ]);
    let lux = num(&v, "illuminance_lux");
    assert!((60e3..110e3).contains(&lux), "{lux} lx");
    let rgb: Vec<f64> = v["rgb_irradiance"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_f64().unwrap())
        .collect();
    // Conventions: 683 lm/W × luminance(RGB irradiance) is the illuminance.
    let y = 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2];
    assert_near(683.0 * y, lux, lux * 2e-3, "683 × luminance(rgb)");
    // The other models' suns for the same sun (elevation 57.6°): three independent
    // atmospheres agree on a high sun within about 10 %.
    for model in ["hosek", "atmosphere"] {
        let v = json(&[
            "sun",
            "--lat",
            "55.78",
            "--lon",
            "12.52",
            "--time",
            "2026-06-21T13:00:00+02:00",
            "--turbidity",
            "3",
            "--sun-model",
            model,
            "--json",
        ]);
        assert_eq!(v["sun_model"], model);
        assert_near(num(&v, "illuminance_lux"), lux, 0.1 * lux, model);
    }
}

#[test]
fn bad_input_exits_with_status_2_and_says_why() {
    for (args, needle) in [
        (
            vec![
                "sun",
                "--lat",
                "95",
                "--lon",
                "0",
                "--time",
                "2026-01-01T00:00:00Z",
            ],
            "--lat 95",
        ),
        (
            vec!["sun", "--lat", "55", "--lon", "12", "--time", "2026-13-01"],
            "RFC 3339",
        ),
        (
            vec![
                "sky",
                "eval",
                "--turbidity",
                "20",
                "--sun-zenith",
                "30",
                "--view-zenith",
                "0",
            ],
            "turbidity 20",
        ),
        (vec!["color", "blackbody", "-5"], "temperature"),
    ] {
        let out = heliodon(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
    }
}

#[test]
fn color_blackbody_and_spectrum() {
    // Planckian locus at 6504 K: (0.31352, 0.32363) (CIE 015:2018 / Wyszecki & Stiles).
    let v = json(&["color", "blackbody", "6504", "--json"]);
    assert_near(num(&v, "x"), 0.31352, 3e-4, "x");
    assert_near(num(&v, "y"), 0.32363, 3e-4, "y");
    assert_near(num(&v, "Y"), 1.0, 1e-12, "normalised Y");
    assert_eq!(v["rgb"].as_array().unwrap().len(), 3);

    // A D65 spectrum file gives D65's white point and linear sRGB (1, 1, 1).
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("d65.csv");
    let d65 = include_str!("../../heliodon-color/data/cie_d65_spd.csv");
    std::fs::write(&file, d65).unwrap();
    let v = json(&["color", "spectrum", file.to_str().unwrap(), "--json"]);
    assert_near(num(&v, "x"), 0.31272, 1e-4, "x");
    assert_near(num(&v, "y"), 0.32903, 1e-4, "y");
    for c in v["rgb"].as_array().unwrap() {
        assert_near(c.as_f64().unwrap(), 1.0, 2e-3, "rgb");
    }
}

#[test]
fn sky_eval_matches_hand_checked_preetham() {
    // T = 3, θs = 45°, view θ = 60° at 90° from the sun's azimuth: Y = 7318.75 cd/m²,
    // x = 0.25027, y = 0.26203 (Preetham 1999 App. A.2 by hand; see preetham1999/sky.rs).
    let v = json(&[
        "sky",
        "eval",
        "--model",
        "preetham",
        "--turbidity",
        "3",
        "--sun-zenith",
        "45",
        "--sun-azimuth",
        "0",
        "--view-zenith",
        "60",
        "--view-azimuth",
        "90",
        "--json",
    ]);
    assert_near(num(&v, "luminance_cd_m2"), 7318.75, 0.05, "luminance");
    // x, y are those of the reconstructed daylight spectrum, within 0.004 of Perez's.
    assert_near(num(&v, "x"), 0.25027, 4e-3, "x");
    assert_near(num(&v, "y"), 0.26203, 4e-3, "y");
}

fn read(path: &Path) -> heliodon_image::RgbImage {
    heliodon_image::codec::read(path, &heliodon_image::Limits::default()).unwrap()
}

#[test]
fn sky_render_writes_linear_images_in_physical_units() {
    let dir = tempfile::tempdir().unwrap();
    let zenith = json(&[
        "sky",
        "eval",
        "--turbidity",
        "3",
        "--sun-zenith",
        "40",
        "--sun-azimuth",
        "120",
        "--view-zenith",
        "0",
        "--json",
    ]);
    let zenith_cd = num(&zenith, "luminance_cd_m2");
    for ext in ["exr", "hdr"] {
        let path = dir.path().join(format!("sky.{ext}"));
        let out = heliodon(&[
            "sky",
            "render",
            "--turbidity",
            "3",
            "--sun-zenith",
            "40",
            "--sun-azimuth",
            "120",
            "--projection",
            "fisheye",
            "--width",
            "65",
            "--no-sun",
            "-o",
            path.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let image = read(&path);
        assert_eq!((image.width(), image.height()), (65, 65));
        // The fisheye's centre pixel looks at the zenith.
        let [r, g, b] = image.get(32, 32);
        let cd = 683.0 * (0.2126 * r + 0.7152 * g + 0.0722 * b) as f64;
        // RGBE keeps 8 mantissa bits (< 1 % error); EXR is float.
        assert_near(cd, zenith_cd, zenith_cd * 0.01, ext);
        // Corners are outside the fisheye's disk: black.
        assert_eq!(image.get(0, 0), [0.0; 3]);
    }
}

#[test]
fn sky_day_sequence_writes_frames_and_a_contact_sheet() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("day").join("sky.png");
    let out = heliodon(&[
        "sky",
        "render",
        "--lat",
        "55.7858",
        "--lon",
        "12.5233",
        "--date",
        "2026-06-21",
        "--utc-offset",
        "+02:00",
        "--frames",
        "3",
        "--projection",
        "fisheye",
        "--width",
        "32",
        "-o",
        out_path.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for name in ["sky_000.png", "sky_001.png", "sky_002.png", "sky_sheet.png"] {
        assert!(
            dir.path().join("day").join(name).is_file(),
            "{name} missing"
        );
    }
    // The middle frame is near noon: brighter than the first, just after sunrise.
    let mean = |name: &str| {
        let image = read(&dir.path().join("day").join(name));
        image.data().iter().map(|&v| f64::from(v)).sum::<f64>() / image.data().len() as f64
    };
    assert!(mean("sky_001.png") > mean("sky_000.png"));
}

#[test]
fn sky_compare_tabulates_and_lays_out_one_row_per_model() {
    let dir = tempfile::tempdir().unwrap();
    let sheet = dir.path().join("cmp.png");
    let sheet_arg = sheet.to_str().unwrap();
    let v = json(&[
        "sky",
        "compare",
        "--models",
        "preetham",
        "--sun-elevations",
        "10,45",
        "--width",
        "32",
        "--save-tiles",
        "-o",
        sheet_arg,
        "--json",
    ]);
    let cols = v["models"][0]["columns"].as_array().unwrap();
    assert_eq!(cols.len(), 2);
    // The zenith luminance is the model's, as `sky eval` gives it for the same sun.
    let eval = json(&[
        "sky",
        "eval",
        "--sun-zenith",
        "45",
        "--view-zenith",
        "0",
        "--json",
    ]);
    assert_near(
        num(&cols[1], "zenith_luminance_cd_m2"),
        num(&eval, "luminance_cd_m2"),
        1e-6 * num(&eval, "luminance_cd_m2"),
        "zenith luminance",
    );
    // Global = direct normal × sin(elevation) + diffuse (level ground).
    let global = num(&cols[1], "sun_normal_illuminance_lux") * 45f64.to_radians().sin()
        + num(&cols[1], "diffuse_horizontal_lux");
    assert_near(
        num(&cols[1], "global_horizontal_lux"),
        global,
        1e-6 * global,
        "global",
    );
    // A clear sky's diffuse horizontal illuminance at 45° is of the order of 10–20 klx
    // (e.g. Darula & Kittler's CIE clear-sky tables); the low sun gives less.
    let diffuse = num(&cols[1], "diffuse_horizontal_lux");
    assert!((5e3..4e4).contains(&diffuse), "{diffuse} lx");
    assert!(num(&cols[0], "diffuse_horizontal_lux") < diffuse);
    let one_row = read(&sheet);
    assert!(dir.path().join("cmp_preetham_001.exr").is_file());

    // The saved tiles come back as an extra row: the sheet grows by one row.
    let pattern = dir.path().join("cmp_preetham_{i}.exr");
    let pattern = pattern.to_str().unwrap().replace("{i}", "00{i}");
    let extra = format!("again={pattern}");
    let out = heliodon(&[
        "sky",
        "compare",
        "--models",
        "preetham",
        "--sun-elevations",
        "10,45",
        "--width",
        "32",
        "--extra",
        &extra,
        "-o",
        sheet_arg,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let two_rows = read(&sheet);
    assert_eq!(two_rows.width(), one_row.width());
    assert!(two_rows.height() > one_row.height() + 32);

    // Bad input names the problem and exits with 2.
    for args in [
        vec![
            "sky",
            "compare",
            "--models",
            "nope",
            "--sun-elevations",
            "10",
            "-o",
            sheet_arg,
        ],
        vec!["sky", "compare", "--sun-elevations", "95", "-o", sheet_arg],
        vec![
            "sky",
            "compare",
            "--models",
            "preetham",
            "--sun-elevations",
            "10",
            "--albedo",
            "2",
            "-o",
            sheet_arg,
        ],
        vec![
            "sky",
            "compare",
            "--models",
            "preetham",
            "--sun-elevations",
            "10",
            "--exposure",
            "200",
            "-o",
            sheet_arg,
        ],
    ] {
        let out = heliodon(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
    }
}

#[test]
fn the_atmosphere_has_twilight_and_its_own_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let run = |sun_zenith: &str, view_zenith: &str, extra: &[&str]| {
        let mut args = vec![
            "sky",
            "eval",
            "--model",
            "atmosphere",
            "--sun-zenith",
            sun_zenith,
            "--view-zenith",
            view_zenith,
            "--view-azimuth",
            "180",
            "--json",
        ];
        args.extend_from_slice(extra);
        let out = Command::new(env!("CARGO_BIN_EXE_heliodon"))
            .args(&args)
            .env("HELIODON_CACHE_DIR", dir.path())
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        num(
            &serde_json::from_slice::<Value>(&out.stdout).unwrap(),
            "luminance_cd_m2",
        )
    };
    // Sun 4° below the horizon: civil twilight, a lit sky of the order of 10 cd/m² at the
    // zenith (an order-of-magnitude check: the model's own converged zenith values at −3°
    // and −6° are 25.8 and 1.18 cd/m², heliodon-atmosphere's config docs).
    let twilight = run("94", "0", &[]);
    assert!((1.0..30.0).contains(&twilight), "{twilight} cd/m²");
    // The tables went to the cache directory.
    assert!(std::fs::read_dir(dir.path()).unwrap().count() > 0);
    // Its own parameters change the sky: 5° from a sun 30° up, the aureole is forward
    // scattering by aerosols, so an almost aerosol-free sky (τ₅₅₀ 0.01 against turbidity 3's
    // 0.20) is much darker there.
    let hazy = run("60", "55", &[]);
    let clean = run("60", "55", &["--aod", "0.01"]);
    assert!(clean < 0.5 * hazy, "{clean} vs {hazy} cd/m²");
    // A day from civil dawn: the first frame has the sun 6° down, and a lit sky.
    let frames = dir.path().join("tw.exr");
    let out = Command::new(env!("CARGO_BIN_EXE_heliodon"))
        .args([
            "sky",
            "render",
            "--model",
            "atmosphere",
            "--lat",
            "55.7858",
            "--lon",
            "12.5233",
            "--date",
            "2026-03-20",
            "--frames",
            "2",
            "--lowest-elevation",
            "-6",
            "--projection",
            "fisheye",
            "--width",
            "32",
            "-o",
            frames.to_str().unwrap(),
        ])
        .env("HELIODON_CACHE_DIR", dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let dawn = read(&dir.path().join("tw_000.exr"));
    assert!(
        dawn.data().iter().any(|&v| v > 0.0),
        "a twilight sky at dawn"
    );
    // They belong to the atmosphere only; and bad values are input errors.
    for args in [
        vec![
            "sky",
            "eval",
            "--model",
            "hosek",
            "--sun-zenith",
            "40",
            "--view-zenith",
            "0",
            "--aod",
            "0.1",
        ],
        vec![
            "sky",
            "eval",
            "--model",
            "atmosphere",
            "--sun-zenith",
            "40",
            "--view-zenith",
            "0",
            "--altitude",
            "-3",
        ],
    ] {
        assert_eq!(heliodon(&args).status.code(), Some(2), "{args:?}");
    }
}

#[test]
fn sun_path_and_emitter() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("sunpath.png");
    let out = heliodon(&[
        "sun",
        "path",
        "--lat",
        "55.78",
        "--lon",
        "12.52",
        "--year",
        "2026",
        "-o",
        png.to_str().unwrap(),
        "--width",
        "400",
        "--height",
        "300",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(read(&png).width(), 400);

    // The lecture's exercise: E = P / (4π d²) = 3.91e26 / (4π (1.5e11)²) = 1382.9 W/m².
    let v = json(&["sun", "emitter", "--json"]);
    assert_near(num(&v, "irradiance_w_m2"), 1382.9, 0.1, "irradiance");
    assert_near(num(&v, "power_on_1cm2_w"), 0.13829, 1e-4, "1 cm² patch");
}

#[test]
fn every_command_has_help() {
    for args in [
        vec!["--help"],
        vec!["color", "--help"],
        vec!["color", "blackbody", "--help"],
        vec!["sun", "--help"],
        vec!["sun", "path", "--help"],
        vec!["sky", "eval", "--help"],
        vec!["sky", "render", "--help"],
        vec!["sky", "compare", "--help"],
    ] {
        let out = heliodon(&args);
        assert!(out.status.success(), "{args:?}");
        assert!(String::from_utf8_lossy(&out.stdout).contains("Usage"));
    }
}

/// A small linear test image with a known luminance range, written as `.pfm`.
fn write_test_hdr(dir: &Path) -> std::path::PathBuf {
    let mut image = heliodon_image::RgbImage::new(64, 32);
    for y in 0..32 {
        for x in 0..64 {
            // 1e-2 … 1e2 across the width, a colour tint down the height.
            let l = 10f32.powf(-2.0 + 4.0 * x as f32 / 63.0);
            image.set(x, y, [l, l * (0.5 + y as f32 / 62.0), l * 0.25]);
        }
    }
    let path = dir.join("ramp.pfm");
    heliodon_image::codec::write(&path, &image, &Default::default()).unwrap();
    path
}

#[test]
fn convert_and_info_keep_the_pixels() {
    let dir = tempfile::tempdir().unwrap();
    let pfm = write_test_hdr(dir.path());
    let exr = dir.path().join("ramp.exr");
    let out = heliodon(&["convert", pfm.to_str().unwrap(), exr.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        read(&exr),
        read(&pfm),
        "float EXR keeps float PFM pixels exactly"
    );
    let v = json(&["info", exr.to_str().unwrap(), "--json"]);
    assert_eq!(v["width"], 64);
    assert_eq!(v["nan_count"], 0);
    // Max luminance: 0.2126·100 + 0.7152·100·1.0 + 0.0722·25 = 94.585 (last column, last row).
    assert_near(num(&v, "max_luminance"), 94.585, 0.01, "max luminance");
    // A missing or malformed input is an input error.
    let missing = heliodon(&["info", "no-such-file.exr"]);
    assert_eq!(missing.status.code(), Some(2));
    let garbage = dir.path().join("garbage.hdr");
    std::fs::write(
        &garbage,
        b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 99999999 +X 99999999\n",
    )
    .unwrap();
    let bad = heliodon(&["info", garbage.to_str().unwrap()]);
    assert_eq!(bad.status.code(), Some(2));
}

#[test]
fn tonemap_one_operator_and_the_contact_sheet() {
    let dir = tempfile::tempdir().unwrap();
    let pfm = write_test_hdr(dir.path());
    let png = dir.path().join("ramp.png");
    let out = heliodon(&[
        "tonemap",
        pfm.to_str().unwrap(),
        "-o",
        png.to_str().unwrap(),
        "--operator",
        "scale-gamma",
        "--param",
        "scale=0.01",
        "--param",
        "gamma=1",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Read back encoded: (0.01 · R)^(1/1) at the brightest pixel = 1.0 (clipped), at the
    // darkest 0.01 · 0.01 = 1e-4 → code 0.
    let options = heliodon_image::ReadOptions {
        png: heliodon_image::PngTransfer::Encoded,
        ..Default::default()
    };
    let image =
        heliodon_image::codec::read_with(&png, &heliodon_image::Limits::default(), &options)
            .unwrap()
            .image;
    assert_eq!(image.get(63, 0)[0], 1.0);
    assert_eq!(image.get(0, 0)[0], 0.0);
    let sheet = dir.path().join("sheet.png");
    let out = heliodon(&[
        "tonemap",
        pfm.to_str().unwrap(),
        "--all",
        "-o",
        sheet.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(read(&sheet).width() > 4 * 64, "four tiles per row");
    let bad = heliodon(&[
        "tonemap",
        pfm.to_str().unwrap(),
        "-o",
        png.to_str().unwrap(),
        "--operator",
        "nope",
    ]);
    assert_eq!(bad.status.code(), Some(2));
}

#[test]
fn merge_recovers_radiance_from_a_synthetic_bracket() {
    // A bracket made with the lecture's scale+gamma as a camera (γ = 2.2, exposure s = Δt),
    // 5 exposures one stop apart; the merged radiance must match the source up to one global
    // scale within a few per cent where some exposure is well exposed.
    let dir = tempfile::tempdir().unwrap();
    let pfm = write_test_hdr(dir.path());
    let mut files = Vec::new();
    let mut times = Vec::new();
    for k in 0..5 {
        let t = 0.01 * 2f64.powi(2 * k);
        let png = dir.path().join(format!("e{k}.png"));
        let scale = format!("scale={t}");
        let out = heliodon(&[
            "tonemap",
            pfm.to_str().unwrap(),
            "-o",
            png.to_str().unwrap(),
            "--operator",
            "scale-gamma",
            "--param",
            &scale,
            "--param",
            "gamma=2.2",
        ]);
        assert!(out.status.success());
        files.push(png.to_str().unwrap().to_string());
        times.push(t.to_string());
    }
    let merged = dir.path().join("merged.exr");
    let csv = dir.path().join("response.csv");
    let times = times.join(",");
    let mut args: Vec<&str> = vec!["merge"];
    args.extend(files.iter().map(String::as_str));
    args.extend([
        "--times",
        &times,
        "-o",
        merged.to_str().unwrap(),
        "--save-response",
        csv.to_str().unwrap(),
        "--json",
    ]);
    let v = json(&args);
    assert_eq!(v["exposures"], 5);
    let truth = read(&pfm);
    let hdr = read(&merged);
    // Fix the global scale on a mid-range pixel, then compare the green channel along a row.
    let k = truth.get(32, 16)[1] / hdr.get(32, 16)[1];
    for x in (8..60).step_by(4) {
        let (t, m) = (truth.get(x, 16)[1], hdr.get(x, 16)[1] * k);
        assert!((m / t - 1.0).abs() < 0.05, "x={x}: {m} vs {t}");
    }
    assert!(std::fs::read_to_string(&csv).unwrap().lines().count() >= 257);
    // Without times and without EXIF, merge says so.
    let no_exif = heliodon(&[
        "merge",
        &files[0],
        &files[1],
        "-o",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(no_exif.status.code(), Some(2));
}

#[test]
fn render_twilight_frames_under_the_atmosphere() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("twilight.toml");
    std::fs::write(
        &scene,
        r#"
        [camera]
        position = [0, 1, 3]
        look_at = [0, 0.3, 0]
        [film]
        width = 16
        height = 12
        spp = 2
        output = "out/t.exr"
        [[shape]]
        type = "plane"
        size = [10, 10]
        [sky]
        model = "atmosphere"
        ground_albedo = 0.3
        aerosol_optical_depth = 0.1
        angstrom_exponent = 1.2
        [sun]
        latitude_deg = 55.7858
        longitude_deg = 12.5233
        time = "2026-03-20T12:00:00+01:00"
        [animation]
        start = "dawn"
        end = "sunrise"
        frames = 2
        "#,
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_heliodon"))
        .args(["render", scene.to_str().unwrap(), "--json"])
        .env("HELIODON_CACHE_DIR", dir.path().join("cache"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Both frames lie between civil dawn and sunrise: the sun is down, yet the sky lights
    // the plane (twilight), and nothing is black.
    for name in ["t_0000.exr", "t_0001.exr"] {
        let image = read(&dir.path().join("out").join(name));
        let mean =
            image.data().iter().map(|&v| f64::from(v)).sum::<f64>() / image.data().len() as f64;
        assert!(mean > 0.0 && mean.is_finite(), "{name}: {mean}");
    }
    let later = read(&dir.path().join("out/t_0001.exr"));
    let earlier = read(&dir.path().join("out/t_0000.exr"));
    let sum = |i: &heliodon_image::RgbImage| i.data().iter().map(|&v| f64::from(v)).sum::<f64>();
    assert!(
        sum(&later) > sum(&earlier),
        "the sky brightens towards sunrise"
    );
}

#[test]
fn render_a_scene_file_and_report_bad_keys() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.toml");
    std::fs::write(
        &scene,
        r#"
        [camera]
        position = [0, 1, 3]
        look_at = [0, 0.3, 0]
        [film]
        width = 32
        height = 24
        spp = 4
        output = "out/frame.exr"
        [[shape]]
        type = "plane"
        size = [10, 10]
        material = { type = "diffuse", reflectance = [0.2, 0.5, 0.2] }
        [[shape]]
        type = "sphere"
        radius = 0.3
        translate = [0, 0.3, 0]
        [sky]
        model = "preetham"
        [sun]
        zenith_deg = 40
        azimuth_deg = 200
        "#,
    )
    .unwrap();
    let out = heliodon(&["render", scene.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for name in ["frame.exr", "frame.png", "frame_alpha.png"] {
        assert!(dir.path().join("out").join(name).is_file(), "{name}");
    }
    // Reuses a frame that is up to date, re-renders with --force.
    let again = json(&["render", scene.to_str().unwrap(), "--json"]);
    assert_eq!(again["frames_reused"], 1);
    let forced = json(&["render", scene.to_str().unwrap(), "--json", "--force"]);
    assert_eq!(forced["frames_reused"], 0);
    let text = std::fs::read_to_string(&scene)
        .unwrap()
        .replace("look_at", "lookat");
    std::fs::write(&scene, text).unwrap();
    let bad = heliodon(&["render", scene.to_str().unwrap()]);
    assert_eq!(bad.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&bad.stderr);
    assert!(
        stderr.contains("scene.toml") && stderr.contains("lookat"),
        "{stderr}"
    );
}

#[test]
fn envmap_convert_and_sun() {
    // A latlong map with a bright 2° disk at elevation 30°, azimuth 120° (clockwise from
    // North), found again by `envmap sun` and preserved by a round trip through the angular map.
    let dir = tempfile::tempdir().unwrap();
    let mut image = heliodon_image::RgbImage::new(256, 128);
    image.data_mut().fill(0.5);
    let (el, az) = (30f64.to_radians(), 120f64.to_radians());
    let sun = glam::DVec3::new(el.cos() * az.sin(), el.sin(), -el.cos() * az.cos());
    heliodon_envmap::disk::add_disk(
        &mut image,
        &heliodon_envmap::projection::LatLong,
        sun,
        2f64.to_radians(),
        [1e5; 3],
    );
    let map = dir.path().join("map.exr");
    heliodon_image::codec::write(&map, &image, &Default::default()).unwrap();
    let v = json(&["envmap", "sun", map.to_str().unwrap(), "--json"]);
    assert_near(num(&v["sun"], "elevation_deg"), 30.0, 0.5, "elevation");
    assert_near(num(&v["sun"], "azimuth_deg"), 120.0, 0.5, "azimuth");
    let probe = dir.path().join("probe.exr");
    let out = heliodon(&[
        "envmap",
        "convert",
        map.to_str().unwrap(),
        probe.to_str().unwrap(),
        "--to",
        "angular",
        "--width",
        "256",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json(&[
        "envmap",
        "sun",
        probe.to_str().unwrap(),
        "--projection",
        "angular",
        "--json",
    ]);
    assert_near(
        num(&v["sun"], "elevation_deg"),
        30.0,
        1.0,
        "elevation in the probe",
    );
    assert_near(
        num(&v["sun"], "azimuth_deg"),
        120.0,
        1.0,
        "azimuth in the probe",
    );
    let bad = heliodon(&[
        "envmap",
        "convert",
        map.to_str().unwrap(),
        probe.to_str().unwrap(),
        "--to",
        "cylinder",
    ]);
    assert_eq!(bad.status.code(), Some(2));
}

/// A four-frame day of a sphere on a plane, 16 × 12 at 2 spp, writing `out/d.exr`.
const DAY_SCENE: &str = r#"
    [camera]
    position = [0, 1, 3]
    look_at = [0, 0.3, 0]
    [film]
    width = 16
    height = 12
    spp = 2
    output = "out/d.exr"
    [[shape]]
    type = "plane"
    size = [10, 10]
    [[shape]]
    type = "sphere"
    radius = 0.3
    translate = [0, 0.3, 0]
    [sky]
    model = "preetham"
    [sun]
    latitude_deg = 55.7858
    longitude_deg = 12.5233
    time = "2026-03-20T12:00:00+01:00"
    [animation]
    start = "sunrise"
    end = "sunset"
    frames = 4
"#;

fn render_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_heliodon"))
        .current_dir(dir)
        .arg("render")
        .args(args)
        .env_remove("JOB_COMPLETION_INDEX")
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .unwrap()
}

fn render_json_in(dir: &Path, args: &[&str]) -> Value {
    let mut all = args.to_vec();
    all.push("--json");
    let out = render_in(dir, &all);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn a_sequence_rerenders_exactly_what_changed() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("day.toml"), DAY_SCENE).unwrap();
    let first = render_json_in(dir.path(), &["day.toml"]);
    assert_eq!(first["frames_rendered"].as_array().unwrap().len(), 4);
    assert!(dir.path().join("out/d_sheet.png").is_file());
    assert!(dir.path().join("out/d_anim.png").is_file());
    // The video (issue 9): an MP4 whose first box is `ftyp`, reported in the JSON.
    let video = std::fs::read(dir.path().join("out/d.mp4")).unwrap();
    assert!(video.len() > 8 && &video[4..8] == b"ftyp", "not an MP4");
    assert!(first["video"].as_str().unwrap().ends_with("d.mp4"));
    // Nothing changed: nothing to do.
    let again = render_json_in(dir.path(), &["day.toml"]);
    assert_eq!(again["frames_reused"], 4);
    // More samples for frames 1..2: exactly those are re-rendered (the issue's
    // `--frames 3..5 --spp 64` that rendered nothing).
    let more = render_json_in(
        dir.path(),
        &["day.toml", "--frame-range", "1..2", "--spp", "4"],
    );
    let rendered: Vec<u64> = more["frames_rendered"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["frame"].as_u64().unwrap())
        .collect();
    assert_eq!(rendered, [1, 2]);
    // A preview goes beside the frames and never replaces one.
    let before = std::fs::read(dir.path().join("out/d_0000.png")).unwrap();
    render_json_in(dir.path(), &["day.toml", "--preview"]);
    assert!(dir.path().join("out/d_preview_0000.png").is_file());
    assert_eq!(
        std::fs::read(dir.path().join("out/d_0000.png")).unwrap(),
        before
    );
    let after_preview = render_json_in(dir.path(), &["day.toml", "--frame-range", "0"]);
    assert_eq!(after_preview["frames_reused"], 1);
    // A change in the scene re-renders every frame.
    let brighter = DAY_SCENE.replace(
        "type = \"plane\"",
        "type = \"plane\"\n    material = { type = \"diffuse\", reflectance = [0.6, 0.6, 0.6] }",
    );
    std::fs::write(dir.path().join("day.toml"), brighter).unwrap();
    let changed = render_json_in(dir.path(), &["day.toml"]);
    assert_eq!(changed["frames_reused"], 0);
    // An invalid scene is refused even though every output exists.
    std::fs::write(
        dir.path().join("day.toml"),
        DAY_SCENE.replace("model = \"preetham\"", "model = \"preetam\""),
    )
    .unwrap();
    let bad = render_in(dir.path(), &["day.toml"]);
    assert_eq!(bad.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&bad.stderr);
    assert!(
        stderr.contains("preetam") && stderr.contains("uniform, none"),
        "{stderr}"
    );
}

#[test]
fn a_frame_whose_layer_failed_is_not_done() {
    // Issue 14 item 5: the alpha layer's path is a directory, so writing it fails after
    // the PNG was written; the next run must render the frame again.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("day.toml"), DAY_SCENE).unwrap();
    std::fs::create_dir_all(dir.path().join("out/d_0000_alpha.png")).unwrap();
    let failed = render_in(dir.path(), &["day.toml", "--frame-range", "0"]);
    assert!(!failed.status.success());
    assert!(dir.path().join("out/d_0000.png").is_file());
    std::fs::remove_dir(dir.path().join("out/d_0000_alpha.png")).unwrap();
    let again = render_json_in(dir.path(), &["day.toml", "--frame-range", "0"]);
    assert_eq!(again["frames_reused"], 0);
    assert!(dir.path().join("out/d_0000_alpha.png").is_file());
}

#[test]
fn shards_rendered_apart_equal_one_run_byte_for_byte() {
    let one = tempfile::tempdir().unwrap();
    let farm = tempfile::tempdir().unwrap();
    for dir in [one.path(), farm.path()] {
        std::fs::write(dir.join("day.toml"), DAY_SCENE).unwrap();
    }
    render_json_in(one.path(), &["day.toml"]);
    // Shard 0 from the flag, shard 1 from a Kubernetes Indexed Job's variables.
    let zero = render_json_in(farm.path(), &["day.toml", "--shard", "0/2"]);
    assert_eq!(zero["frames_rendered"].as_array().unwrap().len(), 2);
    assert!(zero["sheet"].is_null(), "a shard does not assemble");
    let out = Command::new(env!("CARGO_BIN_EXE_heliodon"))
        .current_dir(farm.path())
        .args(["render", "day.toml", "--json"])
        .env("JOB_COMPLETION_INDEX", "1")
        .env("JOB_COMPLETION_COUNT", "2")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let one_shard: Value = serde_json::from_slice(&out.stdout).unwrap();
    let frames: Vec<u64> = one_shard["frames_rendered"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["frame"].as_u64().unwrap())
        .collect();
    assert_eq!(frames, [2, 3]);
    let assembled = render_in(farm.path(), &["day.toml", "--assemble"]);
    assert!(
        assembled.status.success(),
        "{}",
        String::from_utf8_lossy(&assembled.stderr)
    );
    let mut names: Vec<String> = std::fs::read_dir(one.path().join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    // Four layers and a record per frame; the sheet, the animation and the MP4.
    assert_eq!(names.len(), 4 * 4 + 3, "{names:?}");
    assert!(names.contains(&"d.mp4".to_string()), "{names:?}");
    for name in names {
        let a = std::fs::read(one.path().join("out").join(&name)).unwrap();
        let b = std::fs::read(farm.path().join("out").join(&name)).unwrap();
        assert!(a == b, "{name} differs between one run and the shards");
    }
}

#[test]
fn one_exposure_darkens_the_ends_of_the_day() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("day.toml"), DAY_SCENE).unwrap();
    let report = render_json_in(dir.path(), &["day.toml"]);
    assert!(report["exposure_ev100"].as_f64().unwrap().is_finite());
    let mean = |name: &str| {
        let image = read(&dir.path().join("out").join(name));
        image.data().iter().map(|&v| f64::from(v)).sum::<f64>() / image.data().len() as f64
    };
    // Frames 0 and 3 are about 1.5 h after sunrise and before sunset, 1 and 2 near noon.
    let one_exposure = mean("d_0000.png") / mean("d_0001.png");
    assert!(one_exposure < 0.9, "{one_exposure}");
    assert!(mean("d_0003.png") < 0.9 * mean("d_0002.png"));
    // Per-frame exposure evens them out: each frame's key is metered on itself (0.47 → 0.78
    // when written; what remains is the content, long shadows under a low sun).
    let even = render_json_in(dir.path(), &["day.toml", "--exposure-mode", "per-frame"]);
    assert_eq!(even["frames_reused"], 0);
    let per_frame = mean("d_0000.png") / mean("d_0001.png");
    assert!(
        per_frame > 1.4 * one_exposure,
        "{per_frame} vs {one_exposure}"
    );
}

#[test]
fn render_refuses_what_would_hurt() {
    let dir = tempfile::tempdir().unwrap();
    // An output equal to an input (issue 14 item 9): the environment map would be replaced.
    let map = write_test_hdr(dir.path());
    let before = std::fs::read(&map).unwrap();
    let clash = format!(
        "{}\n[environment]\nfile = \"ramp.pfm\"\n",
        DAY_SCENE
            .replace("output = \"out/d.exr\"", "output = \"ramp.pfm\"")
            .split("[sky]")
            .next()
            .unwrap()
    );
    std::fs::write(dir.path().join("clash.toml"), clash).unwrap();
    let out = render_in(dir.path(), &["clash.toml"]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("overwrite the input"));
    assert_eq!(std::fs::read(&map).unwrap(), before);
    // An animation that starts after it ends (issue 14 item 12).
    std::fs::write(
        dir.path().join("back.toml"),
        DAY_SCENE
            .replace(
                "start = \"sunrise\"",
                "start = \"2026-03-20T18:00:00+01:00\"",
            )
            .replace("end = \"sunset\"", "end = \"2026-03-20T08:00:00+01:00\""),
    )
    .unwrap();
    let out = render_in(dir.path(), &["back.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("comes after"));
    // A keyword typo lists the keywords; a reversed range says so.
    std::fs::write(
        dir.path().join("typo.toml"),
        DAY_SCENE.replace("start = \"sunrise\"", "start = \"sunup\""),
    )
    .unwrap();
    let out = render_in(dir.path(), &["typo.toml"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("sunup") && stderr.contains("civil_dawn"),
        "{stderr}"
    );
    std::fs::write(dir.path().join("day.toml"), DAY_SCENE).unwrap();
    let out = render_in(dir.path(), &["day.toml", "--frame-range", "3..1"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("reversed"));
    // film.output outside the scene's folder and the current directory (item 12).
    let sub = dir.path().join("scenes");
    std::fs::create_dir(&sub).unwrap();
    std::fs::write(
        sub.join("far.toml"),
        DAY_SCENE.replace("output = \"out/d.exr\"", "output = \"../../far.exr\""),
    )
    .unwrap();
    let out = render_in(&sub, &["far.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("outside the scene's folder"));
    // Two missing folder levels need --mkdir.
    std::fs::write(
        dir.path().join("deep.toml"),
        DAY_SCENE.replace("output = \"out/d.exr\"", "output = \"a/b/d.exr\""),
    )
    .unwrap();
    let out = render_in(dir.path(), &["deep.toml", "--frame-range", "0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--mkdir"));
    let out = render_in(dir.path(), &["deep.toml", "--frame-range", "0", "--mkdir"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn sun_times_agree_with_nrel_spa_and_flag_polar_days() {
    // pvlib 0.13 sun_rise_set_transit_spa for DTU Lyngby on 2026-03-20 at UTC+1 (ΔT 69 s):
    // sunrise 06:12:25, transit 12:17:21, sunset 18:23:27.
    let v = json(&[
        "sun",
        "times",
        "--lat",
        "55.7858",
        "--lon",
        "12.5233",
        "--date",
        "2026-03-20",
        "--utc-offset",
        "+01:00",
        "--json",
    ]);
    let at = |key: &str| chrono::DateTime::parse_from_rfc3339(v[key].as_str().unwrap()).unwrap();
    let want = |hms: &str| {
        chrono::DateTime::parse_from_rfc3339(&format!("2026-03-20T{hms}+01:00")).unwrap()
    };
    for (key, hms) in [
        ("sunrise", "06:12:25"),
        ("solar_noon", "12:17:21"),
        ("sunset", "18:23:27"),
    ] {
        let off = (at(key) - want(hms)).num_seconds().abs();
        assert!(off < 60, "{key}: {} against {hms}", v[key]);
    }
    assert!(at("civil_dawn") < at("sunrise") && at("civil_dusk") > at("sunset"));
    assert_eq!(v["polar_day"], false);
    let north = json(&[
        "sun",
        "times",
        "--lat",
        "78.22",
        "--lon",
        "15.65",
        "--date",
        "2026-06-21",
        "--json",
    ]);
    assert_eq!(north["polar_day"], true);
    assert!(north["sunrise"].is_null() && north["sunset"].is_null());
    assert!(north["solar_noon"].is_string());
}

#[test]
fn sky_render_frames_share_one_exposure() {
    let dir = tempfile::tempdir().unwrap();
    let run = |mode: &str| {
        let out_path = dir.path().join(mode).join("sky.png");
        std::fs::create_dir_all(out_path.parent().unwrap()).unwrap();
        let out = heliodon(&[
            "sky",
            "render",
            "--lat",
            "55.7858",
            "--lon",
            "12.5233",
            "--date",
            "2026-03-20",
            "--frames",
            "6",
            "--projection",
            "fisheye",
            "--width",
            "32",
            "--tonemap",
            "reinhard2002",
            "--exposure-mode",
            mode,
            "-o",
            out_path.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let mean = |name: &str| {
            let image = read(&dir.path().join(mode).join(name));
            image.data().iter().map(|&v| f64::from(v)).sum::<f64>() / image.data().len() as f64
        };
        (mean("sky_000.png"), mean("sky_002.png"))
    };
    // Under one exposure the sky an hour after sunrise (sun at ~8°) is darker than near
    // noon (~32°); metered per frame, Reinhard's key brings them together.
    let (morning, noon) = run("sequence");
    eprintln!("one exposure: {morning} against {noon}");
    let (morning_auto, noon_auto) = run("per-frame");
    eprintln!("per frame: {morning_auto} against {noon_auto}");
    assert!(morning / noon < 0.95 * (morning_auto / noon_auto));
}

#[test]
fn a_span_without_sunrise_warns_and_a_missing_mesh_is_named_once() {
    let dir = tempfile::tempdir().unwrap();
    // Longyearbyen at midsummer: no sunrise, so the span is the whole day, with a warning.
    let polar = DAY_SCENE
        .replace("latitude_deg = 55.7858", "latitude_deg = 78.22")
        .replace("longitude_deg = 12.5233", "longitude_deg = 15.65")
        .replace("2026-03-20T12:00:00+01:00", "2026-06-21T12:00:00+01:00")
        .replace("frames = 4", "frames = 2");
    std::fs::write(dir.path().join("polar.toml"), polar).unwrap();
    let out = render_in(dir.path(), &["polar.toml", "--frame-range", "0", "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("no sunrise") && stderr.contains("midnight sun"),
        "{stderr}"
    );
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();
    // Frames at the centres of 00:00–24:00 halves: 06:00 and 18:00.
    let time = report["frames_rendered"][0]["time"].as_str().unwrap();
    assert!(time.starts_with("2026-06-21T06:00:00"), "{time}");
    let missing = DAY_SCENE.replace(
        "type = \"sphere\"\n    radius = 0.3",
        "type = \"mesh\"\n    file = \"nowhere.obj\"",
    );
    std::fs::write(dir.path().join("missing.toml"), missing).unwrap();
    let out = render_in(dir.path(), &["missing.toml"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.matches("nowhere.obj").count(), 1, "{stderr}");
}

/// One frame of [`DAY_SCENE`] (no `[animation]`), 32 × 24 at 8 spp, writing `f.exr`.
fn still_scene() -> String {
    let head = DAY_SCENE.split("[animation]").next().unwrap();
    head.replace("width = 16", "width = 32")
        .replace("height = 12", "height = 24")
        .replace("spp = 2", "spp = 8")
        .replace("out/d.exr", "f.exr")
}

/// RMS difference of two images, over every channel.
fn rms_difference(a: &heliodon_image::RgbImage, b: &heliodon_image::RgbImage) -> f64 {
    let sum: f64 = a
        .data()
        .iter()
        .zip(b.data())
        .map(|(x, y)| f64::from(x - y).powi(2))
        .sum();
    (sum / a.data().len() as f64).sqrt()
}

#[test]
fn denoise_lowers_the_noise_between_two_seeds() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("f.toml"), still_scene()).unwrap();
    let frame = |seed: &str, name: &str, extra: &[&str]| {
        let mut args = vec!["f.toml", "--seed", seed, "-o", name];
        args.extend_from_slice(extra);
        let report = render_json_in(dir.path(), &args);
        (report, read(&dir.path().join(name)))
    };
    let (_, raw1) = frame("1", "raw1.exr", &[]);
    let (_, raw2) = frame("2", "raw2.exr", &[]);
    let (report, clean1) = frame("1", "clean1.exr", &["--denoise"]);
    assert_eq!(report["denoise"], true);
    // `[film] denoise = true` is the same switch.
    std::fs::write(
        dir.path().join("f.toml"),
        still_scene().replace("spp = 8", "spp = 8\n    denoise = true"),
    )
    .unwrap();
    let (_, clean2) = frame("2", "clean2.exr", &[]);
    let raw = rms_difference(&raw1, &raw2);
    let clean = rms_difference(&clean1, &clean2);
    assert!(raw1.data() != clean1.data(), "denoising changed nothing");
    assert!(
        clean < 0.8 * raw,
        "two-seed RMS difference {clean} denoised vs {raw} raw"
    );
}

/// `--spread` (or `[film] spread = true`) spends the spp as a mean, reported in the JSON
/// and the frame record, and writes the samples each pixel took as `_spp.png` (which a
/// fixed-spp render does not); with `--adaptive` it is an error naming both.
#[test]
fn spread_sampling_reports_its_mean_and_refuses_adaptive() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("f.toml"), still_scene()).unwrap();
    let spp_layer = dir.path().join("f_spp.png");
    render_json_in(dir.path(), &["f.toml", "--spp", "32"]);
    assert!(!spp_layer.exists());
    let spread = render_json_in(dir.path(), &["f.toml", "--spp", "32", "--spread"]);
    assert_eq!(spread["spread"], true);
    let mean = spread["frames_rendered"][0]["mean_spp"].as_f64().unwrap();
    assert!(
        (8.0..=128.0).contains(&mean) && mean != 32.0,
        "mean spp {mean}"
    );
    let record: Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("f.json")).unwrap()).unwrap();
    assert_eq!(record["spread"], true);
    assert_eq!(record["mean_spp"].as_f64(), Some(mean));
    assert!(
        record["layers"]
            .as_array()
            .unwrap()
            .iter()
            .any(|l| l == "f_spp.png"),
        "{record}"
    );
    // The layer's codes are the samples over the cap (4 × 32): their mean is the mean spp.
    let options = heliodon_image::ReadOptions {
        png: heliodon_image::PngTransfer::Encoded,
        ..Default::default()
    };
    let counts =
        heliodon_image::codec::read_with(&spp_layer, &heliodon_image::Limits::default(), &options)
            .unwrap()
            .image;
    let fractions: Vec<f32> = counts.data().iter().step_by(3).copied().collect();
    let layer_mean = fractions.iter().map(|&f| f64::from(f)).sum::<f64>() / fractions.len() as f64;
    assert!(
        (layer_mean * 128.0 - mean).abs() < 0.5,
        "{layer_mean} × 128 vs {mean}"
    );
    assert!(
        fractions.iter().any(|&f| f != fractions[0]),
        "a uniform layer"
    );
    std::fs::write(
        dir.path().join("f.toml"),
        still_scene().replace("spp = 8", "spp = 8\n    spread = true"),
    )
    .unwrap();
    let from_file = render_json_in(dir.path(), &["f.toml", "--spp", "32"]);
    assert_eq!(from_file["spread"], true);
    let both = render_in(dir.path(), &["f.toml", "--adaptive", "0.05"]);
    assert_eq!(both.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&both.stderr);
    assert!(
        stderr.contains("--spread") && stderr.contains("--adaptive"),
        "{stderr}"
    );
}

/// `--splits N` (or `[film] splits = N`) continues N paths a camera sample: reported in the
/// JSON and the frame record, a different image from one path at the same seed, which a
/// changed `--splits` re-renders (the frame record's fingerprint); outside [1, 64] it is a
/// one-line error naming the flag or the key, exit 2, and nothing is written. The same for
/// `--light-samples`.
#[test]
fn splits_are_reported_and_range_checked() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("f.toml"), still_scene()).unwrap();
    let one = render_json_in(dir.path(), &["f.toml"]);
    assert_eq!(one["splits"], 1);
    let plain = std::fs::read(dir.path().join("f.exr")).unwrap();
    let four = render_json_in(dir.path(), &["f.toml", "--splits", "4"]);
    assert_eq!(four["splits"], 4);
    assert_eq!(
        four["frames_rendered"].as_array().unwrap().len(),
        1,
        "{four}"
    );
    assert!(std::fs::read(dir.path().join("f.exr")).unwrap() != plain);
    let record: Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("f.json")).unwrap()).unwrap();
    assert_eq!(record["splits"], 4);
    let again = render_json_in(dir.path(), &["f.toml", "--splits", "4"]);
    assert_eq!(
        again["frames_rendered"].as_array().unwrap().len(),
        0,
        "{again}"
    );
    for bad in ["0", "65"] {
        let out = render_in(dir.path(), &["f.toml", "--splits", bad, "-o", "bad.exr"]);
        assert_eq!(out.status.code(), Some(2), "--splits {bad}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains("--splits") && stderr.lines().count() == 1,
            "{stderr}"
        );
        assert!(!dir.path().join("bad.exr").exists());
    }
    std::fs::write(
        dir.path().join("g.toml"),
        still_scene().replace("spp = 8", "spp = 8\n    splits = 100"),
    )
    .unwrap();
    let out = render_in(dir.path(), &["g.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("film.splits"));
    let lights = render_json_in(
        dir.path(),
        &["f.toml", "--splits", "4", "--light-samples", "2"],
    );
    assert_eq!(lights["light_samples"], 2);
    assert_eq!(
        lights["frames_rendered"].as_array().unwrap().len(),
        1,
        "{lights}"
    );
    let out = render_in(dir.path(), &["f.toml", "--light-samples", "0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--light-samples"));
}

#[test]
fn adaptive_sampling_takes_fewer_samples_and_checks_its_range() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("f.toml"), still_scene()).unwrap();
    let full = render_json_in(dir.path(), &["f.toml", "--spp", "64"]);
    assert_eq!(full["frames_rendered"][0]["mean_spp"], 64.0);
    let adaptive = render_json_in(dir.path(), &["f.toml", "--spp", "64", "--adaptive", "0.05"]);
    let mean = adaptive["frames_rendered"][0]["mean_spp"].as_f64().unwrap();
    assert!((16.0..64.0).contains(&mean), "mean spp {mean}");
    // The frame record says so too, and the option is in the fingerprint (re-rendered).
    assert_eq!(adaptive["frames_reused"], 0);
    let record: Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("f.json")).unwrap()).unwrap();
    assert_eq!(record["mean_spp"].as_f64(), Some(mean));
    // The same key in the scene file; out of range from either place names both.
    std::fs::write(
        dir.path().join("f.toml"),
        still_scene().replace("spp = 8", "spp = 8\n    adaptive_error = 2.0"),
    )
    .unwrap();
    for args in [&["f.toml"][..], &["f.toml", "--adaptive", "0"][..]] {
        let bad = render_in(dir.path(), args);
        assert_eq!(bad.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8_lossy(&bad.stderr);
        assert!(
            stderr.contains("film.adaptive_error") && stderr.contains("--adaptive"),
            "{stderr}"
        );
    }
}

/// Two lamps of unequal power over a grey plane, no sky and no sun, 32 × 24 at 16 spp,
/// writing `l.exr`; `film_extra` goes into `[film]`.
fn lamps_scene(film_extra: &str) -> String {
    format!(
        r#"
    [camera]
    position = [0, 2, 4]
    look_at = [0, 0, 0]
    [film]
    width = 32
    height = 24
    spp = 16
    output = "l.exr"
    {film_extra}
    [[shape]]
    type = "plane"
    size = [10, 10]
    [[light]]
    type = "point"
    position = [-1.5, 1, 0]
    lumens = 800
    [[light]]
    type = "point"
    position = [1.5, 0.5, 0]
    lumens = 100
    [sky]
    model = "none"
"#
    )
}

/// Mean of every channel of an image.
fn mean(image: &heliodon_image::RgbImage) -> f64 {
    image.data().iter().map(|&v| f64::from(v)).sum::<f64>() / image.data().len() as f64
}

#[test]
fn the_light_sampler_flag_and_key_pick_the_sampler() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("l.toml"), lamps_scene("")).unwrap();
    let nearby = render_json_in(dir.path(), &["l.toml"]);
    assert_eq!(nearby["frames_rendered"].as_array().unwrap().len(), 1);
    let near_image = read(&dir.path().join("l.exr"));
    // The flag is part of the frame's fingerprint: the frame is rendered again, not reused.
    let power = render_json_in(dir.path(), &["l.toml", "--light-sampler", "power"]);
    assert_eq!(power["frames_reused"], 0, "{power}");
    let power_image = read(&dir.path().join("l.exr"));
    // Another sampler draws other lamps for the same samples, so the pixels differ, but
    // both are unbiased: the image means agree (each is a mean over 12 288 samples whose
    // spread, set by the 8:1 lamps, is far under the 5 % allowed here).
    assert!(
        near_image.data() != power_image.data(),
        "the flag changed nothing"
    );
    let (a, b) = (mean(&near_image), mean(&power_image));
    assert!(
        a > 0.0 && (a - b).abs() < 0.05 * a,
        "means {a} nearby, {b} power"
    );
    // The scene key is the same switch: its frame is the flag's, byte for byte.
    std::fs::write(
        dir.path().join("l.toml"),
        lamps_scene("light_sampler = \"power\""),
    )
    .unwrap();
    render_json_in(dir.path(), &["l.toml", "--force"]);
    assert!(read(&dir.path().join("l.exr")).data() == power_image.data());
    // A bad name from either place exits 2, naming the key, the flag and the choices.
    std::fs::write(
        dir.path().join("l.toml"),
        lamps_scene("light_sampler = \"bvh\""),
    )
    .unwrap();
    for args in [&["l.toml"][..], &["l.toml", "--light-sampler", "bvh"][..]] {
        let bad = render_in(dir.path(), args);
        assert_eq!(bad.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8_lossy(&bad.stderr);
        assert!(
            stderr.contains("film.light_sampler")
                && stderr.contains("power, nearby")
                && stderr.lines().count() == 1,
            "{stderr}"
        );
    }
}

#[test]
fn sky_flags_take_visibility_linke_and_aerosol_type() {
    let eval = |extra: &[&str]| {
        let mut args = vec![
            "sky",
            "eval",
            "--sun-zenith",
            "40",
            "--view-zenith",
            "60",
            "--json",
        ];
        args.extend_from_slice(extra);
        json(&args)
    };
    // 23 km: Koschmieder's β = 3.912/23 − 0.0116 km⁻¹ over 1.2 km, τ₅₅₀ = 0.190 (α 1.3),
    // Preetham's T = (τ 0.55^1.3 + 0.04586) / 0.04608 = 2.89 (Preetham 1999 App. A.6).
    let hazy = eval(&["--visibility", "23"]);
    assert_near(num(&hazy, "turbidity"), 2.892, 0.005, "turbidity of 23 km");
    let linke = eval(&["--linke", "4"]);
    assert!(num(&linke, "turbidity") > 3.0, "{linke}");
    // The aerosol type changes the atmosphere's sky (another phase function and ω).
    let lum = |t: &str| {
        num(
            &eval(&["--model", "atmosphere", "--aerosol", t]),
            "luminance_cd_m2",
        )
    };
    let (continental, maritime) = (lum("continental"), lum("maritime"));
    assert!(continental.is_finite() && maritime.is_finite());
    assert!(
        (continental - maritime).abs() > 1e-3 * continental,
        "{continental} {maritime}"
    );
    for (args, words) in [
        (
            &["--turbidity", "3", "--visibility", "23"][..],
            // The errors name the flags as the scene keys spell them (the short ones are aliases).
            &["--visibility-km", "--turbidity"][..],
        ),
        (
            &["--aod", "0.1", "--linke", "3"][..],
            &["--linke-turbidity", "--aerosol-optical-depth"][..],
        ),
        (
            &["--visibility", "0.5"][..],
            &["--visibility-km", "0.5"][..],
        ),
        (
            &["--model", "atmosphere", "--aerosol", "dust"][..],
            &["dust", "maritime"][..],
        ),
        (
            &["--aerosol", "urban"][..],
            &["preetham", "aerosol type"][..],
        ),
    ] {
        let mut all = vec!["sky", "eval", "--sun-zenith", "40", "--view-zenith", "60"];
        all.extend_from_slice(args);
        let out = heliodon(&all);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        for w in words {
            assert!(stderr.contains(w), "{args:?}: {stderr}");
        }
    }
}

#[test]
fn scene_sky_takes_visibility_linke_and_aerosol_type() {
    let dir = tempfile::tempdir().unwrap();
    let scene = |sky: &str| still_scene().replace("model = \"preetham\"", sky);
    std::fs::write(dir.path().join("f.toml"), scene("model = \"preetham\"")).unwrap();
    render_json_in(dir.path(), &["f.toml", "-o", "plain.exr"]);
    std::fs::write(
        dir.path().join("f.toml"),
        scene("model = \"preetham\"\n    visibility_km = 10"),
    )
    .unwrap();
    render_json_in(dir.path(), &["f.toml", "-o", "hazy.exr"]);
    let (plain, hazy) = (
        read(&dir.path().join("plain.exr")),
        read(&dir.path().join("hazy.exr")),
    );
    assert!(
        plain.data() != hazy.data(),
        "10 km visibility changed nothing"
    );
    std::fs::write(
        dir.path().join("f.toml"),
        scene("model = \"atmosphere\"\n    aerosol = \"desert\"\n    linke_turbidity = 3"),
    )
    .unwrap();
    render_json_in(dir.path(), &["f.toml", "-o", "desert.exr"]);
    for (sky, words) in [
        (
            "model = \"preetham\"\n    turbidity = 3\n    linke_turbidity = 3",
            &["sky.linke_turbidity", "sky.turbidity"][..],
        ),
        (
            "model = \"preetham\"\n    visibility_km = 0.5",
            &["sky.visibility_km"][..],
        ),
        (
            "model = \"atmosphere\"\n    aerosol = \"dust\"",
            &["sky.aerosol", "dust", "continental"][..],
        ),
    ] {
        std::fs::write(dir.path().join("f.toml"), scene(sky)).unwrap();
        let out = render_in(dir.path(), &["f.toml"]);
        assert_eq!(out.status.code(), Some(2), "{sky}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        for w in words {
            assert!(stderr.contains(w), "{sky}: {stderr}");
        }
    }
}

/// `--precipitable-water-cm` / `[sky] precipitable_water_cm` and `--ground-spectrum` /
/// `[sky] ground_spectrum`: one name, one unit and the atmosphere's own range check
/// (`AtmosphereConfig::validate`) for the flag and the scene key; bad values give one line
/// and exit 2.
#[test]
fn water_and_ground_spectrum_flags_and_scene_keys() {
    let eval = |extra: &[&str]| {
        let mut args = vec![
            "sky",
            "eval",
            "--model",
            "atmosphere",
            "--sun-zenith",
            "60",
            "--view-zenith",
            "85",
            "--json",
        ];
        args.extend_from_slice(extra);
        num(&json(&args), "luminance_cd_m2")
    };
    // Grass is darker than the grey 0.2 in the visible (ȳ-weighted 0.067), so the low sky
    // it lights is darker; the water bands lie beyond 690 nm, where ȳ is small, so 5 cm
    // more water only dims the luminance a little.
    let grey = eval(&[]);
    let grass = eval(&["--ground-spectrum", "grass", "--precipitable-water-cm", "5"]);
    assert!(grass < grey && grass > 0.8 * grey, "{grass} {grey}");
    assert_eq!(eval(&["--ground-spectrum", "grey"]), grey);
    for (args, words) in [
        (
            &["--model", "atmosphere", "--precipitable-water-cm", "-1"][..],
            &["precipitable_water_cm", "-1", "0..=10 cm"][..],
        ),
        (
            &["--model", "atmosphere", "--water", "11"][..],
            &["precipitable_water_cm", "11"][..],
        ),
        (
            &["--model", "atmosphere", "--ground-spectrum", "sand"][..],
            &["--ground-spectrum", "sand", "grass", "grey"][..],
        ),
        (
            &["--ground-spectrum", "grass"][..],
            &["preetham", "ground spectrum"][..],
        ),
        (
            &["--model", "hosek", "--precipitable-water-cm", "2"][..],
            &["hosek", "precipitable water"][..],
        ),
    ] {
        let mut all = vec!["sky", "eval", "--sun-zenith", "40", "--view-zenith", "60"];
        all.extend_from_slice(args);
        let out = heliodon(&all);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(stderr.trim().lines().count(), 1, "{args:?}: {stderr}");
        for w in words {
            assert!(stderr.contains(w), "{args:?}: {stderr}");
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let scene = |sky: &str| still_scene().replace("model = \"preetham\"", sky);
    for (sky, words) in [
        (
            "model = \"atmosphere\"\n    precipitable_water_cm = 12",
            &["precipitable_water_cm", "12"][..],
        ),
        (
            "model = \"atmosphere\"\n    ground_spectrum = \"sand\"",
            &["sky.ground_spectrum", "sand", "grass"][..],
        ),
        (
            "model = \"preetham\"\n    ground_spectrum = \"grass\"",
            &["preetham", "ground spectrum"][..],
        ),
    ] {
        std::fs::write(dir.path().join("f.toml"), scene(sky)).unwrap();
        let out = render_in(dir.path(), &["f.toml"]);
        assert_eq!(out.status.code(), Some(2), "{sky}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(stderr.trim().lines().count(), 1, "{sky}: {stderr}");
        for w in words {
            assert!(stderr.contains(w), "{sky}: {stderr}");
        }
    }
}
