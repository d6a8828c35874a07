//! The reach map of a leg (`spider-ik workspace --plot`): where the foot
//! can go in the leg's vertical plane inside the joint limits.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

use super::chart::{
    Chart, DrawResult, Key, Swatch, cartesian, equal_aspect, err, legend_below, range_of, save_as,
};
use super::{PlotError, PlotFormat};
use crate::reach::{StanceOnMap, WorkspaceMap};

/// The reachable region's fill.
const REGION: RGBAColor = RGBAColor(185, 205, 245, 1.0);
/// The stance's colour.
const STANCE: RGBColor = RGBColor(20, 20, 120);
/// The colours of the four limit edges.
const LIMIT_COLORS: [RGBColor; 4] = [RED, MAGENTA, GREEN, RGBColor(230, 140, 0)];

/// The reach map of a leg.
struct WorkspaceChart<'a> {
    map: &'a WorkspaceMap,
    stance: Option<&'a StanceOnMap>,
}

impl Chart for WorkspaceChart<'_> {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let m = self.map;
        let (fx, fz) = m.femur_joint;
        let mut keys = vec![
            Key::new("reachable inside the joint limits", Swatch::Area(REGION)),
            Key::new(
                format!(
                    "L2 + L3 = {:.0} mm and |L2 - L3| = {:.0} mm",
                    m.max_reach_mm, m.min_reach_mm
                ),
                Swatch::Line(RGBColor(128, 128, 128), 1),
            ),
        ];
        for ((label, _), color) in m.limit_curves.iter().zip(LIMIT_COLORS) {
            keys.push(Key::new(format!("limit {label}"), Swatch::Line(color, 2)));
        }
        keys.push(Key::new("femur joint", Swatch::Dot(BLACK, true)));
        if let Some(st) = self.stance {
            keys.push(Key::new(
                format!("stance height of '{}' (z = {:.0} mm)", st.gait, st.z_mm),
                Swatch::Dashed(BLACK, 1),
            ));
            keys.push(Key::new("reach segment at it", Swatch::Line(STANCE, 2)));
            keys.push(Key::new(
                "part in use (the 3/4 rule)",
                Swatch::Area(STANCE.mix(0.45)),
            ));
        }
        let area = &legend_below(area, &keys, 13)?;
        let xs =
            m.points
                .iter()
                .map(|p| p.0)
                .chain([0.0, fx + m.max_reach_mm, fx - m.max_reach_mm]);
        let zs = m
            .points
            .iter()
            .map(|p| p.1)
            .chain([fz + m.max_reach_mm, fz - m.max_reach_mm]);
        let (x, y) = equal_aspect(
            range_of(xs, 0.05, 50.0),
            range_of(zs, 0.05, 50.0),
            (
                area.dim_in_pixel().0.saturating_sub(80),
                area.dim_in_pixel().1.saturating_sub(100),
            ),
        );
        let mut chart = cartesian(
            area,
            &format!("{}: reachable region in its vertical plane", m.leg),
            (x.0, x.1),
            (y.0, y.1),
            (
                "r: out along the coxa from its axis (mm)",
                "z: up, leg frame (mm)",
            ),
        )?;
        // The region as the grid's cells, filled: no sample dots.
        let cols = m.q3_samples.max(1);
        let rows = m.points.len() / cols;
        let cell = |i: usize, k: usize| {
            let p = &m.points;
            vec![
                p[i * cols + k],
                p[i * cols + k + 1],
                p[(i + 1) * cols + k + 1],
                p[(i + 1) * cols + k],
            ]
        };
        chart
            .draw_series((0..rows.saturating_sub(1)).flat_map(|i| {
                (0..cols - 1).map(move |k| Polygon::new(cell(i, k), REGION.filled()))
            }))
            .map_err(err)?;
        let circle = |r: f64| -> Vec<(f64, f64)> {
            (0..=180)
                .map(|k| {
                    let a = std::f64::consts::TAU * f64::from(k) / 180.0;
                    (fx + r * a.cos(), fz + r * a.sin())
                })
                .collect()
        };
        chart
            .draw_series(LineSeries::new(circle(m.max_reach_mm), BLACK.mix(0.5)))
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(circle(m.min_reach_mm), BLACK.mix(0.5)))
            .map_err(err)?;
        for ((_, points), color) in m.limit_curves.iter().zip(LIMIT_COLORS) {
            chart
                .draw_series(LineSeries::new(
                    points.iter().copied(),
                    color.stroke_width(2),
                ))
                .map_err(err)?;
        }
        chart
            .draw_series(std::iter::once(Circle::new((fx, fz), 5, BLACK.filled())))
            .map_err(err)?;
        if let Some(st) = self.stance {
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(x.0, st.z_mm), (x.1, st.z_mm)],
                    6,
                    4,
                    BLACK.stroke_width(1),
                ))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(st.used_r_mm.0, st.z_mm), (st.used_r_mm.1, st.z_mm)],
                    STANCE.mix(0.45).stroke_width(12),
                )))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(st.segment_r_mm.0, st.z_mm), (st.segment_r_mm.1, st.z_mm)],
                    STANCE.stroke_width(2),
                )))
                .map_err(err)?;
        }
        Ok(())
    }
}

/// The reach map of one leg into `path` (`.png` or `.svg` by extension),
/// with a gait's stance height and the part of the reach it uses when
/// given.
pub fn workspace_plot(
    map: &WorkspaceMap,
    stance: Option<&StanceOnMap>,
    path: &Path,
    size: (u32, u32),
) -> Result<(), PlotError> {
    let format = match path.extension().and_then(|e| e.to_str()) {
        Some("svg") => PlotFormat::Svg,
        _ => PlotFormat::Png,
    };
    save_as(&WorkspaceChart { map, stance }, path, format, size)
}
