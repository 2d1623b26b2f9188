//! View factors between the faces of a scene, as a product for radiative heat transfer:
//! exact unoccluded factors (contour integrals and error-controlled area quadrature),
//! partial occlusion by sampled visibility, every entry with an estimated error, a report
//! of reciprocity and closure, and a documented least-squares correction.
//!
//! View factor `F_ij` (dimensionless, 0..1): the fraction of the diffuse energy leaving
//! face i that reaches face j directly. Reciprocity: `A_i F_ij = A_j F_ji` (m²). In a
//! closed enclosure each row sums to 1.
//!
//! [`compute`] fills the matrix between the faces of a [`Geometry`]:
//!
//! * **Unoccluded factors, error-controlled.** Each unordered pair is computed once (so
//!   `A_i F_ij = A_j F_ji` holds to rounding) and is exactly 0 when the faces are coplanar
//!   or one lies behind the other. Pairs that are close for their size — `(R_i + R_j) / d
//!   ≥ 0.6` with R the faces' radii about their centroids and d the centroid distance —
//!   shared edges and vertices, and pairs partly behind each other's plane get the exact
//!   contour integral ([`crate::formfactor::contour`]). The others get a product of
//!   n × n-point Gauss rules over both faces, the order rising from a start set by the
//!   ratio until two successive orders agree within the relative `tolerance`; the
//!   entry's error estimate is that difference (the lower order's error, in practice a
//!   bound on the higher order's), but never less than `tolerance × F_ij`. Past order 6
//!   the contour integral is used.
//! * **Occlusion, partial.** When some face could block a pair (the scene is not convex;
//!   [`Occlusion::Auto`]), the kernel-weighted visible fraction `V ∈ [0, 1]` is estimated
//!   from rays between stratified points on the two faces, in batches, until its standard
//!   error is below [`VisibilityOptions::target_error`] or the sample budget is spent;
//!   `F_ij = V · F_ij(unoccluded)`, so `F_occluded ≤ F_unoccluded` always holds. The
//!   entry's error adds `F_unoccluded ·` (standard error of V) to the quadrature error.
//!   Results depend on the seed, never on the number of threads.

mod enforce;
pub(crate) mod pair;

pub use enforce::Change;

use crate::accel::Bvh;
use crate::error::{Error, ErrorKind, Result};
use crate::geometry::Geometry;
use pair::{PairKind, Poly, Rules, Unoccluded, Visibility};

/// A sparse view factor matrix in compressed rows (CSR), with an error per entry.
///
/// Row i holds the faces j with `F_ij > 0`, in increasing j. Entries not stored are zero
/// (coplanar faces, faces behind each other, fully blocked pairs).
#[derive(Clone, Debug, PartialEq)]
pub struct ViewFactors {
    areas: Vec<f64>,
    indptr: Vec<usize>,
    indices: Vec<u32>,
    values: Vec<f64>,
    errors: Vec<f32>,
}

impl ViewFactors {
    /// Build from compressed rows, checked: `areas` (m², > 0, one per face),
    /// `indptr` (length n + 1, non-decreasing, from 0 to the entry count), `indices`
    /// (strictly increasing within a row, < n), `values` (`F_ij`, finite, in [0, 1]) and
    /// `errors` (estimated absolute error of each `F_ij`, ≥ 0).
    pub fn from_csr(
        areas: Vec<f64>,
        indptr: Vec<usize>,
        indices: Vec<u32>,
        values: Vec<f64>,
        errors: Vec<f32>,
    ) -> Result<ViewFactors> {
        let n = areas.len();
        let bad = |m: String| Err(Error::new(ErrorKind::InvalidConfig, m));
        if indptr.len() != n + 1 || indptr[0] != 0 || indptr[n] != indices.len() {
            return bad(format!(
                "view factor rows: indptr must have {} entries from 0 to {}",
                n + 1,
                indices.len()
            ));
        }
        if values.len() != indices.len() || errors.len() != indices.len() {
            return bad("view factor rows: indices, values and errors differ in length".into());
        }
        if let Some(i) = areas.iter().position(|a| !(*a > 0.0) || !a.is_finite()) {
            return bad(format!("face {i}: area {} m² must be positive", areas[i]));
        }
        for i in 0..n {
            if indptr[i] > indptr[i + 1] {
                return bad(format!("view factor rows: indptr decreases at row {i}"));
            }
            let cols = &indices[indptr[i]..indptr[i + 1]];
            if cols.windows(2).any(|w| w[0] >= w[1]) || cols.iter().any(|&j| j as usize >= n) {
                return bad(format!(
                    "view factor row {i}: column indices must increase and be below {n}"
                ));
            }
        }
        if let Some(k) = values.iter().position(|v| !(*v >= 0.0 && *v <= 1.0 + 1e-9)) {
            return bad(format!(
                "view factor entry {k}: {} is outside [0, 1]",
                values[k]
            ));
        }
        if let Some(k) = errors.iter().position(|e| !(*e >= 0.0) || !e.is_finite()) {
            return bad(format!(
                "view factor entry {k}: error {} must be ≥ 0",
                errors[k]
            ));
        }
        Ok(ViewFactors {
            areas,
            indptr,
            indices,
            values,
            errors,
        })
    }

    /// Number of faces (rows and columns).
    pub fn len(&self) -> usize {
        self.areas.len()
    }
    /// True when there are no faces.
    pub fn is_empty(&self) -> bool {
        self.areas.is_empty()
    }
    /// Face areas, m².
    pub fn areas(&self) -> &[f64] {
        &self.areas
    }
    /// Number of stored (non-zero) entries.
    pub fn nnz(&self) -> usize {
        self.indices.len()
    }
    /// Row i: the columns j with `F_ij > 0` (increasing) and the values `F_ij`.
    pub fn row(&self, i: usize) -> (&[u32], &[f64]) {
        let r = self.indptr[i]..self.indptr[i + 1];
        (&self.indices[r.clone()], &self.values[r])
    }
    /// Estimated absolute errors of row i's entries, aligned with [`ViewFactors::row`].
    pub fn row_errors(&self, i: usize) -> &[f32] {
        &self.errors[self.indptr[i]..self.indptr[i + 1]]
    }
    /// `F_ij` (0 where not stored).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (cols, vals) = self.row(i);
        match cols.binary_search(&(j as u32)) {
            Ok(k) => vals[k],
            Err(_) => 0.0,
        }
    }
    /// Estimated absolute error of `F_ij` (0 where not stored).
    pub fn error(&self, i: usize, j: usize) -> f64 {
        let (cols, _) = self.row(i);
        match cols.binary_search(&(j as u32)) {
            Ok(k) => self.row_errors(i)[k] as f64,
            Err(_) => 0.0,
        }
    }
    /// `Σ_j F_ij`: 1 for a face inside a closed enclosure, less where energy escapes.
    pub fn row_sum(&self, i: usize) -> f64 {
        self.row(i).1.iter().sum()
    }
    /// The compressed rows: `(indptr, indices, values, errors)`.
    pub fn csr(&self) -> (&[usize], &[u32], &[f64], &[f32]) {
        (&self.indptr, &self.indices, &self.values, &self.errors)
    }
}

/// When to estimate occlusion.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Occlusion {
    /// Sample visibility unless no face can block any pair (every face has all of the
    /// scene on its front side, as inside a convex enclosure). The default.
    Auto,
    /// Always sample visibility.
    Always,
    /// Never: unoccluded factors.
    Never,
}

/// How visibility is sampled per pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VisibilityOptions {
    /// Strata per side and face: a batch is `strata²` rays (default 4, i.e. 16 rays).
    pub strata: usize,
    /// Batches always cast (default 4; at least 2, for an error estimate).
    pub min_batches: usize,
    /// Rays at most per pair (default 1024).
    pub max_samples: usize,
    /// Stop when the standard error of the visible fraction is below this (default 0.005,
    /// dimensionless).
    pub target_error: f64,
}

impl Default for VisibilityOptions {
    fn default() -> Self {
        VisibilityOptions {
            strata: 4,
            min_batches: 4,
            max_samples: 1024,
            target_error: 0.005,
        }
    }
}

/// Settings of [`compute`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Relative accuracy asked of each unoccluded entry (default 1e-9; 1e-12 ≤ t < 1).
    pub tolerance: f64,
    /// Occlusion handling (default [`Occlusion::Auto`]).
    pub occlusion: Occlusion,
    /// Visibility sampling.
    pub visibility: VisibilityOptions,
    /// Seed of the visibility samples (default 1).
    pub seed: u64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            tolerance: 1e-9,
            occlusion: Occlusion::Auto,
            visibility: VisibilityOptions::default(),
            seed: 1,
        }
    }
}

/// What [`compute`] did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ComputeStats {
    /// Unordered pairs considered, `n (n − 1) / 2`.
    pub pairs: u64,
    /// Pairs exactly 0 by orientation (coplanar, behind).
    pub zero_pairs: u64,
    /// Pairs by the contour integral.
    pub contour_pairs: u64,
    /// Pairs by area quadrature, by order (index = order).
    pub area_pairs: [u64; 7],
    /// Whether visibility was sampled.
    pub occlusion_sampled: bool,
    /// Rays cast for visibility.
    pub rays: u64,
    /// Pairs whose visibility was partial (some rays blocked, some not).
    pub partial_pairs: u64,
    /// Pairs found fully blocked (every ray blocked).
    pub blocked_pairs: u64,
}

fn check_options(o: &Options) -> Result<()> {
    let bad = |m: String| Err(Error::new(ErrorKind::InvalidConfig, m));
    if !(o.tolerance >= 1e-12 && o.tolerance < 1.0) {
        return bad(format!(
            "view factor tolerance {} must be in [1e-12, 1) (relative; typical 1e-9)",
            o.tolerance
        ));
    }
    let v = &o.visibility;
    if v.strata == 0 || v.strata > 64 {
        return bad(format!("visibility strata {} must be in 1..=64", v.strata));
    }
    if !(v.target_error >= 0.0 && v.target_error.is_finite()) {
        return bad(format!(
            "visibility target error {} must be finite and ≥ 0",
            v.target_error
        ));
    }
    if v.max_samples < v.strata * v.strata * 2 {
        return bad(format!(
            "visibility sample budget {} must allow at least two batches of {} rays",
            v.max_samples,
            v.strata * v.strata
        ));
    }
    Ok(())
}

/// True when no face can block a pair: every vertex of the scene is on or in front of
/// every face's plane (the inside of a convex enclosure, or a single convex object seen
/// from outside is not: its faces face away from each other and are 0 anyway).
pub fn is_unobstructed(geometry: &Geometry) -> bool {
    let scale = geometry.bounds().diagonal().max(f64::MIN_POSITIVE);
    let eps = 1e-9 * scale;
    geometry.faces.iter().all(|f| {
        let o = geometry.positions[f.vertices[0] as usize];
        geometry
            .positions
            .iter()
            .all(|p| (*p - o).dot(f.normal) >= -eps)
    })
}

/// The view factor matrix between all faces of `geometry` (m; faces as validated by
/// [`Scene::build`](crate::scene::Scene::build)). `progress(pairs_done, pairs_total)` is
/// called now and then, from worker threads.
pub fn compute(
    geometry: &Geometry,
    options: &Options,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<(ViewFactors, ComputeStats)> {
    check_options(options)?;
    let n = geometry.faces.len();
    if n > u32::MAX as usize {
        return Err(Error::new(ErrorKind::InvalidConfig, "too many faces"));
    }
    let polys: Vec<Poly> = (0..n)
        .map(|f| {
            let (p, k) = geometry.face_points(crate::geometry::FaceId(f as u32));
            Poly::new(&p[..k])
        })
        .collect();
    let rules = Rules::new(&polys);
    let unocc = Unoccluded {
        polys: &polys,
        rules: &rules,
        tolerance: options.tolerance,
    };
    let sample = match options.occlusion {
        Occlusion::Never => false,
        Occlusion::Always => true,
        Occlusion::Auto => !is_unobstructed(geometry),
    };
    let (tris, tri_face) = if sample {
        triangles(geometry)
    } else {
        (Vec::new(), Vec::new())
    };
    let bvh = Bvh::build(&tris);
    let vis = Visibility {
        bvh: &bvh,
        tri_face: &tri_face,
        polys: &polys,
        options: options.visibility,
        seed: options.seed,
    };
    let total = (n as u64) * (n.saturating_sub(1) as u64) / 2;
    let done = std::sync::atomic::AtomicU64::new(0);
    // Row i's upper part: (j, A_i F_ij in m², its error in m²) for j > i.
    let row = |i: usize| -> (Vec<(u32, f64, f32)>, ComputeStats) {
        let mut st = ComputeStats::default();
        let mut out = Vec::new();
        for j in i + 1..n {
            let (af, kind) = unocc.pair(i, j);
            match kind {
                PairKind::Zero => st.zero_pairs += 1,
                PairKind::Contour => st.contour_pairs += 1,
                PairKind::Area(k) => st.area_pairs[k as usize] += 1,
            }
            if af.value <= 0.0 {
                continue;
            }
            let (mut value, mut error) = (af.value, af.error);
            if sample {
                let (frac, se, rays) = vis.fraction(i, j);
                st.rays += rays as u64;
                if frac <= 0.0 && se == 0.0 {
                    st.blocked_pairs += 1;
                    continue;
                }
                if frac < 1.0 {
                    st.partial_pairs += 1;
                }
                error = error * frac + value * se;
                value *= frac;
            }
            out.push((j as u32, value, error as f32));
        }
        let pairs = (n - 1 - i) as u64;
        let d = done.fetch_add(pairs, std::sync::atomic::Ordering::Relaxed) + pairs;
        progress(d, total);
        (out, st)
    };
    #[cfg(feature = "parallel")]
    let rows: Vec<(UpperRow, ComputeStats)> = {
        use rayon::prelude::*;
        // panic_fuse: an unwinding from `progress` (a front end's cancellation) stops
        // the rows not yet started.
        (0..n)
            .into_par_iter()
            .with_max_len(1)
            .panic_fuse()
            .map(row)
            .collect()
    };
    #[cfg(not(feature = "parallel"))]
    let rows: Vec<(UpperRow, ComputeStats)> = (0..n).map(row).collect();

    let mut stats = ComputeStats {
        pairs: total,
        occlusion_sampled: sample,
        ..ComputeStats::default()
    };
    for (_, st) in &rows {
        stats.zero_pairs += st.zero_pairs;
        stats.contour_pairs += st.contour_pairs;
        for k in 0..7 {
            stats.area_pairs[k] += st.area_pairs[k];
        }
        stats.rays += st.rays;
        stats.partial_pairs += st.partial_pairs;
        stats.blocked_pairs += st.blocked_pairs;
    }
    let areas: Vec<f64> = polys.iter().map(|p| p.area).collect();
    let upper: Vec<Vec<(u32, f64, f32)>> = rows.into_iter().map(|(r, _)| r).collect();
    Ok((from_upper(areas, &upper), stats))
}

/// The faces of `geometry` split into a grid of elements no longer than `max_size` (m)
/// along an edge (as [`Mesh`](crate::geometry::Mesh) meshes for radiosity: shared edges
/// split alike), as a geometry of their own, with the face each element came from.
pub fn subdivide(
    geometry: &Geometry,
    max_size: f64,
) -> Result<(Geometry, Vec<crate::geometry::FaceId>)> {
    use crate::geometry::{ElementId, Face, Mesh, MeshSettings, Surface, SurfaceId};
    if !(max_size > 0.0 && max_size.is_finite()) {
        return Err(Error::new(
            ErrorKind::InvalidConfig,
            format!("the largest face size {max_size} m must be positive"),
        ));
    }
    let mesh = Mesh::build(geometry, MeshSettings::MaxElementSize(max_size))?;
    let mut faces = Vec::with_capacity(mesh.len());
    let mut surfaces: Vec<Surface> = geometry
        .surfaces
        .iter()
        .map(|_| Surface { faces: Vec::new() })
        .collect();
    for e in 0..mesh.len() {
        let parent = mesh.element_face[e];
        let surface: SurfaceId = geometry.faces[parent.index()].surface;
        let (_, k) = mesh.element_points(ElementId(e as u32));
        surfaces[surface.index()]
            .faces
            .push(crate::geometry::FaceId(e as u32));
        faces.push(Face {
            vertices: mesh.element_vertices[e],
            len: k as u8,
            surface,
            normal: mesh.element_normal[e],
            area: mesh.element_area[e],
            hidden: false,
        });
    }
    Ok((
        Geometry {
            positions: mesh.vertices.clone(),
            faces,
            surfaces,
            light_steps: Vec::new(),
        },
        mesh.element_face.clone(),
    ))
}

/// Pairs of faces with inconsistent normals: two faces that share an edge (and no other
/// face does) but run along it in the same direction, so that one of them is wound the
/// other way round (its normal flipped). Empty for a consistently oriented mesh.
pub fn orientation_conflicts(
    geometry: &Geometry,
) -> Vec<(crate::geometry::FaceId, crate::geometry::FaceId)> {
    use crate::geometry::FaceId;
    use std::collections::HashMap;
    // Undirected edge → (faces using it forwards, faces using it backwards).
    let mut edges: HashMap<(u32, u32), (Vec<u32>, Vec<u32>)> = HashMap::new();
    for (fi, f) in geometry.faces.iter().enumerate() {
        let idx = f.indices();
        for k in 0..idx.len() {
            let (a, b) = (idx[k], idx[(k + 1) % idx.len()]);
            let e = edges.entry((a.min(b), a.max(b))).or_default();
            if a < b {
                e.0.push(fi as u32);
            } else {
                e.1.push(fi as u32);
            }
        }
    }
    let mut out: Vec<(FaceId, FaceId)> = edges
        .values()
        .filter_map(|(fw, bw)| match (fw.as_slice(), bw.as_slice()) {
            ([a, b], []) | ([], [a, b]) => Some((FaceId(*a.min(b)), FaceId(*a.max(b)))),
            _ => None,
        })
        .collect();
    out.sort();
    out.dedup();
    out
}

/// Fan triangles of every face, and the face of each.
fn triangles(g: &Geometry) -> (Vec<[crate::math::Vec3; 3]>, Vec<u32>) {
    let mut tris = Vec::new();
    let mut face = Vec::new();
    for (fi, f) in g.faces.iter().enumerate() {
        let idx = f.indices();
        for k in 1..idx.len() - 1 {
            tris.push([
                g.positions[idx[0] as usize],
                g.positions[idx[k] as usize],
                g.positions[idx[k + 1] as usize],
            ]);
            face.push(fi as u32);
        }
    }
    (tris, face)
}

/// The full matrix from the upper triangle of `A_i F_ij` (m²) and errors (m²).
fn from_upper(areas: Vec<f64>, upper: &[Vec<(u32, f64, f32)>]) -> ViewFactors {
    let n = areas.len();
    let mut count = vec![0usize; n];
    for (i, r) in upper.iter().enumerate() {
        count[i] += r.len();
        for &(j, _, _) in r {
            count[j as usize] += 1;
        }
    }
    let mut indptr = vec![0usize; n + 1];
    for i in 0..n {
        indptr[i + 1] = indptr[i] + count[i];
    }
    let nnz = indptr[n];
    let mut indices = vec![0u32; nnz];
    let mut values = vec![0.0f64; nnz];
    let mut errors = vec![0.0f32; nnz];
    // Rows in runs of about equal entry counts, each run filled by one task (its own
    // slices of the arrays): first its rows' lower parts (columns < row), taken from the
    // upper parts of every earlier row in row order so that columns increase, then each
    // row's own upper part after its lower part. Every entry is written exactly as a
    // serial pass would write it, whatever the number of threads.
    let runs = row_runs(&indptr, 64);
    let mut parts = Vec::with_capacity(runs.len());
    let (mut idx_rest, mut val_rest, mut err_rest) =
        (&mut indices[..], &mut values[..], &mut errors[..]);
    for &(j0, j1) in &runs {
        let len = indptr[j1] - indptr[j0];
        let (a, b) = std::mem::take(&mut idx_rest).split_at_mut(len);
        let (c, d) = std::mem::take(&mut val_rest).split_at_mut(len);
        let (e, f) = std::mem::take(&mut err_rest).split_at_mut(len);
        idx_rest = b;
        val_rest = d;
        err_rest = f;
        parts.push((j0, j1, a, c, e));
    }
    let fill = |(j0, j1, idx, val, err): (usize, usize, &mut [u32], &mut [f64], &mut [f32])| {
        let base = indptr[j0];
        let mut cursor: Vec<usize> = (j0..j1).map(|j| indptr[j] - base).collect();
        // Only rows before j1 hold columns in [j0, j1) above their diagonal.
        for (i, r) in upper.iter().enumerate().take(j1) {
            let start = r.partition_point(|&(c, _, _)| (c as usize) < j0);
            for &(c, s, e) in &r[start..] {
                let c = c as usize;
                if c >= j1 {
                    break;
                }
                let k = cursor[c - j0];
                cursor[c - j0] += 1;
                idx[k] = i as u32;
                val[k] = (s / areas[c]).min(1.0);
                err[k] = (e as f64 / areas[c]) as f32;
            }
        }
        for i in j0..j1 {
            let r = &upper[i];
            let start = indptr[i + 1] - base - r.len();
            debug_assert_eq!(cursor[i - j0], start);
            for (k, &(j, s, e)) in r.iter().enumerate() {
                idx[start + k] = j;
                val[start + k] = (s / areas[i]).min(1.0);
                err[start + k] = (e as f64 / areas[i]) as f32;
            }
        }
    };
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        parts.into_par_iter().for_each(fill);
    }
    #[cfg(not(feature = "parallel"))]
    parts.into_iter().for_each(fill);
    ViewFactors {
        areas,
        indptr,
        indices,
        values,
        errors,
    }
}

/// Consecutive runs of rows `[j0, j1)` covering all rows, about `runs` of them, with
/// about equal numbers of entries (from the row pointers `indptr`).
fn row_runs(indptr: &[usize], runs: usize) -> Vec<(usize, usize)> {
    let n = indptr.len() - 1;
    let nnz = indptr[n];
    let per = nnz.div_ceil(runs.max(1)).max(1);
    let mut out = Vec::new();
    let mut j0 = 0;
    while j0 < n {
        // The first row end at or past the next share of entries.
        let goal = indptr[j0] + per;
        let j1 = indptr.partition_point(|&p| p < goal).clamp(j0 + 1, n);
        out.push((j0, j1));
        j0 = j1;
    }
    out
}

/// Reciprocity and closure of a matrix.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Report {
    /// Number of faces (or groups).
    pub faces: usize,
    /// Stored entries.
    pub nnz: usize,
    /// Smallest row sum `Σ_j F_ij`.
    pub row_sum_min: f64,
    /// Largest row sum.
    pub row_sum_max: f64,
    /// Area-weighted mean row sum (the fraction of all emitted energy that lands on a face).
    pub row_sum_area_mean: f64,
    /// Largest `|1 − Σ_j F_ij|` (the closure error, meaningful for a closed enclosure).
    pub closure_error_max: f64,
    /// Largest `|A_i F_ij − A_j F_ji|` relative to the largest `A_i F_ij`.
    pub reciprocity_error: f64,
    /// Largest estimated error of an entry.
    pub entry_error_max: f64,
    /// Largest estimated error of a row sum (the sum of the row's entry errors).
    pub row_sum_error_max: f64,
}

impl ViewFactors {
    /// Row sums, reciprocity and error estimates.
    pub fn report(&self) -> Report {
        let n = self.len();
        let mut r = Report {
            faces: n,
            nnz: self.nnz(),
            row_sum_min: f64::INFINITY,
            row_sum_max: f64::NEG_INFINITY,
            ..Report::default()
        };
        let total_area: f64 = self.areas.iter().sum();
        let mut max_af: f64 = 0.0;
        let mut max_diff: f64 = 0.0;
        // Each row's columns increase, so the entries (j, i) with i < j are met in row j
        // in increasing i while rows i are visited in order: one cursor per row finds
        // every mirror entry in linear time.
        let mut cursor: Vec<usize> = self.indptr[..n].to_vec();
        for i in 0..n {
            let s = self.row_sum(i);
            r.row_sum_min = r.row_sum_min.min(s);
            r.row_sum_max = r.row_sum_max.max(s);
            r.row_sum_area_mean += s * self.areas[i] / total_area;
            r.closure_error_max = r.closure_error_max.max((1.0 - s).abs());
            let errs = self.row_errors(i);
            r.entry_error_max = errs.iter().fold(r.entry_error_max, |m, &e| m.max(e as f64));
            r.row_sum_error_max = r
                .row_sum_error_max
                .max(errs.iter().map(|&e| e as f64).sum::<f64>());
            for k in self.indptr[i]..self.indptr[i + 1] {
                let j = self.indices[k] as usize;
                let a = self.areas[i] * self.values[k];
                max_af = max_af.max(a);
                if j < i {
                    continue; // met from row j already
                }
                // Skip entries of row j that have no mirror in an earlier row.
                let end = self.indptr[j + 1];
                while cursor[j] < end && (self.indices[cursor[j]] as usize) < i {
                    let c = cursor[j];
                    max_diff = max_diff.max(self.areas[j] * self.values[c]);
                    cursor[j] += 1;
                }
                let mirror = if cursor[j] < end && self.indices[cursor[j]] as usize == i {
                    let c = cursor[j];
                    cursor[j] += 1;
                    self.areas[j] * self.values[c]
                } else {
                    0.0
                };
                max_diff = max_diff.max((a - mirror).abs());
            }
        }
        // Lower entries of rows whose mirrors were never met.
        for j in 0..n {
            let end = self.indptr[j + 1];
            for c in cursor[j]..end {
                let i = self.indices[c] as usize;
                if i < j {
                    max_diff = max_diff.max(self.areas[j] * self.values[c]);
                }
            }
        }
        if n == 0 {
            r.row_sum_min = 0.0;
            r.row_sum_max = 0.0;
        }
        r.reciprocity_error = if max_af > 0.0 { max_diff / max_af } else { 0.0 };
        r
    }

    /// The matrix between groups of faces: `group[i]` is face i's group (< `groups`).
    /// `F_GH = Σ_{i∈G} A_i Σ_{j∈H} F_ij / A_G`; errors add the same way. Every group must
    /// have at least one face.
    pub fn grouped(&self, group: &[u32], groups: usize) -> Result<ViewFactors> {
        let n = self.len();
        if group.len() != n || group.iter().any(|&g| g as usize >= groups) {
            return Err(Error::new(
                ErrorKind::InvalidConfig,
                format!("a group index is needed for each of the {n} faces, below {groups}"),
            ));
        }
        let mut area = vec![0.0; groups];
        for (i, &g) in group.iter().enumerate() {
            area[g as usize] += self.areas[i];
        }
        if let Some(g) = area.iter().position(|a| !(*a > 0.0)) {
            return Err(Error::new(
                ErrorKind::InvalidConfig,
                format!("group {g} has no faces"),
            ));
        }
        let mut dense = vec![(0.0f64, 0.0f64); groups * groups];
        for i in 0..n {
            let g = group[i] as usize;
            let (cols, vals) = self.row(i);
            for ((&j, &f), &e) in cols.iter().zip(vals).zip(self.row_errors(i)) {
                let h = group[j as usize] as usize;
                let c = &mut dense[g * groups + h];
                c.0 += self.areas[i] * f;
                c.1 += self.areas[i] * e as f64;
            }
        }
        let mut indptr = vec![0];
        let (mut indices, mut values, mut errors) = (Vec::new(), Vec::new(), Vec::new());
        for g in 0..groups {
            for h in 0..groups {
                let (s, e) = dense[g * groups + h];
                if s > 0.0 {
                    indices.push(h as u32);
                    values.push((s / area[g]).min(1.0));
                    errors.push((e / area[g]) as f32);
                }
            }
            indptr.push(indices.len());
        }
        ViewFactors::from_csr(area, indptr, indices, values, errors)
    }
}

/// One row's entries right of the diagonal: (column j, F_ij, its estimated error).
type UpperRow = Vec<(u32, f64, f32)>;

#[cfg(test)]
mod tests;
