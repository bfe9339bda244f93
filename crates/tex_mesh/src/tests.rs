use super::*;
use base64::Engine;

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tex_mesh_{tag}_{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn png_4x2() -> Vec<u8> {
    let mut t = Texture::new(4, 2, [0, 0, 0, 255]).unwrap();
    t.set(3, 0, [255, 0, 0, 255]);
    t.to_png_bytes().unwrap()
}

#[test]
fn obj_with_mtl_and_png() {
    let d = tmp("obj");
    std::fs::write(d.join("t.png"), png_4x2()).unwrap();
    std::fs::write(d.join("m.mtl"), "newmtl a\nKd 1 1 1\nmap_Kd t.png\n").unwrap();
    std::fs::write(
        d.join("q.obj"),
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl a\nf 1/1 2/2 3/3 4/4\n",
    )
    .unwrap();
    let m = load(&d.join("q.obj")).unwrap();
    assert_eq!(m.triangles.len(), 2, "the quad is triangulated");
    assert_eq!(m.materials.len(), 1);
    assert_eq!((m.materials[0].texture.width, m.materials[0].texture.height), (4, 2));
    assert_eq!(m.materials[0].wrap, [MeshWrap::Repeat; 2]);
    let t = m.triangles[0];
    assert_eq!(t.p[0], [0.0, 0.0, 0.0]);
    // vt (0, 0) is the bottom-left corner: image-convention (0, 1).
    assert_eq!(t.uv[0], [0.0, 1.0]);
    assert_eq!(t.uv[2], [1.0, 0.0]);
}

#[test]
fn obj_errors_name_the_file() {
    let d = tmp("objerr");
    std::fs::write(d.join("m.mtl"), "newmtl a\nKd 1 1 1\n").unwrap();
    std::fs::write(d.join("a.obj"), "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nusemtl a\nf 1/1 2/1 3/1\n")
        .unwrap();
    let e = load(&d.join("a.obj")).unwrap_err().to_string();
    assert!(e.contains("a.obj") && e.contains("no diffuse texture"), "{e}");
    std::fs::write(d.join("b.obj"), "v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n").unwrap();
    let e = load(&d.join("b.obj")).unwrap_err().to_string();
    assert!(e.contains("b.obj") && e.contains("no material"), "{e}");
    let e = load(&d.join("missing.obj")).unwrap_err().to_string();
    assert!(e.contains("missing.obj"), "{e}");
    let e = load(&d.join("x.stl")).unwrap_err().to_string();
    assert!(e.contains("unknown mesh file type"), "{e}");
    std::fs::write(d.join("c.obj"), "garbage \u{0} line\nf 9 9 9\n").unwrap();
    assert!(load(&d.join("c.obj")).is_err());
}

/// A glTF quad: positions, UVs and indices in one buffer, the PNG as a data URI, a
/// sampler with clamp / mirror.
fn gltf_json(buffer_uri: &str, image: &str) -> String {
    format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"mesh": 0, "translation": [0, 0, 5]}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "TEXCOORD_0": 1}}, "indices": 2, "material": 0}}]}}],
  "materials": [{{"pbrMetallicRoughness": {{"baseColorTexture": {{"index": 0}}}}}}],
  "textures": [{{"source": 0, "sampler": 0}}],
  "samplers": [{{"wrapS": 33071, "wrapT": 33648}}],
  "images": [{image}],
  "buffers": [{{"byteLength": 92, "uri": "{buffer_uri}"}}],
  "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 48}}, {{"buffer": 0, "byteOffset": 48, "byteLength": 32}},
                  {{"buffer": 0, "byteOffset": 80, "byteLength": 12}}],
  "accessors": [{{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}},
                {{"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"}},
                {{"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}}]}}"#
    )
}

fn quad_buffer() -> Vec<u8> {
    let mut b = Vec::new();
    for p in [[0f32, 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.]] {
        p.iter().for_each(|x| b.extend_from_slice(&x.to_le_bytes()));
    }
    for t in [[0f32, 1.], [1., 1.], [1., 0.], [0., 0.]] {
        t.iter().for_each(|x| b.extend_from_slice(&x.to_le_bytes()));
    }
    for i in [0u16, 1, 2, 0, 2, 3] {
        b.extend_from_slice(&i.to_le_bytes());
    }
    b
}

#[test]
fn gltf_embedded_and_external() {
    let d = tmp("gltf");
    let b64 = base64::engine::general_purpose::STANDARD;
    let buf = format!("data:application/octet-stream;base64,{}", b64.encode(quad_buffer()));
    let img = format!(r#"{{"uri": "data:image/png;base64,{}"}}"#, b64.encode(png_4x2()));
    std::fs::write(d.join("e.gltf"), gltf_json(&buf, &img)).unwrap();
    let m = load(&d.join("e.gltf")).unwrap();
    assert_eq!(m.triangles.len(), 2);
    assert_eq!(m.triangles[0].p[1], [1.0, 0.0, 5.0], "node translation applied");
    assert_eq!(m.triangles[0].uv[1], [1.0, 1.0]);
    assert_eq!(m.materials[0].wrap, [MeshWrap::Clamp, MeshWrap::Mirror]);
    assert_eq!(m.materials[0].texture.get(3, 0), [255, 0, 0, 255]);
    // External buffer and image files.
    std::fs::write(d.join("q.bin"), quad_buffer()).unwrap();
    std::fs::write(d.join("t.png"), png_4x2()).unwrap();
    std::fs::write(d.join("x.gltf"), gltf_json("q.bin", r#"{"uri": "t.png"}"#)).unwrap();
    let m2 = load(&d.join("x.gltf")).unwrap();
    assert_eq!(m2.triangles, m.triangles);
    // A .glb: the same JSON with the buffer in the BIN chunk and the image in a view.
    let json = gltf_json("", "")
        .replace(r#", "uri": """#, "")
        .replace(r#""images": [],"#, r#""images": [{"bufferView": 3, "mimeType": "image/png"}],"#);
    let png = png_4x2();
    let mut bin = quad_buffer();
    let json = json
        .replace(r#""byteLength": 92"#, &format!(r#""byteLength": {}"#, 92 + png.len()))
        .replace(
            r#"{"buffer": 0, "byteOffset": 80, "byteLength": 12}]"#,
            &format!(
                r#"{{"buffer": 0, "byteOffset": 80, "byteLength": 12}}, {{"buffer": 0, "byteOffset": 92, "byteLength": {}}}]"#,
                png.len()
            ),
        );
    bin.extend_from_slice(&png);
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let mut js = json.into_bytes();
    while js.len() % 4 != 0 {
        js.push(b' ');
    }
    let mut glb = Vec::new();
    glb.extend_from_slice(b"glTF");
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&((12 + 8 + js.len() + 8 + bin.len()) as u32).to_le_bytes());
    glb.extend_from_slice(&(js.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(&js);
    glb.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"BIN\0");
    glb.extend_from_slice(&bin);
    std::fs::write(d.join("q.glb"), glb).unwrap();
    let m3 = load(&d.join("q.glb")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(m3.triangles, m.triangles);
    assert_eq!(m3.materials[0].texture, m.materials[0].texture);
    // Errors name the file.
    std::fs::write(d.join("bad.gltf"), "{").unwrap();
    let e = load(&d.join("bad.gltf")).unwrap_err().to_string();
    assert!(e.contains("bad.gltf"), "{e}");
}
