//! [`TerrainStore`] on PostgreSQL.
//!
//! `delete_terrain` reads the row `FOR UPDATE` before it looks for jobs using it;
//! an enqueue reads it `FOR SHARE` (see [`super::jobs`]), so one of the two waits
//! for the other to commit and a deleted terrain never strands a queued job.

use postgres::Row;
use postgres::types::ToSql;

use super::PgStore;
use crate::service::store::{GeodeticAnchor, StoreError, TerrainRecord, TerrainStore};

const TERRAIN_COLS: &str = "id, name, format, cols, rows, cell_dx, cell_dy, origin_x, origin_y, max_x, max_y, \
    z_min, z_max, nodata_cells, crs, sha256, file, created_at, anchor_x, anchor_y, anchor_lat, anchor_lon, anchor_source, \
    vertical_crs, height_unit, planning_frame";

fn terrain_from_row(r: &Row) -> Result<TerrainRecord, StoreError> {
    let anchor: [Option<f64>; 4] = [r.try_get(18)?, r.try_get(19)?, r.try_get(20)?, r.try_get(21)?];
    Ok(TerrainRecord {
        id: r.try_get(0)?,
        name: r.try_get(1)?,
        format: r.try_get(2)?,
        cols: r.try_get(3)?,
        rows: r.try_get(4)?,
        cell_dx: r.try_get(5)?,
        cell_dy: r.try_get(6)?,
        origin_x: r.try_get(7)?,
        origin_y: r.try_get(8)?,
        max_x: r.try_get(9)?,
        max_y: r.try_get(10)?,
        z_min: r.try_get(11)?,
        z_max: r.try_get(12)?,
        nodata_cells: r.try_get(13)?,
        crs: r.try_get(14)?,
        sha256: r.try_get(15)?,
        file: r.try_get(16)?,
        created_at: r.try_get(17)?,
        geodetic_anchor: match anchor {
            [Some(x_m), Some(y_m), Some(lat_deg), Some(lon_deg)] => Some(GeodeticAnchor { x_m, y_m, lat_deg, lon_deg }),
            _ => None,
        },
        anchor_source: r.try_get(22)?,
        vertical_crs: r.try_get(23)?,
        height_unit: r.try_get(24)?,
        planning_frame: r.try_get(25)?,
    })
}

impl TerrainStore for PgStore {
    fn insert_terrain(&self, t: &TerrainRecord) -> Result<(), StoreError> {
        let sql = format!(
            "INSERT INTO terrains ({TERRAIN_COLS}) VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, \
             $14, $15, $16, $17, $18, $19, $20, $21, $22, $23, $24, $25, $26) ON CONFLICT (id) DO NOTHING"
        );
        let a = t.geodetic_anchor;
        let anchor = [a.map(|a| a.x_m), a.map(|a| a.y_m), a.map(|a| a.lat_deg), a.map(|a| a.lon_deg)];
        let params: [&(dyn ToSql + Sync); 26] = [
            &t.id,
            &t.name,
            &t.format,
            &t.cols,
            &t.rows,
            &t.cell_dx,
            &t.cell_dy,
            &t.origin_x,
            &t.origin_y,
            &t.max_x,
            &t.max_y,
            &t.z_min,
            &t.z_max,
            &t.nodata_cells,
            &t.crs,
            &t.sha256,
            &t.file,
            &t.created_at,
            &anchor[0],
            &anchor[1],
            &anchor[2],
            &anchor[3],
            &t.anchor_source,
            &t.vertical_crs,
            &t.height_unit,
            &t.planning_frame,
        ];
        let n = self.conn()?.execute(&sql, &params)?;
        if n == 1 { Ok(()) } else { Err(StoreError::Duplicate(t.id.clone())) }
    }

    fn get_terrain(&self, id: &str) -> Result<Option<TerrainRecord>, StoreError> {
        let sql = format!("SELECT {TERRAIN_COLS} FROM terrains WHERE id = $1");
        self.conn()?.query_opt(&sql, &[&id])?.as_ref().map(terrain_from_row).transpose()
    }

    fn list_terrains(&self) -> Result<Vec<TerrainRecord>, StoreError> {
        let sql = format!("SELECT {TERRAIN_COLS} FROM terrains ORDER BY created_at DESC, id");
        self.conn()?.query(&sql, &[])?.iter().map(terrain_from_row).collect()
    }

    fn delete_terrain(&self, id: &str) -> Result<Option<TerrainRecord>, StoreError> {
        let mut c = self.conn()?;
        let mut tx = c.transaction()?;
        let sql = format!("SELECT {TERRAIN_COLS} FROM terrains WHERE id = $1 FOR UPDATE");
        let Some(row) = tx.query_opt(&sql, &[&id])? else { return Ok(None) };
        let record = terrain_from_row(&row)?;
        let busy: bool = tx
            .query_one(
                "SELECT EXISTS (SELECT 1 FROM jobs WHERE terrain_id = $1 AND status IN ('queued', 'running'))",
                &[&id],
            )?
            .try_get(0)?;
        if busy {
            return Err(StoreError::TerrainInUse(id.to_string()));
        }
        tx.execute("DELETE FROM terrains WHERE id = $1", &[&id])?;
        tx.commit()?;
        Ok(Some(record))
    }
}
