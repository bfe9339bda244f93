//! Coordinate fragments (issue 11 deliverable 3, docs/ARCHITECTURE.md 15.10): fragments
//! that carry their own fixed-point (u, v, r) and LOD skip eq. 1 and the divide.
//!
//! Each bundled scene is rendered a second way: every fragment re-sent as a coordinate
//! fragment carrying the f64 reference's own coordinates. The cycle model of the whole
//! pipeline gives exactly the functional pipeline's colours for them, and their colour
//! error against the reference stays under a bound just above today's measured value
//! (printed with `cargo test --release -p tex_tests --test coord_fragments -- --nocapture`).

use tex_func::pipeline::{self, PipeConfig};
use tex_ref::RefOptions;
use tex_scene::Scene;

/// `(scene, pixel route RGB max, coordinate route RGB max, coordinate route RGB mean)`:
/// the bounds, each just above the value measured at the commit that added the test.
const BOUNDS: [(&str, f64, f64, f64); 2] =
    [("scenes/default.json", 1.08, 0.99, 0.0676), ("scenes/volume_mpr.json", 1.01, 1.01, 0.00984)];

#[test]
fn scenes_through_coordinate_fragments_meet_their_bounds_and_the_cycle_model() {
    let root = tex_tests::repo();
    let cfg = PipeConfig::default();
    for (name, pixel_max, coord_max, coord_mean) in BOUNDS {
        let scene = Scene::load(root.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        let reference = tex_ref::render(&scene, &RefOptions::default());
        let pixel = pipeline::render(&scene, &cfg).unwrap();
        let route = pipeline::render_coord_route(&scene, &cfg, &reference).unwrap();
        let ep = tex_func::error_report_of(&reference, &pixel.rgbt, &pixel.pixels);
        let ec = tex_func::error_report_of(&reference, &route.rgbt, &route.pixels);
        println!(
            "{name}: {} fragments; RGB error max / mean LSB: pixel fragments {:.5} / {:.5}, \
             coordinate fragments {:.5} / {:.5}",
            ec.fragments, ep.rgb_max_lsb, ep.rgb_mean_lsb, ec.rgb_max_lsb, ec.rgb_mean_lsb
        );
        assert!(ep.rgb_max_lsb <= pixel_max, "{name}: pixel route max {} > {pixel_max}", ep.rgb_max_lsb);
        assert!(ec.rgb_max_lsb <= coord_max, "{name}: coordinate route max {} > {coord_max}", ec.rgb_max_lsb);
        assert!(ec.rgb_mean_lsb <= coord_mean, "{name}: coordinate route mean {} > {coord_mean}", ec.rgb_mean_lsb);

        // Every 5th coordinate fragment through the cycle model of the whole pipeline,
        // interleaved with the pixel fragments of the same pixels (both kinds in one
        // stream): the same colours as the functional pipeline's.
        let pick: Vec<usize> = (0..route.fragments.len()).step_by(5).collect();
        let mut frags = Vec::new();
        for &k in &pick {
            frags.push(route.fragments[k]);
            let f = &pixel.fragments[k];
            frags.push(tex_addr_gen::unit::Fragment { x: f.x, y: f.y, plane: f.plane as u32, ..Default::default() });
        }
        let (out, st) = tex_pipe::run(tex_pipe::PipeConfig::default(), &pixel.programmed, &frags, |_| {}).unwrap();
        for (n, &k) in pick.iter().enumerate() {
            assert_eq!(out[2 * n], route.rgbt[k], "{name}: coordinate fragment {k}");
            assert_eq!(out[2 * n + 1], pixel.rgbt[k], "{name}: pixel fragment {k}");
        }
        assert_eq!(st.fragments, frags.len() as u64);
    }
}
