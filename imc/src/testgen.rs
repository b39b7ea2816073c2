//! Seeded generator of arbitrary messages and packets (feature `testgen`), for property tests, the
//! imcpy cross-check and benchmarks. Deterministic for a seed; never used on the production path.

use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::header::Header;
use crate::messages::{Maneuver, Message, MessageType};
use crate::packet::Packet;

/// Deepest nesting the generator builds, so generated packets stay well under 65535 bytes.
pub const GEN_MAX_DEPTH: usize = 3;
/// The quiet bit of an IEEE-754 binary32 NaN.
const F32_QUIET_BIT: u32 = 0x0040_0000;
/// Longest generated list.
const GEN_MAX_LIST: usize = 3;
/// Longest generated text, characters.
const GEN_MAX_TEXT: usize = 24;
/// Longest generated rawdata, bytes.
const GEN_MAX_RAW: usize = 48;

/// A seeded source of arbitrary field values, biased towards edge cases.
pub struct Gen {
    rng: ChaCha8Rng,
}

/// A value the generator can build.
pub trait Generate: Sized {
    /// An arbitrary value; `depth` is the message nesting depth it will sit at.
    fn generate(g: &mut Gen, depth: usize) -> Self;
}

impl Gen {
    /// A generator with a fixed seed (same seed, same values).
    pub fn new(seed: u64) -> Self {
        Gen {
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.rng.random_bool(p.clamp(0.0, 1.0))
    }

    /// A number in `0..n` (0 when n is 0).
    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            self.rng.random_range(0..n)
        }
    }

    /// One element of `items`, if any.
    pub fn pick<T: Copy>(&mut self, items: &[T]) -> Option<T> {
        if items.is_empty() {
            None
        } else {
            Some(items[self.below(items.len())])
        }
    }

    /// Raw random bits.
    pub fn bits(&mut self) -> u64 {
        self.rng.next_u64()
    }

    /// A message of any known type.
    pub fn message(&mut self) -> Message {
        let id = self.pick(Message::KNOWN_IDS).unwrap_or(150);
        self.message_of(id)
            .unwrap_or(Message::Heartbeat(crate::Heartbeat {}))
    }

    /// A message of type `id`, if the codec knows it.
    pub fn message_of(&mut self, id: u16) -> Option<Message> {
        Message::generate_of_id(id, self, 0)
    }

    /// An arbitrary header.
    pub fn header(&mut self) -> Header {
        Header::generate(self, 0)
    }

    /// A packet of any known message type.
    pub fn packet(&mut self) -> Packet {
        let header = self.header();
        Packet {
            header,
            message: self.message(),
        }
    }

    /// A packet of message type `id`, if known.
    pub fn packet_of(&mut self, id: u16) -> Option<Packet> {
        let header = self.header();
        Some(Packet {
            header,
            message: self.message_of(id)?,
        })
    }

    fn list_len(&mut self, depth: usize) -> usize {
        if depth >= GEN_MAX_DEPTH {
            0
        } else {
            self.below(GEN_MAX_LIST + 1)
        }
    }
}

macro_rules! int_generate {
    ($($ty:ty),*) => {$(
        impl Generate for $ty {
            fn generate(g: &mut Gen, _depth: usize) -> Self {
                match g.below(4) {
                    0 => <$ty>::MIN,
                    1 => <$ty>::MAX,
                    2 => 0,
                    _ => g.bits() as $ty,
                }
            }
        }
    )*};
}
int_generate!(u8, u16, u32, i32);

impl Generate for f64 {
    fn generate(g: &mut Gen, _depth: usize) -> Self {
        match g.below(10) {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => -0.0,
            3 => f64::from_bits(g.bits()),
            4 => f64::MIN_POSITIVE / 2.0,
            _ => (g.bits() as f64 / u64::MAX as f64 - 0.5) * 2.0e3,
        }
    }
}

impl Generate for f32 {
    fn generate(g: &mut Gen, _depth: usize) -> Self {
        match g.below(10) {
            0 => f32::NAN,
            1 => f32::NEG_INFINITY,
            2 => -0.0,
            // Quiet NaNs only: a signalling f32 NaN cannot pass through a peer that widens to f64.
            3 => {
                let v = f32::from_bits(g.bits() as u32);
                if v.is_nan() {
                    f32::from_bits(v.to_bits() | F32_QUIET_BIT)
                } else {
                    v
                }
            }
            4 => f32::MAX,
            _ => ((g.bits() as f64 / u64::MAX as f64 - 0.5) * 2.0e3) as f32,
        }
    }
}

/// Characters for generated text: mostly ASCII as IMC intends, with some multi-byte UTF-8.
const TEXT_CHARS: &[char] = &[
    'a', 'Z', '0', ' ', ';', '=', '/', ':', '_', '-', '.', 'é', 'ø', '海', '~',
];

impl Generate for String {
    fn generate(g: &mut Gen, _depth: usize) -> Self {
        let n = g.below(GEN_MAX_TEXT + 1);
        (0..n)
            .map(|_| {
                if g.chance(0.7) {
                    char::from(b' ' + g.below(95) as u8)
                } else {
                    g.pick(TEXT_CHARS).unwrap_or('a')
                }
            })
            .collect()
    }
}

impl Generate for Vec<u8> {
    fn generate(g: &mut Gen, _depth: usize) -> Self {
        let n = g.below(GEN_MAX_RAW + 1);
        (0..n).map(|_| g.bits() as u8).collect()
    }
}

impl Generate for Option<Box<Message>> {
    fn generate(g: &mut Gen, depth: usize) -> Self {
        if depth >= GEN_MAX_DEPTH || g.chance(0.3) {
            return None;
        }
        let id = g.pick(Message::KNOWN_IDS)?;
        Message::generate_of_id(id, g, depth + 1).map(Box::new)
    }
}

impl Generate for Option<Maneuver> {
    fn generate(g: &mut Gen, depth: usize) -> Self {
        if depth >= GEN_MAX_DEPTH || g.chance(0.2) {
            None
        } else {
            Some(Maneuver::generate(g, depth + 1))
        }
    }
}

impl Generate for Vec<Message> {
    fn generate(g: &mut Gen, depth: usize) -> Self {
        let n = g.list_len(depth);
        (0..n)
            .filter_map(|_| {
                let id = g.pick(Message::KNOWN_IDS)?;
                Message::generate_of_id(id, g, depth + 1)
            })
            .collect()
    }
}

impl<T: MessageType + Generate> Generate for Vec<T> {
    fn generate(g: &mut Gen, depth: usize) -> Self {
        let n = g.list_len(depth);
        (0..n).map(|_| T::generate(g, depth + 1)).collect()
    }
}

impl Generate for Header {
    fn generate(g: &mut Gen, depth: usize) -> Self {
        Header {
            timestamp: f64::generate(g, depth),
            src: u16::generate(g, depth),
            src_ent: u8::generate(g, depth),
            dst: u16::generate(g, depth),
            dst_ent: u8::generate(g, depth),
        }
    }
}
