//! Plan hashes as Neptus checks them: MD5 of a PlanSpecification's payload, per-plan summaries, and
//! the plan database MD5 over all plans. Pure functions; storing plans is the caller's job.

use md5::{Digest, Md5};

use crate::error::EncodeError;
use crate::header::MAX_PAYLOAD_LEN;
use crate::messages::{Message, PlanDBInformation, PlanDBState, PlanSpecification};
use crate::packet::payload_bytes;

/// MD5 of the plan's payload fields, little-endian with no header: what Neptus compares with
/// `PlanDBInformation.md5` to decide whether a plan is synchronized.
pub fn plan_md5(spec: &PlanSpecification) -> Result<[u8; 16], EncodeError> {
    Ok(plan_payload_and_md5(spec)?.1)
}

fn plan_payload_and_md5(spec: &PlanSpecification) -> Result<(usize, [u8; 16]), EncodeError> {
    let payload = payload_bytes(&Message::PlanSpecification(spec.clone()))?;
    if payload.len() > MAX_PAYLOAD_LEN {
        return Err(EncodeError::Oversized {
            total: payload.len() + crate::header::HEADER_LEN + 2,
        });
    }
    Ok((payload.len(), Md5::digest(&payload).into()))
}

/// The PlanDBInformation that describes a stored plan (plan_size = payload bytes, md5 = [`plan_md5`]).
pub fn plan_info(
    spec: &PlanSpecification,
    change_time: f64,
    change_sid: u16,
    change_sname: &str,
) -> Result<PlanDBInformation, EncodeError> {
    let (size, md5) = plan_payload_and_md5(spec)?;
    Ok(PlanDBInformation {
        plan_id: spec.plan_id.clone(),
        // Checked against MAX_PAYLOAD_LEN above, so it fits.
        plan_size: u16::try_from(size).unwrap_or(u16::MAX),
        change_time,
        change_sid,
        change_sname: change_sname.to_owned(),
        md5: md5.to_vec(),
    })
}

/// MD5 of the per-plan MD5s concatenated in plan_id order (byte-wise): the PlanDBState md5.
pub fn plan_db_md5(plans: &[PlanDBInformation]) -> [u8; 16] {
    let mut sorted: Vec<&PlanDBInformation> = plans.iter().collect();
    sorted.sort_by(|a, b| a.plan_id.as_bytes().cmp(b.plan_id.as_bytes()));
    let mut hasher = Md5::new();
    for info in sorted {
        hasher.update(&info.md5);
    }
    hasher.finalize().into()
}

/// A PlanDBState listing `plans` in plan_id order, with count, total size and database MD5.
pub fn plan_db_state(
    plans: &[PlanDBInformation],
    change_time: f64,
    change_sid: u16,
    change_sname: &str,
) -> PlanDBState {
    let mut plans_info = plans.to_vec();
    plans_info.sort_by(|a, b| a.plan_id.as_bytes().cmp(b.plan_id.as_bytes()));
    PlanDBState {
        plan_count: u16::try_from(plans_info.len()).unwrap_or(u16::MAX),
        plan_size: plans_info.iter().map(|p| u32::from(p.plan_size)).sum(),
        change_time,
        change_sid,
        change_sname: change_sname.to_owned(),
        md5: plan_db_md5(&plans_info).to_vec(),
        plans_info,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hex(b: &[u8]) -> String {
        b.iter().map(|x| format!("{x:02x}")).collect()
    }

    #[test]
    fn empty_plan_hashes_its_18_zero_bytes() {
        // md5 of 18 zero bytes (nine empty strings and lists), as imcpy computes it too.
        let spec = PlanSpecification::default();
        assert_eq!(
            hex(&plan_md5(&spec).unwrap()),
            "ff035bff2dcf972ee7dfd023455997ef"
        );
        assert_eq!(plan_info(&spec, 0.0, 0, "").unwrap().plan_size, 18);
    }

    #[test]
    fn database_md5_follows_plan_id_order_not_argument_order() {
        let a = plan_info(
            &PlanSpecification {
                plan_id: "a".into(),
                ..Default::default()
            },
            0.0,
            0,
            "",
        )
        .unwrap();
        let b = plan_info(
            &PlanSpecification {
                plan_id: "b".into(),
                ..Default::default()
            },
            0.0,
            0,
            "",
        )
        .unwrap();
        assert_eq!(
            plan_db_md5(&[a.clone(), b.clone()]),
            plan_db_md5(&[b.clone(), a.clone()])
        );
        let mut both = a.md5.clone();
        both.extend_from_slice(&b.md5);
        assert_eq!(
            plan_db_md5(&[b.clone(), a.clone()]),
            <[u8; 16]>::from(Md5::digest(&both))
        );
        let state = plan_db_state(&[b, a], 5.0, 1, "x");
        assert_eq!(state.plans_info[0].plan_id, "a");
        assert_eq!(state.plan_count, 2);
        assert_eq!(state.plan_size, 2 * 19);
    }

    #[test]
    fn two_empty_plans_hash_to_the_md5_of_their_md5s() {
        let empty = plan_info(&PlanSpecification::default(), 0.0, 0, "").unwrap();
        assert_eq!(
            hex(&plan_db_md5(&[empty.clone(), empty])),
            "5598cad7b2651d8a48de262c2da9d48d"
        );
    }
}
