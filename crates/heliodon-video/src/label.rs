//! The label burnt into a video frame: white 8 × 8 bitmap text ([`heliodon_image::draw`])
//! on a black box in the bottom-left corner, where a day's sky-and-ground frame is darkest
//! to cover and a viewer's eye finds a caption.

use heliodon_image::draw::{draw_text, fill_rect, text_width};
use heliodon_image::RgbImage;

/// Text scale for a frame `height` px high: one font pixel per 180 px of height (at least
/// 1), so the 8-px font is 1/22 of the height: 16 px on 360, 48 px on 1080.
pub fn label_scale(height: u32) -> u32 {
    (height / 180).max(1)
}

/// The size of [`burn_label`]'s box for `text` on a frame `height` px high, px (width,
/// height), before clipping: so a caller can see whether the label fits its frames.
pub fn label_size(height: u32, text: &str) -> (u32, u32) {
    let scale = label_scale(height);
    let pad = 3 * scale;
    (text_width(text, scale) + 2 * pad, 8 * scale + 2 * pad)
}

/// Draws `text` (printable ASCII and '°'; other characters leave blanks) white on a black
/// box in the bottom-left corner of a display-referred `image`; the box is
/// `text_width + 2 pad` × `8 scale + 2 pad` px with `pad = 3 scale`, clipped at the border.
/// An empty `text` draws nothing.
pub fn burn_label(image: &mut RgbImage, text: &str) {
    if text.is_empty() {
        return;
    }
    let scale = label_scale(image.height());
    let pad = 3 * scale;
    let (box_width, box_height) = label_size(image.height(), text);
    let top = i64::from(image.height()) - i64::from(box_height);
    fill_rect(
        image,
        0.0,
        top as f64,
        f64::from(box_width),
        f64::from(box_height),
        [0.0; 3],
    );
    draw_text(
        image,
        i64::from(pad),
        top + i64::from(pad),
        text,
        scale,
        [1.0; 3],
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn label_is_white_on_black_in_the_bottom_left() {
        let mut image = RgbImage::new(480, 360);
        for y in 0..360 {
            for x in 0..480 {
                image.set(x, y, [0.5; 3]);
            }
        }
        burn_label(&mut image, "06:44");
        // Scale 2 on 360 px: box 5 · 16 + 12 = 92 px wide, 16 + 12 = 28 px high.
        assert_eq!(label_scale(360), 2);
        assert_eq!(label_size(360, "06:44"), (92, 28));
        let white = image.pixels().filter(|p| *p == [1.0; 3]).count();
        let black = image.pixels().filter(|p| *p == [0.0; 3]).count();
        assert!(white > 100, "{white} white pixels");
        assert_eq!(white + black, 92 * 28);
        assert_eq!(image.get(0, 359), [0.0; 3]);
        assert_eq!(image.get(91, 332), [0.0; 3]);
        assert_eq!(image.get(92, 359), [0.5; 3]);
        assert_eq!(image.get(0, 331), [0.5; 3]);
        let mut untouched = image.clone();
        burn_label(&mut untouched, "");
        assert_eq!(untouched, image);
    }
}
