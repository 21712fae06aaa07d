//! `/v1/terrains`: upload (raw file or synthetic JSON), list, get, delete.

use std::sync::OnceLock;

use axum::Router;
use axum::body::Body;
use axum::extract::{Path, Request, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use futures_util::StreamExt;
use serde::Deserialize;
use tokio::io::AsyncWriteExt;

use super::extract::{ApiJson, ApiQuery, is_json, too_large};
use super::views::{TerrainList, TerrainView};
use crate::request::shape::{Schema, components_of};
use crate::service::api::budget::{DecodeReservation, check_decode_ratio};
use crate::service::api::error::{ApiError, Code, Problem};
use crate::service::api::state::AppState;
use crate::service::store::{StoreError, TerrainRecord};
use crate::service::terrains::{AnchorPoint, AnchorRequest, Position, TerrainError, map_file};
use crate::terrain::crs::{CrsError, TerrainCrs};
use crate::terrain::formats::{ReadLimits, decode_footprint};
use crate::terrain::synthetic::{SyntheticSpec, generate_footprint, validate_spec};

/// The routes.
pub fn router() -> Router<AppState> {
    Router::new()
        .route("/v1/terrains", get(list_terrains).post(create_terrain))
        .route("/v1/terrains/{id}", get(get_terrain).delete(delete_terrain))
}

/// `?name=&crs=&lat=&lon=&anchor=` of an upload.
#[derive(Debug, Deserialize, utoipa::IntoParams)]
#[into_params(parameter_in = Query)]
pub struct UploadQuery {
    /// Display name (default: the id), 1 to 200 characters, not all blank.
    #[param(min_length = 1, max_length = 200, pattern = "\\S")]
    pub name: Option<String>,
    /// The file's CRS, `EPSG:NNNN` (projected or geographic), optionally
    /// `+VVVV` for the heights' vertical CRS (e.g. `EPSG:2264+6360`): for an ESRI
    /// ASCII or Surfer grid, whose files name none; for a GeoTIFF it must be the
    /// file's own (422 otherwise). Coordinates, cell sizes and heights are then
    /// converted to metres and positions are exact. Not with `lat`/`lon` (422).
    #[param(example = "EPSG:32616")]
    pub crs: Option<String>,
    /// Latitude (WGS 84, degrees north, -89 to 89) of the point named by `anchor`,
    /// for a terrain in an unknown local frame: places it approximately (the frame
    /// is taken as true-scale and north-up about that point; the bound is shown as
    /// `position.max_position_error_m`). With `lon` (422 without); not with `crs`.
    #[param(minimum = -89.0, maximum = 89.0)]
    pub lat: Option<f64>,
    /// Longitude (WGS 84, degrees east, -180 to 180) of that point. With `lat`.
    #[param(minimum = -180.0, maximum = 180.0)]
    pub lon: Option<f64>,
    /// Which point `lat`/`lon` are for: `lower_left` (default; the terrain's `origin`
    /// corner) or `center` (the middle of its extent, which quarters the export error).
    #[param(inline)]
    pub anchor: Option<AnchorPoint>,
}

impl UploadQuery {
    /// How the upload is to be placed on Earth, checked.
    fn position(&self) -> Result<Position, ApiError> {
        let anchor = self.anchor_request()?;
        let Some(text) = &self.crs else { return Ok(anchor.map_or(Position::None, Position::Anchor)) };
        if anchor.is_some() {
            return Err(ApiError::new(
                Code::InvalidField,
                "give either crs (exact) or lat/lon (approximate, for an unknown local frame), not both",
            )
            .field("crs"));
        }
        match TerrainCrs::parse(text) {
            Ok(crs) => Ok(Position::Crs(crs)),
            Err(e @ CrsError::Syntax(_)) => Err(ApiError::new(Code::InvalidField, e.to_string()).field("crs")),
            Err(e) => Err(ApiError::new(Code::UnsupportedCrs, e.to_string()).field("crs")),
        }
    }

    /// The geodetic anchor asked for, checked.
    fn anchor_request(&self) -> Result<Option<AnchorRequest>, ApiError> {
        let (lat_deg, lon_deg) = match (self.lat, self.lon) {
            (None, None) if self.anchor.is_some() => {
                return Err(ApiError::new(Code::InvalidField, "anchor needs lat and lon").field("anchor"));
            }
            (None, None) => return Ok(None),
            (Some(_), None) => return Err(ApiError::new(Code::InvalidField, "lat needs lon").field("lon")),
            (None, Some(_)) => return Err(ApiError::new(Code::InvalidField, "lon needs lat").field("lat")),
            (Some(lat), Some(lon)) => (lat, lon),
        };
        if !(lat_deg.is_finite() && (-89.0..=89.0).contains(&lat_deg)) {
            return Err(ApiError::new(Code::InvalidField, "must be a latitude from -89 to 89 degrees").field("lat"));
        }
        if !(lon_deg.is_finite() && (-180.0..=180.0).contains(&lon_deg)) {
            return Err(ApiError::new(Code::InvalidField, "must be a longitude from -180 to 180 degrees").field("lon"));
        }
        Ok(Some(AnchorRequest { lat_deg, lon_deg, at: self.anchor.unwrap_or_default() }))
    }
}

/// A synthetic terrain request.
#[derive(Debug, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SyntheticRequest {
    /// Display name, 1 to 200 characters, not all blank.
    #[schema(min_length = 1, max_length = 200, pattern = "\\S")]
    pub name: Option<String>,
    /// `{cols, rows, cell_m, origin?, base: {kind: flat|fractal, ...}, peaks?}`.
    #[schema(value_type = super::schemas::SyntheticSpecDoc)]
    pub synthetic: SyntheticSpec,
}

impl Schema for SyntheticRequest {
    const NAME: &'static str = "SyntheticRequest";

    fn components() -> &'static serde_json::Value {
        static COMPONENTS: OnceLock<serde_json::Value> = OnceLock::new();
        COMPONENTS.get_or_init(components_of::<SyntheticRequest>)
    }
}

fn check_name(name: Option<&String>) -> Result<(), ApiError> {
    match name {
        Some(n) if n.trim().is_empty() || n.chars().count() > 200 => {
            Err(ApiError::new(Code::InvalidField, "must be 1 to 200 characters").field("name"))
        }
        _ => Ok(()),
    }
}

fn terrain_error(e: TerrainError) -> ApiError {
    match e {
        TerrainError::UnknownFormat(f) => ApiError::new(Code::UnsupportedTerrainFormat, f.to_string()),
        TerrainError::Invalid(m) => ApiError::new(Code::InvalidTerrain, m),
        TerrainError::Crs(m) => ApiError::new(Code::UnsupportedCrs, m),
        TerrainError::TooLarge(m) => ApiError::new(Code::LimitExceeded, m).limit("max_terrain_cells"),
        TerrainError::Degenerate { message, bound } => ApiError::new(Code::InvalidTerrain, message).limit(bound),
        TerrainError::Store(s) => s.into(),
    }
}

fn created(view: TerrainView) -> Response {
    let location = format!("/v1/terrains/{}", view.id);
    (StatusCode::CREATED, [(header::LOCATION, location)], axum::Json(view)).into_response()
}

/// Registers a terrain.
#[utoipa::path(post, path = "/v1/terrains", tag = "terrains",
    params(UploadQuery),
    request_body(description = "The raw DEM file (format detected from the bytes), or JSON `{name, synthetic}`",
        content(
            (Vec<u8> = "application/octet-stream"),
            (SyntheticRequest = "application/json"),
        )),
    responses(
        (status = 201, description = "Stored", body = TerrainView,
            headers(("Location" = String, description = "/v1/terrains/{id}"))),
        (status = 400, description = "Malformed JSON or query", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Over max_upload_bytes, max_json_bytes, or a body over max_decode_bytes", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Unknown terrain format or multipart body", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid terrain (also a cell size, aspect ratio or extent out of bounds, named in `limit`), synthetic spec, lat/lon/anchor, crs (unsupported_crs for an unknown or unsupported one, invalid_terrain for one contradicting the file's), or over max_terrain_cells, max_decode_bytes or max_decode_ratio (a header declaring more decoded bytes than max_decode_ratio times the body)", body = Problem, content_type = "application/problem+json"),
        (status = 429, description = "Too many requests", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Concurrent decodes hold the max_decode_bytes budget (decode_budget_full, with Retry-After)", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn create_terrain(
    State(state): State<AppState>,
    ApiQuery(query): ApiQuery<UploadQuery>,
    headers: HeaderMap,
    req: Request,
) -> Result<Response, ApiError> {
    let position = query.position()?;
    check_name(query.name.as_ref())?;
    if is_json(&headers) {
        let anchor = match &position {
            Position::Crs(_) => {
                return Err(ApiError::new(
                    Code::InvalidField,
                    "crs is for an uploaded file; a synthetic terrain takes lat/lon",
                )
                .field("crs"));
            }
            Position::Anchor(a) => Some(*a),
            Position::None => None,
        };
        let ApiJson { value: body, .. } = ApiJson::<SyntheticRequest>::from_request_inner(req, &state).await?;
        check_name(body.name.as_ref())?;
        validate_spec(&body.synthetic, "synthetic")
            .map_err(|f| ApiError::new(Code::InvalidField, f.to_string()).field(&f.field))?;
        let max = state.cfg.limits.max_terrain_cells;
        let mut held = DecodeReservation::default();
        let footprint = generate_footprint(&body.synthetic, max);
        state.decode_budget.reserve(&mut held, footprint, Code::LimitExceeded).await?;
        let rec = state
            .blocking(move |s| {
                let name = body.name.clone().unwrap_or_else(|| "synthetic".to_string());
                s.files
                    .register_synthetic(s.store.as_ref(), None, &name, &body.synthetic, anchor, max)
                    .map_err(terrain_error)
            })
            .await?;
        drop(held);
        return Ok(created(TerrainView::from(&rec)));
    }
    let ct = headers.get(header::CONTENT_TYPE).and_then(|v| v.to_str().ok()).unwrap_or("");
    if ct.starts_with("multipart/") {
        return Err(ApiError::new(
            Code::UnsupportedMediaType,
            "send the file itself as the body (e.g. curl -H 'content-type: application/octet-stream' \
             --data-binary @dem.tif), not a multipart form",
        ));
    }
    let rec = upload_file(&state, &headers, req.into_body(), query.name, position).await?;
    Ok(created(TerrainView::from(&rec)))
}

/// Receives a raw DEM into a temporary file, reserves its decode footprint from the
/// budget, then parses and stores it. The temporary file never outlives the call
/// (nor the request, if the client goes away).
async fn upload_file(
    state: &AppState,
    headers: &HeaderMap,
    body: Body,
    name: Option<String>,
    position: Position,
) -> Result<TerrainRecord, ApiError> {
    let limit = state.cfg.limits.max_upload_bytes;
    let declared = headers.get(header::CONTENT_LENGTH).and_then(|v| v.to_str().ok()?.parse::<u64>().ok());
    if declared.is_some_and(|n| n > limit) {
        return Err(too_large(limit, "max_upload_bytes"));
    }
    // The body will be held in memory while it is parsed: reserve it before it comes.
    let mut held = DecodeReservation::default();
    if let Some(n) = declared {
        state.decode_budget.reserve(&mut held, n, Code::PayloadTooLarge).await?;
    }
    let temp = TempFile(state.files.temp_path());
    receive_and_register(state, &mut held, body, &temp.0, limit, name, position).await
}

/// An upload's temporary file, removed when the upload ends however it ends: a
/// refusal, a body that breaks off, or the request dropped (the client went away).
/// A registered upload has already moved it into place.
struct TempFile(std::path::PathBuf);

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

async fn receive_and_register(
    state: &AppState,
    held: &mut DecodeReservation,
    body: Body,
    temp: &std::path::Path,
    limit: u64,
    name: Option<String>,
    position: Position,
) -> Result<TerrainRecord, ApiError> {
    stream_to_file(body, temp, limit).await?;
    let max = state.cfg.limits.max_terrain_cells;
    let path = temp.to_path_buf();
    let (body_bytes, decoded) = state
        .blocking(move |_| {
            let bytes = map_file(&path).map_err(ApiError::internal)?;
            Ok::<_, ApiError>((bytes.len() as u64, decode_footprint(&bytes, &ReadLimits { max_cells: max })))
        })
        .await?;
    check_decode_ratio(decoded, body_bytes, state.cfg.limits.max_decode_ratio)?;
    state.decode_budget.reserve(held, body_bytes + decoded, Code::LimitExceeded).await?;
    let path = temp.to_path_buf();
    state
        .blocking(move |s| s.files.register_upload(s.store.as_ref(), &path, name, position, max).map_err(terrain_error))
        .await
}

async fn stream_to_file(body: Body, path: &std::path::Path, limit: u64) -> Result<(), ApiError> {
    let mut file = tokio::fs::File::create(path).await.map_err(disk_error)?;
    let mut stream = body.into_data_stream();
    let mut total = 0u64;
    while let Some(chunk) = stream.next().await {
        let chunk = chunk.map_err(|e| ApiError::new(Code::BadRequest, format!("the upload broke off: {e}")))?;
        total += chunk.len() as u64;
        if total > limit {
            return Err(too_large(limit, "max_upload_bytes"));
        }
        file.write_all(&chunk).await.map_err(disk_error)?;
    }
    if total == 0 {
        return Err(ApiError::new(Code::UnsupportedTerrainFormat, "the body is empty; send a DEM file"));
    }
    file.flush().await.map_err(disk_error)?;
    Ok(())
}

/// A write to the terrain directory failed: `insufficient_storage` when the disk is
/// full, else internal.
fn disk_error(e: std::io::Error) -> ApiError {
    StoreError::of_io(e).into()
}

/// Lists the terrains.
#[utoipa::path(get, path = "/v1/terrains", tag = "terrains",
    responses(
        (status = 200, description = "Newest first", body = TerrainList),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn list_terrains(State(state): State<AppState>) -> Result<axum::Json<TerrainList>, ApiError> {
    let rows = state.blocking(|s| s.store.list_terrains()).await?;
    Ok(axum::Json(TerrainList { terrains: rows.iter().map(TerrainView::from).collect() }))
}

/// One terrain.
#[utoipa::path(get, path = "/v1/terrains/{id}", tag = "terrains",
    params(("id" = String, Path, description = "Terrain id")),
    responses(
        (status = 200, description = "The terrain", body = TerrainView),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such terrain", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn get_terrain(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<axum::Json<TerrainView>, ApiError> {
    let key = id.clone();
    let row = state.blocking(move |s| s.store.get_terrain(&key)).await?;
    row.map(|r| axum::Json(TerrainView::from(&r))).ok_or_else(|| ApiError::not_found("terrain", &id))
}

/// Deletes a terrain that no queued or running job uses.
#[utoipa::path(delete, path = "/v1/terrains/{id}", tag = "terrains",
    params(("id" = String, Path, description = "Terrain id")),
    responses(
        (status = 204, description = "Deleted"),
        (status = 401, description = "API key missing or wrong", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such terrain", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "A queued or running job uses it", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn delete_terrain(State(state): State<AppState>, Path(id): Path<String>) -> Result<StatusCode, ApiError> {
    let key = id.clone();
    let gone = state
        .blocking(move |s| {
            let row = s.store.delete_terrain(&key)?;
            if let Some(r) = &row {
                s.files.forget(s.store.as_ref(), r);
            }
            Ok::<_, crate::service::store::StoreError>(row)
        })
        .await?;
    gone.map(|_| StatusCode::NO_CONTENT).ok_or_else(|| ApiError::not_found("terrain", &id))
}
