//! Mutation testing of the co-simulation harness.
//!
//! A harness that has never been seen to fail proves nothing. Each mutant in
//! `tools/mutate/mutants.json` is one deliberate bug of a kind an RTL engineer makes
//! (an operator swapped, a bit forced, a rounding constant changed, a pipeline register
//! dropped, a handshake term lost). The tool copies `rtl/`, applies one mutant, builds
//! it with Verilator and runs the unit's lock-step co-simulation; the mutant is caught
//! when co-simulation reports a mismatch. A mutant whose pattern does not match exactly
//! once, or that does not build, is an error of the mutant list, not a catch.
//!
//! A mutant runs in zero X (Verilator's `--x-initial 0`, the default) or, with `"x":
//! "unique"`, in unique X: whatever reset does not set starts random, so a deleted reset
//! shows. A random 1-bit register starts at its reset value half the time, so a unique-X
//! mutant runs under up to [`X_SEEDS`] X seeds (derived from the stimulus seed, see
//! [`x_seeds`]) and is caught when one of them shows a mismatch; its baseline must pass
//! under every one of them.

use serde::Deserialize;
use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;
use tex_cosim::{lockstep, CosimError, LockstepOptions, RtlModel, XMode};

/// How many X seeds a unique-X mutant (and its baseline) runs under.
pub const X_SEEDS: usize = 8;

/// The X mode a mutant's co-simulation runs in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum XKind {
    /// Every variable starts at zero (Verilator `--x-initial 0`).
    #[default]
    Zero,
    /// Whatever reset does not set starts random ([`X_SEEDS`] seeds).
    Unique,
}

/// The X modes a run of `unit` in `kind` goes through, in order: zero X once, or unique X
/// with seed `derive_x_seed(seed, "<unit>#k")` for k = 0 .. [`X_SEEDS`].
pub fn x_seeds(kind: XKind, unit: &str, seed: u64) -> Vec<XMode> {
    match kind {
        XKind::Zero => vec![XMode::Zero],
        XKind::Unique => (0..X_SEEDS)
            .map(|k| XMode::Unique { seed: tex_cosim::derive_x_seed(seed, &format!("{unit}#{k}")) })
            .collect(),
    }
}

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
    /// The X mode it runs in (default zero); "unique" for a mutant only unique X can
    /// catch, such as a deleted reset.
    #[serde(default)]
    pub x: XKind,
}

#[derive(Clone, Debug)]
pub enum Verdict {
    /// `x`: the X mode of the run that caught it, the `attempt`-th (0-based) of its X seeds.
    Caught {
        cycle: u64,
        port: String,
        x: XMode,
        attempt: usize,
    },
    Survived {
        cycles: u64,
    },
    Invalid(String),
}

#[derive(Clone, Debug)]
pub struct Outcome {
    pub mutant: Mutant,
    /// The X mode it ran in.
    pub x: XKind,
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

/// Runs one mutant: copy, mutate, build, co-simulate in the mutant's X mode.
pub fn run_one(root: &Path, work: &Path, m: &Mutant, cycles: u64, seed: u64) -> Outcome {
    run_one_x(root, work, m, cycles, seed, m.x)
}

/// The same in X mode `x` whatever the mutant says (to show which mode catches it).
pub fn run_one_x(root: &Path, work: &Path, m: &Mutant, cycles: u64, seed: u64, x: XKind) -> Outcome {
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
        let mut survived = 0;
        for (attempt, xm) in x_seeds(x, &m.unit, seed).into_iter().enumerate() {
            let mut unit = tex_vectors::make_unit_with(&m.unit, seed, m.config.as_ref()).map_err(|e| e.to_string())?;
            let mut rtl = RtlModel::for_unit_x(unit.as_ref(), &dir, xm).map_err(|e| format!("does not build: {e}"))?;
            let opts = LockstepOptions { cycles, window: 16, vcd_path: Some(dir.join("mismatch.vcd")) };
            match lockstep(unit.as_mut(), &mut rtl, &opts) {
                Ok(r) => survived = r.cycles,
                Err(CosimError::Mismatch(mm)) => {
                    return Ok(Verdict::Caught { cycle: mm.cycle, port: mm.port, x: xm, attempt })
                }
                Err(e) => return Err(e.to_string()),
            }
        }
        Ok(Verdict::Survived { cycles: survived })
    })()
    .unwrap_or_else(Verdict::Invalid);
    Outcome { mutant: m.clone(), x, verdict, seconds: t0.elapsed().as_secs_f64() }
}

/// The unmutated RTL under a mutant's traffic and config must pass, or a "catch" under
/// that config would prove nothing (the mismatch would be the config's, not the
/// mutant's). Under unique X it must pass under every seed the mutants run under.
/// Returns the error of a failing baseline.
pub fn baseline(
    root: &Path,
    unit: &str,
    config: Option<&serde_json::Value>,
    x: XKind,
    cycles: u64,
    seed: u64,
) -> Result<(), String> {
    for xm in x_seeds(x, unit, seed) {
        let mut u = tex_vectors::make_unit_with(unit, seed, config).map_err(|e| e.to_string())?;
        let mut rtl = RtlModel::for_unit_x(u.as_ref(), root, xm).map_err(|e| format!("does not build: {e}"))?;
        let opts = LockstepOptions { cycles, window: 16, vcd_path: None };
        lockstep(u.as_mut(), &mut rtl, &opts).map_err(|e| format!("{unit} baseline {config:?}: {e}"))?;
    }
    Ok(())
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
        Verdict::Caught { cycle, port, x: XMode::Zero, .. } => format!("caught   at cycle {cycle} on {port}"),
        Verdict::Caught { cycle, port, x: XMode::Unique { seed }, attempt } => {
            format!("caught   at cycle {cycle} on {port} (X unique, seed {seed}, X seed {} of {X_SEEDS})", attempt + 1)
        }
        Verdict::Survived { cycles } => match o.x {
            XKind::Zero => format!("SURVIVED {cycles} cycles (X zero)"),
            XKind::Unique => format!("SURVIVED {cycles} cycles under each of {X_SEEDS} unique-X seeds"),
        },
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
            x: XKind::Zero,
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
