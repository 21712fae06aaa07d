//! The exports of a plan (GeoJSON, KML, QGC plan, WPL, layers, SVG and PNG), built
//! in process from planned results. One test binary, each file a module.

mod exports;
mod exports_qgc;
