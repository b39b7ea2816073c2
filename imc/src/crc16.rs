//! CRC-16/ARC, the checksum in every IMC packet's footer.
//! Pure function over bytes; it never decides what a packet is.

/// IMC's footer checksum: CRC-16/ARC (IMC.xml calls it CRC-16-IBM, polynomial 0x8005 reflected as
/// 0xA001, initial value 0, no final XOR). Check value for "123456789" is 0xBB3D.
/// Slicing-by-16 tables: 8 KiB, several times faster than byte-at-a-time on 100-byte packets.
const ARC: crc::Crc<u16, crc::Table<16>> = crc::Crc::<u16, crc::Table<16>>::new(&crc::CRC_16_ARC);

/// CRC-16/ARC of `bytes`, as IMC computes it over header + payload.
pub fn crc16(bytes: &[u8]) -> u16 {
    ARC.checksum(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_value_of_123456789_is_0xbb3d() {
        assert_eq!(crc16(b"123456789"), 0xBB3D);
    }

    #[test]
    fn crc_of_nothing_is_zero() {
        assert_eq!(crc16(&[]), 0);
    }
}
