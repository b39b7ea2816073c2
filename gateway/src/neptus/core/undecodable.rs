//! Requests that are well framed but cannot be read (a field the codec refuses, e.g. a maneuver
//! Kelpie does not know): a PlanDB or PlanControl REQUEST is still answered FAILURE with the
//! reason, from the fields every such request starts with, so Neptus is told why instead of
//! waiting.

use std::net::SocketAddr;

use imc::{
    decode_header, ByteOrder, DecodeError, MessageType, PlanControl, PlanControlOp, PlanDB,
    PlanDbOp, RequestType, HEADER_LEN,
};

use super::{Output, Peer, VehicleBridge, ENTITY_PLAN};

/// Reads the fields PlanDB and PlanControl both start with (type u8, op u8, request_id u16,
/// plan_id plaintext), so a request whose later fields cannot be decoded can still be refused.
fn request_prefix(payload: &[u8], order: ByteOrder) -> Option<(u8, u8, u16, String)> {
    let u16_at = |at: usize| -> Option<u16> {
        let b: [u8; 2] = payload.get(at..at + 2)?.try_into().ok()?;
        Some(match order {
            ByteOrder::Little => u16::from_le_bytes(b),
            ByteOrder::Big => u16::from_be_bytes(b),
        })
    };
    let r#type = *payload.first()?;
    let op = *payload.get(1)?;
    let request_id = u16_at(2)?;
    let len = usize::from(u16_at(4)?);
    let text = payload.get(6..6 + len)?;
    Some((
        r#type,
        op,
        request_id,
        String::from_utf8_lossy(text).into_owned(),
    ))
}

impl VehicleBridge {
    pub(super) fn refuse_undecodable(
        &mut self,
        bytes: &[u8],
        from: SocketAddr,
        error: &DecodeError,
        t_s: f64,
        out: &mut Vec<Output>,
    ) {
        if !matches!(error, DecodeError::Field { .. }) {
            return;
        }
        let Ok(head) = decode_header(bytes) else {
            return;
        };
        let end = HEADER_LEN + usize::from(head.size);
        let Some(payload) = bytes.get(HEADER_LEN..end) else {
            return;
        };
        let Some((r#type, op, request_id, plan_id)) = request_prefix(payload, head.byte_order)
        else {
            return;
        };
        if RequestType(r#type) != RequestType::REQUEST || head.header.dst != self.config.address {
            return;
        }
        let to = Peer {
            socket: from,
            address: head.header.src,
            entity: head.header.src_ent,
        };
        let info = format!("cannot read the request: {error}");
        match head.mgid {
            PlanDB::ID => {
                let reply = PlanDB {
                    r#type: RequestType::FAILURE,
                    op: PlanDbOp(op),
                    request_id,
                    plan_id,
                    arg: None,
                    info,
                };
                self.send_to_peer(out, to, ENTITY_PLAN, t_s, reply);
            }
            PlanControl::ID => {
                let reply = PlanControl {
                    r#type: RequestType::FAILURE,
                    op: PlanControlOp(op),
                    request_id,
                    plan_id,
                    flags: 0,
                    arg: None,
                    info,
                };
                self.send_to_peer(out, to, ENTITY_PLAN, t_s, reply);
            }
            _ => {}
        }
    }
}
