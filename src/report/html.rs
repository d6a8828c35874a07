//! The page: the template, style and script of assets/report/, filled in
//! from a [`Report`]. Every text from a file (names, descriptions,
//! messages) is escaped; numbers have fixed formats; nothing depends on the
//! time or the machine, so the same report gives the same bytes.

use std::fmt::Write as _;

use super::Report;
use super::data::{BoardSummary, GaitSummary, TableSizes};
use super::physics::PhysicsResult;
use crate::export::Format;
use crate::units::tidy;

const TEMPLATE: &str = include_str!("../../assets/report/page.html");
const STYLE: &str = include_str!("../../assets/report/report.css");
const GUARD: &str = include_str!("../../assets/report/errors.js");
const SCRIPT: &str = include_str!("../../assets/report/view.js");

/// At most this many failed checks are listed per gait (the count says how
/// many more).
pub const FAILURES_SHOWN: usize = 40;

/// `s` escaped for HTML text and attribute values.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

/// JSON made safe inside a `<script>` element: `</` becomes `<\/` (the
/// same string to a JSON parser).
pub fn script_json(json: &str) -> String {
    json.replace("</", "<\\/")
}

/// `v` with `d` decimals, never `-0.0`.
fn num(v: f64, d: usize) -> String {
    format!("{:.*}", d, tidy(v, d as i32))
}

/// A byte count grouped by thousands with thin spaces (`12 700`).
fn bytes(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push('\u{202f}');
        }
        out.push(c);
    }
    out
}

/// The whole page.
pub fn render(report: &Report) -> String {
    let title = format!(
        "spider-kit report: {} ({} gait{})",
        report.robot.name,
        report.gaits.len(),
        if report.gaits.len() == 1 { "" } else { "s" }
    );
    let mut body = String::new();
    header(report, &title, &mut body);
    view_section(report, &mut body);
    summary_section(report, &mut body);
    robot_section(report, &mut body);
    for g in &report.gaits {
        gait_section(g, &mut body);
    }
    sizes_section(report, &mut body);
    boards_section(report, &mut body);
    fill(
        TEMPLATE,
        &[
            ("title", &escape(&title)),
            ("style", STYLE),
            ("guard", GUARD),
            ("body", &body),
            ("data", &script_json(&report.view_json)),
            ("script", SCRIPT),
        ],
    )
}

/// `template` with each `{{key}}` replaced by its value, in one pass (a
/// value is never searched for keys itself).
fn fill(template: &str, values: &[(&str, &str)]) -> String {
    let mut out =
        String::with_capacity(template.len() + values.iter().map(|v| v.1.len()).sum::<usize>());
    let mut rest = template;
    while let Some(at) = rest.find("{{") {
        out.push_str(&rest[..at]);
        let after = &rest[at + 2..];
        match after.find("}}").and_then(|end| {
            values
                .iter()
                .find(|(k, _)| *k == &after[..end])
                .map(|v| (end, v.1))
        }) {
            Some((end, value)) => {
                out.push_str(value);
                rest = &after[end + 2..];
            }
            None => {
                out.push_str("{{");
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

fn header(report: &Report, title: &str, out: &mut String) {
    let names: Vec<String> = report
        .gaits
        .iter()
        .map(|g| format!("<a href=\"#gait-{0}\">{0}</a>", escape(&g.summary.name)))
        .collect();
    let _ = writeln!(
        out,
        "<header><h1>{}</h1>\n<p>Made by spider-kit {} (<code>spider-gait report</code>) from the robot file <code>{}</code> and the gaits {}. Every figure on this page but the physics results comes from the tables as <code>spider-gait export</code> plans, checks and writes them.</p>\n<nav><a href=\"#view\">3-D view</a> · <a href=\"#summary\">summary</a> · <a href=\"#robot\">robot</a> · {} · <a href=\"#sizes\">table sizes</a> · <a href=\"#boards\">boards</a></nav></header>",
        escape(title),
        env!("CARGO_PKG_VERSION"),
        escape(&report.robot.file),
        names.join(", "),
        names.join(" · ")
    );
}

fn view_section(report: &Report, out: &mut String) {
    let options: String = report
        .gaits
        .iter()
        .map(|g| {
            format!(
                "<option value=\"{0}\">{0}</option>",
                escape(&g.summary.name)
            )
        })
        .collect();
    let _ = writeln!(
        out,
        r#"<section id="view"><h2>The robot walking one cycle</h2>
<div class="viewer"><canvas id="view-canvas" width="960" height="540" aria-label="3-D view of the robot walking one cycle"></canvas>
<div class="controls"><label>gait <select id="view-gait"{hidden}>{options}</select></label>
<button id="view-play" type="button" aria-pressed="true">Pause</button>
<input id="view-frame" type="range" min="0" max="0" value="0" step="1" aria-label="frame">
<output id="view-frame-out" for="view-frame">frame 0</output>
<span id="view-phase"></span></div>
<p class="note">Drag the picture to turn it. Frames as the table plays them, in the world frame of the table (x forward, y left, z up; the ground is z = 0): legs in their colours (Leg1 front right red, Leg2 front left blue, Leg3 back left green, Leg4 back right purple), the swinging leg highlighted in yellow, feet on the ground filled; the support polygon of the stance feet in green, the centre of mass as a black dot over its projection (cross). <code>#frame=N</code> (and <code>&amp;gait=NAME</code>) in the address opens a frame, paused.</p></div></section>"#,
        hidden = if report.gaits.len() > 1 {
            ""
        } else {
            " disabled"
        },
    );
}

fn load_cell(g: &GaitSummary) -> String {
    match &g.servo_load {
        Some((p, joint)) => format!(
            "{} % of stall ({joint}, frame {}; allowed {} %)",
            num(p.fraction * 100.0, 0),
            p.frame,
            num(p.limit_fraction * 100.0, 0)
        ),
        None => "not computed".to_string(),
    }
}

fn verdict(g: &GaitSummary) -> String {
    if g.passed() {
        "<span class=\"pass\">PASS</span>".to_string()
    } else {
        format!(
            "<span class=\"fail\">FAILS {} check{}</span>",
            g.failures.len(),
            if g.failures.len() == 1 { "" } else { "s" }
        )
    }
}

fn summary_section(report: &Report, out: &mut String) {
    let _ = writeln!(
        out,
        "<section id=\"summary\"><h2>Summary</h2>\n<table><thead><tr><th>gait</th><th>frames</th><th>cycle (s)</th><th>stride (mm)</th><th>speed (mm/s)</th><th>turn (°/cycle)</th><th>min. stability margin (mm)</th><th>min. ZMP margin (mm)</th><th>worst servo load</th><th>check</th></tr></thead><tbody>"
    );
    for g in report.gaits.iter().map(|g| &g.summary) {
        let _ = writeln!(
            out,
            "<tr><td><a href=\"#gait-{name}\">{name}</a></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{} (frame {}; required {})</td><td>{} (frame {})</td><td>{}</td><td>{}</td></tr>",
            g.frames,
            num(g.cycle_time_ms / 1000.0, 2),
            num(g.stride_mm, 1),
            num(g.speed_mm_s, 1),
            g.turn_deg_per_cycle
                .map_or("–".to_string(), |t| format!("{:+.1}", tidy(t, 1))),
            num(g.min_margin.0, 1),
            g.min_margin.1,
            num(g.required_margin_mm, 1),
            num(g.min_zmp_margin.0, 1),
            g.min_zmp_margin.1,
            load_cell(g),
            verdict(g),
            name = escape(&g.name),
        );
    }
    let _ = writeln!(out, "</tbody></table>");
    let (n, passed) = report.transitions;
    if n > 0 {
        let _ = writeln!(
            out,
            "<p>Transitions: {n} planned between these gaits (one per ordered pair), {passed} pass their check{}.</p>",
            if passed == n {
                String::new()
            } else {
                format!(", <span class=\"fail\">{} fail</span>", n - passed)
            }
        );
    } else {
        let _ = writeln!(out, "<p>Transitions: not planned for this report.</p>");
    }
    let _ = writeln!(out, "</section>");
}

fn robot_section(report: &Report, out: &mut String) {
    let r = &report.robot;
    let (l, w, m) = r.body_mm_kg;
    let _ = writeln!(
        out,
        "<section id=\"robot\"><h2>Robot: {}</h2>\n<p class=\"description\">{}</p>\n<p>Body {} × {} mm, {} kg, centre of mass at ({}, {}, {}) mm in the body frame. From <code>{}</code> as resolved (<code>spider-ik check-robot --format json</code> prints the same).</p>",
        escape(&r.name),
        escape(&r.description),
        num(l, 1),
        num(w, 1),
        num(m, 3),
        num(r.com_body_mm[0], 1),
        num(r.com_body_mm[1], 1),
        num(r.com_body_mm[2], 1),
        escape(&r.file)
    );
    let _ = writeln!(
        out,
        "<table><thead><tr><th>leg</th><th>hip mount x, y, z (mm), yaw (°)</th><th>links L1, L2, L3 (mm)</th><th>joint limits coxa / femur / tibia (°)</th><th>max. speed (°/s)</th><th>servo stall torque (N·m)</th><th>allowed load (of stall)</th><th>pulse range (µs)</th></tr></thead><tbody>"
    );
    let three = |v: [f64; 3], d: usize| -> String {
        v.iter().map(|x| num(*x, d)).collect::<Vec<_>>().join(", ")
    };
    let ranges = |v: [[f64; 2]; 3], d: usize| -> String {
        v.iter()
            .map(|[a, b]| format!("{} … {}", num(*a, d), num(*b, d)))
            .collect::<Vec<_>>()
            .join(" / ")
    };
    for leg in &r.legs {
        let _ = writeln!(
            out,
            "<tr><td>{}</td><td>{}, {}, {}, {}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape(&leg.label),
            num(leg.mount[0], 1),
            num(leg.mount[1], 1),
            num(leg.mount[2], 1),
            num(leg.mount[3], 1),
            three(leg.links_mm, 1),
            ranges(leg.limits_deg, 1),
            three(leg.max_speed_deg_s, 0),
            three(leg.stall_torque_nm, 2),
            three(leg.max_load_fraction, 2),
            ranges(leg.pulse_us, 0),
        );
    }
    let _ = writeln!(out, "</tbody></table></section>");
}

fn gait_section(g: &super::GaitSection, out: &mut String) {
    let s = &g.summary;
    let name = escape(&s.name);
    let _ = writeln!(
        out,
        "<section id=\"gait-{name}\" class=\"gait\"><h2>Gait {name} {}</h2>\n<p>From <code>{}</code>: {} frames of {} ms, a cycle of {} s; stride {} mm, {} mm/s{}. Smallest stability margin {} mm at frame {} (required {} mm); smallest zero-moment-point margin {} mm at frame {}; fastest joint {} at {} °/s (frame {}); worst servo load {}.</p>",
        verdict(s),
        escape(&s.source),
        s.frames,
        num(s.frame_period_ms, 1),
        num(s.cycle_time_ms / 1000.0, 2),
        num(s.stride_mm, 1),
        num(s.speed_mm_s, 1),
        s.turn_deg_per_cycle.map_or(String::new(), |t| format!(
            ", turning {:+.1} ° per cycle",
            tidy(t, 1)
        )),
        num(s.min_margin.0, 1),
        s.min_margin.1,
        num(s.required_margin_mm, 1),
        num(s.min_zmp_margin.0, 1),
        s.min_zmp_margin.1,
        escape(&s.max_joint_speed.2),
        num(s.max_joint_speed.0, 0),
        s.max_joint_speed.1,
        load_cell(s),
    );
    if s.passed() {
        let _ = writeln!(
            out,
            "<p class=\"checks\">Every check passed (reach, joint limits, FK, slip, stride, stability and ZMP margins, joint speed, acceleration and step, servo load, servo sag).</p>"
        );
    } else {
        let _ = writeln!(
            out,
            "<table class=\"checks\"><thead><tr><th>check</th><th>frame</th><th>leg</th><th>what is wrong</th></tr></thead><tbody>"
        );
        for f in s.failures.iter().take(FAILURES_SHOWN) {
            let _ = writeln!(
                out,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                f.kind,
                f.frame.map_or("–".to_string(), |k| k.to_string()),
                f.leg.as_deref().map_or("–".to_string(), escape),
                escape(&f.message)
            );
        }
        let _ = writeln!(out, "</tbody></table>");
        if s.failures.len() > FAILURES_SHOWN {
            let _ = writeln!(
                out,
                "<p>… and {} more failed checks (<code>spider-gait check {}</code> lists them all).</p>",
                s.failures.len() - FAILURES_SHOWN,
                escape(&s.source)
            );
        }
    }
    let _ = writeln!(
        out,
        "<figure class=\"chart\">{}<figcaption>Joint angles of the four legs over the cycle (the paper's Figs. 7–10); swings shaded in the swinging leg's colour, pushes in grey.</figcaption></figure>",
        g.joints_svg
    );
    let _ = writeln!(
        out,
        "<figure class=\"chart\">{}<figcaption>Static stability margin per frame against the required minimum.</figcaption></figure>",
        g.margin_svg
    );
    physics_part(&g.physics, s, out);
    let _ = writeln!(out, "</section>");
}

fn physics_part(p: &PhysicsResult, s: &GaitSummary, out: &mut String) {
    let _ = write!(out, "<h3>Physics</h3>\n<p class=\"physics\">");
    match p {
        PhysicsResult::NotRun => {
            let _ = write!(
                out,
                "Not run: no <code>{}-physics.csv</code> here. <code>spider-run physics --gait {} --out DIR</code> writes one (docs/physics.md); a report written into DIR or its parent shows it.",
                escape(&s.name),
                escape(&s.name)
            );
        }
        PhysicsResult::Unreadable { file, message } => {
            let _ = write!(
                out,
                "<span class=\"fail\">{} cannot be read</span>: {}.",
                escape(&file.display().to_string()),
                escape(message)
            );
        }
        PhysicsResult::Found(r) => {
            let advance = match r.advance_per_cycle_mm {
                Some(a) if s.stride_mm > 0.0 => format!(
                    "the body advanced {} mm per cycle along the gait's direction ({} of the planned stride of {} mm)",
                    num(a, 1),
                    num(a / s.stride_mm, 3),
                    num(s.stride_mm, 1)
                ),
                Some(a) => format!(
                    "the body moved {} mm per cycle along the gait's direction",
                    num(a, 1)
                ),
                None => "less than one whole cycle was played".to_string(),
            };
            let _ = write!(
                out,
                "From <code>{}</code> (a run of <code>spider-run physics</code>, not repeated here; it played what the table held when it ran): {} samples over {} s, {} whole cycles; {advance}; heading changed by {} °{}; largest roll {} °, pitch {} °; lowest body {} mm; largest joint torque {} N·m ({}).",
                escape(&r.file.display().to_string()),
                r.samples,
                num(r.played_s, 2),
                r.cycles,
                num(r.yaw_change_deg, 2),
                s.turn_deg_per_cycle.map_or(String::new(), |t| format!(
                    " (planned {} ° per cycle)",
                    num(t, 1)
                )),
                num(r.max_tilt_deg.0, 2),
                num(r.max_tilt_deg.1, 2),
                num(r.min_body_height_mm, 1),
                num(r.peak_torque.0, 2),
                escape(&r.peak_torque.1)
            );
        }
    }
    let _ = writeln!(out, "</p>");
}

fn size_cell(t: &TableSizes, f: Format) -> String {
    match t.size(f) {
        Some(s) if s.payload_bytes != s.file_bytes => format!(
            "{} <small>({} payload)</small>",
            bytes(s.file_bytes as u64),
            bytes(s.payload_bytes as u64)
        ),
        Some(s) => bytes(s.file_bytes as u64),
        None => "–".to_string(),
    }
}

fn sizes_section(report: &Report, out: &mut String) {
    let e = &report.encoding;
    let _ = writeln!(
        out,
        "<section id=\"sizes\"><h2>Table sizes per export format</h2>\n<p>Bytes of each file <code>spider-gait export</code> writes for these tables (values in {}, CSV {}{}; compact keyframe tables within {} mm), encoded in memory by the same exporters; the payload is the table data a controller holds. Nothing here was written to disk.</p>",
        e.units.name(),
        if e.delimiter == b'\t' {
            "tab-separated"
        } else {
            "comma-separated"
        },
        if e.csv_numeric { ", numeric" } else { "" },
        num(e.max_error_mm, 2),
    );
    let head: String = Format::EVERY
        .iter()
        .map(|f| format!("<th>{}</th>", f.extension()))
        .collect();
    let row = |t: &TableSizes| -> String {
        let cells: String = Format::EVERY
            .iter()
            .map(|&f| format!("<td>{}</td>", size_cell(t, f)))
            .collect();
        let note = t.note.as_deref().map_or(String::new(), |n| {
            format!(" <small class=\"fail\">{}</small>", escape(n))
        });
        format!("<tr><td>{}{note}</td>{cells}</tr>", escape(&t.name))
    };
    let total = |tables: &[&TableSizes], label: &str| -> String {
        let cells: String = Format::EVERY
            .iter()
            .map(|&f| {
                let sum: Option<u64> = tables
                    .iter()
                    .map(|t| t.size(f).map(|s| s.file_bytes as u64))
                    .sum();
                format!("<td>{}</td>", sum.map_or("–".to_string(), bytes))
            })
            .collect();
        format!("<tr class=\"total\"><td>{label}</td>{cells}</tr>")
    };
    let gaits: Vec<&TableSizes> = report.sizes.iter().filter(|t| !t.transition).collect();
    let transitions: Vec<&TableSizes> = report.sizes.iter().filter(|t| t.transition).collect();
    let _ = writeln!(
        out,
        "<table class=\"sizes\"><thead><tr><th>table</th>{head}</tr></thead><tbody>"
    );
    for t in &gaits {
        let _ = writeln!(out, "{}", row(t));
    }
    let _ = writeln!(out, "{}", total(&gaits, "all gaits"));
    if !transitions.is_empty() {
        let _ = writeln!(
            out,
            "{}",
            total(
                &transitions,
                &format!("all {} transitions", transitions.len())
            )
        );
        let all: Vec<&TableSizes> = report.sizes.iter().collect();
        let _ = writeln!(out, "{}", total(&all, "everything"));
    }
    let _ = writeln!(out, "</tbody></table>");
    if !transitions.is_empty() {
        let _ = writeln!(
            out,
            "<details><summary>Each transition</summary><table class=\"sizes\"><thead><tr><th>table</th>{head}</tr></thead><tbody>"
        );
        for t in &transitions {
            let _ = writeln!(out, "{}", row(t));
        }
        let _ = writeln!(out, "</tbody></table></details>");
    }
    let _ = writeln!(out, "</section>");
}

fn fit_cell(b: &BoardSummary, f: Format) -> String {
    let Some(fit) = b.formats.iter().find(|x| x.format == f) else {
        return "<td class=\"na\">not read</td>".to_string();
    };
    let room = b.board.table_bytes();
    match fit.bytes {
        None => "<td>–</td>".to_string(),
        Some(n) if n <= room => format!(
            "<td class=\"pass\">fits: {} B, {} B to spare</td>",
            bytes(n),
            bytes(room - n)
        ),
        Some(n) => format!(
            "<td class=\"fail\">does not fit: {} B, {} B too many</td>",
            bytes(n),
            bytes(n - room)
        ),
    }
}

fn boards_section(report: &Report, out: &mut String) {
    let what = if report.transitions.0 > 0 {
        format!(
            "all {} tables above (the gaits and their transitions)",
            report.sizes.len()
        )
    } else {
        format!("all {} tables above", report.sizes.len())
    };
    let _ = writeln!(
        out,
        "<section id=\"boards\"><h2>Board fit</h2>\n<p>Whether {what} fit each shipped board profile (docs/boards.md), counted as <code>spider-gait export --board</code> counts them: a C header by its arrays and channel map, any other format by its file. Each format a board reads is a separate choice; a firmware uses one.</p>"
    );
    let head: String = Format::EVERY
        .iter()
        .map(|f| format!("<th>{}</th>", f.name()))
        .collect();
    let _ = writeln!(
        out,
        "<table class=\"boards\"><thead><tr><th>board</th><th>tables live in</th><th>left for tables</th>{head}</tr></thead><tbody>"
    );
    for b in &report.boards {
        let cells: String = Format::EVERY.iter().map(|&f| fit_cell(b, f)).collect();
        let _ = writeln!(
            out,
            "<tr><td title=\"{}\">{}</td><td>{}</td><td>{} B of {} B</td>{cells}</tr>",
            escape(&b.board.description),
            escape(&b.board.name),
            b.memory(),
            bytes(b.board.table_bytes()),
            bytes(b.board.capacity_bytes),
        );
    }
    let _ = writeln!(out, "</tbody></table></section>");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped_and_json_cannot_close_its_script() {
        assert_eq!(
            escape("<a href=\"x\">&'"),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;"
        );
        assert_eq!(script_json(r#"{"a":"</script>"}"#), r#"{"a":"<\/script>"}"#);
    }

    #[test]
    fn the_template_is_filled_in_one_pass() {
        assert_eq!(
            fill("a{{x}}b{{y}}c{{z}}", &[("x", "{{y}}"), ("y", "2")]),
            "a{{y}}b2c{{z}}"
        );
    }

    #[test]
    fn byte_counts_are_grouped_by_thousands() {
        assert_eq!(bytes(7), "7");
        assert_eq!(bytes(12_700), "12\u{202f}700");
        assert_eq!(bytes(1_048_576), "1\u{202f}048\u{202f}576");
    }
}
