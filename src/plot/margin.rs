//! The static stability margin per frame against the required minimum.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::chart::{Chart, DrawResult, cartesian, err, legend, range_of};
use super::series;
use crate::table::GaitTable;

/// Stability margin per frame with the required minimum.
pub(super) struct MarginChart<'a> {
    pub(super) table: &'a GaitTable,
}

impl Chart for MarginChart<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let points = series::margin_mm(self.table);
        let required = self.table.required_margin_mm;
        let n = self.table.frames.len() as f64;
        let (lo, hi) = range_of(
            points.iter().map(|p| p.1).chain([0.0, required]),
            0.08,
            10.0,
        );
        let mut chart = cartesian(
            area,
            &format!(
                "Gait '{}': static stability margin per frame",
                self.table.gait_name
            ),
            (-0.5, n - 0.5),
            (lo, hi),
            ("walking sequence step (frame)", "stability margin (mm)"),
        )?;
        chart
            .draw_series(LineSeries::new(
                points.iter().copied(),
                BLUE.stroke_width(2),
            ))
            .map_err(err)?
            .label("margin")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], BLUE.stroke_width(2)));
        chart
            .draw_series(LineSeries::new(
                vec![(-0.5, required), (n - 0.5, required)],
                RED.stroke_width(2),
            ))
            .map_err(err)?
            .label(format!("required minimum {required:.1} mm"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], RED.stroke_width(2)));
        chart
            .draw_series(LineSeries::new(
                vec![(-0.5, 0.0), (n - 0.5, 0.0)],
                BLACK.mix(0.6),
            ))
            .map_err(err)?;
        legend(&mut chart, SeriesLabelPosition::UpperRight, 15)?;
        Ok(())
    }
}
