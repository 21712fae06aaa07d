//! Terrain file formats (being written).
