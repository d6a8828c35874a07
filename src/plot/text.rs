//! Text on bitmaps (the PNG charts and the GIF), each glyph where the
//! font's metrics put it. The only user of ab_glyph and plotters-backend.
//!
//! plotters 0.3.7 draws each glyph from the left edge of its ink, so a
//! glyph's left side bearing is lost ("15. 3 mm" for "15.3 mm"), and it
//! rasterizes every glyph of every string anew. [`TextBitMap`] is
//! plotters' bitmap backend with its own `draw_text`: the pen moves by the
//! glyph's advance and kerning (the same widths plotters' text-size
//! estimate uses, so anchors and layout boxes are unchanged), each glyph's
//! ink is placed by its bearing at a quarter of a pixel, and a glyph once
//! rasterized is kept for the next string (per thread, so the bytes do not
//! depend on the threads). The vertical placement is plotters' own.
//!
//! SVG is untouched: it keeps text as text.

use std::cell::RefCell;
use std::collections::HashMap;
use std::rc::Rc;
use std::sync::OnceLock;

use ab_glyph::{Font, FontRef, GlyphId, ScaleFont, point};
use plotters::prelude::BitMapBackend;
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
    FontFamily, FontStyle,
};

/// Pen positions are rounded to this fraction of a pixel.
const SUBPIXELS: f32 = 4.0;

/// The bundled fonts, parsed once: regular and bold.
fn bundled() -> Option<&'static (FontRef<'static>, FontRef<'static>)> {
    static FONTS: OnceLock<Option<(FontRef<'static>, FontRef<'static>)>> = OnceLock::new();
    FONTS
        .get_or_init(|| {
            let regular = FontRef::try_from_slice(super::REGULAR_TTF).ok()?;
            let bold = FontRef::try_from_slice(super::BOLD_TTF).ok()?;
            Some((regular, bold))
        })
        .as_ref()
}

/// One rasterized glyph: its ink's top-left corner relative to the pen
/// (whole pixels, y down from the line's top as plotters places it) and
/// its coverage, row by row.
struct Ink {
    left: i32,
    top: i32,
    width: usize,
    coverage: Vec<f32>,
}

/// A glyph of one font at one size and one quarter-pixel offset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct InkKey {
    bold: bool,
    glyph: GlyphId,
    size_bits: u32,
    quarter: u8,
}

thread_local! {
    static INKS: RefCell<HashMap<InkKey, Option<Rc<Ink>>>> = RefCell::new(HashMap::new());
}

/// The ink of `glyph` with its pen at `quarter` quarters of a pixel
/// (`None` for a glyph without outline, such as a space).
fn ink(font: &FontRef<'static>, key: InkKey, size: f32) -> Option<Rc<Ink>> {
    INKS.with(|inks| {
        inks.borrow_mut()
            .entry(key)
            .or_insert_with(|| {
                let at = point(f32::from(key.quarter) / SUBPIXELS, 0.0);
                let outlined = font.outline_glyph(key.glyph.with_scale_and_position(size, at))?;
                let bounds = outlined.px_bounds();
                let width = bounds.width() as usize;
                let height = bounds.height() as usize;
                let mut coverage = vec![0.0f32; width * height];
                outlined.draw(|x, y, c| {
                    if let Some(v) = coverage.get_mut(y as usize * width + x as usize) {
                        *v = c;
                    }
                });
                Some(Rc::new(Ink {
                    left: bounds.min.x as i32,
                    // plotters: the line's top is half the size above the
                    // baseline (truncated as plotters does).
                    top: (size / 2.0 + bounds.min.y) as i32,
                    width,
                    coverage,
                }))
            })
            .clone()
    })
}

/// plotters' bitmap backend, drawing text with [`ink`]s.
pub struct TextBitMap<'a>(BitMapBackend<'a>);

impl<'a> TextBitMap<'a> {
    /// A backend over an RGB buffer of `size` pixels.
    pub fn with_buffer(rgb: &'a mut [u8], size: (u32, u32)) -> TextBitMap<'a> {
        TextBitMap(BitMapBackend::with_buffer(rgb, size))
    }
}

type Failure<'a> = DrawingErrorKind<<BitMapBackend<'a> as DrawingBackend>::ErrorType>;

impl<'a> DrawingBackend for TextBitMap<'a> {
    type ErrorType = <BitMapBackend<'a> as DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), Failure<'a>> {
        self.0.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), Failure<'a>> {
        self.0.present()
    }

    fn draw_pixel(&mut self, point: BackendCoord, color: BackendColor) -> Result<(), Failure<'a>> {
        self.0.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), Failure<'a>> {
        self.0.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), Failure<'a>> {
        self.0.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), Failure<'a>> {
        self.0.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), Failure<'a>> {
        self.0.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), Failure<'a>> {
        self.0.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        (iw, ih): (u32, u32),
        src: &[u8],
    ) -> Result<(), Failure<'a>> {
        self.0.blit_bitmap(pos, (iw, ih), src)
    }

    /// plotters' own `draw_text` (anchor, rotation, clipping) with the
    /// glyphs placed by their metrics; text in a family other than the
    /// bundled sans-serif is left to plotters.
    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), Failure<'a>> {
        let fonts = match style.family() {
            FontFamily::SansSerif => bundled(),
            FontFamily::Name("sans-serif") => bundled(),
            _ => None,
        };
        let Some((regular, bold_font)) = fonts else {
            return self.0.draw_text(text, style, pos);
        };
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let bold = matches!(style.style(), FontStyle::Bold);
        let font = if bold { bold_font } else { regular };
        let ((min_x, min_y), (max_x, max_y)) = style
            .layout_box(text)
            .map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
        let (width, height) = (max_x - min_x, max_y - min_y);
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -width,
            HPos::Center => -width / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let transform = style.transform();
        let size = style.size() as f32;
        let scaled = font.as_scaled(size);
        let mut pen = 0.0f32;
        let mut previous = None;
        for c in text.chars() {
            let glyph = scaled.glyph_id(c);
            if let Some(p) = previous {
                pen += scaled.kern(p, glyph);
            }
            previous = Some(glyph);
            let quarters = (pen * SUBPIXELS).round();
            let whole = (quarters / SUBPIXELS).floor();
            let quarter = (quarters - whole * SUBPIXELS) as u8;
            let key = InkKey {
                bold,
                glyph,
                size_bits: size.to_bits(),
                quarter,
            };
            if let Some(ink) = ink(font, key, size) {
                for (k, &c) in ink.coverage.iter().enumerate() {
                    if c <= 0.0 {
                        continue;
                    }
                    let x = whole as i32 + ink.left + (k % ink.width) as i32;
                    let y = ink.top + (k / ink.width) as i32;
                    let (x, y) = transform.transform(x + dx - min_x, y + dy - min_y);
                    self.0
                        .draw_pixel((pos.0 + x, pos.1 + y), color.mix(f64::from(c)))?;
                }
            }
            pen += scaled.h_advance(glyph);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::prelude::*;

    /// The columns of `rgb` (w pixels wide) with any dark pixel.
    fn inked_columns(rgb: &[u8], w: usize) -> Vec<bool> {
        let mut cols = vec![false; w];
        for (k, px) in rgb.chunks_exact(3).enumerate() {
            if px[0] < 128 {
                cols[k % w] = true;
            }
        }
        cols
    }

    /// Gaps (runs of blank columns) between inked runs.
    fn gaps(cols: &[bool]) -> Vec<usize> {
        let first = cols.iter().position(|&c| c).unwrap_or(0);
        let last = cols.iter().rposition(|&c| c).unwrap_or(0);
        let mut out = Vec::new();
        let mut run = 0;
        for &c in &cols[first..=last] {
            if c {
                if run > 0 {
                    out.push(run);
                }
                run = 0;
            } else {
                run += 1;
            }
        }
        out
    }

    /// The test image's width, pixels.
    const W: usize = 320;

    fn draw(text: &str, plotters_own: bool) -> Vec<u8> {
        super::super::register_fonts();
        let (w, h) = (W as u32, 40u32);
        let mut rgb = vec![255u8; (w * h * 3) as usize];
        let font = ("sans-serif", 20).into_font().color(&BLACK);
        if plotters_own {
            let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
            root.draw_text(text, &font, (10, 10)).unwrap();
            root.present().unwrap();
        } else {
            let root = TextBitMap::with_buffer(&mut rgb, (w, h)).into_drawing_area();
            root.draw_text(text, &font, (10, 10)).unwrap();
            root.present().unwrap();
        }
        rgb
    }

    #[test]
    fn a_full_stop_sits_against_the_digit_before_it_not_the_one_after() {
        // "1.3": the dot's gap to the "1" and to the "3" are alike once
        // the side bearings are kept; plotters' own puts the gap after it.
        let ours = gaps(&inked_columns(&draw("1.3", false), W));
        assert_eq!(ours.len(), 2, "{ours:?}");
        assert!(ours[0].abs_diff(ours[1]) <= 1, "gaps {ours:?}");
        let theirs = gaps(&inked_columns(&draw("1.3", true), W));
        assert!(
            theirs[1] >= theirs[0] + 2,
            "plotters' gaps {theirs:?}: the defect this module mends is gone, drop the module"
        );
    }

    #[test]
    fn text_keeps_the_box_and_the_height_plotters_gives_it() {
        // The same rows are inked and the ink spans the width plotters
        // estimates, within a pixel at each end.
        let rows = |rgb: &[u8]| -> Vec<usize> {
            rgb.chunks_exact(3 * W)
                .enumerate()
                .filter(|(_, row)| row.chunks_exact(3).any(|px| px[0] < 128))
                .map(|(y, _)| y)
                .collect()
        };
        let text = "stability margin 15.3 mm";
        let (ours, theirs) = (draw(text, false), draw(text, true));
        let (ro, rt) = (rows(&ours), rows(&theirs));
        let (o, t) = ((ro[0], ro[ro.len() - 1]), (rt[0], rt[rt.len() - 1]));
        assert!(
            o.0.abs_diff(t.0) <= 1 && o.1.abs_diff(t.1) <= 1,
            "rows {o:?}, plotters' {t:?}"
        );
        let cols = inked_columns(&ours, W);
        let first = cols.iter().position(|&c| c).unwrap();
        let last = cols.iter().rposition(|&c| c).unwrap();
        let font = ("sans-serif", 20).into_font();
        let (est_w, _) = font.box_size(text).unwrap();
        assert!((10..=12).contains(&first), "starts at {first}");
        assert!(
            (last + 1).abs_diff(10 + est_w as usize) <= 2,
            "ends at {last}, estimate {est_w}"
        );
    }

    #[test]
    fn glyphs_from_the_cache_draw_the_same_as_the_first_time() {
        let first = draw("frame 100 of 315, t = 2.00 s", false);
        let again = draw("frame 100 of 315, t = 2.00 s", false);
        assert_eq!(first, again);
        assert!(first.iter().any(|&b| b < 128));
    }
}
