//! Liveness of the navigation sensors: a sensor that still delivers but repeats itself. While the
//! vehicle is under way its readings must move by at least their noise; one that stays within its
//! resolution for a whole window is stuck. Pure bookkeeping on times and values passed in.

use std::collections::VecDeque;

use hardware::{SensorKind, SensorReading};

use super::config::StuckWatch;
use super::watchdog::sensor_name;

/// A sensor found repeating itself.
#[derive(Debug, Clone, PartialEq)]
pub struct Stuck {
    pub sensor: SensorKind,
    /// How long its readings stayed within the resolution, s.
    pub unchanged_s: f64,
}

impl Stuck {
    /// In words, for events and reports: `compass reading stuck (unchanged 5.0 s under way)`.
    pub fn describe(&self) -> String {
        format!(
            "{} reading stuck (unchanged {:.1} s under way)",
            sensor_name(self.sensor),
            self.unchanged_s
        )
    }
}

#[derive(Debug, Clone)]
struct Track {
    watch: StuckWatch,
    /// Readings of the last window: (t_s, value).
    samples: VecDeque<(f64, [f64; 3])>,
}

/// The liveness checks of every configured sensor.
#[derive(Debug, Clone)]
pub struct Liveness {
    tracks: Vec<Track>,
    /// Since when the vehicle has been under way without a break.
    moving_since_s: Option<f64>,
}

/// The values a liveness check compares, per sensor: `None` for sensors it does not watch.
pub fn reading_values(reading: &SensorReading) -> Option<(SensorKind, [f64; 3])> {
    match reading {
        SensorReading::Compass(c) => {
            // Compare on the unit circle so that a heading about +-pi does not look alive.
            let (s, c) = c.heading_rad.sin_cos();
            Some((SensorKind::Compass, [s, c, 0.0]))
        }
        SensorReading::Dvl(d) => Some((SensorKind::Dvl, d.velocity_mps)),
        SensorReading::Depth(d) => Some((SensorKind::Depth, [d.depth_m, 0.0, 0.0])),
        _ => None,
    }
}

impl Liveness {
    /// Checks for `watches`, the vehicle not under way yet.
    pub fn new(watches: &[StuckWatch]) -> Self {
        Self {
            tracks: watches
                .iter()
                .map(|w| Track {
                    watch: *w,
                    samples: VecDeque::new(),
                })
                .collect(),
            moving_since_s: None,
        }
    }

    /// Whether the vehicle is under way at `t_s` (propelled): only then must readings move.
    pub fn set_under_way(&mut self, under_way: bool, t_s: f64) {
        match (under_way, self.moving_since_s) {
            (true, None) => self.moving_since_s = Some(t_s),
            (false, Some(_)) => self.moving_since_s = None,
            _ => {}
        }
    }

    /// A reading of `sensor` with `value` at `t_s`.
    pub fn feed(&mut self, sensor: SensorKind, t_s: f64, value: [f64; 3]) {
        if value.iter().any(|v| !v.is_finite()) {
            return;
        }
        for track in self.tracks.iter_mut().filter(|t| t.watch.sensor == sensor) {
            track.samples.push_back((t_s, value));
            while track
                .samples
                .front()
                .is_some_and(|(t0, _)| t_s - t0 > track.watch.window_s)
            {
                track.samples.pop_front();
            }
        }
    }

    /// The first sensor whose readings stayed within their resolution for its whole window while
    /// the vehicle was under way, at `t_s`.
    pub fn stuck(&self, t_s: f64) -> Option<Stuck> {
        let moving_since = self.moving_since_s?;
        self.tracks.iter().find_map(|track| {
            let w = &track.watch;
            if t_s - moving_since < w.window_s {
                return None;
            }
            let (t0, first) = *track.samples.front()?;
            let covered_s = t_s - t0;
            let enough = track.samples.len() >= w.min_readings;
            let unchanged = track.samples.iter().all(|(_, v)| {
                v.iter()
                    .zip(first.iter())
                    .all(|(a, b)| (a - b).abs() <= w.resolution)
            });
            (enough && unchanged && covered_s >= 0.9 * w.window_s && t0 >= moving_since).then_some(
                Stuck {
                    sensor: w.sensor,
                    unchanged_s: covered_s,
                },
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn depth_watch() -> Vec<StuckWatch> {
        vec![StuckWatch {
            sensor: SensorKind::Depth,
            window_s: 5.0,
            resolution: 1e-3,
            min_readings: 10,
        }]
    }

    #[test]
    fn a_repeated_reading_under_way_is_stuck_and_a_noisy_one_is_not() {
        let mut l = Liveness::new(&depth_watch());
        l.set_under_way(true, 0.0);
        for i in 0..60 {
            let t = i as f64 * 0.2;
            // 2 cm of noise, as the pressure sensor shows.
            let noise = 0.02 * ((i * 7919 % 13) as f64 / 13.0 - 0.5);
            l.feed(SensorKind::Depth, t, [1.0 + noise, 0.0, 0.0]);
            assert_eq!(l.stuck(t), None, "alive at {t}");
        }
        for i in 60..120 {
            let t = i as f64 * 0.2;
            l.feed(SensorKind::Depth, t, [1.0, 0.0, 0.0]);
        }
        let s = l.stuck(24.0).expect("stuck");
        assert_eq!(s.sensor, SensorKind::Depth);
        assert!(s.describe().starts_with("depth reading stuck"), "{s:?}");
    }

    #[test]
    fn a_vehicle_at_rest_may_read_a_constant() {
        let mut l = Liveness::new(&depth_watch());
        for i in 0..100 {
            l.feed(SensorKind::Depth, i as f64 * 0.2, [0.0; 3]);
        }
        assert_eq!(l.stuck(20.0), None);
        // Setting off restarts the window: the readings at rest do not count.
        l.set_under_way(true, 20.0);
        l.feed(SensorKind::Depth, 20.2, [0.0; 3]);
        assert_eq!(l.stuck(22.0), None);
    }

    #[test]
    fn too_few_readings_prove_nothing() {
        let mut l = Liveness::new(&depth_watch());
        l.set_under_way(true, 0.0);
        l.feed(SensorKind::Depth, 1.0, [1.0, 0.0, 0.0]);
        l.feed(SensorKind::Depth, 5.5, [1.0, 0.0, 0.0]);
        assert_eq!(l.stuck(6.0), None);
    }
}
