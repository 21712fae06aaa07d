//! What the UAVs fly beyond the track line: each track's route points (the points
//! an autopilot flies to; a `<title>` gives the turn radius) and its holding orbit
//! (a dashed circle of `radius_m` around its centre, labelled with `hold_s`).
//!
//! Every route point is a `<circle class="route-point" data-uav="...">` and every
//! orbit a `<circle class="holding" data-uav="...">` with a `<text
//! class="holding-label">`, so tests and the viewer can find them.

use std::fmt::Write;

use super::super::xml_escape;
use super::{View, track_colour};
use crate::planning::result::{PlanResult, RoutePoint};

/// Holding orbits, then route points, of every track, in the track's colour.
pub(super) fn flight_layer(out: &mut String, result: &PlanResult, view: &View) {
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
            let _ = writeln!(
                out,
                "<text class=\"holding-label\" data-uav=\"{id}\" x=\"{cx:.1}\" y=\"{:.1}\" text-anchor=\"middle\" \
                 font-size=\"11\" fill=\"{colour}\" stroke=\"#fff\" stroke-width=\"3\" paint-order=\"stroke\">\
                 {id} hold {:.0} s</text>",
                cy - r - 4.0,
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
