//! The volume type: a 3-D array of voxels padded to power-of-two sides (ARCHITECTURE.md
//! 15.1), RGBT8 or 8-bit scalars with a classification table.

use tex_texture::Rgbt;

/// Largest side of a volume along any axis: the stored sides are powers of two up to
/// 2^9, so a slice index fits the address generator's 15-bit wrapped indices with room,
/// and 512^3 voxels stay addressable by 32-bit texel addresses.
pub const MAX_SIDE: u32 = 512;

/// Largest stored voxel count (512^3 = 2^27, 128 Mi voxels: 512 MiB as RGBT8).
pub const MAX_VOXELS: u64 = 1 << 27;

#[derive(Debug, thiserror::Error)]
pub enum VolumeError {
    #[error("{path}: {msg}")]
    File { path: std::path::PathBuf, msg: String },
    #[error("{0}")]
    Invalid(String),
}

pub(crate) fn file_err(path: &std::path::Path, msg: impl Into<String>) -> VolumeError {
    VolumeError::File { path: path.to_path_buf(), msg: msg.into() }
}

/// 256 RGBT8 entries: a filtered scalar, rounded to 8 bits, indexes it
/// (post-classification). Entry 0 is, by convention, what padding voxels show.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ClassTable(pub Box<[Rgbt; 256]>);

impl ClassTable {
    /// Grey ramp, transparency rising with the value: `[s, s, s, s]`. A neutral default
    /// that keeps every scalar distinguishable after classification.
    pub fn grey() -> ClassTable {
        let mut t = Box::new([[0u8; 4]; 256]);
        for (s, e) in t.iter_mut().enumerate() {
            *e = [s as u8; 4];
        }
        ClassTable(t)
    }

    pub fn get(&self, s: u8) -> Rgbt {
        self.0[s as usize]
    }
}

/// The stored voxels, `x` fastest: voxel `(x, y, z)` at `(z * side_y + y) * side_x + x`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Voxels {
    /// Pre-classified: a texel per voxel.
    Rgbt8(Vec<Rgbt>),
    /// 8-bit scalars and the table that classifies them after filtering.
    Scalar8 { values: Vec<u8>, table: ClassTable },
}

/// A 3-D texture: data size `dims`, stored size the next powers of two (padding at the
/// high end with value 0), voxels in [`Voxels`] order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Volume {
    dims: [u32; 3],
    log2: [u32; 3],
    voxels: Voxels,
}

fn check_dims(dims: [u32; 3]) -> Result<[u32; 3], VolumeError> {
    for (a, &n) in dims.iter().enumerate() {
        if n == 0 || n > MAX_SIDE {
            return Err(VolumeError::Invalid(format!(
                "volume is {}x{}x{}: side {} is {n}, must be 1..={MAX_SIDE}",
                dims[0],
                dims[1],
                dims[2],
                ["x", "y", "z"][a]
            )));
        }
    }
    let log2 = dims.map(|n| n.next_power_of_two().trailing_zeros());
    let stored: u64 = log2.iter().map(|&l| 1u64 << l).product();
    if stored > MAX_VOXELS {
        return Err(VolumeError::Invalid(format!(
            "volume is {}x{}x{}: {stored} stored voxels, more than {MAX_VOXELS}",
            dims[0], dims[1], dims[2]
        )));
    }
    Ok(log2)
}

/// Copies `data` (`dims`, x fastest) into a zero-filled array of the stored size.
fn pad<T: Copy + Default>(dims: [u32; 3], log2: [u32; 3], data: &[T]) -> Vec<T> {
    let [sx, sy, sz] = log2.map(|l| 1usize << l);
    let [nx, ny, nz] = dims.map(|n| n as usize);
    if [nx, ny, nz] == [sx, sy, sz] {
        return data.to_vec();
    }
    let mut out = vec![T::default(); sx * sy * sz];
    for z in 0..nz {
        for y in 0..ny {
            let src = (z * ny + y) * nx;
            let dst = (z * sy + y) * sx;
            out[dst..dst + nx].copy_from_slice(&data[src..src + nx]);
        }
    }
    out
}

fn check_len(dims: [u32; 3], len: usize) -> Result<(), VolumeError> {
    let want: u64 = dims.iter().map(|&n| u64::from(n)).product();
    if len as u64 != want {
        return Err(VolumeError::Invalid(format!(
            "volume is {}x{}x{} = {want} voxels, but {len} values were given",
            dims[0], dims[1], dims[2]
        )));
    }
    Ok(())
}

impl Volume {
    /// A scalar volume from `values` (`dims`, x fastest), padded to power-of-two sides.
    pub fn new_scalar(dims: [u32; 3], values: &[u8], table: ClassTable) -> Result<Volume, VolumeError> {
        let log2 = check_dims(dims)?;
        check_len(dims, values.len())?;
        Ok(Volume { dims, log2, voxels: Voxels::Scalar8 { values: pad(dims, log2, values), table } })
    }

    /// An RGBT8 volume from `texels` (`dims`, x fastest), padded to power-of-two sides.
    pub fn new_rgbt(dims: [u32; 3], texels: &[Rgbt]) -> Result<Volume, VolumeError> {
        let log2 = check_dims(dims)?;
        check_len(dims, texels.len())?;
        Ok(Volume { dims, log2, voxels: Voxels::Rgbt8(pad(dims, log2, texels)) })
    }

    /// The data size.
    pub fn dims(&self) -> [u32; 3] {
        self.dims
    }

    /// log2 of the stored sides.
    pub fn log2(&self) -> [u32; 3] {
        self.log2
    }

    /// The stored (power-of-two) sides.
    pub fn sides(&self) -> [u32; 3] {
        self.log2.map(|l| 1u32 << l)
    }

    /// The fraction of the stored cube along each axis that holds data.
    pub fn extent(&self) -> [f64; 3] {
        let s = self.sides();
        [0, 1, 2].map(|a| f64::from(self.dims[a]) / f64::from(s[a]))
    }

    pub fn voxels(&self) -> &Voxels {
        &self.voxels
    }

    pub fn is_scalar(&self) -> bool {
        matches!(self.voxels, Voxels::Scalar8 { .. })
    }

    pub fn table(&self) -> Option<&ClassTable> {
        match &self.voxels {
            Voxels::Scalar8 { table, .. } => Some(table),
            Voxels::Rgbt8(_) => None,
        }
    }

    fn index(&self, x: u32, y: u32, z: u32) -> usize {
        let s = self.sides();
        assert!(
            x < s[0] && y < s[1] && z < s[2],
            "voxel ({x}, {y}, {z}) outside the stored {}x{}x{}",
            s[0],
            s[1],
            s[2]
        );
        ((z as usize * s[1] as usize) + y as usize) * s[0] as usize + x as usize
    }

    /// The scalar at stored position `(x, y, z)`; `None` for an RGBT8 volume.
    ///
    /// # Panics
    /// Outside the stored size (wrapping is the sampler's job).
    pub fn scalar_at(&self, x: u32, y: u32, z: u32) -> Option<u8> {
        let i = self.index(x, y, z);
        match &self.voxels {
            Voxels::Scalar8 { values, .. } => Some(values[i]),
            Voxels::Rgbt8(_) => None,
        }
    }

    /// The voxel's RGBT8 value: the texel, or the scalar's table entry.
    ///
    /// # Panics
    /// Outside the stored size.
    pub fn rgbt_at(&self, x: u32, y: u32, z: u32) -> Rgbt {
        let i = self.index(x, y, z);
        match &self.voxels {
            Voxels::Rgbt8(t) => t[i],
            Voxels::Scalar8 { values, table } => table.get(values[i]),
        }
    }

    /// The same scalars with another classification table; `None` for an RGBT8 volume
    /// (nothing to classify).
    pub fn with_table(self, table: ClassTable) -> Option<Volume> {
        match self.voxels {
            Voxels::Rgbt8(_) => None,
            Voxels::Scalar8 { values, .. } => {
                Some(Volume { dims: self.dims, log2: self.log2, voxels: Voxels::Scalar8 { values, table } })
            }
        }
    }

    /// The pre-classified form: every voxel through the table before filtering (an RGBT8
    /// volume is returned as it is).
    pub fn pre_classified(&self) -> Volume {
        match &self.voxels {
            Voxels::Rgbt8(_) => self.clone(),
            Voxels::Scalar8 { values, table } => Volume {
                dims: self.dims,
                log2: self.log2,
                voxels: Voxels::Rgbt8(values.iter().map(|&s| table.get(s)).collect()),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pads_to_powers_of_two_with_zeros_and_keeps_positions() {
        let dims = [3, 2, 5];
        let values: Vec<u8> = (1..=30).collect();
        let v = Volume::new_scalar(dims, &values, ClassTable::grey()).unwrap();
        assert_eq!(v.sides(), [4, 2, 8]);
        assert_eq!(v.extent(), [0.75, 1.0, 0.625]);
        for z in 0..8 {
            for y in 0..2 {
                for x in 0..4 {
                    let want = if x < 3 && z < 5 { values[((z * 2 + y) * 3 + x) as usize] } else { 0 };
                    assert_eq!(v.scalar_at(x, y, z), Some(want), "({x}, {y}, {z})");
                }
            }
        }
    }

    #[test]
    fn bad_sizes_are_errors_naming_the_problem() {
        let e = Volume::new_scalar([0, 4, 4], &[], ClassTable::grey()).unwrap_err().to_string();
        assert!(e.contains("side x is 0"), "{e}");
        let e = Volume::new_rgbt([4, 513, 4], &[]).unwrap_err().to_string();
        assert!(e.contains("side y is 513"), "{e}");
        let e = Volume::new_scalar([2, 2, 2], &[0; 7], ClassTable::grey()).unwrap_err().to_string();
        assert!(e.contains("8 voxels, but 7"), "{e}");
    }

    #[test]
    fn pre_classified_applies_the_table() {
        let mut t = ClassTable::grey();
        t.0[7] = [1, 2, 3, 4];
        let v = Volume::new_scalar([1, 1, 2], &[7, 9], t).unwrap();
        let p = v.pre_classified();
        assert!(!p.is_scalar());
        assert_eq!(p.rgbt_at(0, 0, 0), [1, 2, 3, 4]);
        assert_eq!(p.rgbt_at(0, 0, 1), [9; 4]);
        assert_eq!(v.rgbt_at(0, 0, 0), [1, 2, 3, 4]);
    }
}
