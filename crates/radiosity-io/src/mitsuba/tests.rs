//! Tests of the Mitsuba reader.

use super::*;
use radiosity::geometry::polygon;
use radiosity::geometry::polygon::{centroid, newell};
use radiosity::scene::{CameraDesc, FaceDesc, MaterialDesc, ObjectDesc, Specular, Warning};
use radiosity::{Error, ErrorKind, Rgb, SourceLoc, Vec3};

const FILE: &str = "scene.xml";

fn parse_opts(xml: &str, files: &[(&str, &[u8])], options: &MitsubaOptions) -> Result<SceneDesc> {
    let files: HashMap<String, Vec<u8>> = files
        .iter()
        .map(|(n, b)| (n.to_string(), b.to_vec()))
        .collect();
    let mut read = |p: &str| {
        files
            .get(p)
            .cloned()
            .ok_or_else(|| format!("no file {p:?}"))
    };
    parse_mitsuba(xml.as_bytes(), FILE, options, &mut read)
}
fn parse_with(xml: &str, files: &[(&str, &[u8])]) -> Result<SceneDesc> {
    parse_opts(xml, files, &MitsubaOptions::default())
}
fn parse(xml: &str) -> Result<SceneDesc> {
    parse_with(xml, &[])
}
fn scene(body: &str) -> String {
    format!("<scene version=\"3.0.0\">\n{body}\n</scene>\n")
}
fn object<'d>(d: &'d SceneDesc, name: &str) -> &'d ObjectDesc {
    d.objects
        .iter()
        .find(|o| o.name == name)
        .unwrap_or_else(|| {
            panic!(
                "no object {name:?} in {:?}",
                d.objects.iter().map(|o| &o.name).collect::<Vec<_>>()
            )
        })
}
fn points(d: &SceneDesc, f: &FaceDesc) -> Vec<Vec3> {
    f.vertices
        .iter()
        .map(|&v| d.positions[v as usize])
        .collect()
}
fn material<'d>(d: &'d SceneDesc, o: &ObjectDesc) -> &'d MaterialDesc {
    &d.materials[o.faces[0].material as usize]
}
fn normal(d: &SceneDesc, f: &FaceDesc) -> Vec3 {
    newell(&points(d, f)).normalize()
}
fn near(a: Vec3, b: Vec3) -> bool {
    (a - b).length() < 1e-9
}
fn warnings<'d>(d: &'d SceneDesc, needle: &str) -> Vec<&'d Warning> {
    d.warnings
        .iter()
        .filter(|w| w.message.contains(needle))
        .collect()
}
fn expect_error(xml: &str, files: &[(&str, &[u8])], file: &str, line: u32, needle: &str) -> Error {
    let err = parse_with(xml, files).expect_err("expected an error");
    assert_eq!(err.kind, ErrorKind::Parse, "{err}");
    let l = err.location.clone().expect("errors have locations");
    assert_eq!((l.file.as_str(), l.line), (file, line), "{err}");
    assert!(
        err.message.contains(needle),
        "{err:?} should mention {needle:?}"
    );
    err
}
/// Same set of points, in any order.
fn same_points(got: &[Vec3], want: &[Vec3]) {
    assert_eq!(got.len(), want.len());
    for w in want {
        assert!(got.iter().any(|g| near(*g, *w)), "{w} not in {got:?}");
    }
}
fn assert_closed_outward(d: &SceneDesc, o: &ObjectDesc, centre: Vec3) {
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    for f in &o.faces {
        let n = f.vertices.len();
        for k in 0..n {
            *edges
                .entry((f.vertices[k], f.vertices[(k + 1) % n]))
                .or_default() += 1;
        }
    }
    for (&(a, b), &count) in &edges {
        assert_eq!(count, 1, "directed edge {a}->{b} used {count} times");
        assert_eq!(
            edges.get(&(b, a)),
            Some(&1),
            "edge {a}-{b} is not shared by two faces"
        );
    }
    for f in &o.faces {
        let p = points(d, f);
        assert!(
            (centroid(&p) - centre).dot(newell(&p)) > 0.0,
            "face {:?} points inward",
            f.vertices
        );
    }
}

const CORNELL: &str = r#"<?xml version="1.0" encoding="utf-8"?>
<scene version="3.0.0">
<default name="white_r" value="0.75"/>
<bsdf type="twosided" id="white">
    <bsdf type="diffuse">
        <rgb name="reflectance" value="$white_r, 0.7, 0.65"/>
    </bsdf>
</bsdf>
<bsdf type="diffuse" id="red">
    <rgb name="reflectance" value="0.6 0.05 0.05"/>
</bsdf>
<sensor type="perspective" id="cam">
    <float name="fov" value="40"/>
    <string name="fov_axis" value="x"/>
    <transform name="to_world">
        <lookat origin="0, 1, 3.5" target="0, 1, 0" up="0, 1, 0"/>
    </transform>
    <sampler type="independent"><integer name="sample_count" value="64"/></sampler>
    <film type="hdrfilm">
        <integer name="width" value="512"/>
        <integer name="height" value="384"/>
        <rfilter type="gaussian"/>
    </film>
</sensor>
<integrator type="path"><integer name="max_depth" value="8"/></integrator>
<shape type="rectangle" id="floor">
    <transform name="to_world"><rotate x="1" angle="-90"/></transform>
    <ref id="white"/>
</shape>
<shape type="rectangle" id="ceiling">
    <transform name="to_world"><rotate x="1" angle="90"/><translate y="2"/></transform>
    <ref id="white"/>
</shape>
<shape type="rectangle" id="back">
    <transform name="to_world"><translate y="1" z="-1"/></transform>
    <ref id="white"/>
</shape>
<shape type="rectangle" id="left">
    <transform name="to_world"><rotate y="1" angle="90"/><translate x="-1" y="1"/></transform>
    <ref name="bsdf" id="red"/>
</shape>
<shape type="rectangle" id="light">
    <transform name="to_world">
        <scale x="0.25" y="0.2"/>
        <rotate x="1" angle="90"/>
        <translate x="0.1" y="1.99" z="0.05"/>
    </transform>
    <bsdf type="diffuse"><float name="reflectance" value="0.78"/></bsdf>
    <emitter type="area"><rgb name="radiance" value="17, 12, 4"/></emitter>
</shape>
</scene>
"#;

#[test]
fn cornell_box_of_rectangles() {
    let d = parse(CORNELL).unwrap();
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
    assert_eq!(d.metres_per_unit, 1.0);
    assert_eq!(d.objects.len(), 5);
    assert_eq!(d.objects.iter().map(|o| o.faces.len()).sum::<usize>(), 5);
    assert_eq!(d.positions.len(), 20);

    // Floor: y = 0, facing up; ceiling facing down at y = 2; back wall facing +z.
    let floor = object(&d, "floor");
    assert!(near(normal(&d, &floor.faces[0]), Vec3::Y));
    assert!(points(&d, &floor.faces[0])
        .iter()
        .all(|p| p.y.abs() < 1e-12));
    let ceiling = object(&d, "ceiling");
    assert!(near(normal(&d, &ceiling.faces[0]), -Vec3::Y));
    assert!(points(&d, &ceiling.faces[0])
        .iter()
        .all(|p| (p.y - 2.0).abs() < 1e-12));
    assert!(near(normal(&d, &object(&d, "back").faces[0]), Vec3::Z));
    assert!(near(normal(&d, &object(&d, "left").faces[0]), Vec3::X));

    // Light: scaled, rotated to face down, translated.
    let light = object(&d, "light");
    let corners = points(&d, &light.faces[0]);
    let want: Vec<Vec3> = [(-0.15, -0.15), (0.35, -0.15), (0.35, 0.25), (-0.15, 0.25)]
        .iter()
        .map(|&(x, z)| Vec3::new(x, 1.99, z))
        .collect();
    same_points(&corners, &want);
    assert!(near(normal(&d, &light.faces[0]), -Vec3::Y));
    assert_eq!(
        light.faces[0].source,
        SourceLoc {
            file: FILE.into(),
            line: 42
        }
    );

    // Materials.
    let white = material(&d, floor);
    assert_eq!(white.name, "white");
    assert_eq!(white.reflectance, Rgb::new(0.75, 0.7, 0.65));
    assert!(white.two_sided);
    assert!(white.emission.is_zero());
    assert_eq!(
        floor.faces[0].material, ceiling.faces[0].material,
        "one material per bsdf"
    );
    let red = material(&d, object(&d, "left"));
    assert_eq!(
        (red.reflectance, red.two_sided),
        (Rgb::new(0.6, 0.05, 0.05), false)
    );
    let lamp = material(&d, light);
    assert_eq!(lamp.reflectance, Rgb::splat(0.78));
    assert_eq!(lamp.emission, Rgb::new(17.0, 12.0, 4.0));
    assert!(!lamp.two_sided);
    assert_eq!(lamp.name, "diffuse_2@light");

    // Camera.
    assert_eq!(d.cameras.len(), 1);
    let cam = &d.cameras[0];
    assert_eq!(cam.name, "cam");
    assert!(near(cam.eye, Vec3::new(0.0, 1.0, 3.5)));
    assert!(near(cam.target, Vec3::new(0.0, 1.0, 2.5)));
    assert!(near(cam.up.normalize(), Vec3::Y));
    assert!((cam.fov_degrees - 40.0).abs() < 1e-12);

    // The result is a valid scene.
    let built = radiosity::scene::Scene::build(&d);
    assert!(built.is_ok(), "{:?}", built.err());
}

fn camera_with(fov: &str, extra: &str, width: u32, height: u32) -> CameraDesc {
    let xml = scene(&format!(
        "<sensor type=\"perspective\">{fov}{extra}<film type=\"hdrfilm\">\
         <integer name=\"width\" value=\"{width}\"/><integer name=\"height\" value=\"{height}\"/></film></sensor>"
    ));
    let d = parse(&xml).unwrap();
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
    d.cameras[0].clone()
}

#[test]
fn horizontal_fov_from_each_fov_axis() {
    let fov = "<float name=\"fov\" value=\"30\"/>";
    let axis = |a: &str| format!("<string name=\"fov_axis\" value=\"{a}\"/>");
    let from_vertical =
        |v: f64, aspect: f64| 2.0 * ((0.5 * v).to_radians().tan() * aspect).atan().to_degrees();
    let close = |a: f64, b: f64| assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    close(camera_with(fov, &axis("x"), 1024, 768).fov_degrees, 30.0);
    close(camera_with(fov, "", 1024, 768).fov_degrees, 30.0);
    let y = camera_with(fov, &axis("y"), 1024, 768).fov_degrees;
    close(y, from_vertical(30.0, 4.0 / 3.0));
    assert!(y > 38.0 && y < 40.0, "{y}");
    // smaller/larger pick the shorter/longer side.
    close(camera_with(fov, &axis("smaller"), 1024, 768).fov_degrees, y);
    close(
        camera_with(fov, &axis("larger"), 1024, 768).fov_degrees,
        30.0,
    );
    close(
        camera_with(fov, &axis("smaller"), 768, 1024).fov_degrees,
        30.0,
    );
    close(
        camera_with(fov, &axis("larger"), 768, 1024).fov_degrees,
        from_vertical(30.0, 0.75),
    );
    // Diagonal: the width is 4/5 of a 4:3 diagonal.
    let diag = camera_with(fov, &axis("diagonal"), 800, 600).fov_degrees;
    close(
        (0.5 * diag).to_radians().tan(),
        0.8 * (15.0f64).to_radians().tan(),
    );
    // Default: Mitsuba's 768 × 576 film and a 50 mm focal length (diagonal fov).
    let d = parse(&scene("<sensor type=\"perspective\"/>")).unwrap();
    let expect = 2.0
        * (0.8 * (36.0f64 * 36.0 + 24.0 * 24.0).sqrt() / 100.0)
            .atan()
            .to_degrees();
    close(d.cameras[0].fov_degrees, expect);
    assert_eq!(d.cameras[0].name, "perspective_0");
    assert!(near(d.cameras[0].target, Vec3::Z));
}

/// The film's size reaches the camera (the renderer's default image size): given
/// directly, through a `$name` default, or Mitsuba's own 768 × 576 when there is no film.
#[test]
fn the_film_size_reaches_the_camera() {
    assert_eq!(camera_with("", "", 256, 128).film_px, Some([256, 128]));
    let d = parse(&scene(
        "<default name=\"res\" value=\"64\"/>\
         <sensor type=\"perspective\"><film type=\"hdrfilm\">\
         <integer name=\"width\" value=\"$res\"/><integer name=\"height\" value=\"48\"/>\
         </film></sensor>",
    ))
    .unwrap();
    assert_eq!(d.cameras[0].film_px, Some([64, 48]));
    let d = parse(&scene("<sensor type=\"perspective\"/>")).unwrap();
    assert_eq!(d.cameras[0].film_px, Some([768, 576]));
}

#[test]
fn cube_and_sphere_are_closed_with_outward_normals() {
    let d = parse(&scene(
        r#"<shape type="cube" id="c"><transform name="to_world"><scale value="0.5 1 2"/><translate x="3"/></transform></shape>
<shape type="cube" id="mirrored"><transform name="to_world"><scale x="-1"/></transform></shape>
<shape type="sphere" id="s"><point name="center" x="1" y="2" z="3"/><float name="radius" value="0.5"/></shape>
<shape type="sphere" id="e"><transform name="to_world"><scale value="1 2 -3"/><translate value="0, 0, 5"/></transform></shape>
<shape type="disk" id="d"><transform name="to_world"><translate z="7"/></transform></shape>"#,
    ))
    .unwrap();
    let cube = object(&d, "c");
    assert_eq!(cube.faces.len(), 6);
    assert!(cube.faces.iter().all(|f| f.vertices.len() == 4));
    assert_closed_outward(&d, cube, Vec3::new(3.0, 0.0, 0.0));
    assert_closed_outward(&d, object(&d, "mirrored"), Vec3::ZERO);
    let s = object(&d, "s");
    // 32 segments around, 16 rings: 2 caps of 32 triangles and 14 bands of 32 quads.
    assert_eq!(s.faces.len(), 32 * 16);
    assert_eq!(s.faces.iter().filter(|f| f.vertices.len() == 3).count(), 64);
    assert_closed_outward(&d, s, Vec3::new(1.0, 2.0, 3.0));
    for f in &s.faces {
        for p in points(&d, f) {
            assert!(((p - Vec3::new(1.0, 2.0, 3.0)).length() - 0.5).abs() < 1e-12);
        }
        let p = points(&d, f);
        assert!(polygon::planarity_error(&p) < 1e-12, "quads are planar");
    }
    assert_closed_outward(&d, object(&d, "e"), Vec3::new(0.0, 0.0, 5.0));
    let disk = object(&d, "d");
    assert_eq!(disk.faces.len(), 32);
    assert!(disk.faces.iter().all(|f| near(normal(&d, f), Vec3::Z)));
    assert!(
        radiosity::scene::Scene::build(&d).is_err(),
        "no emitter: the builder says so"
    );

    // Tessellation options.
    let options = MitsubaOptions {
        sphere_segments: 8,
        disk_segments: 5,
        ..MitsubaOptions::default()
    };
    let d = parse_opts(
        &scene("<shape type=\"sphere\"/><shape type=\"disk\"/>"),
        &[],
        &options,
    )
    .unwrap();
    assert_eq!(object(&d, "sphere_0").faces.len(), 8 * 4);
    assert_closed_outward(&d, object(&d, "sphere_0"), Vec3::ZERO);
    assert_eq!(object(&d, "disk_0").faces.len(), 5);
}

#[test]
fn transforms_compose_in_document_order() {
    let corner = |t: &str| {
        let d = parse(&scene(&format!(
            "<shape type=\"rectangle\"><transform name=\"to_world\">{t}</transform></shape>"
        )))
        .unwrap();
        // Local corner (1, 1, 0) is vertex 2.
        d.positions[2]
    };
    assert!(near(
        corner("<scale value=\"2\"/><translate x=\"1\"/>"),
        Vec3::new(3.0, 2.0, 0.0)
    ));
    assert!(near(
        corner("<translate x=\"1\"/><scale value=\"2\"/>"),
        Vec3::new(4.0, 2.0, 0.0)
    ));
    assert!(near(
        corner("<rotate z=\"1\" angle=\"90\"/>"),
        Vec3::new(-1.0, 1.0, 0.0)
    ));
    assert!(near(
        corner("<rotate value=\"0 0 2\" angle=\"180\"/>"),
        Vec3::new(-1.0, -1.0, 0.0)
    ));
    assert!(near(
        corner("<matrix value=\"1 0 0 5  0 2 0 0  0 0 1 -1  0 0 0 1\"/>"),
        Vec3::new(6.0, 2.0, -1.0)
    ));
    assert!(near(
        corner("<scale x=\"3\"/><translate value=\"1, 2, 3\"/>"),
        Vec3::new(4.0, 3.0, 3.0)
    ));
    // lookat: the local +z axis points at the target.
    let d = parse(&scene(
        "<shape type=\"rectangle\"><transform name=\"to_world\"><lookat origin=\"1 1 1\" target=\"1 5 1\" up=\"0 0 1\"/></transform></shape>",
    ))
    .unwrap();
    assert!(near(normal(&d, &d.objects[0].faces[0]), Vec3::Y));
    assert!(near(
        centroid(&points(&d, &d.objects[0].faces[0])),
        Vec3::ONE
    ));
}

#[test]
fn flip_normals_and_mirrors() {
    let d = parse(&scene(
        r#"<shape type="rectangle" id="flipped"><boolean name="flip_normals" value="true"/></shape>
<shape type="rectangle" id="mirrored"><transform name="to_world"><scale z="-1" x="-1" y="-1"/></transform></shape>"#,
    ))
    .unwrap();
    assert!(near(normal(&d, &object(&d, "flipped").faces[0]), -Vec3::Z));
    // Mitsuba transforms the normal: a point reflection turns +z into -z.
    assert!(near(normal(&d, &object(&d, "mirrored").faces[0]), -Vec3::Z));
}

#[test]
fn defaults_and_substitution() {
    // The first <default> of a name wins; `$halfway` is not `$half` followed by "way".
    let d = parse(&scene(
        r#"<default name="r" value="0.25"/>
<default name="r" value="0.9"/>
<default name="half" value="0.5"/>
<default name="halfway" value="7"/>
<default name="s" value="rectangle"/>
<bsdf type="diffuse" id="m"><rgb name="reflectance" value="$r, $half, $r"/></bsdf>
<shape type="$s" id="a_$s"><transform name="to_world"><translate x="$half" y="$halfway"/></transform><ref id="m"/></shape>"#,
    ))
    .unwrap();
    let o = object(&d, "a_rectangle");
    assert_eq!(material(&d, o).reflectance, Rgb::new(0.25, 0.5, 0.25));
    assert!(near(
        d.positions[o.faces[0].vertices[2] as usize],
        Vec3::new(1.5, 8.0, 0.0)
    ));

    expect_error(
        &scene("<shape type=\"rectangle\">\n<float name=\"x\" value=\"$nope\"/></shape>"),
        &[],
        FILE,
        3,
        "$nope",
    );
}

#[test]
fn references_and_unknown_ids() {
    let d = parse(&scene(
        r#"<bsdf type="diffuse" id="grey"><spectrum name="reflectance" value="0.3"/></bsdf>
<texture type="checkerboard" id="check"><rgb name="color0" value="0.6"/><rgb name="color1" value="0.2 0.4 0"/></texture>
<bsdf type="diffuse" id="checked"><ref name="reflectance" id="check"/></bsdf>
<shape type="rectangle" id="a"><ref id="grey"/></shape>
<shape type="rectangle" id="b"><ref id="checked"/></shape>"#,
    ))
    .unwrap();
    assert_eq!(material(&d, object(&d, "a")).reflectance, Rgb::splat(0.3));
    let checked = material(&d, object(&d, "b")).reflectance;
    assert!(near(Vec3::from_array(checked.0), Vec3::new(0.4, 0.5, 0.3)));
    let w = warnings(&d, "checkerboard");
    assert_eq!(w.len(), 1, "{:?}", d.warnings);
    assert_eq!(w[0].location.as_ref().unwrap().line, 4);

    let xml = scene("<bsdf type=\"diffuse\" id=\"grey\"/>\n<shape type=\"rectangle\">\n\n  <ref id=\"gray\"/>\n</shape>");
    let err = expect_error(&xml, &[], FILE, 5, "\"gray\"");
    assert!(err.message.contains("unknown id"), "{err}");
    // An id is defined only after its element: no forward references.
    expect_error(
        &scene("<shape type=\"rectangle\"><ref id=\"later\"/></shape>\n<bsdf type=\"diffuse\" id=\"later\"/>"),
        &[],
        FILE,
        2,
        "later",
    );
    expect_error(
        &scene("<bsdf type=\"diffuse\" id=\"x\"/>\n<bsdf type=\"diffuse\" id=\"x\"/>"),
        &[],
        FILE,
        3,
        "already used at scene.xml:2",
    );
}

#[test]
fn includes_are_read_through_the_callback() {
    let inc = b"<scene version=\"3.0.0\">\n  <bsdf type=\"diffuse\" id=\"shared\"><rgb name=\"reflectance\" value=\"0.1 0.2 0.3\"/></bsdf>\n  <shape type=\"obj\"><string name=\"filename\" value=\"quad.obj\"/></shape>\n</scene>\n";
    let obj = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
    let xml = scene("<include filename=\"./parts/../parts/inc.xml\"/>\n<shape type=\"cube\"><ref id=\"shared\"/></shape>");
    // quad.obj is looked up next to inc.xml first, then in the scene folder.
    for quad in ["parts/quad.obj", "quad.obj"] {
        let d = parse_with(&xml, &[("parts/inc.xml", inc), (quad, obj)]).unwrap();
        assert_eq!(d.objects.len(), 2);
        assert_eq!(
            material(&d, object(&d, "cube_0")).reflectance,
            Rgb::new(0.1, 0.2, 0.3)
        );
        assert_eq!(
            object(&d, "obj_0").faces[0].source,
            SourceLoc {
                file: quad.into(),
                line: 5
            }
        );
    }
    // Errors inside an included file name that file and line.
    let bad = b"<scene version=\"3.0.0\">\n\n  <shape type=\"rectangle\"><ref id=\"none\"/></shape>\n</scene>";
    expect_error(&xml, &[("parts/inc.xml", bad)], "parts/inc.xml", 3, "none");
    // A missing include is an error at the include line.
    expect_error(&xml, &[], FILE, 2, "cannot read included file");
    // Messages name included files relative to the scene file's folder.
    let files: HashMap<&str, &[u8]> = [("parts/inc.xml", bad.as_slice())].into();
    let mut read = |p: &str| {
        files
            .get(p)
            .map(|b| b.to_vec())
            .ok_or_else(|| "missing".to_string())
    };
    let err = parse_mitsuba(
        xml.as_bytes(),
        "scenes/main.xml",
        &MitsubaOptions::default(),
        &mut read,
    )
    .unwrap_err();
    assert_eq!(err.location.unwrap().file, "scenes/parts/inc.xml");
}

#[test]
fn include_recursion_is_an_error_naming_the_chain() {
    let a = b"<scene version=\"3.0.0\">\n  <include filename=\"b.xml\"/>\n</scene>";
    let b = b"<scene version=\"3.0.0\">\n\n  <include filename=\"a.xml\"/>\n</scene>";
    let xml = scene("<include filename=\"a.xml\"/>");
    let err = expect_error(
        &xml,
        &[("a.xml", a), ("b.xml", b)],
        "b.xml",
        3,
        "include recursion",
    );
    assert!(
        err.message
            .contains("scene.xml includes a.xml includes b.xml includes a.xml"),
        "{err}"
    );
    // Including the scene itself.
    expect_error(
        &scene("<include filename=\"scene.xml\"/>"),
        &[],
        FILE,
        2,
        "recursion",
    );
    // The same file twice (not recursive) is fine.
    let leaf = b"<scene version=\"3.0.0\"><shape type=\"rectangle\"/></scene>";
    let d = parse_with(
        &scene("<include filename=\"l.xml\"/><include filename=\"l.xml\"/>"),
        &[("l.xml", leaf)],
    )
    .unwrap();
    assert_eq!(d.objects.len(), 2);
}

#[test]
fn includes_nest_at_most_16_deep() {
    let chain: Vec<(String, Vec<u8>)> = (0..20)
        .map(|i| {
            let body = format!(
                "<scene version=\"3.0.0\">\n<include filename=\"i{}.xml\"/>\n</scene>",
                i + 1
            );
            (format!("i{i}.xml"), body.into_bytes())
        })
        .collect();
    let files: Vec<(&str, &[u8])> = chain
        .iter()
        .map(|(n, b)| (n.as_str(), b.as_slice()))
        .collect();
    let err = expect_error(
        &scene("<include filename=\"i0.xml\"/>"),
        &files,
        "i15.xml",
        2,
        "more than 16 deep",
    );
    assert!(err.message.contains("includes"), "{err}");
}

#[test]
fn paths_outside_the_scene_folder_need_the_option() {
    let leaf: &[u8] = b"<scene version=\"3.0.0\"><shape type=\"rectangle\"/></scene>";
    for (path, needle) in [
        ("../up.xml", "'..'"),
        ("/abs/up.xml", "absolute"),
        ("C:\\x.xml", "absolute"),
        ("a/../../up.xml", "'..'"),
    ] {
        let xml = scene(&format!("<include filename=\"{path}\"/>"));
        let err = expect_error(&xml, &[], FILE, 2, needle);
        assert!(err.message.contains("--allow-outside-paths"), "{err}");
        let allowed = MitsubaOptions {
            allow_outside_paths: true,
            ..MitsubaOptions::default()
        };
        // Allowed, the path is still normalised.
        let want = match path {
            "a/../../up.xml" => "../up.xml",
            "C:\\x.xml" => "C:/x.xml",
            _ => path,
        };
        let d = parse_opts(&xml, &[(want, leaf)], &allowed).unwrap();
        assert_eq!(d.objects.len(), 1, "{path}");
    }
}

/// A scene in a subfolder of the root (listed by a `.toml` scene) resolves its paths
/// from its own folder but may reach anywhere inside the root, and no further; its
/// messages name files as the user sees them.
#[test]
fn a_scene_in_a_subfolder_of_the_root_may_reach_the_whole_root() {
    let inc: &[u8] = b"<scene version=\"3.0.0\">\n<shape type=\"obj\"><string name=\"filename\" value=\"quad.obj\"/></shape>\n</scene>";
    let quad: &[u8] = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
    let files: HashMap<&str, &[u8]> = [("shared/inc.xml", inc), ("rooms/quad.obj", quad)].into();
    let mut asked = Vec::new();
    let mut read = |p: &str| {
        asked.push(p.to_owned());
        files
            .get(p)
            .map(|b| b.to_vec())
            .ok_or_else(|| format!("no file {p:?}"))
    };
    let options = MitsubaOptions {
        dir: "rooms".into(),
        ..MitsubaOptions::default()
    };
    let xml = scene("<include filename=\"../shared/inc.xml\"/>");
    let d = parse_mitsuba(xml.as_bytes(), "top/rooms/scene.xml", &options, &mut read).unwrap();
    // quad.obj: next to inc.xml first, then in the scene file's folder.
    assert_eq!(
        asked,
        ["shared/inc.xml", "shared/quad.obj", "rooms/quad.obj"]
    );
    assert_eq!(
        object(&d, "obj_0").faces[0].source.file,
        "top/rooms/quad.obj"
    );
    // Above the root is outside, even though it is inside the scene file's parent.
    let xml = scene("<include filename=\"../../up.xml\"/>");
    let err = parse_mitsuba(xml.as_bytes(), "top/rooms/scene.xml", &options, &mut |_| {
        Err("unread".into())
    })
    .unwrap_err();
    assert!(err.message.contains("outside the scene's folder"), "{err}");
}

#[test]
fn unsupported_bsdfs_warn_and_substitute() {
    let d = parse(&scene(
        r#"<shape type="rectangle" id="metal"><bsdf type="roughconductor"><string name="material" value="Au"/></bsdf></shape>
<shape type="rectangle" id="plastic"><bsdf type="plastic"><rgb name="diffuse_reflectance" value="0.1, 0.2, 0.3"/></bsdf></shape>
<shape type="rectangle" id="glass"><bsdf type="twosided"><bsdf type="dielectric"/></bsdf></shape>
<shape type="rectangle" id="blend"><bsdf type="blendbsdf"><float name="weight" value="0.25"/>
  <bsdf type="diffuse"><float name="reflectance" value="0.8"/></bsdf><bsdf type="diffuse"><float name="reflectance" value="0.4"/></bsdf></bsdf></shape>
<shape type="rectangle" id="principled"><bsdf type="principled"><rgb name="base_color" value="0.8"/><float name="metallic" value="0.5"/></bsdf></shape>
<shape type="rectangle" id="textured"><bsdf type="diffuse"><texture type="bitmap" name="reflectance"><string name="filename" value="wood.png"/></texture></bsdf></shape>"#,
    ))
    .unwrap();
    let w = warnings(&d, "roughconductor");
    assert_eq!(w.len(), 1, "{:?}", d.warnings);
    assert!(w[0].message.contains("ideal mirror"), "{}", w[0]);
    assert_eq!(w[0].location.as_ref().unwrap().line, 2);
    let metal = material(&d, object(&d, "metal"));
    assert_eq!(metal.reflectance, Rgb::ZERO);
    assert_eq!(
        metal.specular,
        Specular::Mirror {
            reflectance: Rgb::ONE
        }
    );
    assert!(
        warnings(&d, "\"material\"").is_empty(),
        "the plugin warning covers its parameters"
    );

    let w = warnings(&d, "plastic");
    assert_eq!(w.len(), 1, "{:?}", d.warnings);
    assert!(w[0].message.contains("diffuse_reflectance"), "{}", w[0]);
    assert_eq!(
        material(&d, object(&d, "plastic")).reflectance,
        Rgb::new(0.1, 0.2, 0.3)
    );

    assert_eq!(warnings(&d, "dielectric").len(), 1);
    let glass = material(&d, object(&d, "glass"));
    assert!(glass.two_sided);
    assert_eq!(glass.reflectance, Rgb::ZERO);
    let Specular::Dielectric { ior } = glass.specular else {
        panic!("{:?}", glass.specular)
    };
    assert!((ior - 1.5046 / 1.000277).abs() < 1e-12, "{ior}");

    assert_eq!(warnings(&d, "blendbsdf").len(), 1);
    assert!((material(&d, object(&d, "blend")).reflectance.0[0] - 0.7).abs() < 1e-12);
    assert_eq!(warnings(&d, "principled").len(), 1);
    assert!((material(&d, object(&d, "principled")).reflectance.0[1] - 0.4).abs() < 1e-12);

    let w = warnings(&d, "wood.png");
    assert_eq!(w.len(), 1, "{:?}", d.warnings);
    assert!(w[0].message.contains("0.5 grey"), "{}", w[0]);
    assert_eq!(
        material(&d, object(&d, "textured")).reflectance,
        Rgb::splat(0.5)
    );
}

#[test]
fn bitmap_textures_are_averaged() {
    let img = ::image::RgbImage::from_fn(2, 2, |x, _| {
        if x == 0 {
            ::image::Rgb([255, 0, 128])
        } else {
            ::image::Rgb([255, 255, 0])
        }
    });
    let mut png = Vec::new();
    img.write_to(
        &mut std::io::Cursor::new(&mut png),
        ::image::ImageFormat::Png,
    )
    .unwrap();
    let xml = scene(
        r#"<texture type="bitmap" id="t"><string name="filename" value="tex/a.png"/></texture>
<shape type="rectangle"><bsdf type="diffuse"><ref name="reflectance" id="t"/></bsdf></shape>
<texture type="bitmap" id="raw"><string name="filename" value="tex/a.png"/><boolean name="raw" value="true"/></texture>
<shape type="rectangle"><bsdf type="diffuse"><ref name="reflectance" id="raw"/></bsdf></shape>"#,
    );
    let d = parse_with(&xml, &[("tex/a.png", &png)]).unwrap();
    let r = material(&d, &d.objects[0]).reflectance.0;
    assert!(
        (r[0] - 1.0).abs() < 1e-6 && (r[1] - 0.5).abs() < 1e-6,
        "{r:?}"
    );
    assert!(
        (r[2] - 0.5 * crate::texture::srgb_to_linear(128.0 / 255.0)).abs() < 1e-6,
        "{r:?}"
    );
    let r = material(&d, &d.objects[1]).reflectance.0;
    assert!((r[2] - 0.5 * 128.0 / 255.0).abs() < 1e-6, "{r:?}");
    assert_eq!(warnings(&d, "average colour").len(), 2, "{:?}", d.warnings);
}

#[test]
fn other_emitters_and_sensors_warn() {
    let d = parse(&scene(
        r#"<emitter type="point"><point name="position" value="0 1 0"/></emitter>
<emitter type="envmap"><string name="filename" value="sky.exr"/></emitter>
<emitter type="area"/>
<sensor type="orthographic"/>
<medium type="homogeneous"/>
<shape type="rectangle"><emitter type="spot"/><float name="unknown_thing" value="1"/></shape>
<frobnicate/>"#,
    ))
    .unwrap();
    let w = warnings(&d, "\"point\"");
    assert_eq!(w.len(), 1, "{:?}", d.warnings);
    assert!(
        w[0].message.contains("not supported by radiosity") && w[0].message.contains("dropped")
    );
    assert_eq!(w[0].location.as_ref().unwrap().line, 2);
    assert_eq!(warnings(&d, "\"envmap\"").len(), 1);
    assert_eq!(warnings(&d, "outside a <shape>").len(), 1);
    assert_eq!(warnings(&d, "\"orthographic\"").len(), 1);
    assert_eq!(warnings(&d, "participating media").len(), 1);
    assert_eq!(warnings(&d, "\"spot\"").len(), 1);
    assert_eq!(warnings(&d, "\"unknown_thing\"").len(), 1);
    assert_eq!(warnings(&d, "<frobnicate>").len(), 1);
    assert!(d.cameras.is_empty());
    assert!(d.warnings.iter().all(|w| w.location.is_some()));
}

fn ply_binary(big: bool) -> Vec<u8> {
    let order = if big { "big" } else { "little" };
    let mut b = format!(
        "ply\nformat binary_{order}_endian 1.0\ncomment made in a test\nelement vertex 4\n\
         property float x\nproperty float y\nproperty double z\nproperty uchar red\n\
         element face 1\nproperty uchar flags\nproperty list uchar int vertex_indices\nend_header\n"
    )
    .into_bytes();
    let f32b = |v: f32| {
        if big {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        }
    };
    let f64b = |v: f64| {
        if big {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        }
    };
    for (x, y) in [(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (0.0, 1.0)] {
        b.extend(f32b(x));
        b.extend(f32b(y));
        b.extend(f64b(0.5));
        b.push(200);
    }
    b.push(7);
    b.push(4);
    for i in [0i32, 1, 2, 3] {
        b.extend(if big {
            i.to_be_bytes()
        } else {
            i.to_le_bytes()
        });
    }
    b
}

const PLY_ASCII: &str =
    "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
property float z\nelement face 2\nproperty list uchar uint vertex_indices\nend_header\n\
0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n";

#[test]
fn ply_shapes_load() {
    let xml = scene(
        r#"<shape type="ply" id="a"><string name="filename" value="a.ply"/><transform name="to_world"><translate z="1"/></transform></shape>
<shape type="ply" id="le"><string name="filename" value="le.ply"/></shape>
<shape type="ply" id="be"><string name="filename" value="be.ply"/><boolean name="face_normals" value="true"/></shape>"#,
    );
    let le = ply_binary(false);
    let be = ply_binary(true);
    let d = parse_with(
        &xml,
        &[
            ("a.ply", PLY_ASCII.as_bytes()),
            ("le.ply", &le),
            ("be.ply", &be),
        ],
    )
    .unwrap();
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
    let a = object(&d, "a");
    assert_eq!(a.faces.len(), 2);
    assert_eq!(
        a.faces[1].source,
        SourceLoc {
            file: "a.ply".into(),
            line: 15
        }
    );
    same_points(
        &points(&d, &a.faces[1]),
        &[
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(1.0, 1.0, 1.0),
            Vec3::new(0.0, 1.0, 1.0),
        ],
    );
    for name in ["le", "be"] {
        let o = object(&d, name);
        assert_eq!(o.faces.len(), 1);
        let p = points(&d, &o.faces[0]);
        assert_eq!(
            p,
            vec![
                Vec3::new(0.0, 0.0, 0.5),
                Vec3::new(2.0, 0.0, 0.5),
                Vec3::new(2.0, 1.0, 0.5),
                Vec3::new(0.0, 1.0, 0.5)
            ]
        );
        assert_eq!(material(&d, o).name, "default");
    }
    // Bad PLY files: errors at their line.
    let bad = PLY_ASCII.replace("3 0 2 3", "3 0 2 9");
    expect_error(
        &scene("<shape type=\"ply\"><string name=\"filename\" value=\"a.ply\"/></shape>"),
        &[("a.ply", bad.as_bytes())],
        "a.ply",
        15,
        "vertex 9",
    );
    let bad = PLY_ASCII.replace("1 1 0", "1 x 0");
    expect_error(
        &scene("<shape type=\"ply\"><string name=\"filename\" value=\"a.ply\"/></shape>"),
        &[("a.ply", bad.as_bytes())],
        "a.ply",
        12,
        "\"x\"",
    );
    let mut short = ply_binary(false);
    short.truncate(short.len() - 3);
    expect_error(
        &scene("<shape type=\"ply\"><string name=\"filename\" value=\"a.ply\"/></shape>"),
        &[("a.ply", &short)],
        "a.ply",
        12,
        "past the end of the data",
    );
    let huge = PLY_ASCII.replace("vertex 4", "vertex 99999999999");
    expect_error(
        &scene("<shape type=\"ply\"><string name=\"filename\" value=\"a.ply\"/></shape>"),
        &[("a.ply", huge.as_bytes())],
        "a.ply",
        3,
        "more than the file holds",
    );
}

#[test]
fn obj_shapes_keep_or_replace_materials() {
    let obj = b"mtllib quad.mtl\nusemtl lamp\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nusemtl wall\nf 1 3 4\n";
    let mtl = b"newmtl lamp\nKd 0.1 0.1 0.1\nKe 5 5 5\nnewmtl wall\nKd 0.6 0.6 0.6\n";
    let xml = scene(
        r#"<shape type="obj" id="own"><string name="filename" value="m/quad.obj"/></shape>
<shape type="obj" id="replaced"><string name="filename" value="m/quad.obj"/>
  <transform name="to_world"><translate x="5"/></transform>
  <bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.3, 0.4"/></bsdf>
</shape>
<shape type="obj" id="glowing"><string name="filename" value="m/quad.obj"/><emitter type="area"><rgb name="radiance" value="2"/></emitter></shape>"#,
    );
    let d = parse_with(&xml, &[("m/quad.obj", obj), ("m/quad.mtl", mtl)]).unwrap();
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
    let own = object(&d, "own");
    assert_eq!(own.faces.len(), 2);
    let m0 = &d.materials[own.faces[0].material as usize];
    let m1 = &d.materials[own.faces[1].material as usize];
    assert_eq!((m0.name.as_str(), m0.emission), ("lamp", Rgb::splat(5.0)));
    assert_eq!(
        (m1.name.as_str(), m1.reflectance),
        ("wall", Rgb::splat(0.6))
    );
    assert_eq!(
        own.faces[0].source,
        SourceLoc {
            file: "m/quad.obj".into(),
            line: 7
        }
    );
    let replaced = object(&d, "replaced");
    assert!(replaced
        .faces
        .iter()
        .all(|f| f.material == replaced.faces[0].material));
    assert_eq!(material(&d, replaced).reflectance, Rgb::new(0.2, 0.3, 0.4));
    assert!(points(&d, &replaced.faces[0]).iter().all(|p| p.x >= 5.0));
    let glowing = object(&d, "glowing");
    assert!(glowing
        .faces
        .iter()
        .all(|f| d.materials[f.material as usize].emission == Rgb::splat(2.0)));
    // OBJ errors keep their own file and line.
    expect_error(
        &xml,
        &[("m/quad.obj", b"v 0 0 0\nf 1 2 3\n"), ("m/quad.mtl", mtl)],
        "m/quad.obj",
        2,
        "",
    );
    expect_error(&xml, &[], FILE, 2, "cannot read \"m/quad.obj\"");
}

#[test]
fn shapegroups_and_instances() {
    let d = parse(&scene(
        r#"<shape type="shapegroup" id="g">
  <shape type="rectangle" id="r"><bsdf type="diffuse"><float name="reflectance" value="0.3"/></bsdf></shape>
  <shape type="cube"><transform name="to_world"><scale value="0.1"/></transform></shape>
</shape>
<shape type="instance" id="i1"><ref id="g"/><transform name="to_world"><translate x="10"/></transform></shape>
<shape type="instance"><ref id="g"/><transform name="to_world"><scale z="-1"/><translate y="-10"/></transform></shape>"#,
    ))
    .unwrap();
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
    let names: Vec<&str> = d.objects.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(
        names,
        ["i1/r", "i1/cube_0", "instance_1/r", "instance_1/cube_0"]
    );
    assert!(points(&d, &object(&d, "i1/r").faces[0])
        .iter()
        .all(|p| p.x >= 9.0));
    assert_eq!(
        material(&d, object(&d, "i1/r")).reflectance,
        Rgb::splat(0.3)
    );
    assert_closed_outward(
        &d,
        object(&d, "instance_1/cube_0"),
        Vec3::new(0.0, -10.0, 0.0),
    );
    assert!(near(
        normal(&d, &object(&d, "instance_1/r").faces[0]),
        -Vec3::Z
    ));
    expect_error(
        &scene("<shape type=\"instance\"/>"),
        &[],
        FILE,
        2,
        "shapegroup",
    );
}

#[test]
fn malformed_input_and_wrong_types_are_errors_at_their_line() {
    expect_error(
        "<scene version=\"3.0.0\">\n<shape type=\"rectangle\">\n</scene>\n",
        &[],
        FILE,
        3,
        "malformed XML",
    );
    expect_error(
        "<scene version=\"3.0.0\">\n<shape type=\"rectangle\">\n",
        &[],
        FILE,
        2,
        "not closed",
    );
    expect_error(
        "<scene version=\"3.0.0\">\n<shape type=\"rectangle\" a=\"1\" a=\"2\"/></scene>",
        &[],
        FILE,
        2,
        "attribute",
    );
    expect_error(
        "<scene version=\"3.0.0\">\n<float x=\"&bogus;\"/></scene>",
        &[],
        FILE,
        2,
        "malformed XML",
    );
    expect_error(
        "<scene version=\"3.0.0\"/>\n<scene version=\"3.0.0\"/>",
        &[],
        FILE,
        2,
        "second root",
    );
    expect_error("<sceen version=\"3.0.0\"/>", &[], FILE, 1, "<scene>");
    expect_error("", &[], FILE, 1, "no root");
    let mut bytes = b"<scene version=\"3.0.0\">\n<!-- \xff -->\n</scene>".to_vec();
    let err = parse_mitsuba(&bytes, FILE, &MitsubaOptions::default(), &mut |_| {
        Err(String::new())
    })
    .unwrap_err();
    assert_eq!(err.location.unwrap().line, 2);
    bytes.clear();
    let sensor = |body: &str| scene(&format!("<sensor type=\"perspective\">\n{body}\n</sensor>"));
    expect_error(
        &sensor("<float name=\"fov\" value=\"wide\"/>"),
        &[],
        FILE,
        3,
        "finite numbers",
    );
    expect_error(
        &sensor("<string name=\"fov\" value=\"40\"/>"),
        &[],
        FILE,
        3,
        "must be a <float>",
    );
    expect_error(
        &sensor("<float name=\"fov\" value=\"40\"/><string name=\"fov_axis\" value=\"z\"/>"),
        &[],
        FILE,
        2,
        "fov_axis",
    );
    expect_error(
        &sensor("<float name=\"fov\" value=\"190\"/>"),
        &[],
        FILE,
        2,
        "fov",
    );
    expect_error(
        &sensor("<float name=\"fov\" value=\"40\"/>\n<float name=\"fov\" value=\"41\"/>"),
        &[],
        FILE,
        4,
        "twice",
    );
    expect_error(
        &scene("<shape type=\"rectangle\">\n<rgb name=\"x\" value=\"1 2\"/></shape>"),
        &[],
        FILE,
        3,
        "1 or 3 numbers",
    );
    expect_error(
        &scene(
            "<shape type=\"rectangle\">\n<boolean name=\"flip_normals\" value=\"yes\"/></shape>",
        ),
        &[],
        FILE,
        3,
        "true or false",
    );
    expect_error(
        &scene("<shape type=\"rectangle\">\n<integer name=\"flip_normals\" value=\"1\"/></shape>"),
        &[],
        FILE,
        3,
        "<boolean>",
    );
    expect_error(&scene("<shape type=\"rectangle\"><transform name=\"to_world\">\n<translate x=\"1 2\"/></transform></shape>"), &[], FILE, 3, "one number");
    expect_error(
        &scene(
            "<shape type=\"rectangle\"><transform name=\"to_world\">\n<shear/></transform></shape>",
        ),
        &[],
        FILE,
        3,
        "<shear>",
    );
    expect_error(&scene("<shape type=\"rectangle\"><transform name=\"to_world\">\n<lookat origin=\"0 0 0\" target=\"0 1 0\" up=\"0 2 0\"/></transform></shape>"), &[], FILE, 3, "parallel");
    expect_error(
        &scene("<shape type=\"sphere\"><float name=\"radius\" value=\"-1\"/></shape>"),
        &[],
        FILE,
        2,
        "radius",
    );
    expect_error(&scene("<shape>\n</shape>"), &[], FILE, 2, "'type'");
}

#[test]
fn old_versions_use_camel_case_names() {
    let d = parse(
        "<scene version=\"0.5.0\">\n<shape type=\"rectangle\"><transform name=\"toWorld\"><translate x=\"2\"/></transform>\
         <boolean name=\"flipNormals\" value=\"true\"/><bsdf type=\"diffuse\"><srgb name=\"reflectance\" value=\"#ff0000\"/></bsdf></shape></scene>",
    )
    .unwrap();
    assert_eq!(warnings(&d, "predates Mitsuba 2").len(), 1);
    assert!(d.positions.iter().all(|p| p.x >= 1.0));
    assert!(near(normal(&d, &d.objects[0].faces[0]), -Vec3::Z));
    assert_eq!(d.materials[0].reflectance, Rgb::new(1.0, 0.0, 0.0));
}

// --- fuzzing ---

const FUZZ_SCENE: &str = r#"<?xml version="1.0"?>
<!-- fuzz base -->
<scene version="3.0.0">
<default name="w" value="0.7"/>
<include filename="inc.xml"/>
<bsdf type="twosided" id="white">
    <bsdf type="diffuse"><rgb name="reflectance" value="$w, $w, 0.6"/></bsdf>
</bsdf>
<bsdf type="plastic" id="shiny"><rgb name="diffuse_reflectance" value="0.2 0.3 0.4"/></bsdf>
<texture type="checkerboard" id="check"/>
<sensor type="perspective">
    <float name="fov" value="45"/>
    <string name="fov_axis" value="smaller"/>
    <transform name="to_world"><lookat origin="0, 1, 4" target="0, 1, 0" up="0, 1, 0"/></transform>
    <film type="hdrfilm"><integer name="width" value="640"/><integer name="height" value="480"/></film>
</sensor>
<shape type="rectangle" id="floor">
    <transform name="to_world"><rotate x="1" angle="-90"/><scale value="2"/></transform>
    <ref id="white"/>
</shape>
<shape type="cube">
    <transform name="to_world"><scale x="0.3" y="0.5" z="0.3"/><translate value="0.5 0.5 0"/></transform>
    <bsdf type="diffuse"><ref name="reflectance" id="check"/></bsdf>
</shape>
<shape type="sphere"><point name="center" x="-0.5" y="0.3" z="0"/><float name="radius" value="0.3"/><ref id="metal"/></shape>
<shape type="disk"><transform name="to_world"><translate y="1.99"/></transform>
    <emitter type="area"><spectrum name="radiance" value="400:10, 700:8"/></emitter></shape>
<shape type="ply"><string name="filename" value="mesh.ply"/><boolean name="flip_normals" value="true"/></shape>
<shape type="obj"><string name="filename" value="mesh.obj"/><ref id="shiny"/></shape>
<shape type="shapegroup" id="group"><shape type="rectangle"/></shape>
<shape type="instance"><ref id="group"/><transform name="to_world"><matrix value="1 0 0 0 0 1 0 0 0 0 1 -1 0 0 0 1"/></transform></shape>
<emitter type="point"/>
<integrator type="path"/>
</scene>
"#;
const FUZZ_INCLUDE: &str = "<scene version=\"3.0.0\">\n  <bsdf type=\"roughconductor\" id=\"metal\"/>\n  <default name=\"w\" value=\"0.1\"/>\n</scene>\n";
const FUZZ_OBJ: &str = "mtllib mesh.mtl\nusemtl a\nv 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n";
const FUZZ_MTL: &str = "newmtl a\nKd 0.5 0.5 0.5\n";
const TOKENS: &[&str] = &[
    "<",
    ">",
    "/>",
    "</shape>",
    "\"",
    "=",
    "$w",
    "$",
    "&amp;",
    "&",
    "<shape type=\"cube\">",
    "<ref id=\"white\"/>",
    "<include filename=\"inc.xml\"/>",
    "<include filename=\"scene.xml\"/>",
    "../",
    "/",
    "value=\"1e400\"",
    "-1",
    "0",
    "nan",
    "\n",
    " ",
    "id=\"floor\"",
    "<!--",
    "-->",
    "<![CDATA[",
    "]]>",
    "\u{e9}",
    "name=\"to_world\"",
    "type=\"instance\"",
];

fn mutate(rng: &mut radiosity::math::SplitMix64, base: &[u8]) -> Vec<u8> {
    let below = |rng: &mut radiosity::math::SplitMix64, n: usize| {
        (rng.next_u64() % n.max(1) as u64) as usize
    };
    let mut bytes = base.to_vec();
    for _ in 0..1 + below(rng, 4) {
        let at = below(rng, bytes.len() + 1);
        match below(rng, 6) {
            0 => {
                if let Some(b) = bytes.get_mut(at) {
                    *b = rng.next_u64() as u8;
                }
            }
            1 => bytes.truncate(at),
            2 | 3 => {
                let token = TOKENS[below(rng, TOKENS.len())].as_bytes();
                bytes.splice(at..at, token.iter().copied());
            }
            4 => {
                let end = (at + below(rng, 16)).min(bytes.len());
                bytes.drain(at..end);
            }
            _ => {
                let end = (at + below(rng, 64)).min(bytes.len());
                let copy = bytes[at..end].to_vec();
                let to = below(rng, bytes.len() + 1);
                bytes.splice(to..to, copy);
            }
        }
    }
    bytes
}

#[test]
fn mutated_input_never_panics_and_errors_have_locations() {
    let base: Vec<(&str, Vec<u8>)> = vec![
        ("inc.xml", FUZZ_INCLUDE.into()),
        ("mesh.ply", PLY_ASCII.into()),
        ("mesh.obj", FUZZ_OBJ.into()),
        ("mesh.mtl", FUZZ_MTL.into()),
    ];
    let d = parse_with(
        FUZZ_SCENE,
        &base
            .iter()
            .map(|(n, b)| (*n, b.as_slice()))
            .collect::<Vec<_>>(),
    )
    .unwrap();
    assert_eq!(d.objects.len(), 7);
    assert_eq!(d.cameras.len(), 1);
    assert!(radiosity::scene::Scene::build(&d).is_ok());

    let mut rng = radiosity::math::SplitMix64(0x0005_EED5);
    let (mut oks, mut errs) = (0, 0);
    for _ in 0..4000 {
        let mut files: HashMap<String, Vec<u8>> = base
            .iter()
            .map(|(n, b)| (n.to_string(), b.clone()))
            .collect();
        let scene_bytes = if rng.next_u64().is_multiple_of(8) {
            FUZZ_SCENE.as_bytes().to_vec()
        } else {
            mutate(&mut rng, FUZZ_SCENE.as_bytes())
        };
        for (name, bytes) in &base {
            if rng.next_u64().is_multiple_of(6) {
                files.insert(name.to_string(), mutate(&mut rng, bytes));
            }
        }
        files.insert(FILE.to_string(), scene_bytes.clone());
        let mut read = |p: &str| files.get(p).cloned().ok_or_else(|| format!("no file {p}"));
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            parse_mitsuba(&scene_bytes, FILE, &MitsubaOptions::default(), &mut read)
        }));
        let Ok(result) = result else {
            panic!(
                "parse_mitsuba panicked on {:?} with files {files:?}",
                String::from_utf8_lossy(&scene_bytes)
            );
        };
        let lines_in = |file: &str| {
            let bytes = files
                .get(file)
                .unwrap_or_else(|| panic!("unexpected file {file:?}"));
            bytes.iter().filter(|&&b| b == b'\n').count() as u32 + 1
        };
        match result {
            Ok(d) => {
                oks += 1;
                assert!(d.positions.iter().all(|p| p.is_finite()));
                for o in &d.objects {
                    for f in &o.faces {
                        assert!(f.vertices.len() >= 3);
                        assert!(f.vertices.iter().all(|&v| (v as usize) < d.positions.len()));
                        assert!((f.material as usize) < d.materials.len());
                    }
                }
                for c in &d.cameras {
                    assert!(c.fov_degrees > 0.0 && c.fov_degrees < 180.0, "{c:?}");
                }
                for w in &d.warnings {
                    let l = w.location.as_ref().expect("warnings have locations");
                    assert!(l.line >= 1 && l.line <= lines_in(&l.file), "{w}");
                }
            }
            Err(err) => {
                errs += 1;
                assert_eq!(err.kind, ErrorKind::Parse, "{err}");
                let l = err.location.as_ref().expect("errors have locations");
                assert!(l.line >= 1 && l.line <= lines_in(&l.file), "{err}");
                assert!(!err.message.is_empty());
            }
        }
    }
    assert!(oks > 100 && errs > 100, "ok {oks}, errors {errs}");
}
