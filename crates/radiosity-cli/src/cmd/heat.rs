//! `radiosity heat`: radiative exchange in a gray diffuse enclosure over the view factors
//! of a mesh — net flux (W/m²), power (W) and temperature (K) per face and per group.

use super::viewfactors::{compute, csv_field, prepare};
use super::{check_output_paths, Outputs};
use crate::args::HeatArgs;
use crate::progress::Reporter;
use anyhow::{bail, Context, Result};
use radiosity::thermal::{self, Condition};
use radiosity_io::heat;
use std::time::Instant;

pub fn run(args: &HeatArgs) -> Result<()> {
    let outputs: Vec<&std::path::Path> = [args.output.as_ref(), args.group_csv.as_ref()]
        .into_iter()
        .flatten()
        .map(|p| p.as_path())
        .collect();
    check_output_paths(&outputs)?;
    if let Some(t) = args.ambient {
        if !(t >= 0.0 && t.is_finite()) {
            bail!("--ambient {t} K must be a finite temperature ≥ 0 K");
        }
    }
    let name = args.conditions.display().to_string();
    let text = std::fs::read_to_string(&args.conditions)
        .with_context(|| format!("cannot read conditions file {name}"))?;
    let ext = args
        .conditions
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let spec = match ext.as_str() {
        "toml" => heat::parse_heat_toml(&text, &name)?,
        "csv" => heat::parse_heat_csv(&text, &name)?,
        _ => bail!("{name}: conditions must be a .toml or .csv file (docs/heat.md)"),
    };
    let rep = Reporter::new(false);
    let prepared = prepare(&args.scene, &args.vf, &rep)?;
    // Resolve before the long computation, so that a bad name fails at once.
    let groups: Vec<&str> = prepared.group.iter().map(String::as_str).collect();
    let conditions = heat::resolve(&spec, &groups)?;
    let (vf, _, _) = compute(&prepared, &args.vf, &rep)?;
    let ambient = args.ambient.or(spec.ambient_temperature);
    let t = Instant::now();
    let sol = thermal::solve(&vf, &conditions, ambient, args.solve_tolerance)?;
    rep.record("heat", t.elapsed());
    let total: f64 = sol.net_power.iter().sum();
    let largest = sol.net_power.iter().fold(0.0f64, |m, q| m.max(q.abs()));
    eprintln!(
        "heat: {} GMRES iterations, residual {:.2e}; Σ net power {:.6e} W, to the ambient at {} K {:.6e} W (balance {:.2e} of the largest |Q| {:.6e} W)",
        sol.iterations,
        sol.residual,
        total,
        ambient.unwrap_or(0.0),
        sol.power_to_ambient,
        if largest > 0.0 { (total - sol.power_to_ambient).abs() / largest } else { 0.0 },
        largest
    );
    // Per group.
    let mut names: Vec<&str> = Vec::new();
    for g in &groups {
        if !names.contains(g) {
            names.push(g);
        }
    }
    let mut group_csv =
        String::from("group,area_m2,net_power_W,mean_net_flux_W_per_m2,mean_temperature_K\n");
    for g in &names {
        let rows: Vec<usize> = (0..groups.len()).filter(|&i| groups[i] == *g).collect();
        let area: f64 = rows.iter().map(|&i| vf.areas()[i]).sum();
        let power: f64 = rows.iter().map(|&i| sol.net_power[i]).sum();
        let temp: f64 = rows
            .iter()
            .map(|&i| sol.temperature[i] * vf.areas()[i])
            .sum::<f64>()
            / area;
        eprintln!(
            "  {g:>16}: {area:.6} m², net power {power:+.6e} W, mean flux {:+.6e} W/m², mean temperature {temp:.3} K",
            power / area
        );
        group_csv.push_str(&format!(
            "{},{area},{power},{},{temp}\n",
            csv_field(g),
            power / area
        ));
    }
    let mut out = Outputs::new();
    if let Some(p) = &args.output {
        let mut s = String::from(
            "index,group,input_face,centroid_x_m,centroid_y_m,centroid_z_m,area_m2,emissivity,condition,temperature_K,net_flux_W_per_m2,net_power_W,radiosity_W_per_m2,irradiance_W_per_m2\n",
        );
        for i in 0..vf.len() {
            let c = &conditions[i];
            let kind = match c.condition {
                Condition::Temperature(_) => "temperature",
                Condition::NetFlux(_) => "flux",
                Condition::Adiabatic => "adiabatic",
            };
            // Where the row lies, so that a subdivided mesh (--max-face-size) maps back
            // onto the geometry: the input face it came from and its centroid.
            let (pts, k) = prepared
                .geometry
                .face_points(radiosity::geometry::FaceId(i as u32));
            let c3 = radiosity::geometry::polygon::centroid(&pts[..k]);
            s.push_str(&format!(
                "{i},{},{},{},{},{},{},{},{kind},{},{},{},{},{}\n",
                csv_field(groups[i]),
                prepared.parent[i].0,
                c3.x,
                c3.y,
                c3.z,
                vf.areas()[i],
                c.emissivity,
                sol.temperature[i],
                sol.net_flux[i],
                sol.net_power[i],
                sol.radiosity[i],
                sol.irradiance[i]
            ));
        }
        out.bytes(p, s.as_bytes())?;
    }
    if let Some(p) = &args.group_csv {
        out.bytes(p, group_csv.as_bytes())?;
    }
    for p in out.commit()? {
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}
