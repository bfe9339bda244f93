//! The classification unit (`rtl/tex_classify.v`, docs/ARCHITECTURE.md 15.9): after the
//! contour unit, a fragment whose plane sets `classify` has its filtered R (the filtered
//! scalar of a volume stored as `[s, s, s, s]` texels) replaced by the table entry it
//! indexes. Post-classification, as volume renderers do it: filtering the scalar and then
//! classifying keeps boundaries that filtering pre-classified colours blurs.
//!
//! The unit is combinational (it adds no pipeline stage), so the model is a function and
//! a table; its write port is clocked: a write takes effect at the clock edge, after the
//! cycle's lookups.

pub mod unit;

/// The `2^texel_bits` entries, RGBT each, entry 0 first; all zero out of reset in the
/// model (the RTL has no reset: an entry nobody wrote is undefined, so whoever sets
/// `classify` on a plane writes every entry first).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Table {
    texel_bits: u32,
    entries: Vec<[u32; 4]>,
}

impl Table {
    /// An all-zero table of `2^texel_bits` entries (`texel_bits` in 1..=16).
    pub fn new(texel_bits: u32) -> Table {
        assert!((1..=16).contains(&texel_bits), "texel_bits {texel_bits} outside 1..=16");
        Table { texel_bits, entries: vec![[0; 4]; 1 << texel_bits] }
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The write port: `table[index] <= data` (`cls_index_i`, `cls_data_i`, R in the low
    /// bits); index bits above `texel_bits` are ignored, as the port is that wide.
    pub fn write(&mut self, index: u32, data: u64) {
        let t = self.texel_bits;
        let m = (1u64 << t) - 1;
        let i = (index as u64 & m) as usize;
        self.entries[i] = std::array::from_fn(|c| ((data >> (t * c as u32)) & m) as u32);
    }

    pub fn get(&self, index: u32) -> [u32; 4] {
        self.entries[(index as usize) & (self.entries.len() - 1)]
    }

    /// The unit's datapath: `classify ? table[rgbt.R] : rgbt` (the RTL also requires
    /// `in_valid`; an invalid cycle's output is not looked at by anyone).
    pub fn apply(&self, rgbt: [u32; 4], classify: bool) -> [u32; 4] {
        if classify {
            self.get(rgbt[0])
        } else {
            rgbt
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_unpack_r_in_the_low_bits_and_lookups_index_by_r() {
        let mut t = Table::new(8);
        assert_eq!(t.len(), 256);
        t.write(7, 0x4433_2211);
        t.write(256 + 9, 0xddcc_bbaa); // index 9: the port is 8 bits wide
        assert_eq!(t.get(7), [0x11, 0x22, 0x33, 0x44]);
        assert_eq!(t.get(9), [0xaa, 0xbb, 0xcc, 0xdd]);
        assert_eq!(t.apply([7, 1, 2, 3], true), [0x11, 0x22, 0x33, 0x44]);
        assert_eq!(t.apply([7, 1, 2, 3], false), [7, 1, 2, 3]);
        assert_eq!(t.apply([8, 8, 8, 8], true), [0, 0, 0, 0]);
    }
}
