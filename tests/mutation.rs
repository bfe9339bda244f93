//! Every mutant of tools/mutate/mutants.json is caught by lock-step co-simulation:
//! the proof that a passing co-simulation means something.

use tmu_mutate::{baseline, describe, load_mutants, run_one, summary, work_dir, Verdict, XKind};

#[test]
fn every_mutant_is_caught() {
    let root = tex_tests::repo();
    let list = load_mutants(&root.join("tools/mutate/mutants.json")).unwrap();
    assert!(list.len() >= 20, "the mutant list shrank to {}", list.len());
    // Every unit and config the mutants run under passes on the unmutated RTL first.
    // (In its X mode: under unique X, under every X seed the mutants run under.)
    let mut sessions: Vec<(&str, Option<&serde_json::Value>, XKind)> = Vec::new();
    for m in &list {
        let s = (m.unit.as_str(), m.config.as_ref(), m.x);
        if !sessions.contains(&s) {
            sessions.push(s);
        }
    }
    for (unit, config, x) in &sessions {
        baseline(&root, unit, *config, *x, 20_000, 1).unwrap();
    }
    let work = work_dir();
    // Two workers (the machine's cores): each mutant is a Verilator build of its own.
    let mut outcomes: Vec<_> = std::thread::scope(|s| {
        let halves = [0, 1].map(|w| {
            let (root, work, list) = (&root, &work, &list);
            s.spawn(move || {
                list.iter().skip(w).step_by(2).map(|m| run_one(root, work, m, 20_000, 1)).collect::<Vec<_>>()
            })
        });
        halves.into_iter().flat_map(|h| h.join().expect("mutant worker")).collect()
    });
    outcomes.sort_by_key(|o| list.iter().position(|m| m.id == o.mutant.id));
    let (caught, total) = summary(&outcomes);
    let report: Vec<String> = outcomes.iter().map(describe).collect();
    eprintln!("{}\n{caught} of {total} mutants caught", report.join("\n"));
    for o in &outcomes {
        assert!(matches!(o.verdict, Verdict::Caught { .. }), "{}", describe(o));
    }
}
