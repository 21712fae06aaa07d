//! Small SVG charts for the report, written by hand (no plotting dependency): a
//! line chart for convergence curves and an arrival timeline.

use std::fmt::Write;

use crate::export::render::track_colour;
use crate::export::xml_escape;
use crate::planning::coordination::{Coordination, CoordinationState};

/// One curve of a line chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// `y` per `x = 1, 2, ...`.
    pub values: Vec<f64>,
}

/// A "nice" axis step (1, 2 or 5 times a power of ten) giving about `n` ticks.
fn nice_step(span: f64, n: f64) -> f64 {
    let raw = (span / n).max(1e-12);
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * p).find(|s| *s >= raw).unwrap_or(10.0 * p)
}

const W: f64 = 720.0;
const H: f64 = 400.0;
const L: f64 = 80.0;
const R: f64 = 170.0;
const T: f64 = 40.0;
const B: f64 = 50.0;

fn frame(out: &mut String, title: &str, x_label: &str, y_label: &str) {
    let _ = writeln!(
        out,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{W}\" height=\"{H}\" viewBox=\"0 0 {W} {H}\" \
         font-family=\"DejaVu Sans, Arial, sans-serif\" font-size=\"12\">\n<rect width=\"{W}\" height=\"{H}\" fill=\"#fff\"/>\n\
         <text x=\"{}\" y=\"22\" text-anchor=\"middle\" font-size=\"15\" font-weight=\"bold\">{}</text>\n\
         <text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n\
         <text transform=\"translate(18 {}) rotate(-90)\" text-anchor=\"middle\">{}</text>",
        W / 2.0,
        xml_escape(title),
        L + (W - L - R) / 2.0,
        H - 12.0,
        xml_escape(x_label),
        T + (H - T - B) / 2.0,
        xml_escape(y_label)
    );
}

/// A chart's vertical axis: the range of values it shows and whether it is logarithmic.
#[derive(Debug, Clone, Copy)]
struct YAxis {
    lo: f64,
    hi: f64,
    log: bool,
}

impl YAxis {
    /// The fraction of the plot's height (0 at the bottom) at which `v` is drawn.
    fn fraction(&self, v: f64) -> f64 {
        if self.log {
            (v.log10() - self.lo.log10()) / (self.hi.log10() - self.lo.log10())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        }
    }

    /// Tick values: a nice linear step, or 1, 2 and 5 times the powers of ten.
    fn ticks(&self) -> Vec<f64> {
        if self.log {
            let (a, b) = (self.lo.log10().floor() as i32, self.hi.log10().ceil() as i32);
            let all = (a..=b).flat_map(|k| [1.0, 2.0, 5.0].map(|m| m * 10f64.powi(k)));
            return all.filter(|v| *v >= self.lo && *v <= self.hi).collect();
        }
        let step = nice_step(self.hi - self.lo, 7.0);
        let first = (self.lo / step).ceil() as i64;
        (first..).map(|k| k as f64 * step).take_while(|v| *v <= self.hi + 1e-9 * step).collect()
    }
}

fn axes(out: &mut String, (x0, x1): (f64, f64), y_axis: Option<YAxis>, fmt_x: &dyn Fn(f64) -> String) {
    let (pw, ph) = (W - L - R, H - T - B);
    let _ = writeln!(out, "<rect x=\"{L}\" y=\"{T}\" width=\"{pw}\" height=\"{ph}\" fill=\"none\" stroke=\"#444\"/>");
    for (v, ya) in y_axis.iter().flat_map(|a| a.ticks().into_iter().map(move |v| (v, a))) {
        let y = T + ph * (1.0 - ya.fraction(v));
        let _ = writeln!(
            out,
            "<line x1=\"{L}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"#ddd\"/>\
             <text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
            L + pw,
            L - 6.0,
            y + 4.0,
            trim(v)
        );
    }
    let xs = nice_step(x1 - x0, 8.0);
    let mut u = (x0 / xs).ceil() * xs;
    while u <= x1 + 1e-9 * xs {
        let x = L + pw * (u - x0) / (x1 - x0);
        let _ = writeln!(
            out,
            "<line x1=\"{x:.1}\" y1=\"{:.1}\" x2=\"{x:.1}\" y2=\"{:.1}\" stroke=\"#444\"/>\
             <text x=\"{x:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
            T + ph,
            T + ph + 5.0,
            T + ph + 18.0,
            fmt_x(u)
        );
        u += xs;
    }
}

fn trim(v: f64) -> String {
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.to_string() }
}

/// Values spanning more than this factor (all positive) get a logarithmic axis, so
/// one run's high first iterations do not flatten the others' curves.
pub const LOG_AXIS_SPAN: f64 = 3.0;

/// Iterations at the start of a curve that may lie above the axis: a colony's first
/// best is often many times its final one and would flatten every curve.
pub const CLIPPED_ITERATIONS: usize = 3;

/// The vertical axis for a chart's values: from the lowest value to the highest
/// after the first [`CLIPPED_ITERATIONS`] (higher points are drawn on the top edge),
/// padded 5 %, logarithmic when all positive and spanning more than
/// [`LOG_AXIS_SPAN`]. Also returns whether points were clipped.
fn y_axis_for(series: &[Series]) -> (YAxis, bool) {
    let finite = |skip: usize| {
        series
            .iter()
            .flat_map(move |s| s.values.iter().skip(skip.min(s.values.len().saturating_sub(1))))
            .copied()
            .filter(|v| v.is_finite())
    };
    let lo = finite(0).fold(f64::INFINITY, f64::min);
    let (hi, top) =
        (finite(0).fold(f64::NEG_INFINITY, f64::max), finite(CLIPPED_ITERATIONS).fold(f64::NEG_INFINITY, f64::max));
    let clipped = top < hi && top > lo;
    let hi = if clipped { top } else { hi };
    let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
    (linear_or_log(lo, hi), clipped)
}

fn linear_or_log(lo: f64, hi: f64) -> YAxis {
    if lo > 0.0 && hi / lo > LOG_AXIS_SPAN {
        let pad = (hi / lo).powf(0.05);
        return YAxis { lo: lo / pad, hi: hi * pad, log: true };
    }
    let pad = ((hi - lo) * 0.05).max(hi.abs() * 1e-3).max(1e-9);
    YAxis { lo: lo - pad, hi: hi + pad, log: false }
}

/// A line chart of best-so-far values per iteration (the y axis as in
/// [`y_axis_for`]; the SVG's `data-y-scale` says which scale, and the axis label
/// says when the first iterations are clipped).
///
/// # Returns
/// A standalone SVG; each curve is a `<path class="series">`.
pub fn line_chart(title: &str, x_label: &str, y_label: &str, series: &[Series]) -> String {
    let mut out = String::new();
    let (y_axis, clipped) = y_axis_for(series);
    let y_label = match (y_axis.log, clipped) {
        (true, _) => format!("{y_label} (log scale)"),
        (false, true) => format!("{y_label} (first iterations clipped)"),
        (false, false) => y_label.to_string(),
    };
    frame(&mut out, title, x_label, &y_label);
    let _ = writeln!(out, "<g data-y-scale=\"{}\"/>", if y_axis.log { "log" } else { "linear" });
    let n = series.iter().map(|s| s.values.len()).max().unwrap_or(1).max(2);
    axes(&mut out, (1.0, n as f64), Some(y_axis), &|u| trim(u));
    let (pw, ph) = (W - L - R, H - T - B);
    for (k, s) in series.iter().enumerate() {
        let mut d = String::new();
        for (i, v) in s.values.iter().enumerate().filter(|(_, v)| v.is_finite()) {
            let x = L + pw * i as f64 / (n - 1) as f64;
            let y = T + ph * (1.0 - y_axis.fraction(v.min(y_axis.hi)));
            let _ = write!(d, "{}{x:.1} {y:.1}", if d.is_empty() { "M" } else { "L" });
        }
        let c = track_colour(k);
        let ly = T + 14.0 + 20.0 * k as f64;
        let _ = writeln!(
            out,
            "<path class=\"series\" d=\"{d}\" fill=\"none\" stroke=\"{c}\" stroke-width=\"2\"/>\
             <line x1=\"{:.1}\" y1=\"{ly:.1}\" x2=\"{:.1}\" y2=\"{ly:.1}\" stroke=\"{c}\" stroke-width=\"3\"/>\
             <text x=\"{:.1}\" y=\"{:.1}\">{}</text>",
            W - R + 12.0,
            W - R + 36.0,
            W - R + 42.0,
            ly + 4.0,
            xml_escape(&s.label)
        );
    }
    out.push_str("</svg>\n");
    out
}

/// The arrival timeline of one or more coordinated cases: per UAV its window as a
/// bar and its planned arrival as a marker, one band per case.
///
/// # Returns
/// A standalone SVG; each window is a `<rect class="window">`, each arrival a
/// `<circle class="arrival">`.
pub fn arrival_timeline(title: &str, cases: &[(&str, &Coordination)]) -> String {
    let rows: usize = cases.iter().map(|(_, c)| c.arrivals.len() + 1).sum();
    let mut out = String::new();
    frame(&mut out, title, "time after the common start, s", "");
    let t_max = cases.iter().flat_map(|(_, c)| &c.arrivals).map(|a| a.window_s.max).fold(1.0, f64::max);
    let t_min = cases.iter().flat_map(|(_, c)| &c.arrivals).map(|a| a.window_s.min).fold(t_max, f64::min);
    let x0 = (t_min * 0.9 / 10.0).floor() * 10.0;
    let x1 = t_max * 1.02;
    axes(&mut out, (x0, x1), None, &|u| trim(u.round()));
    let (pw, ph) = (W - L - R, H - T - B);
    let row_h = ph / rows.max(1) as f64;
    let px = |t: f64| L + pw * (t - x0) / (x1 - x0);
    let mut row = 0usize;
    for (name, c) in cases {
        let state = match c.state {
            CoordinationState::Simultaneous => "simultaneous".to_string(),
            CoordinationState::Sequential => format!("sequential, dt = {:.1} s", c.interval_s.unwrap_or(0.0)),
            CoordinationState::Infeasible => "infeasible".to_string(),
        };
        let y = T + row_h * (row as f64 + 0.7);
        let _ = writeln!(
            out,
            "<text x=\"{:.1}\" y=\"{y:.1}\" font-weight=\"bold\">{}: {}</text>",
            L + 6.0,
            xml_escape(name),
            xml_escape(&state)
        );
        row += 1;
        for (k, a) in c.arrivals.iter().enumerate() {
            let yc = T + row_h * (row as f64 + 0.5);
            let col = track_colour(k);
            let (xa, xb) = (px(a.window_s.min), px(a.window_s.max));
            let _ = writeln!(
                out,
                "<rect class=\"window\" x=\"{xa:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"{col}\" \
                 fill-opacity=\"0.3\" stroke=\"{col}\"/><text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
                yc - row_h * 0.3,
                (xb - xa).max(1.0),
                row_h * 0.6,
                L - 6.0,
                yc + 4.0,
                xml_escape(&a.uav_id)
            );
            if let Some(t) = a.arrival_time_s {
                let _ = writeln!(
                    out,
                    "<circle class=\"arrival\" cx=\"{:.1}\" cy=\"{yc:.1}\" r=\"5\" fill=\"{col}\" stroke=\"#000\"/>\
                     <text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\">{t:.1} s</text>",
                    px(t),
                    px(t) + 8.0,
                    yc - 6.0
                );
            }
            row += 1;
        }
    }
    let _ = writeln!(
        out,
        "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\">bar: arrival window</text>\
         <text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\">dot: planned arrival</text>",
        W - R + 12.0,
        T + 14.0,
        W - R + 12.0,
        T + 30.0
    );
    out.push_str("</svg>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(values: &[f64]) -> Vec<Series> {
        vec![Series { label: "a".into(), values: values.to_vec() }]
    }

    /// The y pixel of every point of the first curve.
    fn path_ys(svg: &str) -> Vec<f64> {
        let d = svg.split("class=\"series\" d=\"").nth(1).unwrap().split('"').next().unwrap();
        d.split(['M', 'L']).filter(|p| !p.is_empty()).map(|p| p.split(' ').nth(1).unwrap().parse().unwrap()).collect()
    }

    #[test]
    fn a_wide_span_gets_a_log_axis_and_a_narrow_one_a_linear_axis() {
        let wide = line_chart("t", "x", "J", &series(&[100_000.0, 1000.0, 100.0, 100.0]));
        assert!(wide.contains("data-y-scale=\"log\"") && wide.contains("J (log scale)"));
        let ys = path_ys(&wide);
        // equal ratios are equal distances on a log axis
        assert!(((ys[1] - ys[0]) - 2.0 * (ys[2] - ys[1])).abs() < 0.2, "{ys:?}");
        let narrow = line_chart("t", "x", "J", &series(&[120.0, 110.0, 100.0, 100.0]));
        assert!(narrow.contains("data-y-scale=\"linear\""));
        let ys = path_ys(&narrow);
        assert!(((ys[1] - ys[0]) - (ys[2] - ys[1])).abs() < 0.2, "{ys:?}");
        // zero or negative values never go on a log axis
        assert!(line_chart("t", "x", "J", &series(&[0.0, 1000.0])).contains("data-y-scale=\"linear\""));
    }

    #[test]
    fn a_high_start_is_clipped_to_the_top_edge() {
        let svg = line_chart("t", "x", "J", &series(&[900.0, 700.0, 650.0, 110.0, 105.0, 100.0]));
        assert!(svg.contains("first iterations clipped") && svg.contains("data-y-scale=\"linear\""));
        let ys = path_ys(&svg);
        assert_eq!(ys.len(), 6, "clipped points are still drawn");
        let (top, bottom) = (T, H - B);
        assert!(ys[..3].iter().all(|y| *y >= top && *y < ys[3]), "{ys:?}");
        assert!(ys.iter().all(|y| *y >= top && *y <= bottom), "{ys:?}");
        assert!(ys[3] - top < 0.06 * (bottom - top), "the first kept point is near the top: {ys:?}");
    }

    #[test]
    fn ticks_stay_inside_the_axis() {
        for axis in [YAxis { lo: 93.0, hi: 120_000.0, log: true }, YAxis { lo: -3.5, hi: 17.2, log: false }] {
            let ticks = axis.ticks();
            assert!(ticks.len() >= 3, "{axis:?}: {ticks:?}");
            assert!(ticks.iter().all(|v| *v >= axis.lo && *v <= axis.hi), "{axis:?}: {ticks:?}");
            assert!(ticks.windows(2).all(|w| w[0] < w[1]));
        }
    }
}
