//! The on-board waterfall tracker run over a whole recording, as the vehicle would run it (one
//! ping at a time, both sides, decisions `lag_pings` late), with each decision put back on the
//! ping it belongs to; and the per-ping CSV the sidescan scorer reads.
//!
//! Pure: pings in, detections out; never IO or a clock.

use crate::sss_recording::Recording;
use autonomy::perception::buoy_blob::BuoyBlob;
use autonomy::perception::tracker::{SidescanTracker, TrackedPing, TrackerConfig};
use autonomy::perception::PerceptionError;
use hardware::{Side, SonarPing};
use std::fmt::Write;

/// What was found in one ping of one side, by sample index from nadir.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SideFound {
    pub seabed: Option<usize>,
    pub rope: Option<usize>,
    pub buoy: Option<BuoyBlob>,
}

/// One recorded ping's detections, both sides.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PingFound {
    /// The ping's row in the source (see [`crate::sss_recording::RecordedPing::row`]).
    pub row: usize,
    pub port: SideFound,
    pub starboard: SideFound,
}

/// Run the tracker over every ping of `rec`, oldest first; one entry per ping, in the
/// recording's order. A malformed ping is an error naming its row.
pub fn track(
    rec: &Recording,
    cfg: TrackerConfig,
) -> Result<Vec<PingFound>, (usize, PerceptionError)> {
    let mut tracker = SidescanTracker::try_new(cfg).map_err(|e| (0, e))?;
    let mut out: Vec<PingFound> = rec
        .pings
        .iter()
        .map(|p| PingFound {
            row: p.row,
            port: SideFound::default(),
            starboard: SideFound::default(),
        })
        .collect();
    let mut decided = Vec::new();
    let mut ping = SonarPing {
        side: Side::Port,
        range_m: 1.0,
        samples: Vec::new(),
    };
    for p in &rec.pings {
        for (side, samples) in [(Side::Port, &p.port), (Side::Starboard, &p.starboard)] {
            ping.side = side;
            ping.range_m = p.range_m;
            ping.samples.clear();
            ping.samples.extend_from_slice(samples);
            tracker.push(&ping, &mut decided).map_err(|e| (p.row, e))?;
            store(&mut out, &mut decided);
        }
    }
    tracker.flush(&mut decided);
    store(&mut out, &mut decided);
    Ok(out)
}

/// Put decisions on their pings (a side's seq is the ping's place in the recording: both sides
/// get every ping).
fn store(out: &mut [PingFound], decided: &mut Vec<TrackedPing>) {
    for d in decided.drain(..) {
        let Some(p) = out.get_mut(d.seq as usize) else {
            continue;
        };
        let found = SideFound {
            seabed: d.detections.nadir.map(|n| n.index),
            rope: d.detections.rope.map(|r| r.index),
            buoy: d.buoy_blob,
        };
        match d.detections.side {
            Side::Port => p.port = found,
            Side::Starboard => p.starboard = found,
        }
    }
}

/// The scorer's CSV (`tests/peers/score_sidescan_detections.py`): `ping,side,seabed,rope,
/// buoy_start,buoy_end`, sides `port`/`stbd`, empty for none. A buoy is written on its peak's
/// ping, from the near to the far edge of its blob.
pub fn detections_csv(found: &[PingFound]) -> String {
    let mut s = String::from("ping,side,seabed,rope,buoy_start,buoy_end\n");
    let opt = |v: Option<usize>| v.map(|v| v.to_string()).unwrap_or_default();
    for p in found {
        for (name, f) in [("port", &p.port), ("stbd", &p.starboard)] {
            let _ = writeln!(
                s,
                "{},{},{},{},{},{}",
                p.row,
                name,
                opt(f.seabed),
                opt(f.rope),
                opt(f.buoy.map(|b| b.near)),
                opt(f.buoy.map(|b| b.far)),
            );
        }
    }
    s
}
