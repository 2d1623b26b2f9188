//! Form factors against closed forms, closure and the delta form factors.

mod common;
use common::*;
use radiosity::formfactor::analytic::{parallel_rectangles, perpendicular_rectangles};
use radiosity::formfactor::hemicube::Hemicube;
use radiosity::formfactor::{FormFactor, FormFactorMatrix};
use radiosity::geometry::ElementId;
use radiosity::Rgb;

fn hemicube_rows<'a>(h: &'a Hemicube<'a>, n: usize) -> impl Fn(usize) -> Vec<f32> + 'a {
    move |i| {
        let mut r = vec![0.0; n];
        h.row(ElementId(i as u32), &mut r);
        r
    }
}

#[test]
fn hemicube_parallel_squares_match_howell_c11_within_1_percent() {
    let s = parallel_squares(1.0);
    let m = mesh(&s, 0.125);
    assert_eq!(m.len(), 128);
    let h = Hemicube::new(s.geometry(), &m, 128).unwrap();
    let f = face_to_face(&m, hemicube_rows(&h, m.len()), 0, 1);
    eprintln!("hemicube F = {f}");
    let exact = parallel_rectangles(1.0, 1.0, 1.0);
    assert!((f - exact).abs() / exact < 0.01, "F = {f}, exact {exact}");
}

#[test]
fn hemicube_perpendicular_squares_match_howell_c14_within_1_percent() {
    let s = perpendicular_squares();
    let m = mesh(&s, 0.125);
    let h = Hemicube::new(s.geometry(), &m, 128).unwrap();
    let f = face_to_face(&m, hemicube_rows(&h, m.len()), 0, 1);
    eprintln!("hemicube F = {f}");
    let exact = perpendicular_rectangles(1.0, 1.0, 1.0);
    assert!((f - exact).abs() / exact < 0.01, "F = {f}, exact {exact}");
}

#[test]
fn hemicube_rows_of_a_closed_box_sum_to_one() {
    let s = closed_cube(1.0, Rgb::splat(0.5), Rgb::splat(1.0));
    let m = mesh(&s, 0.25);
    let h = Hemicube::new(s.geometry(), &m, 64).unwrap();
    let f = FormFactorMatrix::compute(&h, m.len(), u128::MAX, &|_| {}).unwrap();
    let st = f.stats(&m.element_area);
    assert!((st.row_sum_min - 1.0).abs() < 1e-3, "{st:?}");
    assert!((st.row_sum_max - 1.0).abs() < 1e-3, "{st:?}");
}

fn raycast_check(scene: &radiosity::scene::Scene, exact: f64) {
    use radiosity::accel::Bvh;
    use radiosity::formfactor::raycast::RayCast;
    let m = mesh(scene, 0.125);
    let (tris, face) = scene.triangles();
    let bvh = Bvh::build(&tris);
    let rc = RayCast::new(&m, &bvh, &face, 16, 7).unwrap();
    let n = m.len();
    let f = face_to_face(
        &m,
        |i| {
            let mut r = vec![0.0; n];
            rc.row(ElementId(i as u32), &mut r);
            r
        },
        0,
        1,
    );
    eprintln!("raycast F = {f}, exact {exact}");
    assert!((f - exact).abs() / exact < 0.01, "F = {f}, exact {exact}");
}

#[test]
fn raycast_parallel_squares_match_howell_c11_within_1_percent() {
    raycast_check(&parallel_squares(1.0), parallel_rectangles(1.0, 1.0, 1.0));
}

#[test]
fn raycast_perpendicular_squares_match_howell_c14_within_1_percent() {
    raycast_check(
        &perpendicular_squares(),
        perpendicular_rectangles(1.0, 1.0, 1.0),
    );
}

#[test]
fn raycast_rows_of_a_closed_box_sum_to_one_and_are_reciprocal() {
    use radiosity::accel::Bvh;
    use radiosity::formfactor::raycast::RayCast;
    let s = closed_cube(1.0, Rgb::splat(0.5), Rgb::splat(1.0));
    let m = mesh(&s, 0.25);
    let (tris, face) = s.triangles();
    let bvh = Bvh::build(&tris);
    let rc = RayCast::new(&m, &bvh, &face, 16, 1).unwrap();
    let f = FormFactorMatrix::compute(&rc, m.len(), u128::MAX, &|_| {}).unwrap();
    let st = f.stats(&m.element_area);
    eprintln!("{st:?}");
    assert!((st.row_sum_min - 1.0).abs() < 1e-3, "{st:?}");
    assert!((st.row_sum_max - 1.0).abs() < 1e-3, "{st:?}");
    assert!(st.reciprocity_error.unwrap() < 1e-6, "{st:?}");
}
