//! When the next behaviour-tree tick is due, on a fixed-rate grid, given the time passed in.
//! It has no clock of its own: the shell (real-time interval or simulator step) supplies `t_s`.

use thiserror::Error;

/// A tick may fall due this fraction of a period early, so that floating-point sums of steps
/// (0.30000000000000004) and Unix-epoch times (0.24 us resolution at 1.7e9 s) never miss a slot.
const GRID_SLACK_FRACTION: f64 = 1e-3;

/// A tick rate that cannot be used.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum ClockError {
    #[error("tick rate_hz: {0} is not a positive finite number")]
    BadRate(f64),
}

/// Says when the tree is due for its next tick at a fixed rate (default 10 Hz).
///
/// The first `poll` is always due and anchors the grid; afterwards ticks fall on
/// `origin + k / rate_hz`. When the caller is late by more than one period, the missed slots are
/// counted in [`TickClock::skipped`] and not replayed in a burst.
#[derive(Debug, Clone, PartialEq)]
pub struct TickClock {
    rate_hz: f64,
    origin_s: Option<f64>,
    next_slot: u64,
    skipped: u64,
}

impl Default for TickClock {
    fn default() -> Self {
        Self {
            rate_hz: Self::DEFAULT_RATE_HZ,
            origin_s: None,
            next_slot: 0,
            skipped: 0,
        }
    }
}

impl TickClock {
    /// Kelpie's default tick rate. SAM's py_trees tree ran at 3 Hz; 10 Hz matches telemetry.
    pub const DEFAULT_RATE_HZ: f64 = 10.0;

    /// A clock ticking at `rate_hz`, which must be positive and finite.
    pub fn new(rate_hz: f64) -> Result<Self, ClockError> {
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(ClockError::BadRate(rate_hz));
        }
        Ok(Self {
            rate_hz,
            ..Self::default()
        })
    }

    /// The configured rate.
    pub fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    /// Time between ticks.
    pub fn period_s(&self) -> f64 {
        1.0 / self.rate_hz
    }

    /// When the next tick is due; `None` before the first poll (the first poll is always due).
    pub fn next_due_s(&self) -> Option<f64> {
        self.origin_s
            .map(|origin| origin + self.next_slot as f64 * self.period_s())
    }

    /// True when a tick is due at `t_s` (does not advance the schedule).
    pub fn is_due(&self, t_s: f64) -> bool {
        if !t_s.is_finite() {
            return false;
        }
        match self.origin_s {
            None => true,
            Some(origin_s) => {
                (t_s - origin_s) + self.slack_s() >= self.next_slot as f64 * self.period_s()
            }
        }
    }

    /// True when a tick is due at `t_s`, and moves the schedule to the first slot after `t_s`.
    /// Times that are not finite or that go backwards are never due.
    pub fn poll(&mut self, t_s: f64) -> bool {
        if !self.is_due(t_s) {
            return false;
        }
        let Some(origin_s) = self.origin_s else {
            self.origin_s = Some(t_s);
            self.next_slot = 1;
            return true;
        };
        let slot = ((t_s - origin_s + self.slack_s()) / self.period_s()).floor() as u64;
        self.skipped += slot.saturating_sub(self.next_slot);
        self.next_slot = slot + 1;
        true
    }

    fn slack_s(&self) -> f64 {
        GRID_SLACK_FRACTION * self.period_s()
    }

    /// How many due slots were passed over because the caller came late.
    pub fn skipped(&self) -> u64 {
        self.skipped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_rate_is_10_hz_and_first_poll_is_due() {
        let mut clock = TickClock::default();
        assert_eq!(clock.rate_hz(), 10.0);
        assert_eq!(clock.next_due_s(), None);
        assert!(clock.poll(3.0));
        assert_eq!(clock.next_due_s(), Some(3.1));
    }

    #[test]
    fn a_1_ms_simulator_step_ticks_exactly_ten_times_per_second() {
        let mut clock = TickClock::default();
        let ticks = (0..10_000)
            .filter(|i| clock.poll(*i as f64 * 0.001))
            .count();
        assert_eq!(ticks, 100);
        assert_eq!(clock.skipped(), 0);
    }

    #[test]
    fn summed_tenth_second_steps_do_not_lose_ticks() {
        let mut clock = TickClock::new(10.0).expect("rate");
        let mut t_s = 0.0;
        let mut ticks = 0;
        for _ in 0..1000 {
            if clock.poll(t_s) {
                ticks += 1;
            }
            t_s += 0.1;
        }
        assert_eq!(ticks, 1000);
    }

    #[test]
    fn unix_epoch_times_tick_on_every_slot() {
        let mut clock = TickClock::default();
        let t0_s = 1_765_600_000.0;
        let ticks = (0..10_000)
            .filter(|k| clock.poll(t0_s + *k as f64 * 0.1))
            .count();
        assert_eq!(ticks, 10_000);
        assert_eq!(clock.skipped(), 0);
    }

    #[test]
    fn a_late_caller_gets_one_tick_and_the_missed_slots_are_counted() {
        let mut clock = TickClock::new(2.0).expect("rate");
        assert!(clock.poll(0.0));
        assert!(!clock.poll(0.4));
        assert!(clock.poll(2.1));
        assert_eq!(clock.skipped(), 3);
        assert_eq!(clock.next_due_s(), Some(2.5));
        assert!(!clock.poll(2.2));
    }

    #[test]
    fn time_going_backwards_or_nan_is_never_due() {
        let mut clock = TickClock::default();
        assert!(clock.poll(5.0));
        assert!(!clock.poll(4.0));
        assert!(!clock.poll(f64::NAN));
        assert!(clock.poll(5.1));
    }

    #[test]
    fn bad_rates_are_refused() {
        for rate in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(TickClock::new(rate).is_err(), "{rate}");
        }
    }
}
