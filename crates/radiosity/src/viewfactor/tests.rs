use super::*;
use crate::formfactor::analytic::{parallel_rectangles, perpendicular_rectangles};
use crate::formfactor::contour;
use crate::geometry::FaceId;
use crate::scene::presets::subdivided_box_desc;
use crate::scene::Scene;

fn boxed(k: usize) -> Scene {
    Scene::build_geometry(&subdivided_box_desc(k)).unwrap()
}

fn compute_with(scene: &Scene, options: &Options) -> (ViewFactors, ComputeStats) {
    compute(scene.geometry(), options, &|_, _| {}).unwrap()
}

fn points(g: &Geometry, f: usize) -> Vec<crate::math::Vec3> {
    let (p, k) = g.face_points(FaceId(f as u32));
    p[..k].to_vec()
}

#[test]
fn unit_cube_closes_to_1e_minus_9_and_matches_howell() {
    let s = boxed(1);
    assert!(is_unobstructed(s.geometry()));
    let (vf, st) = compute_with(&s, &Options::default());
    assert!(!st.occlusion_sampled);
    let opp = parallel_rectangles(1.0, 1.0, 1.0);
    let adj = perpendicular_rectangles(1.0, 1.0, 1.0);
    for i in 0..6 {
        assert!((vf.row_sum(i) - 1.0).abs() < 1e-9, "{}", vf.row_sum(i));
        assert_eq!(vf.get(i, i), 0.0);
        // Faces 2k and 2k + 1 are opposite walls.
        let o = i ^ 1;
        assert!((vf.get(i, o) - opp).abs() < 1e-10);
        for j in (0..6).filter(|&j| j != i && j != o) {
            assert!((vf.get(i, j) - adj).abs() < 1e-10);
        }
    }
}

#[test]
fn every_entry_of_a_subdivided_box_meets_its_tolerance_against_the_contour_integral() {
    let s = boxed(4);
    let g = s.geometry();
    let tol = 1e-9;
    let (vf, st) = compute_with(
        &s,
        &Options {
            tolerance: tol,
            ..Options::default()
        },
    );
    // The cheap rules did most of the work.
    let area: u64 = st.area_pairs.iter().sum();
    assert!(area > st.contour_pairs, "{st:?}");
    let n = vf.len();
    let mut worst: f64 = 0.0;
    for i in 0..n {
        for j in 0..n {
            let exact = contour::polygon_to_polygon(&points(g, i), &points(g, j), 1e-14).value
                / g.faces[i].area;
            let got = vf.get(i, j);
            let err = (got - exact).abs();
            worst = worst.max(err / exact.max(1e-300));
            assert!(
                err <= 2.0 * tol * exact + 1e-15,
                "({i},{j}): {got} vs {exact}"
            );
            // The estimate is an upper bound in practice.
            assert!(
                err <= vf.error(i, j) + 1e-14 * exact,
                "({i},{j}) {err} > {}",
                vf.error(i, j)
            );
        }
        assert!(
            (vf.row_sum(i) - 1.0).abs() < 1e-9,
            "row {i}: {}",
            vf.row_sum(i)
        );
    }
    eprintln!("worst relative entry error {worst:.2e}");
    assert!(vf.report().reciprocity_error < 1e-14);
}

#[test]
fn grouping_the_walls_of_a_subdivided_box_gives_the_unit_cube() {
    // View factors are additive: the 3×3-per-wall box grouped by wall is the 6-face cube.
    let (fine, _) = compute_with(&boxed(3), &Options::default());
    let group: Vec<u32> = (0..fine.len()).map(|i| (i / 9) as u32).collect();
    let g = fine.grouped(&group, 6).unwrap();
    let (cube, _) = compute_with(&boxed(1), &Options::default());
    for i in 0..6 {
        for j in 0..6 {
            assert!((g.get(i, j) - cube.get(i, j)).abs() < 1e-9, "{i} {j}");
        }
    }
    assert!(
        fine.grouped(&group, 7).is_err(),
        "an empty group is refused"
    );
}

#[test]
fn cornell_light_to_floor_with_and_without_the_blocks() {
    // View factors are between the input faces: the scene as given, not split at contacts.
    let scene =
        crate::scene::Scene::build_geometry(&crate::scene::presets::cornell_box_desc()).unwrap();
    let g = scene.geometry();
    let face = |name: &str| {
        (0..g.faces.len())
            .find(|&f| scene.face_object_name(FaceId(f as u32)) == name)
            .unwrap()
    };
    let (light, floor) = (face("light"), face("floor"));
    assert_eq!(
        (0..g.faces.len())
            .filter(|&f| scene.face_object_name(FaceId(f as u32)) == "floor")
            .count(),
        1
    );
    let unocc = contour::polygon_to_polygon(&points(g, light), &points(g, floor), 1e-14).value
        / g.faces[light].area;
    assert!((unocc - 0.241536).abs() < 5e-6, "{unocc}");
    // Occluded: sample this pair hard.
    let polys: Vec<Poly> = (0..g.faces.len())
        .map(|f| Poly::new(&points(g, f)))
        .collect();
    let (tris, tri_face) = triangles(g);
    let bvh = Bvh::build(&tris);
    let vis = Visibility {
        bvh: &bvh,
        tri_face: &tri_face,
        polys: &polys,
        options: VisibilityOptions {
            strata: 16,
            min_batches: 16,
            max_samples: 1 << 20,
            target_error: 2e-4,
        },
        seed: 7,
    };
    let (frac, se, _) = vis.fraction(light, floor);
    let f = unocc * frac;
    let sigma = unocc * se;
    assert!((f - 0.1232).abs() < 5e-4, "{f} ± {sigma}");
    assert!(sigma < 1.7e-4, "{sigma}");
    // The whole matrix at default settings: every occluded entry ≤ its unoccluded value.
    let (occ, st) = compute_with(&scene, &Options::default());
    assert!(
        st.occlusion_sampled && st.partial_pairs > 0 && st.blocked_pairs > 0,
        "{st:?}"
    );
    let (open, _) = compute_with(
        &scene,
        &Options {
            occlusion: Occlusion::Never,
            ..Options::default()
        },
    );
    for i in 0..occ.len() {
        let (cols, vals) = occ.row(i);
        for (&j, &v) in cols.iter().zip(vals) {
            assert!(v <= open.get(i, j as usize), "({i},{j})");
        }
    }
    let e = occ.get(light, floor);
    let se = occ.error(light, floor);
    assert!((e - 0.1232).abs() < 3.0 * se + 5e-4, "{e} ± {se}");
}

#[test]
fn closure_correction_restores_row_sums_and_symmetry() {
    let (exact, _) = compute_with(&boxed(2), &Options::default());
    let n = exact.len();
    // Perturb every entry by up to ±2 % (deterministically), breaking both properties.
    let (indptr, indices, values, errors) = exact.csr();
    let mut rng = crate::math::SplitMix64(3);
    let noisy: Vec<f64> = values
        .iter()
        .map(|v| v * (1.0 + 0.04 * (rng.next_f64() - 0.5)))
        .collect();
    let mut m = ViewFactors::from_csr(
        exact.areas().to_vec(),
        indptr.to_vec(),
        indices.to_vec(),
        noisy,
        errors.to_vec(),
    )
    .unwrap();
    let before = m.report();
    assert!(before.reciprocity_error > 1e-3 && before.closure_error_max > 1e-3);
    let ch = m.enforce_closure().unwrap();
    let after = m.report();
    assert!(after.closure_error_max < 1e-10, "{after:?}");
    assert!(after.reciprocity_error < 1e-12, "{after:?}");
    assert!((ch.closure_before - before.closure_error_max).abs() < 1e-15);
    assert!(ch.closure_after < 1e-10 && ch.max_abs > 0.0 && ch.clamped == 0);
    // The correction stays of the size of the perturbation, and moves the noisy matrix
    // towards the exact one.
    assert!(ch.max_rel < 0.05, "{ch:?}");
    let dist = |a: &ViewFactors| -> f64 {
        (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| (a.get(i, j) - exact.get(i, j)).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let mut noisy_again = ViewFactors::from_csr(
        exact.areas().to_vec(),
        indptr.to_vec(),
        indices.to_vec(),
        {
            let mut rng = crate::math::SplitMix64(3);
            values
                .iter()
                .map(|v| v * (1.0 + 0.04 * (rng.next_f64() - 0.5)))
                .collect()
        },
        errors.to_vec(),
    )
    .unwrap();
    let d0 = dist(&noisy_again);
    assert!(dist(&m) < d0, "{} !< {d0}", dist(&m));
    // Reciprocity alone: symmetric afterwards, rows not closed.
    let ch = noisy_again.enforce_reciprocity();
    assert!(noisy_again.report().reciprocity_error < 1e-12 && ch.max_abs > 0.0);
}

#[test]
fn the_result_does_not_depend_on_the_thread_count() {
    let scene = crate::scene::cornell_box();
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| compute_with(&scene, &Options::default()).0)
    };
    assert_eq!(run(1), run(3));
}

#[test]
fn bad_options_are_refused() {
    let s = boxed(1);
    for o in [
        Options {
            tolerance: 0.0,
            ..Options::default()
        },
        Options {
            tolerance: f64::NAN,
            ..Options::default()
        },
        Options {
            visibility: VisibilityOptions {
                strata: 0,
                ..VisibilityOptions::default()
            },
            ..Options::default()
        },
        Options {
            visibility: VisibilityOptions {
                max_samples: 3,
                ..VisibilityOptions::default()
            },
            ..Options::default()
        },
    ] {
        assert!(compute(s.geometry(), &o, &|_, _| {}).is_err());
    }
}

#[test]
fn a_flipped_face_is_found() {
    let mut d = subdivided_box_desc(2);
    assert!(orientation_conflicts(Scene::build_geometry(&d).unwrap().geometry()).is_empty());
    d.objects[0].faces[1].vertices.reverse();
    let s = Scene::build_geometry(&d).unwrap();
    let c = orientation_conflicts(s.geometry());
    assert!(
        !c.is_empty() && c.iter().all(|&(a, b)| a.0 == 1 || b.0 == 1),
        "{c:?}"
    );
}

#[test]
#[ignore = "calibration study, prints a table"]
fn calibrate_area_rule_error_estimates() {
    let s = boxed(10);
    let g = s.geometry();
    let polys: Vec<Poly> = (0..g.faces.len())
        .map(|f| Poly::new(&points(g, f)))
        .collect();
    let rules = Rules::new(&polys);
    // bins of ratio × order: max of e_n / d_n, and max e_n / Q
    let edges = [0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6];
    let mut worst = vec![[0.0f64; 7]; edges.len()];
    let mut rel = vec![[0.0f64; 7]; edges.len()];
    let n = polys.len();
    for i in (0..n).step_by(5) {
        for j in i + 1..n {
            let (p, q) = (&polys[i], &polys[j]);
            if p.normal.dot(q.normal) > 0.5 {
                continue;
            }
            let ratio = (p.radius + q.radius) / (q.centroid - p.centroid).length();
            let Some(b) = edges.iter().position(|&e| ratio < e) else {
                continue;
            };
            let exact = contour::polygon_to_polygon(p.points(), q.points(), 1e-14).value;
            let qn: Vec<f64> = (1..=6)
                .map(|k| {
                    super::pair::product_rule(
                        rules.rule(i, k),
                        p.normal,
                        rules.rule(j, k),
                        q.normal,
                    )
                })
                .collect();
            for k in 2..=6 {
                let e = (qn[k - 1] - exact).abs();
                let d = (qn[k - 1] - qn[k - 2]).abs().max(1e-300);
                worst[b][k] = worst[b][k].max(e / d);
                rel[b][k] = rel[b][k].max(e / exact);
            }
        }
    }
    for (b, e) in edges.iter().enumerate() {
        eprintln!(
            "ratio < {e}: e/d {:?}",
            &worst[b][2..]
                .iter()
                .map(|x| format!("{x:.1e}"))
                .collect::<Vec<_>>()
        );
        eprintln!(
            "           e/Q {:?}",
            &rel[b][2..]
                .iter()
                .map(|x| format!("{x:.1e}"))
                .collect::<Vec<_>>()
        );
    }
}

/// The row runs that fill the matrix in parallel cover every row once, in order, each
/// run non-empty, with about equal entry counts; empty rows and no entries are fine.
#[test]
fn row_runs_cover_every_row_once() {
    // 200 rows of 0..7 entries, some empty.
    let mut indptr = vec![0usize];
    for i in 0..200 {
        let last = *indptr.last().unwrap();
        indptr.push(last + (i * 7919) % 8);
    }
    let nnz = *indptr.last().unwrap();
    for runs in [1, 3, 64, 1000] {
        let r = super::row_runs(&indptr, runs);
        assert_eq!(r.first().unwrap().0, 0);
        assert_eq!(r.last().unwrap().1, 200);
        for w in r.windows(2) {
            assert_eq!(w[0].1, w[1].0);
        }
        assert!(r.iter().all(|&(a, b)| a < b));
        assert!(
            r.len() <= runs.max(1) + 1 && r.len() <= 200,
            "{runs}: {}",
            r.len()
        );
        // No run holds much more than its share (a share plus one row of ≤ 7).
        let share = nnz.div_ceil(runs);
        for &(a, b) in &r {
            assert!(indptr[b] - indptr[a] <= share + 7, "{runs}: {a}..{b}");
        }
    }
    assert_eq!(super::row_runs(&[0, 0, 0], 4), vec![(0, 2)]);
    assert!(super::row_runs(&[0], 4).is_empty());
}
