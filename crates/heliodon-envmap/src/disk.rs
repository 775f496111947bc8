//! Painting a small emitting disk (the sun) into an environment map without losing or
//! inventing energy, whatever the resolution.
//!
//! A disk of angular radius α and uniform radiance L delivers `E = L Ω` at normal
//! incidence, `Ω = 2π(1 − cos α)`. Pixels are rarely that small (the sun's α is 0.27°; a
//! 2048-wide latitude-longitude pixel is 0.18°), so each pixel near the disk gets the part
//! of it that it covers, estimated with `SUBSAMPLES²` stratified points, and the result is
//! renormalised so that `Σ Lᵢ Ωᵢ = L Ω` exactly. A disk smaller than every sample spacing,
//! which no sample hits, goes whole into the pixel that contains its centre.

use glam::DVec3;
use heliodon_image::RgbImage;
use rayon::prelude::*;

use crate::projection::Projection;

/// Samples per pixel side for the coverage estimate.
const SUBSAMPLES: u32 = 8;

/// Adds a disk of uniform `rgb_radiance` (W·m⁻²·sr⁻¹), centred on the unit vector `centre`,
/// of angular radius `angular_radius_rad`, to `image` in `projection`. Returns the solid
/// angle the image's pixels give the disk (≈ 2π(1 − cos α) when pixels are small), or 0 when
/// the disk's centre is outside the projection's domain and nothing was painted.
pub fn add_disk(
    image: &mut RgbImage,
    projection: &dyn Projection,
    centre: DVec3,
    angular_radius_rad: f64,
    rgb_radiance: [f64; 3],
) -> f64 {
    add_disk_with_profile(
        image,
        projection,
        centre,
        angular_radius_rad,
        rgb_radiance,
        &|_| [1.0; 3],
    )
}

/// Adds a disk as [`add_disk`] does, its radiance varying across it as `profile(r)`
/// (relative RGB radiance at the fraction `r ∈ [0, 1]` of the angular radius from the
/// centre, any scale; the Sun's limb darkening) around the disk average `rgb_radiance`:
/// each pixel gets its subsamples' profile-weighted coverage, and the whole is renormalised
/// per channel so that `Σ Lᵢ Ωᵢ = L̄ Ω` as for the uniform disk. A disk that no subsample
/// hits goes whole into its centre's pixel, uniform; so does a profile that is zero or not
/// finite over the disk.
pub fn add_disk_with_profile(
    image: &mut RgbImage,
    projection: &dyn Projection,
    centre: DVec3,
    angular_radius_rad: f64,
    rgb_radiance: [f64; 3],
    profile: &(dyn Fn(f64) -> [f64; 3] + Sync),
) -> f64 {
    let (width, height) = (image.width(), image.height());
    let Some(centre) = centre.try_normalize() else {
        return 0.0;
    };
    let Some((cu, cv)) = projection.direction_to_uv(centre) else {
        return 0.0;
    };
    if width == 0 || height == 0 || angular_radius_rad.is_nan() || angular_radius_rad <= 0.0 {
        return 0.0;
    }
    let cos_radius = angular_radius_rad.cos();
    let disk_solid_angle = 2.0 * std::f64::consts::PI * (1.0 - cos_radius);
    let (w, h) = (f64::from(width), f64::from(height));
    // Coverage fraction and profile-weighted coverage of each pixel near the disk, and its
    // solid angle, found in parallel over rows.
    let covered: Vec<(u32, u32, f64, [f64; 3], f64)> = (0..height)
        .into_par_iter()
        .flat_map_iter(|y| {
            (0..width).filter_map(move |x| {
                let (u0, v0) = (f64::from(x) / w, f64::from(y) / h);
                let centre_dir = projection.uv_to_direction(u0 + 0.5 / w, v0 + 0.5 / h)?;
                // Half-diagonal of the pixel as an angle: the largest angle from its centre to
                // a corner (corners outside the domain are skipped).
                let reach = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
                    .iter()
                    .filter_map(|(a, b)| projection.uv_to_direction(u0 + a / w, v0 + b / h))
                    .map(|d| d.dot(centre_dir).clamp(-1.0, 1.0).acos())
                    .fold(0.0f64, f64::max);
                let distance = centre_dir.dot(centre).clamp(-1.0, 1.0).acos();
                if distance > angular_radius_rad + reach {
                    return None;
                }
                let (mut hits, mut weight) = (0u32, [0.0f64; 3]);
                for sy in 0..SUBSAMPLES {
                    for sx in 0..SUBSAMPLES {
                        let u = u0 + (f64::from(sx) + 0.5) / (f64::from(SUBSAMPLES) * w);
                        let v = v0 + (f64::from(sy) + 0.5) / (f64::from(SUBSAMPLES) * h);
                        if let Some(d) = projection.uv_to_direction(u, v) {
                            let cos = d.dot(centre);
                            if cos >= cos_radius {
                                hits += 1;
                                let r = cos.clamp(-1.0, 1.0).acos() / angular_radius_rad;
                                let p = profile(r.min(1.0));
                                for c in 0..3 {
                                    if p[c].is_finite() {
                                        weight[c] += p[c].max(0.0);
                                    }
                                }
                            }
                        }
                    }
                }
                let n = f64::from(SUBSAMPLES * SUBSAMPLES);
                let fraction = f64::from(hits) / n;
                let omega = projection.pixel_solid_angle(u0 + 0.5 / w, v0 + 0.5 / h, width, height);
                (fraction > 0.0 && omega > 0.0).then_some((
                    x,
                    y,
                    fraction,
                    weight.map(|g| g / n),
                    omega,
                ))
            })
        })
        .collect();
    // Per channel the profile-weighted coverage, or the plain one where the profile
    // gives the channel nothing over the disk.
    let mut painted = [0.0f64; 3];
    for (_, _, _, weight, omega) in &covered {
        for c in 0..3 {
            painted[c] += weight[c] * omega;
        }
    }
    let plain: f64 = covered.iter().map(|&(_, _, f, _, omega)| f * omega).sum();
    let weighted = painted.map(|p| p > 0.0 && p.is_finite());
    let mut add = |x: u32, y: u32, k: [f64; 3]| {
        let p = image.get(x, y);
        image.set(
            x,
            y,
            [0, 1, 2].map(|c| p[c] + (rgb_radiance[c] * k[c]) as f32),
        );
    };
    if plain > 0.0 {
        // Lᵢ = L Ω gᵢ / Σ gⱼ Ωⱼ per channel, so that Σ Lᵢ Ωᵢ = L Ω.
        for &(x, y, fraction, weight, _) in &covered {
            add(
                x,
                y,
                [0, 1, 2].map(|c| {
                    if weighted[c] {
                        disk_solid_angle * weight[c] / painted[c]
                    } else {
                        disk_solid_angle * fraction / plain
                    }
                }),
            );
        }
    } else {
        let x = ((cu * w) as u32).min(width - 1);
        let y = ((cv * h) as u32).min(height - 1);
        let omega = projection.pixel_solid_angle(
            (f64::from(x) + 0.5) / w,
            (f64::from(y) + 0.5) / h,
            width,
            height,
        );
        if omega <= 0.0 {
            return 0.0;
        }
        add(x, y, [disk_solid_angle / omega; 3]);
    }
    disk_solid_angle
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::projection::{Fisheye, LatLong};

    /// Irradiance of the painted image on a surface facing the disk: Σ Lᵢ Ωᵢ cos.
    fn total_power(image: &RgbImage, projection: &dyn Projection, facing: DVec3) -> f64 {
        let (w, h) = (image.width(), image.height());
        let mut sum = 0.0;
        for y in 0..h {
            for x in 0..w {
                let (u, v) = ((x as f64 + 0.5) / w as f64, (y as f64 + 0.5) / h as f64);
                if let Some(d) = projection.uv_to_direction(u, v) {
                    sum += image.get(x, y)[1] as f64
                        * projection.pixel_solid_angle(u, v, w, h)
                        * d.dot(facing).max(0.0);
                }
            }
        }
        sum
    }

    #[test]
    fn disk_energy_is_kept_at_any_resolution() {
        let sun = DVec3::new(0.3, 0.8, -0.5).normalize();
        let radius = 0.2666f64.to_radians();
        let omega = 2.0 * std::f64::consts::PI * (1.0 - radius.cos());
        for (projection, w, h) in [
            (&LatLong as &dyn Projection, 64, 32),
            (&LatLong, 4096, 2048),
            (&Fisheye, 128, 128),
        ] {
            let mut image = RgbImage::new(w, h);
            add_disk(&mut image, projection, sun, radius, [1e6; 3]);
            let e = total_power(&image, projection, sun);
            // E = L Ω within the spread of the disk across pixels (cos of a pixel or two).
            let expected = 1e6 * omega;
            assert!(
                (e / expected - 1.0).abs() < 0.02,
                "{w}×{h}: {e} vs {expected}"
            );
        }
    }

    #[test]
    fn small_pixels_show_the_disk_radiance_big_pixels_spread_it() {
        let sun = DVec3::new(0.0, 1.0, 0.0001).normalize();
        let radius = 2f64.to_radians();
        let mut fine = RgbImage::new(2048, 2048);
        add_disk(&mut fine, &Fisheye, sun, radius, [1.0; 3]);
        // The centre pixel lies wholly inside a 2° disk at 2048 px (0.09° pixels).
        assert!(
            (fine.get(1024, 1024)[0] - 1.0).abs() < 0.01,
            "{:?}",
            fine.get(1024, 1024)
        );
        let mut coarse = RgbImage::new(8, 8);
        add_disk(&mut coarse, &Fisheye, sun, radius, [1.0; 3]);
        // 22.5° pixels: the disk's power is spread over the pixels it touches, so their
        // radiance is far below the disk's (about Ω☉ / (4 Ω_pixel) ≈ 0.006 here).
        let peak = coarse.pixels().map(|p| p[0]).fold(0.0, f32::max);
        assert!(peak > 1e-3 && peak < 0.05, "{peak}");
    }

    #[test]
    fn a_disk_outside_the_domain_paints_nothing() {
        let mut image = RgbImage::new(16, 16);
        let omega = add_disk(&mut image, &Fisheye, DVec3::NEG_Y, 0.01, [1.0; 3]);
        assert_eq!(omega, 0.0);
        assert!(image.pixels().all(|p| p == [0.0; 3]));
    }

    /// A limb-darkened disk keeps the uniform disk's power per channel, and its painted
    /// centre-to-limb ratio follows the profile: a 10° disk (radius 14 px at 512 × 256)
    /// with the linear law `1 − u (1 − μ)`, `μ = √(1 − r²)`, u = 0.6 / 0.7 / 0.8 in R / G / B
    /// (about the Sun's in the visible, Allen's *Astrophysical Quantities*): the pixel at the
    /// centre over the one at r ≈ 0.78 (fully inside) is the profile's ratio within 1 %.
    #[test]
    fn a_limb_darkened_disk_keeps_its_power_and_shape() {
        let projection = LatLong;
        let (w, h) = (512u32, 256u32);
        let radius = 10f64.to_radians();
        // The disk's centre on a pixel centre, at 20° elevation.
        let (x0, y0) = (200u32, 100u32);
        let centre = projection
            .uv_to_direction(
                (f64::from(x0) + 0.5) / f64::from(w),
                (f64::from(y0) + 0.5) / f64::from(h),
            )
            .unwrap();
        let u = [0.6, 0.7, 0.8];
        let profile = move |r: f64| {
            let mu = (1.0 - r * r).max(0.0).sqrt();
            u.map(|u| 1.0 - u * (1.0 - mu))
        };
        let mut uniform = RgbImage::new(w, h);
        let mut darkened = RgbImage::new(w, h);
        add_disk(&mut uniform, &projection, centre, radius, [100.0; 3]);
        add_disk_with_profile(
            &mut darkened,
            &projection,
            centre,
            radius,
            [100.0; 3],
            &profile,
        );
        let a = total_power(&uniform, &projection, centre);
        let b = total_power(&darkened, &projection, centre);
        assert!((b / a - 1.0).abs() < 2e-3, "{a} vs {b}");
        // 11 px below the centre: 11 · 0.703° = 7.73°, r = 0.773.
        let (c, l) = (darkened.get(x0, y0), darkened.get(x0, y0 + 11));
        let r = 11.0 * 180.0 / f64::from(h) / 10.0;
        let want = profile(0.0);
        for ch in 0..3 {
            let ratio = f64::from(c[ch]) / f64::from(l[ch]);
            let expected = want[ch] / profile(r)[ch];
            assert!(
                (ratio / expected - 1.0).abs() < 0.01,
                "channel {ch}: {ratio} vs {expected}"
            );
        }
        // The uniform disk is flat there.
        let (c, l) = (uniform.get(x0, y0), uniform.get(x0, y0 + 11));
        assert!((c[1] / l[1] - 1.0).abs() < 1e-3);
    }
}
