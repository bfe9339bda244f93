#[test]
fn probe() {
    let s = tex_scene::Scene::load("/tmp/hard/probe.json").unwrap();
    let t = &s.pyramids[0].levels[0];
    println!("{}x{}", t.width, t.height);
    for y in 0..t.height {
        let row: Vec<String> = (0..t.width).map(|x| format!("{:3}", t.texels[(y * t.width + x) as usize][3])).collect();
        println!("{}", row.join(" "));
    }
}
