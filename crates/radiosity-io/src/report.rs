//! Per-element CSV and the JSON summary of a solve. Columns and keys, with units, are
//! documented in `docs/output.md`.

use radiosity::geometry::{FaceId, Mesh};
use radiosity::math::photometry;
use radiosity::pipeline::{Config, Outcome};
use radiosity::scene::Scene;
use radiosity::solve::Solution;
use radiosity::{Error, ErrorKind, Rgb};
use serde::Serialize;
use std::io::Write;

/// Time and peak heap memory of one phase.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PhaseTiming {
    /// Phase name (`load`, `mesh`, `form_factors`, `solve`, `row_sums`, `render`, ...).
    pub name: String,
    /// Wall time, seconds.
    pub seconds: f64,
    /// Largest heap use during the phase, bytes.
    pub peak_heap_bytes: u64,
}

/// The CSV header line (without newline).
pub const CSV_HEADER: &str =
    "element,object,face,source,area_m2,centroid_x_m,centroid_y_m,centroid_z_m,\
normal_x,normal_y,normal_z,irradiance_r_w_m2,irradiance_g_w_m2,irradiance_b_w_m2,\
radiosity_r_w_m2,radiosity_g_w_m2,radiosity_b_w_m2";

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Write one line per element. Numbers use the shortest representation that reads back
/// exactly, so the file is the same, byte for byte, whenever the solution is.
pub fn write_csv(
    scene: &Scene,
    mesh: &Mesh,
    solution: &Solution,
    out: &mut impl Write,
) -> radiosity::Result<()> {
    let io = |e: std::io::Error| Error::new(ErrorKind::Io, format!("writing CSV: {e}"));
    writeln!(out, "{CSV_HEADER}").map_err(io)?;
    for e in 0..mesh.len() {
        let f: FaceId = mesh.element_face[e];
        let c = mesh.element_centroid[e];
        let n = mesh.element_normal[e];
        let h = solution.irradiance[e].0;
        let b = solution.radiosity[e].0;
        let side = if scene.face_is_back_side(f) {
            " (back)"
        } else {
            ""
        };
        writeln!(
            out,
            "{e},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            csv_field(&format!("{}{side}", scene.face_object_name(f))),
            scene.face_input_index(f) + 1,
            csv_field(&scene.face_source(f).to_string()),
            mesh.element_area[e],
            c.x,
            c.y,
            c.z,
            n.x,
            n.y,
            n.z,
            h[0],
            h[1],
            h[2],
            b[0],
            b[1],
            b[2]
        )
        .map_err(io)?;
    }
    Ok(())
}

fn rgb(v: Rgb) -> [f64; 3] {
    v.0
}

/// The JSON summary of a solve.
pub fn summary_json(
    scene: &Scene,
    config: &Config,
    o: &Outcome,
    phases: &[PhaseTiming],
    total_seconds: f64,
    peak_rss_bytes: Option<u64>,
    threads: usize,
) -> serde_json::Value {
    let st = &o.form_factor_stats;
    let e = &o.energy;
    let last = o.history.last();
    let mut per_object: std::collections::BTreeMap<String, [f64; 3]> = Default::default();
    for i in 0..o.mesh.len() {
        let name = scene.face_object_name(o.mesh.element_face[i]).to_string();
        let p = o.solution.radiosity[i] * o.mesh.element_area[i];
        let entry = per_object.entry(name).or_insert([0.0; 3]);
        for (e, v) in entry.iter_mut().zip(p.0) {
            *e += v;
        }
    }
    let method = config.form_factor_name();
    let method_params = match config.form_factors {
        // The hierarchical solver has no F: each link carries its own factor.
        _ if config.solver == radiosity::solve::SolverKind::Hierarchical => serde_json::json!({}),
        radiosity::formfactor::Method::Hemicube {
            resolution,
            points,
            near_field,
        } => {
            serde_json::json!({ "resolution": resolution, "points_per_axis": points, "near_field_k": near_field })
        }
        radiosity::formfactor::Method::RayCast {
            samples,
            seed,
            near_field,
        } => {
            serde_json::json!({ "rays_per_pair": samples, "seed": seed, "near_field_k": near_field })
        }
    };
    serde_json::json!({
        "format": "radiosity-summary",
        "version": 2,
        "elements": o.mesh.len(),
        "faces": scene.geometry().faces.len(),
        "surfaces": scene.geometry().surfaces.len(),
        "total_area_m2": o.mesh.total_area(),
        "emitted_w": rgb(e.emitted),
        "emitted_lm": photometry::photometric(e.emitted, photometry::WHITE_EFFICACY_LM_PER_W),
        "absorbed_w": rgb(e.absorbed),
        "undelivered_w": rgb(e.undelivered),
        "reciprocity_residual_check": e.check_error,
        "self_check": &o.self_check,
        "radiosity_power_by_object_w": per_object,
        "form_factors": {
            "method": method,
            "parameters": method_params,
            "matrix_stored": o.matrix_stored,
            "reciprocity_error": st.reciprocity_error,
            "row_sum_min": st.row_sum_min,
            "row_sum_max": st.row_sum_max,
            "row_sum_mean": st.row_sum_mean,
            "row_sum_area_weighted_mean": st.row_sum_area_mean,
        },
        "solver": {
            "name": config.solver.name(),
            "tolerance": config.stop.tolerance,
            "max_iterations": config.stop.max_iterations,
            "iterations": last.map(|p| p.iteration).unwrap_or(0),
            "residual": last.map(|p| p.residual),
            "converged": last.map(|p| p.residual < config.stop.tolerance).unwrap_or(true),
            "residual_history": o.history.iter().map(|p| p.residual).collect::<Vec<_>>(),
        },
        "hierarchy": o.hierarchy.map(|h| serde_json::json!({
            "nodes": h.nodes,
            "clusters": h.clusters,
            "leaves": h.leaves,
            "links": h.links,
            "refinement_passes": h.passes,
            "memory_bytes": h.memory_bytes,
            "threshold_w_m2": h.threshold,
        })),
        "timing": {
            "total_seconds": total_seconds,
            "threads": threads,
            "phases": phases,
            "peak_rss_bytes": peak_rss_bytes,
        },
        "warnings": scene.warnings().iter().map(|w| w.to_string()).collect::<Vec<_>>(),
    })
}
