//! The animated GIF of a cycle: the robot from above (legs, support
//! polygon, centre of mass) and from the side, one GIF frame per table
//! frame.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

use plotters::style::FontStyle;

use super::chart::{DrawResult, LEG_COLORS, equal_aspect, err, range_of};
use super::{PlotError, register_fonts};
use crate::io::write_atomic;
use crate::robot::Robot;
use crate::table::{GaitTable, TableFrame};

/// The animation is drawn at most 900 pixels wide, twice as wide as high,
/// to keep the GIF small.
pub fn animation_size((w, _): (u32, u32)) -> (u32, u32) {
    let w = w.min(900);
    (w, w / 2)
}

/// An animated GIF of the cycle, one GIF frame per table frame: the robot
/// from above (body frame: legs, support polygon, CoM projection) and from
/// the side.
///
/// Frames are drawn into RGB buffers and mapped onto a fixed palette (a
/// 6×6×6 colour cube and 40 greys) instead of a per-frame quantiser: fast,
/// deterministic, and plenty for line drawings.
pub fn gait_animation(
    robot: &Robot,
    table: &GaitTable,
    path: &Path,
    size: (u32, u32),
) -> Result<(), PlotError> {
    register_fonts();
    let draw_err = |message: String| PlotError::Draw {
        path: path.to_path_buf(),
        message,
    };
    let (w, h) = size;
    let (w16, h16) = (
        u16::try_from(w).map_err(|_| draw_err("width above 65535".into()))?,
        u16::try_from(h).map_err(|_| draw_err("height above 65535".into()))?,
    );
    let palette = gif_palette();
    let mut bytes = Vec::new();
    {
        let mut encoder = gif::Encoder::new(&mut bytes, w16, h16, &palette)
            .map_err(err)
            .map_err(draw_err)?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(err)
            .map_err(draw_err)?;
        let delay_cs = (table.frame_period_ms / 10.0).round().clamp(2.0, 65535.0) as u16;
        // Fixed axes for the whole cycle.
        let all = table
            .frames
            .iter()
            .flat_map(|f| f.skeleton_body_mm.iter().flatten().flatten());
        let xs: Vec<f64> = all.clone().map(|p| p.x).collect();
        let ys: Vec<f64> = all.clone().map(|p| p.y).collect();
        let zs: Vec<f64> = all.map(|p| p.z).collect();
        // The side view looks across the travel direction (across the
        // body's x axis when turning in place).
        let mut d = nalgebra::Vector3::new(table.direction_body.x, table.direction_body.y, 0.0);
        if d.norm() == 0.0 {
            d = nalgebra::Vector3::x();
        }
        let mut rgb = vec![255u8; (w as usize) * (h as usize) * 3];
        for f in &table.frames {
            {
                let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
                root.fill(&WHITE).map_err(|e| draw_err(e.to_string()))?;
                draw_animation_frame(robot, table, f, &root, (&xs, &ys, &zs), &d)
                    .map_err(draw_err)?;
                root.present().map_err(|e| draw_err(e.to_string()))?;
            }
            let frame = gif::Frame {
                width: w16,
                height: h16,
                delay: delay_cs,
                buffer: std::borrow::Cow::Owned(rgb.chunks_exact(3).map(palette_index).collect()),
                ..gif::Frame::default()
            };
            encoder.write_frame(&frame).map_err(err).map_err(draw_err)?;
        }
    }
    write_atomic(path, &bytes).map_err(|source| PlotError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// 216 colours of a 6×6×6 cube, then 40 greys: 256 RGB triples.
fn gif_palette() -> Vec<u8> {
    let mut p = Vec::with_capacity(256 * 3);
    for r in 0..6u8 {
        for g in 0..6u8 {
            for b in 0..6u8 {
                p.extend_from_slice(&[r * 51, g * 51, b * 51]);
            }
        }
    }
    for k in 0..40u32 {
        let v = (k * 255 / 39) as u8;
        p.extend_from_slice(&[v, v, v]);
    }
    p
}

/// The palette entry for one RGB pixel: a grey when the channels agree,
/// else the nearest cube colour.
fn palette_index(px: &[u8]) -> u8 {
    let (r, g, b) = (px[0], px[1], px[2]);
    if r.abs_diff(g) < 8 && g.abs_diff(b) < 8 && r.abs_diff(b) < 8 {
        let v = (u32::from(r) + u32::from(g) + u32::from(b)) / 3;
        return 216 + ((v * 39 + 127) / 255) as u8;
    }
    let q = |c: u8| (u32::from(c) + 25) / 51;
    (q(r) * 36 + q(g) * 6 + q(b)) as u8
}

fn draw_animation_frame<DB: DrawingBackend>(
    robot: &Robot,
    table: &GaitTable,
    f: &TableFrame,
    root: &DrawingArea<DB, Shift>,
    (xs, ys, zs): (&[f64], &[f64], &[f64]),
    d: &nalgebra::Vector3<f64>,
) -> DrawResult {
    let (title, body) = root.split_vertically(36);
    let leg = f.swing_leg.map(|l| format!(" of {l}")).unwrap_or_default();
    title
        .titled(
            &format!(
                "{}: frame {}/{}  {}{}  margin {:.1} mm",
                table.gait_name,
                f.index,
                table.frames.len(),
                f.phase.name(),
                leg,
                f.stability_margin_mm
            ),
            ("sans-serif", 20).into_font().style(FontStyle::Bold),
        )
        .map_err(err)?;
    let (top, side) = body.split_horizontally(body.dim_in_pixel().0 * 11 / 20);
    draw_from_above(robot, f, &top, (xs, ys))?;
    draw_from_the_side(robot, table, f, &side, zs, d)?;
    Ok(())
}

/// The robot from above (body frame): body, support polygon, legs, feet
/// (filled in stance), centre of mass; axes fixed by `xs`, `ys`.
fn draw_from_above<DB: DrawingBackend>(
    robot: &Robot,
    f: &TableFrame,
    top: &DrawingArea<DB, Shift>,
    (xs, ys): (&[f64], &[f64]),
) -> DrawResult {
    let (x, y) = equal_aspect(
        range_of(xs.iter().copied(), 0.06, 50.0),
        range_of(ys.iter().copied(), 0.06, 50.0),
        (
            top.dim_in_pixel().0.saturating_sub(70),
            top.dim_in_pixel().1.saturating_sub(60),
        ),
    );
    let mut chart = ChartBuilder::on(top)
        .caption("from above (body frame)", ("sans-serif", 15))
        .margin(8)
        .x_label_area_size(28)
        .y_label_area_size(44)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .label_style(("sans-serif", 11))
        .disable_mesh()
        .draw()
        .map_err(err)?;
    let b = &robot.body;
    let (hl, hw) = (b.length_mm / 2.0, b.width_mm / 2.0);
    chart
        .draw_series(std::iter::once(Polygon::new(
            vec![(-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw)],
            BLACK.mix(0.08).filled(),
        )))
        .map_err(err)?;
    let support: Vec<(f64, f64)> = {
        let pts: Vec<nalgebra::Point2<f64>> = (0..4)
            .filter(|&i| f.stance[i])
            .map(|i| f.feet_body_mm[i].xy())
            .collect();
        crate::gait::stability::support_polygon(&pts)
            .iter()
            .map(|p| (p.x, p.y))
            .collect()
    };
    if support.len() >= 3 {
        chart
            .draw_series(std::iter::once(Polygon::new(
                support.clone(),
                GREEN.mix(0.18).filled(),
            )))
            .map_err(err)?;
        let mut ring = support.clone();
        ring.push(support[0]);
        chart
            .draw_series(std::iter::once(PathElement::new(
                ring,
                GREEN.stroke_width(2),
            )))
            .map_err(err)?;
    }
    for (i, skeleton) in f.skeleton_body_mm.iter().enumerate() {
        let Some(s) = skeleton else { continue };
        let color = LEG_COLORS[i];
        chart
            .draw_series(std::iter::once(PathElement::new(
                s.iter().map(|p| (p.x, p.y)).collect::<Vec<_>>(),
                color.stroke_width(3),
            )))
            .map_err(err)?;
        let foot = (s[3].x, s[3].y);
        let style = if f.stance[i] {
            color.filled()
        } else {
            color.stroke_width(2)
        };
        chart
            .draw_series(std::iter::once(Circle::new(foot, 6, style)))
            .map_err(err)?;
    }
    let com = robot.body.com_body_mm;
    chart
        .draw_series(std::iter::once(Cross::new(
            (com.x, com.y),
            7,
            BLACK.stroke_width(2),
        )))
        .map_err(err)?;
    Ok(())
}

/// The robot from the side: along the walking direction `d` against
/// height, with the ground line; heights fixed by `zs`.
fn draw_from_the_side<DB: DrawingBackend>(
    robot: &Robot,
    table: &GaitTable,
    f: &TableFrame,
    side: &DrawingArea<DB, Shift>,
    zs: &[f64],
    d: &nalgebra::Vector3<f64>,
) -> DrawResult {
    let b = &robot.body;
    let hl = b.length_mm / 2.0;
    let along = |p: &nalgebra::Point3<f64>| p.coords.dot(d);
    let all_along: Vec<f64> = table
        .frames
        .iter()
        .flat_map(|fr| fr.skeleton_body_mm.iter().flatten().flatten().map(along))
        .collect();
    let (sx, sz) = equal_aspect(
        range_of(all_along.iter().copied(), 0.06, 50.0),
        range_of(zs.iter().copied().chain([0.0]), 0.15, 50.0),
        (
            side.dim_in_pixel().0.saturating_sub(70),
            side.dim_in_pixel().1.saturating_sub(60),
        ),
    );
    let mut chart = ChartBuilder::on(side)
        .caption(
            "from the side (along the walking direction)",
            ("sans-serif", 15),
        )
        .margin(8)
        .x_label_area_size(28)
        .y_label_area_size(44)
        .build_cartesian_2d(sx.0..sx.1, sz.0..sz.1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .label_style(("sans-serif", 11))
        .disable_mesh()
        .draw()
        .map_err(err)?;
    let ground = table.stance_height_mm;
    chart
        .draw_series(LineSeries::new(
            vec![(sx.0, ground), (sx.1, ground)],
            BLACK.mix(0.6),
        ))
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(-hl, 0.0), (hl, 0.0)],
            BLACK.stroke_width(5),
        )))
        .map_err(err)?;
    for (i, skeleton) in f.skeleton_body_mm.iter().enumerate() {
        let Some(s) = skeleton else { continue };
        chart
            .draw_series(std::iter::once(PathElement::new(
                s.iter().map(|p| (along(p), p.z)).collect::<Vec<_>>(),
                LEG_COLORS[i].stroke_width(3),
            )))
            .map_err(err)?;
    }
    Ok(())
}
