//! `radiosity viewfactors`: the view factor matrix between faces or groups, its errors and
//! report. Also what `radiosity heat` shares: loading a mesh for view factors and
//! computing them with a progress bar.

use super::{check_output_paths, Outputs};
use crate::args::{EnforceArg, OcclusionArg, SceneArgs, ViewFactorArgs, ViewFactorOptions};
use crate::progress::Reporter;
use anyhow::{bail, Context, Result};
use radiosity::geometry::{FaceId, Geometry};
use radiosity::pipeline::{Observer, Phase};
use radiosity::scene::Scene;
use radiosity::viewfactor::{
    self, ComputeStats, Occlusion, Options, ViewFactors, VisibilityOptions,
};
use radiosity_io::matrix::{self, CsrRef, MatrixFormat};
use std::time::Instant;

/// Dense outputs larger than this are refused (use a sparse format).
const DENSE_LIMIT_BYTES: u64 = 8 << 30;

/// A mesh ready for view factors: rows are its faces (or their elements).
pub struct Prepared {
    /// The faces the matrix is between (the scene's, or their subdivision).
    pub geometry: Geometry,
    /// The scene face each row came from.
    pub parent: Vec<FaceId>,
    /// The group (object name) of each row.
    pub group: Vec<String>,
}

/// Load the mesh, check it, and subdivide it if asked.
pub fn prepare(args: &SceneArgs, opts: &ViewFactorOptions, rep: &Reporter) -> Result<Prepared> {
    let t = Instant::now();
    let loaded = crate::load::scene(
        args.scene.as_deref(),
        args.units.metres(),
        args.allow_outside_paths,
        // View factors (and heat, which loads through here) use the geometry only.
        crate::load::Materials::Ignored,
        &radiosity::photometry::Convention::RADIANCE,
    )?;
    let desc = loaded.desc;
    desc.warnings.iter().for_each(|w| eprintln!("warning: {w}"));
    let scene = Scene::build_geometry(&desc)?;
    scene.warnings()[desc.warnings.len()..]
        .iter()
        .for_each(|w| eprintln!("warning: {w}"));
    let conflicts = viewfactor::orientation_conflicts(scene.geometry());
    if let Some(&(a, b)) = conflicts.first() {
        bail!(
            "inconsistent normals: faces defined at {} and {} share an edge but are wound the \
             same way along it, so one of them faces the other way ({} such pairs). View \
             factors depend on which side faces where: fix the winding (counter-clockwise seen \
             from the side that radiates)",
            scene.face_source(a),
            scene.face_source(b),
            conflicts.len()
        );
    }
    let (geometry, parent) = match opts.max_face_size {
        None => (
            scene.geometry().clone(),
            (0..scene.geometry().faces.len() as u32)
                .map(FaceId)
                .collect(),
        ),
        Some(l) => {
            if !(l > 0.0 && l.is_finite()) {
                bail!("--max-face-size {l} must be a positive length");
            }
            viewfactor::subdivide(scene.geometry(), l * desc.metres_per_unit)?
        }
    };
    let group = parent
        .iter()
        .map(|&f| scene.face_object_name(f).to_string())
        .collect();
    rep.record("load", t.elapsed());
    eprintln!(
        "mesh: {} faces{}, total area {:.6} m²",
        geometry.faces.len(),
        if opts.max_face_size.is_some() {
            format!(" (from {} input faces)", scene.geometry().faces.len())
        } else {
            String::new()
        },
        geometry.total_area()
    );
    Ok(Prepared {
        geometry,
        parent,
        group,
    })
}

/// Library options from the flags.
pub fn options(opts: &ViewFactorOptions) -> Options {
    Options {
        tolerance: opts.tolerance,
        occlusion: match opts.occlusion {
            OcclusionArg::Auto => Occlusion::Auto,
            OcclusionArg::Always => Occlusion::Always,
            OcclusionArg::Never => Occlusion::Never,
        },
        visibility: VisibilityOptions {
            target_error: opts.visibility_error,
            max_samples: opts.max_rays,
            ..VisibilityOptions::default()
        },
        seed: opts.seed,
    }
}

/// A correction applied by `--enforce`: its name and what it changed.
pub struct Enforced {
    pub name: &'static str,
    pub change: radiosity::viewfactor::Change,
}

/// Compute the matrix with a progress bar, then apply the corrections asked for.
pub fn compute(
    p: &Prepared,
    opts: &ViewFactorOptions,
    rep: &Reporter,
) -> Result<(ViewFactors, ComputeStats, Option<Enforced>)> {
    let n = p.geometry.faces.len() as u64;
    let t = Instant::now();
    rep.begin(Phase::ViewFactors, Some(n * n.saturating_sub(1) / 2));
    let res = viewfactor::compute(&p.geometry, &options(opts), &|done, _| {
        rep.advance(Phase::ViewFactors, done)
    });
    rep.end(Phase::ViewFactors, t.elapsed());
    let (mut vf, st) = res?;
    let area_pairs: u64 = st.area_pairs.iter().sum();
    eprintln!(
        "pairs: {} ({} zero by orientation, {} contour integrals, {} area rules of order 2–6: {:?}){}",
        st.pairs,
        st.zero_pairs,
        st.contour_pairs,
        area_pairs,
        &st.area_pairs[2..],
        if st.occlusion_sampled {
            format!(
                "; visibility sampled: {} rays, {} pairs partly and {} fully blocked",
                st.rays, st.partial_pairs, st.blocked_pairs
            )
        } else {
            "; no face can block another: no visibility needed".into()
        }
    );
    let mut enforce = opts.enforce.clone();
    enforce.dedup();
    let mut enforced = None;
    if enforce.contains(&EnforceArg::Closure) {
        let r = vf.report();
        if r.closure_error_max > 0.05 {
            eprintln!(
                "warning: --enforce closure on a mesh whose row sums reach {:.4}–{:.4}: it \
                 looks open (or not watertight), and forcing every row sum to 1 then puts \
                 energy where none arrives",
                r.row_sum_min, r.row_sum_max
            );
        }
        let ch = vf.enforce_closure()?;
        eprintln!(
            "enforced closure (and reciprocity): largest change {:.3e} ({:.3e} relative), \
             Frobenius {:.3e} relative; |1 − row sum| {:.3e} → {:.3e}{}",
            ch.max_abs,
            ch.max_rel,
            ch.frobenius_rel,
            ch.closure_before,
            ch.closure_after,
            if ch.clamped > 0 {
                format!(", {} entries clamped at 0", ch.clamped)
            } else {
                String::new()
            }
        );
        enforced = Some(Enforced {
            name: "closure",
            change: ch,
        });
    } else if enforce.contains(&EnforceArg::Reciprocity) {
        let ch = vf.enforce_reciprocity();
        eprintln!(
            "enforced reciprocity: largest change {:.3e} ({:.3e} relative)",
            ch.max_abs, ch.max_rel
        );
        enforced = Some(Enforced {
            name: "reciprocity",
            change: ch,
        });
    }
    Ok((vf, st, enforced))
}

/// Group index per row for `--groups`, and the group names, or None for faces.
fn groups_of(p: &Prepared, names: &[String]) -> Result<Option<(Vec<u32>, Vec<String>)>> {
    if names.is_empty() {
        return Ok(None);
    }
    let mut all: Vec<String> = Vec::new();
    for g in &p.group {
        if !all.contains(g) {
            all.push(g.clone());
        }
    }
    let chosen: Vec<String> = if names.len() == 1 && names[0] == "all" {
        all.clone()
    } else {
        for (k, n) in names.iter().enumerate() {
            if names[..k].contains(n) {
                bail!("--groups: '{n}' is listed twice");
            }
            if !all.contains(n) {
                bail!(
                    "--groups: no object is named '{n}'; the mesh has {}: {}",
                    all.len(),
                    all.iter()
                        .take(20)
                        .map(|s| format!("'{s}'"))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
        }
        names.to_vec()
    };
    // Rows of unlisted objects go to a last group "(other)", so that row sums stay whole.
    let other = chosen.len() as u32;
    let idx: Vec<u32> = p
        .group
        .iter()
        .map(|g| {
            chosen
                .iter()
                .position(|c| c == g)
                .map_or(other, |k| k as u32)
        })
        .collect();
    let mut out = chosen;
    if idx.contains(&other) {
        out.push("(other)".into());
    }
    Ok(Some((idx, out)))
}

pub fn run(args: &ViewFactorArgs) -> Result<()> {
    let format = MatrixFormat::from_path(&args.output).with_context(|| {
        format!(
            "{}: unknown matrix format; use .csv or .npy (dense), .mtx or .npz (sparse)",
            args.output.display()
        )
    })?;
    let err_format = match &args.errors {
        Some(p) => Some(MatrixFormat::from_path(p).with_context(|| {
            format!(
                "{}: unknown matrix format; use .csv, .npy, .mtx or .npz",
                p.display()
            )
        })?),
        None => None,
    };
    let outputs: Vec<&std::path::Path> = [
        Some(&args.output),
        args.errors.as_ref(),
        args.report.as_ref(),
        args.rows.as_ref(),
    ]
    .into_iter()
    .flatten()
    .map(|p| p.as_path())
    .collect();
    check_output_paths(&outputs)?;
    let rep = Reporter::new(false);
    let start = Instant::now();
    let prepared = prepare(&args.scene, &args.vf, &rep)?;
    let grouping = groups_of(&prepared, &args.groups)?;
    // Refuse a dense file that would be huge before spending the time.
    let n_out = grouping
        .as_ref()
        .map_or(prepared.geometry.faces.len(), |g| g.1.len());
    for (f, path) in [
        (Some(format), Some(&args.output)),
        (err_format, args.errors.as_ref()),
    ] {
        let Some(path) = path else { continue };
        if let Some(f) = f {
            if !f.is_sparse() && (n_out as u64).pow(2) * 8 > DENSE_LIMIT_BYTES {
                bail!(
                    "{}: a dense {} matrix of {n_out} rows would take {:.1} GiB; write .mtx or .npz (sparse) instead",
                    path.display(),
                    f.name(),
                    (n_out as f64).powi(2) * 8.0 / (1u64 << 30) as f64
                );
            }
        }
    }
    let (face_vf, stats, enforced) = compute(&prepared, &args.vf, &rep)?;
    let (vf, names) = match &grouping {
        Some((idx, names)) => (face_vf.grouped(idx, names.len())?, names.clone()),
        None => (face_vf, prepared.group.clone()),
    };
    let report = vf.report();
    // The error estimates are the computation's; a correction moves entries by up to its
    // largest change on top of them, and the line says so.
    let corrected = match &enforced {
        Some(e) => format!(
            " (estimated before --enforce {}, which changed entries by up to {:.3e})",
            e.name, e.change.max_abs
        ),
        None => String::new(),
    };
    eprintln!(
        "{}: {} rows, {} non-zero; row sums {:.9}–{:.9} (largest |1 − Σ| {:.3e}), reciprocity error {:.3e}, largest entry error {:.3e}, largest row-sum error {:.3e}{corrected}",
        if grouping.is_some() { "groups" } else { "faces" },
        report.faces,
        report.nnz,
        // + 0.0: a row sum of −0 (an empty row's sum of signed zeros) prints as 0.
        report.row_sum_min + 0.0,
        report.row_sum_max + 0.0,
        report.closure_error_max,
        report.reciprocity_error,
        report.entry_error_max,
        report.row_sum_error_max
    );
    let t = Instant::now();
    let (indptr, indices, values, errors) = vf.csr();
    let comment = vec![
        "radiosity view factors F_ij (dimensionless): row i = emitter, column j = receiver"
            .to_string(),
        format!(
            "{} rows ({})",
            vf.len(),
            if grouping.is_some() {
                "groups"
            } else {
                "faces, input order"
            }
        ),
    ];
    let m = CsrRef {
        rows: vf.len(),
        cols: vf.len(),
        indptr,
        indices,
        data: values,
    };
    // All or nothing: every file staged beside its target, then all renamed into place.
    let mut out = Outputs::new();
    out.with(&args.output, |w| {
        matrix::write_matrix(w, format, &m, &comment)
    })?;
    if let (Some(p), Some(f)) = (&args.errors, err_format) {
        let e: Vec<f64> = errors.iter().map(|&x| x as f64).collect();
        let m = CsrRef { data: &e, ..m };
        let mut c = comment.clone();
        c[0] = "estimated absolute error of each F_ij (dimensionless)".into();
        out.with(p, |w| matrix::write_matrix(w, f, &m, &c))?;
    }
    if let Some(p) = &args.rows {
        let mut s = String::from("index,group,input_face,area_m2,row_sum,row_sum_error\n");
        for i in 0..vf.len() {
            let err: f64 = vf.row_errors(i).iter().map(|&e| e as f64).sum();
            // The input face a row came from (empty for groups).
            let face = match &grouping {
                Some(_) => String::new(),
                None => prepared.parent[i].0.to_string(),
            };
            s.push_str(&format!(
                "{i},{},{face},{},{},{}\n",
                csv_field(&names[i]),
                vf.areas()[i],
                vf.row_sum(i),
                err
            ));
        }
        out.bytes(p, s.as_bytes())?;
    }
    if let Some(p) = &args.report {
        let json = serde_json::json!({
            "rows": vf.len(),
            "grouped": grouping.is_some(),
            "names": names,
            "areas_m2": vf.areas(),
            "nnz": report.nnz,
            "row_sum_min": report.row_sum_min,
            "row_sum_max": report.row_sum_max,
            "row_sum_area_mean": report.row_sum_area_mean,
            "closure_error_max": report.closure_error_max,
            "reciprocity_error": report.reciprocity_error,
            "entry_error_max": report.entry_error_max,
            "row_sum_error_max": report.row_sum_error_max,
            "errors_are_before_enforce": enforced.is_some(),
            "enforced": enforced.as_ref().map(|e| serde_json::json!({
                "correction": e.name,
                "max_abs_change": e.change.max_abs,
                "max_rel_change": e.change.max_rel,
                "frobenius_rel_change": e.change.frobenius_rel,
                "closure_error_before": e.change.closure_before,
                "closure_error_after": e.change.closure_after,
                "clamped_entries": e.change.clamped,
            })),
            "pairs": stats.pairs,
            "zero_pairs": stats.zero_pairs,
            "contour_pairs": stats.contour_pairs,
            "area_pairs_by_order": stats.area_pairs,
            "occlusion_sampled": stats.occlusion_sampled,
            "rays": stats.rays,
            "partial_pairs": stats.partial_pairs,
            "blocked_pairs": stats.blocked_pairs,
            "tolerance": args.vf.tolerance,
            "visibility_error": args.vf.visibility_error,
            "threads": rayon::current_num_threads(),
            "wall_seconds": start.elapsed().as_secs_f64(),
            "peak_rss_bytes": crate::alloc::process_peak_rss(),
            "phases": rep.phases().iter().map(|p| serde_json::json!({
                "name": p.name, "seconds": p.seconds, "peak_heap_bytes": p.peak_heap_bytes
            })).collect::<Vec<_>>(),
        });
        let mut text = serde_json::to_string_pretty(&json)?;
        text.push('\n');
        out.bytes(p, text.as_bytes())?;
    }
    let written = out.commit()?;
    rep.record("write", t.elapsed());
    for p in written {
        if p == args.output {
            eprintln!("wrote {} ({})", p.display(), format.name());
        } else {
            eprintln!("wrote {}", p.display());
        }
    }
    Ok(())
}

/// A CSV field, quoted when it needs to be.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}
