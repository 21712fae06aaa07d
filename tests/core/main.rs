//! The planning core without the service: planners against oracles (the
//! curvature-aware lattice search too), properties of the surface, flyable tracks and
//! the fleet, coordination, crop and coarse to fine, the layering of `src/` and its
//! import circles (none), the links of the docs and the citations of the spec, and the
//! fuzz targets' findings. One test binary (each file a module) so `cargo test` links
//! the crate once for all of them.

mod airspace_zones;
mod coarse_to_fine;
mod constraint_oracle;
mod coordination;
mod core_purity;
mod crop_to_mission;
mod fleet_holding;
mod fleet_separation;
mod fleet_wind;
mod flyable_properties;
mod fuzz_regressions;
mod import_circles;
mod lattice_flown;
mod lattice_long_turns;
mod lattice_search;
mod lattice_search_contract;
mod plan_behaviour;
mod planner_oracles;
mod repository_docs;
mod surface_properties;
