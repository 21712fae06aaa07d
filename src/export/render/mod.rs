//! The map of a plan, rendered server-side: SVG text, and PNG rasterised from it.
//!
//! What it shows: the fused terrain as hypsometric tint times a hillshade (light
//! from the north-west at 45 degrees, heights exaggerated [`SHADE_EXAGGERATION`]
//! times), drawn as coarse blocks of at most [`MAX_BLOCKS`] along the longer side
//! (one `<path>` per quantised colour, so the SVG stays small: about 100-200 kB
//! for the paper terrain); the threat ranges (dashed circles), threat mountains
//! (triangles) and plain threats (crosses), no-fly zones (filled), each UAV's track
//! in its own colour ([`track_colour`]) with its start, the ABC waypoints, its route
//! points and holding orbit (`flight`), the target, a legend (UAVs with length,
//! speed, arrival time and holding, the coordination state, the symbols, an
//! elevation colour bar) and a scale bar.
//!
//! Every track is one `<path class="track" data-uav="...">`: tests and the viewer
//! can find them. Text uses the `sans-serif` family; the PNG draws text only with
//! the font data the caller passes (the core reads no files), otherwise text is left
//! out of the PNG.

mod flight;
mod legend;
mod terrain;
#[cfg(test)]
mod tests;

use std::fmt::Write;
use std::sync::Arc;

use resvg::{tiny_skia, usvg};

use super::{ExportError, xml_escape};
use crate::planning::mission::{Mission, NoFlyZone};
use crate::planning::result::PlanResult;
use crate::planning::threat::Threat;
use crate::terrain::grid::{Grid, Point2};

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

/// The tracks' colours in order (Okabe-Ito, colour-blind safe): the SVG and PNG
/// renders, the KML and the viewer (served as `/viewer/colours.js`) all use it.
pub const TRACK_PALETTE: [&str; 8] =
    ["#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00", "#56b4e9", "#000000", "#f0e442"];

/// Colour of the `i`-th track of a result ([`TRACK_PALETTE`]; repeats after 8).
pub fn track_colour(i: usize) -> &'static str {
    TRACK_PALETTE[i % TRACK_PALETTE.len()]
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

/// Renders the map of a plan as SVG (see the module doc).
///
/// # Arguments
/// * `result` - the plan (tracks and coordination).
/// * `fused` - the terrain with the mission's threat mountains fused in (the
///   `surface.fused` of its planning space; `planning::space::build::fused_terrain`
///   makes it without the surface): shaded, and its extent is the map's.
/// * `mission` - the mission (threats, no-fly zones, target).
///
/// # Returns
/// A standalone SVG document, `MAP_PX + legend` wide.
///
/// Complexity: O(cells + track points).
pub fn render_svg(result: &PlanResult, fused: &Grid, mission: &Mission) -> String {
    let g = fused;
    let view = View::new(g);
    let (mw, mh) = (view.width(), view.height());
    let width = MARGIN * 3.0 + mw + legend::legend_width(result).max(LEGEND_PX);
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
    for (t, c) in terrain::TINT {
        let _ = write!(out, "<stop offset=\"{t}\" stop-color=\"{}\"/>", terrain::hex(c));
    }
    out.push_str("</linearGradient></defs>\n");
    let _ = writeln!(out, "<rect width=\"{width:.0}\" height=\"{height:.0}\" fill=\"#ffffff\"/>");
    let z_range = terrain::terrain_layer(&mut out, g, &view);
    let _ = writeln!(
        out,
        "<rect x=\"{:.2}\" y=\"{:.2}\" width=\"{mw:.2}\" height=\"{mh:.2}\" fill=\"none\" stroke=\"#444\"/>",
        view.left, view.top
    );

    threat_layer(&mut out, mission, &view);
    track_layer(&mut out, result, mission, &view);
    flight::flight_layer(&mut out, result, &view, view.px(mission.target.x, mission.target.y));
    legend::scale_bar(&mut out, &view);
    legend::legend(&mut out, result, mission, z_range, view.left + mw + MARGIN, view.top);
    out.push_str("</svg>\n");
    out
}

/// A no-fly zone: a disc, or a polygon path (its holes cut out, even-odd).
fn no_fly_zone(out: &mut String, z: &NoFlyZone, view: &View) {
    let style = "fill=\"#8b0000\" fill-opacity=\"0.3\" stroke=\"#8b0000\"";
    if let (Some(c), Some(r)) = (&z.center, z.radius_m) {
        let (cx, cy) = view.px(c.x, c.y);
        let _ = writeln!(
            out,
            "<circle class=\"no-fly\" cx=\"{cx:.1}\" cy=\"{cy:.1}\" r=\"{:.1}\" {style}/>",
            r * view.scale
        );
    } else if let Some(area) = z.area_polygon() {
        let mut d = String::new();
        for ring in area.rings() {
            for (k, p) in ring.iter().enumerate() {
                let (x, y) = view.px(p.x, p.y);
                let _ = write!(d, "{}{x:.1} {y:.1}", if k == 0 { "M" } else { "L" });
            }
            d.push('Z');
        }
        let _ = writeln!(out, "<path class=\"no-fly\" d=\"{d}\" fill-rule=\"evenodd\" {style}/>");
    }
}

/// Threat ranges, mountains, plain threats and no-fly zones.
fn threat_layer(out: &mut String, mission: &Mission, view: &View) {
    out.push_str("<g id=\"threats\" clip-path=\"url(#map-clip)\">\n");
    for z in &mission.no_fly_zones {
        no_fly_zone(out, z, view);
    }
    let threats = Threat::all(&mission.threats);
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
}

/// Each UAV's track with its start and ABC waypoints, and the target.
fn track_layer(out: &mut String, result: &PlanResult, mission: &Mission, view: &View) {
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
    fused: &Grid,
    mission: &Mission,
    fonts: &[&[u8]],
) -> Result<Vec<u8>, ExportError> {
    svg_to_png(&render_svg(result, fused, mission), fonts)
}
