//! Charts as SVG text, for pages that carry their pictures inline (the
//! report of `spider-gait report`): the same charts, drawn the same way,
//! as the SVG files of [`super::gait_plots`], but returned as a string
//! instead of written.
//!
//! The `<svg>` element is made fit for inline use in HTML: no `width` and
//! `height` (the page sizes it; the `viewBox` keeps the aspect) and no
//! `xmlns` (HTML parsers put an inline `<svg>` in the SVG namespace
//! themselves), so that the page holds no URL at all.

use super::chart::{Chart, leg_title, svg_string};
use super::{joints, margin};
use crate::robot::LegId;
use crate::table::GaitTable;

/// Which chart of a gait to draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InlineChart {
    /// The four legs' joint angles in a 2×2 figure (the paper's Figs. 7–10).
    JointGrid,
    /// One leg's joint angles (the paper's Fig. 7 for Leg1).
    Joints(LegId),
    /// The static stability margin per frame against the required minimum.
    Margin,
}

/// `chart` of `table` as an inline SVG element, `size` pixels of
/// `viewBox`. Deterministic: the same table gives the same bytes. An error
/// is plotters' message.
pub fn chart_svg(
    table: &GaitTable,
    chart: InlineChart,
    size: (u32, u32),
) -> Result<String, String> {
    match chart {
        InlineChart::JointGrid => render(&joints::JointGrid { table }, size),
        InlineChart::Joints(leg) => render(
            &joints::JointChart {
                table,
                leg,
                title: format!(
                    "Joint angles of the {} leg ({}, gait '{}')",
                    leg_title(leg),
                    leg.short_name(),
                    table.gait_name
                ),
            },
            size,
        ),
        InlineChart::Margin => render(&margin::MarginChart { table }, size),
    }
}

fn render(chart: &impl Chart, size: (u32, u32)) -> Result<String, String> {
    Ok(for_inline(&svg_string(chart, size)?, size))
}

/// The `<svg …>` start tag without its size and namespace.
fn for_inline(svg: &str, (w, h): (u32, u32)) -> String {
    let tag = format!(
        "<svg width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" xmlns=\"http://www.w3.org/2000/svg\">"
    );
    let inline =
        format!("<svg viewBox=\"0 0 {w} {h}\" role=\"img\" preserveAspectRatio=\"xMidYMid meet\">");
    match svg.find(&tag) {
        Some(at) => format!("{}{inline}{}", &svg[..at], &svg[at + tag.len()..]),
        None => svg.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_start_tag_loses_its_size_and_namespace() {
        let svg = "<svg width=\"10\" height=\"20\" viewBox=\"0 0 10 20\" xmlns=\"http://www.w3.org/2000/svg\">\n<rect/>\n</svg>\n";
        let out = for_inline(svg, (10, 20));
        assert_eq!(
            out,
            "<svg viewBox=\"0 0 10 20\" role=\"img\" preserveAspectRatio=\"xMidYMid meet\">\n<rect/>\n</svg>\n"
        );
    }
}
