//! `heliodon sky eval`

use heliodon_sky::model::direction_from_angles;
use serde_json::json;

use super::angles::{azimuth_rad, zenith_rad};
use super::sky_model;
use crate::cli::SkyEvalArgs;
use crate::report::print_json;

pub fn run(args: &SkyEvalArgs) -> anyhow::Result<()> {
    let sun_zenith = zenith_rad("--sun-zenith", args.sun_zenith, 180.0)?;
    let sun_azimuth = azimuth_rad("--sun-azimuth", args.sun_azimuth)?;
    let view_zenith = zenith_rad("--view-zenith", args.view_zenith, 180.0)?;
    let view_azimuth = azimuth_rad("--view-azimuth", args.view_azimuth)?;
    let sky = sky_model::build(
        &args.model.model,
        direction_from_angles(sun_zenith, sun_azimuth),
        args.model.turbidity,
        args.model.albedo,
        &args.model.atmosphere,
        true,
    )?;
    let haze = sky_model::haze(args.model.turbidity, &args.model.atmosphere)?;
    let view = direction_from_angles(view_zenith, view_azimuth);
    let xyz = sky.xyz(view);
    let chroma = xyz.chromaticity();
    let rgb = sky.rgb_radiance(view);
    // Like-for-like irradiance of every model: direct normal, diffuse and global horizontal.
    let direct_normal = sky.sun_illuminance_lux();
    let diffuse = sky.diffuse_horizontal_illuminance_lux();
    let global = direct_normal * sky.sun_direction().y.max(0.0) + diffuse;
    if args.json {
        print_json(&json!({
            "model": sky.name(),
            "turbidity": haze.turbidity,
            "albedo": args.model.albedo,
            "luminance_cd_m2": xyz.y,
            "x": chroma.map(|c| c.x),
            "y": chroma.map(|c| c.y),
            "rgb": rgb,
            "rgb_unit": "W m^-2 sr^-1 (linear Rec.709; 683 lm/W x luminance(rgb) = cd/m^2)",
            "XYZ": [xyz.x, xyz.y, xyz.z],
            "direct_normal_illuminance_lux": direct_normal,
            "diffuse_horizontal_illuminance_lux": diffuse,
            "global_horizontal_illuminance_lux": global,
        }))
    } else {
        println!("{} sky, turbidity {:.3}", sky.name(), haze.turbidity);
        println!("  luminance   {:.3} cd/m²", xyz.y);
        match chroma {
            Some(c) => println!("  xy          {:.5} {:.5}", c.x, c.y),
            None => println!("  xy          (black)"),
        }
        println!(
            "  RGB         {:.5} {:.5} {:.5} W·m⁻²·sr⁻¹ (linear Rec.709)",
            rgb[0], rgb[1], rgb[2]
        );
        println!("  direct normal       {direct_normal:.1} lx");
        println!("  diffuse horizontal  {diffuse:.1} lx");
        println!("  global horizontal   {global:.1} lx");
        Ok(())
    }
}
