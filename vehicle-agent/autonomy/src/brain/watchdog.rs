//! Data integrity: one watchdog per sensor, each expecting a reading within its timeout while it
//! is armed. Arming follows physics the brain knows (no DVL lock at the surface, no sonar while off).
//! Pure bookkeeping on times passed in; it never reads a clock.

use hardware::SensorKind;

use super::config::SensorWatch;

/// Watches every configured sensor.
#[derive(Debug, Clone)]
pub struct Watchdogs {
    watches: Vec<(SensorWatch, Option<f64>, Option<f64>)>,
}

/// A sensor whose data flow broke.
#[derive(Debug, Clone, PartialEq)]
pub struct Silence {
    pub sensor: SensorKind,
    pub silent_s: f64,
    pub timeout_s: f64,
}

impl Silence {
    /// In words, for events and reports: `dvl data lost (2.4 s silent, watchdog 2.0 s)`.
    pub fn describe(&self) -> String {
        format!(
            "{} data lost ({:.1} s silent, watchdog {:.1} s)",
            sensor_name(self.sensor),
            self.silent_s,
            self.timeout_s
        )
    }
}

/// The sensor's name in events (`dvl`, `imu`...).
pub fn sensor_name(sensor: SensorKind) -> &'static str {
    match sensor {
        SensorKind::Imu => "imu",
        SensorKind::Compass => "compass",
        SensorKind::Dvl => "dvl",
        SensorKind::Depth => "depth",
        SensorKind::Altimeter => "altimeter",
        SensorKind::Gps => "gps",
        SensorKind::Leak => "leak",
        SensorKind::Battery => "battery",
        SensorKind::Sonar => "sonar",
    }
}

impl Watchdogs {
    /// Watchdogs for `watches`, none armed yet.
    pub fn new(watches: &[SensorWatch]) -> Self {
        Self {
            watches: watches.iter().map(|w| (*w, None, None)).collect(),
        }
    }

    /// A reading of `sensor` arrived at `t_s`.
    pub fn feed(&mut self, sensor: SensorKind, t_s: f64) {
        for (w, last, _) in &mut self.watches {
            if w.sensor == sensor {
                *last = Some(t_s);
            }
        }
    }

    /// Arm or disarm `sensor`'s watchdog at `t_s`; arming starts its clock from `t_s`.
    pub fn arm(&mut self, sensor: SensorKind, armed: bool, t_s: f64) {
        for (w, _, armed_since) in &mut self.watches {
            if w.sensor == sensor {
                match (armed, *armed_since) {
                    (true, None) => *armed_since = Some(t_s),
                    (false, Some(_)) => *armed_since = None,
                    _ => {}
                }
            }
        }
    }

    /// The first armed sensor silent for longer than its timeout at `t_s`.
    pub fn silence(&self, t_s: f64) -> Option<Silence> {
        self.watches.iter().find_map(|(w, last, armed_since)| {
            let since = (*armed_since)?;
            let from = last.map_or(since, |l| l.max(since));
            let silent_s = t_s - from;
            (silent_s > w.timeout_s).then_some(Silence {
                sensor: w.sensor,
                silent_s,
                timeout_s: w.timeout_s,
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dvl() -> Vec<SensorWatch> {
        vec![SensorWatch {
            sensor: SensorKind::Dvl,
            rate_hz: 5.0,
            timeout_s: 2.0,
        }]
    }

    #[test]
    fn a_disarmed_sensor_may_stay_silent() {
        let w = Watchdogs::new(&dvl());
        assert_eq!(w.silence(100.0), None);
    }

    #[test]
    fn an_armed_sensor_silent_past_its_timeout_is_named() {
        let mut w = Watchdogs::new(&dvl());
        w.arm(SensorKind::Dvl, true, 10.0);
        w.feed(SensorKind::Dvl, 11.0);
        assert_eq!(w.silence(12.9), None);
        let s = w.silence(13.1).expect("silent");
        assert_eq!(s.sensor, SensorKind::Dvl);
        assert!(s.describe().starts_with("dvl data lost"));
    }

    #[test]
    fn arming_restarts_the_clock() {
        let mut w = Watchdogs::new(&dvl());
        w.feed(SensorKind::Dvl, 0.0);
        w.arm(SensorKind::Dvl, true, 50.0);
        assert_eq!(w.silence(51.0), None);
        assert!(w.silence(52.5).is_some());
    }
}
