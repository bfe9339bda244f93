//! Renders a scene with the f64 reference and writes a PNG.
//!
//! `cargo run --release -p tex_ref --example render_ref -- [scene.json] [out.png] [eq5|eq7] [exact|z2]`
//! (defaults: `scenes/default.json`, `/tmp/default_ref.png`, eq5, the scene's LOD mode).

use std::time::Instant;
use tex_ref::{contour_form_error, render, ContourForm, RefOptions};
use tex_scene::{LodMode, Scene};

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene_path = args.first().map_or("scenes/default.json", String::as_str);
    let out = args.get(1).map_or("/tmp/default_ref.png", String::as_str);
    let contour = match args.get(2).map(String::as_str) {
        None | Some("eq5") => ContourForm::Eq5,
        Some("eq7") => ContourForm::Eq7,
        Some(x) => return Err(format!("contour form {x:?}: expected eq5 or eq7")),
    };
    let lod_mode = match args.get(3).map(String::as_str) {
        None => None,
        Some("exact") => Some(LodMode::Exact),
        Some("z2") => Some(LodMode::Z2),
        Some(x) => return Err(format!("LOD mode {x:?}: expected exact or z2")),
    };
    let t0 = Instant::now();
    let scene = Scene::load(scene_path).map_err(|e| e.to_string())?;
    let t1 = Instant::now();
    let img = render(&scene, &RefOptions { contour, lod_mode });
    let t2 = Instant::now();
    img.save_png(out)?;
    let e = contour_form_error(&scene, lod_mode);
    println!(
        "{scene_path}: {}x{}, {} fragments; load {:.3} s, render {:.3} s; wrote {out}",
        img.width,
        img.height,
        img.fragments.len(),
        (t1 - t0).as_secs_f64(),
        (t2 - t1).as_secs_f64()
    );
    println!(
        "eq. 7 vs eq. 5 on {} contour fragments: max |dT| = {:.3} codes, mean {:.4}, {} >= 0.5 code",
        e.fragments, e.max_abs, e.mean_abs, e.over_half_code
    );
    Ok(())
}
