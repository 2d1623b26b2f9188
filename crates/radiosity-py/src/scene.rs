//! `radiosity.Scene`: a validated scene, from a file, a built-in preset or numpy arrays.

use crate::arrays;
use crate::errors::{self, RadiosityWarning};
use crate::files;
use crate::work::{self, Pool};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyTuple};
use radiosity::scene::{FaceDesc, MaterialDesc, ObjectDesc, Scene, SceneDesc};
use radiosity::{Rgb, SourceLoc, Vec3};
use radiosity_io::scene_file::FileOptions;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use std::sync::Arc;

/// A scene as the engine holds it: its description (for saving and pickling), the
/// validated scene, and the solver options its file set.
pub struct SceneData {
    pub desc: SceneDesc,
    pub scene: Scene,
    pub options: FileOptions,
}

/// Validate `desc` into a scene, as the command line does: an error that names no place
/// in the input (an empty file) is given the file's name, `path`.
pub fn build(desc: SceneDesc, options: FileOptions, path: Option<&str>) -> PyResult<SceneData> {
    let scene = Scene::build(&desc).map_err(|e| match (path, &e.location) {
        (Some(p), None) => errors::message(format!("{p}: {}", e.message)),
        _ => errors::lib(e),
    })?;
    Ok(SceneData {
        desc,
        scene,
        options,
    })
}

/// A scene: geometry in metres and what each face is made of (reflectance 0..1 per
/// linear RGB channel, emitted radiance in W/(m² sr)), validated.
///
/// Make one with `radiosity.load(path)`, `radiosity.cornell_box()` or
/// `Scene.from_arrays(...)`. Scenes are immutable and pickle (as their description,
/// rebuilt on unpickling).
#[pyclass(name = "Scene", module = "radiosity", frozen)]
pub struct PyScene {
    pub data: Arc<SceneData>,
}

impl PyScene {
    /// A Python scene from a built one, its warnings issued as `RadiosityWarning`s.
    fn new_warned(py: Python<'_>, data: SceneData) -> PyResult<PyScene> {
        let category = py.get_type::<RadiosityWarning>();
        for w in data.scene.warnings() {
            let text = std::ffi::CString::new(w.to_string().replace('\0', " "))
                .unwrap_or_else(|_| c"warning".to_owned());
            PyErr::warn(py, category.as_any(), &text, 2)?;
        }
        Ok(PyScene {
            data: Arc::new(data),
        })
    }
}

/// The length of one scene unit in metres, from its name.
fn units_metres(units: &str) -> PyResult<f64> {
    match units {
        "mm" => Ok(0.001),
        "cm" => Ok(0.01),
        "m" => Ok(1.0),
        other => Err(errors::argument(
            "units",
            format!("expected 'mm', 'cm' or 'm', got '{other}'"),
        )),
    }
}

/// Load a scene: any scene file the command line reads — `.obj` (with its `.mtl`),
/// `.gltf`/`.glb`, a Mitsuba 3 `.xml`, or the native `.toml` scene file — or a built-in
/// scene, `"builtin:cornell"` or `"builtin:interior[:DETAIL]"`.
///
/// Args:
///     path: The file (str or path-like), or `"builtin:NAME"`.
///     units: Length unit of the file's coordinates: `"mm"`, `"cm"` or `"m"` (default
///         `"m"`; a `.toml` file states its own, built-in scenes are in metres).
///     allow_outside_paths: Let the file refer to files outside its own folder (absolute
///         paths, `..`). Default False.
///
/// Returns:
///     Scene: validated, in metres. What the engine worked around (a clamped reflectance,
///     a split polygon) is issued as a `RadiosityWarning` and listed in `warnings`.
///
/// Raises:
///     FileNotFoundError: the file is not there (other failures to read it are the
///         matching `OSError`).
///     RadiosityError: the file does not parse or the scene is not valid (the message is
///         the command line's, with the file and line).
#[pyfunction]
#[pyo3(signature = (path, units = "m", allow_outside_paths = false))]
pub fn load(
    py: Python<'_>,
    path: PathBuf,
    units: &str,
    allow_outside_paths: bool,
) -> PyResult<PyScene> {
    let metres = units_metres(units)?;
    let text = path.to_string_lossy().to_string();
    let data = work::run(py, Pool::Global, None, move |_| {
        let loaded = files::scene(&text, metres, allow_outside_paths)?;
        let name = (!text.starts_with("builtin:")).then_some(text.as_str());
        build(loaded.desc, loaded.options, name)
    })?;
    PyScene::new_warned(py, data)
}

/// The Cornell box (Cornell PCG geometry, Mitsuba 3's reflectances and light), in metres,
/// open at the front, with its camera: the same as `load("builtin:cornell")`.
#[pyfunction]
pub fn cornell_box(py: Python<'_>) -> PyResult<PyScene> {
    let data = build(
        radiosity::scene::presets::cornell_box_desc(),
        FileOptions::default(),
        None,
    )?;
    PyScene::new_warned(py, data)
}

/// Three finite numbers (a tuple, list or array) as an `Rgb`.
fn triple(value: &Bound<'_, PyAny>) -> Result<Rgb, String> {
    let v: Vec<f64> = value
        .extract()
        .map_err(|_| "expected three numbers (r, g, b)".to_string())?;
    match v.as_slice() {
        [r, g, b] if v.iter().all(|x| x.is_finite()) => Ok(Rgb([*r, *g, *b])),
        [_, _, _] => Err(format!("expected finite numbers, got {v:?}")),
        _ => Err(format!("expected three numbers (r, g, b), got {}", v.len())),
    }
}

/// Per-face RGB values: an (m, 3) array, or one (3,) triple for every face.
fn per_face(obj: &Bound<'_, PyAny>, name: &str, m: usize, what: &str) -> PyResult<Vec<Rgb>> {
    let np = obj.py().import("numpy")?;
    let a = np
        .call_method1("asarray", (obj,))
        .map_err(|e| errors::argument(name, format!("not an array of numbers ({e})")))?;
    let shape: Vec<usize> = a.getattr("shape")?.extract()?;
    let rows = if shape == [3] {
        let one = arrays::float_rows::<3>(&a.call_method1("reshape", ((1, 3),))?, name, what)?;
        vec![one[0]; m]
    } else {
        arrays::float_rows::<3>(&a, name, what)?
    };
    if rows.len() != m {
        return Err(errors::argument(
            name,
            format!(
                "expected one row per face, ({m}, 3), got {} rows",
                rows.len()
            ),
        ));
    }
    Ok(rows.into_iter().map(Rgb).collect())
}

#[pymethods]
impl PyScene {
    /// A scene from numpy arrays (for example a `trimesh.Trimesh`'s `vertices` and
    /// `faces`).
    ///
    /// Args:
    ///     vertices: (n, 3) float, positions in metres.
    ///     faces: (m, 3) or (m, 4) int, vertex indices of triangles or planar convex quads,
    ///         counter-clockwise seen from the front (the side that reflects and emits).
    ///     reflectance: (m, 3) float, diffuse reflectance per face, 0..1 per linear RGB
    ///         channel; or one (3,) triple for every face.
    ///     emission: (m, 3) float or (3,), emitted radiance per face, W/(m² sr) (the
    ///         emitted exitance is π times it, in W/m²). Default None: no face emits,
    ///         which is an error, as some face must.
    ///     two_sided: Both sides of every face reflect (and emit); otherwise the back
    ///         absorbs everything. Default False.
    ///     names: (m,) str, the object each face belongs to (consecutive faces of one name
    ///         form one object). Default None: every face is in the object "mesh".
    ///
    /// Raises:
    ///     ValueError: an array of the wrong shape or dtype, a NaN or infinity, an index
    ///         out of range; the message names the argument.
    ///     RadiosityError: the scene is not valid (a degenerate face, a reflectance
    ///         outside [0, 1], nothing emits); the message names the face, as `faces[i]`.
    #[staticmethod]
    #[pyo3(signature = (vertices, faces, reflectance, emission = None, two_sided = false, names = None))]
    fn from_arrays(
        py: Python<'_>,
        vertices: &Bound<'_, PyAny>,
        faces: &Bound<'_, PyAny>,
        reflectance: &Bound<'_, PyAny>,
        emission: Option<&Bound<'_, PyAny>>,
        two_sided: bool,
        names: Option<Vec<String>>,
    ) -> PyResult<PyScene> {
        let positions = arrays::float_rows::<3>(vertices, "vertices", "x, y, z in metres")?;
        let faces = arrays::faces(faces, "faces", positions.len())?;
        let m = faces.len();
        let rho = per_face(reflectance, "reflectance", m, "R, G, B reflectance 0..1")?;
        let emit = match emission {
            Some(e) => per_face(e, "emission", m, "R, G, B radiance in W/(m² sr)")?,
            None => vec![Rgb::ZERO; m],
        };
        if let Some(n) = &names {
            if n.len() != m {
                return Err(errors::argument(
                    "names",
                    format!("expected one name per face ({m}), got {}", n.len()),
                ));
            }
        }
        let desc = desc_from_arrays(&positions, faces, &rho, &emit, two_sided, names);
        let data = py.detach(|| build(desc, FileOptions::default(), None))?;
        PyScene::new_warned(py, data)
    }

    /// Number of faces after validation (non-planar or non-convex polygons are split into
    /// triangles, faces are split where other geometry touches them, and the back of a
    /// two-sided face counts as a face of its own).
    #[getter]
    fn faces(&self) -> usize {
        self.data.scene.geometry().faces.len()
    }

    /// The objects' names, in input order.
    #[getter]
    fn objects(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for o in &self.data.desc.objects {
            if !out.contains(&o.name) {
                out.push(o.name.clone());
            }
        }
        out
    }

    /// The materials by name: for each, a dict of `reflectance` (0..1 per linear RGB
    /// channel) and `emission` (emitted radiance, W/(m² sr)), as (r, g, b) tuples, as the
    /// scene was given them (`with_materials` changes them).
    #[getter]
    fn materials<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        for m in &self.data.desc.materials {
            let d = PyDict::new(py);
            d.set_item("reflectance", PyTuple::new(py, m.reflectance.0)?)?;
            d.set_item("emission", PyTuple::new(py, m.emission.0)?)?;
            out.set_item(&m.name, d)?;
        }
        Ok(out)
    }

    /// A variant of this scene with other materials: the same geometry, cameras,
    /// luminaires and options, and for each material named in `changes` the values given
    /// (the others as they were). For example
    /// `scene.with_materials({"red": {"reflectance": (0.2, 0.6, 0.2)}, "light":
    /// {"emission": (5.0, 5.0, 5.0)}})`.
    ///
    /// Args:
    ///     changes: dict of material name (as in `materials`) to a dict with
    ///         `reflectance` and/or `emission`, each an (r, g, b) triple (reflectance
    ///         0..1, emitted radiance in W/(m² sr)). Every material of that name changes.
    ///
    /// Returns:
    ///     Scene: validated again. A warning the original scene did not have (a clamped
    ///     reflectance) is issued as a `RadiosityWarning`.
    ///
    /// Raises:
    ///     ValueError: an unknown material name or field, a value that is not three
    ///         finite numbers; the message starts with `changes[...]`.
    ///     RadiosityError: the variant is not a valid scene (a reflectance outside
    ///         [0, 1], nothing emits any more).
    fn with_materials(&self, py: Python<'_>, changes: &Bound<'_, PyDict>) -> PyResult<PyScene> {
        let mut desc = self.data.desc.clone();
        for (name, change) in changes.iter() {
            let name: String = name
                .extract()
                .map_err(|_| errors::argument("changes", "keys must be material names (str)"))?;
            let what = format!("changes[{name:?}]");
            let targets: Vec<usize> = (0..desc.materials.len())
                .filter(|&i| desc.materials[i].name == name)
                .collect();
            if targets.is_empty() {
                let mut names: Vec<&str> = Vec::new();
                for m in &self.data.desc.materials {
                    if !names.contains(&m.name.as_str()) {
                        names.push(&m.name);
                    }
                }
                return Err(errors::argument(
                    &what,
                    format!(
                        "the scene has no material of that name; it has {}",
                        names.join(", ")
                    ),
                ));
            }
            let change = change.cast::<PyDict>().map_err(|_| {
                errors::argument(&what, "expected a dict of 'reflectance' and/or 'emission'")
            })?;
            for (field, value) in change.iter() {
                let field: String = field.extract().unwrap_or_default();
                let rgb = triple(&value)
                    .map_err(|m| errors::argument(&format!("{what}[{field:?}]"), m))?;
                for &i in &targets {
                    match field.as_str() {
                        "reflectance" => desc.materials[i].reflectance = rgb,
                        "emission" => desc.materials[i].emission = rgb,
                        _ => {
                            return Err(errors::argument(
                                &what,
                                format!(
                                    "unknown field {field:?}; expected 'reflectance' or 'emission'"
                                ),
                            ))
                        }
                    }
                }
            }
        }
        let options = self.data.options.clone();
        let data = py.detach(|| build(desc, options, None))?;
        let known = self.data.scene.warnings();
        let category = py.get_type::<RadiosityWarning>();
        for w in data.scene.warnings().iter().filter(|w| !known.contains(w)) {
            let text = std::ffi::CString::new(w.to_string().replace('\0', " "))
                .unwrap_or_else(|_| c"warning".to_owned());
            PyErr::warn(py, category.as_any(), &text, 2)?;
        }
        Ok(PyScene {
            data: Arc::new(data),
        })
    }

    /// Emitted power, W per linear RGB channel: (3,) float.
    #[getter]
    fn emitted_w<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        arrays::scalars(py, self.data.scene.emitted_power().0.to_vec())
    }

    /// Bounding box, m: (2, 3) float, the minimum corner then the maximum.
    #[getter]
    fn bounds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let b = self.data.scene.bounds();
        arrays::vec3(py, &[b.min, b.max])
    }

    /// Names of the scene's cameras (the first is the default view).
    #[getter]
    fn cameras(&self) -> Vec<String> {
        self.data
            .scene
            .cameras()
            .iter()
            .map(|c| c.name.clone())
            .collect()
    }

    /// Warnings from loading and validation, as the command line prints them.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.data
            .scene
            .warnings()
            .iter()
            .map(|w| w.to_string())
            .collect()
    }

    /// The meshing and solver options the scene file set (a `.toml` file's `[solver]`
    /// and `[mesh]`), by the name of `solve`'s argument; `solve` uses them where its own
    /// argument is left out.
    #[getter]
    fn options<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let o = OptionsState::from(&self.data.options);
        let d = PyDict::new(py);
        let put = |k: &str, v: Option<Bound<'py, PyAny>>| -> PyResult<()> {
            if let Some(v) = v {
                d.set_item(k, v)?;
            }
            Ok(())
        };
        let f = |x: Option<f64>| x.map(|v| v.into_pyobject(py).map(|b| b.into_any()));
        let u = |x: Option<usize>| x.map(|v| v.into_pyobject(py).map(|b| b.into_any()));
        put("max_element_size", f(o.max_element_size_m).transpose()?)?;
        put("elements", u(o.elements).transpose()?)?;
        put(
            "form_factors",
            o.form_factors
                .map(|s| s.into_pyobject(py).map(|b| b.into_any()))
                .transpose()?,
        )?;
        put(
            "solver",
            o.solver
                .map(|s| s.into_pyobject(py).map(|b| b.into_any()))
                .transpose()?,
        )?;
        put("tolerance", f(o.tolerance).transpose()?)?;
        put("max_iterations", u(o.max_iterations).transpose()?)?;
        put("hemicube_res", u(o.hemicube_res).transpose()?)?;
        put("hemicubes_per_axis", u(o.hemicubes_per_axis).transpose()?)?;
        put("rays_per_pair", u(o.rays_per_pair).transpose()?)?;
        put(
            "seed",
            o.seed
                .map(|s| s.into_pyobject(py).map(|b| b.into_any()))
                .transpose()?,
        )?;
        put("memory_budget", f(o.memory_budget_gib).transpose()?)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let p = self.data.scene.emitted_power().0;
        format!(
            "<radiosity.Scene: {} faces, {} objects, {} cameras, emitted {:.4}/{:.4}/{:.4} W>",
            self.faces(),
            self.objects().len(),
            self.data.scene.cameras().len(),
            p[0],
            p[1],
            p[2]
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let state = postcard::to_stdvec(&(&self.data.desc, OptionsState::from(&self.data.options)))
            .map_err(|e| errors::message(format!("cannot pickle the scene: {e}")))?;
        let module = py.import("radiosity._radiosity")?;
        let f = module.getattr("_scene_from_state")?;
        let args = PyTuple::new(py, [PyBytes::new(py, &state)])?;
        PyTuple::new(py, [f, args.into_any()])
    }
}

/// Unpickle a scene (see `Scene.__reduce__`).
#[pyfunction]
pub fn _scene_from_state(py: Python<'_>, state: &[u8]) -> PyResult<PyScene> {
    let (desc, options): (SceneDesc, OptionsState) = postcard::from_bytes(state)
        .map_err(|e| errors::message(format!("not a pickled radiosity scene: {e}")))?;
    let data = py.detach(|| build(desc, options.into(), None))?;
    Ok(PyScene {
        data: Arc::new(data),
    })
}

/// The scene description of `from_arrays`: one material per distinct (reflectance,
/// emission) pair, objects by consecutive names, every face located as `faces[i]`.
fn desc_from_arrays(
    positions: &[[f64; 3]],
    faces: Vec<Vec<u32>>,
    rho: &[Rgb],
    emit: &[Rgb],
    two_sided: bool,
    names: Option<Vec<String>>,
) -> SceneDesc {
    let mut desc = SceneDesc {
        metres_per_unit: 1.0,
        positions: positions.iter().map(|p| Vec3::from_array(*p)).collect(),
        ..Default::default()
    };
    let mut materials: std::collections::HashMap<[u64; 6], u32> = Default::default();
    for (i, vertices) in faces.into_iter().enumerate() {
        let key = [
            rho[i].0[0].to_bits(),
            rho[i].0[1].to_bits(),
            rho[i].0[2].to_bits(),
            emit[i].0[0].to_bits(),
            emit[i].0[1].to_bits(),
            emit[i].0[2].to_bits(),
        ];
        let next = desc.materials.len() as u32;
        let material = *materials.entry(key).or_insert_with(|| {
            desc.materials.push(MaterialDesc {
                name: format!("material {next}"),
                reflectance: rho[i],
                emission: emit[i],
                two_sided,
                specular: Default::default(),
                source: SourceLoc {
                    file: format!("reflectance[{i}]"),
                    line: 0,
                },
            });
            next
        });
        let name = names.as_ref().map_or("mesh", |n| n[i].as_str());
        if desc.objects.last().map(|o| o.name.as_str()) != Some(name) {
            desc.objects.push(ObjectDesc {
                name: name.to_string(),
                faces: Vec::new(),
            });
        }
        if let Some(o) = desc.objects.last_mut() {
            o.faces.push(FaceDesc {
                vertices,
                material,
                source: SourceLoc {
                    file: format!("faces[{i}]"),
                    line: 0,
                },
            });
        }
    }
    desc
}

/// [`FileOptions`] as pickled. Converted field by field both ways, so that a field added
/// to `FileOptions` fails to compile here until it is pickled too.
#[derive(Serialize, Deserialize)]
pub struct OptionsState {
    max_element_size_m: Option<f64>,
    elements: Option<usize>,
    form_factors: Option<String>,
    solver: Option<String>,
    tolerance: Option<f64>,
    max_iterations: Option<usize>,
    hemicube_res: Option<usize>,
    hemicubes_per_axis: Option<usize>,
    rays_per_pair: Option<usize>,
    seed: Option<u64>,
    memory_budget_gib: Option<f64>,
}

impl From<&FileOptions> for OptionsState {
    fn from(o: &FileOptions) -> OptionsState {
        let FileOptions {
            max_element_size_m,
            elements,
            form_factors,
            solver,
            tolerance,
            max_iterations,
            hemicube_res,
            hemicubes_per_axis,
            rays_per_pair,
            seed,
            memory_budget_gib,
        } = o.clone();
        OptionsState {
            max_element_size_m,
            elements,
            form_factors,
            solver,
            tolerance,
            max_iterations,
            hemicube_res,
            hemicubes_per_axis,
            rays_per_pair,
            seed,
            memory_budget_gib,
        }
    }
}

impl From<OptionsState> for FileOptions {
    fn from(o: OptionsState) -> FileOptions {
        let OptionsState {
            max_element_size_m,
            elements,
            form_factors,
            solver,
            tolerance,
            max_iterations,
            hemicube_res,
            hemicubes_per_axis,
            rays_per_pair,
            seed,
            memory_budget_gib,
        } = o;
        FileOptions {
            max_element_size_m,
            elements,
            form_factors,
            solver,
            tolerance,
            max_iterations,
            hemicube_res,
            hemicubes_per_axis,
            rays_per_pair,
            seed,
            memory_budget_gib,
        }
    }
}
