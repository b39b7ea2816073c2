//! The IMC system address a Kelpie vehicle prefers: derived from its id so it is the same in the
//! Neptus bridge and in the vehicle's own LSF log. Pure arithmetic; collisions are the bridge's job.

/// First address of IMC's range for "other vehicles" (imc.md: 0x2000-0x3FFF).
pub const VEHICLE_ADDRESS_FIRST: u16 = 0x2000;
/// Last address of that range.
pub const VEHICLE_ADDRESS_LAST: u16 = 0x3FFF;
/// Number of addresses in the range.
pub const VEHICLE_ADDRESS_COUNT: u32 =
    (VEHICLE_ADDRESS_LAST as u32) - (VEHICLE_ADDRESS_FIRST as u32) + 1;

/// FNV-1a 32-bit offset basis and prime (the published FNV parameters).
const FNV_OFFSET: u32 = 0x811C_9DC5;
const FNV_PRIME: u32 = 0x0100_0193;

/// The address `id` gets unless another vehicle already holds it: FNV-1a of the id folded into
/// 0x2000-0x3FFF. Stable across runs, machines and Rust versions.
pub fn preferred_address(id: &str) -> u16 {
    let hash = id.bytes().fold(FNV_OFFSET, |h, b| {
        (h ^ u32::from(b)).wrapping_mul(FNV_PRIME)
    });
    // The remainder is below VEHICLE_ADDRESS_COUNT (0x2000), so the sum fits in u16.
    VEHICLE_ADDRESS_FIRST + (hash % VEHICLE_ADDRESS_COUNT) as u16
}

/// The address after `address` in the vehicle range, wrapping from the last to the first: how a
/// collision is resolved (linear probing).
pub fn next_address(address: u16) -> u16 {
    if !(VEHICLE_ADDRESS_FIRST..VEHICLE_ADDRESS_LAST).contains(&address) {
        VEHICLE_ADDRESS_FIRST
    } else {
        address + 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn addresses_are_stable_and_in_the_vehicle_range() {
        for id in [
            "sim-1",
            "sim-2",
            "alpha",
            "",
            "a-very-long-vehicle-name-0123456789",
        ] {
            let a = preferred_address(id);
            assert!(
                (VEHICLE_ADDRESS_FIRST..=VEHICLE_ADDRESS_LAST).contains(&a),
                "{id}: {a:#x}"
            );
            assert_eq!(a, preferred_address(id));
        }
        // FNV-1a("a") = 0xE40C292C, a published test vector; 0xE40C292C % 0x2000 = 0x92C.
        assert_eq!(preferred_address("a"), 0x2000 + 0x092C);
        assert_ne!(preferred_address("sim-1"), preferred_address("sim-2"));
    }

    #[test]
    fn probing_wraps_inside_the_range() {
        assert_eq!(next_address(0x2000), 0x2001);
        assert_eq!(next_address(VEHICLE_ADDRESS_LAST), VEHICLE_ADDRESS_FIRST);
        assert_eq!(next_address(0x0801), VEHICLE_ADDRESS_FIRST);
    }
}
