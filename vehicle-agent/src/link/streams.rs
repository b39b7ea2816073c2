//! The vehicle's paced streams to the shore: the sidescan waterfall (2 rows a second of wall
//! time) and the vehicle's profile now and then, droppable at the lowest priorities so they never
//! delay control, telemetry, status or events; and its detections in batches twice a second,
//! handed to the numbered (replayed, never lost) stream of `publish`.

use anyhow::anyhow;
use protocol::keys::{vehicle_key, Topic};
use protocol::{encode, MAX_DETECTIONS_PER_BATCH};
use zenoh::pubsub::Publisher;
use zenoh::qos::{CongestionControl, Priority};
use zenoh::Session;

use super::clock::VehicleClock;
use super::publish;
use crate::onboard::Onboard;

/// Period of the waterfall, wall s (2 rows a second: a browser strip, not the full sonar).
pub const SONAR_PERIOD_S: f64 = 0.5;
/// Period of the detection batches, wall s.
pub const DETECTIONS_PERIOD_S: f64 = 0.5;
/// Period of the profile, wall s (a shore that starts later learns the vehicle within it).
pub const PROFILE_PERIOD_S: f64 = 5.0;

/// The publishers and when each is next due.
pub struct Streams {
    sonar: Publisher<'static>,
    profile: Publisher<'static>,
    next_sonar_s: f64,
    next_detections_s: f64,
    next_profile_s: f64,
}

impl Streams {
    /// Declare vehicle `id`'s stream publishers on `session`.
    pub async fn declare(session: &Session, id: &str) -> anyhow::Result<Self> {
        let declare = |topic, priority| {
            let key = vehicle_key(id, topic).map_err(|e| anyhow!("vehicle id: {e}"));
            async move {
                session
                    .declare_publisher(key?)
                    .congestion_control(CongestionControl::Drop)
                    .priority(priority)
                    .await
                    .map_err(|e| anyhow!("{} publisher: {e}", topic.suffix()))
            }
        };
        Ok(Self {
            sonar: declare(Topic::Sonar, Priority::Background).await?,
            profile: declare(Topic::Profile, Priority::DataLow).await?,
            next_sonar_s: 0.0,
            next_detections_s: 0.0,
            next_profile_s: 0.0,
        })
    }

    /// Publish whatever is due at `wall_s`, stamping vehicle times with `clock`; detection
    /// batches go to `numbered`. A dropped waterfall row or profile is not an error: those
    /// streams are best effort.
    pub async fn publish(
        &mut self,
        onboard: &mut dyn Onboard,
        wall_s: f64,
        clock: &VehicleClock,
        numbered: &publish::Streams,
    ) {
        if due(&mut self.next_sonar_s, wall_s, SONAR_PERIOD_S) {
            if let Some(mut frame) = onboard.sonar_frame() {
                frame.time_unix_s = clock.unix_s(frame.time_unix_s);
                if let Err(e) = self.sonar.put(encode(&frame)).await {
                    tracing::debug!("sonar row dropped: {e}");
                }
            }
        }
        if due(&mut self.next_detections_s, wall_s, DETECTIONS_PERIOD_S) {
            if let Some(mut batch) = onboard.drain_detections(MAX_DETECTIONS_PER_BATCH) {
                batch.time_unix_s = clock.unix_s(batch.time_unix_s);
                for d in &mut batch.detections {
                    d.time_unix_s = clock.unix_s(d.time_unix_s);
                }
                numbered.detections(&batch);
            }
        }
        if due(&mut self.next_profile_s, wall_s, PROFILE_PERIOD_S) {
            if let Err(e) = self.profile.put(encode(&onboard.profile())).await {
                tracing::debug!("profile dropped: {e}");
            }
        }
    }
}

/// Whether a stream whose next slot is `next_s` is due at `now_s`; moves the slot on, never
/// bursting to catch up after a stall.
fn due(next_s: &mut f64, now_s: f64, period_s: f64) -> bool {
    if now_s < *next_s {
        return false;
    }
    // After a stall of a whole period or more, the next slot is a period from now.
    *next_s = if now_s - *next_s >= period_s {
        now_s + period_s
    } else {
        *next_s + period_s
    };
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stream_keeps_its_period_and_does_not_burst_after_a_stall() {
        let mut next = 0.0;
        let sent = (0..1000)
            .filter(|i| due(&mut next, *i as f64 * 0.01, SONAR_PERIOD_S))
            .count();
        assert!((19..=21).contains(&sent), "{sent} rows in 10 s");
        assert!(due(&mut next, 30.0, SONAR_PERIOD_S));
        assert!(!due(&mut next, 30.01, SONAR_PERIOD_S));
    }
}
