//! TEMPORARY placeholder until the formats module lands (replaced wholesale).
pub struct ReadLimits {
    pub max_cells: u64,
}
#[derive(Debug, thiserror::Error)]
#[error("formats not merged yet")]
pub struct FormatError;
pub fn read_terrain(_b: &[u8], _l: &ReadLimits) -> Result<(crate::planning::Grid, ()), FormatError> {
    Err(FormatError)
}
