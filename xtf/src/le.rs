//! Little-endian field reads from fixed-size blocks, and the one place a block is cut from input.
//! A block is cut with a length check first, so field reads at the format's constant offsets can
//! never fall outside it; nothing here may read input without that check.

use crate::error::XtfError;

/// A fixed-size structure of the format (file header, ping header, channel header...), already
/// checked to be wholly present in the input.
#[derive(Clone, Copy)]
pub(crate) struct Block<'a, const N: usize>(&'a [u8; N]);

/// Cuts the `N`-byte structure `what` starting at `at` out of `input`; `base` is added to offsets
/// in errors (the position of `input` in the caller's stream).
pub(crate) fn block<'a, const N: usize>(
    input: &'a [u8],
    at: usize,
    base: usize,
    what: &'static str,
) -> Result<Block<'a, N>, XtfError> {
    let truncated = || XtfError::Truncated {
        what,
        offset: base.saturating_add(at),
        needed: N,
        available: input.len().saturating_sub(at),
    };
    let end = at.checked_add(N).ok_or_else(truncated)?;
    let bytes = input.get(at..end).ok_or_else(truncated)?;
    let array: &[u8; N] = bytes.try_into().map_err(|_| truncated())?;
    Ok(Block(array))
}

// Offsets passed below are the specification's constants, all inside N: the indexing cannot fail
// for any input (a wrong constant would fail every test, not a hostile file).
impl<const N: usize> Block<'_, N> {
    fn array<const M: usize>(&self, at: usize) -> [u8; M] {
        let mut out = [0u8; M];
        out.copy_from_slice(&self.0[at..at + M]);
        out
    }

    pub(crate) fn u8(&self, at: usize) -> u8 {
        self.0[at]
    }

    pub(crate) fn u16(&self, at: usize) -> u16 {
        u16::from_le_bytes(self.array(at))
    }

    pub(crate) fn i16(&self, at: usize) -> i16 {
        i16::from_le_bytes(self.array(at))
    }

    pub(crate) fn u32(&self, at: usize) -> u32 {
        u32::from_le_bytes(self.array(at))
    }

    pub(crate) fn i32(&self, at: usize) -> i32 {
        i32::from_le_bytes(self.array(at))
    }

    pub(crate) fn f32(&self, at: usize) -> f32 {
        f32::from_le_bytes(self.array(at))
    }

    pub(crate) fn f64(&self, at: usize) -> f64 {
        f64::from_le_bytes(self.array(at))
    }

    /// A fixed-width text field: up to the first NUL, invalid UTF-8 replaced, trailing blanks cut.
    pub(crate) fn text(&self, at: usize, len: usize) -> String {
        let field = &self.0[at..at + len];
        let end = field.iter().position(|&b| b == 0).unwrap_or(len);
        String::from_utf8_lossy(&field[..end])
            .trim_end()
            .to_string()
    }
}
