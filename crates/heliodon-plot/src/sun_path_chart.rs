//! The cartesian sun path diagram used by architects: solar elevation against azimuth.
//!
//! | axis | quantity | unit | range |
//! | --- | --- | --- | --- |
//! | x | azimuth, clockwise from North (docs/conventions.md) | ° | one full turn, ticks every 30° |
//! | y | elevation above the horizon | ° | 0–90, grid every 10° |
//!
//! The x axis runs N–E–S–W–N (South in the centre) when most of the day-curve points
//! above the horizon lie within 90° of South, the usual case north of the tropics, and
//! S–W–N–E–S (North in the centre) otherwise. Day curves (e.g. the 21st of each month)
//! are drawn in distinct colours with a legend on the right; hour curves (analemmas) in
//! thin grey with the hour written at their highest point; the title on top. A polyline
//! is broken where consecutive points are more than 180° apart on the axis (the seam),
//! or where a value is not finite. Points below the horizon or above 90° are clipped
//! at the plot frame. The image is display-referred (sRGB-encoded values in [0, 1]) on a
//! white background.

use crate::canvas::{titled_canvas, BLACK, GRID, WHITE};
use crate::error::PlotError;
use heliodon_image::draw::{
    draw_line, draw_polyline, draw_text, fill_rect, text_width, GLYPH_SIZE,
};
use heliodon_image::RgbImage;

/// Colours of the day curves, cycled: twelve, one per month of the usual 21st-of-each-month
/// chart, on a hue circle of Oklab (B. Ottosson, "A perceptual color space for image
/// processing", 2020) at lightness L = 0.62 and chroma C = 0.125, hue h = 40° + 30° i
/// (January orange-red round to December rose, so the year closes on itself), converted
/// to sRGB 8-bit values / 255, the two cyan hues clipped to the gamut. Equal lightness
/// and 30° steps keep neighbours apart (ΔE_OK ≈ 0.065) and every colour readable on white;
/// months with nearly the same path (January and November, May and July) are 60° or more
/// apart.
const DAY_COLORS: [[f32; 3]; 12] = [
    [196.0 / 255.0, 105.0 / 255.0, 73.0 / 255.0],  // h = 40°
    [181.0 / 255.0, 119.0 / 255.0, 28.0 / 255.0],  // h = 70°
    [152.0 / 255.0, 135.0 / 255.0, 16.0 / 255.0],  // h = 100°
    [109.0 / 255.0, 149.0 / 255.0, 62.0 / 255.0],  // h = 130°
    [43.0 / 255.0, 157.0 / 255.0, 108.0 / 255.0],  // h = 160°
    [0.0, 157.0 / 255.0, 151.0 / 255.0],           // h = 190°
    [0.0, 150.0 / 255.0, 186.0 / 255.0],           // h = 220°
    [69.0 / 255.0, 138.0 / 255.0, 206.0 / 255.0],  // h = 250°
    [120.0 / 255.0, 124.0 / 255.0, 208.0 / 255.0], // h = 280°
    [157.0 / 255.0, 111.0 / 255.0, 190.0 / 255.0], // h = 310°
    [183.0 / 255.0, 102.0 / 255.0, 158.0 / 255.0], // h = 340°
    [197.0 / 255.0, 99.0 / 255.0, 117.0 / 255.0],  // h = 10°
];
const HOUR_CURVE: [f32; 3] = [0.6; 3];
const HOUR_LABEL: [f32; 3] = [0.35; 3];

/// A sun path diagram: curves of (azimuth °, elevation °) points.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SunPathChart {
    /// Title drawn centred at the top (ASCII; '°' allowed).
    pub title: String,
    /// Sun paths of single days: a legend label and `(azimuth_deg, elevation_deg)`
    /// points in time order, azimuth clockwise from North.
    pub day_curves: Vec<(String, Vec<(f64, f64)>)>,
    /// Analemmas: the sun at one clock hour over the year, as `(hour,
    /// [(azimuth_deg, elevation_deg)])`.
    pub hour_curves: Vec<(u32, Vec<(f64, f64)>)>,
}

/// Where the plot area lies in the image and how angles map onto it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Layout {
    /// Text scale: font cells are `scale × scale` px.
    scale: u32,
    /// Plot area: left and top edges (px) and size (px).
    left: u32,
    top: u32,
    plot_width: u32,
    plot_height: u32,
    /// Azimuth (°) at the left edge of the plot: 0 (South centred) or 180 (North centred).
    azimuth_left_deg: f64,
}

impl Layout {
    /// Position along the azimuth axis as a fraction [0, 1) of the plot width, or `None`
    /// for a non-finite azimuth.
    fn azimuth_fraction(&self, azimuth_deg: f64) -> Option<f64> {
        let f = (azimuth_deg - self.azimuth_left_deg).rem_euclid(360.0) / 360.0;
        // rem_euclid may round up to exactly 360 for tiny negative differences.
        f.is_finite().then_some(if f >= 1.0 { 0.0 } else { f })
    }

    /// Plot-local pixel coordinates (origin at the plot's top-left) of a sun position.
    fn plot_position(&self, azimuth_deg: f64, elevation_deg: f64) -> Option<(f64, f64)> {
        let x = self.azimuth_fraction(azimuth_deg)? * f64::from(self.plot_width);
        let y = (1.0 - elevation_deg / 90.0) * f64::from(self.plot_height);
        y.is_finite().then_some((x, y))
    }
}

/// Splits a curve into drawable runs of plot-local points: a run ends at a non-finite
/// point or where the azimuth axis position jumps by more than half the axis (180°).
fn runs(layout: &Layout, points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let half = 0.5 * f64::from(layout.plot_width);
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for &(az, el) in points {
        match layout.plot_position(az, el) {
            Some(p) => {
                if let Some(&(last_x, _)) = current.last() {
                    if (p.0 - last_x).abs() > half {
                        out.push(std::mem::take(&mut current));
                    }
                }
                current.push(p);
            }
            None => out.push(std::mem::take(&mut current)),
        }
    }
    out.push(current);
    out.retain(|run| !run.is_empty());
    out
}

/// The compass letter of a multiple of 90° (360 → "N"), or `None`.
fn compass_letter(azimuth_deg: u32) -> Option<&'static str> {
    match azimuth_deg % 360 {
        0 => Some("N"),
        90 => Some("E"),
        180 => Some("S"),
        270 => Some("W"),
        _ => None,
    }
}

impl SunPathChart {
    /// True when most finite day-curve points above the horizon lie within 90° of South
    /// (`cos(azimuth − 180°) > 0`); also when there are none.
    fn south_centred(&self) -> bool {
        let (mut south, mut north) = (0usize, 0usize);
        for &(az, el) in self.day_curves.iter().flat_map(|(_, pts)| pts) {
            if !(az.is_finite() && el.is_finite()) || el < 0.0 {
                continue;
            }
            if (az - 180.0).to_radians().cos() > 0.0 {
                south += 1;
            } else {
                north += 1;
            }
        }
        south >= north
    }

    /// Margins and text scale for a `width × height` image.
    fn layout(&self, width: u32, height: u32) -> Layout {
        let scale = (width.min(height.saturating_mul(2)) / 640).clamp(1, 4);
        let glyph = GLYPH_SIZE * scale;
        let pad = 2 * glyph;
        let title_h = if self.title.is_empty() {
            0
        } else {
            glyph + glyph
        };
        let top = pad + title_h;
        let left = pad + text_width("90°", scale) + glyph / 2;
        let legend_w = self
            .day_curves
            .iter()
            .map(|(label, _)| text_width(label, scale))
            .max()
            .map_or(0, |w| glyph + 2 * glyph + glyph / 2 + w);
        let right = pad + legend_w.max(text_width("360°", scale) / 2);
        // Tick, degree line, compass line.
        let bottom = pad + glyph / 2 + glyph + glyph / 2 + glyph;
        Layout {
            scale,
            left,
            top,
            plot_width: width.saturating_sub(left.saturating_add(right)),
            plot_height: height.saturating_sub(top.saturating_add(bottom)),
            azimuth_left_deg: if self.south_centred() { 0.0 } else { 180.0 },
        }
    }

    /// Draws the chart into a new `width × height` display-referred image. Any data
    /// (NaN, infinite, out of range, empty curves) is accepted; an image too small for
    /// the axes gets only what fits.
    ///
    /// # Errors
    /// [`PlotError::Image`] when the size exceeds `heliodon_image::Limits::default()` or
    /// cannot be allocated.
    pub fn render(&self, width: u32, height: u32) -> Result<RgbImage, PlotError> {
        let layout = self.layout(width, height);
        let mut image = titled_canvas(width, height, &self.title, layout.scale)?;
        if layout.plot_width < 2 || layout.plot_height < 2 {
            return Ok(image);
        }
        let plot = self.render_plot(&layout);
        let (left, top) = (layout.left as usize, layout.top as usize);
        let stride = layout.plot_width as usize * 3;
        let image_stride = width as usize * 3;
        for y in 0..layout.plot_height {
            let start = (top + y as usize) * image_stride + left * 3;
            image.data_mut()[start..start + stride].copy_from_slice(plot.row(y));
        }
        self.draw_axes(&mut image, &layout);
        self.draw_legend(&mut image, &layout);
        Ok(image)
    }

    /// The plot area alone: grid, hour curves with their labels, day curves.
    fn render_plot(&self, layout: &Layout) -> RgbImage {
        let (w, h) = (layout.plot_width, layout.plot_height);
        let (wf, hf) = (f64::from(w), f64::from(h));
        let s = f64::from(layout.scale);
        let mut plot = RgbImage::new(w, h);
        fill_rect(&mut plot, 0.0, 0.0, wf, hf, WHITE);
        for k in 1..9 {
            let y = hf * (1.0 - f64::from(k) / 9.0);
            draw_line(&mut plot, 0.0, y, wf, y, 1.0, GRID);
        }
        for k in 1..12 {
            let x = wf * f64::from(k) / 12.0;
            draw_line(&mut plot, x, 0.0, x, hf, 1.0, GRID);
        }
        for (_, points) in &self.hour_curves {
            for run in runs(layout, points) {
                draw_polyline(&mut plot, &run, s, HOUR_CURVE);
            }
        }
        for (i, (_, points)) in self.day_curves.iter().enumerate() {
            for run in runs(layout, points) {
                draw_polyline(&mut plot, &run, 2.0 * s, DAY_COLORS[i % DAY_COLORS.len()]);
            }
        }
        // Hour labels last, so day curves do not hide them.
        for (hour, points) in &self.hour_curves {
            let highest = points
                .iter()
                .filter_map(|&(az, el)| layout.plot_position(az, el))
                .filter(|&(_, y)| (0.0..=hf).contains(&y))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((x, y)) = highest {
                let text = hour.to_string();
                let tw = f64::from(text_width(&text, layout.scale));
                let gh = f64::from(GLYPH_SIZE) * s;
                let tx = (x - tw / 2.0).clamp(0.0, (wf - tw).max(0.0));
                let ty = (y - gh - 3.0 * s).clamp(0.0, (hf - gh).max(0.0));
                draw_text(
                    &mut plot,
                    tx as i64,
                    ty as i64,
                    &text,
                    layout.scale,
                    HOUR_LABEL,
                );
            }
        }
        plot
    }

    /// Frame, ticks and tick labels of both axes.
    fn draw_axes(&self, image: &mut RgbImage, layout: &Layout) {
        let s = layout.scale;
        let sf = f64::from(s);
        let glyph = GLYPH_SIZE * s;
        let (l, t) = (f64::from(layout.left), f64::from(layout.top));
        let (r, b) = (
            l + f64::from(layout.plot_width),
            t + f64::from(layout.plot_height),
        );
        for (x0, y0, x1, y1) in [(l, t, r, t), (r, t, r, b), (r, b, l, b), (l, b, l, t)] {
            draw_line(image, x0, y0, x1, y1, sf, BLACK);
        }
        for k in 0..=9u32 {
            let y = b - f64::from(layout.plot_height) * f64::from(k) / 9.0;
            draw_line(image, l - 4.0 * sf, y, l, y, sf, BLACK);
            let text = format!("{}°", 10 * k);
            let x = i64::from(layout.left) - i64::from(glyph / 2 + text_width(&text, s));
            draw_text(image, x, y as i64 - i64::from(glyph / 2), &text, s, BLACK);
        }
        let start = layout.azimuth_left_deg as u32;
        for k in 0..=12u32 {
            let x = l + f64::from(layout.plot_width) * f64::from(k) / 12.0;
            draw_line(image, x, b, x, b + 4.0 * sf, sf, BLACK);
            let mut azimuth = (start + 30 * k) % 360;
            if k == 12 && azimuth == 0 {
                azimuth = 360;
            }
            let text = format!("{azimuth}°");
            let y = b as i64 + i64::from(glyph / 2);
            let centred = |text: &str| x as i64 - i64::from(text_width(text, s) / 2);
            draw_text(image, centred(&text), y, &text, s, BLACK);
            if let Some(letter) = compass_letter(azimuth) {
                let y2 = y + i64::from(glyph + glyph / 2);
                draw_text(image, centred(letter), y2, letter, s, BLACK);
            }
        }
    }

    /// Colour swatch and label of each day curve, right of the plot.
    fn draw_legend(&self, image: &mut RgbImage, layout: &Layout) {
        let s = layout.scale;
        let glyph = GLYPH_SIZE * s;
        let x = f64::from(layout.left + layout.plot_width + glyph);
        for (i, (label, _)) in self.day_curves.iter().enumerate() {
            let y = f64::from(layout.top) + f64::from(i as u32 * (glyph + glyph / 2));
            let mid = y + f64::from(glyph) / 2.0;
            let swatch = f64::from(2 * glyph);
            let color = DAY_COLORS[i % DAY_COLORS.len()];
            draw_line(image, x, mid, x + swatch, mid, 2.0 * f64::from(s), color);
            let tx = (x + swatch) as i64 + i64::from(glyph / 2);
            draw_text(image, tx, y as i64, label, s, BLACK);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A northern-latitude-like chart: a day arc through South at 60° and an analemma.
    fn synthetic() -> SunPathChart {
        let arc: Vec<(f64, f64)> = (0..=36)
            .map(|k| {
                let az = 60.0 + 240.0 * f64::from(k) / 36.0;
                // 0° at azimuths 60 and 300, 60° at South.
                let el = 60.0 * (std::f64::consts::PI * (az - 60.0) / 240.0).sin();
                (az, el)
            })
            .collect();
        let analemma: Vec<(f64, f64)> = (0..12)
            .map(|m| (170.0 + f64::from(m % 3), 20.0 + 4.0 * f64::from(m)))
            .collect();
        SunPathChart {
            title: "Sun path, 48.1° N".into(),
            day_curves: vec![("21 Jun".into(), arc)],
            hour_curves: vec![(12, analemma)],
        }
    }

    fn chart_pixel(chart: &SunPathChart, image: &RgbImage, az: f64, el: f64) -> [f32; 3] {
        let layout = chart.layout(image.width(), image.height());
        let (x, y) = layout.plot_position(az, el).unwrap();
        image.get(layout.left + x as u32, layout.top + y as u32)
    }

    /// South-centred: azimuth 180° in the middle of the plot, 90° at a quarter; elevation
    /// 0° at the bottom edge and 90° at the top.
    #[test]
    fn axis_mapping() {
        let chart = synthetic();
        let layout = chart.layout(800, 500);
        assert_eq!(layout.azimuth_left_deg, 0.0);
        let (w, h) = (f64::from(layout.plot_width), f64::from(layout.plot_height));
        assert_eq!(layout.plot_position(180.0, 45.0), Some((w / 2.0, h / 2.0)));
        assert_eq!(layout.plot_position(90.0, 0.0), Some((w / 4.0, h)));
        assert_eq!(layout.plot_position(-90.0, 90.0), Some((0.75 * w, 0.0)));
        assert_eq!(layout.plot_position(f64::NAN, 10.0), None);
        // Southern-hemisphere data (paths through North): North centred.
        let south = SunPathChart {
            day_curves: vec![("x".into(), vec![(350.0, 30.0), (10.0, 40.0), (30.0, 20.0)])],
            ..SunPathChart::default()
        };
        let layout = south.layout(800, 500);
        assert_eq!(layout.azimuth_left_deg, 180.0);
        let (x, _) = layout.plot_position(0.0, 10.0).unwrap();
        assert_eq!(x, f64::from(layout.plot_width) / 2.0);
    }

    /// The day curve's colour appears where its points map; the background is white.
    #[test]
    fn renders_curve_where_points_map() {
        let chart = synthetic();
        let image = chart.render(800, 500).unwrap();
        assert_eq!((image.width(), image.height()), (800, 500));
        assert_eq!(image.get(1, 1), WHITE);
        // The arc's apex: (180°, 60°); a point on the way down: k = 27 → az 240, el ≈ 42.43.
        assert_eq!(chart_pixel(&chart, &image, 180.0, 60.0), DAY_COLORS[0]);
        let az = 60.0 + 240.0 * 27.0 / 36.0;
        let el = 60.0 * (std::f64::consts::PI * (az - 60.0) / 240.0).sin();
        assert_eq!(chart_pixel(&chart, &image, az, el), DAY_COLORS[0]);
        // Far from every curve, inside the plot: white or grid grey only.
        let p = chart_pixel(&chart, &image, 20.0, 85.0);
        assert!(p[0] == p[1] && p[1] == p[2] && p[0] >= 0.8, "{p:?}");
        // The colour count: vermillion pixels exist, in the plot and in the legend.
        let layout = chart.layout(800, 500);
        let legend_x = layout.left + layout.plot_width + GLYPH_SIZE * layout.scale + 2;
        let legend_y = layout.top + GLYPH_SIZE * layout.scale / 2;
        assert_eq!(image.get(legend_x, legend_y), DAY_COLORS[0]);
    }

    /// sRGB-encoded → Oklab (Ottosson 2020: the sRGB EOTF, his M₁ to LMS, cube roots,
    /// his M₂), to measure how far apart two colours look.
    fn oklab(c: [f32; 3]) -> [f64; 3] {
        let lin = c.map(|v| {
            let v = f64::from(v);
            if v <= 0.04045 {
                v / 12.92
            } else {
                ((v + 0.055) / 1.055).powf(2.4)
            }
        });
        let lms = [
            0.4122214708 * lin[0] + 0.5363325363 * lin[1] + 0.0514459929 * lin[2],
            0.2119034982 * lin[0] + 0.6806995451 * lin[1] + 0.1073969566 * lin[2],
            0.0883024619 * lin[0] + 0.2817188376 * lin[1] + 0.6299787005 * lin[2],
        ]
        .map(f64::cbrt);
        [
            0.2104542553 * lms[0] + 0.7936177850 * lms[1] - 0.0040720468 * lms[2],
            1.9779984951 * lms[0] - 2.4285922050 * lms[1] + 0.4505937099 * lms[2],
            0.0259040371 * lms[0] + 0.7827717662 * lms[1] - 0.8086757660 * lms[2],
        ]
    }

    /// A chart of twelve months shows twelve legend swatches, pairwise clearly different
    /// (ΔE_OK ≥ 0.05, about 2.5 just-noticeable differences) and readable on white
    /// (Oklab L ≤ 0.7).
    #[test]
    fn twelve_months_get_twelve_distinct_colours() {
        let months = [
            "Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec",
        ];
        let chart = SunPathChart {
            day_curves: months
                .iter()
                .enumerate()
                .map(|(i, m)| {
                    let el = 10.0 + 4.0 * i as f64;
                    (m.to_string(), vec![(120.0, el), (240.0, el)])
                })
                .collect(),
            ..SunPathChart::default()
        };
        let image = chart.render(900, 600).unwrap();
        let layout = chart.layout(900, 600);
        let glyph = GLYPH_SIZE * layout.scale;
        let x = layout.left + layout.plot_width + glyph + 2;
        let swatches: Vec<[f32; 3]> = (0..12)
            .map(|i| image.get(x, layout.top + i * (glyph + glyph / 2) + glyph / 2))
            .collect();
        for (i, c) in swatches.iter().enumerate() {
            let lab = oklab(*c);
            assert!(
                lab[0] <= 0.7,
                "{} is too light on white: {lab:?}",
                months[i]
            );
            for (j, d) in swatches.iter().enumerate().skip(i + 1) {
                let other = oklab(*d);
                let distance = (0..3)
                    .map(|k| (lab[k] - other[k]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                assert!(
                    distance >= 0.05,
                    "{} and {}: ΔE_OK {distance:.3}",
                    months[i],
                    months[j]
                );
            }
        }
    }

    /// A curve crossing the seam is split, not drawn across the whole plot.
    #[test]
    fn wraps_at_the_seam() {
        let chart = SunPathChart {
            day_curves: vec![("x".into(), vec![(170.0, 30.0), (190.0, 30.0)])],
            ..SunPathChart::default()
        };
        // South-centred: 170 → 190 is a short segment in the middle.
        let layout = chart.layout(640, 400);
        assert_eq!(runs(&layout, &chart.day_curves[0].1).len(), 1);
        // Through North on a South-centred axis: 350 → 10 jumps across the plot.
        let points = [(340.0, 10.0), (350.0, 12.0), (10.0, 12.0), (20.0, 10.0)];
        let split = runs(&layout, &points);
        assert_eq!(split.len(), 2);
        assert_eq!(split[0].len(), 2);
        // Rendered: a South arc of many points keeps the axis South-centred; the
        // through-North curve is drawn at its ends and not across the middle at 12°.
        let south_arc: Vec<(f64, f64)> = (0..20)
            .map(|k| (150.0 + 3.0 * f64::from(k), 60.0))
            .collect();
        let chart = SunPathChart {
            day_curves: vec![
                ("north".into(), points.to_vec()),
                ("south".into(), south_arc),
            ],
            ..SunPathChart::default()
        };
        let image = chart.render(640, 400).unwrap();
        assert_eq!(chart.layout(640, 400).azimuth_left_deg, 0.0);
        assert_eq!(chart_pixel(&chart, &image, 345.0, 11.0), DAY_COLORS[0]);
        assert_eq!(chart_pixel(&chart, &image, 15.0, 11.0), DAY_COLORS[0]);
        assert_ne!(chart_pixel(&chart, &image, 180.0, 12.0), DAY_COLORS[0]);
        assert_eq!(chart_pixel(&chart, &image, 170.0, 60.0), DAY_COLORS[1]);
    }

    /// Empty charts, absurd data and absurd sizes draw without panicking.
    #[test]
    fn never_panics() {
        let empty = SunPathChart::default();
        let image = empty.render(320, 200).unwrap();
        assert!(image.pixels().any(|p| p == BLACK), "axes drawn");
        let bad = SunPathChart {
            title: "é ° \n\t".into(),
            day_curves: vec![
                ("".into(), vec![]),
                (
                    "nan".into(),
                    vec![
                        (f64::NAN, 1.0),
                        (1.0, f64::INFINITY),
                        (-1e300, 1e300),
                        (720.0, -45.0),
                        (5.0, 500.0),
                    ],
                ),
            ],
            hour_curves: vec![
                (25, vec![]),
                (u32::MAX, vec![(f64::NEG_INFINITY, 0.0), (1e20, -1e20)]),
            ],
        };
        for (w, h) in [(0, 0), (1, 1), (10, 10), (64, 2000), (2000, 40), (700, 450)] {
            let image = bad.render(w, h).unwrap();
            assert_eq!((image.width(), image.height()), (w, h));
            assert!(image
                .data()
                .iter()
                .all(|c| c.is_finite() && (0.0..=1.0).contains(c)));
        }
        assert!(matches!(
            empty.render(100_000, 10),
            Err(PlotError::Image { width: 100_000, .. })
        ));
    }
}
