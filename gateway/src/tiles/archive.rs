//! A PMTiles v3 archive (one file: header, directories, tiles by Hilbert id), read through the
//! `pmtiles` crate's memory-mapped reader. Its image tiles are handed out decompressed.

use std::path::Path;

use pmtiles::{AsyncPmTilesReader, MmapBackend, NoCache, TileCoord, TileType};

use super::{valid_bounds, TileInfo, TilesError, MAX_ZOOM};

/// An open PMTiles archive.
pub struct Archive {
    reader: AsyncPmTilesReader<MmapBackend, NoCache>,
    info: TileInfo,
}

impl Archive {
    /// Open `path` and read its header and metadata; the tiles are served at `url`.
    pub async fn open(path: &Path, url: &str) -> Result<Self, TilesError> {
        let not = |reason: String| TilesError::NotTiles {
            path: path.display().to_string(),
            reason,
        };
        let reader = AsyncPmTilesReader::new_with_path(path)
            .await
            .map_err(|e| not(format!("not a PMTiles v3 archive ({e})")))?;
        let header = reader.get_header();
        let format = match header.tile_type {
            TileType::Png => "png",
            TileType::Jpeg => "jpg",
            TileType::Webp => "webp",
            other => {
                return Err(not(format!(
                    "tile type {other:?} is not an image tile format (png, jpg, webp)"
                )))
            }
        };
        if header.min_zoom > header.max_zoom || header.max_zoom > MAX_ZOOM {
            return Err(not(format!(
                "zooms {}-{} are not within 0-{MAX_ZOOM}",
                header.min_zoom, header.max_zoom
            )));
        }
        let bounds = valid_bounds([
            header.min_longitude,
            header.min_latitude,
            header.max_longitude,
            header.max_latitude,
        ]);
        // The metadata is optional JSON; only its name and attribution are shown.
        let metadata: serde_json::Value = reader
            .get_metadata()
            .await
            .ok()
            .and_then(|text| serde_json::from_str(&text).ok())
            .unwrap_or_default();
        let text = |key: &str| metadata[key].as_str().map(str::to_string);
        let info = TileInfo {
            url: url.to_string(),
            format: format.to_string(),
            minzoom: header.min_zoom,
            maxzoom: header.max_zoom,
            bounds,
            name: text("name"),
            attribution: text("attribution"),
        };
        Ok(Self { reader, info })
    }

    /// The archive's description.
    pub fn info(&self) -> &TileInfo {
        &self.info
    }

    /// The tile at XYZ `z`/`x`/`y`, decompressed; `None` outside the grid or where the archive
    /// has none.
    pub async fn tile(&self, z: u8, x: u32, y: u32) -> Result<Option<Vec<u8>>, TilesError> {
        if z > MAX_ZOOM {
            return Ok(None);
        }
        let Ok(coord) = TileCoord::new(z, x, y) else {
            return Ok(None);
        };
        Ok(self
            .reader
            .get_tile_decompressed(coord)
            .await?
            .map(|bytes| bytes.to_vec()))
    }
}
