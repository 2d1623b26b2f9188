//! Tests of the OBJ and MTL reader.

use super::lines::loc;
use super::*;
use radiosity::scene::{FaceDesc, MaterialDesc, Specular, Warning};
use radiosity::{Error, ErrorKind, Rgb, Vec3};

const MTL: &str = "\
# test materials
newmtl grey
Kd 0.5 0.5 0.5
newmtl lamp
Kd 0.2
Ke 10 9 8
two_sided 1
";

/// A `read_mtl` that serves `files` by name and fails for anything else.
fn serve<'f>(files: &'f [(&'f str, &'f str)]) -> impl FnMut(&str) -> Result<Vec<u8>, String> + 'f {
    move |name| {
        files
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, text)| text.as_bytes().to_vec())
            .ok_or_else(|| format!("no such file: {name}"))
    }
}

fn parse_with(obj: &str, files: &[(&str, &str)]) -> Result<SceneDesc> {
    parse_obj(obj.as_bytes(), "test.obj", 1.0, &mut serve(files))
}

fn parse(obj: &str) -> Result<SceneDesc> {
    parse_with(obj, &[("test.mtl", MTL)])
}

fn vertices(desc: &SceneDesc) -> Vec<Vec<u32>> {
    desc.objects
        .iter()
        .flat_map(|o| o.faces.iter().map(|f| f.vertices.clone()))
        .collect()
}

/// Parses `obj`, expecting a parse error at `file:line` whose message contains `needle`.
fn expect_error(obj: &[u8], line: u32, needle: &str) -> Error {
    let err = parse_obj(obj, "test.obj", 1.0, &mut serve(&[("test.mtl", MTL)]))
        .expect_err("expected a parse error");
    assert_eq!(err.kind, ErrorKind::Parse, "{err}");
    assert_eq!(err.location, Some(loc("test.obj", line)), "{err}");
    assert!(
        err.message.contains(needle),
        "{err:?} should mention {needle:?}"
    );
    err
}

fn expect_mtl_error(mtl: &str, line: u32, needle: &str) -> Error {
    let mut materials = Vec::new();
    let mut warnings = Vec::new();
    let err = parse_mtl(mtl.as_bytes(), "m.mtl", &mut materials, &mut warnings)
        .expect_err("expected a parse error");
    assert_eq!(err.kind, ErrorKind::Parse, "{err}");
    assert_eq!(err.location, Some(loc("m.mtl", line)), "{err}");
    assert!(
        err.message.contains(needle),
        "{err:?} should mention {needle:?}"
    );
    err
}

fn warning_lines(desc: &SceneDesc, needle: &str) -> Vec<u32> {
    desc.warnings
        .iter()
        .filter(|w| w.message.contains(needle))
        .map(|w| w.location.as_ref().map_or(0, |l| l.line))
        .collect()
}

fn mtl(text: &str) -> (Vec<MaterialDesc>, Vec<Warning>) {
    let mut materials = Vec::new();
    let mut warnings = Vec::new();
    parse_mtl(text.as_bytes(), "m.mtl", &mut materials, &mut warnings).expect("valid MTL");
    (materials, warnings)
}

#[test]
fn small_obj_and_mtl() {
    let obj = "\
mtllib test.mtl
o floor
usemtl grey
v 0 0 0
v 1 0 0
v 1 0 1
v 0 0 1
f 1 2 3 4
o lamp
usemtl lamp
v 0 1 0
v 1 1 0
v 1 1 1
f 5 6 7
";
    let desc = parse(obj).unwrap();
    assert_eq!(desc.metres_per_unit, 1.0);
    assert_eq!(desc.positions.len(), 7);
    assert_eq!(desc.positions[2], Vec3::new(1.0, 0.0, 1.0));
    assert_eq!(desc.positions[6], Vec3::new(1.0, 1.0, 1.0));
    let names: Vec<_> = desc.objects.iter().map(|o| o.name.as_str()).collect();
    assert_eq!(names, ["floor", "lamp"]);
    assert_eq!(vertices(&desc), [vec![0, 1, 2, 3], vec![4, 5, 6]]);
    let floor = &desc.objects[0].faces[0];
    assert_eq!(floor.material, 0);
    assert_eq!(floor.source, loc("test.obj", 8));
    assert_eq!(desc.objects[1].faces[0].material, 1);
    assert_eq!(desc.materials.len(), 2);
    let grey = &desc.materials[0];
    assert_eq!(grey.name, "grey");
    assert_eq!(grey.reflectance, Rgb::splat(0.5));
    assert_eq!(grey.emission, Rgb::ZERO);
    assert!(!grey.two_sided);
    assert_eq!(grey.source, loc("test.mtl", 2));
    let lamp = &desc.materials[1];
    assert_eq!(lamp.reflectance, Rgb::splat(0.2));
    assert_eq!(lamp.emission, Rgb::new(10.0, 9.0, 8.0));
    assert!(lamp.two_sided);
    assert_eq!(lamp.source, loc("test.mtl", 4));
    assert!(desc.warnings.is_empty(), "{:?}", desc.warnings);
    assert!(desc.cameras.is_empty());
}

#[test]
fn metres_per_unit_is_stored() {
    let desc = parse_obj(b"v 0 0 0\n", "x.obj", 0.001, &mut serve(&[])).unwrap();
    assert_eq!(desc.metres_per_unit, 0.001);
    assert!(desc.objects.is_empty());
}

#[test]
fn negative_indices_are_relative() {
    let obj = "\
v 0 0 0
v 1 0 0
v 1 1 0
f -3 -2 -1
v 0 1 0
f 1 -3 -2 -1
f -1 -4 2
";
    let desc = parse(obj).unwrap();
    assert_eq!(
        vertices(&desc),
        [vec![0, 1, 2], vec![0, 1, 2, 3], vec![3, 0, 1]]
    );
}

#[test]
fn texture_and_normal_forms() {
    let obj = "\
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
vt 0 0
vt 1 0
vt 1 1
vn 0 0 1
s off
s 1
f 1/1 2/2 3/3
f 1//1 3//1 4//1
f 1/1/1 2/2/1 3/3/1 4/1/1
f -4/-3/-1 -3//-1 -2/1
";
    let desc = parse(obj).unwrap();
    assert_eq!(
        vertices(&desc),
        [
            vec![0, 1, 2],
            vec![0, 2, 3],
            vec![0, 1, 2, 3],
            vec![0, 1, 2]
        ]
    );
    // vt, vn and s are ignored silently; only the no-material warning is given.
    assert_eq!(desc.warnings.len(), 1, "{:?}", desc.warnings);
}

#[test]
fn polygons_are_not_triangulated() {
    let obj = "\
v 0 0 0
v 1 0 0
v 2 1 0
v 1 2 0
v 0 1 0
f 1 2 4 5
f 1 2 3 4 5
";
    let desc = parse(obj).unwrap();
    let faces = &desc.objects[0].faces;
    assert_eq!(faces.len(), 2);
    assert_eq!(faces[0].vertices, [0, 1, 3, 4]);
    assert_eq!(faces[1].vertices, [0, 1, 2, 3, 4]);
    assert_eq!(faces[1].source.line, 7);
}

#[test]
fn objects_groups_and_dropping_empty_ones() {
    let obj = "\
v 0 0 0
v 1 0 0
v 0 1 0
f 1 2 3
o empty
g  my group  
f 1 2 3
f 3 2 1
o
f 1 3 2
o trailing_empty
";
    let desc = parse_obj(obj.as_bytes(), "dir/scene.v2.obj", 1.0, &mut serve(&[])).unwrap();
    let summary: Vec<_> = desc
        .objects
        .iter()
        .map(|o| (o.name.as_str(), o.faces.len()))
        .collect();
    assert_eq!(summary, [("scene.v2", 1), ("my group", 2), ("", 1)]);
    // Without a usable file stem, the first object is called "default".
    let desc = parse_obj(
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        "",
        1.0,
        &mut serve(&[]),
    )
    .unwrap();
    assert_eq!(desc.objects[0].name, "default");
}

#[test]
fn default_material_only_when_used_with_one_warning() {
    let obj = "\
mtllib test.mtl
v 0 0 0
v 1 0 0
v 0 1 0
f 1 2 3
f 1 2 3
usemtl grey
f 1 2 3
";
    let desc = parse(obj).unwrap();
    assert_eq!(desc.materials.len(), 3);
    let default = &desc.materials[2];
    assert_eq!(default.name, "default");
    assert_eq!(default.reflectance, Rgb::splat(0.5));
    assert_eq!(default.emission, Rgb::ZERO);
    let mats: Vec<_> = desc.objects[0].faces.iter().map(|f| f.material).collect();
    assert_eq!(mats, [2, 2, 0]);
    assert_eq!(warning_lines(&desc, "no material"), [5]);
    assert_eq!(desc.warnings.len(), 1);

    // All faces named: no default material, no warning.
    let desc = parse("mtllib test.mtl\nusemtl lamp\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    assert_eq!(desc.materials.len(), 2);
    assert!(desc.warnings.is_empty());
}

/// With materials ignored (view factors, heat), faces before any `usemtl` still get the
/// default material but are not warned about; other warnings stay.
#[test]
fn ignored_materials_are_not_warned_about() {
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nl 1 2\n";
    let options = ObjOptions {
        materials_ignored: true,
        ..ObjOptions::default()
    };
    let desc = parse_obj_with(obj.as_bytes(), "test.obj", 1.0, &options, &mut serve(&[])).unwrap();
    assert_eq!(desc.materials.len(), 1);
    assert_eq!(desc.materials[0].name, DEFAULT_MATERIAL_NAME);
    assert!(
        warning_lines(&desc, "no material").is_empty(),
        "{:?}",
        desc.warnings
    );
    assert_eq!(warning_lines(&desc, "'l'"), [5]);
    // The same file, materials used: the warning is there.
    let desc = parse(obj).unwrap();
    assert_eq!(warning_lines(&desc, "no material"), [4]);
}

#[test]
fn unknown_material_falls_back_with_warning() {
    let obj = "\
mtllib test.mtl
v 0 0 0
v 1 0 0
v 0 1 0
usemtl nope
f 1 2 3
usemtl grey
f 1 2 3
usemtl other
f 1 2 3
";
    let desc = parse(obj).unwrap();
    let mats: Vec<_> = desc.objects[0].faces.iter().map(|f| f.material).collect();
    assert_eq!(mats, [2, 0, 2]);
    assert_eq!(desc.materials[2].name, "default");
    assert_eq!(warning_lines(&desc, "unknown material 'nope'"), [5]);
    assert_eq!(warning_lines(&desc, "unknown material 'other'"), [9]);
    assert!(warning_lines(&desc, "no material").is_empty());
}

#[test]
fn unreadable_mtllib_warns_and_falls_back() {
    let obj = "\
v 0 0 0
v 1 0 0
v 0 1 0
mtllib missing.mtl test.mtl
usemtl from_missing
f 1 2 3
usemtl lamp
f 1 2 3
";
    let mut asked = Vec::new();
    let mut read = |name: &str| {
        asked.push(name.to_owned());
        serve(&[("test.mtl", MTL)])(name)
    };
    let desc = parse_obj(obj.as_bytes(), "test.obj", 1.0, &mut read).unwrap();
    assert_eq!(asked, ["missing.mtl", "test.mtl"]);
    let w = &desc.warnings[0];
    assert_eq!(w.location, Some(loc("test.obj", 4)));
    assert!(w.message.contains("'missing.mtl'"), "{w}");
    assert!(w.message.contains("no such file: missing.mtl"), "{w}");
    assert_eq!(warning_lines(&desc, "unknown material 'from_missing'"), [5]);
    let mats: Vec<_> = desc.objects[0].faces.iter().map(|f| f.material).collect();
    assert_eq!(mats, [2, 1]);
}

#[test]
fn mtllib_loaded_once_and_named_relative_to_obj() {
    let mut calls = 0;
    let mut read = |_: &str| {
        calls += 1;
        Ok(b"newmtl a\nKd 0.1\nfoo 1\n".to_vec())
    };
    let desc = parse_obj(
        b"mtllib lib.mtl\nmtllib lib.mtl\n",
        "scenes/x.obj",
        1.0,
        &mut read,
    )
    .unwrap();
    assert_eq!(calls, 1);
    assert_eq!(desc.materials.len(), 1);
    let w = &desc.warnings[0];
    assert_eq!(
        w.to_string(),
        "scenes/lib.mtl:3: unknown material key 'foo' ignored"
    );
}

/// `mtllib` paths follow the one path rule: resolved from the OBJ's folder relative to
/// the root, '..' accepted while it stays inside, an error at the line when it leaves
/// (without reading anything) unless allowed; messages name the MTL as the user sees it.
#[test]
fn mtllib_paths_stay_inside_the_root() {
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nmtllib sub/../test.mtl\nusemtl lamp\nf 1 2 3\n";
    let mut asked = Vec::new();
    let mut read = |name: &str| {
        asked.push(name.to_owned());
        serve(&[("test.mtl", MTL)])(name)
    };
    let desc = parse_obj(obj.as_bytes(), "test.obj", 1.0, &mut read).unwrap();
    assert_eq!(asked, ["test.mtl"]);
    assert!(desc.warnings.is_empty(), "{:?}", desc.warnings);
    // An OBJ in a subfolder of the root reaches the root through '..'.
    let in_meshes = ObjOptions {
        dir: "meshes".into(),
        ..ObjOptions::default()
    };
    let mut asked = Vec::new();
    let mut read = |name: &str| {
        asked.push(name.to_owned());
        Ok(b"newmtl a\nfoo 1\n".to_vec())
    };
    let desc = parse_obj_with(
        b"mtllib ../lib.mtl\n",
        "scenes/meshes/x.obj",
        1.0,
        &in_meshes,
        &mut read,
    )
    .unwrap();
    assert_eq!(asked, ["lib.mtl"]);
    assert_eq!(
        desc.warnings[0].to_string(),
        "scenes/lib.mtl:2: unknown material key 'foo' ignored"
    );
    // Leaving the root is an error at the mtllib line; nothing is read.
    for (options, obj) in [
        (ObjOptions::default(), "\nmtllib ../x.mtl\n"),
        (ObjOptions::default(), "\nmtllib /etc/x.mtl\n"),
        (in_meshes.clone(), "\nmtllib ../../x.mtl\n"),
    ] {
        let err = parse_obj_with(obj.as_bytes(), "test.obj", 1.0, &options, &mut |_| {
            panic!("a path outside the root must not be read")
        })
        .unwrap_err();
        assert_eq!(err.location, Some(loc("test.obj", 2)), "{err}");
        assert!(err.message.contains("material library"), "{err}");
        assert!(err.message.contains("--allow-outside-paths"), "{err}");
    }
    let allowed = ObjOptions {
        allow_outside_paths: true,
        ..in_meshes
    };
    let mut asked = Vec::new();
    let mut read = |name: &str| {
        asked.push(name.to_owned());
        Err("absent".to_owned())
    };
    parse_obj_with(b"mtllib ../../x.mtl\n", "x.obj", 1.0, &allowed, &mut read).unwrap();
    assert_eq!(asked, ["../x.mtl"]);
}

#[test]
fn ignored_elements_and_unknown_keywords_warn() {
    let obj = "\
v 0 0 0
v 1 0 0
l 1 2
p 1
vp 0.5
curv 0 1 1 2
";
    let desc = parse(obj).unwrap();
    assert_eq!(warning_lines(&desc, "'l'"), [3]);
    assert_eq!(warning_lines(&desc, "'p'"), [4]);
    assert_eq!(warning_lines(&desc, "unknown keyword 'vp'"), [5]);
    assert_eq!(warning_lines(&desc, "unknown keyword 'curv'"), [6]);
    assert_eq!(desc.warnings.len(), 4);
}

#[test]
fn comments_whitespace_crlf_continuations_and_bom() {
    let obj = "\u{feff}# header\r\n\
               \r\n\
               \t  \r\n\
               v 0 0 0 # inline comment\r\n\
               \tv   1  0  0   \r\n\
               v 0 \\\r\n\
               1 \\   \r\n\
               0\r\n\
               v 5 5 5 1.0\r\n\
               f 1 2 \\\n3 # a triangle\n\
               # f 1 2 4\n\
               f 1 2 4\\";
    let desc = parse(obj).unwrap();
    assert_eq!(desc.positions.len(), 4);
    assert_eq!(desc.positions[2], Vec3::new(0.0, 1.0, 0.0));
    assert_eq!(desc.positions[3], Vec3::new(5.0, 5.0, 5.0));
    assert_eq!(vertices(&desc), [vec![0, 1, 2], vec![0, 1, 3]]);
    // A continued line is reported where it starts.
    assert_eq!(desc.objects[0].faces[0].source.line, 10);
    assert_eq!(desc.objects[0].faces[1].source.line, 13);

    // Line numbers count physical lines through continuations.
    expect_error(b"v 0 \\\n0 \\\n0\nv x 0 0\n", 4, "found 'x'");
}

#[test]
fn vertex_errors() {
    let err = expect_error(b"v 0 0 0\nv 1 abc 0\n", 2, "found 'abc'");
    assert_eq!(
        err.to_string(),
        "test.obj:2: expected 3 numbers after 'v', found 'abc'"
    );
    expect_error(
        b"\n\nv 1 2\n",
        3,
        "expected 3 numbers after 'v', found only 2",
    );
    expect_error(b"v\n", 1, "found only 0");
    expect_error(b"v 1 2 nan\n", 1, "'nan' is not a finite number");
    expect_error(b"# c\nv inf 2 3\n", 2, "'inf' is not a finite number");
    expect_error(b"v 1 -1e400 3\n", 1, "'-1e400' is not a finite number");
    expect_error(b"v 1 2 3 w\n", 1, "found 'w'");
}

#[test]
fn face_errors() {
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    let with = |face: &str| format!("{tri}{face}\n").into_bytes();
    expect_error(&with("f 1 2 0"), 4, "index 0");
    expect_error(
        &with("f 1 2 4"),
        4,
        "vertex index 4 in face is out of range",
    );
    expect_error(
        &with("f -4 1 2"),
        4,
        "vertex index -4 in face is out of range",
    );
    expect_error(&with("f 1 2"), 4, "at least 3 vertices, found 2");
    expect_error(&with("f"), 4, "found 0");
    expect_error(&with("f 1 2 x"), 4, "found 'x'");
    expect_error(&with("f 1 2 3.0"), 4, "found '3.0'");
    expect_error(&with("f 1 2 /3"), 4, "found '/3'");
    expect_error(&with("f 1 2 3/"), 4, "found '3/'");
    expect_error(&with("f 1 2 3/1/"), 4, "found '3/1/'");
    expect_error(&with("f 1 2 3/a/1"), 4, "found '3/a/1'");
    expect_error(&with("f 1 2 3/1/1/1"), 4, "found '3/1/1/1'");
    expect_error(&with("f 1 2 99999999999999999999"), 4, "found '9999");
    // Forward references are out of range: only earlier vertices count.
    expect_error(
        b"v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\n",
        3,
        "2 vertices are defined",
    );
    // Other malformed statements.
    expect_error(b"usemtl\n", 1, "expected a material name after 'usemtl'");
    expect_error(b"\nmtllib\n", 2, "expected a file name after 'mtllib'");
}

#[test]
fn non_utf8_is_an_error_at_its_line() {
    expect_error(b"v 0 0 0\n# caf\xe9\n", 2, "not valid UTF-8");
    expect_error(b"v 0 0 0\r\nv 1 \xff 0\r\n", 2, "byte 0xff at column 5");
    let mut materials = Vec::new();
    let mut warnings = Vec::new();
    let err = parse_mtl(
        b"newmtl a\n\nKd \x80\n",
        "m.mtl",
        &mut materials,
        &mut warnings,
    )
    .unwrap_err();
    assert_eq!(err.location, Some(loc("m.mtl", 3)));
}

#[test]
fn mtl_errors_name_the_mtl_file_and_line() {
    expect_mtl_error("Kd 1 1 1\n", 1, "'Kd' before any 'newmtl'");
    expect_mtl_error("# c\n\nfoo\nnewmtl a\n", 3, "'foo' before any 'newmtl'");
    expect_mtl_error(
        "newmtl a\nKd 1 x 1\n",
        2,
        "expected 1 or 3 numbers after 'Kd', found 'x'",
    );
    expect_mtl_error("newmtl a\nKd 1 1\n", 2, "found 2");
    expect_mtl_error("newmtl a\nKd 1 1 1 1\n", 2, "found 4");
    expect_mtl_error("newmtl a\nKd\n", 2, "found 0");
    expect_mtl_error(
        "newmtl a\nKe 1 nan 1\n",
        2,
        "'Ke' value 'nan' is not a finite number",
    );
    expect_mtl_error("newmtl a\nKe 1e999\n", 2, "'1e999' is not a finite number");
    expect_mtl_error("newmtl a\nKa inf 0 0\n", 2, "not a finite number");
    expect_mtl_error("newmtl a\nKs 1 2 y\n", 2, "found 'y'");
    expect_mtl_error(
        "newmtl a\ntwo_sided yes\n",
        2,
        "expected 1 or 0 after 'two_sided', found 'yes'",
    );
    expect_mtl_error("newmtl a\ntwosided\n", 2, "found nothing");
    expect_mtl_error(
        "newmtl a\nnewmtl\n",
        2,
        "expected a material name after 'newmtl'",
    );

    // Through parse_obj, the MTL error keeps the MTL's name and line.
    let err = parse_with("mtllib bad.mtl\n", &[("bad.mtl", "newmtl a\n\nKd 0 0 q\n")]).unwrap_err();
    assert_eq!(err.location, Some(loc("bad.mtl", 3)));
    assert!(err.to_string().starts_with("bad.mtl:3: "), "{err}");
}

#[test]
fn mtl_values_and_warnings() {
    let (materials, warnings) = mtl("\
newmtl a
Ka 0 0 0
Kd 0.25 0.5 0.75
Ks 0 0 0
Ns 10
Ni 1.5
d 1
Tr 0
illum 2
map_Kd tex.png
KD 0.3
newmtl b
Kd 1.5 -1 0.5
Ka 0.1 0.1 0.1
Ks 0.5 0.5 0.5
Ks 0.2
TWOSIDED 1
Pr 0.5
newmtl c
Ke 3
two_sided 0
");
    assert_eq!(materials.len(), 3);
    // KD is accepted case-insensitively; the later Kd wins.
    assert_eq!(materials[0].reflectance, Rgb::splat(0.3));
    // Out-of-range values are stored as given, for Scene::build to report.
    assert_eq!(materials[1].reflectance, Rgb::new(1.5, -1.0, 0.5));
    assert!(materials[1].two_sided);
    assert_eq!(materials[1].emission, Rgb::ZERO);
    assert_eq!(materials[2].emission, Rgb::splat(3.0));
    assert_eq!(materials[2].reflectance, Rgb::splat(DEFAULT_REFLECTANCE));
    assert!(!materials[2].two_sided);
    assert_eq!(materials[2].source, loc("m.mtl", 19));
    let lines = |needle: &str| -> Vec<u32> {
        warnings
            .iter()
            .filter(|w| w.message.contains(needle))
            .map(|w| w.location.as_ref().map_or(0, |l| l.line))
            .collect()
    };
    assert_eq!(lines("Ka (ambient colour) is not emission"), [14]);
    assert_eq!(lines("Ke"), [14]);
    assert_eq!(lines("specular reflection (Ks) is ignored"), [15]);
    assert_eq!(lines("unknown material key 'Pr'"), [18]);
    assert_eq!(lines("has no Kd"), [19]);
    assert_eq!(warnings.len(), 4, "{warnings:?}");
}

#[test]
fn illum_models_make_mirrors_and_glass() {
    let (m, warnings) = mtl("\
newmtl mirror
Kd 0.1
Ks 0.5 0.6 0.7
illum 3
newmtl bright
Kd 0.6
Ks 0.9
illum 5
newmtl glass
Kd 0.2
Ni 1.33
illum 7
newmtl plain
Kd 0.5
Ks 0.3
illum 2
");
    assert_eq!(
        m[0].specular,
        Specular::Mirror {
            reflectance: Rgb::new(0.5, 0.6, 0.7)
        }
    );
    assert_eq!(m[0].reflectance, Rgb::splat(0.1));
    // Kd + Ks may not exceed 1: Ks is scaled to fit, with a warning.
    let Specular::Mirror { reflectance } = m[1].specular else {
        panic!("{:?}", m[1].specular)
    };
    assert!((reflectance.0[0] - 0.4).abs() < 1e-12, "{reflectance:?}");
    assert_eq!(m[2].specular, Specular::Dielectric { ior: 1.33 });
    assert_eq!(m[2].reflectance, Rgb::ZERO);
    assert!(m[3].specular.is_none());
    let has = |n: &str| warnings.iter().filter(|w| w.message.contains(n)).count();
    assert_eq!(has("Kd + Ks exceeds 1"), 1, "{warnings:?}");
    assert_eq!(has("traced as glass of index 1.33"), 1, "{warnings:?}");
    assert_eq!(
        has("specular reflection (Ks) is ignored"),
        1,
        "{warnings:?}"
    );
    expect_mtl_error("newmtl a\nNi x\n", 2, "expected a number after 'Ni'");
    expect_mtl_error("newmtl a\nillum 3 4\n", 2, "found also '4'");
}

#[test]
fn duplicate_materials_warn_and_later_wins() {
    let obj = "\
mtllib one.mtl two.mtl
v 0 0 0
v 1 0 0
v 0 1 0
usemtl m
f 1 2 3
";
    let one = "newmtl m\nKd 0.1\nnewmtl m\nKd 0.2\n";
    let two = "newmtl m\nKd 0.3\n";
    let desc = parse_with(obj, &[("one.mtl", one), ("two.mtl", two)]).unwrap();
    assert_eq!(desc.materials.len(), 3);
    let face = &desc.objects[0].faces[0];
    assert_eq!(
        desc.materials[face.material as usize].reflectance,
        Rgb::splat(0.3)
    );
    assert_eq!(face.material, 2);
    let dup: Vec<_> = desc
        .warnings
        .iter()
        .filter(|w| w.message.contains("defined again"))
        .map(|w| w.to_string())
        .collect();
    assert_eq!(dup.len(), 2, "{dup:?}");
    assert!(dup[0].starts_with("one.mtl:3: "), "{dup:?}");
    assert!(dup[0].contains("(first at one.mtl:1)"), "{dup:?}");
    assert!(dup[1].starts_with("two.mtl:1: "), "{dup:?}");
    assert!(dup[1].contains("(first at one.mtl:3)"), "{dup:?}");

    // A usemtl between two libraries sees the earlier definition.
    let obj = "\
v 0 0 0
v 1 0 0
v 0 1 0
mtllib one.mtl
usemtl m
f 1 2 3
mtllib two.mtl
f 1 2 3
usemtl m
f 1 2 3
";
    let desc = parse_with(obj, &[("one.mtl", one), ("two.mtl", two)]).unwrap();
    let mats: Vec<_> = desc.objects[0].faces.iter().map(|f| f.material).collect();
    assert_eq!(mats, [1, 1, 2]);
}

#[test]
fn cornell_box_parses() {
    let dir = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/scenes/cornell_box"
    );
    let obj_path = format!("{dir}/cornell_box.obj");
    let bytes = std::fs::read(&obj_path)
        .unwrap_or_else(|e| panic!("the shared Cornell box must exist at {obj_path}: {e}"));
    let mut read = |name: &str| std::fs::read(format!("{dir}/{name}")).map_err(|e| e.to_string());
    let desc = parse_obj(&bytes, "cornell_box.obj", 0.001, &mut read).unwrap();
    assert_eq!(desc.metres_per_unit, 0.001);
    assert_eq!(desc.positions.len(), 76);
    let summary: Vec<_> = desc
        .objects
        .iter()
        .map(|o| (o.name.as_str(), o.faces.len()))
        .collect();
    assert_eq!(
        summary,
        [
            ("floor", 3),
            ("light", 1),
            ("ceiling", 1),
            ("back_wall", 1),
            ("green_wall", 1),
            ("red_wall", 1),
            ("short_block", 5),
            ("tall_block", 5),
        ]
    );
    let faces: Vec<&FaceDesc> = desc.objects.iter().flat_map(|o| &o.faces).collect();
    assert_eq!(faces.len(), 18);
    assert!(faces.iter().all(|f| f.vertices.len() == 4));
    let names: Vec<_> = desc.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["white", "red", "green", "blue", "light"]);
    let light = &desc.objects[1].faces[0];
    assert_eq!(light.vertices, [12, 13, 14, 15]);
    assert_eq!(light.source, loc("cornell_box.obj", 37));
    assert_eq!(desc.materials[light.material as usize].name, "light");
    assert_eq!(desc.materials[4].reflectance, Rgb::ONE);
    assert_eq!(desc.materials[4].emission, Rgb::ZERO);
    assert_eq!(desc.objects[4].faces[0].material, 2); // green_wall
    assert_eq!(desc.objects[5].faces[0].material, 1); // red_wall
    assert_eq!(desc.positions[0], Vec3::new(552.8, 0.0, 0.0));
    assert_eq!(desc.warnings.len(), 1, "{:?}", desc.warnings);
    let ka = &desc.warnings[0];
    assert_eq!(ka.location, Some(loc("cornell_box.mtl", 22)));
    assert!(
        ka.message.contains("Ka (ambient colour) is not emission"),
        "{ka}"
    );
}

const TOKENS: &[&str] = &[
    "f",
    "v",
    "/",
    "-",
    "nan",
    "1e400",
    "-1e400",
    "inf",
    " ",
    "\n",
    "\r\n",
    "\\",
    "\\\n",
    "#",
    "0",
    "-1",
    "-99",
    "4294967296",
    "//",
    "o",
    "g",
    "usemtl",
    "mtllib",
    "newmtl",
    "Kd",
    "Ke",
    "Ka",
    "Ks",
    "l",
    "p",
    "\u{feff}",
    "\u{e9}",
    "\t",
    "1/1/1",
    "",
];

fn mutate(rng: &mut radiosity::math::SplitMix64, base: &[u8]) -> Vec<u8> {
    let mut bytes = base.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(bytes.len() + 1);
        match rng.below(6) {
            0 => {
                if let Some(b) = bytes.get_mut(at) {
                    *b = rng.next_u64() as u8;
                }
            }
            1 => bytes.truncate(at),
            2 | 3 => {
                let token = TOKENS[rng.below(TOKENS.len())].as_bytes();
                bytes.splice(at..at, token.iter().copied());
            }
            4 => {
                let end = (at + rng.below(16)).min(bytes.len());
                bytes.drain(at..end);
            }
            _ => {
                let end = (at + rng.below(64)).min(bytes.len());
                let copy = bytes[at..end].to_vec();
                let to = rng.below(bytes.len() + 1);
                bytes.splice(to..to, copy);
            }
        }
    }
    bytes
}

fn line_count(bytes: &[u8]) -> u32 {
    bytes.split(|&b| b == b'\n').count() as u32
}

#[test]
fn mutated_input_never_panics_and_errors_have_locations() {
    let obj = "\
# fuzz base
mtllib base.mtl missing.mtl
o first
usemtl lamp
v 0 0 0
v 1 0 0 1
v 1 1 0
v 0 1 \\
  0
vt 0 0
vn 0 0 1
f 1/1/1 2/1/1 3//1 4
g second part\r
usemtl grey\r
v 0 0 1\r
v 1 0 1\r
v 1 1 1\r
f -3 -2 -1\r
f 5 6 7 -4 -1
l 1 2
s 1
usemtl nowhere
f 1 2 3
";
    let base_mtl = "newmtl grey\nKd 0.5\nKa 0.1\nKs 0.2 0.2 0.2\nnewmtl lamp\nKd 0.1 0.2 0.3\nKe 5 5 5\ntwo_sided 1\n";
    // The base itself parses.
    let desc = parse_with(obj, &[("base.mtl", base_mtl)]).unwrap();
    assert_eq!(vertices(&desc).len(), 4);

    let mut rng = radiosity::math::SplitMix64(0x5EED);
    let (mut oks, mut errs) = (0, 0);
    for _ in 0..4000 {
        let obj_bytes = mutate(&mut rng, obj.as_bytes());
        let mtl_bytes = if rng.below(4) == 0 {
            mutate(&mut rng, base_mtl.as_bytes())
        } else {
            base_mtl.as_bytes().to_vec()
        };
        let mut read = |name: &str| {
            if name == "base.mtl" {
                Ok(mtl_bytes.clone())
            } else {
                Err(format!("cannot open {name}"))
            }
        };
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            parse_obj(&obj_bytes, "fuzz.obj", 1.0, &mut read)
        }));
        let Ok(result) = result else {
            panic!(
                "parse_obj panicked on OBJ {:?} with MTL {:?}",
                String::from_utf8_lossy(&obj_bytes),
                String::from_utf8_lossy(&mtl_bytes)
            );
        };
        let lines_in = |file: &str| match file {
            "fuzz.obj" => line_count(&obj_bytes),
            "base.mtl" => line_count(&mtl_bytes),
            other => panic!("unexpected file {other:?}"),
        };
        match result {
            Ok(desc) => {
                oks += 1;
                for object in &desc.objects {
                    assert!(!object.faces.is_empty());
                    for face in &object.faces {
                        assert!(face.vertices.len() >= 3);
                        assert!(face
                            .vertices
                            .iter()
                            .all(|&v| (v as usize) < desc.positions.len()));
                        assert!((face.material as usize) < desc.materials.len());
                    }
                }
                assert!(desc.positions.iter().all(|p| p.is_finite()));
                for w in &desc.warnings {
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
    // The mutations exercise both outcomes.
    assert!(oks > 100 && errs > 100, "ok {oks}, errors {errs}");
}
