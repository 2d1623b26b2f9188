//! `radiosity render`: solve (or load a saved solution) and write an image.

use super::apply_dim;
use super::{check_output_path, load_saved, load_scene, solve_loaded, Outputs};
use crate::args::{RenderArgs, Renderer};
use crate::progress::Reporter;
use anyhow::{bail, Result};
use radiosity::geometry::Mesh;
use radiosity::render::raytrace::{GatherSettings, Shading, TraceSettings, Tracer};
use radiosity::render::tonemap::{auto_exposure, AUTO_EXPOSURE_KEY};
use radiosity::render::{render, surface_pixels, RenderSettings};
use radiosity::scene::{Camera, Scene};
use radiosity::solve::{series::NeumannSeries, Solution, Solver, System};
use radiosity::Rgb;
use radiosity_io::image::{encode, ImageFormat};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Hemicube resolution of a solve for a render with the final gather (unless given).
pub const RENDER_HEMICUBE_RES: usize = 32;
/// Hemicubes per element axis of a solve for a render with the final gather.
pub const RENDER_HEMICUBES_PER_AXIS: usize = 1;

/// The exposure a PNG was written at, EV.
#[derive(Clone, Copy, Debug)]
enum Exposure {
    /// Chosen from the image by [`auto_exposure`].
    Auto(f64),
    /// Given by --exposure (or 0 for the formats that ignore it).
    Fixed(f64),
}

impl Exposure {
    fn ev(self) -> f64 {
        match self {
            Exposure::Auto(ev) | Exposure::Fixed(ev) => ev,
        }
    }
}

fn default_output(args: &RenderArgs) -> PathBuf {
    match &args.scene.scene {
        None => PathBuf::from("cornell.png"),
        Some(p) => {
            let stem = p
                .file_stem()
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_else(|| "render".into());
            PathBuf::from(format!("{stem}.png"))
        }
    }
}

/// What a render works from: the scene, its mesh and solution, the views (camera and
/// output path) and, with --bounces, the per-bounce radiosity terms (W/m²).
type Loaded = (Scene, Mesh, Solution, Vec<View>, Vec<Vec<Rgb>>);

/// One image to make: the camera, the file, and the image size.
type View = (Camera, PathBuf, RenderSettings);

fn view(args: &RenderArgs, cam: Camera, path: PathBuf) -> Result<View> {
    let (w, h) = radiosity::defaults::image_size(args.width, args.height, cam.film_px);
    let settings = RenderSettings::new(w, h, args.samples)?;
    Ok((cam, path, settings))
}

/// Every view to render, checked before any solving: the chosen camera to OUTPUT, or
/// with --all-cameras each of the scene's to OUTPUT-CAMERA.EXT.
fn views(args: &RenderArgs, scene: &Scene, unit: f64, out: &Path) -> Result<Vec<View>> {
    if !args.all_cameras {
        let cam = crate::config::camera(scene, &args.camera, unit)?;
        return Ok(vec![view(args, cam, out.to_path_buf())?]);
    }
    if args.camera.camera.is_some() {
        bail!("--all-cameras renders every camera of the scene; drop --camera");
    }
    if scene.cameras().is_empty() {
        bail!("--all-cameras: the scene has no cameras");
    }
    let mut v: Vec<View> = Vec::new();
    for c in scene.cameras() {
        let mut one = args.camera.clone();
        one.camera = Some(c.name.clone());
        let cam = crate::config::camera(scene, &one, unit)?;
        let path = camera_path(out, &c.name);
        if v.iter().any(|(_, p, _)| *p == path) {
            bail!(
                "--all-cameras: two cameras would both be written to {}",
                path.display()
            );
        }
        v.push(view(args, cam, path)?);
    }
    Ok(v)
}

/// OUTPUT-SUFFIX.EXT next to OUTPUT.
fn suffixed(out: &Path, suffix: &str) -> PathBuf {
    let part = |s: Option<&std::ffi::OsStr>| s.map(|s| s.to_string_lossy().to_string());
    let (stem, ext) = (part(out.file_stem()), part(out.extension()));
    out.with_file_name(format!(
        "{}-{suffix}.{}",
        stem.unwrap_or_default(),
        ext.unwrap_or_default()
    ))
}

/// OUTPUT-camera.EXT, the camera's name made safe for a file name.
fn camera_path(out: &Path, camera: &str) -> PathBuf {
    let safe: String = camera
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    suffixed(out, &safe)
}

fn bounce_path(out: &Path, k: usize) -> PathBuf {
    suffixed(out, &format!("bounce{k}"))
}

pub fn run(args: &RenderArgs) -> Result<()> {
    let out = args.output.clone().unwrap_or_else(|| default_output(args));
    check_output_path(&out)?;
    let format = ImageFormat::from_path(&out)?;
    // The image size is checked here when it does not depend on the camera.
    RenderSettings::new(
        args.width.unwrap_or(radiosity::defaults::IMAGE_WIDTH),
        args.height.unwrap_or(radiosity::defaults::IMAGE_HEIGHT),
        args.samples,
    )?;
    if let Some(ev) = args.exposure.filter(|ev| !ev.is_finite()) {
        bail!("--exposure must be a finite number of EV, got {ev}");
    }
    let rep = Reporter::new(false);
    if args.renderer == Renderer::Raytrace {
        // Under MPI every rank traces a band of rows after the solve.
        crate::dist::keep_ranks();
    }
    if args.final_gather && args.renderer == Renderer::Raster {
        bail!("--final-gather needs --renderer raytrace");
    }
    let final_gather = args.renderer == Renderer::Raytrace && !args.no_final_gather;
    if args.dim.parsed()?.is_some() && args.bounces {
        bail!("--bounces writes the solve's own bounces; it does not take --dim");
    }

    // Either a saved solution, or a solve now. The camera is checked before any solving.
    let (scene, mesh, solution, views, bounce_terms): Loaded = if let Some(sol) = &args.solution {
        if args.bounces {
            bail!("--bounces needs a solve (the per-bounce terms are not saved); drop --solution");
        }
        let ignored = args.solve.solve_flags_given();
        if !ignored.is_empty() {
            bail!(
                "{} shape{} a solve, but --solution renders one already saved; drop {}, or \
                 drop --solution to solve again",
                ignored.join(", "),
                if ignored.len() == 1 { "s" } else { "" },
                if ignored.len() == 1 { "it" } else { "them" }
            );
        }
        let s = load_saved(sol, args.scene.scene.as_ref(), &rep)?;
        let views = views(args, &s.scene, s.metres_per_unit, &out)?;
        let (scene, solution) = apply_dim(&args.dim, s.scene, &s.groups, s.solution)?;
        (scene, s.mesh, solution, views, Vec::new())
    } else {
        let (desc, scene, file) = load_scene(&args.scene, &rep)?;
        let views = views(args, &scene, desc.metres_per_unit, &out)?;
        let mut opts = args.solve.clone();
        if final_gather {
            // The final gather recomputes the direct light per pixel and gathers the
            // indirect at every vertex, so the solve's hemicubes can be coarse: one per
            // element at 32² pixels unless asked otherwise (validation/README.md).
            if opts.hemicube_res.is_none() && file.hemicube_res.is_none() {
                opts.hemicube_res = Some(RENDER_HEMICUBE_RES);
            }
            if opts.hemicubes_per_axis.is_none() && file.hemicubes_per_axis.is_none() {
                opts.hemicubes_per_axis = Some(RENDER_HEMICUBES_PER_AXIS);
            }
        }
        let s = solve_loaded(desc, scene, &file, &opts, &rep)?;
        let mut terms = Vec::new();
        if args.bounces {
            let Some(m) = &s.outcome.matrix else {
                if crate::dist::size() > 1 {
                    bail!("--bounces needs the whole form factor matrix in one process, and under mpirun its rows are split over the ranks: run it without mpirun");
                }
                bail!("--bounces needs the form factor matrix stored (it did not fit --memory-budget)");
            };
            let system: &System = &s.outcome.system;
            let mut series = NeumannSeries::new(system, m);
            // Up to 8 bounces, or as many as the solve needed if fewer.
            let k = s.outcome.history.len().clamp(1, 8);
            terms.push(series.term().to_vec());
            for _ in 0..k {
                series.step();
                terms.push(series.term().to_vec());
            }
        }
        let (scene, solution) =
            apply_dim(&args.dim, s.scene, &s.outcome.groups, s.outcome.solution)?;
        (scene, s.outcome.mesh, solution, views, terms)
    };

    let t = Instant::now();
    let shading = if final_gather {
        Shading::FinalGather(GatherSettings {
            shadow_samples: args.shadow_samples,
            indirect_samples: args.indirect_samples,
            hemicube_resolution: args.gather_resolution,
        })
    } else {
        Shading::Smooth
    };
    let tracer = match args.renderer {
        Renderer::Raytrace => Some(Tracer::new(&scene, &mesh, &solution, shading)?),
        Renderer::Raster => None,
    };
    // The tracer interpolates from its own vertex values; the rasterizer needs them here.
    let verts = match tracer {
        Some(_) => Vec::new(),
        None => mesh.vertex_values(&solution.radiosity),
    };
    let mut files = Vec::new();
    let emitting = scene.emitting_faces();
    for (cam, path, settings) in &views {
        let settings = *settings;
        let image = match &tracer {
            Some(tr) => {
                let ts = TraceSettings::new(settings, args.edge_samples, shading)?;
                crate::dist::with(|comm| tr.render_on(cam, &ts, comm))
            }
            None => render(scene.geometry(), &mesh, &verts, cam, &settings),
        };
        if !crate::dist::is_root() {
            continue;
        }
        let exposure = match (format, args.exposure) {
            (_, Some(ev)) => Exposure::Fixed(ev),
            (ImageFormat::Png, None) => {
                let mask = surface_pixels(scene.geometry(), &emitting, cam, &settings);
                let auto = auto_exposure(&image, Some(&mask));
                if auto.pixels == 0 {
                    eprintln!(
                        "exposure: auto found no lit surface to measure in camera '{}'; 0 EV",
                        cam.name
                    );
                } else {
                    eprintln!(
                        "exposure: auto, {:+.1} EV (camera '{}': log-average luminance {:.4e} \
                         W/(m² sr) over {} pixels to {AUTO_EXPOSURE_KEY}; --exposure EV fixes it)",
                        auto.ev, cam.name, auto.log_average, auto.pixels
                    );
                }
                Exposure::Auto(auto.ev)
            }
            (_, None) => Exposure::Fixed(0.0),
        };
        files.push((
            path.clone(),
            encode(&image, format, exposure.ev(), args.tone_map)?,
            cam.name.clone(),
            exposure,
            settings,
        ));
    }
    // Under MPI, the other ranks have traced their rows: rank 0 alone writes.
    crate::dist::end_unless_root();
    rep.record("render", t.elapsed());
    let (camera, _, settings) = &views[0];
    let mut bounce_files = Vec::new();
    for (k, term) in bounce_terms.iter().enumerate() {
        let img = render(
            scene.geometry(),
            &mesh,
            &mesh.vertex_values(term),
            camera,
            settings,
        );
        // The bounces share the full image's exposure, so that they compare.
        bounce_files.push((
            bounce_path(&out, k),
            encode(&img, format, files[0].3.ev(), args.tone_map)?,
        ));
    }
    // All or nothing: every image staged, then all renamed into place.
    let mut staged = Outputs::new();
    for (path, bytes, _, _, _) in &files {
        staged.bytes(path, bytes)?;
    }
    for (p, b) in &bounce_files {
        staged.bytes(p, b)?;
    }
    staged.commit()?;
    for (path, _, name, exposure, settings) in &files {
        eprintln!(
            "wrote {} ({}×{}, {}×{} samples per pixel, {}, {}, camera '{}')",
            path.display(),
            settings.width,
            settings.height,
            settings.samples,
            settings.samples,
            match args.renderer {
                Renderer::Raytrace if final_gather => "ray traced with final gather",
                Renderer::Raytrace => "ray traced",
                Renderer::Raster => "rasterized",
            },
            match format {
                ImageFormat::Png => format!(
                    "PNG at {:+.1} EV{}, tone map {}",
                    exposure.ev(),
                    match exposure {
                        Exposure::Auto(_) => " (auto)",
                        Exposure::Fixed(_) => "",
                    },
                    args.tone_map
                ),
                ImageFormat::Exr => "EXR, linear radiance in W/(m² sr)".to_string(),
                ImageFormat::Hdr => "Radiance HDR, linear radiance in W/(m² sr)".to_string(),
            },
            name
        );
    }
    for (p, _) in &bounce_files {
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}
