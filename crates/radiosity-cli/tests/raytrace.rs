//! `radiosity render` with the ray tracer: several cameras from one solve, the final
//! gather against the rasterizer on the same solution, and bad input.

mod common;
use common::*;

/// A small Mitsuba scene: a closed box with a light and two named cameras.
const TWO_CAMERAS: &str = r#"<scene version="3.0.0">
  <sensor type="perspective" id="front"><float name="fov" value="60"/>
    <transform name="to_world"><lookat origin="0, 0, 0.9" target="0, 0, 0" up="0, 1, 0"/></transform></sensor>
  <sensor type="perspective" id="side view"><float name="fov" value="60"/>
    <transform name="to_world"><lookat origin="0.9, 0, 0" target="0, 0, 0" up="0, 1, 0"/></transform></sensor>
  <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.7, 0.7, 0.7"/></bsdf>
  <shape type="cube"><bsdf type="twosided"><ref id="white"/></bsdf></shape>
  <shape type="rectangle"><transform name="to_world"><scale value="0.3"/><rotate x="1" angle="90"/><translate y="0.99"/></transform>
    <ref id="white"/><emitter type="area"><rgb name="radiance" value="5, 5, 5"/></emitter></shape>
</scene>
"#;

fn exr_pixels(path: &std::path::Path) -> Vec<f32> {
    let bytes = std::fs::read(path).unwrap();
    let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::OpenExr)
        .unwrap()
        .to_rgb32f();
    img.into_raw()
}

#[test]
fn all_cameras_render_from_one_solve() {
    let dir = TempDir::new("all_cameras");
    dir.write("box.xml", TWO_CAMERAS);
    let common = [
        "render",
        "box.xml",
        "--elements",
        "200",
        "--width",
        "24",
        "--height",
        "16",
    ];
    let mut args = common.to_vec();
    args.extend(["--all-cameras", "--final-gather", "-o", "view.exr"]);
    let run = ok(&dir, &args);
    // One solve for both pictures.
    assert_eq!(
        run.stderr.matches(" form_factors:").count(),
        1,
        "{}",
        run.stderr
    );
    let front = exr_pixels(&dir.join("view-front.exr"));
    let side = exr_pixels(&dir.join("view-side_view.exr"));
    assert_eq!(front.len(), 24 * 16 * 3);
    assert!(front.iter().all(|v| v.is_finite() && *v >= 0.0));
    assert_ne!(front, side, "two cameras, two views");
    assert!(!dir.join("view.exr").exists());
    // The same view through --camera gives the same picture.
    let mut args = common.to_vec();
    args.extend(["--camera", "side view", "--final-gather", "-o", "one.exr"]);
    ok(&dir, &args);
    assert_eq!(exr_pixels(&dir.join("one.exr")), side);
}

#[test]
fn final_gather_and_rasterizer_see_the_same_box() {
    // Same solve (saved once); the gathered image re-derives the light per pixel, so it
    // differs in detail but not in overall level.
    let dir = TempDir::new("gather_vs_raster");
    dir.write("box.xml", TWO_CAMERAS);
    ok(
        &dir,
        &["solve", "box.xml", "--elements", "300", "--save", "s.bin"],
    );
    let size = ["--width", "32", "--height", "32"];
    let mut a = vec![
        "render",
        "--solution",
        "s.bin",
        "--renderer",
        "raster",
        "-o",
        "r.exr",
    ];
    a.extend(size);
    ok(&dir, &a);
    let mut b = vec![
        "render",
        "--solution",
        "s.bin",
        "--final-gather",
        "-o",
        "g.exr",
    ];
    b.extend(size);
    ok(&dir, &b);
    let (r, g) = (
        exr_pixels(&dir.join("r.exr")),
        exr_pixels(&dir.join("g.exr")),
    );
    let mean = |v: &[f32]| v.iter().map(|&x| x as f64).sum::<f64>() / v.len() as f64;
    let (mr, mg) = (mean(&r), mean(&g));
    assert!(
        mr > 0.0 && (mg / mr - 1.0).abs() < 0.1,
        "means {mr} vs {mg}"
    );
}

#[test]
fn bad_render_flags_fail_cleanly() {
    let dir = TempDir::new("bad_trace_flags");
    dir.write("box.xml", TWO_CAMERAS);
    let base = [
        "render",
        "box.xml",
        "--elements",
        "50",
        "--width",
        "8",
        "--height",
        "8",
    ];
    let with = |extra: &[&'static str]| {
        let mut v = base.to_vec();
        v.extend_from_slice(extra);
        v
    };
    assert_fails_cleanly(
        &dir,
        &with(&["--renderer", "raster", "--final-gather"]),
        &["--final-gather needs --renderer raytrace"],
    );
    assert_fails_cleanly(
        &dir,
        &with(&["--all-cameras", "--camera", "front"]),
        &["drop --camera"],
    );
    assert_fails_cleanly(
        &dir,
        &with(&["--edge-samples", "0"]),
        &["edge samples per pixel axis must be 1 to 64"],
    );
    assert_fails_cleanly(
        &dir,
        &with(&["--final-gather", "--shadow-samples", "0"]),
        &["shadow samples per axis must be 1 to 32"],
    );
    assert_fails_cleanly(
        &dir,
        &with(&["--final-gather", "--gather-resolution", "33"]),
        &["hemicube resolution must be an even number"],
    );
    // A camera whose up vector is parallel to its view direction.
    assert_fails_cleanly(
        &dir,
        &with(&["--eye", "0,0,0.9", "--target", "0,0,0", "--up", "0,0,1"]),
        &["parallel to the view direction"],
    );
    // An output folder that does not exist.
    assert_fails_cleanly(&dir, &with(&["-o", "no/such/dir/x.png"]), &["no/such/dir"]);
    // The builtin Cornell box has one camera; a camera-less OBJ has none.
    dir.write(
        "tri.obj",
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl e\nf 1 2 3\n",
    );
    dir.write("m.mtl", "newmtl e\nKd 0.5\nKe 1\n");
    assert_fails_cleanly(
        &dir,
        &["render", "tri.obj", "--all-cameras", "--elements", "4"],
        &["the scene has no cameras"],
    );
}

/// Without --width/--height each camera's film decides its image size (a Mitsuba user's
/// `hdrfilm`); one flag keeps the film's aspect ratio; both flags override it.
#[test]
fn the_film_decides_the_image_size() {
    let dir = TempDir::new("film_size");
    let film = |w: u32, h: u32| {
        format!(
            "<film type=\"hdrfilm\"><integer name=\"width\" value=\"{w}\"/>\
             <integer name=\"height\" value=\"{h}\"/></film>"
        )
    };
    let xml = TWO_CAMERAS
        .replacen(
            "<float name=\"fov\" value=\"60\"/>",
            &format!("<float name=\"fov\" value=\"60\"/>{}", film(40, 20)),
            1,
        )
        .replacen(
            "id=\"side view\"><float name=\"fov\" value=\"60\"/>",
            &format!(
                "id=\"side view\"><float name=\"fov\" value=\"60\"/>{}",
                film(12, 18)
            ),
            1,
        );
    dir.write("box.xml", xml);
    let size = |path: &str| {
        let bytes = std::fs::read(dir.join(path)).unwrap();
        let img = image::load_from_memory_with_format(&bytes, image::ImageFormat::OpenExr).unwrap();
        (img.width(), img.height())
    };
    let base = ["render", "box.xml", "--elements", "100", "--samples", "1"];
    let run = ok(
        &dir,
        &[&base[..], &["--all-cameras", "-o", "a.exr"]].concat(),
    );
    assert_eq!(size("a-front.exr"), (40, 20));
    assert_eq!(size("a-side_view.exr"), (12, 18));
    run.assert_stderr_has("40×20");
    ok(
        &dir,
        &[
            &base[..],
            &["--all-cameras", "--width", "20", "-o", "b.exr"],
        ]
        .concat(),
    );
    assert_eq!(size("b-front.exr"), (20, 10));
    assert_eq!(size("b-side_view.exr"), (20, 30));
    ok(
        &dir,
        &[&base[..], &["--height", "5", "-o", "c.exr"]].concat(),
    );
    assert_eq!(size("c.exr"), (10, 5));
    let both = ["--width", "8", "--height", "8", "-o", "d.exr"];
    ok(&dir, &[&base[..], &both[..]].concat());
    assert_eq!(size("d.exr"), (8, 8));
}
