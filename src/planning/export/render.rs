//! The map of a plan, rendered server-side: SVG text, and PNG rasterised from it.
//!
//! What it shows: the fused terrain as hypsometric tint times a hillshade (light
//! from the north-west at 45 degrees, heights exaggerated [`SHADE_EXAGGERATION`]
//! times), drawn as coarse blocks of at most [`MAX_BLOCKS`] along the longer side
//! (one `<path>` per quantised colour, so the SVG stays small: about 100-200 kB
//! for the paper terrain); the threat ranges (dashed circles), threat mountains
//! (triangles) and plain threats (crosses), no-fly zones (filled), each UAV's track
//! in its own colour ([`track_colour`]) with its start, the ABC waypoints, the
//! target, a legend (UAVs with length, speed and arrival time, the coordination
//! state, the symbols, an elevation colour bar) and a scale bar.
//!
//! Every track is one `<path class="track" data-uav="...">`: tests and the viewer
//! can find them. Text uses the `sans-serif` family; the PNG draws text only with
//! the font data the caller passes (the core reads no files), otherwise text is left
//! out of the PNG.

use std::collections::BTreeMap;
use std::fmt::Write;
use std::sync::Arc;

use resvg::{tiny_skia, usvg};

use super::super::coordination::CoordinationState;
use super::super::grid::{Grid, Point2};
use super::super::mission::Mission;
use super::super::result::PlanResult;
use super::super::space::PlanningSpace;
use super::super::threat::Threat;
use super::{ExportError, flight_timing, xml_escape};

/// Largest number of shading blocks along the terrain's longer side (trades SVG
/// size against shading detail; 120 keeps the paper terrain's map near 150 kB).
pub const MAX_BLOCKS: usize = 120;
/// Vertical exaggeration of the hillshade (gentle relief would look flat otherwise).
pub const SHADE_EXAGGERATION: f64 = 3.0;
/// The map's longer side, pixels.
pub const MAP_PX: f64 = 760.0;
/// Width of the legend column, pixels.
const LEGEND_PX: f64 = 250.0;
const MARGIN: f64 = 20.0;

/// Colour of the `i`-th track (Okabe-Ito palette, colour-blind safe; repeats after 8).
pub fn track_colour(i: usize) -> &'static str {
    const PALETTE: [&str; 8] = ["#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00", "#56b4e9", "#000000", "#f0e442"];
    PALETTE[i % PALETTE.len()]
}

/// The map's pixel geometry: planar metres to SVG pixels (y down).
#[derive(Debug, Clone, Copy)]
struct View {
    lo: Point2,
    hi: Point2,
    scale: f64,
    left: f64,
    top: f64,
}

impl View {
    fn new(g: &Grid) -> View {
        let (lo, hi) = (g.origin(), g.far_corner());
        let scale = MAP_PX / (hi.x - lo.x).max(hi.y - lo.y);
        View { lo, hi, scale, left: MARGIN, top: MARGIN }
    }
    fn width(&self) -> f64 {
        (self.hi.x - self.lo.x) * self.scale
    }
    fn height(&self) -> f64 {
        (self.hi.y - self.lo.y) * self.scale
    }
    fn px(&self, x: f64, y: f64) -> (f64, f64) {
        (self.left + (x - self.lo.x) * self.scale, self.top + (self.hi.y - y) * self.scale)
    }
}

const TINT: [(f64, [f64; 3]); 5] = [
    (0.0, [0.36, 0.60, 0.35]),
    (0.3, [0.64, 0.75, 0.45]),
    (0.55, [0.87, 0.80, 0.55]),
    (0.8, [0.69, 0.52, 0.34]),
    (1.0, [0.93, 0.91, 0.89]),
];

fn tint(t: f64) -> [f64; 3] {
    let t = t.clamp(0.0, 1.0);
    for w in TINT.windows(2) {
        let ((a, ca), (b, cb)) = (w[0], w[1]);
        if t <= b {
            let u = if b > a { (t - a) / (b - a) } else { 0.0 };
            return [0, 1, 2].map(|k| ca[k] + u * (cb[k] - ca[k]));
        }
    }
    TINT[TINT.len() - 1].1
}

fn hex(c: [f64; 3]) -> String {
    let b = c.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8);
    format!("#{:02x}{:02x}{:02x}", b[0], b[1], b[2])
}

/// Block means of the terrain (row 0 south), `NaN` where every cell is no-data.
fn blocks(g: &Grid, k: usize) -> (usize, usize, Vec<f64>) {
    let (bc, br) = (g.cols().div_ceil(k), g.rows().div_ceil(k));
    let mut sum = vec![0.0; bc * br];
    let mut n = vec![0usize; bc * br];
    for r in 0..g.rows() {
        for c in 0..g.cols() {
            if let Some(h) = g.get(c, r) {
                let b = (r / k) * bc + c / k;
                sum[b] += h;
                n[b] += 1;
            }
        }
    }
    let means = sum.iter().zip(&n).map(|(s, &n)| if n > 0 { s / n as f64 } else { f64::NAN }).collect();
    (bc, br, means)
}

/// The shaded terrain: one path per quantised colour, in block units, flipped and
/// scaled onto the map.
fn terrain_layer(out: &mut String, g: &Grid, view: &View) {
    const TINT_LEVELS: f64 = 16.0;
    const SHADE_LEVELS: f64 = 10.0;
    let k = g.cols().max(g.rows()).div_ceil(MAX_BLOCKS).max(1);
    let (bc, br, h) = blocks(g, k);
    let (zmin, zmax) = g.z_range();
    let span = (zmax - zmin).max(1e-9);
    let (bdx, bdy) = (k as f64 * g.dx(), k as f64 * g.dy());
    let at = |c: isize, r: isize, fallback: f64| {
        if c < 0 || r < 0 || c as usize >= bc || r as usize >= br {
            return fallback;
        }
        let v = h[r as usize * bc + c as usize];
        if v.is_nan() { fallback } else { v }
    };
    // Light from azimuth 315 (north-west), 45 degrees up.
    let (alt, az) = (45f64.to_radians(), 315f64.to_radians());
    let light = [alt.cos() * az.sin(), alt.cos() * az.cos(), alt.sin()];
    let mut runs: BTreeMap<(u8, u8), String> = BTreeMap::new();
    for r in 0..br {
        let mut c = 0;
        while c < bc {
            let z = h[r * bc + c];
            if z.is_nan() {
                c += 1;
                continue;
            }
            let key = |c: usize| -> (u8, u8) {
                let z = h[r * bc + c];
                let (ci, ri) = (c as isize, r as isize);
                let gx = (at(ci + 1, ri, z) - at(ci - 1, ri, z)) / (2.0 * bdx) * SHADE_EXAGGERATION;
                let gy = (at(ci, ri + 1, z) - at(ci, ri - 1, z)) / (2.0 * bdy) * SHADE_EXAGGERATION;
                let norm = (gx * gx + gy * gy + 1.0).sqrt();
                let shade = ((-gx * light[0] - gy * light[1] + light[2]) / norm).clamp(0.0, 1.0);
                let t = ((z - zmin) / span * (TINT_LEVELS - 1.0)).round() as u8;
                let s = (shade * (SHADE_LEVELS - 1.0)).round() as u8;
                (t, s)
            };
            let k0 = key(c);
            let start = c;
            c += 1;
            while c < bc && !h[r * bc + c].is_nan() && key(c) == k0 {
                c += 1;
            }
            let d = runs.entry(k0).or_default();
            let _ = write!(d, "M{start} {r}h{}v1h-{}z", c - start, c - start);
        }
    }
    let (sx, sy) = (bdx * view.scale, bdy * view.scale);
    let (x0, y0) = view.px(g.origin().x, g.origin().y);
    let _ = writeln!(
        out,
        "<g id=\"terrain\" clip-path=\"url(#map-clip)\"><g shape-rendering=\"crispEdges\" \
         transform=\"translate({x0:.2} {y0:.2}) scale({sx:.5} {:.5})\">",
        -sy
    );
    for ((t, s), d) in runs {
        let base = tint(t as f64 / (TINT_LEVELS - 1.0));
        let f = 0.45 + 0.55 * s as f64 / (SHADE_LEVELS - 1.0);
        let _ = writeln!(out, "<path fill=\"{}\" d=\"{d}\"/>", hex(base.map(|v| v * f)));
    }
    // The clip sits on the outer group: a clip path is read in the user space of the
    // element it is on, which for the inner group is block units.
    out.push_str("</g></g>\n");
}

fn nice_length(max_m: f64) -> f64 {
    let p = 10f64.powf(max_m.log10().floor());
    [5.0, 2.0, 1.0].into_iter().map(|m| m * p).find(|v| *v <= max_m).unwrap_or(p)
}

fn fmt_length(m: f64) -> String {
    if m >= 1000.0 { format!("{} km", m / 1000.0) } else { format!("{m} m") }
}

/// Renders the map of a plan as SVG (see the module doc).
///
/// # Arguments
/// * `result` - the plan (tracks and coordination).
/// * `space` - the planning space it was made in (its fused terrain is shaded).
/// * `mission` - the mission (threats, no-fly zones, target).
///
/// # Returns
/// A standalone SVG document, `MAP_PX + legend` wide.
///
/// Complexity: O(cells + track points).
pub fn render_svg(result: &PlanResult, space: &PlanningSpace, mission: &Mission) -> String {
    let g = &space.surface.fused;
    let view = View::new(g);
    let (mw, mh) = (view.width(), view.height());
    let width = MARGIN * 3.0 + mw + LEGEND_PX;
    let height = (MARGIN + mh + 60.0).max(520.0);
    let mut out = String::with_capacity(200_000);
    let _ = writeln!(
        out,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width:.0}\" height=\"{height:.0}\" \
         viewBox=\"0 0 {width:.0} {height:.0}\" font-family=\"DejaVu Sans, Arial, sans-serif\" font-size=\"12\">"
    );
    let _ = writeln!(
        out,
        "<defs><clipPath id=\"map-clip\"><rect x=\"{:.2}\" y=\"{:.2}\" width=\"{mw:.2}\" height=\"{mh:.2}\"/></clipPath>",
        view.left, view.top
    );
    out.push_str("<linearGradient id=\"elevation\" x1=\"0\" y1=\"1\" x2=\"0\" y2=\"0\">");
    for (t, c) in TINT {
        let _ = write!(out, "<stop offset=\"{t}\" stop-color=\"{}\"/>", hex(c));
    }
    out.push_str("</linearGradient></defs>\n");
    let _ = writeln!(out, "<rect width=\"{width:.0}\" height=\"{height:.0}\" fill=\"#ffffff\"/>");
    terrain_layer(&mut out, g, &view);
    let _ = writeln!(
        out,
        "<rect x=\"{:.2}\" y=\"{:.2}\" width=\"{mw:.2}\" height=\"{mh:.2}\" fill=\"none\" stroke=\"#444\"/>",
        view.left, view.top
    );

    // Threats and no-fly zones.
    out.push_str("<g id=\"threats\" clip-path=\"url(#map-clip)\">\n");
    for z in &mission.no_fly_zones {
        let (cx, cy) = view.px(z.center.x, z.center.y);
        let _ = writeln!(
            out,
            "<circle class=\"no-fly\" cx=\"{cx:.1}\" cy=\"{cy:.1}\" r=\"{:.1}\" fill=\"#8b0000\" fill-opacity=\"0.3\" \
             stroke=\"#8b0000\"/>",
            z.radius_m * view.scale
        );
    }
    let threats: Vec<Threat> = mission.threats.iter().enumerate().map(|(i, t)| Threat::from_spec(i, t)).collect();
    for t in &threats {
        let (cx, cy) = view.px(t.center.x, t.center.y);
        let _ = writeln!(
            out,
            "<circle class=\"threat\" cx=\"{cx:.1}\" cy=\"{cy:.1}\" r=\"{:.1}\" fill=\"#d62728\" fill-opacity=\"0.07\" \
             stroke=\"#d62728\" stroke-width=\"1.5\" stroke-dasharray=\"6 4\"/>",
            t.radius * view.scale
        );
        if t.peak.is_some() {
            let _ = writeln!(
                out,
                "<path class=\"mountain\" d=\"M{:.1} {:.1}l7 12h-14z\" fill=\"#7f3b08\" stroke=\"#fff\"/>",
                cx,
                cy - 8.0
            );
        } else {
            let _ = writeln!(
                out,
                "<path class=\"threat-centre\" d=\"M{:.1} {:.1}l10 10m0 -10l-10 10\" stroke=\"#d62728\" stroke-width=\"2\"/>",
                cx - 5.0,
                cy - 5.0
            );
        }
        let _ = writeln!(
            out,
            "<text x=\"{:.1}\" y=\"{:.1}\" fill=\"#5a1a00\" font-weight=\"bold\">{}</text>",
            cx + 9.0,
            cy + 4.0,
            xml_escape(&t.id)
        );
    }
    out.push_str("</g>\n");

    // Tracks, starts and waypoints.
    out.push_str("<g id=\"tracks\" clip-path=\"url(#map-clip)\" fill=\"none\" stroke-linejoin=\"round\">\n");
    for (i, t) in result.tracks.iter().enumerate() {
        let mut d = String::with_capacity(t.points.len() * 14);
        for (k, p) in t.points.iter().enumerate() {
            let (x, y) = view.px(p.x, p.y);
            let _ = write!(d, "{}{x:.1} {y:.1}", if k == 0 { "M" } else { "L" });
        }
        let id = xml_escape(&t.uav_id);
        let _ = writeln!(
            out,
            "<path class=\"track-halo\" d=\"{d}\" stroke=\"#ffffff\" stroke-width=\"5\" opacity=\"0.8\"/>"
        );
        let _ = writeln!(
            out,
            "<path class=\"track\" data-uav=\"{id}\" d=\"{d}\" stroke=\"{}\" stroke-width=\"2.5\"/>",
            track_colour(i)
        );
        for w in &t.waypoints {
            let (x, y) = view.px(w.x, w.y);
            let _ = writeln!(
                out,
                "<rect class=\"waypoint\" x=\"{:.1}\" y=\"{:.1}\" width=\"6\" height=\"6\" fill=\"#fff\" stroke=\"{}\" \
                 transform=\"rotate(45 {x:.1} {y:.1})\"/>",
                x - 3.0,
                y - 3.0,
                track_colour(i)
            );
        }
        if let Some(p) = t.points.first() {
            let (x, y) = view.px(p.x, p.y);
            let _ = writeln!(
                out,
                "<circle class=\"start\" cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"6\" fill=\"{}\" stroke=\"#fff\" stroke-width=\"2\"/>",
                track_colour(i)
            );
        }
    }
    let (tx, ty) = view.px(mission.target.x, mission.target.y);
    let _ = writeln!(
        out,
        "<g class=\"target\"><circle cx=\"{tx:.1}\" cy=\"{ty:.1}\" r=\"9\" fill=\"#fff\" stroke=\"#000\" stroke-width=\"2\"/>\
         <circle cx=\"{tx:.1}\" cy=\"{ty:.1}\" r=\"3.5\" fill=\"#000\"/></g>"
    );
    out.push_str("</g>\n");

    // Scale bar and north arrow.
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

    legend(&mut out, result, mission, g, view.left + mw + MARGIN, view.top);
    out.push_str("</svg>\n");
    out
}

fn legend(out: &mut String, result: &PlanResult, mission: &Mission, g: &Grid, x: f64, top: f64) {
    let mut y = top + 14.0;
    let _ = writeln!(
        out,
        "<g id=\"legend\"><text x=\"{x:.1}\" y=\"{y:.1}\" font-weight=\"bold\" font-size=\"14\">Tracks</text>"
    );
    y += 22.0;
    for (i, t) in result.tracks.iter().enumerate() {
        let timing = flight_timing(result, t);
        let _ = writeln!(
            out,
            "<line x1=\"{x:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"{}\" stroke-width=\"3\"/>\
             <text x=\"{:.1}\" y=\"{y:.1}\">{} ({})</text>",
            y - 4.0,
            x + 24.0,
            y - 4.0,
            track_colour(i),
            x + 30.0,
            xml_escape(&t.uav_id),
            t.algorithm.name()
        );
        y += 15.0;
        let _ = writeln!(
            out,
            "<text x=\"{:.1}\" y=\"{y:.1}\" font-size=\"11\" fill=\"#333\">{:.2} km, {:.1} m/s, arrives {:.1} s{}</text>",
            x + 30.0,
            t.length_m / 1000.0,
            timing.speed_mps,
            timing.arrival_time_s,
            if timing.coordinated { "" } else { " (vmax)" }
        );
        y += 20.0;
    }
    let c = &result.coordination;
    let state = match c.state {
        CoordinationState::Simultaneous => "simultaneous arrival".to_string(),
        CoordinationState::Sequential => format!("sequential, interval {:.1} s", c.interval_s.unwrap_or(0.0)),
        CoordinationState::Infeasible => format!("infeasible ({} conflicts)", c.conflicts.len()),
    };
    let _ = writeln!(out, "<text x=\"{x:.1}\" y=\"{y:.1}\" font-style=\"italic\">Coordination: {state}</text>");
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
    let (zmin, zmax) = g.z_range();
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

/// Rasterises an SVG document to PNG at its own pixel size.
///
/// # Arguments
/// * `svg` - the document.
/// * `fonts` - font files (TrueType/OpenType bytes) to draw text with; the first
///   face becomes the `sans-serif` family. With none, text is left out.
///
/// # Errors
/// [`ExportError::Render`] when the SVG does not parse or has no size.
///
/// Complexity: O(pixels + elements).
pub fn svg_to_png(svg: &str, fonts: &[&[u8]]) -> Result<Vec<u8>, ExportError> {
    let mut db = usvg::fontdb::Database::new();
    for f in fonts {
        db.load_font_data(f.to_vec());
    }
    let mut options = usvg::Options::default();
    let first = db.faces().next().and_then(|f| f.families.first()).map(|(name, _)| name.clone());
    if let Some(family) = first {
        db.set_sans_serif_family(family.clone());
        options.font_family = family;
    }
    options.fontdb = Arc::new(db);
    let tree = usvg::Tree::from_str(svg, &options).map_err(|e| ExportError::Render(e.to_string()))?;
    let size = tree.size().to_int_size();
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or_else(|| ExportError::Render(format!("cannot allocate {} x {} pixels", size.width(), size.height())))?;
    resvg::render(&tree, tiny_skia::Transform::default(), &mut pixmap.as_mut());
    pixmap.encode_png().map_err(|e| ExportError::Render(e.to_string()))
}

/// [`render_svg`] rasterised by [`svg_to_png`].
///
/// # Errors
/// [`ExportError::Render`] (never for a rendered map).
pub fn render_png(
    result: &PlanResult,
    space: &PlanningSpace,
    mission: &Mission,
    fonts: &[&[u8]],
) -> Result<Vec<u8>, ExportError> {
    svg_to_png(&render_svg(result, space, mission), fonts)
}
