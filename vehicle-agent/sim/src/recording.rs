//! The real SAM recording vendored in `testdata/sidescan/sam-algae-farm/`, read into a waterfall
//! with its hand-made annotations (rope track and visible stretches, checked buoys, the seabed
//! trace's excluded stretches), for the sonar's calibration.
//!
//! The imperative shell around [`crate::sidescan_stats`]: reads files, refuses malformed ones with
//! the file and line; never changes them.

use std::path::{Path, PathBuf};

use hardware::Side;

use crate::sidescan_stats::{Annotations, ImageError, SideImage, Stretch, Waterfall};

/// Samples a side in the recording (SAM's DeepVision: 1000 a side; the PNG has 2000 columns,
/// port far to near, then starboard near to far).
pub const SIDE_SAMPLES: usize = 1000;
/// The waterfall image in the recording's directory.
pub const PNG_FILE: &str = "pings-rows3000-7607.png";
/// Where the seabed trace ran along other features, looked at by eye (`tests/peers/sss_data.py`,
/// SEABED_EXCLUDED): (first, last) pings, port then starboard.
pub const SEABED_EXCLUDED: [&[(usize, usize)]; 2] =
    [&[(0, 330), (2560, 2800)], &[(250, 520), (3330, 3760)]];

/// Why the recording could not be read.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    #[error("cannot read {path}: {problem}")]
    Io { path: String, problem: String },
    #[error("{path}: not a PNG the calibration can read: {problem}")]
    Png { path: String, problem: String },
    #[error("{path}: expected 8-bit greyscale of {expected} columns, got {problem}")]
    Layout {
        path: String,
        expected: usize,
        problem: String,
    },
    #[error("{path} line {line}: {problem}")]
    Csv {
        path: String,
        line: usize,
        problem: String,
    },
    #[error("waterfall: {0}")]
    Image(#[from] ImageError),
}

/// The vendored recording's directory, from this crate's source tree.
pub fn default_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../testdata/sidescan/sam-algae-farm")
}

/// The recording in `dir`: its waterfall and annotations.
pub fn load(dir: &Path) -> Result<(Waterfall, Annotations), RecordingError> {
    let png_path = dir.join(PNG_FILE);
    let waterfall = read_png(&png_path)?;
    let pings = waterfall.pings();
    let mut notes = Annotations {
        rope: [vec![None; pings], vec![None; pings]],
        seabed_excluded: SEABED_EXCLUDED.map(|s| s.to_vec()),
        ..Annotations::default()
    };
    let track = dir.join("rope-track.csv");
    for (line, fields) in read_csv(&track)? {
        let (side, ping, sample) = (
            side(&track, line, &fields[0])?,
            number(&track, line, &fields[1])?,
            number(&track, line, &fields[2])?,
        );
        let slot = notes.rope[side_index(side)].get_mut(ping).ok_or_else(|| {
            csv_err(
                &track,
                line,
                format!("ping {ping} beyond the {pings} pings"),
            )
        })?;
        *slot = Some(sample as u32);
    }
    let vis = dir.join("rope-visibility.csv");
    for (line, fields) in read_csv(&vis)? {
        if fields.get(3).map(String::as_str) == Some("visible") {
            notes.rope_stretches.push(Stretch {
                side: side(&vis, line, &fields[0])?,
                first: number(&vis, line, &fields[1])?,
                last: number(&vis, line, &fields[2])?,
            });
        }
    }
    let buoys = dir.join("buoys-checked.csv");
    for (line, fields) in read_csv(&buoys)? {
        notes.buoys.push((
            number(&buoys, line, &fields[0])?,
            side(&buoys, line, &fields[1])?,
            number(&buoys, line, &fields[2])?,
        ));
    }
    Ok((waterfall, notes))
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> RecordingError {
    RecordingError::Io {
        path: path.display().to_string(),
        problem: e.to_string(),
    }
}

fn csv_err(path: &Path, line: usize, problem: impl Into<String>) -> RecordingError {
    RecordingError::Csv {
        path: path.display().to_string(),
        line,
        problem: problem.into(),
    }
}

/// The PNG as a waterfall, port reversed so index 0 is at nadir on both sides.
fn read_png(path: &Path) -> Result<Waterfall, RecordingError> {
    let file = std::fs::File::open(path).map_err(|e| io_err(path, e))?;
    let png_err = |e: png::DecodingError| RecordingError::Png {
        path: path.display().to_string(),
        problem: e.to_string(),
    };
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .map_err(png_err)?;
    let size = reader.output_buffer_size();
    let mut buf = vec![0u8; size];
    let info = reader.next_frame(&mut buf).map_err(png_err)?;
    let (width, height) = (info.width as usize, info.height as usize);
    if info.color_type != png::ColorType::Grayscale
        || info.bit_depth != png::BitDepth::Eight
        || width != 2 * SIDE_SAMPLES
    {
        return Err(RecordingError::Layout {
            path: path.display().to_string(),
            expected: 2 * SIDE_SAMPLES,
            problem: format!(
                "{:?} {:?} of {width} columns",
                info.color_type, info.bit_depth
            ),
        });
    }
    let (mut port, mut starboard) = (
        Vec::with_capacity(height * SIDE_SAMPLES),
        Vec::with_capacity(height * SIDE_SAMPLES),
    );
    for row in buf[..height * info.line_size].chunks_exact(info.line_size) {
        port.extend(row[..SIDE_SAMPLES].iter().rev().map(|v| *v as f32));
        starboard.extend(
            row[SIDE_SAMPLES..2 * SIDE_SAMPLES]
                .iter()
                .map(|v| *v as f32),
        );
    }
    Ok(Waterfall::new(
        SideImage::new(height, SIDE_SAMPLES, port)?,
        SideImage::new(height, SIDE_SAMPLES, starboard)?,
        vec![0],
    )?)
}

/// The data lines of a CSV with '#' comments and a header: (line number, fields).
fn read_csv(path: &Path) -> Result<Vec<(usize, Vec<String>)>, RecordingError> {
    let text = std::fs::read_to_string(path).map_err(|e| io_err(path, e))?;
    let mut rows = Vec::new();
    let mut header = true;
    for (i, line) in text.lines().enumerate() {
        let line_no = i + 1;
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        if header {
            header = false;
            continue;
        }
        let fields: Vec<String> = t.split(',').map(|f| f.trim().to_string()).collect();
        if fields.len() < 3 {
            return Err(csv_err(
                path,
                line_no,
                format!("expected at least 3 fields, got {}", fields.len()),
            ));
        }
        rows.push((line_no, fields));
    }
    Ok(rows)
}

fn side(path: &Path, line: usize, text: &str) -> Result<Side, RecordingError> {
    match text {
        "port" => Ok(Side::Port),
        "stbd" | "starboard" => Ok(Side::Starboard),
        other => Err(csv_err(
            path,
            line,
            format!("side {other:?} is neither port nor stbd"),
        )),
    }
}

fn number(path: &Path, line: usize, text: &str) -> Result<usize, RecordingError> {
    text.parse().map_err(|_| {
        csv_err(
            path,
            line,
            format!("{text:?} is not a non-negative integer"),
        )
    })
}

fn side_index(side: Side) -> usize {
    match side {
        Side::Port => 0,
        Side::Starboard => 1,
    }
}
