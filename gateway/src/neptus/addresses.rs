//! IMC system addresses of the fleet's vehicles: each id's preferred address (derived from the id,
//! in 0x2000-0x3FFF), with collisions detected and resolved by probing. Plain state; no IO.

use std::collections::BTreeMap;

use kelpie_imc::address::{next_address, preferred_address, VEHICLE_ADDRESS_COUNT};

/// Why no address could be given.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum AddressError {
    #[error("all {VEHICLE_ADDRESS_COUNT} vehicle addresses 0x2000-0x3FFF are taken")]
    Exhausted,
}

/// Addresses given so far. A vehicle keeps its address for the life of the gateway.
#[derive(Debug, Clone, Default)]
pub struct AddressBook {
    by_address: BTreeMap<u16, String>,
    by_id: BTreeMap<String, u16>,
}

impl AddressBook {
    /// The address of `id`: its earlier one, else its preferred one, else (on a collision with
    /// another id) the next free address after it.
    pub fn assign(&mut self, id: &str) -> Result<u16, AddressError> {
        if let Some(&a) = self.by_id.get(id) {
            return Ok(a);
        }
        let mut address = preferred_address(id);
        for _ in 0..VEHICLE_ADDRESS_COUNT {
            if let std::collections::btree_map::Entry::Vacant(free) = self.by_address.entry(address)
            {
                free.insert(id.to_string());
                self.by_id.insert(id.to_string(), address);
                return Ok(address);
            }
            address = next_address(address);
        }
        Err(AddressError::Exhausted)
    }

    /// Whether `id` got an address other than its preferred one.
    pub fn collided(&self, id: &str) -> bool {
        self.by_id
            .get(id)
            .is_some_and(|&a| a != preferred_address(id))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_keep_their_preferred_address_and_collisions_move_on() {
        let mut book = AddressBook::default();
        let a = book.assign("sim-1").unwrap();
        assert_eq!(a, preferred_address("sim-1"));
        assert_eq!(book.assign("sim-1").unwrap(), a, "stable");
        // Find another id with the same preferred address.
        let twin = (0..200_000)
            .map(|i| format!("v{i}"))
            .find(|id| preferred_address(id) == a)
            .expect("some id collides within 200k tries");
        let b = book.assign(&twin).unwrap();
        assert_ne!(a, b);
        assert!(book.collided(&twin) && !book.collided("sim-1"));
        assert!((0x2000..=0x3FFF).contains(&b));
    }
}
