//! An MBTiles file (SQLite): its metadata table and its tiles by XYZ address (MBTiles rows count
//! from the south, TMS, so the row is flipped). Opened read-only.

use std::path::Path;
use std::sync::{Mutex, MutexGuard};

use rusqlite::{Connection, OpenFlags, OptionalExtension};

use super::{bounds_of, TileInfo, TilesError, IMAGE_FORMATS, MAX_ZOOM};

/// An open MBTiles file.
pub struct Mbtiles {
    conn: Mutex<Connection>,
    info: TileInfo,
}

impl Mbtiles {
    /// Open `path` read-only and read its metadata; the tiles are served at `url`.
    pub fn open(path: &Path, url: &str) -> Result<Self, TilesError> {
        let shown = path.display().to_string();
        let not = |reason: String| TilesError::NotTiles {
            path: shown.clone(),
            reason,
        };
        let conn = Connection::open_with_flags(
            path,
            OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX,
        )?;
        let meta = |name: &str| -> Result<Option<String>, TilesError> {
            conn.query_row("SELECT value FROM metadata WHERE name = ?1", [name], |r| {
                r.get::<_, String>(0)
            })
            .optional()
            .map_err(|e| not(format!("no MBTiles metadata table ({e})")))
        };
        let format = meta("format")?.unwrap_or_else(|| "png".into());
        if !IMAGE_FORMATS.contains(&format.as_str()) {
            return Err(not(format!(
                "format {format:?} is not an image tile format (png, jpg, webp)"
            )));
        }
        let zoom = |name: &str, default: u8| -> Result<u8, TilesError> {
            match meta(name)? {
                None => Ok(default),
                Some(text) => text
                    .trim()
                    .parse::<u8>()
                    .ok()
                    .filter(|z| *z <= MAX_ZOOM)
                    .ok_or_else(|| not(format!("{name} {text:?} is not a zoom of 0-{MAX_ZOOM}"))),
            }
        };
        let minzoom = zoom("minzoom", 0)?;
        let maxzoom = zoom("maxzoom", 19)?;
        let bounds = match meta("bounds")? {
            None => None,
            Some(text) => Some(bounds_of(&text).ok_or_else(|| {
                not(format!(
                    "bounds {text:?} is not west,south,east,north in degrees"
                ))
            })?),
        };
        conn.query_row("SELECT count(*) FROM tiles LIMIT 1", [], |r| {
            r.get::<_, i64>(0)
        })
        .map_err(|e| not(format!("no MBTiles tiles table ({e})")))?;
        let info = TileInfo {
            url: url.to_string(),
            format,
            minzoom,
            maxzoom,
            bounds,
            name: meta("name")?,
            attribution: meta("attribution")?,
        };
        Ok(Self {
            conn: Mutex::new(conn),
            info,
        })
    }

    /// The file's metadata.
    pub fn info(&self) -> &TileInfo {
        &self.info
    }

    /// The tile at XYZ `z`/`x`/`y`, `None` when the file has none there.
    pub fn tile(&self, z: u8, x: u32, y: u32) -> Result<Option<Vec<u8>>, TilesError> {
        let Some(row) = tms_row(z, x, y) else {
            return Ok(None);
        };
        Ok(self
            .lock()
            .query_row(
                "SELECT tile_data FROM tiles WHERE zoom_level = ?1 AND tile_column = ?2 AND tile_row = ?3",
                rusqlite::params![z, x, row],
                |r| r.get::<_, Vec<u8>>(0),
            )
            .optional()?)
    }

    fn lock(&self) -> MutexGuard<'_, Connection> {
        self.conn.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// The MBTiles (TMS) row of XYZ tile `z`/`x`/`y`; `None` outside the zoom's grid.
pub fn tms_row(z: u8, x: u32, y: u32) -> Option<u32> {
    if z > MAX_ZOOM {
        return None;
    }
    let n = 1u64 << z;
    if u64::from(x) >= n || u64::from(y) >= n {
        return None;
    }
    u32::try_from(n - 1 - u64::from(y)).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_flipped_and_addresses_outside_the_grid_have_none() {
        assert_eq!(tms_row(0, 0, 0), Some(0));
        assert_eq!(tms_row(1, 0, 0), Some(1));
        assert_eq!(tms_row(1, 1, 1), Some(0));
        assert_eq!(tms_row(3, 2, 5), Some(2));
        assert_eq!(tms_row(1, 2, 0), None);
        assert_eq!(tms_row(1, 0, 2), None);
        assert_eq!(tms_row(31, 0, 0), None);
    }
}
