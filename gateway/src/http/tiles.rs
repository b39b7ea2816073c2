//! `GET /api/tiles` and `GET /api/tiles/{z}/{x}/{y}`: the map tiles of `gateway --tiles FILE`
//! (MBTiles or PMTiles),
//! so the page has a chart with no internet. Without a file the description is 204 (nothing to
//! describe, and no error for the page's console to report) and every tile 404.

use axum::extract::rejection::PathRejection;
use axum::extract::{Path, State};
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::Json;

use super::error::ErrorBody;
use super::{ApiError, AppState};
use crate::tiles::{TileInfo, Tiles};

/// Where the tiles are served (Leaflet's XYZ template).
pub const TILE_URL: &str = "/api/tiles/{z}/{x}/{y}";
/// How long a browser may keep a tile, s (the file does not change while the gateway runs).
const TILE_MAX_AGE_S: u32 = 3600;

fn no_tiles() -> ApiError {
    ApiError::new(
        StatusCode::NOT_FOUND,
        "this gateway serves no map tiles (start it with --tiles FILE, an .mbtiles or .pmtiles file)",
    )
}

fn tiles_of(state: &AppState) -> Result<&Tiles, ApiError> {
    state.tiles.as_deref().ok_or_else(no_tiles)
}

/// The tile file's description: where its tiles are, their format, zooms and bounds.
#[utoipa::path(get, path = "/tiles", tag = "map",
    responses(
        (status = 200, description = "The tile set", body = TileInfo),
        (status = 204, description = "This gateway has no tile file (started without --tiles)"),
    ))]
pub async fn get_tiles(State(state): State<AppState>) -> Response {
    match state.tiles.as_deref() {
        Some(tiles) => Json(tiles.info().clone()).into_response(),
        None => StatusCode::NO_CONTENT.into_response(),
    }
}

/// One tile by its XYZ address.
#[utoipa::path(get, path = "/tiles/{z}/{x}/{y}", tag = "map",
    params(
        ("z" = u8, Path, description = "Zoom, 0-30"),
        ("x" = u32, Path, description = "Column from the west"),
        ("y" = u32, Path, description = "Row from the north (XYZ; the file's TMS row is flipped)"),
    ),
    responses(
        (status = 200, description = "The tile image", content_type = "image/png"),
        (status = 400, description = "An address that is not three whole numbers", body = ErrorBody),
        (status = 404, description = "No tile there, or no tile file", body = ErrorBody),
        (status = 503, description = "The tile file could not be read", body = ErrorBody),
    ))]
pub async fn get_tile(
    State(state): State<AppState>,
    address: Result<Path<(u8, u32, u32)>, PathRejection>,
) -> Result<Response, ApiError> {
    let tiles = tiles_of(&state)?;
    let Path((z, x, y)) = address.map_err(|e| {
        ApiError::new(
            StatusCode::BAD_REQUEST,
            format!(
                "tile address: {} (z 0-255, x and y whole numbers)",
                e.body_text()
            ),
        )
    })?;
    match tiles.tile(z, x, y).await {
        Ok(Some(bytes)) => Ok((
            [
                (header::CONTENT_TYPE, tiles.content_type().to_string()),
                (
                    header::CACHE_CONTROL,
                    format!("public, max-age={TILE_MAX_AGE_S}"),
                ),
            ],
            bytes,
        )
            .into_response()),
        Ok(None) => Err(ApiError::new(
            StatusCode::NOT_FOUND,
            format!("no tile at {z}/{x}/{y}"),
        )),
        Err(e) => {
            tracing::error!("tiles: {e}");
            Err(ApiError::new(
                StatusCode::SERVICE_UNAVAILABLE,
                format!("the tile file could not be read: {e}"),
            ))
        }
    }
}
