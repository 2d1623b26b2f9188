//! `radiosity render`: solve (or load a saved solution) and write an image.

use super::{check_output_path, load_scene, solve_loaded, write_atomic};
use crate::args::RenderArgs;
use crate::progress::Reporter;
use anyhow::{bail, Context, Result};
use radiosity::geometry::Mesh;
use radiosity::render::{render, RenderSettings};
use radiosity::scene::{Camera, Scene};
use radiosity::solve::{series::NeumannSeries, Solver, System};
use radiosity::Rgb;
use radiosity_io::image::{encode, ImageFormat};
use std::path::{Path, PathBuf};
use std::time::Instant;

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

fn bounce_path(out: &Path, k: usize) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    let ext = out
        .extension()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    out.with_file_name(format!("{stem}-bounce{k}.{ext}"))
}

pub fn run(args: &RenderArgs) -> Result<()> {
    let out = args.output.clone().unwrap_or_else(|| default_output(args));
    check_output_path(&out)?;
    let format = ImageFormat::from_path(&out)?;
    let settings = RenderSettings::new(args.width, args.height, args.samples)?;
    if !args.exposure.is_finite() {
        bail!(
            "--exposure must be a finite number of EV, got {}",
            args.exposure
        );
    }
    let rep = Reporter::new(false);

    // Either a saved solution, or a solve now. The camera is checked before any solving.
    let (scene, mesh, radiosity, camera, bounce_terms): (
        Scene,
        Mesh,
        Vec<Rgb>,
        Camera,
        Vec<Vec<Rgb>>,
    ) = if let Some(sol) = &args.solution {
        if args.bounces {
            bail!("--bounces needs a solve (the per-bounce terms are not saved); drop --solution");
        }
        if let Some(p) = &args.scene.scene {
            bail!(
                "--solution {} already holds its scene; drop the scene argument {}",
                sol.display(),
                p.display()
            );
        }
        let t = Instant::now();
        let bytes = std::fs::read(sol)
            .with_context(|| format!("cannot read solution file {}", sol.display()))?;
        let saved =
            radiosity_io::solution::load(&bytes).with_context(|| format!("{}", sol.display()))?;
        let scene = Scene::build(&saved.scene)?;
        let camera = crate::config::camera(&scene, &args.camera, saved.scene.metres_per_unit)?;
        let mesh = Mesh::build(scene.geometry(), saved.mesh)?;
        saved
            .check_mesh(&mesh)
            .with_context(|| format!("{}", sol.display()))?;
        rep.record("load", t.elapsed());
        eprintln!(
            "solution: {} elements ({} / {})",
            mesh.len(),
            saved.method,
            saved.solver
        );
        (scene, mesh, saved.radiosity, camera, Vec::new())
    } else {
        let (desc, scene, file) = load_scene(&args.scene, &rep)?;
        let camera = crate::config::camera(&scene, &args.camera, desc.metres_per_unit)?;
        let s = solve_loaded(desc, scene, &file, &args.solve, &rep)?;
        let mut terms = Vec::new();
        if args.bounces {
            let Some(m) = &s.outcome.matrix else {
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
        (
            s.scene,
            s.outcome.mesh,
            s.outcome.solution.radiosity,
            camera,
            terms,
        )
    };

    let t = Instant::now();
    let verts = mesh.vertex_values(&radiosity);
    let image = render(scene.geometry(), &mesh, &verts, &camera, &settings);
    let bytes = encode(&image, format, args.exposure, args.tone_map)?;
    rep.record("render", t.elapsed());
    let mut bounce_files = Vec::new();
    for (k, term) in bounce_terms.iter().enumerate() {
        let img = render(
            scene.geometry(),
            &mesh,
            &mesh.vertex_values(term),
            &camera,
            &settings,
        );
        bounce_files.push((
            bounce_path(&out, k),
            encode(&img, format, args.exposure, args.tone_map)?,
        ));
    }
    write_atomic(&out, &bytes)?;
    eprintln!(
        "wrote {} ({}×{}, {}×{} samples per pixel, {}, camera '{}')",
        out.display(),
        settings.width,
        settings.height,
        settings.samples,
        settings.samples,
        match format {
            ImageFormat::Png =>
                format!("PNG at {:+} EV, tone map {}", args.exposure, args.tone_map),
            ImageFormat::Exr => "EXR, linear radiance in W/(m² sr)".to_string(),
            ImageFormat::Hdr => "Radiance HDR, linear radiance in W/(m² sr)".to_string(),
        },
        camera.name
    );
    for (p, b) in bounce_files {
        write_atomic(&p, &b)?;
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}
