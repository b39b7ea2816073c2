//! The waterfall picture of a recording with what the detector found drawn over the real pings
//! (seabed green, rope red, buoy boxes yellow), so a person can judge it at a glance.
//!
//! Pings and detections in, PNG bytes out; never reads or writes files itself.

use crate::sss_recording::Recording;
use crate::sss_track::{PingFound, SideFound};

/// Overlay colours (RGB).
const SEABED_RGB: [u8; 3] = [0, 230, 0];
const ROPE_RGB: [u8; 3] = [255, 40, 40];
const BUOY_RGB: [u8; 3] = [255, 220, 0];
/// Grey scale: this quantile of all samples maps to white (8-bit sources are drawn as they are).
const WHITE_QUANTILE: f64 = 0.995;

/// Why a picture could not be made.
#[derive(Debug, thiserror::Error)]
pub enum WaterfallError {
    #[error("encoding the PNG: {0}")]
    Encode(#[from] png::EncodingError),
    #[error("detections for {found} pings, the recording has {pings}")]
    Mismatch { found: usize, pings: usize },
}

/// Draw `rec` one row a ping in the source's order (port far->near at the left, starboard
/// near->far at the right), with `found` over it; returns the PNG.
pub fn render(rec: &Recording, found: &[PingFound]) -> Result<Vec<u8>, WaterfallError> {
    if found.len() != rec.pings.len() {
        return Err(WaterfallError::Mismatch {
            found: found.len(),
            pings: rec.pings.len(),
        });
    }
    let np = rec.pings.iter().map(|p| p.port.len()).max().unwrap_or(0);
    let ns = rec
        .pings
        .iter()
        .map(|p| p.starboard.len())
        .max()
        .unwrap_or(0);
    let (w, h) = (np + ns, rec.rows.max(1));
    let scale = grey_scale(rec);
    let mut rgb = vec![0u8; w * h * 3];
    let put = |rgb: &mut [u8], row: usize, col: usize, c: [u8; 3]| {
        if row < h && col < w {
            let i = (row * w + col) * 3;
            rgb[i..i + 3].copy_from_slice(&c);
        }
    };
    for p in &rec.pings {
        for (k, &v) in p.port.iter().enumerate() {
            let g = grey(v, scale);
            put(&mut rgb, p.row, np - 1 - k, [g, g, g]);
        }
        for (k, &v) in p.starboard.iter().enumerate() {
            let g = grey(v, scale);
            put(&mut rgb, p.row, np + k, [g, g, g]);
        }
    }
    // Column of sample k on each side.
    let col = |port: bool, k: usize| {
        if port {
            np.checked_sub(k + 1)
        } else {
            Some(np + k)
        }
    };
    for f in found {
        for (port, s) in [(true, &f.port), (false, &f.starboard)] {
            draw_side(&mut rgb, w, h, f.row, port, s, &col, rec);
        }
    }
    encode(w, h, &rgb)
}

#[allow(clippy::too_many_arguments)]
fn draw_side(
    rgb: &mut [u8],
    w: usize,
    h: usize,
    row: usize,
    port: bool,
    s: &SideFound,
    col: &dyn Fn(bool, usize) -> Option<usize>,
    rec: &Recording,
) {
    let mut put = |row: usize, c: Option<usize>, rgb_c: [u8; 3]| {
        if let Some(c) = c.filter(|&c| c < w && row < h) {
            let i = (row * w + c) * 3;
            rgb[i..i + 3].copy_from_slice(&rgb_c);
        }
    };
    if let Some(k) = s.seabed {
        put(row, col(port, k), SEABED_RGB);
    }
    if let Some(k) = s.rope {
        put(row, col(port, k), ROPE_RGB);
    }
    if let Some(b) = s.buoy {
        // The blob's pings are counted like the recording's (oldest first): map them to rows.
        let row_of = |seq: u64| rec.pings.get(seq as usize).map(|p| p.row);
        let (Some(r0), Some(r1)) = (row_of(b.first_ping), row_of(b.last_ping)) else {
            return;
        };
        let (top, bottom) = (r0.min(r1), r0.max(r1));
        let (near, far) = (b.near, b.far.saturating_sub(1).max(b.near));
        for r in top..=bottom {
            put(r, col(port, near), BUOY_RGB);
            put(r, col(port, far), BUOY_RGB);
        }
        for k in near..=far {
            put(top, col(port, k), BUOY_RGB);
            put(bottom, col(port, k), BUOY_RGB);
        }
    }
}

/// Grey levels per sample value: 8-bit sources as they are; others scaled so the
/// [`WHITE_QUANTILE`] of all samples is white.
fn grey_scale(rec: &Recording) -> f64 {
    let mut v: Vec<f32> = rec
        .pings
        .iter()
        .flat_map(|p| p.port.iter().chain(&p.starboard))
        .step_by(7)
        .copied()
        .collect();
    if v.is_empty() {
        return 1.0;
    }
    let k = ((v.len() - 1) as f64 * WHITE_QUANTILE) as usize;
    let (_, q, _) = v.select_nth_unstable_by(k, f32::total_cmp);
    let q = f64::from(*q);
    let max = rec
        .pings
        .iter()
        .flat_map(|p| p.port.iter().chain(&p.starboard))
        .fold(0.0f32, |a, &b| a.max(b));
    if max <= 255.0 || q <= 0.0 {
        1.0
    } else {
        255.0 / q
    }
}

fn grey(v: f32, scale: f64) -> u8 {
    (f64::from(v) * scale).round().clamp(0.0, 255.0) as u8
}

fn encode(w: usize, h: usize, rgb: &[u8]) -> Result<Vec<u8>, WaterfallError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w as u32, h as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header()?;
        writer.write_image_data(rgb)?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sss_recording::{RecordedPing, RecordingKind};

    #[test]
    fn detections_are_drawn_on_their_pings_and_sides() {
        let pings: Vec<RecordedPing> = (0..3)
            .map(|i| RecordedPing {
                row: 2 - i,
                port: vec![10.0; 20],
                starboard: vec![10.0; 20],
                range_m: 10.0,
            })
            .collect();
        let rec = Recording {
            kind: RecordingKind::SamPng,
            pings,
            rows: 3,
        };
        let mut found: Vec<PingFound> = rec
            .pings
            .iter()
            .map(|p| PingFound {
                row: p.row,
                port: SideFound::default(),
                starboard: SideFound::default(),
            })
            .collect();
        found[0].port.seabed = Some(5); // row 2, column 19 - 5
        found[2].starboard.rope = Some(3); // row 0, column 20 + 3
        let png = render(&rec, &found).unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(png));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        reader.next_frame(&mut buf).unwrap();
        let px = |r: usize, c: usize| &buf[(r * 40 + c) * 3..(r * 40 + c) * 3 + 3];
        assert_eq!(px(2, 14), SEABED_RGB);
        assert_eq!(px(0, 23), ROPE_RGB);
        assert_eq!(px(1, 14), [10, 10, 10]);
    }
}
