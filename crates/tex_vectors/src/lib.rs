//! Test vectors for FPGA bring-up and for the self-checking Verilog testbenches.
//!
//! A set is three files in `vectors/<unit>/` (docs/ARCHITECTURE.md section 6):
//! `stimulus.hex` and `expected.hex` in `$readmemh` form, one fixed-width line per cycle,
//! and `manifest.json` naming every bit field. Packing is LSB-first in port-table order,
//! done with `bitvec` so the field arithmetic is the crate's, not ours.

pub mod units;

use bitvec::prelude::*;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::fs;
use std::path::{Path, PathBuf};
use tex_sim::{Bits, Dir, PortDef};
pub use units::{make_unit, make_unit_with, rebuild, CycleRecord, DynUnit, PipeSession, UNITS};

#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Field {
    pub name: String,
    pub lsb: u32,
    pub width: u32,
    pub meaning: String,
}

#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileInfo {
    pub file: String,
    /// Bits per line; each line has `ceil(width / 4)` hex digits.
    pub width: u32,
    pub lines: u64,
    pub sha256: String,
    pub fields: Vec<Field>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub unit: String,
    pub module: String,
    pub format: String,
    pub config: serde_json::Value,
    pub seed: u64,
    pub cycles: u64,
    pub reset_cycles: u32,
    pub stimulus: FileInfo,
    pub expected: FileInfo,
    pub generator: String,
}

/// A vector set in memory.
#[derive(Clone, Debug, PartialEq)]
pub struct VectorSet {
    pub manifest: Manifest,
    pub stimulus: String,
    pub expected: String,
}

#[derive(Debug, thiserror::Error)]
pub enum VectorError {
    #[error("{path}: {msg}")]
    File { path: PathBuf, msg: String },
    #[error("{0}")]
    Unit(#[from] units::UnitError),
}

fn file_err(path: &Path, msg: impl Into<String>) -> VectorError {
    VectorError::File { path: path.to_path_buf(), msg: msg.into() }
}

/// Cycles the testbench holds reset before cycle 0.
pub const RESET_CYCLES: u32 = 4;

fn fields(ports: &[PortDef], dir: Dir) -> (Vec<Field>, u32) {
    let mut lsb = 0;
    let mut out = Vec::new();
    for p in ports.iter().filter(|p| p.dir == dir) {
        out.push(Field { name: p.name.clone(), lsb, width: p.width, meaning: p.meaning.clone() });
        lsb += p.width;
    }
    (out, lsb)
}

/// Packs one cycle's ports into a `$readmemh` line.
pub fn pack_line(ports: &[Bits], width: u32) -> String {
    let mut bv: BitVec<u32, Lsb0> = BitVec::with_capacity(width as usize);
    for p in ports {
        for i in 0..p.width() {
            bv.push(p.bit(i));
        }
    }
    debug_assert_eq!(bv.len(), width as usize);
    let digits = (width.max(1) as usize).div_ceil(4);
    bv.resize(digits * 4, false);
    let mut s = String::with_capacity(digits + 1);
    for chunk in bv.chunks(4).rev() {
        s.push(char::from_digit(chunk.load_le::<u32>(), 16).expect("nibble"));
    }
    s
}

fn sha256_hex(s: &str) -> String {
    let d = Sha256::digest(s.as_bytes());
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// Runs a unit for `cycles` cycles from reset and packs what it saw.
pub fn generate(unit: &mut dyn DynUnit, cycles: u64) -> VectorSet {
    let ports = unit.port_defs();
    let (in_fields, in_w) = fields(&ports, Dir::In);
    let (out_fields, out_w) = fields(&ports, Dir::Out);
    unit.reset();
    let mut stimulus = String::new();
    let mut expected = String::new();
    for _ in 0..cycles {
        let rec = unit.step(false);
        stimulus.push_str(&pack_line(&rec.inputs, in_w));
        stimulus.push('\n');
        expected.push_str(&pack_line(&rec.outputs, out_w));
        expected.push('\n');
    }
    let name = unit.name();
    let manifest = Manifest {
        unit: name.to_string(),
        module: unit.module().to_string(),
        format: format!(
            "$readmemh text, one line per cycle starting at cycle 0 (the first cycle after {RESET_CYCLES} cycles of reset), \
             fields packed LSB first in port-table order of docs/ARCHITECTURE.md; inputs are applied after the falling edge, \
             outputs are compared before the rising edge"
        ),
        config: unit.config_json(),
        seed: unit.seed(),
        cycles,
        reset_cycles: RESET_CYCLES,
        stimulus: FileInfo { file: "stimulus.hex".into(), width: in_w, lines: cycles, sha256: sha256_hex(&stimulus), fields: in_fields },
        expected: FileInfo { file: "expected.hex".into(), width: out_w, lines: cycles, sha256: sha256_hex(&expected), fields: out_fields },
        generator: format!("tmu vectors --unit {name} --seed {} --cycles {cycles}", unit.seed()),
    };
    VectorSet { manifest, stimulus, expected }
}

impl VectorSet {
    pub fn manifest_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(&self.manifest).expect("manifest serialises");
        s.push('\n');
        s
    }

    pub fn write(&self, dir: &Path) -> Result<(), VectorError> {
        fs::create_dir_all(dir).map_err(|e| file_err(dir, format!("cannot create directory: {e}")))?;
        for (name, body) in [
            ("manifest.json", self.manifest_json()),
            (self.manifest.stimulus.file.as_str(), self.stimulus.clone()),
            (self.manifest.expected.file.as_str(), self.expected.clone()),
        ] {
            let p = dir.join(name);
            fs::write(&p, body).map_err(|e| file_err(&p, format!("cannot write: {e}")))?;
        }
        Ok(())
    }

    /// Reads and validates a set: manifest syntax, checksums, line count and width, and
    /// that every line is hex of the declared width.
    pub fn load(dir: &Path) -> Result<VectorSet, VectorError> {
        let mp = dir.join("manifest.json");
        let text = fs::read_to_string(&mp).map_err(|e| file_err(&mp, format!("cannot read: {e}")))?;
        let manifest: Manifest =
            serde_json::from_str(&text).map_err(|e| file_err(&mp, format!("malformed manifest: {e}")))?;
        let read = |info: &FileInfo| -> Result<String, VectorError> {
            let p = dir.join(&info.file);
            let body = fs::read_to_string(&p).map_err(|e| file_err(&p, format!("cannot read: {e}")))?;
            let digits = (info.width.max(1) as usize).div_ceil(4);
            let mut n = 0u64;
            for (i, line) in body.lines().enumerate() {
                if line.len() != digits {
                    return Err(file_err(
                        &p,
                        format!("line {}: expected {digits} hex digits, found {}", i + 1, line.len()),
                    ));
                }
                if let Some(bad) = line.chars().find(|c| !c.is_ascii_hexdigit()) {
                    return Err(file_err(&p, format!("line {}: '{bad}' is not a hex digit", i + 1)));
                }
                Bits::from_hex(info.width, line).map_err(|e| file_err(&p, format!("line {}: {e}", i + 1)))?;
                n += 1;
            }
            if n != info.lines {
                return Err(file_err(&p, format!("truncated or padded: {n} lines, manifest says {}", info.lines)));
            }
            let sum = sha256_hex(&body);
            if sum != info.sha256 {
                return Err(file_err(
                    &p,
                    format!("SHA-256 is {sum}, manifest says {}: the file is corrupted or was edited", info.sha256),
                ));
            }
            let declared: u32 = info.fields.iter().map(|f| f.width).sum();
            if declared != info.width {
                return Err(file_err(
                    &mp,
                    format!("fields of {} add up to {declared} bits, width says {}", info.file, info.width),
                ));
            }
            Ok(body)
        };
        let stimulus = read(&manifest.stimulus)?;
        let expected = read(&manifest.expected)?;
        if manifest.stimulus.lines != manifest.cycles || manifest.expected.lines != manifest.cycles {
            return Err(file_err(&mp, "line counts disagree with cycles"));
        }
        Ok(VectorSet { manifest, stimulus, expected })
    }

    /// Regenerates the set from its manifest (unit, config, seed, cycles).
    pub fn regenerate(&self) -> Result<VectorSet, VectorError> {
        let m = &self.manifest;
        let mut unit = make_unit_with(&m.unit, m.seed, Some(&m.config))?;
        Ok(generate(unit.as_mut(), m.cycles))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("tex_vectors_{name}_{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn pack_line_is_lsb_first() {
        let ports = vec![Bits::from_u64(1, 1), Bits::from_u64(8, 0xab), Bits::from_u64(3, 0)];
        assert_eq!(pack_line(&ports, 12), "157");
    }

    #[test]
    fn round_trip_and_corruption_detected() {
        for name in UNITS {
            let mut u = make_unit(name, 3).unwrap();
            let set = generate(u.as_mut(), 200);
            let d = tmp(name);
            set.write(&d).unwrap();
            let back = VectorSet::load(&d).unwrap();
            assert_eq!(back, set);
            assert_eq!(back.regenerate().unwrap(), set);
            // Truncate the expected file by one line.
            let p = d.join("expected.hex");
            let body = fs::read_to_string(&p).unwrap();
            let cut: String = body.lines().take(199).map(|l| format!("{l}\n")).collect();
            fs::write(&p, &cut).unwrap();
            let e = VectorSet::load(&d).unwrap_err().to_string();
            assert!(e.contains("expected.hex") && e.contains("truncated"), "{e}");
            // Flip one digit: checksum mismatch.
            let mut flipped = body.clone().into_bytes();
            flipped[0] = if flipped[0] == b'0' { b'1' } else { b'0' };
            fs::write(&p, &flipped).unwrap();
            let e = VectorSet::load(&d).unwrap_err().to_string();
            assert!(e.contains("SHA-256"), "{e}");
            // A non-hex character.
            let mut bad = body.into_bytes();
            bad[0] = b'g';
            fs::write(&p, &bad).unwrap();
            let e = VectorSet::load(&d).unwrap_err().to_string();
            assert!(e.contains("line 1") && e.contains("not a hex digit"), "{e}");
            fs::write(d.join("manifest.json"), "{\"unit\": ").unwrap();
            let e = VectorSet::load(&d).unwrap_err().to_string();
            assert!(e.contains("manifest.json") && e.contains("malformed"), "{e}");
            let _ = fs::remove_dir_all(&d);
        }
    }
}
