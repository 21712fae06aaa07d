//! Why a terrain could not be registered or loaded.

use crate::service::store::StoreError;
use crate::terrain::formats::FormatError;

/// Why a terrain could not be registered or loaded.
#[derive(Debug, thiserror::Error)]
pub enum TerrainError {
    /// The bytes are in no known format.
    #[error("{0}")]
    UnknownFormat(FormatError),
    /// The file or spec is invalid.
    #[error("{0}")]
    Invalid(String),
    /// The CRS (named by the file or given) is unknown or unsupported.
    #[error("{0}")]
    Crs(String),
    /// The grid has more cells than allowed.
    #[error("{0}")]
    TooLarge(String),
    /// The grid breaks a cell-geometry bound (named by `bound`, e.g. `min_cell_m`).
    #[error("{message}")]
    Degenerate {
        /// What is wrong, naming the bound.
        message: String,
        /// The bound's snake_case name (see `CellGeometryError::bound`).
        bound: &'static str,
    },
    /// Storage failed.
    #[error(transparent)]
    Store(#[from] StoreError),
}
