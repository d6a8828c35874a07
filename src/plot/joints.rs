//! The joint-angle charts of the paper's Figs. 7–10: one leg's L{i}1–L{i}3
//! against the walking-sequence step, every phase marked (swings in the
//! swinging leg's colour, pushes and sways in greys, each labelled where
//! it is wide enough); and the four legs in a 2×2 figure in the paper's
//! order, on one angle scale.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::chart::{
    Chart, Chart2d, DrawResult, JOINT_COLORS, Key, LEG_COLORS, Swatch, cartesian, err, fitted_font,
    leg_title, legend_below, range_of,
};
use super::series::{self, PhaseSpan};
use crate::robot::LegId;
use crate::table::GaitTable;

/// The paper's figure number of each leg's chart.
fn figure(leg: LegId) -> u32 {
    6 + leg.number() as u32
}

/// The joint-angle chart of one leg (the paper's Figs. 7–10).
pub(super) struct JointChart<'a> {
    pub(super) table: &'a GaitTable,
    pub(super) leg: LegId,
    pub(super) title: String,
}

impl Chart for JointChart<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let mut keys = joint_keys(|j| self.leg.joint_name(j + 1).to_string());
        keys.extend(phase_keys(self.table));
        let area = legend_below(area, &keys, 13)?;
        let range = angle_range(self.table, &[self.leg]);
        draw_joint_panel(&area, self.table, self.leg, &self.title, range)
    }
}

/// The joint angles of `leg` on `area` with its phase bands.
fn draw_joint_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    table: &GaitTable,
    leg: LegId,
    title: &str,
    (lo, hi): (f64, f64),
) -> DrawResult {
    let series = series::joint_angles_deg(table, leg);
    let n = table.frames.len() as f64;
    // A row above the data for the phase labels.
    let hi = hi + 0.10 * (hi - lo);
    let mut chart = cartesian(
        area,
        title,
        (-0.5, n - 0.5),
        (lo, hi),
        ("walking sequence step (frame)", "joint angle (deg)"),
    )?;
    draw_phase_bands(&mut chart, table, (lo, hi))?;
    for (j, points) in series.iter().enumerate() {
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                JOINT_COLORS[j].stroke_width(2),
            ))
            .map_err(err)?;
    }
    Ok(())
}

/// The angle range (deg) that holds every joint of `legs`.
fn angle_range(table: &GaitTable, legs: &[LegId]) -> (f64, f64) {
    range_of(
        legs.iter()
            .flat_map(|&l| series::joint_angles_deg(table, l))
            .flatten()
            .map(|p| p.1),
        0.12,
        10.0,
    )
}

/// The three joints' legend entries, named by `name(j)`.
fn joint_keys(name: impl Fn(usize) -> String) -> Vec<Key> {
    ["coxa", "femur", "tibia"]
        .iter()
        .enumerate()
        .map(|(j, part)| {
            Key::new(
                format!("{} ({part})", name(j)),
                Swatch::Line(JOINT_COLORS[j], 2),
            )
        })
        .collect()
}

/// The band colour of a phase span.
fn band_color(s: &PhaseSpan) -> RGBAColor {
    match (s.kind, s.leg) {
        ("swing", Some(l)) => LEG_COLORS[l.index()].mix(0.13),
        ("push", _) => BLACK.mix(0.09),
        _ => RGBColor(120, 160, 200).mix(0.07),
    }
}

/// The legend entries of the phases this table has.
fn phase_keys(table: &GaitTable) -> Vec<Key> {
    let spans = series::phase_spans(table);
    let mut keys: Vec<Key> = Vec::new();
    for &leg in &table.swing_order {
        if let Some(s) = spans.iter().find(|s| s.leg == Some(leg)) {
            keys.push(Key::new(
                format!("swing of {leg}"),
                Swatch::Area(band_color(s)),
            ));
        }
    }
    for kind in ["push", "sway"] {
        if let Some(s) = spans.iter().find(|s| s.kind == kind) {
            keys.push(Key::new(kind, Swatch::Area(band_color(s))));
        }
    }
    keys
}

/// A band per phase span, labelled along the top where the label fits.
fn draw_phase_bands<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    table: &GaitTable,
    (lo, hi): (f64, f64),
) -> DrawResult {
    let spans = series::phase_spans(table);
    chart
        .draw_series(spans.iter().map(|s| {
            Rectangle::new(
                [(s.first as f64 - 0.5, lo), (s.last as f64 + 0.5, hi)],
                band_color(s).filled(),
            )
        }))
        .map_err(err)?;
    let font: TextStyle = ("sans-serif", 12).into_font().into();
    for s in &spans {
        let label = match s.leg {
            Some(l) => format!("Leg{}", l.number()),
            None => s.kind.to_string(),
        };
        let (x0, _) = chart.backend_coord(&(s.first as f64 - 0.5, hi));
        let (x1, _) = chart.backend_coord(&(s.last as f64 + 0.5, hi));
        let width = chart
            .plotting_area()
            .estimate_text_size(&label, &font)
            .map_or(u32::MAX, |t| t.0);
        if (x1 - x0) as i64 >= i64::from(width) + 4 {
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((s.first as f64 - 0.5, hi))
                        + Text::new(label, (2, 3), font.clone()),
                ))
                .map_err(err)?;
        }
    }
    Ok(())
}

/// The four joint charts in a 2×2 figure in the paper's order (Figs. 7–10:
/// front right, front left, back left, back right), all on one angle
/// scale, with one legend below.
pub(super) struct JointGrid<'a> {
    pub(super) table: &'a GaitTable,
}

/// The legs in the order of the paper's Figs. 7–10.
const PAPER_ORDER: [LegId; 4] = [
    LegId::FrontRight,
    LegId::FrontLeft,
    LegId::BackLeft,
    LegId::BackRight,
];

impl Chart for JointGrid<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let (title, body) = area.split_vertically(36);
        let text = format!(
            "Gait '{}': joint angles over the walking sequence (Figs. 7-10)",
            self.table.gait_name
        );
        title
            .titled(&text, fitted_font(&title, &text, 22, true))
            .map_err(err)?;
        let mut keys = joint_keys(|j| format!("L{}{}", "i", j + 1));
        keys.extend(phase_keys(self.table));
        let body = legend_below(&body, &keys, 13)?;
        let range = angle_range(self.table, &PAPER_ORDER);
        for (cell, leg) in body.split_evenly((2, 2)).iter().zip(PAPER_ORDER) {
            let title = format!(
                "Fig. {}: {leg} {} (L{n}1-L{n}3)",
                figure(leg),
                leg_title(leg),
                n = leg.number()
            );
            draw_joint_panel(cell, self.table, leg, &title, range)?;
        }
        Ok(())
    }
}
