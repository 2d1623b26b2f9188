//! `radiosity.solve` and `radiosity.Solution`: the per-element result, its power
//! balance and summary, saved and loaded in the command line's `--save` format.

use crate::arrays;
use crate::config::{solve_config, SolveArgs};
use crate::errors;
use crate::scene::{PyScene, SceneData};
use crate::work::{self, Pool};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBytes, PyTuple};
use radiosity::geometry::{Mesh, MeshSettings};
use radiosity::pipeline::{Config, Outcome};
use radiosity::solve::{Solution, System};
use radiosity::Rgb;
use radiosity_io::solution::SavedSolution;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// What the solve reported beyond the per-element values (absent for a solution loaded
/// from a file, which holds only those).
pub struct Report {
    /// `radiosity solve --json`'s summary, as JSON text.
    pub summary: String,
    /// Power the solve lets leave the scene, W per channel.
    pub escaped: Rgb,
}

/// A solved scene: the scene, its mesh, the per-element solution and how it was made.
pub struct SolutionData {
    pub scene: Arc<SceneData>,
    pub mesh: Arc<Mesh>,
    pub mesh_settings: MeshSettings,
    pub solution: Solution,
    /// One solution per light group (the scene's `light_groups()` order; their sum is
    /// `solution`).
    pub groups: Vec<radiosity::pipeline::GroupSolution>,
    /// The form factor method's name (`hemicube`, `raycast`, `links`).
    pub method: String,
    /// The solver's name.
    pub solver: String,
    pub report: Option<Report>,
}

impl SolutionData {
    /// The report of a solve by the pipeline: the summary as `solve --json` writes it
    /// (peak heap per phase and peak RSS are not measured here: `null`), and the escaped
    /// power.
    pub fn report_of(
        scene: &SceneData,
        config: &Config,
        o: &Outcome,
        seconds: f64,
        threads: usize,
    ) -> PyResult<Report> {
        let phases: Vec<radiosity_io::report::PhaseTiming> = o
            .timings
            .iter()
            .map(|(p, d)| radiosity_io::report::PhaseTiming {
                name: p.name().to_string(),
                seconds: d.as_secs_f64(),
                peak_heap_bytes: 0,
            })
            .collect();
        let mut summary = radiosity_io::report::summary_json(
            &scene.scene,
            config,
            o,
            &phases,
            seconds,
            None,
            threads,
        );
        if let Some(list) = summary
            .pointer_mut("/timing/phases")
            .and_then(|p| p.as_array_mut())
        {
            for p in list {
                p["peak_heap_bytes"] = serde_json::Value::Null;
            }
        }
        let text = serde_json::to_string(&summary)
            .map_err(|e| errors::message(format!("cannot encode the summary: {e}")))?;
        let f = o.self_check.escaped_fraction;
        let e = o.energy.emitted.0;
        Ok(Report {
            summary: text,
            escaped: Rgb([f[0] * e[0], f[1] * e[1], f[2] * e[2]]),
        })
    }

    /// The system of the solution's mesh (areas, reflectances, emission).
    fn system(&self) -> System {
        System::new(&self.scene.scene, &self.mesh)
    }

    /// As the command line's `--save` file.
    fn saved(&self) -> SavedSolution {
        SavedSolution {
            scene: self.scene.desc.clone(),
            mesh: self.mesh_settings,
            element_count: self.mesh.len() as u64,
            radiosity: self.solution.radiosity.clone(),
            irradiance: self.solution.irradiance.clone(),
            method: self.method.clone(),
            solver: self.solver.clone(),
            groups: SavedSolution::groups_of(&self.groups),
        }
    }

    /// From a `--save` file's bytes; `name` prefixes errors, as the command line does.
    fn from_saved(bytes: &[u8], name: &str) -> PyResult<SolutionData> {
        let at = |e: radiosity::Error| errors::message(format!("{name}: {e}"));
        let saved = radiosity_io::solution::load(bytes).map_err(at)?;
        let scene = radiosity::scene::Scene::build(&saved.scene).map_err(errors::lib)?;
        let mesh = Mesh::build(scene.geometry(), saved.mesh).map_err(errors::lib)?;
        saved.check_mesh(&mesh).map_err(at)?;
        let names = scene.light_groups();
        let groups = saved.group_solutions(
            names
                .first()
                .map_or(radiosity::scene::DEFAULT_GROUP, String::as_str),
        );
        Ok(SolutionData {
            scene: Arc::new(SceneData {
                desc: saved.scene,
                scene,
                options: Default::default(),
            }),
            mesh: Arc::new(mesh),
            mesh_settings: saved.mesh,
            solution: Solution {
                radiosity: saved.radiosity,
                irradiance: saved.irradiance,
            },
            groups,
            method: saved.method,
            solver: saved.solver,
            report: None,
        })
    }
}

/// The per-element result of a solve.
///
/// Arrays are per element, in the mesh's element order, read-only numpy arrays built
/// once (later access copies nothing). A solution pickles; one loaded with
/// `load_solution` holds what the file holds (no `summary()`, no `escaped_w`).
#[pyclass(name = "Solution", module = "radiosity", frozen)]
pub struct PySolution {
    pub data: Arc<SolutionData>,
    radiosity: PyOnceLock<Py<PyAny>>,
    irradiance: PyOnceLock<Py<PyAny>>,
    area: PyOnceLock<Py<PyAny>>,
    centroid: PyOnceLock<Py<PyAny>>,
    normal: PyOnceLock<Py<PyAny>>,
    object: PyOnceLock<Py<PyAny>>,
}

impl PySolution {
    pub fn new(data: SolutionData) -> PySolution {
        PySolution {
            data: Arc::new(data),
            radiosity: PyOnceLock::new(),
            irradiance: PyOnceLock::new(),
            area: PyOnceLock::new(),
            centroid: PyOnceLock::new(),
            normal: PyOnceLock::new(),
            object: PyOnceLock::new(),
        }
    }
}

fn cached<'py>(
    py: Python<'py>,
    cell: &PyOnceLock<Py<PyAny>>,
    make: impl FnOnce() -> PyResult<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    cell.get_or_try_init(py, || make().map(Bound::unbind))
        .map(|a| a.bind(py).clone())
}

#[pymethods]
impl PySolution {
    /// Radiosity B per element (emitted plus reflected exitance), W/m²: (n, 3) float64.
    #[getter]
    fn radiosity<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        cached(py, &self.radiosity, || {
            arrays::rgb(py, &self.data.solution.radiosity)
        })
    }

    /// Irradiance H per element (incident flux density, B = E + ρH), W/m²: (n, 3) float64.
    #[getter]
    fn irradiance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        cached(py, &self.irradiance, || {
            arrays::rgb(py, &self.data.solution.irradiance)
        })
    }

    /// Illuminance per element, lux: (n,) float64, from the irradiance by Radiance's
    /// convention (179 lm/W × (0.265 R + 0.670 G + 0.065 B)), as the command line reports
    /// lm and lux.
    #[getter]
    fn illuminance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let c = radiosity::photometry::Convention::RADIANCE;
        let lux = self
            .data
            .solution
            .irradiance
            .iter()
            .map(|h| c.photometric(*h))
            .collect();
        arrays::scalars(py, lux)
    }

    /// Area per element, m²: (n,) float64.
    #[getter]
    fn area<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        cached(py, &self.area, || {
            arrays::scalars(py, self.data.mesh.element_area.clone())
        })
    }

    /// Centroid per element, m: (n, 3) float64.
    #[getter]
    fn centroid<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        cached(py, &self.centroid, || {
            arrays::vec3(py, &self.data.mesh.element_centroid)
        })
    }

    /// Unit normal of the front side per element: (n, 3) float64.
    #[getter]
    fn normal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        cached(py, &self.normal, || {
            arrays::vec3(py, &self.data.mesh.element_normal)
        })
    }

    /// The object each element belongs to, by name: (n,) str (" (back)" appended for the
    /// back side of a two-sided face, as in the command line's CSV).
    #[getter]
    fn object<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        cached(py, &self.object, || {
            let s = &self.data.scene.scene;
            let names: Vec<String> = self
                .data
                .mesh
                .element_face
                .iter()
                .map(|&f| {
                    let side = if s.face_is_back_side(f) {
                        " (back)"
                    } else {
                        ""
                    };
                    format!("{}{side}", s.face_object_name(f))
                })
                .collect();
            let a = py.import("numpy")?.call_method1("array", (names,))?;
            a.call_method1("setflags", (false,))?;
            Ok(a)
        })
    }

    /// Number of elements.
    #[getter]
    fn elements(&self) -> usize {
        self.data.mesh.len()
    }

    fn __len__(&self) -> usize {
        self.data.mesh.len()
    }

    /// Emitted power Σ A E, W per channel: (3,) float64.
    #[getter]
    fn emitted_w<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        arrays::scalars(py, self.data.system().emitted_power().0.to_vec())
    }

    /// Absorbed power Σ A (1 − ρ) H, W per channel: (3,) float64.
    #[getter]
    fn absorbed_w<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let s = self.data.system();
        let mut p = Rgb::ZERO;
        for (i, h) in self.data.solution.irradiance.iter().enumerate() {
            p += (Rgb::ONE - s.reflectance[i]).mul_rgb(*h) * s.area[i];
        }
        arrays::scalars(py, p.0.to_vec())
    }

    /// Power the solve lets leave the scene (its form factors deliver it to no element
    /// and no back face), W per channel: (3,) float64; the self-check's
    /// `escaped_fraction` × `emitted_w`. None for a solution loaded from a file.
    #[getter]
    fn escaped_w<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.data
            .report
            .as_ref()
            .map(|r| arrays::scalars(py, r.escaped.0.to_vec()))
            .transpose()
    }

    /// The light groups of the scene's lights, in the order they first appear
    /// (emitting materials, then luminaires): `[[light]] group` and
    /// `[[luminaire]] group` in the scene file, `"default"` otherwise. Each was solved
    /// alone; `dimmed` combines them.
    #[getter]
    fn light_groups(&self) -> Vec<String> {
        self.data.groups.iter().map(|g| g.name.clone()).collect()
    }

    /// The solution with light groups at other levels, without solving again (as the
    /// command line's `--dim GROUP=FACTOR,...`): `factors` maps group names to factors
    /// (dimensionless, finite, ≥ 0; 0 switches a group off); groups not named stay at 1.
    /// The returned solution's scene has its lights dimmed alike (so `render` with a
    /// final gather and saving see the dimmed lights); it carries no summary.
    ///
    /// Raises:
    ///     RadiosityError: a group the scene lacks (the message lists its groups), or a
    ///         negative or non-finite factor.
    fn dimmed(&self, factors: std::collections::BTreeMap<String, f64>) -> PyResult<PySolution> {
        let mut d = radiosity::scene::Dimming::none();
        for (g, f) in &factors {
            d.set(g, *f).map_err(errors::lib)?;
        }
        let solution = radiosity::pipeline::combine(&self.data.groups, &d).map_err(errors::lib)?;
        let groups = self
            .data
            .groups
            .iter()
            .map(|g| {
                let f = d.factor(&g.name);
                radiosity::pipeline::GroupSolution {
                    name: g.name.clone(),
                    solution: Solution {
                        radiosity: g.solution.radiosity.iter().map(|b| *b * f).collect(),
                        irradiance: g.solution.irradiance.iter().map(|h| *h * f).collect(),
                    },
                }
            })
            .collect();
        let scene = &self.data.scene;
        Ok(PySolution::new(SolutionData {
            scene: Arc::new(SceneData {
                desc: scene.desc.dimmed(&d),
                scene: scene.scene.dimmed(&d),
                options: scene.options.clone(),
            }),
            mesh: self.data.mesh.clone(),
            mesh_settings: self.data.mesh_settings,
            solution,
            groups,
            method: self.data.method.clone(),
            solver: self.data.solver.clone(),
            report: None,
        }))
    }

    /// Illuminance at calculation points, lux, as `radiosity photometry --points`: the
    /// points need not lie on a surface. `points` (n, 3) in metres, `normals` (n, 3) the
    /// direction each point faces (any length but zero). Returns a dict of (n,) float64
    /// arrays: `illuminance_lux` (all light), `direct_lux` (straight from luminaires and
    /// emitting surfaces), `indirect_lux` (reflected), `luminaires_lux`, `surfaces_lux`;
    /// lux by the Radiance convention (179 lm/W × (0.265 R + 0.670 G + 0.065 B)), the
    /// command line's default. `visibility_rays` per element axis for partly hidden
    /// elements (the command line's `--grid-rays`, default 4). Releases the GIL.
    ///
    /// Raises:
    ///     ValueError: arrays of the wrong shape or with non-finite values.
    ///     RadiosityError: a zero normal (naming the point), a ray count out of range.
    #[pyo3(signature = (points, normals, visibility_rays = None))]
    fn illuminance_at<'py>(
        &self,
        py: Python<'py>,
        points: &Bound<'py, PyAny>,
        normals: &Bound<'py, PyAny>,
        visibility_rays: Option<usize>,
    ) -> PyResult<Bound<'py, PyAny>> {
        use radiosity::photometry::points::{irradiance_at_points, CalcPoint};
        let xs = arrays::float_rows::<3>(points, "points", "x, y, z in metres")?;
        let ns = arrays::float_rows::<3>(normals, "normals", "the direction each point faces")?;
        if xs.len() != ns.len() {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "normals: {} rows for {} points",
                ns.len(),
                xs.len()
            )));
        }
        let calc: Vec<CalcPoint> = xs
            .iter()
            .zip(&ns)
            .map(|(x, n)| CalcPoint {
                position: radiosity::Vec3::from_array(*x),
                normal: radiosity::Vec3::from_array(*n),
            })
            .collect();
        let rays =
            visibility_rays.unwrap_or(radiosity::photometry::workplane::DEFAULT_VISIBILITY_SAMPLES);
        let data = self.data.clone();
        let values = py
            .detach(|| {
                irradiance_at_points(&data.scene.scene, &data.mesh, &data.solution, &calc, rays)
            })
            .map_err(errors::lib)?;
        let c = radiosity::photometry::Convention::RADIANCE;
        let column = |f: &dyn Fn(&radiosity::photometry::points::PointIrradiance) -> Rgb| {
            values
                .iter()
                .map(|v| c.photometric(f(v)))
                .collect::<Vec<f64>>()
        };
        let out = pyo3::types::PyDict::new(py);
        out.set_item(
            "illuminance_lux",
            arrays::scalars(py, column(&|v| v.total()))?,
        )?;
        out.set_item("direct_lux", arrays::scalars(py, column(&|v| v.direct()))?)?;
        out.set_item(
            "indirect_lux",
            arrays::scalars(py, column(&|v| v.indirect))?,
        )?;
        out.set_item(
            "luminaires_lux",
            arrays::scalars(py, column(&|v| v.luminaires))?,
        )?;
        out.set_item(
            "surfaces_lux",
            arrays::scalars(py, column(&|v| v.surfaces))?,
        )?;
        Ok(out.into_any())
    }

    /// The scene that was solved.
    #[getter]
    fn scene(&self) -> PyScene {
        PyScene {
            data: self.data.scene.clone(),
        }
    }

    /// The form factor method used (`hemicube`, `raycast`, or `links` for the
    /// hierarchical solver).
    #[getter]
    fn method(&self) -> &str {
        &self.data.method
    }

    /// The solver used (`jacobi`, `gauss-seidel`, `series`, `progressive`,
    /// `hierarchical`).
    #[getter]
    fn solver(&self) -> &str {
        &self.data.solver
    }

    /// The summary of the solve: a dict with the content of `radiosity solve --json`
    /// (keys and units in docs/output.md): elements, powers in W, the self-check, form
    /// factor statistics, the solver's residual history, timings in seconds. The peak
    /// heap per phase and the peak RSS are not measured in Python (None).
    ///
    /// Raises:
    ///     RadiosityError: a solution loaded from a file, which holds no summary.
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let Some(r) = &self.data.report else {
            return Err(errors::message(
                "this solution was loaded from a saved file, which holds the per-element \
                 values and not the solve's report; solve again for a summary",
            ));
        };
        py.import("json")?
            .call_method1("loads", (r.summary.as_str(),))
    }

    /// Save the solution in the command line's `--save` format (render it with
    /// `radiosity render --solution PATH`, load it with `load_solution`). Written whole
    /// or not at all.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let mut bytes = Vec::new();
        radiosity_io::solution::save(&self.data.saved(), &mut bytes).map_err(errors::lib)?;
        py.detach(|| write_whole(&path, &bytes))
    }

    fn __repr__(&self) -> String {
        format!(
            "<radiosity.Solution: {} elements, {} / {}>",
            self.data.mesh.len(),
            self.data.method,
            self.data.solver
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let mut bytes = Vec::new();
        radiosity_io::solution::save(&self.data.saved(), &mut bytes).map_err(errors::lib)?;
        let report = self
            .data
            .report
            .as_ref()
            .map(|r| (r.summary.clone(), r.escaped.0));
        let f = py
            .import("radiosity._radiosity")?
            .getattr("_solution_from_state")?;
        let args = (PyBytes::new(py, &bytes), report).into_pyobject(py)?;
        PyTuple::new(py, [f, args.into_any()])
    }
}

/// Write `bytes` to `path` whole or not at all: to a temporary file beside it, then
/// renamed into place.
fn write_whole(path: &Path, bytes: &[u8]) -> PyResult<()> {
    use std::io::Write;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let res = std::fs::File::create(&tmp)
        .and_then(|mut f| f.write_all(bytes).and_then(|()| f.sync_all()))
        .and_then(|()| std::fs::rename(&tmp, path));
    if let Err(e) = res {
        let _ = std::fs::remove_file(&tmp);
        return Err(errors::io(path, &e));
    }
    Ok(())
}

/// Unpickle a solution (see `Solution.__reduce__`).
#[pyfunction]
#[pyo3(signature = (saved, report = None))]
pub fn _solution_from_state(
    py: Python<'_>,
    saved: &[u8],
    report: Option<(String, [f64; 3])>,
) -> PyResult<PySolution> {
    let mut data = py.detach(|| SolutionData::from_saved(saved, "pickled solution"))?;
    data.report = report.map(|(summary, escaped)| Report {
        summary,
        escaped: Rgb(escaped),
    });
    Ok(PySolution::new(data))
}

/// Load a solution saved by `Solution.save` or `radiosity solve --save`.
///
/// Raises:
///     FileNotFoundError: the file is not there.
///     RadiosityError: it is not a solution file of this version, or its scene no longer
///         meshes to the saved element count.
#[pyfunction]
pub fn load_solution(py: Python<'_>, path: PathBuf) -> PyResult<PySolution> {
    let data = py.detach(|| {
        let bytes = std::fs::read(&path).map_err(|e| errors::io(&path, &e))?;
        SolutionData::from_saved(&bytes, &path.display().to_string())
    })?;
    Ok(PySolution::new(data))
}

/// Solve a scene: mesh it, compute form factors, iterate the solver to the tolerance,
/// check the power balance — the command line's `radiosity solve`.
///
/// Every argument left out (None) takes the scene file's option where it sets one, else
/// the command line's default (`radiosity.DEFAULTS`).
///
/// Args:
///     scene: The Scene.
///     elements: Target number of elements of the uniform mesh (default 4000); faces
///         beside emitters get up to 3× the segments along the direction the light
///         changes, at most as many more in all.
///     form_factors: `"hemicube"` (default) or `"raycast"`.
///     solver: `"jacobi"`, `"gauss-seidel"`, `"series"`, `"progressive"` or
///         `"hierarchical"`. Default: hierarchical for scenes of more than 10 000 faces or
///         whose dense form factor matrix exceeds `memory_budget` (32 768 elements at the
///         default 4 GiB), else jacobi.
///     tolerance: Stop when the residual is below this fraction of the emitted power
///         (default 1e-4).
///     threads: Worker threads, 1 to 1024 (default None: all cores). Results do not
///         depend on it.
///     progress: Called as `progress(step, residual)` after every solver step (on the
///         calling thread); an exception it raises stops the solve and propagates.
///     max_element_size: Largest element edge, m (instead of `elements`).
///     hemicube_res: Hemicube pixels across the top face, even (default 64).
///     hemicubes_per_axis: Hemicubes per element along each axis (default 2).
///     near_field: Pairs closer than this × the sum of their radii get the exact
///         area-to-area factor; dimensionless, 0 = off (default 1.5).
///     rays_per_pair: Ray casting: rays per element pair, a perfect square (default 16).
///     seed: Ray casting: seed of the jitter (default 1).
///     max_iterations: Stop after this many steps (default 10000 sweeps, or 1000 ×
///         elements shots for progressive).
///     memory_budget: GiB the dense form factor matrix may use (default 4).
///     hr_threshold: Hierarchical solver's refinement threshold, W/m² (default 0.001 ×
///         the mean emitted exitance).
///     precomputed: A `FormFactors` from `form_factors(...)` for a scene that meshes the
///         same way (its `key` equals `form_factor_key` of this scene and these
///         settings): used instead of computing F, with the same result bit for bit
///         (form factors of another mesh raise RadiosityError). Default None: compute F.
///
/// Returns:
///     Solution.
///
/// The GIL is released while the engine works; Ctrl-C stops it (KeyboardInterrupt).
#[pyfunction]
#[pyo3(signature = (scene, elements = None, form_factors = None, solver = None, tolerance = None,
    threads = None, progress = None, *, max_element_size = None, hemicube_res = None,
    hemicubes_per_axis = None, near_field = None, rays_per_pair = None, seed = None,
    max_iterations = None, memory_budget = None, hr_threshold = None, precomputed = None))]
#[allow(clippy::too_many_arguments)]
pub fn solve(
    py: Python<'_>,
    scene: &PyScene,
    elements: Option<i64>,
    form_factors: Option<String>,
    solver: Option<String>,
    tolerance: Option<f64>,
    threads: Option<i64>,
    progress: Option<Py<PyAny>>,
    max_element_size: Option<f64>,
    hemicube_res: Option<i64>,
    hemicubes_per_axis: Option<i64>,
    near_field: Option<f64>,
    rays_per_pair: Option<i64>,
    seed: Option<u64>,
    max_iterations: Option<i64>,
    memory_budget: Option<f64>,
    hr_threshold: Option<f64>,
    precomputed: Option<&crate::reuse::PyFormFactors>,
) -> PyResult<PySolution> {
    if let Some(p) = &progress {
        if !p.bind(py).is_callable() {
            return Err(errors::argument(
                "progress",
                "must be callable as progress(step, residual)",
            ));
        }
    }
    let args = SolveArgs {
        elements,
        max_element_size,
        form_factors,
        hemicube_res,
        hemicubes_per_axis,
        near_field,
        rays_per_pair,
        seed,
        solver,
        tolerance,
        max_iterations,
        memory_budget,
        hr_threshold,
    };
    let pool = Pool::new(threads)?;
    let data = scene.data.clone();
    let prepared = precomputed.map(|p| p.prepared.clone());
    let solved = work::run(py, pool, progress, move |watch| {
        let start = Instant::now();
        let config = solve_config(&args, &data.scene, &data.options)?;
        let o = match prepared {
            // The matrix is copied: the solve owns (and may transpose) its F.
            Some(p) => radiosity::pipeline::solve_with(&data.scene, &config, watch, (*p).clone()),
            None => radiosity::pipeline::solve(&data.scene, &config, watch),
        }
        .map_err(errors::lib)?;
        let report = SolutionData::report_of(
            &data,
            &config,
            &o,
            start.elapsed().as_secs_f64(),
            rayon::current_num_threads(),
        )?;
        Ok(SolutionData {
            scene: data.clone(),
            // The meshing the solve used (the hierarchical solver's differs from the
            // count asked for), so that a saved solution rebuilds its elements.
            mesh_settings: config.mesh_settings(&data.scene),
            method: config.form_factor_name().into(),
            solver: config.solver.name().into(),
            solution: o.solution,
            groups: o.groups,
            mesh: Arc::new(o.mesh),
            report: Some(report),
        })
    })?;
    Ok(PySolution::new(solved))
}
