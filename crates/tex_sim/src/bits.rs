//! Fixed-width bit values as 32-bit words, least significant word first: the layout
//! Verilator uses for wide ports, so values cross the co-simulation boundary unconverted.

use std::fmt;

#[derive(Clone, PartialEq, Eq, Hash, Default)]
pub struct Bits {
    width: u32,
    words: Vec<u32>,
}

impl Bits {
    pub fn zero(width: u32) -> Self {
        Bits { width, words: vec![0; Self::nwords(width)] }
    }

    /// Number of 32-bit words that hold `width` bits (at least one).
    pub fn nwords(width: u32) -> usize {
        (width.max(1) as usize).div_ceil(32)
    }

    /// A value of `width <= 64` bits; higher bits of `v` are dropped.
    pub fn from_u64(width: u32, v: u64) -> Self {
        let mut b = Self::zero(width);
        b.set_field(0, width.min(64), v);
        b
    }

    pub fn from_bool(v: bool) -> Self {
        Self::from_u64(1, v as u64)
    }

    /// Builds a value from words (least significant first); bits above `width` are cleared.
    pub fn from_words(width: u32, words: &[u32]) -> Self {
        let mut b = Self::zero(width);
        for (dst, src) in b.words.iter_mut().zip(words) {
            *dst = *src;
        }
        b.mask_top();
        b
    }

    fn mask_top(&mut self) {
        let rem = self.width % 32;
        if rem != 0 {
            if let Some(last) = self.words.last_mut() {
                *last &= (1u32 << rem) - 1;
            }
        }
        if self.width == 0 {
            self.words.iter_mut().for_each(|w| *w = 0);
        }
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn words(&self) -> &[u32] {
        &self.words
    }

    pub fn bit(&self, i: u32) -> bool {
        i < self.width && (self.words[(i / 32) as usize] >> (i % 32)) & 1 == 1
    }

    pub fn set_bit(&mut self, i: u32, v: bool) {
        assert!(i < self.width, "bit {i} outside a {}-bit value", self.width);
        let w = &mut self.words[(i / 32) as usize];
        if v {
            *w |= 1 << (i % 32);
        } else {
            *w &= !(1 << (i % 32));
        }
    }

    /// Reads `len <= 64` bits starting at `lsb`.
    pub fn field(&self, lsb: u32, len: u32) -> u64 {
        assert!(len <= 64 && lsb + len <= self.width, "field [{lsb}+:{len}] of {}", self.width);
        let mut v = 0u64;
        for i in 0..len {
            v |= (self.bit(lsb + i) as u64) << i;
        }
        v
    }

    /// Writes `len <= 64` bits of `v` starting at `lsb`.
    pub fn set_field(&mut self, lsb: u32, len: u32, v: u64) {
        assert!(len <= 64 && lsb + len <= self.width, "field [{lsb}+:{len}] of {}", self.width);
        for i in 0..len {
            self.set_bit(lsb + i, (v >> i) & 1 == 1);
        }
    }

    /// Fixed-width lower-case hex, most significant digit first (the `$readmemh` form).
    pub fn to_hex(&self) -> String {
        let digits = (self.width.max(1) as usize).div_ceil(4);
        let mut s = String::with_capacity(digits);
        for d in (0..digits).rev() {
            let mut nib = 0;
            for b in 0..4 {
                if self.bit(d as u32 * 4 + b) {
                    nib |= 1 << b;
                }
            }
            s.push(char::from_digit(nib, 16).expect("nibble"));
        }
        s
    }

    /// Parses exactly `ceil(width/4)` hex digits; rejects bits above `width`.
    pub fn from_hex(width: u32, s: &str) -> Result<Bits, String> {
        let digits = (width.max(1) as usize).div_ceil(4);
        if s.len() != digits {
            return Err(format!("expected {digits} hex digits, found {}", s.len()));
        }
        let mut b = Bits::zero(width.max(1));
        b.width = width;
        for (k, ch) in s.chars().rev().enumerate() {
            let nib = ch.to_digit(16).ok_or_else(|| format!("'{ch}' is not a hex digit"))?;
            for bit in 0..4 {
                if (nib >> bit) & 1 == 1 {
                    let i = k as u32 * 4 + bit;
                    if i >= width {
                        return Err(format!("value does not fit in {width} bits"));
                    }
                    b.words[(i / 32) as usize] |= 1 << (i % 32);
                }
            }
        }
        Ok(b)
    }
}

impl fmt::Debug for Bits {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}'h{}", self.width, self.to_hex())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hex_round_trip_and_fields() {
        let mut b = Bits::zero(70);
        b.set_field(0, 64, 0xdead_beef_0123_4567);
        b.set_field(64, 6, 0x2a);
        let h = b.to_hex();
        assert_eq!(h.len(), 18);
        assert_eq!(Bits::from_hex(70, &h).unwrap(), b);
        assert_eq!(b.field(64, 6), 0x2a);
        assert!(Bits::from_hex(70, "ff0000000000000000").is_err());
        assert!(Bits::from_hex(70, "zz").is_err());
    }

    #[test]
    fn from_words_masks_the_top() {
        assert_eq!(Bits::from_words(4, &[0xff]).words(), &[0xf]);
    }
}
