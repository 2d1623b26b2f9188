//! Hierarchical radiosity (issue 5): the Cornell box against a converged uniform solution
//! per surface, energy balance, the furnace, how links grow with leaves, clustering on
//! scenes of many small faces, and determinism across thread counts.

mod common;
use common::*;
use radiosity::formfactor::Method;
use radiosity::geometry::MeshSettings;
use radiosity::math::PI;
use radiosity::pipeline::{self, Config, HierarchyStats, Outcome, Silent};
use radiosity::scene::{cornell_box, Scene};
use radiosity::solve::{SolverKind, StopCriteria};
use radiosity::{Rgb, Vec3};

fn config(mesh: MeshSettings, solver: SolverKind, threshold: Option<f64>) -> Config {
    Config {
        mesh,
        form_factors: Method::RayCast {
            samples: 16,
            seed: 1,
            near_field: radiosity::formfactor::nearfield::DEFAULT_K,
        },
        solver,
        stop: StopCriteria::new(1e-6, Some(100_000)).unwrap(),
        memory_budget: 1 << 30,
        hierarchical_threshold: threshold,
    }
}

fn hierarchical(scene: &Scene, mesh: MeshSettings, threshold: Option<f64>) -> Outcome {
    pipeline::solve(
        scene,
        &config(mesh, SolverKind::Hierarchical, threshold),
        &Silent,
    )
    .unwrap()
}

fn stats(o: &Outcome) -> HierarchyStats {
    o.hierarchy
        .expect("the hierarchical solver reports its hierarchy")
}

/// Emitted-and-reflected power `Σ A B` per surface — per named object (floor, ceiling,
/// walls, light, each block) — W per channel, in name order.
fn power_per_surface(scene: &Scene, o: &Outcome) -> Vec<Rgb> {
    let mut p: std::collections::BTreeMap<String, Rgb> = Default::default();
    for e in 0..o.mesh.len() {
        let name = scene.face_object_name(o.mesh.element_face[e]).to_string();
        *p.entry(name).or_insert(Rgb::ZERO) += o.solution.radiosity[e] * o.system.area[e];
    }
    p.into_values().collect()
}

/// Largest relative difference per surface and channel.
fn worst_relative(a: &[Rgb], b: &[Rgb]) -> f64 {
    let mut w: f64 = 0.0;
    for (x, y) in a.iter().zip(b) {
        for c in 0..3 {
            if y.0[c] > 0.0 {
                w = w.max((x.0[c] / y.0[c] - 1.0).abs());
            }
        }
    }
    w
}

/// Issue 5: on the Cornell box the hierarchical solution (default threshold) is within
/// 1 % in power per surface of a converged uniform fine-mesh solution, and its energy
/// balance holds to 1e-3.
#[test]
fn cornell_box_power_per_surface_matches_the_uniform_solution() {
    let scene = cornell_box();
    // The reference: hemicube form factors (the pipeline's default method) on 16 000
    // elements, Jacobi to 1e-6.
    let mut reference = config(
        MeshSettings::TargetElements(16000),
        SolverKind::Jacobi,
        None,
    );
    reference.form_factors = Config::default().form_factors;
    reference.memory_budget = 2 << 30;
    let uniform = pipeline::solve(&scene, &reference, &Silent).unwrap();
    let hr = hierarchical(&scene, MeshSettings::TargetElements(16000), None);
    let h = stats(&hr);
    eprintln!("hierarchical: {h:?}, energy {:?}", hr.energy);
    assert!(h.leaves > 4000, "{h:?}");
    let (pu, ph) = (
        power_per_surface(&scene, &uniform),
        power_per_surface(&scene, &hr),
    );
    let worst = worst_relative(&ph, &pu);
    assert_eq!(ph.len(), 8, "the Cornell box's objects");
    eprintln!("worst per-surface power difference {:.3} %", 100.0 * worst);
    assert!(
        worst < 0.01,
        "per-surface power differs by {:.3} %",
        100.0 * worst
    );
    // Closure by rays, independent of the links (the old emitted = absorbed + escaped
    // balance is an identity of the solve: the residual, for links that are reciprocal).
    assert_outcome_closes("cornell", &hr, HR_CLOSURE_LIMIT);
    // The box is open at the front: something escapes, and not more than was emitted.
    for c in 0..3 {
        assert!(hr.energy.undelivered.0[c] > 0.0, "{:?}", hr.energy);
        assert!(
            hr.energy.absorbed.0[c] < hr.energy.emitted.0[c],
            "{:?}",
            hr.energy
        );
    }
    // It agrees with the uniform solution on how much leaves through the open front
    // (within 2 %: the hemicube's own row sums are off by about 1e-3).
    let esc = (hr.energy.undelivered.0[0] / uniform.energy.undelivered.0[0] - 1.0).abs();
    assert!(
        esc < 0.02,
        "escaped {:?} vs {:?}",
        hr.energy,
        uniform.energy
    );
}

/// [`common::assert_closes`] on an outcome's self-check, printing it first.
fn assert_outcome_closes(what: &str, o: &radiosity::pipeline::Outcome, limit: f64) {
    let c = &o.self_check;
    eprintln!(
        "{what}: closure error {:?} (noise {:.1e})",
        c.closure_error, c.probe_noise
    );
    common::assert_closes(what, c, limit);
}

/// The hierarchical solver's closure limit: its clusters spread what they receive by
/// projected area; its closure error is −1.1e-4 in a closed furnished room
/// (tests/contacts.rs; 1.9e-3 before elements' children shared what they inherit by
/// their room), 1.2e-3 in the crevice box below; the uniform methods are held to 1e-3.
const HR_CLOSURE_LIMIT: f64 = 2e-3;

/// Issue 5: the furnace (closed unit cube, E = 1 W/m², ρ = 0.5) gives B = E / (1 − ρ) =
/// 2 W/m² at every element within 0.5 %, with a threshold of 1e-4 W/m² (a tenth of the
/// default; a uniform radiosity is the worst case for a hierarchy, whose leaves inherit
/// their ancestors' average row sums).
#[test]
fn furnace_holds_for_the_hierarchical_solver() {
    let scene = closed_cube(1.0, Rgb::splat(0.5), Rgb::splat(1.0 / PI));
    let o = hierarchical(&scene, MeshSettings::MaxElementSize(0.125), Some(1e-4));
    let h = stats(&o);
    assert!(h.links > 0 && h.leaves >= 6, "{h:?}");
    let mut worst: f64 = 0.0;
    for b in &o.solution.radiosity {
        for c in 0..3 {
            worst = worst.max((b.0[c] / 2.0 - 1.0).abs());
        }
    }
    eprintln!("furnace: {h:?}, worst |B/2 − 1| = {worst:.2e}");
    assert!(worst < 5e-3, "furnace off by {worst}");
    assert_outcome_closes("furnace", &o, HR_CLOSURE_LIMIT);
}

/// A fixed threshold for the scaling tests, W/m² (about 2e-3 of the Cornell box's mean
/// emitted exitance).
const THRESHOLD: f64 = 1e-3;

/// The tiled box's fixed threshold, W/m² (its walls reach about 0.5 W/m²).
const BOX_THRESHOLD: f64 = 3e-3;

/// Least-squares slope of log y against log x.
fn loglog_slope(x: &[f64], y: &[f64]) -> f64 {
    let lx: Vec<f64> = x.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = y.iter().map(|v| v.ln()).collect();
    let n = lx.len() as f64;
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = lx.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

/// Issue 5: with a fixed threshold, links grow about linearly with the leaf elements as
/// the smallest element shrinks (Hanrahan, Salzman & Aupperle's O(n) for a fixed F_ε):
/// the fitted exponent over four sizes is below 1.3, where a uniform mesh's n² would
/// be 2.
#[test]
fn links_grow_about_linearly_with_leaves() {
    let scene = cornell_box();
    let (mut leaves, mut links) = (Vec::new(), Vec::new());
    for target in [1000, 4000, 16000, 64000] {
        let h = stats(&hierarchical(
            &scene,
            MeshSettings::TargetElements(target),
            Some(THRESHOLD),
        ));
        eprintln!("target {target}: {h:?}");
        leaves.push(h.leaves as f64);
        links.push(h.links as f64);
    }
    assert!(
        leaves[3] > 2.0 * leaves[0],
        "the leaves must grow for the fit to mean something: {leaves:?}"
    );
    let slope = loglog_slope(&leaves, &links);
    eprintln!("links ∝ leaves^{slope:.3}");
    assert!(slope < 1.3, "links grow as leaves^{slope:.3}");
}

/// A closed unit box whose walls are split into k × k input faces (k a multiple of 8), lit
/// by the middle quarter square of the ceiling (E = 10 W/m²): many input polygons, so
/// the cluster tree is used.
fn tiled_box(k: usize) -> Scene {
    common::quads(&tiled_box_quads(k))
}

/// The quads of [`tiled_box`]: (corners, reflectance, emitted exitance W/m²/π).
fn tiled_box_quads(k: usize) -> Vec<([Vec3; 4], Rgb, Rgb)> {
    let mut quads = Vec::new();
    let h = 1.0 / k as f64;
    let v = |x: f64, y: f64, z: f64| radiosity::Vec3::new(x, y, z);
    for a in 0..k {
        for b in 0..k {
            let (u0, u1, w0, w1) = (
                a as f64 * h,
                (a + 1) as f64 * h,
                b as f64 * h,
                (b + 1) as f64 * h,
            );
            let grey = Rgb::splat(0.6);
            // The light: the ceiling's middle quarter square, [3/8, 5/8]², for any k.
            let mid = |i: usize| 8 * i >= 3 * k && 8 * i < 5 * k;
            let lit = mid(a) && mid(b);
            let light = if lit {
                Rgb::splat(10.0 / PI)
            } else {
                Rgb::ZERO
            };
            // floor y = 0 (normal +y), ceiling y = 1 (normal −y)
            quads.push((
                [
                    v(u0, 0.0, w0),
                    v(u0, 0.0, w1),
                    v(u1, 0.0, w1),
                    v(u1, 0.0, w0),
                ],
                grey,
                Rgb::ZERO,
            ));
            quads.push((
                [
                    v(u0, 1.0, w0),
                    v(u1, 1.0, w0),
                    v(u1, 1.0, w1),
                    v(u0, 1.0, w1),
                ],
                grey,
                light,
            ));
            // walls x = 0 (+x) and x = 1 (−x)
            quads.push((
                [
                    v(0.0, u0, w0),
                    v(0.0, u1, w0),
                    v(0.0, u1, w1),
                    v(0.0, u0, w1),
                ],
                Rgb::new(0.7, 0.2, 0.2),
                Rgb::ZERO,
            ));
            quads.push((
                [
                    v(1.0, u0, w0),
                    v(1.0, u0, w1),
                    v(1.0, u1, w1),
                    v(1.0, u1, w0),
                ],
                Rgb::new(0.2, 0.7, 0.2),
                Rgb::ZERO,
            ));
            // walls z = 0 (+z) and z = 1 (−z)
            quads.push((
                [
                    v(u0, w0, 0.0),
                    v(u1, w0, 0.0),
                    v(u1, w1, 0.0),
                    v(u0, w1, 0.0),
                ],
                grey,
                Rgb::ZERO,
            ));
            quads.push((
                [
                    v(u0, w0, 1.0),
                    v(u0, w1, 1.0),
                    v(u1, w1, 1.0),
                    v(u1, w0, 1.0),
                ],
                grey,
                Rgb::ZERO,
            ));
        }
    }
    quads
}

/// Issue 5: clustering. A closed box of 6 k² input faces (k = 8, 16, 32: beyond the flat
/// limit, so the cluster tree is built) starts from the root's self-link rather than
/// n² / 2 face pairs: links stay far below n² / 2 and grow about linearly with n; energy
/// is conserved and, closed, nothing escapes; the power per wall agrees across the sizes
/// within 2 %.
#[test]
fn clusters_keep_links_linear_in_input_faces() {
    let mut faces = Vec::new();
    let mut links = Vec::new();
    let mut walls: Vec<Vec<Rgb>> = Vec::new();
    for k in [8, 16, 32] {
        let scene = tiled_box(k);
        let n = scene.geometry().faces.len();
        let o = hierarchical(
            &scene,
            MeshSettings::MaxElementSize(1.0 / k as f64),
            Some(BOX_THRESHOLD),
        );
        let h = stats(&o);
        eprintln!("k = {k}: {n} faces, {h:?}, energy {:?}", o.energy);
        assert!(h.clusters > 1, "{n} faces must be clustered: {h:?}");
        assert!(
            (h.links as f64) < 0.25 * (n * n) as f64 / 2.0,
            "{} links for {n} faces",
            h.links
        );
        // Many clustered faces lose more: 3.1e-3 at k = 8 and 7.8e-3 at k = 16 when this
        // was written, 0.9e-3, 2.4e-3 and 0.8e-3 (k = 32) since each face's share of its
        // clusters is bounded by what its own links leave (a known gap: issue 12 asks for
        // 1e-4 in closed scenes, which the uniform methods meet), the same loss as the
        // escape bound below.
        assert_outcome_closes(&format!("closed box k = {k}"), &o, 0.005);
        // Closed: what "escapes" (Σ A B (1 − Σ_j F_ij) over the leaves) is the clusters'
        // approximation (they spread what they receive by projected area, blind to each
        // member's position). Regression: when refinement passes re-tested cluster links
        // by their own Monte Carlo factors, the links kept were biased low and 1.6–2.2 %
        // escaped here; re-tested by the rule that made them, 0.3–0.8 %; with the members'
        // shares bounded (`bound_cluster_credit`), 0.08–0.24 %.
        let esc = o.energy.undelivered.max_channel() / o.energy.emitted.max_channel();
        eprintln!("k = {k}: the closed box lets {:.2} % escape", 100.0 * esc);
        assert!(esc.abs() < 0.005, "a closed box lets {esc} escape");
        // Closed, every row sums to 1, so the area-weighted mean is 1 whatever the links
        // (each pair of faces is covered once and the factors are unbiased), unless the
        // links kept are a biased selection of their noisy estimates.
        let area: f64 = o.system.area.iter().sum();
        let mean_rs: f64 = (o.row_sums.iter().zip(&o.system.area))
            .map(|(r, a)| r * a)
            .sum::<f64>()
            / area;
        eprintln!("k = {k}: area-weighted row sum {mean_rs:.5}");
        assert!(
            (mean_rs - 1.0).abs() < 0.004,
            "area-weighted row sum {mean_rs}"
        );
        faces.push(n as f64);
        links.push(h.links as f64);
        // Power per wall: the six walls are every sixth quad.
        let mut w = [Rgb::ZERO; 6];
        for e in 0..o.mesh.len() {
            let f = o.mesh.element_face[e].index();
            w[f % 6] += o.solution.radiosity[e] * o.system.area[e];
        }
        walls.push(
            w.iter()
                .map(|p| *p * (1.0 / o.energy.emitted.0[0]))
                .collect(),
        );
    }
    let slope = loglog_slope(&faces, &links);
    eprintln!("links ∝ faces^{slope:.3}");
    assert!(slope < 1.3, "links grow as faces^{slope:.3}");
    for w in &walls[..2] {
        let d = worst_relative(w, &walls[2]);
        assert!(
            d < 0.02,
            "power per wall differs by {:.2} % across sizes",
            100.0 * d
        );
    }
}

/// Issue 12: a cluster shares what it receives among its members by projected area,
/// whatever each of them sees, so a face in a crevice — floor tiles 3 cm under a low
/// slab, whose own links to the slab already cover most of their hemisphere — was
/// credited with the far walls as well: row sums well above 1. Each face's share is now
/// bounded by what its own links leave (`bound_cluster_credit`); what the clusters
/// receive goes to the members with room for it, so the closed box still closes.
#[test]
fn faces_in_a_crevice_are_not_credited_through_clusters_with_more_than_they_see() {
    let mut b = Builder::new();
    for (q, rho, e) in tiled_box_quads(8) {
        let m = b.material(rho, e);
        b.poly(m, &q);
    }
    let slab = b.material(Rgb::splat(0.5), Rgb::ZERO);
    b.cuboid(slab, Vec3::new(0.3, 0.03, 0.3), Vec3::new(0.7, 0.05, 0.7));
    let scene = b.build();
    let o = hierarchical(
        &scene,
        MeshSettings::MaxElementSize(1.0 / 8.0),
        Some(BOX_THRESHOLD),
    );
    let h = stats(&o);
    assert!(h.clusters > 1, "the cluster tree is used: {h:?}");
    let (worst, at) = o
        .row_sums
        .iter()
        .enumerate()
        .map(|(e, &r)| (r, e))
        .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a });
    let over: f64 = (o.row_sums.iter().zip(&o.system.area))
        .filter(|(r, _)| **r > 1.01)
        .map(|(_, a)| a)
        .sum();
    eprintln!(
        "largest row sum {worst:.4} (element {at} at {:?}); area over 1.01: {over:.4} m²",
        o.mesh.element_centroid[at]
    );
    // Measured when written: without the bound 1.211 and 2.53 m² over 1.01 (of 6.35 m²);
    // with it 1.039 and 0.69 m². Not yet the 1.01 for every element: the bound
    // is per face and direction-blind (see `bound_cluster_credit`).
    assert!(worst < 1.06, "row sum {worst} at element {at}");
    assert!(over < 1.0, "{over} m² of leaves with row sums above 1.01");
    assert_outcome_closes("crevice box", &o, 0.012);
}

/// The hierarchy and its solution do not depend on the number of threads.
#[test]
fn hierarchical_results_do_not_depend_on_the_thread_count() {
    let scene = cornell_box();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| hierarchical(&scene, MeshSettings::TargetElements(4000), None))
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(stats(&a), stats(&b));
    assert_eq!(a.solution.radiosity, b.solution.radiosity);
}

/// Issue 16: the hierarchical solver on 2 and 3 ranks (threads of this process standing in
/// for MPI's), which deal its link factors out round robin, gives every rank the single
/// process's hierarchy, solution, row sums and residual history bit for bit: on the
/// Cornell box (one flat root, element links) and on a tiled box of 384 faces (a cluster
/// tree, Monte Carlo cluster links).
#[test]
fn hierarchical_on_several_ranks_is_bit_identical_to_the_single_process() {
    use radiosity::distribute::threads::run_ranks;
    use radiosity::distribute::Communicator;
    let cases = [
        (cornell_box(), MeshSettings::TargetElements(600), None),
        (
            tiled_box(8),
            MeshSettings::MaxElementSize(1.0 / 8.0),
            Some(BOX_THRESHOLD),
        ),
    ];
    for (k, (scene, mesh, threshold)) in cases.iter().enumerate() {
        let cfg = config(*mesh, SolverKind::Hierarchical, *threshold);
        let one = pipeline::solve(scene, &cfg, &Silent).unwrap();
        assert!(stats(&one).links > 100, "case {k}: {:?}", stats(&one));
        if k == 1 {
            assert!(stats(&one).clusters > 1, "case {k} must be clustered");
        }
        for ranks in [2, 3] {
            let outs = run_ranks(ranks, |c| {
                let o = pipeline::solve_on(scene, &cfg, &Silent, c).unwrap();
                (o, c.bytes_sent())
            });
            for (r, (o, sent)) in outs.iter().enumerate() {
                let at = format!("case {k}, {ranks} ranks, rank {r}");
                assert_eq!(stats(o), stats(&one), "{at}");
                assert_eq!(o.solution, one.solution, "{at}");
                assert_eq!(o.row_sums, one.row_sums, "{at}");
                assert_eq!(o.history, one.history, "{at}");
                // Its share of the factors went to every other rank.
                assert!(*sent > 0, "{at}: nothing sent");
            }
        }
    }
}

/// The uniform Jacobi solver is the default while the dense F fits the memory budget
/// (issue 12: accuracy first, a finer request never worse); the hierarchical one beyond.
#[test]
fn hierarchical_is_the_default_only_for_many_faces_or_where_the_matrix_does_not_fit() {
    use pipeline::{default_solver, HIERARCHICAL_ABOVE_ELEMENTS as N};
    use radiosity::formfactor::FormFactorMatrix;
    let scene = cornell_box();
    let budget = pipeline::DEFAULT_MEMORY_BUDGET;
    // The constant is the largest mesh whose matrix fits the default budget.
    assert!(FormFactorMatrix::bytes(N) <= budget as u128);
    assert!(FormFactorMatrix::bytes(N + 1) > budget as u128);
    let pick = |m| default_solver(&scene, m, budget).unwrap();
    assert_eq!(pick(MeshSettings::TargetElements(4000)), SolverKind::Jacobi);
    // 16 000 elements (1 GiB) stay uniform: the hierarchical solver was the default
    // there and was 5 % off the path tracer on two_rooms where Jacobi is 1.5 %.
    assert_eq!(
        pick(MeshSettings::TargetElements(16_000)),
        SolverKind::Jacobi
    );
    assert_eq!(
        pick(MeshSettings::TargetElements(2 * N)),
        SolverKind::Hierarchical
    );
    // By element size the count is the mesh's: 2 mm elements tile its 1.9 m² ~500 000
    // times; 10 mm ones ~20 000 times, which fits.
    assert_eq!(
        pick(MeshSettings::MaxElementSize(0.002)),
        SolverKind::Hierarchical
    );
    assert_eq!(pick(MeshSettings::MaxElementSize(0.01)), SolverKind::Jacobi);
    // Scenes of many faces: hierarchical whatever the mesh.
    let mut b = common::Builder::new();
    let white = b.material(Rgb::splat(0.5), Rgb::ZERO);
    let light = b.material(Rgb::splat(0.5), Rgb::splat(1.0));
    b.room(white, Vec3::new(2.0, 2.0, 2.0));
    b.panel_down(light, Vec3::new(1.0, 1.99, 1.0), 0.25);
    b.sphere(white, Vec3::new(1.0, 0.5, 1.0), 0.3, 200, 60);
    let many = b.build();
    assert!(many.geometry().faces.len() > pipeline::HIERARCHICAL_ABOVE_FACES);
    assert_eq!(
        default_solver(&many, MeshSettings::TargetElements(100), budget).unwrap(),
        SolverKind::Hierarchical
    );
    // A small mesh whose matrix does not fit a tiny budget.
    let tiny = default_solver(&scene, MeshSettings::TargetElements(1000), 1 << 20).unwrap();
    assert_eq!(tiny, SolverKind::Hierarchical);
}

/// CIE 171:2006 case 5.8 with the hierarchical solver: a 4 m cube of reflectance ρ with
/// an isotropic 10 000 lm point source at its centre; the area-weighted mean illuminance
/// is Φ / (S (1 − ρ)) (the luminaires' direct light integrated over every element the
/// solver makes, then interreflected over its links), within 1 %; the hierarchical
/// solution agrees with the uniform one.
#[test]
fn luminaire_interreflection_in_a_cube_matches_the_closed_form() {
    use radiosity::photometry::luminaire::LuminousOpening;
    use radiosity::scene::LuminaireDesc;
    let (flux, side) = (10_000.0, 4.0);
    let s = 6.0 * side * side;
    for rho in [0.2, 0.8] {
        let mut b = Builder::new();
        let m = b.material(Rgb::splat(rho), Rgb::ZERO);
        b.room(m, Vec3::splat(side));
        let mut d = b.desc();
        let data = isotropic(flux, LuminousOpening::POINT);
        d.luminaires.push(LuminaireDesc::new(
            std::sync::Arc::new(data),
            Vec3::splat(side / 2.0),
        ));
        let scene = Scene::build(&d).unwrap();
        let o = hierarchical(&scene, MeshSettings::MaxElementSize(0.5), None);
        let k = radiosity::math::photometry::WHITE_EFFICACY_LM_PER_W;
        let area = &o.mesh.element_area;
        let total: f64 = (0..area.len())
            .map(|e| area[e] * o.solution.irradiance[e].0[1] * k)
            .sum();
        let mean = total / s;
        let expect = flux / (s * (1.0 - rho));
        let err = (mean - expect).abs() / expect;
        eprintln!("hierarchical CIE 171 5.8 ρ = {rho}: mean {mean:.2} lx, exact {expect:.2}, error {err:.2e}");
        assert!(err < 0.01, "ρ = {rho}: {err}");
    }
}
