//! The vehicle's numbered logs of what must not be lost on the way to shore (events, detection
//! batches): every message published gets the next sequence number and stays here (the newest
//! `capacity`) so the shore can ask for what it missed (`protocol::replay`). Pure data; it never
//! touches a socket or a clock.

use std::collections::VecDeque;

/// Events kept for replay: at the busiest (an inspection's stages, faults, a few a minute)
/// several hours' worth, a few hundred kilobytes of JSON.
pub const EVENT_LOG_CAPACITY: usize = 4096;

/// Detection batches kept for replay: at two a second some 17 minutes of link loss, at most a
/// few megabytes of JSON (a batch holds at most `protocol::MAX_DETECTIONS_PER_BATCH`).
pub const DETECTION_LOG_CAPACITY: usize = 2048;

/// Numbered messages, the newest `capacity` kept.
#[derive(Debug)]
pub struct NumberedLog {
    capacity: usize,
    next_seq: u64,
    kept: VecDeque<(u64, Vec<u8>)>,
    /// Messages pushed out of the log before anyone asked for them again.
    pub forgotten: u64,
}

impl NumberedLog {
    /// An empty log keeping the newest `capacity` messages; the first is number 1.
    pub fn new(capacity: usize) -> Self {
        Self {
            capacity: capacity.max(1),
            next_seq: 1,
            kept: VecDeque::new(),
            forgotten: 0,
        }
    }

    /// Keep `payload` (an encoded message) and return its sequence number.
    pub fn push(&mut self, payload: Vec<u8>) -> u64 {
        let seq = self.next_seq;
        self.next_seq += 1;
        if self.kept.len() == self.capacity {
            self.kept.pop_front();
            self.forgotten += 1;
        }
        self.kept.push_back((seq, payload));
        seq
    }

    /// Every kept message numbered after `seq`, oldest first.
    pub fn after(&self, seq: u64) -> Vec<(u64, Vec<u8>)> {
        self.kept
            .iter()
            .filter(|(s, _)| *s > seq)
            .cloned()
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn events_are_numbered_from_one_and_replayed_after_a_number() {
        let mut log = NumberedLog::new(EVENT_LOG_CAPACITY);
        for i in 0..5u8 {
            assert_eq!(log.push(vec![i]), u64::from(i) + 1);
        }
        let seqs: Vec<u64> = log.after(3).iter().map(|(s, _)| *s).collect();
        assert_eq!(seqs, vec![4, 5]);
        assert_eq!(log.after(0).len(), 5);
        assert!(log.after(5).is_empty());
    }

    #[test]
    fn the_log_keeps_the_newest_and_counts_what_it_forgot() {
        let mut log = NumberedLog::new(DETECTION_LOG_CAPACITY);
        for _ in 0..DETECTION_LOG_CAPACITY + 3 {
            log.push(Vec::new());
        }
        assert_eq!(log.forgotten, 3);
        let kept = log.after(0);
        assert_eq!(kept.len(), DETECTION_LOG_CAPACITY);
        assert_eq!(kept[0].0, 4);
    }
}
