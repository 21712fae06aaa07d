//! [`TerrainStore`] on SQLite.

use rusqlite::{OptionalExtension, Row, params};

use super::SqliteStore;
use crate::service::store::{GeodeticAnchor, StoreError, TerrainRecord, TerrainStore};

const TERRAIN_COLS: &str = "id, name, format, cols, rows, cell_dx, cell_dy, origin_x, origin_y, max_x, max_y, \
    z_min, z_max, nodata_cells, crs, sha256, file, created_at, anchor_x, anchor_y, anchor_lat, anchor_lon, anchor_source, \
    vertical_crs, height_unit, planning_frame";

fn terrain_from_row(r: &Row) -> rusqlite::Result<TerrainRecord> {
    Ok(TerrainRecord {
        id: r.get(0)?,
        name: r.get(1)?,
        format: r.get(2)?,
        cols: r.get(3)?,
        rows: r.get(4)?,
        cell_dx: r.get(5)?,
        cell_dy: r.get(6)?,
        origin_x: r.get(7)?,
        origin_y: r.get(8)?,
        max_x: r.get(9)?,
        max_y: r.get(10)?,
        z_min: r.get(11)?,
        z_max: r.get(12)?,
        nodata_cells: r.get(13)?,
        crs: r.get(14)?,
        sha256: r.get(15)?,
        file: r.get(16)?,
        created_at: r.get(17)?,
        geodetic_anchor: anchor_from_row(r)?,
        anchor_source: r.get(22)?,
        vertical_crs: r.get(23)?,
        height_unit: r.get(24)?,
        planning_frame: r.get(25)?,
    })
}

fn anchor_from_row(r: &Row) -> rusqlite::Result<Option<GeodeticAnchor>> {
    let v: [Option<f64>; 4] = [r.get(18)?, r.get(19)?, r.get(20)?, r.get(21)?];
    Ok(match v {
        [Some(x_m), Some(y_m), Some(lat_deg), Some(lon_deg)] => Some(GeodeticAnchor { x_m, y_m, lat_deg, lon_deg }),
        _ => None,
    })
}

impl TerrainStore for SqliteStore {
    fn insert_terrain(&self, t: &TerrainRecord) -> Result<(), StoreError> {
        self.write(|c| {
            let n = c.execute(
                &format!(
                    "INSERT OR IGNORE INTO terrains ({TERRAIN_COLS}) VALUES \
                     (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, \
                     ?19, ?20, ?21, ?22, ?23, ?24, ?25, ?26)"
                ),
                params![
                    t.id,
                    t.name,
                    t.format,
                    t.cols,
                    t.rows,
                    t.cell_dx,
                    t.cell_dy,
                    t.origin_x,
                    t.origin_y,
                    t.max_x,
                    t.max_y,
                    t.z_min,
                    t.z_max,
                    t.nodata_cells,
                    t.crs,
                    t.sha256,
                    t.file,
                    t.created_at,
                    t.geodetic_anchor.map(|a| a.x_m),
                    t.geodetic_anchor.map(|a| a.y_m),
                    t.geodetic_anchor.map(|a| a.lat_deg),
                    t.geodetic_anchor.map(|a| a.lon_deg),
                    t.anchor_source,
                    t.vertical_crs,
                    t.height_unit,
                    t.planning_frame
                ],
            )?;
            if n == 1 { Ok(()) } else { Err(StoreError::Duplicate(t.id.clone())) }
        })
    }

    fn get_terrain(&self, id: &str) -> Result<Option<TerrainRecord>, StoreError> {
        self.read(|c| {
            let sql = format!("SELECT {TERRAIN_COLS} FROM terrains WHERE id = ?1");
            Ok(c.prepare_cached(&sql)?.query_row([id], terrain_from_row).optional()?)
        })
    }

    fn list_terrains(&self) -> Result<Vec<TerrainRecord>, StoreError> {
        self.read(|c| {
            let sql = format!("SELECT {TERRAIN_COLS} FROM terrains ORDER BY created_at DESC, id");
            let mut st = c.prepare_cached(&sql)?;
            let rows = st.query_map([], terrain_from_row)?;
            Ok(rows.collect::<Result<Vec<_>, _>>()?)
        })
    }

    fn delete_terrain(&self, id: &str) -> Result<Option<TerrainRecord>, StoreError> {
        self.write(|c| {
            let tx = c.transaction()?;
            let sql = format!("SELECT {TERRAIN_COLS} FROM terrains WHERE id = ?1");
            let Some(row) = tx.query_row(&sql, [id], terrain_from_row).optional()? else { return Ok(None) };
            let busy: i64 = tx.query_row(
                "SELECT EXISTS (SELECT 1 FROM jobs WHERE terrain_id = ?1 AND status IN ('queued', 'running'))",
                [id],
                |r| r.get(0),
            )?;
            if busy != 0 {
                return Err(StoreError::TerrainInUse(id.to_string()));
            }
            tx.execute("DELETE FROM terrains WHERE id = ?1", [id])?;
            tx.commit()?;
            Ok(Some(row))
        })
    }
}
