//! Mutation testing of the co-simulation harness.
//!
//! A harness that has never been seen to fail proves nothing. Each mutant in
//! `tools/mutate/mutants.json` is one deliberate bug of a kind an RTL engineer makes
//! (an operator swapped, a bit forced, a rounding constant changed, a pipeline register
//! dropped, a handshake term lost). The tool copies `rtl/`, applies one mutant, builds
//! it with Verilator and runs the unit's lock-step co-simulation; the mutant is caught
//! when co-simulation reports a mismatch. A mutant whose pattern does not match exactly
//! once, or that does not build, is an error of the mutant list, not a catch.

use serde::Deserialize;
use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;
use tex_cosim::{lockstep, CosimError, LockstepOptions, RtlModel};

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mutant {
    pub id: String,
    pub unit: String,
    /// Path relative to the repository root.
    pub file: String,
    pub kind: String,
    pub find: String,
    pub replace: String,
    /// Which occurrence of `find` to replace (0-based) when it occurs more than once;
    /// without it, `find` must occur exactly once.
    #[serde(default)]
    pub occurrence: Option<usize>,
    pub why: String,
    /// The unit's session config (as for `make_unit_with`), when the mutant needs other
    /// traffic or parameters than the unit's default (e.g. another replacement policy).
    #[serde(default)]
    pub config: Option<serde_json::Value>,
}

#[derive(Clone, Debug)]
pub enum Verdict {
    Caught { cycle: u64, port: String },
    Survived { cycles: u64 },
    Invalid(String),
}

#[derive(Clone, Debug)]
pub struct Outcome {
    pub mutant: Mutant,
    pub verdict: Verdict,
    pub seconds: f64,
}

pub fn load_mutants(path: &Path) -> anyhow::Result<Vec<Mutant>> {
    let text = fs::read_to_string(path).map_err(|e| anyhow::anyhow!("{}: cannot read: {e}", path.display()))?;
    let list: Vec<Mutant> =
        serde_json::from_str(&text).map_err(|e| anyhow::anyhow!("{}: malformed mutant list: {e}", path.display()))?;
    Ok(list)
}

/// Applies a mutant to `source`; errors if the pattern is not where the mutant says.
pub fn apply(m: &Mutant, source: &str) -> Result<String, String> {
    let hits: Vec<usize> = source.match_indices(&m.find).map(|(i, _)| i).collect();
    let at = match m.occurrence {
        None if hits.len() == 1 => hits[0],
        None => return Err(format!("pattern occurs {} times in {} (set \"occurrence\")", hits.len(), m.file)),
        Some(k) => {
            *hits.get(k).ok_or_else(|| format!("occurrence {k} of pattern not in {} ({} found)", m.file, hits.len()))?
        }
    };
    let mut out = String::with_capacity(source.len() + m.replace.len());
    out.push_str(&source[..at]);
    out.push_str(&m.replace);
    out.push_str(&source[at + m.find.len()..]);
    Ok(out)
}

fn copy_tree(src: &Path, dst: &Path) -> std::io::Result<()> {
    fs::create_dir_all(dst)?;
    for e in fs::read_dir(src)? {
        let e = e?;
        let to = dst.join(e.file_name());
        if e.file_type()?.is_dir() {
            copy_tree(&e.path(), &to)?;
        } else {
            fs::copy(e.path(), to)?;
        }
    }
    Ok(())
}

/// Runs one mutant: copy, mutate, build, co-simulate.
pub fn run_one(root: &Path, work: &Path, m: &Mutant, cycles: u64, seed: u64) -> Outcome {
    let t0 = Instant::now();
    let verdict = (|| -> Result<Verdict, String> {
        let dir = work.join(&m.id);
        let _ = fs::remove_dir_all(&dir);
        copy_tree(&root.join("rtl"), &dir.join("rtl")).map_err(|e| format!("copy rtl/: {e}"))?;
        let target = dir.join(&m.file);
        let src = fs::read_to_string(&target).map_err(|e| format!("{}: {e}", m.file))?;
        let mutated = apply(m, &src)?;
        if mutated == src {
            return Err("mutation leaves the file unchanged".into());
        }
        fs::write(&target, mutated).map_err(|e| format!("{}: {e}", target.display()))?;
        let mut unit = tex_vectors::make_unit_with(&m.unit, seed, m.config.as_ref()).map_err(|e| e.to_string())?;
        let mut rtl = RtlModel::for_unit(unit.as_ref(), &dir).map_err(|e| format!("does not build: {e}"))?;
        let opts = LockstepOptions { cycles, window: 16, vcd_path: Some(dir.join("mismatch.vcd")) };
        match lockstep(unit.as_mut(), &mut rtl, &opts) {
            Ok(r) => Ok(Verdict::Survived { cycles: r.cycles }),
            Err(CosimError::Mismatch(mm)) => Ok(Verdict::Caught { cycle: mm.cycle, port: mm.port }),
            Err(e) => Err(e.to_string()),
        }
    })()
    .unwrap_or_else(Verdict::Invalid);
    Outcome { mutant: m.clone(), verdict, seconds: t0.elapsed().as_secs_f64() }
}

/// The unmutated RTL under a mutant's traffic and config must pass, or a "catch" under
/// that config would prove nothing (the mismatch would be the config's, not the
/// mutant's). Returns the error of a failing baseline.
pub fn baseline(
    root: &Path,
    unit: &str,
    config: Option<&serde_json::Value>,
    cycles: u64,
    seed: u64,
) -> Result<(), String> {
    let mut u = tex_vectors::make_unit_with(unit, seed, config).map_err(|e| e.to_string())?;
    let mut rtl = RtlModel::for_unit(u.as_ref(), root).map_err(|e| format!("does not build: {e}"))?;
    let opts = LockstepOptions { cycles, window: 16, vcd_path: None };
    lockstep(u.as_mut(), &mut rtl, &opts).map(|_| ()).map_err(|e| format!("{unit} baseline {config:?}: {e}"))
}

/// Where mutant copies and their builds go.
pub fn work_dir() -> PathBuf {
    tex_cosim::cache_dir().join("../mutants")
}

pub fn summary(outcomes: &[Outcome]) -> (usize, usize) {
    let caught = outcomes.iter().filter(|o| matches!(o.verdict, Verdict::Caught { .. })).count();
    (caught, outcomes.len())
}

pub fn describe(o: &Outcome) -> String {
    let m = &o.mutant;
    let v = match &o.verdict {
        Verdict::Caught { cycle, port } => format!("caught   at cycle {cycle} on {port}"),
        Verdict::Survived { cycles } => format!("SURVIVED {cycles} cycles"),
        Verdict::Invalid(e) => format!("INVALID  {e}"),
    };
    format!("{:<28} {:<10} {:<16} {v}  ({:.1} s)", m.id, m.unit, m.kind, o.seconds)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(find: &str, occ: Option<usize>) -> Mutant {
        Mutant {
            id: "x".into(),
            unit: "trilinear".into(),
            file: "f".into(),
            kind: "k".into(),
            find: find.into(),
            replace: "Z".into(),
            occurrence: occ,
            why: String::new(),
            config: None,
        }
    }

    #[test]
    fn apply_requires_a_unique_or_named_match() {
        assert_eq!(apply(&m("b", None), "abc").unwrap(), "aZc");
        assert!(apply(&m("a", None), "aa").unwrap_err().contains("2 times"));
        assert_eq!(apply(&m("a", Some(1)), "aa").unwrap(), "aZ");
        assert!(apply(&m("q", None), "aa").is_err());
    }

    #[test]
    fn every_listed_mutant_applies_to_the_current_rtl() {
        let root = tex_cosim::repo_root();
        for mu in load_mutants(&root.join("tools/mutate/mutants.json")).unwrap() {
            let src = fs::read_to_string(root.join(&mu.file)).unwrap();
            apply(&mu, &src).unwrap_or_else(|e| panic!("{}: {e}", mu.id));
        }
    }
}
