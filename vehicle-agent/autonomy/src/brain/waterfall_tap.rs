//! The latest sidescan ping of each side with what the chain found in it, shrunk for the shore's
//! waterfall (256 samples a side, 0-255, near to far; the strongest return of each bin kept, so
//! a rope a few samples wide still shows). Pure; it never delays or changes perception.

use protocol::{Side, SonarMark, WATERFALL_SAMPLES};

use super::detection_log::Sighting;
use hardware::SonarPing;

/// The last ping of one side.
#[derive(Debug, Clone, Default)]
struct SideRow {
    t_s: f64,
    range_m: f64,
    samples: Vec<f32>,
    marks: Vec<SonarMark>,
}

/// A waterfall row ready for the shore, times in vehicle seconds.
#[derive(Debug, Clone, PartialEq)]
pub struct WaterfallRow {
    pub t_s: f64,
    pub range_m: f64,
    pub port: Vec<u8>,
    pub starboard: Vec<u8>,
    pub marks: Vec<SonarMark>,
}

/// Keeps the newest ping of each side until the shell takes a row.
#[derive(Debug, Clone, Default)]
pub struct WaterfallTap {
    port: Option<SideRow>,
    starboard: Option<SideRow>,
    fresh: bool,
}

impl WaterfallTap {
    pub fn new() -> Self {
        Self::default()
    }

    /// A ping at `t_s` and what the chain placed from it.
    pub fn note(&mut self, t_s: f64, ping: &SonarPing, found: &[Sighting]) {
        let marks = found
            .iter()
            .map(|s| SonarMark {
                side: ping.side,
                range_m: s.slant_range_m,
                kind: s.kind,
            })
            .collect();
        let row = SideRow {
            t_s,
            range_m: ping.range_m,
            samples: ping.samples.clone(),
            marks,
        };
        match ping.side {
            Side::Port => self.port = Some(row),
            Side::Starboard => self.starboard = Some(row),
        }
        self.fresh = true;
    }

    /// The newest row of both sides, once per new ping; `None` until both sides have pinged.
    pub fn take(&mut self) -> Option<WaterfallRow> {
        let (Some(port), Some(starboard)) = (&self.port, &self.starboard) else {
            return None;
        };
        if !self.fresh {
            return None;
        }
        self.fresh = false;
        // The two sides share the sonar's range; samples are placed on the port side's.
        let range_m = port.range_m.max(starboard.range_m);
        let marks = port.marks.iter().chain(&starboard.marks).copied().collect();
        Some(WaterfallRow {
            t_s: port.t_s.max(starboard.t_s),
            range_m,
            port: shrink(&port.samples, port.range_m / range_m),
            starboard: shrink(&starboard.samples, starboard.range_m / range_m),
            marks,
        })
    }
}

/// `samples` (covering `share` of the row's range) as [`WATERFALL_SAMPLES`] bins of their maximum,
/// clamped to 0-255; bins past the samples' range are 0.
pub fn shrink(samples: &[f32], share: f64) -> Vec<u8> {
    let mut out = vec![0u8; WATERFALL_SAMPLES];
    if samples.is_empty() || !(share.is_finite() && share > 0.0) {
        return out;
    }
    let per_bin = samples.len() as f64 / (WATERFALL_SAMPLES as f64 * share.min(1.0));
    for (k, bin) in out.iter_mut().enumerate() {
        let lo = (k as f64 * per_bin) as usize;
        let hi = (((k + 1) as f64 * per_bin) as usize).max(lo + 1);
        let strongest = samples
            .get(lo..hi.min(samples.len()))
            .into_iter()
            .flatten()
            .fold(0.0f32, |m, v| if v.is_finite() { m.max(*v) } else { m });
        *bin = strongest.clamp(0.0, 255.0) as u8;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ping(side: Side, value: f32) -> SonarPing {
        let mut samples = vec![1.0; 1000];
        samples[500] = value;
        SonarPing {
            side,
            range_m: 40.0,
            samples,
        }
    }

    #[test]
    fn a_row_keeps_a_narrow_return_and_comes_once_per_ping() {
        let mut tap = WaterfallTap::new();
        tap.note(1.0, &ping(Side::Port, 200.0), &[]);
        assert_eq!(tap.take(), None, "starboard has not pinged yet");
        tap.note(1.05, &ping(Side::Starboard, 999.0), &[]);
        let row = tap.take().expect("both sides");
        assert_eq!(row.port.len(), WATERFALL_SAMPLES);
        assert_eq!(row.port[128], 200, "sample 500 of 1000 is bin 128");
        assert_eq!(row.starboard[128], 255, "clamped");
        assert_eq!(row.port[10], 1);
        assert_eq!(tap.take(), None, "nothing new");
        tap.note(1.1, &ping(Side::Port, 50.0), &[]);
        assert_eq!(tap.take().map(|r| r.port[128]), Some(50));
    }

    #[test]
    fn shrinking_empty_or_bad_input_gives_a_dark_row() {
        assert_eq!(shrink(&[], 1.0), vec![0; WATERFALL_SAMPLES]);
        assert_eq!(shrink(&[f32::NAN; 10], 1.0), vec![0; WATERFALL_SAMPLES]);
        assert_eq!(shrink(&[9.0; 10], f64::NAN), vec![0; WATERFALL_SAMPLES]);
        let short = shrink(&[100.0; 512], 0.5);
        assert_eq!(short[127], 100);
        assert_eq!(short[128], 0, "beyond the side's own range");
    }
}
