//! The latest sidescan ping of each side with what the chain found in it, shrunk for the shore's
//! waterfall (256 samples a side, 0-255, near to far; the strongest return of each bin kept, so
//! a rope a few samples wide still shows). Sonars report in their own units (the simulator's ideal
//! model 0-1, SAM's DeepVision 8-bit grey), so each side has a display gain that puts the running
//! 99th percentile of its samples at [`REFERENCE_GREY`]. Pure; it never delays or changes
//! perception.

use protocol::{Side, SonarMark, WATERFALL_SAMPLES};

use super::detection_log::Sighting;
use hardware::SonarPing;

/// Grey level the running 99th percentile of a side's samples is shown at: brighter returns
/// (ropes, buoys) still stand out above it before they saturate.
pub const REFERENCE_GREY: f32 = 160.0;

/// Weight of each new ping in a side's running percentile (about 20 pings' memory, a second of
/// SAM's sidescan: steady while a rope passes, quick after a change of range or altitude).
const GAIN_SMOOTHING: f32 = 0.05;

/// A side's display gain.
#[derive(Debug, Clone, Copy, Default)]
struct DisplayGain {
    /// Running 99th percentile of the side's samples; `None` before a ping with any return.
    reference: Option<f32>,
}

impl DisplayGain {
    /// Take in a ping's samples; the factor that maps them to grey levels.
    fn update(&mut self, samples: &[f32]) -> f32 {
        if let Some(p99) = percentile_99(samples) {
            self.reference = Some(match self.reference {
                Some(r) => r + GAIN_SMOOTHING * (p99 - r),
                None => p99,
            });
        }
        match self.reference {
            Some(r) if r > 0.0 => REFERENCE_GREY / r,
            _ => 1.0,
        }
    }
}

/// The 99th percentile of the finite, positive samples; `None` if there are none.
fn percentile_99(samples: &[f32]) -> Option<f32> {
    let mut v: Vec<f32> = samples
        .iter()
        .copied()
        .filter(|x| x.is_finite() && *x > 0.0)
        .collect();
    if v.is_empty() {
        return None;
    }
    let k = (v.len() - 1) * 99 / 100;
    let (_, p, _) = v.select_nth_unstable_by(k, f32::total_cmp);
    Some(*p)
}

/// The last ping of one side.
#[derive(Debug, Clone, Default)]
struct SideRow {
    t_s: f64,
    range_m: f64,
    samples: Vec<f32>,
    /// The side's display gain when the ping came.
    gain: f32,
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
    port_gain: DisplayGain,
    starboard_gain: DisplayGain,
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
        let gain = match ping.side {
            Side::Port => self.port_gain.update(&ping.samples),
            Side::Starboard => self.starboard_gain.update(&ping.samples),
        };
        let row = SideRow {
            t_s,
            range_m: ping.range_m,
            samples: ping.samples.clone(),
            gain,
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
            port: shrink(&port.samples, port.range_m / range_m, port.gain),
            starboard: shrink(
                &starboard.samples,
                starboard.range_m / range_m,
                starboard.gain,
            ),
            marks,
        })
    }
}

/// `samples` (covering `share` of the row's range) as [`WATERFALL_SAMPLES`] bins of their maximum
/// times `gain`, clamped to 0-255; bins past the samples' range are 0.
pub fn shrink(samples: &[f32], share: f64, gain: f32) -> Vec<u8> {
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
        *bin = (strongest * gain).clamp(0.0, 255.0) as u8;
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
        tap.note(1.0, &ping(Side::Port, 1.2), &[]);
        assert_eq!(tap.take(), None, "starboard has not pinged yet");
        tap.note(1.05, &ping(Side::Starboard, 999.0), &[]);
        let row = tap.take().expect("both sides");
        assert_eq!(row.port.len(), WATERFALL_SAMPLES);
        assert_eq!(row.port[10], REFERENCE_GREY as u8, "the side's usual level");
        assert_eq!(
            row.port[128], 192,
            "sample 500 of 1000 is bin 128, 1.2 x the usual"
        );
        assert_eq!(row.starboard[128], 255, "clamped");
        assert_eq!(tap.take(), None, "nothing new");
        tap.note(1.1, &ping(Side::Port, 0.5), &[]);
        assert_eq!(tap.take().map(|r| r.port[128]), Some(REFERENCE_GREY as u8));
    }

    #[test]
    fn sonars_in_any_units_show_alike() {
        let scaled = |k: f32| {
            let mut tap = WaterfallTap::new();
            for (i, side) in [Side::Port, Side::Starboard].into_iter().enumerate() {
                let samples = (0..1000)
                    .map(|j| k * (0.2 + (j % 7) as f32 * 0.1))
                    .collect();
                let p = SonarPing {
                    side,
                    range_m: 40.0,
                    samples,
                };
                tap.note(i as f64, &p, &[]);
            }
            tap.take().expect("both sides")
        };
        let unit = scaled(1.0);
        let grey = scaled(200.0);
        let apart = unit
            .port
            .iter()
            .zip(&grey.port)
            .map(|(a, b)| a.abs_diff(*b));
        assert!(apart.max() <= Some(1), "{:?} vs {:?}", unit.port, grey.port);
        assert!(unit.port.iter().any(|v| *v > 100), "not black");
    }

    #[test]
    fn a_silent_side_stays_dark() {
        let mut tap = WaterfallTap::new();
        for side in [Side::Port, Side::Starboard] {
            let p = SonarPing {
                side,
                range_m: 40.0,
                samples: vec![0.0; 1000],
            };
            tap.note(0.0, &p, &[]);
        }
        assert_eq!(tap.take().map(|r| r.port), Some(vec![0; WATERFALL_SAMPLES]));
    }

    #[test]
    fn shrinking_empty_or_bad_input_gives_a_dark_row() {
        assert_eq!(shrink(&[], 1.0, 1.0), vec![0; WATERFALL_SAMPLES]);
        assert_eq!(
            shrink(&[f32::NAN; 10], 1.0, 1.0),
            vec![0; WATERFALL_SAMPLES]
        );
        assert_eq!(
            shrink(&[9.0; 10], f64::NAN, 1.0),
            vec![0; WATERFALL_SAMPLES]
        );
        let short = shrink(&[100.0; 512], 0.5, 1.0);
        assert_eq!(short[127], 100);
        assert_eq!(short[128], 0, "beyond the side's own range");
    }
}
