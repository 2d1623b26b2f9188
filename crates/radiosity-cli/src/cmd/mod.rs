//! One module per subcommand, plus what they share: load → build → solve, the printed
//! summary, and writing output files without leaving partial ones.

pub mod bench;
pub mod export;
pub mod heat;
pub mod inspect;
pub mod photometry;
pub mod render;
pub mod report;
pub mod solve;
pub mod viewfactors;

use crate::args::{SceneArgs, SolveOptions};
use crate::progress::Reporter;
use anyhow::{bail, Context, Result};
use radiosity::math::photometry as units;
use radiosity::pipeline::{self, Config, Outcome};
use radiosity::scene::{Dimming, Scene, SceneDesc, Warning, DEFAULT_GROUP};
use radiosity_io::scene_file::FileOptions;
use std::path::Path;
use std::time::Instant;

/// A loaded and solved scene.
pub struct Solved {
    pub desc: SceneDesc,
    pub scene: Scene,
    pub config: Config,
    pub outcome: Outcome,
}

/// Validate a description, showing every warning once: the loader's first, so that they
/// are seen even when validation fails, then validation's own. An error that names no
/// place in the input (an empty file: "the scene has no faces") is given the scene file's
/// name, `path`.
pub fn build_scene(
    desc: &SceneDesc,
    path: Option<&Path>,
    mut show: impl FnMut(&Warning),
) -> Result<Scene> {
    desc.warnings.iter().for_each(&mut show);
    let scene = Scene::build(desc).map_err(|e| match (path, &e.location) {
        (Some(p), None) => anyhow::anyhow!("{}: {}", p.display(), e.message),
        _ => anyhow::Error::new(e),
    })?;
    scene.warnings()[desc.warnings.len()..]
        .iter()
        .for_each(show);
    Ok(scene)
}

/// Read and build the scene, printing its warnings.
pub fn load_scene(args: &SceneArgs, rep: &Reporter) -> Result<(SceneDesc, Scene, FileOptions)> {
    load_scene_in(args, rep, &radiosity::photometry::Convention::RADIANCE)
}

/// [`load_scene`], the lights given in lm or cd/m² converted by `convention` (the one the
/// results are reported in).
pub fn load_scene_in(
    args: &SceneArgs,
    rep: &Reporter,
    convention: &radiosity::photometry::Convention,
) -> Result<(SceneDesc, Scene, FileOptions)> {
    let t = Instant::now();
    let loaded = crate::load::scene(
        args.scene.as_deref(),
        args.units.metres(),
        args.allow_outside_paths,
        crate::load::Materials::Used,
        convention,
    )?;
    let (desc, options) = (loaded.desc, loaded.options);
    let root = crate::dist::is_root();
    let scene = build_scene(&desc, args.scene.as_deref(), |w| {
        if root {
            eprintln!("warning: {w}")
        }
    })?;
    rep.record("load", t.elapsed());
    if !root {
        return Ok((desc, scene, options));
    }
    let p = scene.emitted_power();
    eprintln!(
        "scene: {} faces, {} surfaces; emitted power {:.4} / {:.4} / {:.4} W (R/G/B), {:.1} lm",
        scene.geometry().faces.len(),
        scene.geometry().surfaces.len(),
        p.0[0],
        p.0[1],
        p.0[2],
        units::photometric(p, units::WHITE_EFFICACY_LM_PER_W)
    );
    if !scene.luminaires().is_empty() {
        let lm = scene.luminaire_flux_lm();
        eprintln!(
            "luminaires: {}, emitting {lm:.1} lm ({:.4} W of white light at {} lm/W)",
            scene.luminaires().len(),
            lm / scene.luminaire_lm_per_w(),
            scene.luminaire_lm_per_w()
        );
    }
    Ok((desc, scene, options))
}

/// Load, mesh, compute form factors and solve.
/// A solution saved by `radiosity solve --save`, rebuilt into its scene and mesh and
/// checked against them.
pub struct Saved {
    pub scene: Scene,
    pub mesh: radiosity::geometry::Mesh,
    pub solution: radiosity::solve::Solution,
    /// One solution per light group (the whole solution for a scene of one group).
    pub groups: Vec<radiosity::pipeline::GroupSolution>,
    /// The scene's length unit (m), for camera flags given in scene units.
    pub metres_per_unit: f64,
}

/// Read `--solution FILE`; `scene_arg` is the positional scene, which must be absent.
pub fn load_saved(
    path: &Path,
    scene_arg: Option<&std::path::PathBuf>,
    rep: &Reporter,
) -> Result<Saved> {
    if let Some(p) = scene_arg {
        bail!(
            "--solution {} already holds its scene; drop the scene argument {}",
            path.display(),
            p.display()
        );
    }
    // Nothing to solve: under MPI, rank 0 alone goes on (with the ranks it keeps).
    crate::dist::after_solve();
    let t = Instant::now();
    let bytes = std::fs::read(path)
        .with_context(|| format!("cannot read solution file {}", path.display()))?;
    let saved =
        radiosity_io::solution::load(&bytes).with_context(|| format!("{}", path.display()))?;
    let scene = Scene::build(&saved.scene)?;
    let mesh = radiosity::geometry::Mesh::build(scene.geometry(), saved.mesh)?;
    saved
        .check_mesh(&mesh)
        .with_context(|| format!("{}", path.display()))?;
    let names = scene.light_groups();
    let saved_names: Vec<&str> = saved.groups.iter().map(|g| g.name.as_str()).collect();
    if !saved.groups.is_empty()
        && saved_names != names.iter().map(String::as_str).collect::<Vec<_>>()
    {
        bail!(
            "{}: the saved solution's light groups ({}) are not its scene's ({})",
            path.display(),
            saved_names.join(", "),
            names.join(", ")
        );
    }
    let groups = saved.group_solutions(names.first().map_or(DEFAULT_GROUP, String::as_str));
    rep.record("load", t.elapsed());
    if crate::dist::is_root() {
        eprintln!(
            "solution: {} elements ({} / {})",
            mesh.len(),
            saved.method,
            saved.solver
        );
    }
    Ok(Saved {
        scene,
        mesh,
        solution: radiosity::solve::Solution {
            radiosity: saved.radiosity,
            irradiance: saved.irradiance,
        },
        groups,
        metres_per_unit: saved.scene.metres_per_unit,
    })
}

impl crate::args::DimArgs {
    /// `--dim`, parsed (`None` when not given).
    pub fn parsed(&self) -> Result<Option<Dimming>> {
        self.dim
            .as_deref()
            .map(Dimming::parse)
            .transpose()
            .map_err(anyhow::Error::new)
    }
}

/// `--dim`: the solution with the light groups at their factors, and the scene with its
/// lights dimmed alike (for what is computed from the lights after the solve: the final
/// gather's direct light, point calculations). Without `--dim`, both unchanged.
pub fn apply_dim(
    dim: &crate::args::DimArgs,
    scene: Scene,
    groups: &[radiosity::pipeline::GroupSolution],
    solution: radiosity::solve::Solution,
) -> Result<(Scene, radiosity::solve::Solution)> {
    let Some(d) = dim.parsed()? else {
        return Ok((scene, solution));
    };
    let combined = pipeline::combine(groups, &d)?;
    let listed: Vec<String> = groups
        .iter()
        .map(|g| format!("{} × {}", g.name, d.factor(&g.name)))
        .collect();
    eprintln!("light groups: {}", listed.join(", "));
    Ok((scene.dimmed(&d), combined))
}

pub fn solve_scene(args: &SceneArgs, opts: &SolveOptions, rep: &Reporter) -> Result<Solved> {
    let (desc, scene, file) = load_scene(args, rep)?;
    solve_loaded(desc, scene, &file, opts, rep)
}

/// Mesh, compute form factors and solve a loaded scene.
pub fn solve_loaded(
    desc: SceneDesc,
    scene: Scene,
    file: &FileOptions,
    opts: &SolveOptions,
    rep: &Reporter,
) -> Result<Solved> {
    let mut config = crate::config::solve_config(opts, desc.metres_per_unit, file)?;
    if opts.solver.is_none() && file.solver.is_none() {
        config.solver = pipeline::default_solver(&scene, config.mesh, config.memory_budget)?;
        if config.solver == radiosity::solve::SolverKind::Hierarchical && crate::dist::is_root() {
            eprintln!(
                "solver: hierarchical (the default for scenes of more than {} faces, or where \
                 the dense form factor matrix would exceed the memory budget of {:.1} GiB; \
                 --solver jacobi for the uniform one)",
                pipeline::HIERARCHICAL_ABOVE_FACES,
                config.memory_budget as f64 / (1u64 << 30) as f64
            );
        }
    }
    if crate::dist::size() > 1
        && crate::dist::is_root()
        && !radiosity::distribute::distributes(config.solver)
    {
        eprintln!(
            "note: the {} solver runs replicated under mpirun: every rank solves the whole \
             scene, so more ranks are no faster (jacobi, gauss-seidel, progressive and \
             hierarchical are distributed; docs/distributed.md)",
            config.solver.name()
        );
    }
    let (outcome, sent) = crate::dist::with(|comm| {
        pipeline::solve_on(&scene, &config, rep, comm).map(|o| (o, comm.bytes_sent()))
    })?;
    if crate::dist::size() > 1 {
        // What the benchmark of the distributed solve reads (bench/distributed/).
        let steps = outcome.history.len().max(1) as u64;
        crate::dist::line(&format!(
            "sent {sent} bytes in all, {} per solver step ({} steps), peak RSS {}",
            sent / steps,
            outcome.history.len(),
            crate::alloc::process_peak_rss()
                .map_or("unknown".to_string(), crate::progress::human_bytes)
        ));
    }
    // Under MPI, rank 0 alone goes on to print and write (with the ranks it keeps).
    crate::dist::after_solve();
    if crate::dist::is_root() {
        print_summary(&config, &outcome);
    }
    Ok(Solved {
        desc,
        scene,
        config,
        outcome,
    })
}

pub fn print_summary(config: &Config, o: &Outcome) {
    if let Some(h) = &o.hierarchy {
        eprintln!(
            "hierarchy: {} nodes ({} leaves, {} clusters), {} links, {} refinement passes, {} (threshold {:.3e} W/m²)",
            h.nodes,
            h.leaves,
            h.clusters,
            h.links,
            h.passes,
            crate::progress::human_bytes(h.memory_bytes as u64),
            h.threshold
        );
    }
    let st = &o.form_factor_stats;
    if o.hierarchy.is_some() {
        // No hemicube or ray-casting matrix: each link carries its own factor.
        eprintln!(
            "elements: {} (output mesh; no F: link factors by contour/area quadrature × sampled \
             visibility, Monte Carlo with a cluster)",
            o.mesh.len()
        );
    } else {
        print_uniform_form_factors(config, o);
    }
    eprintln!(
        "form factors: reciprocity error {}, row sums min {:.5} max {:.5} mean {:.5} (area-weighted {:.5})",
        match (st.reciprocity_error, o.hierarchy.is_some()) {
            (Some(r), _) => format!("{r:.3e}"),
            (None, true) => "0 by construction (one S = A_p F_pq = A_q F_qp per link)".into(),
            (None, false) if o.matrix_stored => {
                "n/a (F's rows are stored on different ranks)".into()
            }
            (None, false) => "n/a (F not stored)".into(),
        },
        st.row_sum_min,
        st.row_sum_max,
        st.row_sum_mean,
        st.row_sum_area_mean
    );
    let last = o.history.last();
    eprintln!(
        "solver {}: {} steps, residual {:.3e} of emitted power (tolerance {:.1e})",
        config.solver.name(),
        last.map(|p| p.iteration).unwrap_or(0),
        last.map(|p| p.residual).unwrap_or(0.0),
        config.stop.tolerance
    );
    let e = &o.energy;
    eprintln!(
        "power (W, R/G/B): emitted {:.4}/{:.4}/{:.4}, absorbed {:.4}/{:.4}/{:.4}, not delivered by F {:.4}/{:.4}/{:.4}; reciprocity/residual check {:.2e} (an identity of the solve, not a physics check)",
        e.emitted.0[0], e.emitted.0[1], e.emitted.0[2],
        e.absorbed.0[0], e.absorbed.0[1], e.absorbed.0[2],
        e.undelivered.0[0], e.undelivered.0[1], e.undelivered.0[2],
        e.check_error
    );
    let c = &o.self_check;
    let f3 = |x: [f64; 3]| format!("{:.2e}/{:.2e}/{:.2e}", x[0], x[1], x[2]);
    eprintln!(
        "self-check (fractions of emitted power, by {} probe rays per element): escaped {} ({}: {} by rays), back faces {}, closure error {} (probe noise {:.1e}); row sums ≤ {:.6} (element {}); hidden {:.6} m²",
        c.probe_rays_per_element,
        f3(c.escaped_fraction),
        if c.closed { "closed" } else { "open" },
        f3(c.escaped_fraction_by_rays),
        f3(c.back_face_fraction),
        f3(c.closure_error),
        c.probe_noise,
        c.row_sum_max,
        c.row_sum_max_element,
        c.hidden_area_m2
    );
    for w in &c.warnings {
        eprintln!("warning: self-check: {w}");
    }
}

/// The uniform solvers' line: elements, whether F was stored, the form factor method.
fn print_uniform_form_factors(config: &Config, o: &Outcome) {
    eprintln!(
        "elements: {} ({}), form factors: {}{}",
        o.mesh.len(),
        if o.matrix_stored {
            format!(
                "dense F stored, {:.1} MiB{}",
                (o.mesh.len() as f64).powi(2) * 4.0 / (1u64 << 20) as f64,
                match crate::dist::size() {
                    1 => String::new(),
                    n => format!(" in rows over {n} ranks"),
                }
            )
        } else {
            "F not stored: rows computed as shot".to_string()
        },
        config.form_factors.name(),
        match config.form_factors {
            radiosity::formfactor::Method::Hemicube {
                resolution,
                points,
                near_field,
            } => format!(" {points}×{points} × {resolution}², near field k = {near_field}"),
            radiosity::formfactor::Method::RayCast {
                samples,
                seed,
                near_field,
            } => format!(" {samples} rays/pair, seed {seed}, near field k = {near_field}"),
        }
    );
}

/// Check every output path of a command before it computes: each writable (its folder
/// exists and takes a new file), none a folder, and no path given twice (compared after
/// resolving the folder, so `a.csv` and `./a.csv` are the same file).
pub fn check_output_paths(paths: &[&Path]) -> Result<()> {
    let mut seen: Vec<std::path::PathBuf> = Vec::new();
    for p in paths {
        check_output_path(p)?;
        let key = resolved(p);
        if seen.contains(&key) {
            bail!("{} is given for two different outputs", p.display());
        }
        seen.push(key);
    }
    Ok(())
}

/// The folder of an output path, `.` for a bare file name.
fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// The path with its folder resolved (symlinks, `..`), for comparing outputs.
fn resolved(path: &Path) -> std::path::PathBuf {
    let dir = std::fs::canonicalize(folder_of(path)).unwrap_or_else(|_| folder_of(path).into());
    match path.file_name() {
        Some(n) => dir.join(n),
        None => dir,
    }
}

pub fn check_output_path(path: &Path) -> Result<()> {
    // Under MPI only rank 0 writes (and its file system is the one that counts).
    if !crate::dist::is_root() {
        return Ok(());
    }
    let dir = folder_of(path);
    if !dir.is_dir() {
        bail!(
            "cannot write {}: the folder {} does not exist",
            path.display(),
            dir.display()
        );
    }
    if path.is_dir() {
        bail!("cannot write {}: it is a folder", path.display());
    }
    // That the folder takes a new file: made and removed again at once.
    let probe = temporary_beside(path, "probe");
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
        }
        Err(e) => bail!("cannot write {}: {e}", path.display()),
    }
    Ok(())
}

/// A hidden file name beside `path` for this process, `.NAME.KIND<pid>`.
fn temporary_beside(path: &Path, kind: &str) -> std::path::PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "out".into());
    folder_of(path).join(format!(".{name}.{kind}{}", std::process::id()))
}

/// All the output files of one run, written all or nothing: each is written in full to a
/// temporary file beside its target when staged; [`Outputs::commit`] renames them all into
/// place. Should staging or a rename fail, or the run end without a commit, every
/// temporary is removed, and so is every output this run had already renamed, so that
/// no output of a failed run is left.
#[derive(Default)]
pub struct Outputs {
    staged: Vec<(std::path::PathBuf, std::path::PathBuf)>,
}

impl Outputs {
    pub fn new() -> Outputs {
        Outputs::default()
    }

    /// Stage `bytes` for `path`.
    pub fn bytes(&mut self, path: &Path, bytes: &[u8]) -> Result<()> {
        self.with(path, |w| {
            use std::io::Write;
            w.write_all(bytes)
        })
    }

    /// Stage the file `write` streams for `path`.
    pub fn with(
        &mut self,
        path: &Path,
        write: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
    ) -> Result<()> {
        use std::io::Write;
        let tmp = temporary_beside(path, "tmp");
        let res = std::fs::File::create(&tmp).and_then(|f| {
            let mut w = std::io::BufWriter::with_capacity(1 << 20, f);
            write(&mut w)?;
            w.flush()?;
            w.get_ref().sync_all()
        });
        if let Err(e) = res {
            let _ = std::fs::remove_file(&tmp);
            return Err(anyhow::Error::new(e).context(format!("cannot write {}", path.display())));
        }
        self.staged.push((tmp, path.to_path_buf()));
        Ok(())
    }

    /// Rename every staged file into place; the paths written, in staging order.
    pub fn commit(mut self) -> Result<Vec<std::path::PathBuf>> {
        let staged = std::mem::take(&mut self.staged);
        let mut done: Vec<std::path::PathBuf> = Vec::new();
        for (k, (tmp, path)) in staged.iter().enumerate() {
            if let Err(e) = std::fs::rename(tmp, path) {
                for p in &done {
                    let _ = std::fs::remove_file(p);
                }
                for (t, _) in &staged[k..] {
                    let _ = std::fs::remove_file(t);
                }
                return Err(
                    anyhow::Error::new(e).context(format!("cannot write {}", path.display()))
                );
            }
            done.push(path.clone());
        }
        Ok(done)
    }
}

impl Drop for Outputs {
    fn drop(&mut self) {
        for (tmp, _) in &self.staged {
            let _ = std::fs::remove_file(tmp);
        }
    }
}

/// Write one file at once (see [`Outputs`]): a failure never leaves a partial output.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut out = Outputs::new();
    out.bytes(path, bytes)?;
    out.commit().map(|_| ())
}
