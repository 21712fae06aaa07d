//! `tracks.kml`: one `Placemark` per UAV, a `LineString` with
//! `altitudeMode absolute` (altitudes above mean sea level: the planning surface on
//! the DEM's vertical datum, written unchanged; see [`super`]), coordinates
//! `lon,lat,alt` with the position from [`Georef::lat_lon_of`]. The placemark's
//! `ExtendedData` carries the speed, arrival time, costs and `times_s` (the `t_s` of
//! every coordinate, space-separated, seconds from the mission's time zero). A UAV
//! that holds has a second placemark, id `{uav_id}-holding`: its orbit as a closed
//! `LineString` ring at the orbit's altitude ([`holding_ring`]), with `hold_s`,
//! `radius_m` and `start_t_s`. After the tracks, one placemark per no-fly zone and
//! per threat ([`super::areas`]), id the zone's or threat's: a `Polygon` clamped
//! to the ground (its outer and inner boundaries), its properties as `ExtendedData`.

use std::fmt::Write;

use super::areas::{Area, mission_areas};
use super::render::track_colour;
use super::{ExportError, flight_timing, holding_ring, lat_lon, lat_lon_at, xml_escape};
use crate::planning::mission::Mission;
use crate::planning::result::PlanResult;
use crate::terrain::grid::Georef;

/// The tracks of a result as KML 2.2 (see the module doc).
///
/// # Arguments
/// * `result` - the plan.
/// * `mission` - its mission (the zones and threats written beside the tracks).
/// * `georef` - the terrain's georeference.
///
/// # Returns
/// The KML document.
///
/// # Errors
/// [`ExportError::NoGeodeticOrigin`] when the terrain has no geodetic origin (KML
/// is WGS 84 only).
///
/// Complexity: O(track points).
pub fn tracks_kml(result: &PlanResult, mission: &Mission, georef: &Georef) -> Result<String, ExportError> {
    // Every position first, so a terrain without one fails before any output.
    let positions = result
        .tracks
        .iter()
        .map(|t| t.points.iter().map(|p| lat_lon(georef, p)).collect::<Result<Vec<_>, _>>())
        .collect::<Result<Vec<_>, _>>()?;
    let mut out = String::new();
    out.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    out.push_str("<kml xmlns=\"http://www.opengis.net/kml/2.2\">\n<Document>\n<name>uav-planner tracks</name>\n");
    let _ = writeln!(
        out,
        "<description>Altitudes above mean sea level (the DEM's vertical datum); coordination {}</description>",
        serde_json::to_value(result.coordination.state)
            .ok()
            .and_then(|v| v.as_str().map(String::from))
            .unwrap_or_default()
    );
    for i in 0..result.tracks.len() {
        // KML colours are aabbggrr.
        let rgb = track_colour(i).trim_start_matches('#').to_string();
        let (r, g, b) = (&rgb[0..2], &rgb[2..4], &rgb[4..6]);
        let _ = writeln!(
            out,
            "<Style id=\"uav{i}\"><LineStyle><color>ff{b}{g}{r}</color><width>3</width></LineStyle></Style>"
        );
    }
    for (i, (t, track_positions)) in result.tracks.iter().zip(&positions).enumerate() {
        let timing = flight_timing(result, t);
        let id = xml_escape(&t.uav_id);
        let _ = writeln!(out, "<Placemark id=\"{id}\">\n<name>{id}</name>\n<styleUrl>#uav{i}</styleUrl>");
        out.push_str("<ExtendedData>\n");
        let data = [
            ("algorithm", t.algorithm.name().to_string()),
            ("speed_mps", timing.speed_mps.to_string()),
            ("arrival_time_s", timing.arrival_time_s.to_string()),
            ("speed_source", timing.speed_source().into()),
            ("length_m", t.length_m.to_string()),
            ("cost_fuel", t.cost.fuel.to_string()),
            ("cost_height", t.cost.height.to_string()),
            ("cost_threat", t.cost.threat.to_string()),
            ("cost_total", t.cost.total.to_string()),
            ("constraints_ok", t.constraints.ok.to_string()),
            ("times_s", t.points.iter().map(|p| p.t_s.to_string()).collect::<Vec<_>>().join(" ")),
        ];
        for (k, v) in data {
            let _ = writeln!(out, "<Data name=\"{k}\"><value>{}</value></Data>", xml_escape(&v));
        }
        out.push_str("</ExtendedData>\n<LineString>\n<altitudeMode>absolute</altitudeMode>\n<coordinates>\n");
        for (p, (lat, lon)) in t.points.iter().zip(track_positions) {
            let _ = writeln!(out, "{lon},{lat},{}", p.z);
        }
        out.push_str("</coordinates>\n</LineString>\n</Placemark>\n");
        if let Some(h) = &t.holding {
            holding_placemark(&mut out, georef, &id, i, h)?;
        }
    }
    out.push_str("<Style id=\"no_fly_zone\"><LineStyle><color>ff00008b</color></LineStyle><PolyStyle><color>4d00008b</color></PolyStyle></Style>\n");
    out.push_str("<Style id=\"threat\"><LineStyle><color>ff2827d6</color></LineStyle><PolyStyle><color>122827d6</color></PolyStyle></Style>\n");
    for area in mission_areas(mission) {
        area_placemark(&mut out, georef, &area)?;
    }
    out.push_str("</Document>\n</kml>\n");
    Ok(out)
}

/// The placemark of a zone or threat: a polygon clamped to the ground.
fn area_placemark(out: &mut String, georef: &Georef, area: &Area) -> Result<(), ExportError> {
    let id = xml_escape(&area.id);
    let kind = area.properties["kind"].as_str().unwrap_or_default();
    let _ = writeln!(out, "<Placemark id=\"{kind}-{id}\">\n<name>{id}</name>\n<styleUrl>#{kind}</styleUrl>");
    out.push_str("<ExtendedData>\n");
    for (k, v) in area.properties.as_object().into_iter().flatten().filter(|(_, v)| !v.is_null()) {
        let v = v.as_str().map_or_else(|| v.to_string(), str::to_string);
        let _ = writeln!(out, "<Data name=\"{k}\"><value>{}</value></Data>", xml_escape(&v));
    }
    out.push_str("</ExtendedData>\n<Polygon>\n<altitudeMode>clampToGround</altitudeMode>\n");
    for (k, ring) in area.rings.iter().enumerate() {
        let boundary = if k == 0 { "outerBoundaryIs" } else { "innerBoundaryIs" };
        let _ = writeln!(out, "<{boundary}><LinearRing><coordinates>");
        for p in ring {
            let (lat, lon) = lat_lon_at(georef, *p)?;
            let _ = writeln!(out, "{lon},{lat}");
        }
        let _ = writeln!(out, "</coordinates></LinearRing></{boundary}>");
    }
    out.push_str("</Polygon>\n</Placemark>\n");
    Ok(())
}

/// The placemark of a holding orbit: a closed ring at the orbit's altitude.
fn holding_placemark(
    out: &mut String,
    georef: &Georef,
    id: &str,
    style: usize,
    h: &crate::planning::result::HoldingPattern,
) -> Result<(), ExportError> {
    let _ =
        writeln!(out, "<Placemark id=\"{id}-holding\">\n<name>{id} holding</name>\n<styleUrl>#uav{style}</styleUrl>");
    out.push_str("<ExtendedData>\n");
    for (k, v) in [
        ("kind", "holding".to_string()),
        ("hold_s", h.hold_s.to_string()),
        ("radius_m", h.radius_m.to_string()),
        ("start_t_s", h.start_t_s.to_string()),
    ] {
        let _ = writeln!(out, "<Data name=\"{k}\"><value>{v}</value></Data>");
    }
    out.push_str("</ExtendedData>\n<LineString>\n<altitudeMode>absolute</altitudeMode>\n<coordinates>\n");
    for p in holding_ring(h) {
        let (lat, lon) = lat_lon_at(georef, p)?;
        let _ = writeln!(out, "{lon},{lat},{}", h.z);
    }
    out.push_str("</coordinates>\n</LineString>\n</Placemark>\n");
    Ok(())
}
