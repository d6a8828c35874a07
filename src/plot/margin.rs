//! The static stability margin per frame against the required minimum:
//! the whole cycle above, and below it the same curve near the minimum,
//! where a reader can see by how much each swing clears the limit; each
//! swing shaded in the swinging leg's colour.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::chart::{
    Chart, DrawResult, Key, LEG_COLORS, Swatch, cartesian, err, legend_below, range_of,
};
use super::series;
use crate::table::GaitTable;

/// Stability margin per frame with the required minimum.
pub(super) struct MarginChart<'a> {
    pub(super) table: &'a GaitTable,
}

const MARGIN: RGBColor = RGBColor(31, 80, 200);
const REQUIRED: RGBColor = RGBColor(210, 30, 30);

impl Chart for MarginChart<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let t = self.table;
        let points = series::margin_mm(t);
        let required = t.required_margin_mm;
        let n = t.frames.len() as f64;
        let (min_at, min) = points
            .iter()
            .copied()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0.0, 0.0));
        let mut keys = vec![
            Key::new("stability margin", Swatch::Line(MARGIN, 2)),
            Key::new(
                format!("required minimum {required:.1} mm"),
                Swatch::Dashed(REQUIRED, 2),
            ),
        ];
        for &leg in &t.swing_order {
            keys.push(Key::new(
                format!("swing of {leg}"),
                Swatch::Area(LEG_COLORS[leg.index()].mix(0.15)),
            ));
        }
        let area = legend_below(area, &keys, 13)?;
        let (whole, near) = area.split_vertically(area.dim_in_pixel().1 * 11 / 20);
        let full = range_of(
            points.iter().map(|p| p.1).chain([0.0, required]),
            0.06,
            10.0,
        );
        let zoom = (min.min(required) - 4.0, min.min(required) + 12.0);
        for (panel, title, (lo, hi)) in [
            (
                &whole,
                format!("Gait '{}': static stability margin per frame", t.gait_name),
                full,
            ),
            (
                &near,
                format!(
                    "near the minimum: {min:.1} mm at frame {min_at:.0} ({:+.1} mm over the required)",
                    min - required
                ),
                zoom,
            ),
        ] {
            let mut chart = cartesian(
                panel,
                &title,
                (-0.5, n - 0.5),
                (lo, hi),
                ("walking sequence step (frame)", "margin (mm)"),
            )?;
            chart
                .draw_series(series::phase_spans(t).iter().filter_map(|s| {
                    let leg = s.leg?;
                    Some(Rectangle::new(
                        [(s.first as f64 - 0.5, lo), (s.last as f64 + 0.5, hi)],
                        LEG_COLORS[leg.index()].mix(0.15).filled(),
                    ))
                }))
                .map_err(err)?;
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(-0.5, required), (n - 0.5, required)],
                    8,
                    5,
                    REQUIRED.stroke_width(2),
                ))
                .map_err(err)?;
            if lo < 0.0 {
                chart
                    .draw_series(LineSeries::new(
                        vec![(-0.5, 0.0), (n - 0.5, 0.0)],
                        BLACK.mix(0.6),
                    ))
                    .map_err(err)?;
            }
            // The curve in runs inside the panel's range: near the minimum,
            // what lies above the panel is left out, not drawn along its
            // edge.
            for run in points.split(|p| p.1 > hi).filter(|r| !r.is_empty()) {
                chart
                    .draw_series(LineSeries::new(run.iter().copied(), MARGIN.stroke_width(2)))
                    .map_err(err)?;
            }
            // Frames below the required minimum, marked.
            chart
                .draw_series(
                    points
                        .iter()
                        .filter(|p| p.1 < required)
                        .map(|&p| Cross::new(p, 4, REQUIRED.stroke_width(2))),
                )
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(Circle::new(
                    (min_at, min),
                    4,
                    MARGIN.filled(),
                )))
                .map_err(err)?;
        }
        Ok(())
    }
}
