//! The map's legend column, scale bar and north arrow.

use std::fmt::Write;

use super::super::{flight_timing, xml_escape};
use super::{View, track_colour};
use crate::planning::coordination::CoordinationState;
use crate::planning::mission::Mission;
use crate::planning::result::PlanResult;

fn nice_length(max_m: f64) -> f64 {
    let p = 10f64.powf(max_m.log10().floor());
    [5.0, 2.0, 1.0].into_iter().map(|m| m * p).find(|v| *v <= max_m).unwrap_or(p)
}

fn fmt_length(m: f64) -> String {
    if m >= 1000.0 { format!("{} km", m / 1000.0) } else { format!("{m} m") }
}

/// An upper estimate of a line's width in pixels at `size` px: DejaVu Sans
/// advances digits by 0.64 em and most letters by less (the widest capitals, by up
/// to 0.9 em, are rare in the legend's lines).
pub(super) fn text_px(text: &str, size: f64) -> f64 {
    text.chars().count() as f64 * 0.64 * size
}

/// A track's legend lines: its name with the planner, and its length, speed,
/// arrival and hold (unescaped).
fn track_lines(result: &PlanResult, t: &crate::planning::result::Track) -> (String, String) {
    let timing = flight_timing(result, t);
    let name = format!("{} ({})", t.uav_id, t.algorithm.name());
    let detail = format!(
        "{:.2} km, {:.1} m/s, arrives {:.1} s{}{}",
        t.length_m / 1000.0,
        timing.speed_mps,
        timing.arrival_time_s,
        if timing.coordinated { "" } else { " (vmax)" },
        t.holding.map_or_else(String::new, |h| format!(", holds {:.0} s", h.hold_s))
    );
    (name, detail)
}

fn coordination_line(result: &PlanResult) -> String {
    let c = &result.coordination;
    let state = match c.state {
        CoordinationState::Simultaneous => "simultaneous arrival".to_string(),
        CoordinationState::Sequential => format!("sequential, interval {:.1} s", c.interval_s.unwrap_or(0.0)),
        CoordinationState::Infeasible => format!("infeasible ({} conflicts)", c.conflicts.len()),
    };
    format!("Coordination: {state}")
}

/// The legend column's width, pixels: its widest line (estimated by [`text_px`])
/// and a margin, so no line runs off the image's right edge.
pub(super) fn legend_width(result: &PlanResult) -> f64 {
    let tracks = result.tracks.iter().map(|t| {
        let (name, detail) = track_lines(result, t);
        (30.0 + text_px(&name, 12.0)).max(30.0 + text_px(&detail, 11.0))
    });
    tracks.fold(text_px(&coordination_line(result), 12.0), f64::max) + 10.0
}

/// The scale bar and north arrow under the map.
pub(super) fn scale_bar(out: &mut String, view: &View) {
    let (mw, mh) = (view.width(), view.height());
    let bar_m = nice_length((view.hi.x - view.lo.x) / 4.0);
    let (bx, by) = (view.left, view.top + mh + 25.0);
    let bw = bar_m * view.scale;
    let _ = writeln!(
        out,
        "<g id=\"scale-bar\"><rect x=\"{bx:.1}\" y=\"{by:.1}\" width=\"{:.1}\" height=\"6\" fill=\"#000\"/>\
         <rect x=\"{:.1}\" y=\"{by:.1}\" width=\"{:.1}\" height=\"6\" fill=\"#fff\" stroke=\"#000\"/>\
         <text x=\"{bx:.1}\" y=\"{:.1}\">0</text><text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{}</text></g>",
        bw / 2.0,
        bx + bw / 2.0,
        bw / 2.0,
        by + 20.0,
        bx + bw,
        by + 20.0,
        fmt_length(bar_m)
    );
    let (nx, ny) = (view.left + mw - 20.0, view.top + mh + 12.0);
    let _ = writeln!(
        out,
        "<g id=\"north\"><path d=\"M{nx:.1} {ny:.1}l6 18l-6 -5l-6 5z\" fill=\"#000\"/>\
         <text x=\"{nx:.1}\" y=\"{:.1}\" text-anchor=\"middle\" font-weight=\"bold\">N</text></g>",
        ny + 32.0
    );
}

pub(super) fn legend(out: &mut String, result: &PlanResult, mission: &Mission, z_range: (f64, f64), x: f64, top: f64) {
    let mut y = top + 14.0;
    let _ = writeln!(
        out,
        "<g id=\"legend\"><text x=\"{x:.1}\" y=\"{y:.1}\" font-weight=\"bold\" font-size=\"14\">Tracks</text>"
    );
    y += 22.0;
    for (i, t) in result.tracks.iter().enumerate() {
        let (name, detail) = track_lines(result, t);
        let _ = writeln!(
            out,
            "<line x1=\"{x:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"{}\" stroke-width=\"3\"/>\
             <text x=\"{:.1}\" y=\"{y:.1}\">{}</text>",
            y - 4.0,
            x + 24.0,
            y - 4.0,
            track_colour(i),
            x + 30.0,
            xml_escape(&name)
        );
        y += 15.0;
        let _ = writeln!(
            out,
            "<text x=\"{:.1}\" y=\"{y:.1}\" font-size=\"11\" fill=\"#333\">{}</text>",
            x + 30.0,
            xml_escape(&detail)
        );
        y += 20.0;
    }
    let line = xml_escape(&coordination_line(result));
    let _ = writeln!(out, "<text x=\"{x:.1}\" y=\"{y:.1}\" font-style=\"italic\">{line}</text>");
    y += 28.0;
    let sym = |out: &mut String, y: f64, shape: String, label: &str| {
        let _ = writeln!(out, "{shape}<text x=\"{:.1}\" y=\"{:.1}\">{label}</text>", x + 30.0, y + 4.0);
    };
    sym(
        out,
        y,
        format!(
            "<circle cx=\"{:.1}\" cy=\"{y:.1}\" r=\"6\" fill=\"#888\" stroke=\"#fff\" stroke-width=\"2\"/>",
            x + 12.0
        ),
        "start",
    );
    y += 20.0;
    sym(
        out,
        y,
        format!(
            "<circle cx=\"{:.1}\" cy=\"{y:.1}\" r=\"8\" fill=\"#fff\" stroke=\"#000\" stroke-width=\"2\"/>",
            x + 12.0
        ),
        "target",
    );
    y += 20.0;
    sym(
        out,
        y,
        format!(
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"6\" height=\"6\" fill=\"#fff\" stroke=\"#444\" transform=\"rotate(45 {:.1} {y:.1})\"/>",
            x + 9.0,
            y - 3.0,
            x + 12.0
        ),
        "ABC waypoint",
    );
    y += 20.0;
    sym(
        out,
        y,
        format!(
            "<circle cx=\"{:.1}\" cy=\"{y:.1}\" r=\"3\" fill=\"#fff\" stroke=\"#444\" stroke-width=\"1.5\"/>",
            x + 12.0
        ),
        "route point",
    );
    y += 20.0;
    if result.tracks.iter().any(|t| t.holding.is_some()) {
        sym(
            out,
            y,
            format!(
                "<circle cx=\"{:.1}\" cy=\"{y:.1}\" r=\"7\" fill=\"none\" stroke=\"#444\" stroke-width=\"2\" stroke-dasharray=\"4 2\"/>",
                x + 12.0
            ),
            "holding orbit",
        );
        y += 20.0;
    }
    sym(
        out,
        y,
        format!(
            "<circle cx=\"{:.1}\" cy=\"{y:.1}\" r=\"8\" fill=\"#d62728\" fill-opacity=\"0.07\" stroke=\"#d62728\" stroke-dasharray=\"4 3\"/>",
            x + 12.0
        ),
        "threat range",
    );
    y += 20.0;
    sym(out, y, format!("<path d=\"M{:.1} {:.1}l7 12h-14z\" fill=\"#7f3b08\"/>", x + 12.0, y - 7.0), "threat mountain");
    y += 20.0;
    if !mission.no_fly_zones.is_empty() {
        sym(
            out,
            y,
            format!(
                "<circle cx=\"{:.1}\" cy=\"{y:.1}\" r=\"7\" fill=\"#8b0000\" fill-opacity=\"0.3\" stroke=\"#8b0000\"/>",
                x + 12.0
            ),
            "no-fly zone",
        );
        y += 20.0;
    }
    y += 12.0;
    let (zmin, zmax) = z_range;
    let _ = writeln!(
        out,
        "<text x=\"{x:.1}\" y=\"{y:.1}\" font-weight=\"bold\">Terrain (fused), m</text>\
         <rect x=\"{x:.1}\" y=\"{:.1}\" width=\"16\" height=\"120\" fill=\"url(#elevation)\" stroke=\"#444\"/>\
         <text x=\"{:.1}\" y=\"{:.1}\">{zmax:.0}</text><text x=\"{:.1}\" y=\"{:.1}\">{zmin:.0}</text></g>",
        y + 8.0,
        x + 22.0,
        y + 18.0,
        x + 22.0,
        y + 128.0
    );
}
