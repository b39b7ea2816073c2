//! When the real-time shell publishes what: telemetry at 10 Hz, mission status at once on a
//! milestone (state, plan, point of the plan) and otherwise at most at 10 Hz and at least at 1 Hz,
//! the farm map when it gains or loses a buoy or line and otherwise at 1 Hz. Pure decisions on
//! wall seconds passed in; it must never read a clock or publish anything itself.

use protocol::{FarmMap, MissionStatus, PlanPoint};

/// Telemetry period, s (10 Hz).
pub const TELEMETRY_PERIOD_S: f64 = 0.1;
/// Shortest gap between two status messages that differ only in progress, s (10 Hz: a running
/// plan's progress changes every control step, which would otherwise be 100 messages a second).
pub const PROGRESS_PERIOD_S: f64 = 0.1;
/// Period of mission status and map when nothing changes, s (1 Hz).
pub const STATUS_PERIOD_S: f64 = 1.0;

/// The publication schedule of one vehicle; times are wall seconds since the shell started.
#[derive(Debug, Clone, Default)]
pub struct Schedule {
    next_telemetry_s: f64,
    last_status_s: Option<f64>,
    last_status: Option<MissionStatus>,
    last_map_s: Option<f64>,
    last_map_shape: Option<(usize, usize)>,
}

impl Schedule {
    /// Nothing published yet: everything is due at once.
    pub fn new() -> Self {
        Self::default()
    }

    /// Whether telemetry is due at `now_s`; keeps a 10 Hz cadence, skipping missed slots.
    pub fn telemetry_due(&mut self, now_s: f64) -> bool {
        if now_s < self.next_telemetry_s {
            return false;
        }
        self.next_telemetry_s += TELEMETRY_PERIOD_S;
        if self.next_telemetry_s <= now_s {
            self.next_telemetry_s = now_s + TELEMETRY_PERIOD_S;
        }
        true
    }

    /// Whether `status` is due at `now_s` (its `time_unix_s` is ignored); records it when due.
    pub fn status_due(&mut self, now_s: f64, status: &MissionStatus) -> bool {
        let status = MissionStatus {
            time_unix_s: 0.0,
            ..status.clone()
        };
        let since = self.last_status_s.map_or(f64::INFINITY, |t| now_s - t);
        let due = match &self.last_status {
            None => true,
            Some(last) if milestone(last) != milestone(&status) => true,
            Some(last) if *last != status => since >= PROGRESS_PERIOD_S,
            Some(_) => since >= STATUS_PERIOD_S,
        };
        if due {
            self.last_status_s = Some(now_s);
            self.last_status = Some(status);
        }
        due
    }

    /// Whether `map` is due at `now_s`; records it when due.
    pub fn map_due(&mut self, now_s: f64, map: &FarmMap) -> bool {
        let shape = (map.buoys.len(), map.lines.len());
        let since = self.last_map_s.map_or(f64::INFINITY, |t| now_s - t);
        let due = self.last_map_shape != Some(shape) || since >= STATUS_PERIOD_S;
        if due {
            self.last_map_s = Some(now_s);
            self.last_map_shape = Some(shape);
        }
        due
    }
}

/// The status without what changes every control step (progress, metres along).
fn milestone(status: &MissionStatus) -> MissionStatus {
    let point = |p: &Option<PlanPoint>| {
        p.as_ref().map(|p| match p {
            PlanPoint::Waypoint { leg, .. } => PlanPoint::Waypoint {
                leg: *leg,
                along_m: 0.0,
            },
            PlanPoint::Line { line, side, .. } => PlanPoint::Line {
                line: *line,
                side: *side,
                along_m: 0.0,
            },
            other => other.clone(),
        })
    };
    MissionStatus {
        time_unix_s: 0.0,
        progress: 0.0,
        current: point(&status.current),
        ..status.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::{BuoyEstimate, MissionState};

    fn status(state: MissionState, leg: usize, along_m: f64, progress: f64) -> MissionStatus {
        MissionStatus {
            vehicle_id: "v".into(),
            time_unix_s: along_m,
            plan_id: Some("p".into()),
            revision: 1,
            hash: None,
            state,
            progress,
            current: Some(PlanPoint::Waypoint { leg, along_m }),
            paused_at: None,
        }
    }

    fn map(buoys: usize) -> FarmMap {
        FarmMap {
            vehicle_id: "v".into(),
            time_unix_s: 0.0,
            buoys: (0..buoys)
                .map(|id| BuoyEstimate {
                    id,
                    lat: 0.0,
                    lon: 0.0,
                    north_m: 0.0,
                    east_m: 0.0,
                    cov_ne_m2: [[1.0, 0.0], [0.0, 1.0]],
                    count: 1,
                    last_seen_unix_s: None,
                })
                .collect(),
            lines: vec![],
            rope_fit: None,
            coverage: Vec::new(),
        }
    }

    #[test]
    fn telemetry_keeps_ten_hertz_on_a_ten_millisecond_loop() {
        let mut s = Schedule::new();
        let sent = (0..1000)
            .filter(|i| s.telemetry_due(*i as f64 * 0.01))
            .count();
        assert!((99..=101).contains(&sent), "{sent} in 10 s");
    }

    #[test]
    fn telemetry_after_a_stall_does_not_burst_to_catch_up() {
        let mut s = Schedule::new();
        assert!(s.telemetry_due(0.0));
        assert!(s.telemetry_due(5.0));
        assert!(!s.telemetry_due(5.01));
        assert!(s.telemetry_due(5.1));
    }

    #[test]
    fn a_state_change_is_published_at_once_progress_at_ten_hertz_and_a_still_status_at_one_hertz() {
        let mut s = Schedule::new();
        assert!(s.status_due(0.0, &status(MissionState::Running, 0, 0.0, 0.0)));
        // Progress alone: not again within 0.1 s.
        assert!(!s.status_due(0.01, &status(MissionState::Running, 0, 0.01, 0.001)));
        assert!(s.status_due(0.1, &status(MissionState::Running, 0, 0.1, 0.01)));
        // A pause is a milestone: at once.
        assert!(s.status_due(0.11, &status(MissionState::Paused, 0, 0.1, 0.01)));
        // The next leg is a milestone too.
        assert!(s.status_due(0.12, &status(MissionState::Paused, 1, 0.0, 0.5)));
        // Nothing changes: once a second.
        let still = status(MissionState::Paused, 1, 0.0, 0.5);
        assert!(!s.status_due(0.5, &still));
        assert!(!s.status_due(1.0, &still));
        assert!(s.status_due(1.12, &still));
    }

    #[test]
    fn a_running_plan_is_published_ten_times_a_second_not_at_every_step() {
        let mut s = Schedule::new();
        let sent = (0..1000)
            .filter(|i| {
                let t = *i as f64 * 0.01;
                s.status_due(t, &status(MissionState::Running, 0, t, t / 100.0))
            })
            .count();
        assert!((90..=101).contains(&sent), "{sent} in 10 s");
    }

    #[test]
    fn the_map_goes_out_when_it_gains_a_buoy_and_otherwise_once_a_second() {
        let mut s = Schedule::new();
        assert!(s.map_due(0.0, &map(0)));
        assert!(!s.map_due(0.5, &map(0)));
        assert!(s.map_due(0.6, &map(1)));
        assert!(!s.map_due(1.0, &map(1)));
        assert!(s.map_due(1.6, &map(1)));
    }
}
