//! `[film] light_sampler` and `Scene::set_light_sampler` (the CLI's `--light-sampler`):
//! one name in the scene file, on the command line and in this library, and both samplers
//! render the same image up to noise.

use heliodon::scene::{RenderOptions, Scene};

/// A 32 × 16 view of a diffuse ground lit only by two lamps at different distances, so
/// that `power` and `nearby` choose differently at every pixel.
fn street(key: &str) -> String {
    format!(
        r#"
        [camera]
        position = [0, 3, 6]
        look_at = [0, 0, 0]
        fov_deg = 70
        [film]
        width = 32
        height = 16
        spp = 64
        max_depth = 2
        seed = 3
        output = "x.exr"
        {key}
        [sky]
        model = "none"
        [sun]
        enabled = false
        [[shape]]
        type = "plane"
        size = [40, 40]
        material = {{ type = "diffuse", reflectance = [0.5, 0.5, 0.5] }}
        [[light]]
        type = "point"
        position = [-3, 1.5, 0]
        lumens = 800
        [[light]]
        type = "point"
        position = [6, 4, -4]
        lumens = 6000
        "#
    )
}

/// Green radiance of frame 0's pixels.
fn green(scene: &Scene, seed: u64) -> Vec<f64> {
    let options = RenderOptions {
        seed: Some(seed),
        ..RenderOptions::default()
    };
    let frame = scene.render_frame(0, &options).unwrap();
    frame.radiance.pixels().map(|p| f64::from(p[1])).collect()
}

#[test]
fn the_scene_key_and_the_setter_pick_the_light_sampler() {
    let default = Scene::from_toml_str(&street(""), ".").unwrap();
    assert_eq!(default.light_sampler().unwrap(), "nearby");
    let mut power = Scene::from_toml_str(&street("light_sampler = \"power\""), ".").unwrap();
    assert_eq!(power.light_sampler().unwrap(), "power");
    let nearby = Scene::from_toml_str(&street("light_sampler = \"nearby\""), ".").unwrap();
    assert_eq!(nearby.light_sampler().unwrap(), "nearby");
    power.set_light_sampler("nearby").unwrap();
    assert_eq!(power.light_sampler().unwrap(), "nearby");
    // The description follows, so a saved scene and the frame fingerprints do too.
    assert_eq!(
        power.description().film.light_sampler.as_deref(),
        Some("nearby")
    );
    power.set_light_sampler("power").unwrap();
    // Unknown names are errors naming the key, the flag and the choices.
    let err = power.set_light_sampler("bvh").unwrap_err().to_string();
    assert!(
        err.contains("film.light_sampler")
            && err.contains("--light-sampler")
            && err.contains("power, nearby"),
        "{err}"
    );
    assert_eq!(power.light_sampler().unwrap(), "power");
    let err = Scene::from_toml_str(&street("light_sampler = \"bvh\""), ".")
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("film.light_sampler"), "{err}");

    // The same image up to noise: the per-pixel differences of the two samplers' renders
    // (other seeds) have expectation 0, so their mean is within 4 standard errors of 0,
    // the standard error from the differences' own spread (noise only: the picture
    // cancels); and the samplers do differ.
    let (a, b) = (green(&power, 11), green(&nearby, 12));
    let d: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x - y).collect();
    let n = d.len() as f64;
    let mean = d.iter().sum::<f64>() / n;
    let var = d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    let error = (var / n).sqrt();
    let level = a.iter().sum::<f64>() / n;
    assert!(level > 0.0 && error > 0.0);
    assert!(
        mean.abs() < 4.0 * error,
        "mean difference {mean} ± {error} (image mean {level})"
    );
    // And the test can tell: 3 % more light in one image is 6 standard errors off.
    assert!(0.03 * level > 6.0 * error, "{error} vs {level}");
}
