//! The functional pipeline and the cycle-stepped unit models compute the same thing: the
//! default scene's fragments, pushed through each unit's cycle model under random valid
//! gaps and backpressure, come out with exactly the functional pipeline's values.

use tex_addr_gen::unit::{AddrGenIn, AddrGenUnit, Fragment};
use tex_contour::{ContourIn, ContourTxn, ContourUnit};
use tex_func::pipeline::{render, PipeConfig};
use tex_sim::stim::Driver;
use tex_sim::Unit;
use tex_trilinear::{TrilinearIn, TrilinearTxn, TrilinearUnit, Weights};

/// Streams `txns` through a unit in order under random handshake traffic and returns the
/// outputs in order.
fn stream<U: Unit, T: Clone>(
    unit: &mut U,
    txns: &[T],
    seed: u64,
    make: impl Fn(bool, T, bool) -> U::Inputs,
    ready: impl Fn(&U::Outputs) -> (bool, bool),
) -> Vec<U::Outputs> {
    let mut drv: Driver<usize> = Driver::new(seed, 700);
    let mut next = 0usize;
    let mut outs = Vec::with_capacity(txns.len());
    let mut guard = 0u64;
    while outs.len() < txns.len() {
        let d = drv.next(|_| next);
        let idx = d.txn.min(txns.len() - 1);
        let valid = d.in_valid && d.txn < txns.len();
        let inp = make(valid, txns[idx].clone(), d.out_ready);
        let o = unit.eval(&inp);
        let (in_ready, out_valid) = ready(&o);
        if out_valid && d.out_ready {
            outs.push(o.clone());
        }
        if valid && in_ready {
            next += 1;
        }
        drv.observe(in_ready);
        unit.tick(&inp);
        guard += 1;
        assert!(guard < 20 * txns.len() as u64 + 1000, "pipeline stalled");
    }
    outs
}

#[test]
fn default_scene_through_the_cycle_models_equals_the_functional_pipeline() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let scene = tex_scene::Scene::load(root.join("scenes/default.json")).unwrap();
    let cfg = PipeConfig::default();
    let pipe = render(&scene, &cfg).unwrap();
    // Every 7th fragment keeps the test quick while covering every plane and region.
    let pick: Vec<usize> = (0..pipe.fragments.len()).step_by(7).collect();

    let mut ag = AddrGenUnit::new(cfg.addr);
    for (k, p) in pipe.programmed.planes.iter().enumerate() {
        ag.load_plane(k, &p.state);
    }
    let frags: Vec<Fragment> = pick
        .iter()
        .map(|&k| {
            let f = &pipe.fragments[k];
            Fragment { x: f.x, y: f.y, plane: f.plane as u32, tag: k as u32 & 0xffff, ..Fragment::default() }
        })
        .collect();
    let outs = stream(
        &mut ag,
        &frags,
        1,
        |v, f, r| AddrGenIn { in_valid: v, frag: f, out_ready: r, ..Default::default() },
        |o| (o.in_ready, o.out_valid),
    );
    for (o, &k) in outs.iter().zip(&pick) {
        assert_eq!(o.out, pipe.addr[k], "fragment {k}: address generator");
    }

    let tri_txns: Vec<TrilinearTxn> = pick
        .iter()
        .map(|&k| {
            let a = &pipe.addr[k];
            let mut texels = [[[0u32; 4]; 4]; 2];
            for (i, addr) in a.addr.iter().enumerate() {
                texels[i / 4][i % 4] = pipe.programmed.memory[*addr as usize].map(u32::from);
            }
            TrilinearTxn {
                texels,
                weights: Weights {
                    alpha_f: a.alpha_f,
                    beta_f: a.beta_f,
                    alpha_c: a.alpha_c,
                    beta_c: a.beta_c,
                    gamma: a.gamma,
                },
                tag: k as u32 & 0xffff,
            }
        })
        .collect();
    let mut tri = TrilinearUnit::new(cfg.alu);
    let tri_out = stream(
        &mut tri,
        &tri_txns,
        2,
        |v, t, r| TrilinearIn { in_valid: v, txn: t, out_ready: r },
        |o| (o.in_ready, o.out_valid),
    );

    let con_txns: Vec<ContourTxn> = tri_out
        .iter()
        .zip(&pick)
        .map(|(o, &k)| {
            let a = &pipe.addr[k];
            ContourTxn { rgbt: o.rgbt, t_ext: o.t_ext, lod: a.lod, contour: a.contour, tag: k as u32 & 0xffff }
        })
        .collect();
    let mut con = ContourUnit::new(cfg.contour);
    let con_out = stream(
        &mut con,
        &con_txns,
        3,
        |v, t, r| ContourIn { in_valid: v, txn: t, out_ready: r },
        |o| (o.in_ready, o.out_valid),
    );
    for (o, &k) in con_out.iter().zip(&pick) {
        assert_eq!(o.rgbt, pipe.rgbt[k], "fragment {k}: colour");
    }
    assert!(pick.len() > 30_000);
}
