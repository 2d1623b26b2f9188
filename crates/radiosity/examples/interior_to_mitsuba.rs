//! Writes `builtin:interior:DETAIL` as a Mitsuba 3 scene that both Mitsuba and this engine
//! read: `scene.xml` (the camera, one `obj` shape per material, area emitters) and one OBJ
//! file per material, in the format of `validation/make_scenes.py`.
//!
//!     cargo run --release -p radiosity --example interior_to_mitsuba -- 1 validation/scenes/interior
//!
//! Coordinates are written with Rust's shortest round-trip formatting, so the scene read
//! back is the built-in one bit for bit.

use radiosity::scene::generated::interior_desc;
use std::fmt::Write as _;
use std::io::Write as _;

fn main() -> std::io::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 3 {
        eprintln!("usage: interior_to_mitsuba DETAIL OUT_DIR");
        std::process::exit(2);
    }
    let detail: usize = args[1].parse().unwrap_or_else(|_| {
        eprintln!("DETAIL must be a whole number");
        std::process::exit(2);
    });
    let out = std::path::Path::new(&args[2]);
    std::fs::create_dir_all(out)?;
    let d = interior_desc(detail);
    let f3 = |v: radiosity::Vec3| format!("{:?}, {:?}, {:?}", v.x, v.y, v.z);
    let c = &d.cameras[0];
    let mut xml = String::from("<scene version=\"3.0.0\">\n");
    xml += "  <integrator type=\"path\"><integer name=\"max_depth\" value=\"-1\"/></integrator>\n";
    let _ = write!(
        xml,
        "  <sensor type=\"perspective\" id=\"camera\">\n    <string name=\"fov_axis\" value=\"x\"/>\n    \
         <float name=\"fov\" value=\"{:?}\"/>\n    <transform name=\"to_world\"><lookat origin=\"{}\" \
         target=\"{}\" up=\"{}\"/></transform>\n    <film type=\"hdrfilm\"><integer name=\"width\" \
         value=\"128\"/><integer name=\"height\" value=\"128\"/><rfilter type=\"box\"/></film>\n  </sensor>\n",
        c.fov_degrees,
        f3(c.eye),
        f3(c.target),
        f3(c.up)
    );
    for (mi, m) in d.materials.iter().enumerate() {
        let faces: Vec<&radiosity::scene::FaceDesc> = d
            .objects
            .iter()
            .flat_map(|o| &o.faces)
            .filter(|f| f.material as usize == mi)
            .collect();
        if faces.is_empty() {
            continue;
        }
        assert!(!m.two_sided, "the interior has one-sided materials only");
        let mut index = std::collections::HashMap::new();
        let mut verts = String::new();
        let mut lines = String::new();
        for f in faces {
            lines += "f";
            for &v in &f.vertices {
                let next = index.len() + 1;
                let id = *index.entry(v).or_insert_with(|| {
                    let p = d.positions[v as usize] * d.metres_per_unit;
                    let _ = writeln!(verts, "v {:?} {:?} {:?}", p.x, p.y, p.z);
                    next
                });
                let _ = write!(lines, " {id}");
            }
            lines += "\n";
        }
        let mut file = std::fs::File::create(out.join(format!("{}.obj", m.name)))?;
        file.write_all(verts.as_bytes())?;
        file.write_all(lines.as_bytes())?;
        let r = m.reflectance.0;
        let _ = write!(
            xml,
            "  <shape type=\"obj\" id=\"{0}\"><string name=\"filename\" value=\"{0}.obj\"/><boolean \
             name=\"face_normals\" value=\"true\"/><bsdf type=\"diffuse\"><rgb name=\"reflectance\" \
             value=\"{1:?}, {2:?}, {3:?}\"/></bsdf>",
            m.name, r[0], r[1], r[2]
        );
        let e = m.emission.0;
        if e.iter().any(|&x| x > 0.0) {
            let _ = write!(
                xml,
                "<emitter type=\"area\"><rgb name=\"radiance\" value=\"{:?}, {:?}, {:?}\"/></emitter>",
                e[0], e[1], e[2]
            );
        }
        xml += "</shape>\n";
    }
    xml += "</scene>\n";
    std::fs::write(out.join("scene.xml"), xml)
}
