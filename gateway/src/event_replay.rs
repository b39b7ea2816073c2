//! Which numbered vehicle messages (`protocol::replay`: events, detection batches) the shore has:
//! per vehicle and stream, the run (epoch) and the last number applied, so a repeat is dropped
//! and a gap is asked for again. Pure state; the queries themselves are made by `fleet::watch`.

use std::collections::HashMap;

use protocol::keys::Topic;

/// What to do with one numbered message.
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

/// Per vehicle and stream, the messages applied so far.
#[derive(Debug, Default)]
pub struct Cursors {
    last: HashMap<(String, Topic), (String, u64)>,
}

impl Cursors {
    /// Decide about message `seq` of stream `topic` of run `epoch` of vehicle `id`, and count
    /// it applied when it is next in line. A new run starts the count again.
    pub fn arrive(&mut self, id: &str, topic: Topic, epoch: &str, seq: u64) -> Arrival {
        let entry = self
            .last
            .entry((id.to_string(), topic))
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

    /// The number to ask vehicle `id`'s replay of `topic` for messages after (0: everything it
    /// kept).
    pub fn replay_from(&self, id: &str, topic: Topic) -> u64 {
        self.last
            .get(&(id.to_string(), topic))
            .map_or(0, |(_, seq)| *seq)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn in_order_events_apply_and_repeats_are_dropped() {
        let mut c = Cursors::default();
        assert_eq!(c.arrive("sam-1", Topic::Events, "e1", 1), Arrival::Apply);
        assert_eq!(c.arrive("sam-1", Topic::Events, "e1", 2), Arrival::Apply);
        assert_eq!(c.arrive("sam-1", Topic::Events, "e1", 2), Arrival::Repeat);
        assert_eq!(c.arrive("sam-1", Topic::Events, "e1", 1), Arrival::Repeat);
        assert_eq!(c.replay_from("sam-1", Topic::Events), 2);
        assert_eq!(c.replay_from("sam-2", Topic::Events), 0);
    }

    #[test]
    fn a_gap_is_reported_from_the_last_applied_and_filled_by_replay() {
        let mut c = Cursors::default();
        assert_eq!(c.arrive("sam-1", Topic::Events, "e1", 1), Arrival::Apply);
        assert_eq!(
            c.arrive("sam-1", Topic::Events, "e1", 5),
            Arrival::Gap { after: 1 }
        );
        // The replay brings 2..=5 in order.
        for seq in 2..=5 {
            assert_eq!(
                c.arrive("sam-1", Topic::Events, "e1", seq),
                Arrival::Apply,
                "{seq}"
            );
        }
        assert_eq!(c.arrive("sam-1", Topic::Events, "e1", 5), Arrival::Repeat);
    }

    #[test]
    fn a_new_run_of_the_vehicle_counts_from_the_start() {
        let mut c = Cursors::default();
        c.arrive("sam-1", Topic::Events, "e1", 1);
        assert_eq!(c.arrive("sam-1", Topic::Events, "e2", 1), Arrival::Apply);
        assert_eq!(c.replay_from("sam-1", Topic::Events), 1);
    }

    #[test]
    fn each_stream_of_a_vehicle_is_counted_apart() {
        let mut c = Cursors::default();
        assert_eq!(c.arrive("sam-1", Topic::Events, "e1", 1), Arrival::Apply);
        assert_eq!(
            c.arrive("sam-1", Topic::Detections, "e1", 1),
            Arrival::Apply
        );
        assert_eq!(
            c.arrive("sam-1", Topic::Detections, "e1", 2),
            Arrival::Apply
        );
        assert_eq!(c.replay_from("sam-1", Topic::Events), 1);
        assert_eq!(c.replay_from("sam-1", Topic::Detections), 2);
    }

    #[test]
    fn a_shore_that_starts_late_asks_for_everything_and_takes_the_first_it_gets() {
        let mut c = Cursors::default();
        assert_eq!(
            c.arrive("sam-1", Topic::Events, "e1", 40),
            Arrival::Gap { after: 0 }
        );
    }
}
