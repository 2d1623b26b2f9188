//! Photometric outputs: the per-element CSV, the workplane illuminance grid CSV, and the
//! false-colour PNG. Columns and units are documented in `docs/output.md`.

use radiosity::geometry::{FaceId, Mesh};
use radiosity::photometry::workplane::IlluminanceGrid;
use radiosity::photometry::{Convention, ElementPhotometry};
use radiosity::render::falsecolour::Rgb8Image;
use radiosity::scene::Scene;
use radiosity::{Error, ErrorKind, Result};
use std::io::Write;

/// The header line of the per-element photometry CSV (without newline).
pub const ELEMENTS_HEADER: &str = "element,object,face,area_m2,centroid_x_m,centroid_y_m,\
centroid_z_m,luminance_cd_m2,illuminance_lux,exitance_lm_m2";

fn io(e: std::io::Error) -> Error {
    Error::new(ErrorKind::Io, format!("writing CSV: {e}"))
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// One line per element, in element order: its object (` (back)` appended for the back
/// side of a two-sided face), 1-based input face, area (m²), centroid (m), luminance
/// (cd/m²), illuminance (lux) and luminous exitance (lm/m²). Numbers in the shortest form
/// that reads back exactly.
///
/// Errors: [`ErrorKind::Mismatch`] when `p` is not one value per element of `mesh`;
/// [`ErrorKind::Io`] when writing fails.
pub fn write_elements_csv(
    scene: &Scene,
    mesh: &Mesh,
    p: &ElementPhotometry,
    out: &mut impl Write,
) -> Result<()> {
    let n = mesh.len();
    if p.luminance_cd_m2.len() != n || p.illuminance_lux.len() != n || p.exitance_lm_m2.len() != n {
        return Err(Error::new(
            ErrorKind::Mismatch,
            format!(
                "photometry of {} elements for a mesh of {n}",
                p.luminance_cd_m2.len()
            ),
        ));
    }
    writeln!(out, "{ELEMENTS_HEADER}").map_err(io)?;
    for e in 0..n {
        let f: FaceId = mesh.element_face[e];
        let c = mesh.element_centroid[e];
        let side = if scene.face_is_back_side(f) {
            " (back)"
        } else {
            ""
        };
        writeln!(
            out,
            "{e},{},{},{},{},{},{},{},{},{}",
            csv_field(&format!("{}{side}", scene.face_object_name(f))),
            scene.face_input_index(f) + 1,
            mesh.element_area[e],
            c.x,
            c.y,
            c.z,
            p.luminance_cd_m2[e],
            p.illuminance_lux[e],
            p.exitance_lm_m2[e]
        )
        .map_err(io)?;
    }
    Ok(())
}

/// The convention in words, for file headers: `179 lm/W × (0.265 R + 0.670 G + 0.065 B)`.
pub fn describe_convention(c: &Convention) -> String {
    let w = c.weights;
    format!(
        "{} lm/W x ({} R + {} G + {} B)",
        c.efficacy_lm_per_w, w[0], w[1], w[2]
    )
}

/// The grid as CSV: a first line `# ...` stating the plane, the layout, the spacing, the
/// area, the convention and the statistics (min, mean, max in lux, U0 = min/mean), then
/// the header `U_m,V_m,illuminance_lux` (U, V the plane's axes, e.g. `x_m,z_m` for y up)
/// and one row per point, v outer, u inner (row j, column i of the grid), each at its
/// cell's centre.
///
/// Errors ([`ErrorKind::Io`]): writing fails.
pub fn write_grid_csv(
    grid: &IlluminanceGrid,
    convention: &Convention,
    out: &mut impl Write,
) -> Result<()> {
    let (up, u, v) = grid.up.names();
    let a = grid.area;
    writeln!(
        out,
        "# illuminance (lux) on the plane {up} = {} m facing +{up}: {} x {} points at cell \
         centres, spacing {} m ({u}) x {} m ({v}), area {u} {}..{} m, {v} {}..{} m; \
         lux = {} of the irradiance in W/m2; min {} mean {} max {} lux, U0 {}",
        grid.height_m,
        grid.nu,
        grid.nv,
        grid.du_m,
        grid.dv_m,
        a.u_min,
        a.u_max,
        a.v_min,
        a.v_max,
        describe_convention(convention),
        grid.min_lux(),
        grid.mean_lux(),
        grid.max_lux(),
        grid.uniformity()
    )
    .map_err(io)?;
    writeln!(out, "{u}_m,{v}_m,illuminance_lux").map_err(io)?;
    for j in 0..grid.nv {
        for i in 0..grid.nu {
            let (x, y) = grid.coords(i, j);
            writeln!(out, "{x},{y},{}", grid.illuminance_lux[j * grid.nu + i]).map_err(io)?;
        }
    }
    Ok(())
}

/// An 8-bit RGB image as a complete PNG file in memory (the bytes are written as they
/// are: sRGB values, no tone mapping).
///
/// Errors: an empty image, or one with more than 2³² − 1 pixels a side
/// ([`ErrorKind::InvalidConfig`]); a buffer that is not `3 × width × height` bytes
/// ([`ErrorKind::Mismatch`]); encoding failures ([`ErrorKind::Io`]).
pub fn encode_rgb8_png(image: &Rgb8Image) -> Result<Vec<u8>> {
    let (w, h) = crate::image::check_size(image.width, image.height)?;
    if image
        .width
        .checked_mul(image.height)
        .and_then(|n| n.checked_mul(3))
        != Some(image.data.len())
    {
        return Err(Error::new(
            ErrorKind::Mismatch,
            format!(
                "image of {}×{} pixels holds {} bytes, not 3 per pixel",
                image.width,
                image.height,
                image.data.len()
            ),
        ));
    }
    let mut out = Vec::new();
    crate::image::write_rgb8_png(&image.data, w, h, &mut out)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use radiosity::photometry::workplane::{Rect, UpAxis};
    use radiosity::Rgb;

    #[test]
    fn grid_csv_layout() {
        let grid = IlluminanceGrid {
            up: UpAxis::Y,
            height_m: 0.85,
            area: Rect {
                u_min: 0.0,
                u_max: 2.0,
                v_min: 1.0,
                v_max: 2.0,
            },
            nu: 2,
            nv: 1,
            du_m: 1.0,
            dv_m: 1.0,
            irradiance_w_m2: vec![Rgb::ONE, Rgb::splat(3.0)],
            illuminance_lux: vec![100.0, 300.0],
        };
        let mut buf = Vec::new();
        write_grid_csv(&grid, &Convention::RADIANCE, &mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines[0].starts_with("# illuminance (lux) on the plane y = 0.85 m facing +y"));
        assert!(lines[0].contains("179 lm/W x (0.265 R + 0.67 G + 0.065 B)"));
        assert!(lines[0].contains("min 100 mean 200 max 300 lux, U0 0.5"));
        assert_eq!(
            &lines[1..],
            ["x_m,z_m,illuminance_lux", "0.5,1.5,100", "1.5,1.5,300"]
        );
    }

    #[test]
    fn png_round_trips_the_bytes() {
        let img = Rgb8Image {
            width: 3,
            height: 2,
            data: (0..18).map(|k| (k * 14) as u8).collect(),
        };
        let png = encode_rgb8_png(&img).unwrap();
        let back = image::load_from_memory_with_format(&png, image::ImageFormat::Png)
            .unwrap()
            .into_rgb8();
        assert_eq!((back.width(), back.height()), (3, 2));
        assert_eq!(back.into_raw(), img.data);
        let bad = Rgb8Image {
            data: vec![0; 17],
            ..img.clone()
        };
        assert_eq!(encode_rgb8_png(&bad).unwrap_err().kind, ErrorKind::Mismatch);
        let empty = Rgb8Image {
            width: 0,
            height: 2,
            data: vec![],
        };
        assert_eq!(
            encode_rgb8_png(&empty).unwrap_err().kind,
            ErrorKind::InvalidConfig
        );
    }
}
