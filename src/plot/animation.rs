//! The animated GIF of a cycle: the robot from above (legs, support
//! polygon, centre of mass) and from the side, one GIF frame per table
//! frame, with axes in millimetres and a legend strip of its own.
//!
//! What does not move (axes, labels, the body, the ground, the legend) is
//! drawn once; each frame draws only the moving parts over a copy of it.
//! A GIF frame stores only the rectangle that changed since the frame
//! before, with the unchanged pixels in it transparent, and the frames are
//! drawn and compressed on every core: the bytes do not depend on how
//! many there are.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::chart::{
    Chart, Chart2d, DrawResult, LEG_COLORS, equal_aspect, err, failure_band, fitted_font, range_of,
    tick_label,
};
use super::{PlotError, PlotFormat, register_fonts};
use crate::robot::{LegId, Robot};
use crate::table::{GaitTable, TableFrame};

/// The animation is drawn at most 900 pixels wide, twice as wide as high,
/// to keep the GIF small.
pub fn animation_size((w, _): (u32, u32)) -> (u32, u32) {
    let w = w.clamp(320, 640);
    (w, w / 2)
}

/// Height of the title strip and of the legend strip, pixels.
const TITLE_PX: u32 = 30;
const LEGEND_PX: u32 = 24;
/// Panel captions, pixels.
const CAPTION_PX: u32 = 18;
/// The palette index left free for transparent pixels.
const TRANSPARENT: u8 = 255;

/// An animated GIF of the cycle, one GIF frame per table frame: the robot
/// from above (body frame: legs, support polygon, CoM projection) and from
/// the side.
///
/// Frames are drawn into RGB buffers and mapped onto a fixed palette (a
/// 6×6×6 colour cube and 39 greys) instead of a per-frame quantiser: fast,
/// deterministic, and plenty for line drawings.
///
/// A gait that fails its checks ([`crate::gait::check`]) has the red line
/// of the charts in place of its title.
pub fn gait_animation(
    robot: &Robot,
    table: &GaitTable,
    path: &Path,
    size: (u32, u32),
) -> Result<(), PlotError> {
    let failure = super::failure_line(&crate::gait::check(robot, table));
    marked_gait_animation(robot, table, failure.as_deref(), path, size)
}

/// [`gait_animation`] with the failure line already known (`None`: the
/// gait passes).
pub(super) fn marked_gait_animation(
    robot: &Robot,
    table: &GaitTable,
    failure: Option<&str>,
    path: &Path,
    size: (u32, u32),
) -> Result<(), PlotError> {
    register_fonts();
    let draw_err = |message: String| PlotError::Draw {
        path: path.to_path_buf(),
        message,
    };
    let bytes = encode_gif(robot, table, failure, size).map_err(draw_err)?;
    super::chart::write_plot(path, &bytes).map_err(|source| PlotError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// Frame `index` of the animation as a PNG still, `size` pixels.
pub fn animation_still(
    robot: &Robot,
    table: &GaitTable,
    index: usize,
    path: &Path,
    size: (u32, u32),
) -> Result<(), PlotError> {
    let f = table.frames.get(index).ok_or_else(|| PlotError::Draw {
        path: path.to_path_buf(),
        message: format!("no frame {index} in {} frames", table.frames.len()),
    })?;
    let failure = super::failure_line(&crate::gait::check(robot, table));
    let scene = Scene::new(robot, table, failure.as_deref(), size);
    super::chart::save_as(&Still { scene, f }, path, PlotFormat::Png, size)
}

/// One frame of the animation as a chart.
struct Still<'a> {
    scene: Scene<'a>,
    f: &'a TableFrame,
}

impl Chart for Still<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        self.scene.draw_static(area)?;
        self.scene.draw_moving(area, self.f)
    }
}

/// The whole GIF in memory.
fn encode_gif(
    robot: &Robot,
    table: &GaitTable,
    failure: Option<&str>,
    size: (u32, u32),
) -> Result<Vec<u8>, String> {
    let (w, h) = size;
    let w16 = u16::try_from(w).map_err(|_| "width above 65535".to_string())?;
    let h16 = u16::try_from(h).map_err(|_| "height above 65535".to_string())?;
    let scene = Scene::new(robot, table, failure, size);
    let background = scene.background()?;
    let regions = scene.moving_regions()?;
    let delay_cs = (table.frame_period_ms / 10.0).round().clamp(2.0, 65535.0) as u16;
    let n = table.frames.len();
    let threads = std::thread::available_parallelism()
        .map_or(1, |t| t.get())
        .clamp(1, 8)
        .min(n.max(1));
    let chunk = n.div_ceil(threads.max(1)).max(1);
    // Each worker draws its frames (and the one before its first, to know
    // what changed) and compresses them.
    let parts: Vec<Result<Vec<gif::Frame<'static>>, String>> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..n)
            .step_by(chunk)
            .map(|first| {
                let (scene, background, regions) = (&scene, &background, &regions);
                s.spawn(move || {
                    let last = (first + chunk).min(n);
                    // Two buffers, swapped after each frame: the frame
                    // before and the one being drawn.
                    let render = |rgb: &mut [u8], k: usize| -> Result<(), String> {
                        for r in regions {
                            for (from, to) in r.rows(w as usize) {
                                rgb[from..to].copy_from_slice(&background[from..to]);
                            }
                        }
                        scene.draw_frame(rgb, &scene.table.frames[k])
                    };
                    let (mut before, mut now) = (background.clone(), background.clone());
                    let mut have_before = first > 0;
                    if have_before {
                        render(&mut before, first - 1)?;
                    }
                    let mut frames = Vec::with_capacity(last - first);
                    for k in first..last {
                        render(&mut now, k)?;
                        let before_rgb = have_before.then_some(before.as_slice());
                        let mut frame = changed_part(before_rgb, &now, regions, (w16, h16));
                        frame.delay = delay_cs;
                        frame.make_lzw_pre_encoded();
                        frames.push(frame);
                        std::mem::swap(&mut before, &mut now);
                        have_before = true;
                    }
                    Ok(frames)
                })
            })
            .collect();
        workers
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err("a drawing thread failed".to_string()))
            })
            .collect()
    });
    let mut bytes = Vec::new();
    {
        let palette = gif_palette();
        let mut encoder = gif::Encoder::new(&mut bytes, w16, h16, &palette).map_err(err)?;
        encoder.set_repeat(gif::Repeat::Infinite).map_err(err)?;
        for part in parts {
            for frame in part? {
                encoder.write_lzw_pre_encoded_frame(&frame).map_err(err)?;
            }
        }
    }
    Ok(bytes)
}

/// A rectangle of the image (pixels, ends excluded) that frames draw
/// into; nothing outside the regions changes from frame to frame.
#[derive(Debug, Clone, Copy)]
struct Region {
    x: (usize, usize),
    y: (usize, usize),
}

impl Region {
    /// Byte ranges of the region's rows in an RGB image `w` pixels wide.
    fn rows(&self, w: usize) -> impl Iterator<Item = (usize, usize)> + '_ {
        (self.y.0..self.y.1).map(move |y| (3 * (y * w + self.x.0), 3 * (y * w + self.x.1)))
    }
}

/// The GIF frame that turns `before` into `now` (RGB, whole image, equal
/// outside `regions`): the bounding rectangle of the pixels that changed,
/// mapped onto the palette, unchanged ones transparent; the whole image
/// for the first frame.
fn changed_part(
    before: Option<&[u8]>,
    now: &[u8],
    regions: &[Region],
    (w, h): (u16, u16),
) -> gif::Frame<'static> {
    let (wu, hu) = (usize::from(w), usize::from(h));
    let Some(before) = before else {
        return gif::Frame {
            width: w,
            height: h,
            dispose: gif::DisposalMethod::Keep,
            buffer: std::borrow::Cow::Owned(now.chunks_exact(3).map(palette_index).collect()),
            ..gif::Frame::default()
        };
    };
    let row_bytes = 3 * wu;
    let (mut x0, mut y0, mut x1, mut y1) = (wu, hu, 0, 0);
    for r in regions {
        for (y, (from, to)) in (r.y.0..).zip(r.rows(wu)) {
            let (a, b) = (&before[from..to], &now[from..to]);
            let Some(first) = first_difference(a, b) else {
                continue;
            };
            let last = last_difference(a, b).unwrap_or(first);
            x0 = x0.min(r.x.0 + first / 3);
            x1 = x1.max(r.x.0 + last / 3 + 1);
            y0 = y0.min(y);
            y1 = y1.max(y + 1);
        }
    }
    if x1 <= x0 {
        // Nothing changed: one transparent pixel keeps the frame's delay.
        (x0, y0, x1, y1) = (0, 0, 1, 1);
    }
    let mut buffer = Vec::with_capacity((x1 - x0) * (y1 - y0));
    for y in y0..y1 {
        let (from, to) = (y * row_bytes + 3 * x0, y * row_bytes + 3 * x1);
        let (a, b) = (&before[from..to], &now[from..to]);
        // Eight pixels at a time where nothing changed (most of the
        // rectangle), pixel by pixel where something did.
        let (a8, b8) = (a.chunks_exact(24), b.chunks_exact(24));
        let (a_rest, b_rest) = (a8.remainder(), b8.remainder());
        for (p8, q8) in a8.zip(b8) {
            if same::<24>(p8, q8) {
                buffer.extend_from_slice(&[TRANSPARENT; 8]);
            } else {
                buffer.extend(
                    p8.chunks_exact(3)
                        .zip(q8.chunks_exact(3))
                        .map(|(p, q)| changed_index(p, q)),
                );
            }
        }
        buffer.extend(
            a_rest
                .chunks_exact(3)
                .zip(b_rest.chunks_exact(3))
                .map(|(p, q)| changed_index(p, q)),
        );
    }
    // The rectangle lies inside a w×h image, so its sides fit in u16.
    let side = |v: usize| u16::try_from(v).unwrap_or(u16::MAX);
    gif::Frame {
        left: side(x0),
        top: side(y0),
        width: side(x1 - x0),
        height: side(y1 - y0),
        dispose: gif::DisposalMethod::Keep,
        transparent: Some(TRANSPARENT),
        buffer: std::borrow::Cow::Owned(buffer),
        ..gif::Frame::default()
    }
}

/// The palette entry of pixel `q` in a frame whose pixel was `p` before:
/// transparent when it did not change.
fn changed_index(p: &[u8], q: &[u8]) -> u8 {
    if same::<3>(p, q) {
        TRANSPARENT
    } else {
        palette_index(q)
    }
}

/// `a == b` for slices `N` bytes long, compared as arrays: comparing
/// short slices calls `memcmp` each time, arrays of a known length are
/// compared in registers.
fn same<const N: usize>(a: &[u8], b: &[u8]) -> bool {
    match (<&[u8; N]>::try_from(a), <&[u8; N]>::try_from(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

/// Where `a` and `b` (equally long) first differ, if they do; 16 bytes at
/// a time.
fn first_difference(a: &[u8], b: &[u8]) -> Option<usize> {
    let skipped = a
        .chunks_exact(16)
        .zip(b.chunks_exact(16))
        .take_while(|(p, q)| same::<16>(p, q))
        .count()
        * 16;
    a[skipped..]
        .iter()
        .zip(&b[skipped..])
        .position(|(p, q)| p != q)
        .map(|k| skipped + k)
}

/// Where `a` and `b` (equally long) last differ, if they do; 16 bytes at
/// a time from the end.
fn last_difference(a: &[u8], b: &[u8]) -> Option<usize> {
    let skipped = a
        .rchunks_exact(16)
        .zip(b.rchunks_exact(16))
        .take_while(|(p, q)| same::<16>(p, q))
        .count()
        * 16;
    let end = a.len() - skipped;
    a[..end].iter().zip(&b[..end]).rposition(|(p, q)| p != q)
}

/// 216 colours of a 6×6×6 cube, then 39 greys, then the transparent
/// entry: 256 RGB triples.
fn gif_palette() -> Vec<u8> {
    let mut p = Vec::with_capacity(256 * 3);
    for r in 0..6u8 {
        for g in 0..6u8 {
            for b in 0..6u8 {
                p.extend_from_slice(&[r * 51, g * 51, b * 51]);
            }
        }
    }
    for k in 0..39u32 {
        let v = (k * 255 / 38) as u8;
        p.extend_from_slice(&[v, v, v]);
    }
    p.extend_from_slice(&[255, 255, 255]);
    p
}

/// The palette entry for one RGB pixel: a grey when the channels agree,
/// else the nearest cube colour.
fn palette_index(px: &[u8]) -> u8 {
    let (r, g, b) = (px[0], px[1], px[2]);
    if r.abs_diff(g) < 8 && g.abs_diff(b) < 8 && r.abs_diff(b) < 8 {
        let v = (u32::from(r) + u32::from(g) + u32::from(b)) / 3;
        return 216 + ((v * 38 + 127) / 255) as u8;
    }
    let q = |c: u8| (u32::from(c) + 25) / 51;
    (q(r) * 36 + q(g) * 6 + q(b)) as u8
}

/// The fixed layout of the animation: the two views' axes for the whole
/// cycle, and where everything goes.
struct Scene<'a> {
    robot: &'a Robot,
    table: &'a GaitTable,
    /// The failure line of a gait that fails its checks, drawn in place
    /// of the title on red.
    failure: Option<&'a str>,
    size: (u32, u32),
    /// Top view ranges (body frame x forward, y left), mm.
    top: ((f64, f64), (f64, f64)),
    /// Side view ranges (along the walking direction, height), mm.
    side: ((f64, f64), (f64, f64)),
    /// The walking direction in the body frame (unit, horizontal).
    along: nalgebra::Vector3<f64>,
}

/// The room under the ground of the side view for the frame's three
/// lines of text, pixels.
const TEXT_ROOM_PX: u32 = 68;
/// The label areas of both views, pixels.
const X_LABEL_PX: u32 = 34;
const Y_LABEL_PX: u32 = 50;

impl<'a> Scene<'a> {
    fn new(
        robot: &'a Robot,
        table: &'a GaitTable,
        failure: Option<&'a str>,
        size: (u32, u32),
    ) -> Scene<'a> {
        // The side view looks across the travel direction (across the
        // body's x axis when turning in place).
        let mut along = nalgebra::Vector3::new(table.direction_body.x, table.direction_body.y, 0.0);
        if along.norm() == 0.0 {
            along = nalgebra::Vector3::x();
        }
        let along = along.normalize();
        let points = || {
            table
                .frames
                .iter()
                .flat_map(|f| f.skeleton_body_mm.iter().flatten().flatten())
        };
        let (hl, hw) = (robot.body.length_mm / 2.0, robot.body.width_mm / 2.0);
        let (top_px, side_px) = Self::plot_px(size);
        let top = equal_aspect(
            range_of(points().map(|p| p.x).chain([-hl, hl]), 0.05, 50.0),
            range_of(points().map(|p| p.y).chain([-hw, hw]), 0.05, 50.0),
            top_px,
        );
        let side_x = range_of(
            points().map(|p| p.coords.dot(&along)).chain([-hl, hl]),
            0.05,
            50.0,
        );
        // Heights from the ground (the stance height, below the body) up,
        // with `room_mm` under the ground kept free for the frame's text.
        let side_z = |room_mm: f64| {
            range_of(
                points()
                    .map(|p| p.z)
                    .chain([0.0, table.stance_height_mm - room_mm]),
                0.12,
                50.0,
            )
        };
        let mut side = equal_aspect(side_x, side_z(0.0), side_px);
        // The room grows the scale only when the heights set it: a few
        // passes settle it.
        for _ in 0..4 {
            let mm_per_px = (side.1.1 - side.1.0) / f64::from(side_px.1.max(1));
            let free_px = (table.stance_height_mm - side.1.0) / mm_per_px;
            if free_px >= f64::from(TEXT_ROOM_PX) {
                break;
            }
            side = equal_aspect(
                side_x,
                side_z(f64::from(TEXT_ROOM_PX + 4) * mm_per_px),
                side_px,
            );
        }
        Scene {
            robot,
            table,
            failure,
            size,
            top,
            side,
            along,
        }
    }

    /// The plotting areas (inside the axes) of the two views, pixels.
    fn plot_px((w, h): (u32, u32)) -> ((u32, u32), (u32, u32)) {
        let body_h = h.saturating_sub(TITLE_PX + LEGEND_PX + CAPTION_PX);
        let top_w = w * 11 / 20;
        let inner = |w: u32| {
            (
                w.saturating_sub(Y_LABEL_PX + 16),
                body_h.saturating_sub(X_LABEL_PX + 8),
            )
        };
        (inner(top_w), inner(w - top_w))
    }

    /// The areas: title strip, top view, side view (each with its caption
    /// strip), legend strip.
    #[allow(clippy::type_complexity)]
    fn areas<DB: DrawingBackend>(
        root: &DrawingArea<DB, Shift>,
    ) -> (
        DrawingArea<DB, Shift>,
        (DrawingArea<DB, Shift>, DrawingArea<DB, Shift>),
        (DrawingArea<DB, Shift>, DrawingArea<DB, Shift>),
        DrawingArea<DB, Shift>,
    ) {
        let (w, h) = root.dim_in_pixel();
        let (title, rest) = root.split_vertically(TITLE_PX);
        let (body, legend) = rest.split_vertically(h.saturating_sub(TITLE_PX + LEGEND_PX));
        let (top, side) = body.split_horizontally(w * 11 / 20);
        let (top_caption, top) = top.split_vertically(CAPTION_PX);
        let (side_caption, side) = side.split_vertically(CAPTION_PX);
        (title, (top_caption, top), (side_caption, side), legend)
    }

    /// A chart over `area` with `ranges`, laid out the same in the
    /// background and in every frame.
    fn chart<'b, DB: DrawingBackend>(
        area: &'b DrawingArea<DB, Shift>,
        (x, y): ((f64, f64), (f64, f64)),
    ) -> Result<Chart2d<'b, DB>, String> {
        ChartBuilder::on(area)
            .margin_left(4)
            .margin_right(12)
            .margin_bottom(4)
            .margin_top(4)
            .x_label_area_size(X_LABEL_PX)
            .y_label_area_size(Y_LABEL_PX)
            .build_cartesian_2d(x.0..x.1, y.0..y.1)
            .map_err(err)
    }

    /// Where the moving parts are drawn: the plotting areas of both views
    /// (every moving element is drawn on them, inside the ranges fixed for
    /// the whole cycle), each grown by a few pixels for line widths and
    /// markers, within the image.
    fn moving_regions(&self) -> Result<Vec<Region>, String> {
        const GROW_PX: i32 = 12;
        let (w, h) = self.size;
        let mut scratch = vec![255u8; (w as usize) * (h as usize) * 3];
        let root =
            super::text::TextBitMap::with_buffer(&mut scratch, self.size).into_drawing_area();
        let (_, (_, top), (_, side), _) = Self::areas(&root);
        let mut regions = Vec::new();
        for (area, ranges) in [(&top, self.top), (&side, self.side)] {
            let chart = Self::chart(area, ranges)?;
            let (xs, ys) = chart.plotting_area().get_pixel_range();
            let clamp = |v: i32, hi: u32| v.clamp(0, hi as i32) as usize;
            regions.push(Region {
                x: (clamp(xs.start - GROW_PX, w), clamp(xs.end + GROW_PX, w)),
                y: (clamp(ys.start - GROW_PX, h), clamp(ys.end + GROW_PX, h)),
            });
        }
        Ok(regions)
    }

    /// Everything that does not move, as an RGB buffer.
    fn background(&self) -> Result<Vec<u8>, String> {
        let (w, h) = self.size;
        let mut rgb = vec![255u8; (w as usize) * (h as usize) * 3];
        let root = super::text::TextBitMap::with_buffer(&mut rgb, self.size).into_drawing_area();
        self.draw_static(&root)?;
        root.present().map_err(err)?;
        drop(root);
        Ok(rgb)
    }

    /// Everything that does not move.
    fn draw_static<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        {
            let (title, (top_caption, top), (side_caption, side), legend) = Self::areas(root);
            let t = self.table;
            let text = format!(
                "Gait '{}': one cycle, {} frames of {} ms ({:.1} s)",
                t.gait_name,
                t.frames.len(),
                t.frame_period_ms,
                t.cycle_time_ms / 1000.0
            );
            if let Some(failure) = self.failure {
                failure_band(&title, failure)?;
            } else {
                let font = fitted_font(&title, &text, 18, true);
                title.titled(&text, font).map_err(err)?;
            }
            for (area, text) in [
                (&top_caption, "from above (body frame)"),
                (
                    &side_caption,
                    "from the side (across the walking direction)",
                ),
            ] {
                let font = fitted_font(area, text, 14, false);
                area.titled(text, font).map_err(err)?;
            }
            let mut chart = Self::chart(&top, self.top)?;
            Self::mesh(&mut chart, ("x forward (mm)", "y left (mm)"))?;
            let b = &self.robot.body;
            let (hl, hw) = (b.length_mm / 2.0, b.width_mm / 2.0);
            chart
                .draw_series(std::iter::once(Polygon::new(
                    vec![(-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw)],
                    BLACK.mix(0.10).filled(),
                )))
                .map_err(err)?;
            let mut chart = Self::chart(&side, self.side)?;
            Self::mesh(
                &mut chart,
                ("along the walking direction (mm)", "z up (mm)"),
            )?;
            let ground = self.table.stance_height_mm;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(self.side.0.0, ground), (self.side.0.1, ground)],
                    BLACK.mix(0.6).stroke_width(1),
                )))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    "ground",
                    (
                        self.side.0.0 + 0.02 * (self.side.0.1 - self.side.0.0),
                        ground - 0.02 * (self.side.1.1 - self.side.1.0),
                    ),
                    ("sans-serif", 11).into_font().color(&BLACK.mix(0.7)),
                )))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(-hl, 0.0), (hl, 0.0)],
                    BLACK.mix(0.5).stroke_width(5),
                )))
                .map_err(err)?;
            draw_legend(&legend)?;
        }
        Ok(())
    }

    fn mesh<DB: DrawingBackend>(chart: &mut Chart2d<'_, DB>, (x, y): (&str, &str)) -> DrawResult {
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(x)
            .y_desc(y)
            .x_labels(6)
            .y_labels(5)
            .axis_desc_style(("sans-serif", 12))
            .x_label_formatter(&tick_label)
            .y_label_formatter(&tick_label)
            .label_style(("sans-serif", 11))
            .draw()
            .map_err(err)
    }

    /// The moving parts of frame `f`, drawn over `rgb` (the background).
    fn draw_frame(&self, rgb: &mut [u8], f: &TableFrame) -> DrawResult {
        let root = super::text::TextBitMap::with_buffer(rgb, self.size).into_drawing_area();
        self.draw_moving(&root, f)?;
        root.present().map_err(err)
    }

    /// The moving parts of frame `f`.
    fn draw_moving<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        f: &TableFrame,
    ) -> DrawResult {
        let (_, (_, top), (_, side), _) = Self::areas(root);
        self.draw_from_above(&top, f)?;
        self.draw_from_the_side(&side, f)
    }

    /// The robot from above (body frame): support polygon, legs (coxa and
    /// femur thick, tibia thin, knee as a ring, so a leg whose projection
    /// folds back on itself still reads), feet (filled in stance), centre
    /// of mass.
    fn draw_from_above<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        f: &TableFrame,
    ) -> DrawResult {
        let mut chart = Self::chart(area, self.top)?;
        let pts: Vec<nalgebra::Point2<f64>> = (0..4)
            .filter(|&i| f.stance[i])
            .map(|i| f.feet_body_mm[i].xy())
            .collect();
        let support: Vec<(f64, f64)> = crate::gait::stability::support_polygon(&pts)
            .iter()
            .map(|p| (p.x, p.y))
            .collect();
        if support.len() >= 3 {
            chart
                .draw_series(std::iter::once(Polygon::new(
                    support.clone(),
                    SUPPORT.mix(0.18).filled(),
                )))
                .map_err(err)?;
            let mut ring = support.clone();
            ring.push(support[0]);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    ring,
                    SUPPORT.stroke_width(2),
                )))
                .map_err(err)?;
        }
        for (i, skeleton) in f.skeleton_body_mm.iter().enumerate() {
            let Some(s) = skeleton else { continue };
            draw_leg(&mut chart, s.map(|p| (p.x, p.y)), i, f.stance[i], (3, 2))?;
        }
        let com = self.robot.body.com_body_mm;
        chart
            .draw_series(std::iter::once(Cross::new(
                (com.x, com.y),
                7,
                BLACK.stroke_width(2),
            )))
            .map_err(err)?;
        Ok(())
    }

    /// The robot from the side: along the walking direction against
    /// height.
    fn draw_from_the_side<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        f: &TableFrame,
    ) -> DrawResult {
        let mut chart = Self::chart(area, self.side)?;
        // What this frame is, under the ground: there the moving text
        // widens the rectangle each GIF frame stores the least (the legs
        // of the view from above reach as low).
        let leg = f.swing_leg.map(|l| format!(" of {l}")).unwrap_or_default();
        let lines = [
            format!(
                "frame {} of {}, t = {:.2} s",
                f.index,
                self.table.frames.len(),
                f.time_ms / 1000.0
            ),
            format!("{}{}", f.phase.name(), leg),
            format!("stability margin {:.1} mm", f.stability_margin_mm),
        ];
        let ground = (self.side.0.0, self.table.stance_height_mm);
        for (k, line) in lines.into_iter().enumerate() {
            chart
                .plotting_area()
                .draw(
                    &(EmptyElement::at(ground)
                        + Text::new(
                            line,
                            (6, 20 + 15 * k as i32),
                            ("sans-serif", 13).into_font(),
                        )),
                )
                .map_err(err)?;
        }
        let along = |p: &nalgebra::Point3<f64>| p.coords.dot(&self.along);
        // Far legs first, so the near ones are drawn over them.
        let across = nalgebra::Vector3::z().cross(&self.along);
        let mut order: Vec<usize> = (0..4).collect();
        order.sort_by(|&a, &b| {
            let depth = |i: usize| f.skeleton_body_mm[i].map_or(0.0, |s| s[0].coords.dot(&across));
            depth(b).total_cmp(&depth(a)).then(a.cmp(&b))
        });
        for i in order {
            let Some(s) = &f.skeleton_body_mm[i] else {
                continue;
            };
            draw_leg(
                &mut chart,
                s.map(|p| (along(&p), p.z)),
                i,
                f.stance[i],
                (2, 1),
            )?;
        }
        Ok(())
    }
}

/// The support polygon's colour.
const SUPPORT: RGBColor = RGBColor(230, 150, 0);

/// One leg from hip to foot (projected points), in its colour.
fn draw_leg<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    s: [(f64, f64); 4],
    leg: usize,
    stance: bool,
    (thick, thin): (u32, u32),
) -> DrawResult {
    let color = LEG_COLORS[leg];
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![s[0], s[1], s[2]],
            color.stroke_width(thick),
        )))
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![s[2], s[3]],
            color.stroke_width(thin),
        )))
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(Circle::new(s[2], 3, WHITE.filled())))
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(Circle::new(s[2], 3, color.stroke_width(1))))
        .map_err(err)?;
    let style = if stance {
        color.filled()
    } else {
        WHITE.filled()
    };
    chart
        .draw_series(std::iter::once(Circle::new(s[3], 5, style)))
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(Circle::new(s[3], 5, color.stroke_width(2))))
        .map_err(err)?;
    Ok(())
}

/// The legend strip: the legs' colours, stance and swing feet, knee,
/// support polygon, centre of mass.
fn draw_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>) -> DrawResult {
    let (w, h) = area.dim_in_pixel();
    let y = (h / 2) as i32;
    let font = ("sans-serif", 12).into_font();
    let mut items: Vec<(String, u32)> = LegId::ALL.iter().map(|l| (l.to_string(), 0)).collect();
    items.push(("stance foot".into(), 1));
    items.push(("swing foot".into(), 2));
    items.push(("knee".into(), 3));
    items.push(("support polygon".into(), 4));
    items.push(("centre of mass".into(), 5));
    let widths: Vec<u32> = items
        .iter()
        .map(|(t, _)| {
            area.estimate_text_size(t, &font.clone().into())
                .map_or(60, |s| s.0)
                + 30
        })
        .collect();
    let total: u32 = widths.iter().sum();
    let room = w.saturating_sub(16);
    let scale = if total > room {
        f64::from(room) / f64::from(total)
    } else {
        1.0
    };
    let font = ("sans-serif", (12.0 * scale).floor().max(7.0) as u32).into_font();
    let drawn = (f64::from(total) * scale) as u32;
    let mut x = (w.saturating_sub(drawn) / 2) as i32;
    for (k, ((text, kind), width)) in items.iter().zip(&widths).enumerate() {
        let mark = (x + 10, y);
        match kind {
            0 => area
                .draw(&PathElement::new(
                    vec![(x, y), (x + 20, y)],
                    LEG_COLORS[k].stroke_width(4),
                ))
                .map_err(err)?,
            1 => area
                .draw(&Circle::new(mark, 5, BLACK.mix(0.7).filled()))
                .map_err(err)?,
            2 | 3 => area
                .draw(&Circle::new(
                    mark,
                    if *kind == 2 { 5 } else { 3 },
                    BLACK.mix(0.7).stroke_width(2),
                ))
                .map_err(err)?,
            4 => area
                .draw(&Rectangle::new(
                    [(x + 2, y - 6), (x + 18, y + 6)],
                    SUPPORT.mix(0.35).filled(),
                ))
                .map_err(err)?,
            _ => area
                .draw(&Cross::new(mark, 5, BLACK.stroke_width(2)))
                .map_err(err)?,
        }
        area.draw(&Text::new(text.clone(), (x + 24, y - 6), font.clone()))
            .map_err(err)?;
        x += (f64::from(*width) * scale) as i32;
    }
    Ok(())
}
