//! Map tiles from a local file (`gateway --tiles FILE`), for a browser with no internet: an
//! MBTiles database or a PMTiles v3 archive, told apart by the file's first bytes, each served by
//! XYZ address with its description. Read-only; the file is never changed.

mod archive;
mod mbtiles;

use std::io::Read;
use std::path::Path;

use serde::Serialize;

pub use mbtiles::tms_row;

/// Deepest zoom a tile address may have (Web Mercator tiles stop well before this).
pub const MAX_ZOOM: u8 = 30;

/// The image formats a tile file may hold (Leaflet shows them as a raster layer).
const IMAGE_FORMATS: [&str; 4] = ["png", "jpg", "jpeg", "webp"];

/// Why a tile file cannot be served.
#[derive(Debug, thiserror::Error)]
pub enum TilesError {
    #[error("tile file: {0}")]
    Sqlite(#[from] rusqlite::Error),
    #[error("tile file: {0}")]
    Pmtiles(#[from] pmtiles::PmtError),
    #[error("tile file {path}: {reason}")]
    NotTiles { path: String, reason: String },
}

/// What the page needs to show the tiles: `GET /api/tiles`.
#[derive(Debug, Clone, Serialize, PartialEq, utoipa::ToSchema)]
pub struct TileInfo {
    /// Template of the tile addresses, `{z}/{x}/{y}` XYZ (Leaflet's).
    pub url: String,
    /// `png`, `jpg` or `webp`.
    pub format: String,
    pub minzoom: u8,
    pub maxzoom: u8,
    /// West, south, east, north, degrees.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bounds: Option<[f64; 4]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub attribution: Option<String>,
}

/// An open tile file of either kind.
pub enum Tiles {
    Mbtiles(mbtiles::Mbtiles),
    Pmtiles(archive::Archive),
}

impl Tiles {
    /// Open `path` (MBTiles or PMTiles, by its first bytes) and read its description; the tiles
    /// are served at `url`. An error names the file and what is wrong with it.
    pub async fn open(path: &Path, url: &str) -> Result<Self, TilesError> {
        let not = |reason: String| TilesError::NotTiles {
            path: path.display().to_string(),
            reason,
        };
        if !path.is_file() {
            return Err(not("no such file".into()));
        }
        let mut magic = [0u8; 7];
        let is_pmtiles = std::fs::File::open(path)
            .and_then(|mut f| f.read_exact(&mut magic))
            .is_ok()
            && &magic == b"PMTiles";
        if is_pmtiles {
            Ok(Self::Pmtiles(archive::Archive::open(path, url).await?))
        } else {
            Ok(Self::Mbtiles(mbtiles::Mbtiles::open(path, url)?))
        }
    }

    /// The file's description.
    pub fn info(&self) -> &TileInfo {
        match self {
            Self::Mbtiles(t) => t.info(),
            Self::Pmtiles(t) => t.info(),
        }
    }

    /// The MIME type of the tiles.
    pub fn content_type(&self) -> &'static str {
        match self.info().format.as_str() {
            "jpg" | "jpeg" => "image/jpeg",
            "webp" => "image/webp",
            _ => "image/png",
        }
    }

    /// The tile at XYZ `z`/`x`/`y`, `None` when the file has none there.
    pub async fn tile(&self, z: u8, x: u32, y: u32) -> Result<Option<Vec<u8>>, TilesError> {
        match self {
            Self::Mbtiles(t) => t.tile(z, x, y),
            Self::Pmtiles(t) => t.tile(z, x, y).await,
        }
    }
}

/// West, south, east, north in degrees from `w,s,e,n` text; `None` unless all four are in range.
fn bounds_of(text: &str) -> Option<[f64; 4]> {
    let v: Vec<f64> = text
        .split(',')
        .map(|s| s.trim().parse::<f64>().ok())
        .collect::<Option<_>>()?;
    let [w, s, e, n]: [f64; 4] = v.try_into().ok()?;
    valid_bounds([w, s, e, n])
}

/// `bounds` if every value is a finite degree in range and south is not north of north.
fn valid_bounds(bounds: [f64; 4]) -> Option<[f64; 4]> {
    let [w, s, e, n] = bounds;
    let ok = bounds.iter().all(|v| v.is_finite())
        && (-180.0..=180.0).contains(&w)
        && (-180.0..=180.0).contains(&e)
        && (-90.0..=90.0).contains(&s)
        && (-90.0..=90.0).contains(&n)
        && s <= n;
    ok.then_some(bounds)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_must_be_four_degrees_in_range() {
        assert_eq!(
            bounds_of("11.4, 58.2, 11.5, 58.3"),
            Some([11.4, 58.2, 11.5, 58.3])
        );
        assert_eq!(bounds_of("11.4,58.2,11.5"), None);
        assert_eq!(bounds_of("11.4,95,11.5,96"), None);
        assert_eq!(bounds_of("a,b,c,d"), None);
        assert_eq!(valid_bounds([f64::NAN, 0.0, 1.0, 1.0]), None);
    }
}
