//! Numbered events and their replay: a vehicle numbers every event it publishes (the Zenoh
//! attachment `{epoch}:{seq}`) and answers a query on its events key for those after a number,
//! so a shore that was away asks for exactly what it missed. Text only; no Zenoh here.

/// The selector parameter of a replay query: `kelpie/v/{id}/events?after=N` asks for the events
/// numbered after N.
pub const AFTER_PARAMETER: &str = "after";

/// The attachment of a published or replayed event: `{epoch}:{seq}`. The epoch names one run of
/// the vehicle (its Zenoh session id), so numbering that restarts at 1 is told apart.
pub fn attachment(epoch: &str, seq: u64) -> String {
    format!("{epoch}:{seq}")
}

/// Parse an [`attachment`] back into its epoch and sequence number; `None` for anything else.
pub fn parse_attachment(text: &str) -> Option<(&str, u64)> {
    let (epoch, seq) = text.rsplit_once(':')?;
    if epoch.is_empty() || !seq.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    Some((epoch, seq.parse().ok()?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_attachment_round_trips_and_garbage_is_refused() {
        let a = attachment("a1b2", 42);
        assert_eq!(parse_attachment(&a), Some(("a1b2", 42)));
        for bad in [
            "",
            "42",
            ":42",
            "x:",
            "x:-1",
            "x:+1",
            "x:1.5",
            "x:99999999999999999999999",
        ] {
            assert_eq!(parse_attachment(bad), None, "{bad}");
        }
    }
}
