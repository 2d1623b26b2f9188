//! Form factors computed once and reused by the solves of several variants of a scene.
//!
//! The form factor matrix F depends on the geometry, the mesh and the form factor
//! method, never on reflectance or emission. Variants of one scene that change only what
//! the surfaces are made of (a light group dimmed, a wall repainted) can therefore share
//! one F: [`prepare`] computes it, [`super::solve_with`] solves a variant with it.
//!
//! Whether two variants share F is decided from the mesh each one actually builds, not
//! from what the variant changed: the default mesh is graded by the direct light
//! ([`crate::scene::grading`]), so a change of emission can move element edges, and a
//! change of material can split or merge surfaces (whose elements share vertices). The
//! [`FormFactorKey`] is a fingerprint of the geometry, the mesh and the method;
//! [`super::solve_with`] meshes the variant, compares keys and refuses a matrix made for
//! another mesh ([`ErrorKind::Mismatch`]). With a matching key its result is bit for bit
//! that of [`super::solve`] (F is computed by the same code on the same input, and its
//! rows do not depend on the thread count).

use super::{timed, Config, Observer, Phase};
use crate::accel::Bvh;
use crate::error::{Error, ErrorKind, Result};
use crate::formfactor::{FormFactorMatrix, Method};
use crate::geometry::Mesh;
use crate::scene::Scene;
use crate::solve::SolverKind;

/// What identifies a form factor matrix: the number of elements and a 64-bit
/// fingerprint (FNV-1a) of the scene's geometry (vertex positions, faces and which of
/// them are hidden, surfaces), the mesh's elements (vertex positions, vertex ids, faces)
/// and the form factor method with its parameters.
///
/// The fingerprint is of the exact bits, hashed by a fixed function (not std's seeded
/// hasher): keys computed in different processes of one build compare, which is what
/// sharing F across a cluster's workers needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FormFactorKey {
    /// Number of elements (rows of F).
    pub elements: usize,
    /// The fingerprint.
    pub fingerprint: u64,
}

impl std::fmt::Display for FormFactorKey {
    /// `ELEMENTS-FINGERPRINT`, the fingerprint in 16 hexadecimal digits.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}-{:016x}", self.elements, self.fingerprint)
    }
}

/// FNV-1a over 64-bit words fed as little-endian bytes.
struct Fnv(u64);

impl Fnv {
    fn new() -> Fnv {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= u64::from(x);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn u64(&mut self, x: u64) {
        self.bytes(&x.to_le_bytes());
    }
    fn f64(&mut self, x: f64) {
        self.u64(x.to_bits());
    }
    fn vec3(&mut self, v: crate::math::Vec3) {
        self.f64(v.x);
        self.f64(v.y);
        self.f64(v.z);
    }
}

impl FormFactorKey {
    /// The key of `mesh` (built from `scene`'s geometry) with form factors by `method`.
    pub fn of(scene: &Scene, mesh: &Mesh, method: Method) -> FormFactorKey {
        let mut h = Fnv::new();
        let g = scene.geometry();
        h.u64(g.positions.len() as u64);
        for p in &g.positions {
            h.vec3(*p);
        }
        h.u64(g.faces.len() as u64);
        for f in &g.faces {
            h.u64(u64::from(f.len));
            for &v in f.indices() {
                h.u64(u64::from(v));
            }
            h.u64(u64::from(f.surface.0));
            h.u64(u64::from(f.hidden));
        }
        h.u64(mesh.vertices.len() as u64);
        for p in &mesh.vertices {
            h.vec3(*p);
        }
        h.u64(mesh.len() as u64);
        for e in 0..mesh.len() {
            for &v in &mesh.element_vertices[e] {
                h.u64(u64::from(v));
            }
            h.u64(u64::from(mesh.element_face[e].0));
            h.u64(matches!(mesh.element_kind[e], crate::geometry::ElementKind::Quad) as u64);
        }
        match method {
            Method::Hemicube {
                resolution,
                points,
                near_field,
            } => {
                h.bytes(b"hemicube");
                h.u64(resolution as u64);
                h.u64(points as u64);
                h.f64(near_field);
            }
            Method::RayCast {
                samples,
                seed,
                near_field,
            } => {
                h.bytes(b"raycast");
                h.u64(samples as u64);
                h.u64(seed);
                h.f64(near_field);
            }
        }
        FormFactorKey {
            elements: mesh.len(),
            fingerprint: h.0,
        }
    }
}

/// A form factor matrix with the key of the mesh and method it was computed for: what
/// [`super::solve_with`] takes instead of computing F.
#[derive(Clone, Debug, PartialEq)]
pub struct Prepared {
    key: FormFactorKey,
    matrix: FormFactorMatrix,
}

impl Prepared {
    /// A matrix and the key it was computed for (for example read back from storage).
    ///
    /// # Errors
    ///
    /// [`ErrorKind::Mismatch`] when the matrix does not have `key.elements` rows.
    pub fn new(key: FormFactorKey, matrix: FormFactorMatrix) -> Result<Prepared> {
        if matrix.len() != key.elements {
            return Err(Error::new(
                ErrorKind::Mismatch,
                format!(
                    "a form factor matrix of {} rows cannot be that of a mesh of {} elements",
                    matrix.len(),
                    key.elements
                ),
            ));
        }
        Ok(Prepared { key, matrix })
    }
    /// The key of the mesh and method F was computed for.
    pub fn key(&self) -> FormFactorKey {
        self.key
    }
    /// The matrix F.
    pub fn matrix(&self) -> &FormFactorMatrix {
        &self.matrix
    }
    /// The matrix F, taken.
    pub fn into_matrix(self) -> FormFactorMatrix {
        self.matrix
    }
}

/// The error for a solve that has no form factor matrix to share.
fn hierarchical_error() -> Error {
    Error::new(
        ErrorKind::InvalidConfig,
        "the hierarchical solver computes its own links and has no form factor matrix to \
         share: use --solver jacobi, gauss-seidel, series or progressive",
    )
}

/// The key of the form factors a solve of `scene` with `config` would compute: meshes
/// the scene (cheap beside F) and fingerprints the result.
///
/// # Errors
///
/// Meshing errors, and [`ErrorKind::InvalidConfig`] for the hierarchical solver.
pub fn form_factor_key(scene: &Scene, config: &Config) -> Result<FormFactorKey> {
    if config.solver == SolverKind::Hierarchical {
        return Err(hierarchical_error());
    }
    let mesh = Mesh::build(scene.geometry(), config.mesh_settings(scene))?;
    Ok(FormFactorKey::of(scene, &mesh, config.form_factors))
}

/// Check that `prepared` was computed for `mesh` (built from `scene` as `config` asks),
/// and hand back its matrix.
pub(super) fn check(
    scene: &Scene,
    config: &Config,
    mesh: &Mesh,
    prepared: Prepared,
) -> Result<FormFactorMatrix> {
    if config.solver == SolverKind::Hierarchical {
        return Err(hierarchical_error());
    }
    let key = FormFactorKey::of(scene, mesh, config.form_factors);
    if key != prepared.key {
        return Err(Error::new(
            ErrorKind::Mismatch,
            format!(
                "these form factors were computed for another mesh or method (key {}) than \
                 this scene and settings give (key {key}, {} elements): the geometry, the \
                 meshing or form factor settings differ, or a reflectance or emission does \
                 (they grade the default mesh); compute form factors for this scene",
                prepared.key,
                mesh.len()
            ),
        ));
    }
    let n = mesh.len();
    if FormFactorMatrix::bytes(n) > config.memory_budget as u128 {
        return Err(budget_error(n, config));
    }
    Ok(prepared.matrix)
}

fn budget_error(n: usize, config: &Config) -> Error {
    Error::new(
        ErrorKind::MemoryBudget,
        format!(
            "{n} elements need a {:.3e} GiB form factor matrix, more than the memory budget of \
             {:.3e} GiB: a matrix that does not fit is never stored, so there is none to share",
            FormFactorMatrix::bytes(n) as f64 / (1u64 << 30) as f64,
            config.memory_budget as f64 / (1u64 << 30) as f64,
        ),
    )
}

/// Mesh `scene` and compute its form factor matrix exactly as [`super::solve`] does,
/// without solving: the phases [`Phase::Mesh`], [`Phase::Bvh`] and
/// [`Phase::FormFactors`] are reported to `obs`.
///
/// # Errors
///
/// Meshing and form factor errors; [`ErrorKind::InvalidConfig`] for the hierarchical
/// solver and [`ErrorKind::MemoryBudget`] when the matrix does not fit
/// [`Config::memory_budget`] (such solves compute rows as they go and store none).
pub fn prepare(scene: &Scene, config: &Config, obs: &dyn Observer) -> Result<Prepared> {
    if config.solver == SolverKind::Hierarchical {
        return Err(hierarchical_error());
    }
    let mut timings = Vec::new();
    let settings = config.mesh_settings(scene);
    let mesh = timed(obs, &mut timings, Phase::Mesh, None, || {
        Mesh::build(scene.geometry(), settings)
    })?;
    let n = mesh.len();
    if FormFactorMatrix::bytes(n) > config.memory_budget as u128 {
        return Err(budget_error(n, config));
    }
    let (bvh, tri_face) = timed(obs, &mut timings, Phase::Bvh, None, || {
        let (tris, face) = scene.triangles();
        (Bvh::build(&tris), face)
    });
    let method = super::form_factor_method(scene, &mesh, &bvh, &tri_face, config.form_factors)?;
    let adv = |d: usize| obs.advance(Phase::FormFactors, d as u64);
    let matrix = timed(
        obs,
        &mut timings,
        Phase::FormFactors,
        Some(n as u64),
        || FormFactorMatrix::compute(method.as_ref(), n, u128::MAX, &adv),
    )?;
    drop(method);
    Ok(Prepared {
        key: FormFactorKey::of(scene, &mesh, config.form_factors),
        matrix,
    })
}
