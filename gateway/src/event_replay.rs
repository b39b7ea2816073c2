//! Which numbered vehicle events (`protocol::replay`) the shore has: per vehicle, the run (epoch)
//! and the last number applied, so a repeat is dropped and a gap is asked for again. Pure state;
//! the queries themselves are made by `fleet::watch`.

use std::collections::HashMap;

/// What to do with one numbered event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arrival {
    /// New and next in line: apply it.
    Apply,
    /// Already applied (a replay overlapping the live stream): drop it.
    Repeat,
    /// Events were missed before it: hold it back and ask for those after this number (the
    /// replay brings it again, in order).
    Gap { after: u64 },
}

/// Per vehicle, the events applied so far.
#[derive(Debug, Default)]
pub struct Cursors {
    last: HashMap<String, (String, u64)>,
}

impl Cursors {
    /// Decide about event `seq` of run `epoch` of vehicle `id`, and count it applied when it is
    /// next in line. A new run starts the count again.
    pub fn arrive(&mut self, id: &str, epoch: &str, seq: u64) -> Arrival {
        let entry = self
            .last
            .entry(id.to_string())
            .or_insert_with(|| (epoch.to_string(), 0));
        if entry.0 != epoch {
            *entry = (epoch.to_string(), 0);
        }
        let last = entry.1;
        if seq <= last {
            return Arrival::Repeat;
        }
        if seq == last + 1 {
            entry.1 = seq;
            Arrival::Apply
        } else {
            Arrival::Gap { after: last }
        }
    }

    /// The number to ask vehicle `id`'s replay for events after (0: everything it kept).
    pub fn replay_from(&self, id: &str) -> u64 {
        self.last.get(id).map_or(0, |(_, seq)| *seq)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn in_order_events_apply_and_repeats_are_dropped() {
        let mut c = Cursors::default();
        assert_eq!(c.arrive("sam-1", "e1", 1), Arrival::Apply);
        assert_eq!(c.arrive("sam-1", "e1", 2), Arrival::Apply);
        assert_eq!(c.arrive("sam-1", "e1", 2), Arrival::Repeat);
        assert_eq!(c.arrive("sam-1", "e1", 1), Arrival::Repeat);
        assert_eq!(c.replay_from("sam-1"), 2);
        assert_eq!(c.replay_from("sam-2"), 0);
    }

    #[test]
    fn a_gap_is_reported_from_the_last_applied_and_filled_by_replay() {
        let mut c = Cursors::default();
        assert_eq!(c.arrive("sam-1", "e1", 1), Arrival::Apply);
        assert_eq!(c.arrive("sam-1", "e1", 5), Arrival::Gap { after: 1 });
        // The replay brings 2..=5 in order.
        for seq in 2..=5 {
            assert_eq!(c.arrive("sam-1", "e1", seq), Arrival::Apply, "{seq}");
        }
        assert_eq!(c.arrive("sam-1", "e1", 5), Arrival::Repeat);
    }

    #[test]
    fn a_new_run_of_the_vehicle_counts_from_the_start() {
        let mut c = Cursors::default();
        c.arrive("sam-1", "e1", 1);
        assert_eq!(c.arrive("sam-1", "e2", 1), Arrival::Apply);
        assert_eq!(c.replay_from("sam-1"), 1);
    }

    #[test]
    fn a_shore_that_starts_late_asks_for_everything_and_takes_the_first_it_gets() {
        let mut c = Cursors::default();
        assert_eq!(c.arrive("sam-1", "e1", 40), Arrival::Gap { after: 0 });
    }
}
