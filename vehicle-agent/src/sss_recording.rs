//! Real sidescan recordings as pings for the detector: SAM's waterfall (8-bit PNG or CSV, 2000
//! columns, port far->near then starboard near->far) and XTF files (through the `xtf` crate).
//!
//! Bytes in, pings out (index 0 at nadir on both sides, oldest ping first): no files or clocks
//! here; the CLI reads the bytes. Bad input is a [`RecordingError`] naming what is wrong.

use std::fmt;

/// Samples a side in SAM's waterfall (DeepVision, testdata/sidescan/README.md).
pub const SAM_SIDE_SAMPLES: usize = 1000;
/// SAM's slant range is not recorded; a nominal range, m, so pings carry a resolution. Only
/// sample indices are compared with the hand-marked fixtures.
pub const SAM_NOMINAL_RANGE_M: f64 = 50.0;

/// What kind of file a recording came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecordingKind {
    /// SAM's waterfall image: row 0 is the newest ping.
    SamPng,
    /// SAM's waterfall as CSV, one ping a line, newest first like the PNG.
    SamCsv,
    /// An XTF file, pings in file order (oldest first).
    Xtf,
}

/// One ping of both sides.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedPing {
    /// The ping's number in the source: the PNG/CSV row, or the XTF ping's order in the file.
    /// The hand-marked fixtures count pings this way.
    pub row: usize,
    /// Port samples, index 0 at nadir.
    pub port: Vec<f32>,
    /// Starboard samples, index 0 at nadir.
    pub starboard: Vec<f32>,
    /// Slant range of the samples, m.
    pub range_m: f64,
}

/// A whole recording, oldest ping first.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    pub kind: RecordingKind,
    pub pings: Vec<RecordedPing>,
    /// Rows of the source (the waterfall drawing keeps the source's order).
    pub rows: usize,
}

/// Why a recording could not be read.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    #[error("not a PNG waterfall: {0}")]
    Png(#[from] png::DecodingError),
    #[error("the PNG is {found}, expected 8-bit greyscale")]
    PngFormat { found: String },
    #[error("{what} has {found} columns, expected {expected} (two sides of {SAM_SIDE_SAMPLES})")]
    Columns {
        what: String,
        found: usize,
        expected: usize,
    },
    #[error("line {line}, field {field}: {text:?} is not a grey level 0-255")]
    Csv {
        line: usize,
        field: usize,
        text: String,
    },
    #[error("XTF: {0}")]
    Xtf(#[from] xtf::XtfError),
    #[error("XTF ping {ping} has no {side} channel")]
    XtfChannel { ping: usize, side: &'static str },
    #[error("XTF ping {ping}: {why}")]
    XtfPing { ping: usize, why: String },
    #[error("the recording holds no pings")]
    Empty,
    #[error("unknown recording type {0:?}: expected .png, .csv or .xtf")]
    UnknownKind(String),
}

impl fmt::Display for RecordingKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            RecordingKind::SamPng => "SAM waterfall PNG",
            RecordingKind::SamCsv => "SAM waterfall CSV",
            RecordingKind::Xtf => "XTF",
        })
    }
}

impl RecordingKind {
    /// The kind a file name says (its extension).
    pub fn from_name(name: &str) -> Result<Self, RecordingError> {
        let lower = name.to_ascii_lowercase();
        if lower.ends_with(".png") {
            Ok(RecordingKind::SamPng)
        } else if lower.ends_with(".csv") {
            Ok(RecordingKind::SamCsv)
        } else if lower.ends_with(".xtf") {
            Ok(RecordingKind::Xtf)
        } else {
            Err(RecordingError::UnknownKind(name.to_string()))
        }
    }
}

/// Read a recording of `kind` from its bytes.
pub fn parse(kind: RecordingKind, bytes: &[u8]) -> Result<Recording, RecordingError> {
    let rec = match kind {
        RecordingKind::SamPng => sam_rows(kind, png_rows(bytes)?)?,
        RecordingKind::SamCsv => sam_rows(kind, csv_rows(bytes)?)?,
        RecordingKind::Xtf => xtf_pings(bytes)?,
    };
    if rec.pings.is_empty() {
        return Err(RecordingError::Empty);
    }
    Ok(rec)
}

/// The rows of an 8-bit greyscale PNG.
fn png_rows(bytes: &[u8]) -> Result<Vec<Vec<u8>>, RecordingError> {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info()?;
    let (color, depth) = reader.output_color_type();
    if color != png::ColorType::Grayscale || depth != png::BitDepth::Eight {
        return Err(RecordingError::PngFormat {
            found: format!("{color:?} {depth:?}"),
        });
    }
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf)?;
    let w = info.width as usize;
    Ok(buf[..info.buffer_size()]
        .chunks(info.line_size.max(w).max(1))
        .take(info.height as usize)
        .map(|r| r[..w].to_vec())
        .collect())
}

/// The rows of a CSV of grey levels.
fn csv_rows(bytes: &[u8]) -> Result<Vec<Vec<u8>>, RecordingError> {
    let text = String::from_utf8_lossy(bytes);
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let row = line
            .split(',')
            .enumerate()
            .map(|(k, s)| {
                s.trim().parse::<u8>().map_err(|_| RecordingError::Csv {
                    line: i + 1,
                    field: k + 1,
                    text: s.to_string(),
                })
            })
            .collect::<Result<Vec<u8>, _>>()?;
        rows.push(row);
    }
    Ok(rows)
}

/// SAM's rows (newest first, port far->near, starboard near->far) as pings, oldest first.
fn sam_rows(kind: RecordingKind, rows: Vec<Vec<u8>>) -> Result<Recording, RecordingError> {
    let expected = 2 * SAM_SIDE_SAMPLES;
    let n = rows.len();
    let mut pings = Vec::with_capacity(n);
    for (row, r) in rows.iter().enumerate().rev() {
        if r.len() != expected {
            return Err(RecordingError::Columns {
                what: format!("row {row}"),
                found: r.len(),
                expected,
            });
        }
        let (p, s) = r.split_at(SAM_SIDE_SAMPLES);
        pings.push(RecordedPing {
            row,
            port: p.iter().rev().map(|&v| f32::from(v)).collect(),
            starboard: s.iter().map(|&v| f32::from(v)).collect(),
            range_m: SAM_NOMINAL_RANGE_M,
        });
    }
    Ok(Recording {
        kind,
        pings,
        rows: n,
    })
}

/// Every sonar ping of an XTF file, both sides near to far.
fn xtf_pings(bytes: &[u8]) -> Result<Recording, RecordingError> {
    let reader = xtf::XtfReader::new(bytes)?;
    let mut pings = Vec::new();
    for (i, p) in reader.pings().enumerate() {
        let p = p?;
        let side = |kind, name| {
            p.channel(kind).ok_or(RecordingError::XtfChannel {
                ping: i,
                side: name,
            })
        };
        let port = side(xtf::ChannelType::PORT, "port")?;
        let stbd = side(xtf::ChannelType::STARBOARD, "starboard")?;
        let m = port
            .metres_per_sample()
            .ok_or_else(|| RecordingError::XtfPing {
                ping: i,
                why: "no slant range".into(),
            })?;
        let port: Vec<f32> = port.near_to_far().iter().map(|&v| v as f32).collect();
        let range_m = m * port.len() as f64;
        if !(range_m.is_finite() && range_m > 0.0) {
            return Err(RecordingError::XtfPing {
                ping: i,
                why: format!("slant range {range_m} m"),
            });
        }
        pings.push(RecordedPing {
            row: i,
            port,
            starboard: stbd.near_to_far().iter().map(|&v| v as f32).collect(),
            range_m,
        });
    }
    let rows = pings.len();
    Ok(Recording {
        kind: RecordingKind::Xtf,
        pings,
        rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_csv_row_is_split_into_sides_with_nadir_first_and_oldest_ping_first() {
        let mut rows = String::new();
        for r in 0..2u8 {
            let line: Vec<String> = (0..2000)
                .map(|c| ((c % 250) as u8 + r).to_string())
                .collect();
            rows.push_str(&line.join(","));
            rows.push('\n');
        }
        let rec = parse(RecordingKind::SamCsv, rows.as_bytes()).unwrap();
        assert_eq!(rec.pings.len(), 2);
        assert_eq!(rec.pings[0].row, 1);
        // Column 999 (port nadir) is 999 % 250 = 249, plus the row.
        assert_eq!(rec.pings[0].port[0], 250.0);
        assert_eq!(rec.pings[1].starboard[0], 0.0);
        assert_eq!(rec.pings[1].starboard[999], 249.0);
    }

    #[test]
    fn bad_input_is_named() {
        assert!(matches!(
            parse(RecordingKind::SamCsv, b"1,2,x\n"),
            Err(RecordingError::Csv {
                line: 1,
                field: 3,
                ..
            })
        ));
        assert!(matches!(
            parse(RecordingKind::SamCsv, b"1,2,3\n"),
            Err(RecordingError::Columns { found: 3, .. })
        ));
        assert!(matches!(
            parse(RecordingKind::SamCsv, b"\n"),
            Err(RecordingError::Empty)
        ));
        assert!(parse(RecordingKind::SamPng, b"not a png").is_err());
        assert!(parse(RecordingKind::Xtf, b"not xtf").is_err());
        assert!(RecordingKind::from_name("a.jpg").is_err());
    }
}
