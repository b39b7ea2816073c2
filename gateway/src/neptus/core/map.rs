//! The vehicle's farm map to each console: a CcuEvent MAP_FEATURE_ADDED per buoy and line, sent
//! when it first appears, when it moves, and again every `MAP_RESEND_PERIOD_S`.

use imc::{CcuEvent, Message};

use super::super::features::map_events;
use super::discovery::Console;
use super::{Output, Peer, VehicleBridge, ENTITY_MAP, MAP_RESEND_PERIOD_S};

/// A mapped feature that moved less than this is not sent again (degrees, about 0.5 m).
const FEATURE_MOVE_DEG: f64 = 5e-6;

impl VehicleBridge {
    pub(super) fn map_if_due(
        &mut self,
        console: &mut Console,
        peer: Peer,
        t_s: f64,
        out: &mut Vec<Output>,
    ) {
        if t_s - console.last_map_resend_s >= MAP_RESEND_PERIOD_S {
            console.last_map_resend_s = t_s;
            console.features_sent.clear();
        }
        for event in self.map.as_ref().map(map_events).unwrap_or_default() {
            let Some(Message::MapFeature(feature)) = event.arg.as_deref() else {
                continue;
            };
            let key = feature
                .feature
                .first()
                .map(|p| {
                    (
                        p.lat.to_degrees(),
                        p.lon.to_degrees(),
                        feature.feature.len(),
                    )
                })
                .unwrap_or((0.0, 0.0, 0));
            let moved = console.features_sent.get(&event.id).is_none_or(|old| {
                (old.0 - key.0).abs() > FEATURE_MOVE_DEG
                    || (old.1 - key.1).abs() > FEATURE_MOVE_DEG
                    || old.2 != key.2
            });
            if moved {
                console.features_sent.insert(event.id.clone(), key);
                self.send_to_peer(out, peer, ENTITY_MAP, t_s, CcuEvent::clone(&event));
            }
        }
    }
}
