//! Sweeps beyond one machine, for real: `tmu sweep --shard i/n` and `tmu merge`, the GNU
//! parallel script and the Slurm job array of `tools/cluster/`, each shown to give exactly
//! the table of one unsharded run; and `tmu merge` refusing shard sets that are not one
//! grid's shards, naming the files.
//!
//! The Slurm test starts a single-node Slurm (`tools/cluster/local_slurm.sh`: Debian's
//! slurm-wlm and munge, which tools/test.sh installs) and stops it whatever happens. A tool
//! that is missing fails the test, saying which.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

mod common;
use common::{fails_with, repo, scratch, tmu};

const SET: &str = "scenes/workloads/planar.json";

/// A small grid that still varies every axis the plots use: 3 scenes x 22 configurations (4
/// sizes x 3 ways x 2 latencies, less 4 KB 8-way, which has one set a half) = 66 cells (the
/// README's plot, docs/img/sweep_cache.svg).
const GRID: [&str; 8] = ["--sizes", "4,8,16,32", "--ways", "2,4,8", "--policies", "lru", "--latency", "50,200"];

fn ok(o: &Output, what: &str) -> String {
    assert!(
        o.status.success(),
        "{what} failed: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The unsharded run's CSV and JSON tables and its (1/1) shard file, once per test binary.
fn unsharded() -> &'static (String, String, PathBuf) {
    static ONCE: OnceLock<(String, String, PathBuf)> = OnceLock::new();
    ONCE.get_or_init(|| {
        let d = scratch("cluster_unsharded");
        let (csv, json, out, plots) = (d.join("sweep.csv"), d.join("sweep.json"), d.join("full.json"), d.join("plots"));
        let mut args = vec!["sweep", SET];
        args.extend(GRID);
        args.extend(["--csv", s(&csv), "--json", s(&json), "--out", s(&out), "--plots", s(&plots)]);
        ok(&tmu(&args), "unsharded sweep");
        (std::fs::read_to_string(&csv).unwrap(), std::fs::read_to_string(&json).unwrap(), out)
    })
}

/// The plots of a `--plots` folder.
fn plots(d: &Path) -> Vec<String> {
    ["cache.svg", "throughput.svg"].iter().map(|f| std::fs::read_to_string(d.join(f)).unwrap()).collect()
}

/// Runs shard `i` of `n` into `dir/shard_i.json`, with `extra` options after the grid's.
fn shard(dir: &Path, i: usize, n: usize, extra: &[&str]) -> PathBuf {
    let out = dir.join(format!("shard_{i}.json"));
    let sh = format!("{i}/{n}");
    let mut args = vec!["sweep", SET];
    args.extend(GRID);
    args.extend(extra);
    args.extend(["--shard", &sh, "--out", s(&out)]);
    ok(&tmu(&args), &format!("shard {sh}"));
    out
}

fn merge(files: &[&Path], dir: &Path) -> Output {
    let (csv, json) = (dir.join("merged.csv"), dir.join("merged.json"));
    let mut args = vec!["merge".to_string()];
    args.extend(files.iter().map(|f| s(f).to_string()));
    args.extend(["--csv".into(), s(&csv).into(), "--json".into(), s(&json).into()]);
    args.extend(["--plots".into(), s(&dir.join("plots")).into()]);
    let a: Vec<&str> = args.iter().map(|x| x.as_str()).collect();
    tmu(&a)
}

fn merged(dir: &Path) -> (String, String) {
    (
        std::fs::read_to_string(dir.join("merged.csv")).unwrap(),
        std::fs::read_to_string(dir.join("merged.json")).unwrap(),
    )
}

#[test]
fn shards_merged_equal_the_unsharded_run() {
    let (csv, json, full) = unsharded();
    // A header, 66 cells and 22 weighted rows.
    assert_eq!(csv.lines().count(), 1 + 66 + 22, "{csv}");
    let d = scratch("cluster_shards");
    // 80 shards: some run no cell at all.
    for n in [1, 7, 80] {
        let files: Vec<PathBuf> = (0..n).rev().map(|i| shard(&d, i, n, &[])).collect();
        let refs: Vec<&Path> = files.iter().map(|p| p.as_path()).collect();
        ok(&merge(&refs, &d), &format!("merge of {n}"));
        let (c, j) = merged(&d);
        assert!(c == *csv, "{n} shards merged: CSV differs from the unsharded run");
        assert!(j == *json, "{n} shards merged: JSON differs from the unsharded run");
        let p = plots(&d.join("plots"));
        assert!(p == plots(&repo().join("target/e2e-cli/cluster_unsharded/plots")), "{n} shards: plots differ");
        assert!(p[0].starts_with("<svg") && p[0].contains("2-way, 256 B lines, lru") && p[0].contains("Miss rate"));
        assert!(p[1].contains("latency 200") && p[1].contains("16 B/cycle"), "throughput.svg lacks its curves");
        for f in &files {
            std::fs::remove_file(f).unwrap();
        }
    }
    ok(&merge(&[full], &d), "merge of the unsharded file");
    assert!(merged(&d) == (csv.clone(), json.clone()));
}

/// The README's plot is this grid's cache.svg (`TMU_BLESS=1` rewrites it).
#[test]
fn the_readme_plot_is_the_sweeps() {
    unsharded();
    let fresh = std::fs::read_to_string(repo().join("target/e2e-cli/cluster_unsharded/plots/cache.svg")).unwrap();
    let doc = repo().join("docs/img/sweep_cache.svg");
    if std::env::var_os("TMU_BLESS").is_some() {
        std::fs::create_dir_all(doc.parent().unwrap()).unwrap();
        std::fs::write(&doc, &fresh).unwrap();
    }
    let committed = std::fs::read_to_string(&doc).unwrap_or_default();
    assert!(committed == fresh, "docs/img/sweep_cache.svg is not the sweep's plot: TMU_BLESS=1 rewrites it");
}

#[test]
fn merge_refuses_sets_that_are_not_one_grids_shards() {
    let d = scratch("cluster_bad");
    let a: Vec<PathBuf> = (0..3).map(|i| shard(&d, i, 3, &[])).collect();
    fails_with(&merge(&[&a[0], &a[2]], &d), &["missing shards 1/3"]);
    fails_with(&merge(&[&a[0], &a[1], &a[2], &a[1]], &d), &["shard 1/3 given twice", "shard_1.json"]);
    // A shard of another grid: one more size.
    let other = scratch("cluster_bad_other");
    let b = shard(&other, 1, 3, &["--bandwidth", "8"]);
    fails_with(&merge(&[&a[0], &b, &a[2]], &d), &["cluster_bad_other/shard_1.json", "another grid"]);
    // A shard of the same grid cut in another number of shards.
    let c = shard(&other, 0, 2, &[]);
    fails_with(&merge(&[&a[0], &a[1], &c], &d), &["shard 0/2", "one of 3"]);
    // Hand-edited files.
    let text = std::fs::read_to_string(&a[1]).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["rows"].as_array_mut().unwrap().pop();
    let short = d.join("short.json");
    std::fs::write(&short, serde_json::to_string(&v).unwrap()).unwrap();
    fails_with(&merge(&[&a[0], &short, &a[2]], &d), &["short.json", "rows are not the cells of shard 1/3"]);
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["grid"]["workloads"][0]["weight"] = serde_json::json!(3.0);
    let edited = d.join("edited.json");
    std::fs::write(&edited, serde_json::to_string(&v).unwrap()).unwrap();
    fails_with(&merge(&[&a[0], &edited, &a[2]], &d), &["edited.json", "does not match its grid"]);
    let junk = d.join("junk.json");
    std::fs::write(&junk, "{\"rows\": 1}").unwrap();
    fails_with(&merge(&[&a[0], &junk], &d), &["junk.json", "not a sweep shard file"]);
    fails_with(&merge(&[&d.join("absent.json")], &d), &["absent.json", "cannot read"]);
    // And the sweep's own bad input.
    fails_with(&tmu(&["sweep", SET, "--shard", "3/3", "--out", "x.json"]), &["--shard 3/3"]);
    fails_with(&tmu(&["sweep", SET, "--shard", "0/2"]), &["--out"]);
    let sets = [
        ("{\"workloads\": []}", "empty"),
        ("{\"workloads\": [{\"scene\": \"../default.json\", \"weight\": -1}]}", "workloads[0].weight"),
        ("{\"workloads\": [{\"scene\": \"../default.json\", \"weight\": 1e999}]}", "not JSON"),
        (
            "{\"workloads\": [{\"scene\": \"../default.json\"}, {\"scene\": \"../default.json\"}]}",
            "workloads[1].scene ../default.json: listed twice",
        ),
        ("{\"workloads\": [{\"scene\": \"../nowhere.json\"}]}", "nowhere.json"),
        ("{\"workloads\": [{\"scene\": \"../default.json\", \"wieght\": 2}]}", "unknown field"),
    ];
    for (k, (text, needle)) in sets.iter().enumerate() {
        let p = repo().join(format!("scenes/workloads/bad_{k}.json.tmp"));
        std::fs::write(&p, text).unwrap();
        let o = tmu(&["sweep", s(&p), "--sizes", "4", "--ways", "2", "--policies", "lru"]);
        std::fs::remove_file(&p).unwrap();
        fails_with(&o, &[&format!("bad_{k}.json.tmp"), needle]);
    }
}

#[test]
fn gnu_parallel_shards_merged_equal_the_unsharded_run() {
    assert!(
        Command::new("parallel").arg("--version").output().map(|o| o.status.success()).unwrap_or(false),
        "GNU parallel is missing: apt-get install -y parallel (tools/test.sh installs it as root)"
    );
    let (csv, json, _) = unsharded();
    let d = scratch("cluster_parallel");
    let mut cmd = Command::new("bash");
    cmd.arg("tools/cluster/parallel.sh").args(["4", env!("CARGO_BIN_EXE_tmu"), SET, s(&d)]).args(GRID);
    ok(&cmd.current_dir(repo()).output().unwrap(), "tools/cluster/parallel.sh");
    for i in 0..4 {
        assert!(d.join(format!("shard_{i}.json")).exists(), "parallel.sh: shard {i} missing");
    }
    assert!(std::fs::read_to_string(d.join("sweep.csv")).unwrap() == *csv, "GNU parallel: CSV differs");
    assert!(std::fs::read_to_string(d.join("sweep.json")).unwrap() == *json, "GNU parallel: JSON differs");
}

/// Stops the local Slurm however the test ends.
struct Slurm(PathBuf);

impl Drop for Slurm {
    fn drop(&mut self) {
        let _ = Command::new("bash")
            .args(["tools/cluster/local_slurm.sh", "stop", s(&self.0)])
            .current_dir(repo())
            .output();
    }
}

#[test]
fn slurm_job_array_shards_merged_equal_the_unsharded_run() {
    let (csv, json, _) = unsharded();
    let state = scratch("cluster_slurm_state");
    let start = Command::new("bash")
        .args(["tools/cluster/local_slurm.sh", "start", s(&state)])
        .current_dir(repo())
        .output()
        .unwrap();
    let _guard = Slurm(state.clone());
    ok(&start, "starting a local Slurm (tools/cluster/local_slurm.sh; needs root, slurm-wlm and munge)");
    let conf = state.join("slurm.conf");
    let out = scratch("cluster_slurm");
    let tmu_bin = Path::new(env!("CARGO_BIN_EXE_tmu")).canonicalize().unwrap();
    let set = repo().join(SET);
    let mut submit = Command::new("bash");
    submit.arg("tools/cluster/submit_slurm.sh").args(["4", s(&tmu_bin), s(&set), s(&out)]).args(GRID);
    let job = ok(&submit.env("SLURM_CONF", &conf).current_dir(repo()).output().unwrap(), "sbatch");
    let job = job.trim().to_string();
    assert!(job.parse::<u64>().is_ok(), "submit_slurm.sh printed '{job}', not a job id");
    let t0 = Instant::now();
    let state_of = || {
        let o = Command::new("scontrol").args(["show", "job", "-o", &job]).env("SLURM_CONF", &conf).output().unwrap();
        let text = String::from_utf8_lossy(&o.stdout).into_owned();
        text.split_whitespace().find_map(|w| w.strip_prefix("JobState=").map(str::to_string)).unwrap_or_default()
    };
    loop {
        let st = state_of();
        match st.as_str() {
            "COMPLETED" => break,
            "PENDING" | "RUNNING" | "CONFIGURING" | "COMPLETING" => {}
            other => panic!(
                "the merge job {job} ended {other}: {}",
                std::fs::read_to_string(out.join("merge.log")).unwrap_or_default()
            ),
        }
        assert!(t0.elapsed() < Duration::from_secs(600), "the Slurm jobs did not finish in 10 minutes (state {st})");
        std::thread::sleep(Duration::from_millis(500));
    }
    for i in 0..4 {
        assert!(out.join(format!("shard_{i}.json")).exists(), "array task {i} wrote no shard");
    }
    assert!(std::fs::read_to_string(out.join("sweep.csv")).unwrap() == *csv, "Slurm: CSV differs");
    assert!(std::fs::read_to_string(out.join("sweep.json")).unwrap() == *json, "Slurm: JSON differs");
}
