//! Analytic render tests: scenes whose pixel values are known in closed form.

use glam::{Vec3, Vec3A};
use heliodon_envmap::environment::EnvironmentMap;
use heliodon_envmap::projection::ProjectionKind;
use heliodon_envmap::sampling::EnvironmentSampler;
use heliodon_image::RgbImage;
use heliodon_render::bsdf::diffuse::Diffuse;
use heliodon_render::bsdf::Material;
use heliodon_render::camera::Camera;
use heliodon_render::integrator::{render, HoldoutMode, RenderOutput, RenderScene, RenderSettings};
use heliodon_render::lights::local::LocalLights;
use heliodon_render::lights::{EnvironmentLight, SunDisk};
use heliodon_render::{Plane, SceneGeometry, Shape, Sphere, Transform};

fn uniform_sky(l: [f32; 3]) -> EnvironmentLight {
    let mut image = RgbImage::new(16, 8);
    for px in image.data_mut().chunks_exact_mut(3) {
        px.copy_from_slice(&l);
    }
    let (map, _) = EnvironmentMap::new(image, ProjectionKind::LatLong).unwrap();
    EnvironmentLight::new(EnvironmentSampler::new(map))
}

fn ground(size: f32) -> Shape {
    Shape::Mesh(
        Plane {
            size: [size, size],
            transform: Transform::IDENTITY,
        }
        .to_mesh()
        .unwrap(),
    )
}

fn diffuse(r: f32) -> Material {
    Material::Diffuse(Diffuse {
        reflectance: Vec3A::splat(r),
    })
}

/// A camera looking straight down at the origin from 2 m, narrow field of view, so every
/// pixel sees the plane near the origin.
fn top_camera() -> Camera {
    Camera::look_at(
        Vec3A::new(0.0, 2.0, 0.0),
        Vec3A::ZERO,
        Vec3A::NEG_Z,
        10.0,
        1.0,
    )
    .unwrap()
}

fn settings(spp: u32) -> RenderSettings {
    RenderSettings {
        width: 8,
        height: 8,
        spp,
        max_depth: 5,
        seed: 1,
        ..RenderSettings::default()
    }
}

fn mean(out: &RenderOutput) -> [f64; 3] {
    let n = f64::from(out.image.width() * out.image.height());
    let mut m = [0.0f64; 3];
    for p in out.image.pixels() {
        for c in 0..3 {
            m[c] += f64::from(p[c]) / n;
        }
    }
    m
}

#[test]
fn diffuse_plane_under_a_uniform_sky_shows_rho_l() {
    // E = π L on the upper side, L_out = ρ E / π = ρ L (the plane sees only the sky).
    let scene = RenderScene {
        geometry: SceneGeometry::new(vec![ground(1000.0)]).unwrap(),
        materials: vec![diffuse(0.5)],
        holdout: vec![false],
        camera: top_camera(),
        environment: Some(uniform_sky([2.0, 1.0, 0.5])),
        background: None,
        sun: None,
        lights: LocalLights::default(),
    };
    let out = render(&scene, &settings(256), &|_| {});
    let m = mean(&out);
    for (c, expected) in [1.0, 0.5, 0.25].iter().enumerate() {
        assert!(
            (m[c] / expected - 1.0).abs() < 0.01,
            "channel {c}: {} vs {expected}",
            m[c]
        );
    }
    assert_eq!(out.discarded_samples, 0);
}

#[test]
fn diffuse_plane_under_the_sun_alone_shows_rho_e_cos_over_pi() {
    // A sun 60° from the zenith with 1000 W/m² at normal incidence: E = 500 W/m² on the
    // plane, L_out = ρ E cos θ / π = 0.5 · 1000 · 0.5 / π.
    let theta = 60f32.to_radians();
    let dir = Vec3A::new(theta.sin(), theta.cos(), 0.0);
    let sun = SunDisk::from_irradiance(dir, 0.2666f32.to_radians(), Vec3A::splat(1000.0));
    let scene = RenderScene {
        geometry: SceneGeometry::new(vec![ground(1000.0)]).unwrap(),
        materials: vec![diffuse(0.5)],
        holdout: vec![false],
        camera: top_camera(),
        environment: None,
        background: None,
        sun: Some(sun),
        lights: LocalLights::default(),
    };
    let out = render(&scene, &settings(64), &|_| {});
    let expected = 0.5 * 1000.0 * 0.5 / std::f64::consts::PI;
    let m = mean(&out);
    assert!(
        (m[1] / expected - 1.0).abs() < 0.005,
        "{} vs {expected}",
        m[1]
    );
}

#[test]
fn white_furnace_sphere_shows_rho_l() {
    // A convex diffuse sphere under a uniform sky never sees itself: L_out = ρ L everywhere,
    // whatever the depth. The camera sees only the sphere.
    let sphere = Sphere::new(Vec3A::ZERO, 1.0).unwrap();
    let camera =
        Camera::look_at(Vec3A::new(0.0, 0.0, 10.0), Vec3A::ZERO, Vec3A::Y, 4.0, 1.0).unwrap();
    for rho in [0.8f32, 1.0] {
        let scene = RenderScene {
            geometry: SceneGeometry::new(vec![Shape::Sphere(sphere)]).unwrap(),
            materials: vec![diffuse(rho)],
            holdout: vec![false],
            camera,
            environment: Some(uniform_sky([1.0; 3])),
            background: None,
            sun: None,
            lights: LocalLights::default(),
        };
        let out = render(&scene, &settings(256), &|_| {});
        let m = mean(&out);
        assert!(
            (m[0] - f64::from(rho)).abs() < 0.01 * f64::from(rho),
            "ρ={rho}: {m:?}"
        );
        assert!(out.alpha.iter().all(|&a| a == 1.0));
    }
}

#[test]
fn holdout_plane_without_objects_reproduces_the_environment_exactly() {
    let scene = RenderScene {
        geometry: SceneGeometry::new(vec![ground(1000.0)]).unwrap(),
        materials: vec![diffuse(0.3)],
        holdout: vec![true],
        camera: top_camera(),
        environment: Some(uniform_sky([0.7, 0.8, 0.9])),
        background: None,
        sun: Some(SunDisk::from_irradiance(
            Vec3A::Y,
            0.01,
            Vec3A::splat(100.0),
        )),
        lights: LocalLights::default(),
    };
    for mode in [HoldoutMode::Differential, HoldoutMode::Lecture] {
        let out = render(
            &scene,
            &RenderSettings {
                holdout: mode,
                ..settings(4)
            },
            &|_| {},
        );
        for p in out.image.pixels() {
            assert_eq!(p, [0.7, 0.8, 0.9], "{mode:?}");
        }
        assert!(out.alpha.iter().all(|&a| a == 0.0));
        assert!(out.shadow.pixels().all(|p| p == [1.0; 3]));
    }
}

#[test]
fn a_synthetic_object_casts_a_shadow_on_a_holdout() {
    // The sun 45° from the zenith towards −x; a sphere on that line above the viewed spot
    // (the camera looks straight down at the origin) shades it. Without the sphere the spot
    // gets E = π · 0.1 (sky) + 1000 cos 45° (sun) W/m²; with it, the sky minus the sphere's
    // small solid angle plus what the sphere reflects. The matte is about
    // E_with / E_without ≈ 0.3 / 707.4 plus the bounce off the sphere.
    let sun_dir = Vec3A::new(-1.0, 1.0, 0.0).normalize();
    let sphere = Sphere::new(sun_dir * 1.5, 0.3).unwrap();
    let scene = RenderScene {
        geometry: SceneGeometry::new(vec![ground(1000.0), Shape::Sphere(sphere)]).unwrap(),
        materials: vec![diffuse(0.3), diffuse(0.5)],
        holdout: vec![true, false],
        camera: top_camera(),
        environment: Some(uniform_sky([0.1; 3])),
        background: None,
        sun: Some(SunDisk::from_irradiance(
            sun_dir,
            0.01,
            Vec3A::splat(1000.0),
        )),
        lights: LocalLights::default(),
    };
    let out = render(&scene, &settings(16), &|_| {});
    for (p, m) in out.image.pixels().zip(out.shadow.pixels()) {
        assert!(m[0] > 0.0 && m[0] < 0.03, "matte {m:?}");
        assert!(
            (p[0] - 0.1 * m[0]).abs() < 1e-6,
            "composite = background × matte"
        );
    }
    assert!(out.alpha.iter().all(|&a| a == 0.0));
}

#[test]
fn mis_on_and_off_agree_on_the_mean() {
    let sphere = Sphere::new(Vec3A::new(0.0, 0.5, 0.0), 0.5).unwrap();
    let camera = Camera::look_at(
        Vec3A::new(0.0, 1.5, 4.0),
        Vec3A::new(0.0, 0.4, 0.0),
        Vec3A::Y,
        40.0,
        1.0,
    )
    .unwrap();
    let theta = 40f32.to_radians();
    let make = || RenderScene {
        geometry: SceneGeometry::new(vec![ground(20.0), Shape::Sphere(sphere)]).unwrap(),
        materials: vec![diffuse(0.6), diffuse(0.8)],
        holdout: vec![false, false],
        camera,
        environment: Some(uniform_sky([0.5, 0.6, 0.9])),
        background: None,
        sun: Some(SunDisk::from_irradiance(
            Vec3A::new(theta.sin(), theta.cos(), 0.0),
            3f32.to_radians(),
            Vec3A::splat(50.0),
        )),
        lights: LocalLights::default(),
    };
    let base = RenderSettings {
        width: 16,
        height: 16,
        spp: 256,
        max_depth: 4,
        seed: 3,
        ..RenderSettings::default()
    };
    assert_mis_on_and_off_agree(&make(), &base, 4, 0.02);
}

/// The image means of `scene` rendered with `base` (MIS on) and without MIS (light samples
/// only, seed `off_seed`) agree within `tolerance` (relative) in every channel.
fn assert_mis_on_and_off_agree(
    scene: &RenderScene,
    base: &RenderSettings,
    off_seed: u64,
    tolerance: f64,
) {
    let on = mean(&render(scene, base, &|_| {}));
    let off_settings = RenderSettings {
        mis: false,
        seed: off_seed,
        ..*base
    };
    let off = mean(&render(scene, &off_settings, &|_| {}));
    for c in 0..3 {
        assert!(
            (on[c] / off[c] - 1.0).abs() < tolerance,
            "channel {c}: {} vs {}",
            on[c],
            off[c]
        );
    }
}

/// `∫ L(ω) max(0, n·ω) dω` (W·m⁻², RGB) of `radiance` by the midpoint rule over an
/// `n_theta × n_phi` grid of polar and azimuth angles over the sphere.
fn midpoint_irradiance(
    radiance: impl Fn(glam::DVec3) -> [f32; 3],
    normal: glam::DVec3,
    n_theta: usize,
    n_phi: usize,
) -> [f64; 3] {
    let mut e = [0.0f64; 3];
    for i in 0..n_theta {
        let theta = (i as f64 + 0.5) * std::f64::consts::PI / n_theta as f64;
        for j in 0..n_phi {
            let phi = (j as f64 + 0.5) * std::f64::consts::TAU / n_phi as f64;
            let d = glam::DVec3::new(
                theta.sin() * phi.sin(),
                theta.cos(),
                -theta.sin() * phi.cos(),
            );
            let cos = normal.dot(d);
            if cos > 0.0 {
                for (e, l) in e.iter_mut().zip(radiance(d)) {
                    *e += f64::from(l) * cos * theta.sin();
                }
            }
        }
    }
    let cell = (std::f64::consts::PI / n_theta as f64) * (std::f64::consts::TAU / n_phi as f64);
    e.map(|e| e * cell)
}

/// A plane tilted 5° about x (within the upper-hemisphere table's 8°) under a map that is
/// bright below the horizon and dim above: the facet sees a wedge of the bright half, which
/// only BSDF sampling reaches at an up-facing vertex. MIS on and off must agree on it and
/// match ρ/π ∫ L(ω) max(0, n·ω) dω, integrated here by the midpoint rule over the same
/// (bilinearly filtered) map: the filter spreads the step over half a row on either side of
/// the horizon, so the two-hemisphere formula ρ (L_lo (1 − cos 5°) + L_hi (1 + cos 5°)) / 2
/// would be 17 % off on this 32-row map.
#[test]
fn a_tilted_plane_sees_the_environment_below_the_horizon_with_and_without_mis() {
    let (lo, hi, rho) = (100.0f32, 0.01f32, 0.5f64);
    let mut image = RgbImage::new(64, 32);
    for (i, px) in image.data_mut().chunks_exact_mut(3).enumerate() {
        let row = i / 64;
        px.copy_from_slice(&[if row < 16 { hi } else { lo }; 3]);
    }
    let (map, _) = EnvironmentMap::new(image, ProjectionKind::LatLong).unwrap();
    let tilted = Shape::Mesh(
        Plane {
            size: [10.0, 10.0],
            transform: Transform::rotate_deg(Vec3::new(5.0, 0.0, 0.0)),
        }
        .to_mesh()
        .unwrap(),
    );
    let make = || RenderScene {
        geometry: SceneGeometry::new(vec![tilted.clone()]).unwrap(),
        materials: vec![diffuse(rho as f32)],
        holdout: vec![false],
        camera: top_camera(),
        environment: Some(EnvironmentLight::new(EnvironmentSampler::new(map.clone()))),
        background: None,
        sun: None,
        lights: LocalLights::default(),
    };
    let base = RenderSettings {
        max_depth: 1,
        terminator_fix: false,
        ..settings(1024)
    };
    let t = 5f64.to_radians();
    let normal = glam::DVec3::new(0.0, t.cos(), t.sin());
    let irradiance = midpoint_irradiance(|d| map.radiance(d), normal, 720, 360)[1];
    let expected = rho * irradiance / std::f64::consts::PI;
    for mis in [true, false] {
        let m = mean(&render(&make(), &RenderSettings { mis, ..base }, &|_| {}));
        assert!(
            (m[1] / expected - 1.0).abs() < 0.03,
            "mis {mis}: {} vs {expected}",
            m[1]
        );
    }
}

/// A kilometre-wide plane tilted 5° under a uniform environment still shows ρL near the
/// origin: the point's rounding error comes from the far vertices (±500 m), so secondary
/// rays must leave by that error, not by the ulps of the small hit point (found 3.8 % dark
/// before `Hit::point_error`).
#[test]
fn a_kilometre_plane_does_not_shadow_itself() {
    let big = Shape::Mesh(
        Plane {
            size: [1000.0, 1000.0],
            transform: Transform::rotate_deg(Vec3::new(5.0, 0.0, 0.0)),
        }
        .to_mesh()
        .unwrap(),
    );
    let scene = RenderScene {
        geometry: SceneGeometry::new(vec![big]).unwrap(),
        materials: vec![diffuse(0.5)],
        holdout: vec![false],
        camera: top_camera(),
        environment: Some(uniform_sky([1.0; 3])),
        background: None,
        sun: None,
        lights: LocalLights::default(),
    };
    let m = mean(&render(&scene, &settings(256), &|_| {}));
    assert!((m[1] - 0.5).abs() < 0.005, "{} vs 0.5", m[1]);
}

#[test]
fn images_do_not_depend_on_the_thread_count() {
    let make = || RenderScene {
        geometry: SceneGeometry::new(vec![ground(10.0)]).unwrap(),
        materials: vec![diffuse(0.5)],
        holdout: vec![false],
        camera: top_camera(),
        environment: Some(uniform_sky([1.0; 3])),
        background: None,
        sun: None,
        lights: LocalLights::default(),
    };
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let a = one.install(|| render(&make(), &settings(4), &|_| {}));
    let b = two.install(|| render(&make(), &settings(4), &|_| {}));
    assert_eq!(a.image, b.image);
    let _ = Vec3::ZERO;
}

/// A caller cancels a render by unwinding out of its progress callback: the rows not yet
/// started are skipped (without that, rayon finishes all 64 before propagating), so at most
/// one row per worker thread reports after the first cancelled one, and the caller's
/// payload comes back out of `render`.
#[test]
fn unwinding_out_of_progress_cancels_the_remaining_rows() {
    struct Stop;
    let scene = RenderScene {
        geometry: SceneGeometry::new(vec![ground(10.0)]).unwrap(),
        materials: vec![diffuse(0.5)],
        holdout: vec![false],
        camera: top_camera(),
        environment: Some(uniform_sky([1.0; 3])),
        background: None,
        sun: None,
        lights: LocalLights::default(),
    };
    let threads = 2;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let reports = std::sync::atomic::AtomicUsize::new(0);
    let s = RenderSettings {
        height: 64,
        ..settings(4)
    };
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        pool.install(|| {
            render(&scene, &s, &|_| {
                reports.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                std::panic::resume_unwind(Box::new(Stop));
            })
        })
    }));
    let payload = result.err().expect("the render was cancelled");
    assert!(payload.downcast_ref::<Stop>().is_some());
    let reported = reports.into_inner();
    assert!(
        (1..=threads).contains(&reported),
        "{reported} rows reported"
    );
}

/// A UV sphere of `segments` × `rings` quads (split into triangles) with smooth vertex
/// normals (the unit positions), and the largest angle between a vertex normal and the
/// geometric normal of a triangle that uses it, rad.
fn coarse_smooth_sphere(segments: u32, rings: u32) -> (heliodon_render::TriangleMesh, f32) {
    let mut positions = Vec::new();
    for r in 0..=rings {
        let theta = std::f32::consts::PI * r as f32 / rings as f32;
        for s in 0..segments {
            let phi = std::f32::consts::TAU * s as f32 / segments as f32;
            positions.push(Vec3A::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            ));
        }
    }
    let id = |r: u32, s: u32| r * segments + s % segments;
    let mut indices = Vec::new();
    for r in 0..rings {
        for s in 0..segments {
            let (a, b, c, d) = (id(r, s), id(r, s + 1), id(r + 1, s), id(r + 1, s + 1));
            // Counter-clockwise seen from outside; the pole rows lose their degenerate half.
            if r > 0 {
                indices.push([a, b, c]);
            }
            if r + 1 < rings {
                indices.push([b, d, c]);
            }
        }
    }
    let mut alpha_max = 0.0f32;
    for t in &indices {
        let p = t.map(|i| positions[i as usize]);
        let ng = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
        assert!(ng.dot(p[0] + p[1] + p[2]) > 0.0, "faces outwards");
        for v in p {
            alpha_max = alpha_max.max(v.dot(ng).clamp(-1.0, 1.0).acos());
        }
    }
    let mesh =
        heliodon_render::TriangleMesh::new(positions.clone(), Some(positions), None, indices)
            .unwrap();
    (mesh, alpha_max)
}

/// No silhouette goes black on a smooth-shaded mesh. A convex diffuse mesh of reflectance ρ
/// under a uniform sky of radiance L sees the sky over at least its facet's hemisphere, so
/// a point whose shading normal is α from the geometric one receives at least the
/// irradiance of a plane tilted by α, `π L (1 + cos α) / 2` (the tilted plane's view
/// factor to the sky, e.g. Duffie & Beckman, *Solar Engineering of Thermal Processes*,
/// Eq. 2.16.1's `(1 + cos β) / 2`), and shows at least `ρ L (1 + cos α_max) / 2`; pixels
/// on the silhouette mix that with the sky's L. A sphere of 8 × 4 quads (α_max = 30.4°),
/// seen whole: every pixel at least the minimum, less 5 % for the noise of 64 samples.
#[test]
fn a_coarse_smooth_sphere_has_no_pixel_below_the_analytic_minimum() {
    let (mesh, alpha_max) = coarse_smooth_sphere(8, 4);
    let rho = 0.8f32;
    let minimum = rho * (1.0 + alpha_max.cos()) / 2.0;
    let camera =
        Camera::look_at(Vec3A::new(0.3, 0.4, 6.0), Vec3A::ZERO, Vec3A::Y, 24.0, 1.0).unwrap();
    let scene = RenderScene {
        geometry: SceneGeometry::new(vec![Shape::Mesh(mesh)]).unwrap(),
        materials: vec![diffuse(rho)],
        holdout: vec![false],
        camera,
        environment: Some(uniform_sky([1.0; 3])),
        background: None,
        sun: None,
        lights: LocalLights::default(),
    };
    let s = RenderSettings {
        width: 48,
        height: 48,
        ..settings(64)
    };
    let out = render(&scene, &s, &|_| {});
    let darkest = out
        .image
        .pixels()
        .map(|p| p[0])
        .fold(f32::INFINITY, f32::min);
    let covered = out.alpha.iter().filter(|&&a| a > 0.0).count();
    assert!(
        covered > 400,
        "the sphere fills part of the frame: {covered}"
    );
    assert!(
        darkest >= 0.95 * minimum,
        "darkest pixel {darkest}, analytic minimum {minimum} (α_max = {}°)",
        alpha_max.to_degrees()
    );
}

/// A camera 0.5 m above the origin looking straight down, 4° field of view.
fn low_top_camera() -> Camera {
    Camera::look_at(
        Vec3A::new(0.0, 0.5, 0.0),
        Vec3A::ZERO,
        Vec3A::NEG_Z,
        4.0,
        1.0,
    )
    .unwrap()
}

fn local_scene(shapes: Vec<Shape>, materials: Vec<Material>, lights: LocalLights) -> RenderScene {
    let n = shapes.len();
    RenderScene {
        geometry: SceneGeometry::new(shapes).unwrap(),
        materials,
        holdout: vec![false; n],
        camera: low_top_camera(),
        environment: None,
        background: None,
        sun: None,
        lights,
    }
}

/// A point light of intensity I at height h above a diffuse plane of reflectance ρ: the
/// plane right below shows `ρ I / (π h²)` (inverse square, normal incidence).
#[test]
fn a_point_light_lights_the_plane_below_by_the_inverse_square_law() {
    use heliodon_render::lights::local::LocalLight;
    use heliodon_render::lights::point::PointLight;
    let light = PointLight {
        position: Vec3A::new(0.0, 1.0, 0.0),
        intensity: Vec3A::new(3.0, 2.0, 1.0),
    };
    let scene = local_scene(
        vec![ground(100.0)],
        vec![diffuse(0.5)],
        LocalLights::new(vec![LocalLight::Point(light)]),
    );
    let m = mean(&render(&scene, &settings(4), &|_| {}));
    for (c, i) in [3.0f64, 2.0, 1.0].into_iter().enumerate() {
        let want = 0.5 * i / std::f64::consts::PI;
        // The 4° view spans ±1.7 cm at 1 m: cos³ falloff below 10⁻³.
        assert!((m[c] / want - 1.0).abs() < 2e-3, "{m:?} vs {want}");
    }
}

/// A downward-facing emissive square (side a, radiance L) at height h, centred above a
/// diffuse plane: the point below receives `E = π L F`, F the configuration factor of a
/// plane element to a parallel rectangle, four `(a/2) × (a/2)` ones with a corner above it
/// (Howell, *A Catalog of Radiation Heat Transfer Configuration Factors*, "differential
/// planar element to a parallel rectangle"): `F = (1/2π) Σ [X/√(1+X²) atan(Y/√(1+X²)) +
/// Y/√(1+Y²) atan(X/√(1+Y²))]`, X = Y = a/(2h); the plane shows ρ L F. With and without
/// MIS (BSDF rays that hit the emitter count only with MIS); with a second lamp, through
/// the power and the nearby light samplers alike.
#[test]
fn an_emissive_square_lights_the_plane_by_its_configuration_factor() {
    use heliodon_render::lights::area::AreaLight;
    use heliodon_render::lights::local::{LightSampler, LocalLight};
    use heliodon_render::lights::point::PointLight;
    let emitter = Plane {
        size: [1.0, 1.0],
        transform: Transform {
            rotation_deg: Vec3::new(180.0, 0.0, 0.0),
            translation: Vec3::new(0.0, 1.0, 0.0),
            ..Transform::IDENTITY
        },
    }
    .to_mesh()
    .unwrap();
    let triangles = (0..emitter.triangle_count())
        .map(|t| emitter.triangle(t).unwrap())
        .collect();
    let light = AreaLight::new(triangles, Vec3A::splat(2.0), false).unwrap();
    let x = 0.5f64;
    let s = x / (1.0 + x * x).sqrt();
    let f = 4.0 * (2.0 * s * s.atan()) / (2.0 * std::f64::consts::PI);
    let want = 0.5 * 2.0 * f;
    // A lamp off to the side adds ρ I cos θ / (π d²) (the inverse-square test above), for
    // the light samplers to choose between two lights.
    let lamp = PointLight {
        position: Vec3A::new(3.0, 2.0, 0.0),
        intensity: Vec3A::splat(2.0),
    };
    let d2 = 3.0f64 * 3.0 + 2.0 * 2.0;
    let want_both = want + 0.5 * 2.0 * (2.0 / d2.sqrt()) / (std::f64::consts::PI * d2);
    for mis in [true, false] {
        for (sampler, with_lamp) in [
            (LightSampler::Power, false),
            (LightSampler::Power, true),
            (LightSampler::Nearby, true),
        ] {
            let mut lights = vec![LocalLight::Area {
                light: light.clone(),
                shape: 1,
            }];
            if with_lamp {
                lights.push(LocalLight::Point(lamp));
            }
            let scene = local_scene(
                vec![ground(100.0), Shape::Mesh(emitter.clone())],
                vec![diffuse(0.5), diffuse(0.0)],
                LocalLights::new(lights).with_sampler(sampler),
            );
            let out = render(
                &scene,
                &RenderSettings {
                    mis,
                    ..settings(256)
                },
                &|_| {},
            );
            let m = mean(&out);
            let want = if with_lamp { want_both } else { want };
            assert!(
                (m[1] / want - 1.0).abs() < 0.01,
                "MIS {mis}, {sampler:?}, lamp {with_lamp}: {m:?} vs {want}"
            );
        }
    }
}

/// The film's auxiliary layers: a camera 10 m from a unit sphere of albedo 0.8 sees, at the
/// centre pixels, albedo 0.8, a normal facing the camera (+z) and depth ≈ 9 m; where it
/// sees the sky, albedo and normal 0 and depth infinite.
#[test]
fn the_film_writes_albedo_normal_and_depth_layers() {
    let camera =
        Camera::look_at(Vec3A::new(0.0, 0.0, 10.0), Vec3A::ZERO, Vec3A::Y, 12.0, 1.0).unwrap();
    let scene = RenderScene {
        geometry: SceneGeometry::new(vec![Shape::Sphere(Sphere::new(Vec3A::ZERO, 1.0).unwrap())])
            .unwrap(),
        materials: vec![diffuse(0.8)],
        holdout: vec![false],
        camera,
        environment: Some(uniform_sky([1.0; 3])),
        background: None,
        sun: None,
        lights: LocalLights::default(),
    };
    let out = render(&scene, &settings(4), &|_| {});
    let (cx, cy) = (3, 3);
    let i = (cy * 8 + cx) as usize;
    assert!((out.albedo.get(cx, cy)[1] - 0.8).abs() < 1e-6);
    let n = out.normal.get(cx, cy);
    assert!(
        n[2] > 0.97 && (Vec3A::from(n).length() - 1.0).abs() < 1e-4,
        "{n:?}"
    );
    // The 12° view spans ±1.05 m at 10 m: centre pixels hit the sphere 9.0–9.1 m away.
    assert!((9.0..9.2).contains(&out.depth[i]), "{}", out.depth[i]);
    // A corner pixel sees only the sky.
    assert_eq!(out.albedo.get(0, 0), [0.0; 3]);
    assert_eq!(out.normal.get(0, 0), [0.0; 3]);
    assert_eq!(out.depth[0], f32::INFINITY);
}

/// The denoiser (edge-avoiding à-trous guided by the film's layers and its luminance
/// error) takes noise out and adds little error: on a sunlit sphere and plane at 4 spp,
/// 48 × 48, the RMS difference of two seeds (the noise, measured as the issue asks) falls
/// 2.0× (0.043 → 0.022; the test asks 1.8×), and the error against a 256-spp reference
/// falls by 38 % (0.032 → 0.020; the test asks 15 %); an 8 × 8 plane under a uniform sky
/// renders exactly ρL everywhere at 4 spp (the control variate at level surfaces,
/// `integrator`), and the denoiser leaves that frame as it is.
#[test]
fn the_denoiser_removes_noise_without_adding_error() {
    use heliodon_render::denoise::{denoise, DenoiseOptions};
    let camera =
        Camera::look_at(Vec3A::new(0.0, 1.5, 5.0), Vec3A::ZERO, Vec3A::Y, 40.0, 1.0).unwrap();
    let scene = RenderScene {
        geometry: SceneGeometry::new(vec![
            ground(100.0),
            Shape::Sphere(Sphere::new(Vec3A::new(0.0, 0.7, 0.0), 0.7).unwrap()),
        ])
        .unwrap(),
        materials: vec![diffuse(0.4), diffuse(0.8)],
        holdout: vec![false, false],
        camera,
        environment: Some(uniform_sky([0.3, 0.4, 0.6])),
        background: None,
        sun: Some(SunDisk::from_irradiance(
            Vec3A::new(0.5, 0.8, 0.3).normalize(),
            0.0047,
            Vec3A::splat(5.0),
        )),
        lights: LocalLights::default(),
    };
    let shot = |spp: u32, seed: u64| {
        let s = RenderSettings {
            width: 48,
            height: 48,
            seed,
            ..settings(spp)
        };
        render(&scene, &s, &|_| {})
    };
    let rms = |a: &RgbImage, b: &RgbImage| {
        let (mut sum, mut n) = (0.0f64, 0.0f64);
        for (p, q) in a.pixels().zip(b.pixels()) {
            for c in 0..3 {
                sum += f64::from(p[c] - q[c]).powi(2);
                n += 1.0;
            }
        }
        (sum / n).sqrt()
    };
    let (a, b) = (shot(4, 1), shot(4, 2));
    let reference = shot(256, 3).image;
    let options = DenoiseOptions::default();
    let (da, db) = (
        denoise(&a, &options).unwrap(),
        denoise(&b, &options).unwrap(),
    );
    let noise_before = rms(&a.image, &b.image);
    let noise_after = rms(&da, &db);
    assert!(
        noise_after < noise_before / 1.8,
        "{noise_after} vs {noise_before}"
    );
    let (error_before, error_after) = (rms(&a.image, &reference), rms(&da, &reference));
    assert!(
        error_after < 0.85 * error_before,
        "{error_after} vs {error_before}"
    );
    // A noise-free frame stays as it was.
    let flat = RenderScene {
        geometry: SceneGeometry::new(vec![ground(1000.0)]).unwrap(),
        materials: vec![diffuse(0.5)],
        holdout: vec![false],
        camera: top_camera(),
        environment: Some(uniform_sky([1.0; 3])),
        background: None,
        sun: None,
        lights: LocalLights::default(),
    };
    let out = render(&flat, &settings(4), &|_| {});
    let d = denoise(&out, &options).unwrap();
    let mut exact = RgbImage::new(8, 8);
    for y in 0..8 {
        for x in 0..8 {
            exact.set(x, y, [0.5; 3]);
        }
    }
    assert!(
        rms(&out.image, &exact) < 1e-6,
        "{}",
        rms(&out.image, &exact)
    );
    assert!(rms(&d, &exact) < 1e-6, "{}", rms(&d, &exact));
}

/// A sphere on the ground under a sky and the sun, seen from 5 m: the adaptive and spread
/// sampling tests' scene (sky, lit ground, shadow, penumbra).
fn sunlit_sphere() -> RenderScene {
    let camera = Camera::look_at(
        Vec3A::new(0.0, 1.0, 5.0),
        Vec3A::new(0.0, 1.2, 0.0),
        Vec3A::Y,
        40.0,
        1.0,
    )
    .unwrap();
    RenderScene {
        geometry: SceneGeometry::new(vec![
            ground(100.0),
            Shape::Sphere(Sphere::new(Vec3A::new(0.0, 0.7, 0.0), 0.7).unwrap()),
        ])
        .unwrap(),
        materials: vec![diffuse(0.4), diffuse(0.8)],
        holdout: vec![false, false],
        camera,
        environment: Some(uniform_sky([0.3, 0.4, 0.6])),
        background: None,
        sun: Some(SunDisk::from_irradiance(
            Vec3A::new(0.5, 0.8, 0.3).normalize(),
            0.0047,
            Vec3A::splat(5.0),
        )),
        lights: LocalLights::default(),
    }
}

/// Adaptive sampling spends samples where the noise is: on the sunlit sphere and plane
/// under a constant sky, sky pixels (no variance) stop after two batches while shaded ones
/// go on; the image's mean stays within 1 % of the uniform render's at the most samples,
/// with fewer samples in all.
#[test]
fn adaptive_sampling_stops_converged_pixels() {
    use heliodon_render::integrator::{render_adaptive, AdaptiveSampling};
    let scene = sunlit_sphere();
    let s = RenderSettings {
        width: 24,
        height: 24,
        ..settings(128)
    };
    let adaptive = AdaptiveSampling {
        batch: 8,
        relative_error: 0.02,
        floor: 1e-3,
    };
    let (out, counts) = render_adaptive(&scene, &s, &adaptive, &|_| {});
    let uniform = render(&scene, &s, &|_| {});
    // The top row sees only the sky.
    assert!(counts[..24].iter().all(|&n| n == 16), "{:?}", &counts[..24]);
    assert!(counts.iter().any(|&n| n > 32), "{counts:?}");
    let total: u32 = counts.iter().sum();
    assert!(total < 128 * 24 * 24 / 2, "{total}");
    let (a, b) = (mean(&out), mean(&uniform));
    assert!((a[1] / b[1] - 1.0).abs() < 0.01, "{a:?} vs {b:?}");
}

/// Spread sampling spends the mean spp where the noise is: on the sunlit sphere under the
/// sky, sky pixels (no variance) take the minimum while the penumbra and the shaded sphere
/// take up to four times the mean, the samples average to the mean within 25 % (the
/// pilot's 64 pixels predict it), the image's mean is the uniform render's within 1 %, and
/// its squared error against a 256-spp render is below the uniform render's at the same
/// mean (Neyman allocation lowers the image's error for the same samples).
#[test]
fn spread_sampling_lowers_the_error_for_the_same_samples() {
    use heliodon_render::integrator::{render_spread, spread_minimum, SPREAD_CAP};
    let scene = sunlit_sphere();
    let s = RenderSettings {
        width: 32,
        height: 32,
        ..settings(32)
    };
    let (out, counts) = render_spread(&scene, &s, &|_| {});
    let uniform = render(&scene, &s, &|_| {});
    let reference = render(
        &scene,
        &RenderSettings {
            spp: 256,
            seed: 77,
            ..s
        },
        &|_| {},
    );
    // The top row sees only the sky.
    let minimum = spread_minimum(32);
    assert!(
        counts[..32].iter().all(|&n| n == minimum),
        "{:?}",
        &counts[..32]
    );
    assert!(counts.iter().any(|&n| n > 64), "{counts:?}");
    assert!(counts.iter().all(|&n| n <= 32 * SPREAD_CAP), "{counts:?}");
    let mean_spp = f64::from(counts.iter().sum::<u32>()) / counts.len() as f64;
    assert!((mean_spp / 32.0 - 1.0).abs() < 0.25, "{mean_spp}");
    let (a, b) = (mean(&out), mean(&uniform));
    assert!((a[1] / b[1] - 1.0).abs() < 0.01, "{a:?} vs {b:?}");
    let mse = |o: &RenderOutput| {
        o.image
            .data()
            .iter()
            .zip(reference.image.data())
            .map(|(&x, &r)| f64::from(x - r).powi(2))
            .sum::<f64>()
    };
    let (spread, fixed) = (mse(&out), mse(&uniform));
    assert!(
        spread < 0.8 * fixed,
        "spread {spread} vs uniform {fixed} at {mean_spp} spp"
    );
    // The minimum: a quarter in packets of eight from a mean of 16, else half, at least two.
    let minima = [1, 2, 3, 4, 16, 64, 100].map(spread_minimum);
    assert_eq!(minima, [1, 2, 2, 2, 8, 16, 32]);
    // At a mean of 4 the minimum is 2 and the rest goes by twos, up to 16.
    let few = RenderSettings { spp: 4, ..s };
    let (_, counts) = render_spread(&scene, &few, &|_| {});
    assert!(counts[..32].iter().all(|&n| n == 2), "{:?}", &counts[..32]);
    assert!(
        counts.iter().all(|&n| n % 2 == 0 && (2..=16).contains(&n)),
        "{counts:?}"
    );
    assert!(counts.iter().any(|&n| n > 4), "{counts:?}");
}

/// Splitting the path at the first hit keeps the mean and lowers the noise: on the sunlit
/// sphere (light bounces between the sphere and the ground), four branches a sample at 64
/// spp give the image mean of one branch at 256 spp within 0.5 %, and so do four branches
/// with three light samples; MIS on and off agree with them (the light samples weigh
/// against all four BSDF samples, the BSDF samples against all three light samples), and at
/// 16 spp the RMS difference of two seeds (the noise) falls below 70 % of one branch's, and
/// under a broad sun in direct light three light samples take it below 90 % of one's
/// (measured 0.80). Were the branches to share
/// their numbers the noise would not fall; were they weighted wrongly, the mean would move
/// (by a quarter of the indirect light for a missing 1/n).
#[test]
fn splitting_at_the_first_hit_keeps_the_mean_and_lowers_the_noise() {
    let scene = sunlit_sphere();
    let s = RenderSettings {
        width: 24,
        height: 24,
        max_depth: 4,
        ..settings(64)
    };
    let split = RenderSettings { splits: 4, ..s };
    let lights = RenderSettings {
        light_samples: 3,
        ..split
    };
    let one = mean(&render(
        &scene,
        &RenderSettings {
            spp: 256,
            seed: 9,
            ..s
        },
        &|_| {},
    ));
    let four = mean(&render(&scene, &split, &|_| {}));
    for c in 0..3 {
        assert!(
            (four[c] / one[c] - 1.0).abs() < 0.005,
            "{c}: {four:?} vs {one:?}"
        );
    }
    let three = mean(&render(&scene, &lights, &|_| {}));
    for c in 0..3 {
        assert!(
            (three[c] / one[c] - 1.0).abs() < 0.005,
            "{c}: {three:?} vs {one:?}"
        );
    }
    assert_mis_on_and_off_agree(&scene, &split, 12, 0.01);
    assert_mis_on_and_off_agree(&scene, &lights, 13, 0.01);
    let (n1, n4) = (
        two_seed_noise(&scene, RenderSettings { spp: 16, ..s }, [21, 22]),
        two_seed_noise(&scene, RenderSettings { spp: 16, ..split }, [21, 22]),
    );
    assert!(
        n4 < 0.7 * n1,
        "noise {n4} with four branches, {n1} with one"
    );
    // Under a broad sun alone (10° across: a wide penumbra, the light samples' noise), in
    // direct light, three light samples lower the noise. Under the sky too they need not:
    // the power heuristic then gives the light samples, worse than the cosine-distributed
    // BSDF samples under a uniform sky, a larger share.
    let sun_only = RenderScene {
        environment: None,
        sun: Some(SunDisk::from_irradiance(
            Vec3A::new(0.5, 0.8, 0.3).normalize(),
            5f32.to_radians(),
            Vec3A::splat(5.0),
        )),
        ..sunlit_sphere()
    };
    let direct = RenderSettings {
        spp: 16,
        max_depth: 1,
        ..s
    };
    let (m1, m3) = (
        two_seed_noise(&sun_only, direct, [31, 32]),
        two_seed_noise(
            &sun_only,
            RenderSettings {
                light_samples: 3,
                ..direct
            },
            [31, 32],
        ),
    );
    assert!(
        m3 < 0.9 * m1,
        "noise {m3} with three light samples, {m1} with one"
    );
}

/// The RMS difference of two renders of `scene` with `settings` at `seeds` (the noise, as
/// issue 13 measures it), in the image's units.
fn two_seed_noise(scene: &RenderScene, settings: RenderSettings, seeds: [u64; 2]) -> f64 {
    let [a, b] = seeds.map(|seed| render(scene, &RenderSettings { seed, ..settings }, &|_| {}));
    let squares: f64 = a
        .image
        .data()
        .iter()
        .zip(b.image.data())
        .map(|(&x, &y)| f64::from(x - y).powi(2))
        .sum();
    (squares / a.image.data().len() as f64).sqrt()
}

/// The control variate past the camera's hit (level vertices reached by the branches off a
/// white sphere, their `α` from the visibility cache) keeps the mean: a white sphere over
/// a plane under the colourful sky, four branches a sample, MIS on (light and BSDF
/// samples, the control variate at the camera's hit and, from the cache, at the ground the
/// sphere's branches reach, in its shadow and out of it) and off (light samples only, no
/// control variate) agree within 1 % in every channel.
#[test]
fn the_control_variate_past_the_camera_s_hit_keeps_the_mean() {
    let camera = Camera::look_at(
        Vec3A::new(0.0, 1.0, 4.0),
        Vec3A::new(0.0, 0.5, 0.0),
        Vec3A::Y,
        40.0,
        1.0,
    )
    .unwrap();
    let scene = RenderScene {
        geometry: SceneGeometry::new(vec![
            ground(200.0),
            Shape::Sphere(Sphere::new(Vec3A::new(0.0, 0.8, 0.0), 0.6).unwrap()),
        ])
        .unwrap(),
        materials: vec![diffuse(0.5), diffuse(0.9)],
        holdout: vec![false, false],
        camera,
        environment: Some(colourful_sky()),
        background: None,
        sun: None,
        lights: LocalLights::default(),
    };
    let s = RenderSettings {
        width: 24,
        height: 24,
        spp: 128,
        max_depth: 4,
        seed: 8,
        splits: 4,
        ..RenderSettings::default()
    };
    assert_mis_on_and_off_agree(&scene, &s, 9, 0.01);
}

/// The denoiser leaves holdout pixels alone: they show the photograph behind them (here
/// exactly, with no synthetic object to change it), whose texture is not noise and has
/// nothing to do with the holdout material's albedo. Before, holdouts were filtered like
/// synthetic surfaces and the photograph's 20 % stripes were blurred away.
#[test]
fn the_denoiser_keeps_the_photograph_on_holdouts() {
    use heliodon_render::denoise::{denoise, DenoiseOptions};
    // A panorama with stripes in azimuth, seen straight down around the nadir.
    let mut image = RgbImage::new(32, 16);
    for y in 0..16 {
        for x in 0..32 {
            let l = if (x / 2) % 2 == 0 { 1.0 } else { 1.2 };
            image.set(x, y, [l, 0.9 * l, 0.8 * l]);
        }
    }
    let (map, _) = EnvironmentMap::new(image, ProjectionKind::LatLong).unwrap();
    let scene = RenderScene {
        geometry: SceneGeometry::new(vec![ground(1000.0)]).unwrap(),
        materials: vec![diffuse(0.3)],
        holdout: vec![true],
        camera: Camera::look_at(
            Vec3A::new(0.0, 2.0, 0.0),
            Vec3A::ZERO,
            Vec3A::NEG_Z,
            60.0,
            1.0,
        )
        .unwrap(),
        environment: Some(EnvironmentLight::new(EnvironmentSampler::new(map))),
        background: None,
        sun: None,
        lights: LocalLights::default(),
    };
    let out = render(
        &scene,
        &RenderSettings {
            width: 24,
            height: 24,
            ..settings(2)
        },
        &|_| {},
    );
    assert!(
        out.depth.iter().all(|d| d.is_finite()),
        "every pixel sees the plane"
    );
    let d = denoise(&out, &DenoiseOptions::default()).unwrap();
    let worst = out
        .image
        .pixels()
        .zip(d.pixels())
        .map(|(p, q)| (p[1] - q[1]).abs() / p[1])
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-6, "holdout pixels changed by up to {worst}");
}

/// A synthetic lamp lights a holdout (Debevec 1998's differential rendering: `L_with`
/// includes the synthetic emitters): a holdout plane of albedo ρ under a uniform sky of
/// radiance L_s, with a downward-facing emissive square (radiance L_e) 1 m above it,
/// seen from below by a camera looking down at the plane's centre. The square replaces
/// the sky over its configuration factor F (as in the test above), so `L_with = ρ L_s (1
/// − F) + ρ L_e F` and `L_without = ρ L_s`: the composite is the background times `1 +
/// F (L_e / L_s − 1)`, with and without MIS. Before, the holdout sampled no local light and
/// its BSDF rays' hits on the emitter still took an MIS weight for it, so the lamp's
/// light came in short (with MIS) or not at all (without).
#[test]
fn a_synthetic_emitter_lights_a_holdout() {
    use heliodon_render::lights::area::AreaLight;
    use heliodon_render::lights::local::LocalLight;
    let emitter = Plane {
        size: [1.0, 1.0],
        transform: Transform {
            rotation_deg: Vec3::new(180.0, 0.0, 0.0),
            translation: Vec3::new(0.0, 1.0, 0.0),
            ..Transform::IDENTITY
        },
    }
    .to_mesh()
    .unwrap();
    let triangles = (0..emitter.triangle_count())
        .map(|t| emitter.triangle(t).unwrap())
        .collect();
    let (sky, lamp) = (0.5f32, 4.0f32);
    let light = AreaLight::new(triangles, Vec3A::splat(lamp), false).unwrap();
    let x = 0.5f64;
    let s = x / (1.0 + x * x).sqrt();
    let f = 4.0 * (2.0 * s * s.atan()) / (2.0 * std::f64::consts::PI);
    let want = f64::from(sky) * (1.0 + f * (f64::from(lamp / sky) - 1.0));
    for mis in [true, false] {
        let scene = RenderScene {
            geometry: SceneGeometry::new(vec![ground(100.0), Shape::Mesh(emitter.clone())])
                .unwrap(),
            materials: vec![diffuse(0.3), diffuse(0.0)],
            holdout: vec![true, false],
            camera: low_top_camera(),
            environment: Some(uniform_sky([sky; 3])),
            background: None,
            sun: None,
            lights: LocalLights::new(vec![LocalLight::Area {
                light: light.clone(),
                shape: 1,
            }]),
        };
        let out = render(
            &scene,
            &RenderSettings {
                mis,
                ..settings(256)
            },
            &|_| {},
        );
        let m = mean(&out);
        assert!(
            (m[1] / want - 1.0).abs() < 0.02,
            "MIS {mis}: {m:?} vs {want}"
        );
    }
}

/// A holdout ground with a synthetic sphere's shadow on it, under a uniform sky and the
/// sun, `scale` times as bright, the ground of reflectance `reflectance`, seen from above the
/// shadow: for the adaptive-sampling tests on holdouts.
fn shadowed_holdout(
    mode: HoldoutMode,
    reflectance: f32,
    scale: f32,
) -> (RenderScene, RenderSettings) {
    let camera = Camera::look_at(
        Vec3A::new(0.0, 3.0, 1.0),
        Vec3A::new(-0.4, 0.0, -0.3),
        Vec3A::Y,
        50.0,
        1.0,
    )
    .unwrap();
    let sky = [0.3 * scale, 0.4 * scale, 0.6 * scale];
    let scene = RenderScene {
        geometry: SceneGeometry::new(vec![
            ground(1000.0),
            Shape::Sphere(Sphere::new(Vec3A::new(0.0, 0.7, 0.0), 0.7).unwrap()),
        ])
        .unwrap(),
        materials: vec![diffuse(reflectance), diffuse(0.8)],
        holdout: vec![true, false],
        camera,
        environment: Some(uniform_sky(sky)),
        background: None,
        sun: Some(SunDisk::from_irradiance(
            Vec3A::new(0.5, 0.8, 0.3).normalize(),
            0.0047,
            Vec3A::splat(5.0 * scale),
        )),
        lights: LocalLights::default(),
    };
    let settings = RenderSettings {
        width: 16,
        height: 16,
        max_depth: 1,
        holdout: mode,
        ..settings(64)
    };
    (scene, settings)
}

/// Adaptive sampling judges a holdout pixel by the error of its composite, `B L_with /
/// L_without`, which does not depend on the holdout material's reflectance (both
/// renderings scale with it) nor, relative to the mean, on the light's brightness. So the
/// samples each pixel takes must not change when the ground's reflectance doubles
/// (differential rendering; direct light only, so that both renderings are exactly
/// proportional to it) or when sky and sun are four times as bright (the lecture's
/// visibility estimator). Before, the test added the holdout's radiance difference, or
/// the lecture's visibility fraction `V − 1`, to the photograph's radiance as if they were
/// in its units, and the counts followed the reflectance or the brightness; and the
/// penumbra must still take more than the two batches of the flat sky-lit ground.
#[test]
fn adaptive_sampling_measures_holdouts_in_the_composite_s_units() {
    use heliodon_render::integrator::{render_adaptive, AdaptiveSampling};
    let adaptive = AdaptiveSampling {
        batch: 4,
        relative_error: 0.03,
        floor: 1e-6,
    };
    let counts = |mode, ground, scale| {
        let (scene, s) = shadowed_holdout(mode, ground, scale);
        render_adaptive(&scene, &s, &adaptive, &|_| {}).1
    };
    for (mode, a, b) in [
        (
            HoldoutMode::Differential,
            counts(HoldoutMode::Differential, 0.25, 1.0),
            counts(HoldoutMode::Differential, 0.5, 1.0),
        ),
        (
            HoldoutMode::Lecture,
            counts(HoldoutMode::Lecture, 0.5, 1.0),
            counts(HoldoutMode::Lecture, 0.5, 4.0),
        ),
    ] {
        assert_eq!(a, b, "{mode:?}");
        assert!(a.iter().any(|&n| n > 8), "{mode:?}: {a:?}");
        assert!(a.contains(&8), "{mode:?}: {a:?}");
    }
}

/// A lamp lights a holdout in the lecture's mode too: a holdout plane of reflectance ρ
/// under a uniform sky of radiance L, a point light of intensity I at height h above it.
/// Nothing blocks the sky, so the lecture's `L_N` is the background L, and the lamp adds
/// `ρ I / (π h²)` through the holdout material (the inverse-square test above). Before,
/// the lecture's holdouts ignored the scene's lamps and showed L alone.
#[test]
fn a_lamp_lights_a_lecture_mode_holdout() {
    use heliodon_render::lights::local::LocalLight;
    use heliodon_render::lights::point::PointLight;
    let (sky, rho, intensity) = (0.5f32, 0.3f32, 2.0f32);
    let scene = RenderScene {
        geometry: SceneGeometry::new(vec![ground(100.0)]).unwrap(),
        materials: vec![diffuse(rho)],
        holdout: vec![true],
        camera: low_top_camera(),
        environment: Some(uniform_sky([sky; 3])),
        background: None,
        sun: None,
        lights: LocalLights::new(vec![LocalLight::Point(PointLight {
            position: Vec3A::new(0.0, 1.0, 0.0),
            intensity: Vec3A::splat(intensity),
        })]),
    };
    let out = render(
        &scene,
        &RenderSettings {
            holdout: HoldoutMode::Lecture,
            ..settings(4)
        },
        &|_| {},
    );
    let want = f64::from(sky + rho * intensity / std::f32::consts::PI);
    let m = mean(&out);
    assert!((m[1] / want - 1.0).abs() < 2e-3, "{m:?} vs {want}");
}

/// An uneven, colourful latlong sky with a bright spot (a sun in the map), light above and
/// below the horizon.
fn colourful_sky() -> EnvironmentLight {
    let image = heliodon_envmap::bake(&heliodon_envmap::projection::LatLong, 64, 32, |d| {
        let spot = (d.dot(glam::DVec3::new(0.4, 0.6, -0.7).normalize()) * 40.0 - 39.0).exp();
        [
            (0.4 + 0.3 * d.x + 20.0 * spot) as f32,
            (0.6 + 0.2 * d.y * d.z + 15.0 * spot) as f32,
            (1.0 - 0.5 * d.y.abs() + 5.0 * spot) as f32,
        ]
    });
    let (map, _) = EnvironmentMap::new(image, ProjectionKind::LatLong).unwrap();
    EnvironmentLight::new(EnvironmentSampler::new(map))
}

/// A level diffuse plane under an unoccluded sky is exact at one sample a pixel: the
/// control variate adds the light an unoccluded level surface receives, `ρ/π E_up`, and
/// the light and BSDF samples estimate only the blocked part, which is zero. Two seeds give
/// the same image, and every pixel is `ρ/π ∫ L max(d_y, 0) dω` summed here by the midpoint
/// rule over the map's own (bilinearly filtered) radiance, 16 × finer than its pixels.
#[test]
fn a_level_plane_under_an_open_sky_is_exact_at_one_sample() {
    let scene = RenderScene {
        geometry: SceneGeometry::new(vec![ground(1000.0)]).unwrap(),
        materials: vec![diffuse(0.5)],
        holdout: vec![false],
        camera: top_camera(),
        environment: Some(colourful_sky()),
        background: None,
        sun: None,
        lights: LocalLights::default(),
    };
    let env = scene.environment.as_ref().unwrap();
    let e = midpoint_irradiance(
        |d| env.eval(d.as_vec3a()).to_array(),
        glam::DVec3::Y,
        512,
        1024,
    );
    let a = render(&scene, &settings(1), &|_| {});
    let b = render(
        &scene,
        &RenderSettings {
            seed: 2,
            ..settings(1)
        },
        &|_| {},
    );
    assert!(a.image.data() == b.image.data(), "two seeds differ");
    for p in a.image.pixels() {
        for c in 0..3 {
            let want = 0.5 / std::f64::consts::PI * e[c];
            assert!(
                (f64::from(p[c]) / want - 1.0).abs() < 2e-4,
                "{c}: {} vs {want}",
                p[c]
            );
        }
    }
}

/// The control variate leaves the mean alone where the sky is partly blocked. A black
/// sphere (radius r, centre c) hangs over a diffuse plane under a uniform sky L: at a point
/// p of the plane it hides the cosine-weighted solid angle `π (r/d)² cos β` (the view factor
/// of a sphere wholly above the horizon; d = |c − p|, β its angle from the zenith), so the
/// plane shows `ρ L (1 − (r/d)² cos β)`, which every pixel must match at the point its
/// centre sees (the shadow spans 0–11 % of the light across the view), and their mean the
/// analytic mean within 0.1 % (it is 10⁻⁵ off at 256 spp). The same scene
/// under the colourful sky must keep the mean of the render without MIS (light samples
/// only, no control variate).
#[test]
fn the_control_variate_keeps_the_mean_under_a_partly_blocked_sky() {
    let (centre, r, rho) = (Vec3A::new(0.0, 1.5, 0.0), 0.5f32, 0.5f64);
    let camera = Camera::look_at(
        Vec3A::new(0.0, 0.8, 3.0),
        Vec3A::new(0.0, 0.0, 0.3),
        Vec3A::Y,
        30.0,
        1.0,
    )
    .unwrap();
    let make = |environment| RenderScene {
        geometry: SceneGeometry::new(vec![
            ground(200.0),
            Shape::Sphere(Sphere::new(centre, r).unwrap()),
        ])
        .unwrap(),
        materials: vec![diffuse(rho as f32), diffuse(0.0)],
        holdout: vec![false, false],
        camera,
        environment: Some(environment),
        background: None,
        sun: None,
        lights: LocalLights::default(),
    };
    let base = RenderSettings {
        width: 24,
        height: 24,
        spp: 256,
        max_depth: 3,
        seed: 5,
        ..RenderSettings::default()
    };
    let out = render(&make(uniform_sky([1.0; 3])), &base, &|_| {});
    let (mut worst, mut bias, mut n) = (0.0f64, 0.0f64, 0.0f64);
    for y in 0..24 {
        for x in 0..24 {
            let dir = camera.direction((x as f32 + 0.5) / 24.0, (y as f32 + 0.5) / 24.0);
            let t = -camera.origin().y / dir.y;
            let p = camera.origin() + dir * t;
            let d = f64::from((centre - p).length());
            let cos_beta = f64::from(centre.y - p.y) / d;
            let want = rho * (1.0 - (f64::from(r) / d).powi(2) * cos_beta);
            let got = f64::from(out.image.get(x, y)[1]);
            worst = worst.max((got / want - 1.0).abs());
            bias += got / want - 1.0;
            n += 1.0;
        }
    }
    // Noise in the penumbra at 256 spp: worst pixel 1.5 %; mean over the pixels −10⁻⁵.
    assert!(worst < 0.03, "worst pixel {worst}");
    assert!((bias / n).abs() < 1e-3, "mean {}", bias / n);
    assert_mis_on_and_off_agree(&make(colourful_sky()), &base, 6, 0.01);
}
