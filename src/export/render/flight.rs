//! What the UAVs fly beyond the track line: each track's route points (the points
//! an autopilot flies to; a `<title>` gives the turn radius) and its holding orbit
//! (a dashed circle of `radius_m` around its centre, labelled with `hold_s`).
//!
//! Every route point is a `<circle class="route-point" data-uav="...">` and every
//! orbit a `<circle class="holding" data-uav="...">` with a `<text
//! class="holding-label">`, so tests and the viewer can find them. The label sits
//! outside the orbit on the side away from the target, so it never covers the
//! target the UAV holds for.

use std::fmt::Write;

use super::super::xml_escape;
use super::{View, track_colour};
use crate::planning::result::{PlanResult, RoutePoint};

/// Font size of a holding orbit's label, pixels.
pub(super) const HOLDING_LABEL_PX: f64 = 11.0;
/// Gap between an orbit and its label, pixels.
const LABEL_GAP_PX: f64 = 6.0;

/// Where a holding orbit's label goes, in SVG pixels: just outside the orbit of
/// centre `centre` and radius `r`, on the ray from the target through the centre
/// (straight below the orbit when the target is at its centre). Returns the text's
/// anchor point, its `text-anchor` and the baseline offset that puts the whole
/// line on the far side of that point.
pub(super) fn holding_label_at(centre: (f64, f64), r: f64, target: (f64, f64)) -> (f64, f64, &'static str) {
    let (dx, dy) = (centre.0 - target.0, centre.1 - target.1);
    let d = dx.hypot(dy);
    let (ux, uy) = if d < 1.0 { (0.0, 1.0) } else { (dx / d, dy / d) };
    let (x, y) = (centre.0 + ux * (r + LABEL_GAP_PX), centre.1 + uy * (r + LABEL_GAP_PX));
    let anchor = if ux > 0.35 {
        "start"
    } else if ux < -0.35 {
        "end"
    } else {
        "middle"
    };
    // SVG text hangs above its baseline: below the orbit the baseline moves down by
    // the font's size, beside it by half of it.
    let baseline = if uy > 0.35 {
        HOLDING_LABEL_PX
    } else if uy < -0.35 {
        0.0
    } else {
        HOLDING_LABEL_PX / 2.0
    };
    (x, y + baseline, anchor)
}

/// Holding orbits, then route points, of every track, in the track's colour;
/// `target` is the target's pixel position (labels keep clear of it).
pub(super) fn flight_layer(out: &mut String, result: &PlanResult, view: &View, target: (f64, f64)) {
    out.push_str("<g id=\"flight\" clip-path=\"url(#map-clip)\">\n");
    for (i, t) in result.tracks.iter().enumerate() {
        let id = xml_escape(&t.uav_id);
        let colour = track_colour(i);
        if let Some(h) = &t.holding {
            let (cx, cy) = view.px(h.center.x, h.center.y);
            let r = h.radius_m * view.scale;
            let _ = writeln!(
                out,
                "<circle class=\"holding\" data-uav=\"{id}\" cx=\"{cx:.1}\" cy=\"{cy:.1}\" r=\"{r:.1}\" fill=\"none\" \
                 stroke=\"{colour}\" stroke-width=\"2\" stroke-dasharray=\"7 4\"/>"
            );
            let (lx, ly, anchor) = holding_label_at((cx, cy), r, target);
            let _ = writeln!(
                out,
                "<text class=\"holding-label\" data-uav=\"{id}\" x=\"{lx:.1}\" y=\"{ly:.1}\" text-anchor=\"{anchor}\" \
                 font-size=\"{HOLDING_LABEL_PX}\" fill=\"{colour}\" stroke=\"#fff\" stroke-width=\"3\" \
                 paint-order=\"stroke\">{id} hold {:.0} s</text>",
                h.hold_s
            );
        }
        for p in &t.route {
            let (x, y) = view.px(p.x, p.y);
            let _ = writeln!(
                out,
                "<circle class=\"route-point\" data-uav=\"{id}\" cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"3\" fill=\"#fff\" \
                 stroke=\"{colour}\" stroke-width=\"1.5\"><title>{}</title></circle>",
                route_title(&t.uav_id, p)
            );
        }
    }
    out.push_str("</g>\n");
}

/// The tooltip of a route point: the UAV, the turn radius (or none), the time.
fn route_title(uav_id: &str, p: &RoutePoint) -> String {
    let turn = p.turn_radius_m.map_or_else(|| "no turn".to_string(), |r| format!("turn radius {r:.0} m"));
    xml_escape(&format!("{uav_id}: {turn}, t {:.1} s", p.t_s))
}
