//! The joint-angle charts of the paper's Figs. 7–10: one leg's L{i}1–L{i}3
//! against the walking-sequence step, swings and pushes marked; and the
//! four legs in a 2×2 figure.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use super::chart::{
    Chart, DrawResult, JOINT_COLORS, LEG_COLORS, cartesian, err, leg_title, legend, range_of,
};
use super::series;
use crate::robot::LegId;
use crate::table::GaitTable;

/// The joint-angle chart of one leg (the paper's Figs. 7–10).
pub(super) struct JointChart<'a> {
    pub(super) table: &'a GaitTable,
    pub(super) leg: LegId,
    pub(super) title: String,
}

impl Chart for JointChart<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let series = series::joint_angles_deg(self.table, self.leg);
        let n = self.table.frames.len() as f64;
        let (lo, hi) = range_of(series.iter().flatten().map(|p| p.1), 0.12, 10.0);
        let mut chart = cartesian(
            area,
            &self.title,
            (-0.5, n - 0.5),
            (lo, hi),
            ("walking sequence step (frame)", "joint angle (deg)"),
        )?;
        // Phase marks: a band per swing (in the swinging leg's colour) and
        // per push, labelled along the top.
        let spans = series::phase_spans(self.table);
        chart
            .draw_series(spans.iter().filter(|s| s.kind != "sway").map(|s| {
                let color = match s.leg {
                    Some(l) => LEG_COLORS[l.index()].mix(0.13),
                    None => BLACK.mix(0.07),
                };
                Rectangle::new(
                    [(s.first as f64 - 0.5, lo), (s.last as f64 + 0.5, hi)],
                    color.filled(),
                )
            }))
            .map_err(err)?;
        chart
            .draw_series(spans.iter().filter(|s| s.kind != "sway").map(|s| {
                let label = match s.leg {
                    Some(l) => format!("Leg{}", l.number()),
                    None => "push".to_string(),
                };
                Text::new(
                    label,
                    (s.first as f64, hi - (hi - lo) * 0.02),
                    ("sans-serif", 13).into_font(),
                )
            }))
            .map_err(err)?;
        for (j, points) in series.iter().enumerate() {
            let color = JOINT_COLORS[j];
            chart
                .draw_series(LineSeries::new(
                    points.iter().copied(),
                    color.stroke_width(2),
                ))
                .map_err(err)?
                .label(self.leg.joint_name(j + 1))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(2))
                });
        }
        legend(&mut chart, SeriesLabelPosition::LowerRight, 15)?;
        Ok(())
    }
}

/// The four joint charts in a 2×2 figure, laid out as the legs stand
/// (front legs on top, left legs on the left).
pub(super) struct JointGrid<'a> {
    pub(super) table: &'a GaitTable,
}

impl Chart for JointGrid<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let (title, body) = area.split_vertically(40);
        title
            .titled(
                &format!(
                    "Gait '{}': joint angles over the walking sequence",
                    self.table.gait_name
                ),
                ("sans-serif", 22).into_font().style(FontStyle::Bold),
            )
            .map_err(err)?;
        let cells = body.split_evenly((2, 2));
        let order = [
            LegId::FrontLeft,
            LegId::FrontRight,
            LegId::BackLeft,
            LegId::BackRight,
        ];
        for (cell, leg) in cells.iter().zip(order) {
            JointChart {
                table: self.table,
                leg,
                title: format!("{leg} {}", leg_title(leg)),
            }
            .draw(cell)?;
        }
        Ok(())
    }
}
