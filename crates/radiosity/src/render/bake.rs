//! Baked colours: a solution as a plain triangle mesh with per-vertex values, for export
//! to other tools (viewers, game engines, point-cloud software).
//!
//! Vertices are the mesh's own ([`Mesh::vertices`]): shared by the elements of one surface,
//! with the radiosity of [`Mesh::vertex_values`] (the area-weighted mean of the elements
//! around the vertex), so values interpolate without seams inside a surface. Surfaces do
//! not share vertices (a crease or a material change is a discontinuity of radiosity), and
//! the two sides of a two-sided material are two surfaces already (the back twin faces),
//! so each side gets its own triangles, counter-clockwise seen from its front.
//!
//! Where surfaces meet, their grids along the common edge may differ (a light of 3
//! elements a side in a ceiling of 7): a vertex of one would lie inside an edge of the
//! other, a T-junction that rasterizers show as a crack. [`bake`] inserts such vertices
//! into the edge that lacks them, with the value interpolated linearly along that edge (so
//! the shading does not change), and triangulates the element around them; every edge on a
//! surface's boundary then has the same vertex positions on both sides.

use crate::error::{Error, ErrorKind, Result};
use crate::geometry::{ElementId, ElementKind, Geometry, Mesh};
use crate::math::{Aabb, Rgb, Vec3, PI};
use std::collections::HashMap;

/// A triangle mesh with per-vertex radiosity and display colour.
#[derive(Clone, Debug, PartialEq)]
pub struct BakedMesh {
    /// Vertex positions, m, in the scene's own axes (unchanged).
    pub positions: Vec<Vec3>,
    /// Per vertex: radiosity, W/m², unscaled.
    pub radiosity: Vec<Rgb>,
    /// Per vertex: display colour, linear RGB in [0, 1]: the radiance B/π (W/(m² sr)) ×
    /// 2^[`BakedMesh::exposure_ev`], clamped (see [`display_colour`]).
    pub colour: Vec<Rgb>,
    /// Triangles: indices into the vertex arrays, counter-clockwise seen from the front of
    /// their surface.
    pub triangles: Vec<[u32; 3]>,
    /// Per triangle: the element it is part of.
    pub triangle_element: Vec<ElementId>,
    /// The exposure of [`BakedMesh::colour`], EV (stops).
    pub exposure_ev: f64,
}

impl BakedMesh {
    /// Bounding box of the vertices, m.
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        self.positions.iter().for_each(|&p| b.grow(p));
        b
    }
}

/// The display colour of a radiosity B (W/m²): the radiance B/π (W/(m² sr)) ×
/// 2^`exposure_ev`, each channel clamped to [0, 1] (linear, not sRGB-encoded). At 0 EV
/// a radiance of 1 W/(m² sr) is white, as in [`super::tonemap::to_srgb8`].
pub fn display_colour(radiosity: Rgb, exposure_ev: f64) -> Rgb {
    let scale = exposure_ev.exp2() / PI;
    radiosity.map(|b| (b * scale).clamp(0.0, 1.0))
}

/// A point to insert into an element edge: its parameter along the edge (0..1) and the mesh
/// vertices found there.
struct Insert {
    u: f64,
    vertices: Vec<u32>,
}

/// Bake per-element radiosity (W/m², one per element of `mesh`, as from a solve) into a
/// triangle mesh: convex elements are fan-triangulated, with extra vertices where another
/// surface's boundary vertex lies inside an element's boundary edge (see the module
/// documentation), and display colours at `exposure_ev` (see [`display_colour`]).
///
/// Errors: `element_radiosity` not one per element, or a mesh not built from `geometry`
/// ([`ErrorKind::Mismatch`]); a non-finite radiosity or exposure, or more vertices than
/// 32-bit indices can address ([`ErrorKind::InvalidConfig`]).
pub fn bake(
    geometry: &Geometry,
    mesh: &Mesh,
    element_radiosity: &[Rgb],
    exposure_ev: f64,
) -> Result<BakedMesh> {
    if element_radiosity.len() != mesh.len() {
        return Err(Error::new(
            ErrorKind::Mismatch,
            format!(
                "{} radiosity values for a mesh of {} elements",
                element_radiosity.len(),
                mesh.len()
            ),
        ));
    }
    if mesh.face_grids.len() != geometry.faces.len()
        || mesh
            .element_face
            .iter()
            .any(|f| f.index() >= geometry.faces.len())
    {
        return Err(Error::new(
            ErrorKind::Mismatch,
            "the mesh was not built from this geometry (face counts differ)",
        ));
    }
    if !exposure_ev.is_finite() {
        return Err(Error::new(
            ErrorKind::InvalidConfig,
            format!("exposure must be a finite number of stops (EV), got {exposure_ev}"),
        ));
    }
    if let Some(e) = element_radiosity.iter().position(|b| !b.is_finite()) {
        return Err(Error::new(
            ErrorKind::InvalidConfig,
            format!(
                "radiosity of element {e} is not finite: {:?} W/m²",
                element_radiosity[e].0
            ),
        ));
    }

    let corners = |e: usize| -> &[u32] {
        let k = match mesh.element_kind[e] {
            ElementKind::Triangle => 3,
            ElementKind::Quad => 4,
        };
        &mesh.element_vertices[e][..k]
    };
    let surface_of = |e: usize| geometry.faces[mesh.element_face[e].index()].surface.0;

    // How many elements use each edge: an edge of one element only is on the boundary of
    // its surface.
    let nv = mesh.vertices.len();
    let mut edge_uses: HashMap<(u32, u32), u32> = HashMap::new();
    for e in 0..mesh.len() {
        let c = corners(e);
        for (k, &v) in c.iter().enumerate() {
            let w = c[(k + 1) % c.len()];
            *edge_uses.entry((v.min(w), v.max(w))).or_insert(0) += 1;
        }
    }
    let is_boundary = |a: u32, b: u32| edge_uses.get(&(a.min(b), a.max(b))) == Some(&1);

    // Candidates for insertion: vertices on boundary edges, in a hash grid whose cell is the
    // mean boundary edge length.
    let mut candidate = vec![false; nv];
    let (mut length_sum, mut boundary_edges) = (0.0, 0usize);
    for (&(a, b), &n) in &edge_uses {
        if n == 1 {
            candidate[a as usize] = true;
            candidate[b as usize] = true;
            length_sum += mesh.vertices[a as usize].distance(mesh.vertices[b as usize]);
            boundary_edges += 1;
        }
    }
    // Points closer than this (m) to an edge are on it.
    let tol = 1e-9 * geometry.bounds().diagonal().max(f64::MIN_POSITIVE);
    let cell = if boundary_edges > 0 {
        (length_sum / boundary_edges as f64).max(tol * 4.0)
    } else {
        1.0
    };
    let cell_of = |p: Vec3| {
        [
            (p.x / cell).floor() as i64,
            (p.y / cell).floor() as i64,
            (p.z / cell).floor() as i64,
        ]
    };
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    for v in (0..nv as u32).filter(|&v| candidate[v as usize]) {
        grid.entry(cell_of(mesh.vertices[v as usize]))
            .or_default()
            .push(v);
    }

    // The mesh vertices strictly inside segment a→b (not at either end), ordered from a.
    let mut cells: Vec<[i64; 3]> = Vec::new();
    let mut inserts_on = |a: u32, b: u32| -> Vec<Insert> {
        let (pa, pb) = (mesh.vertices[a as usize], mesh.vertices[b as usize]);
        let d = pb - pa;
        let len = d.length();
        cells.clear();
        let steps = (len / cell).ceil() as usize;
        for s in 0..=steps {
            let c = cell_of(pa.lerp(pb, s as f64 / steps.max(1) as f64));
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        cells.push([c[0] + dx, c[1] + dy, c[2] + dz]);
                    }
                }
            }
        }
        cells.sort_unstable();
        cells.dedup();
        let mut found: Vec<(f64, u32)> = Vec::new();
        for c in &cells {
            for &v in grid.get(c).into_iter().flatten() {
                if v == a || v == b {
                    continue;
                }
                let q = mesh.vertices[v as usize] - pa;
                let t = q.dot(d) / (len * len);
                if t * len <= tol || (1.0 - t) * len <= tol {
                    continue;
                }
                if (q - d * t).length() <= tol {
                    found.push((t, v));
                }
            }
        }
        found.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let mut out: Vec<Insert> = Vec::new();
        for (t, v) in found {
            match out.last_mut() {
                Some(last) if (t - last.u) * len <= tol => last.vertices.push(v),
                _ => out.push(Insert {
                    u: t,
                    vertices: vec![v],
                }),
            }
        }
        out
    };

    let vertex_b = mesh.vertex_values(element_radiosity);
    let mut positions = mesh.vertices.clone();
    let mut radiosity = vertex_b.clone();
    let mut triangles: Vec<[u32; 3]> = Vec::with_capacity(mesh.len() * 2);
    let mut triangle_element: Vec<ElementId> = Vec::with_capacity(mesh.len() * 2);
    // Inserted vertices by (surface, the lowest mesh vertex id found at that point).
    let mut inserted: HashMap<(u32, u32), u32> = HashMap::new();
    let mut ring: Vec<u32> = Vec::with_capacity(16);

    for e in 0..mesh.len() {
        let c = corners(e);
        let s = surface_of(e);
        let k = c.len();
        // The element's boundary ring, with inserted vertices; which edges got some.
        ring.clear();
        let mut has_inserts = [false; 4];
        for i in 0..k {
            let (a, b) = (c[i], c[(i + 1) % k]);
            ring.push(a);
            if !is_boundary(a, b) {
                continue;
            }
            for ins in inserts_on(a, b) {
                has_inserts[i] = true;
                // A new vertex at that point, with this edge's interpolated value: what
                // rendering shows on this side (also where the vertex found belongs to the
                // same surface, as where pieces of a face split at contacts meet in a
                // T-junction: interpolation does not cross such an edge either).
                let rep = ins.vertices.iter().copied().min().unwrap_or(a);
                let id = *inserted.entry((s, rep)).or_insert_with(|| {
                    positions.push(mesh.vertices[rep as usize]);
                    let (ba, bb) = (vertex_b[a as usize], vertex_b[b as usize]);
                    radiosity.push(ba * (1.0 - ins.u) + bb * ins.u);
                    (positions.len() - 1) as u32
                });
                ring.push(id);
            }
        }
        let el = ElementId(e as u32);
        // A fan from a corner both of whose edges are plain makes no degenerate
        // triangle; without such a corner, a fan from the element's centre.
        let apex = (0..k).find(|&i| !has_inserts[i] && !has_inserts[(i + k - 1) % k]);
        match apex {
            Some(i) => {
                let start = ring.iter().position(|&v| v == c[i]).unwrap_or(0);
                let n = ring.len();
                for j in 1..n - 1 {
                    triangles.push([
                        ring[start],
                        ring[(start + j) % n],
                        ring[(start + j + 1) % n],
                    ]);
                    triangle_element.push(el);
                }
            }
            None => {
                let w = 1.0 / k as f64;
                let mut p = Vec3::ZERO;
                let mut b = Rgb::ZERO;
                for &v in c {
                    p += mesh.vertices[v as usize] * w;
                    b += vertex_b[v as usize] * w;
                }
                positions.push(p);
                radiosity.push(b);
                let centre = (positions.len() - 1) as u32;
                let n = ring.len();
                for j in 0..n {
                    triangles.push([centre, ring[j], ring[(j + 1) % n]]);
                    triangle_element.push(el);
                }
            }
        }
    }
    if positions.len() > u32::MAX as usize {
        return Err(Error::new(
            ErrorKind::InvalidConfig,
            format!(
                "{} vertices are more than 32-bit indices can address",
                positions.len()
            ),
        ));
    }
    let colour = radiosity
        .iter()
        .map(|&b| display_colour(b, exposure_ev))
        .collect();
    Ok(BakedMesh {
        positions,
        radiosity,
        colour,
        triangles,
        triangle_element,
        exposure_ev,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Face, FaceId, MeshSettings, Surface, SurfaceId};

    /// Output vertices (on some boundary edge) lying strictly inside a boundary edge (an edge
    /// of one triangle only): the T-junctions a rasterizer may show as cracks.
    fn t_junctions(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<(u32, (u32, u32))> {
        let mut uses: HashMap<(u32, u32), u32> = HashMap::new();
        for t in triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *uses.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
        let boundary: Vec<(u32, u32)> = uses
            .iter()
            .filter(|(_, &n)| n == 1)
            .map(|(&e, _)| e)
            .collect();
        let mut on_boundary: Vec<u32> = boundary.iter().flat_map(|&(a, b)| [a, b]).collect();
        on_boundary.sort_unstable();
        on_boundary.dedup();
        let mut out = Vec::new();
        for &(a, b) in &boundary {
            let (pa, pb) = (positions[a as usize], positions[b as usize]);
            let d = pb - pa;
            for &v in &on_boundary {
                let q = positions[v as usize] - pa;
                let t = q.dot(d) / d.length_squared();
                let dist = (q - d * t).length();
                if t > 1e-6 && t < 1.0 - 1e-6 && dist < 1e-9 {
                    out.push((v, (a, b)));
                }
            }
        }
        out
    }

    fn tri_area_normal(p: &[Vec3], t: [u32; 3]) -> (f64, Vec3) {
        let n = (p[t[1] as usize] - p[t[0] as usize]).cross(p[t[2] as usize] - p[t[0] as usize]);
        (0.5 * n.length(), n.normalize_or_zero())
    }

    /// The properties every bake must have: the triangles tile each element exactly, face
    /// its front, are not degenerate, leave no T-junction, and carry at every vertex the
    /// radiosity that rendering interpolates there; colours are the clamped radiance.
    fn check_bake(mesh: &Mesh, b: &[Rgb], baked: &BakedMesh) {
        let n = baked.positions.len();
        assert_eq!(baked.radiosity.len(), n);
        assert_eq!(baked.colour.len(), n);
        assert_eq!(baked.triangle_element.len(), baked.triangles.len());
        let mut area = vec![0.0; mesh.len()];
        let verts = mesh.vertex_values(b);
        for (t, el) in baked.triangles.iter().zip(&baked.triangle_element) {
            assert!(t.iter().all(|&v| (v as usize) < n));
            let (a, normal) = tri_area_normal(&baked.positions, *t);
            assert!(a > 1e-6 * mesh.element_area[el.index()], "degenerate {t:?}");
            assert!(normal.dot(mesh.element_normal[el.index()]) > 1.0 - 1e-9);
            area[el.index()] += a;
            let face = mesh.element_face[el.index()];
            for &v in t {
                let p = baked.positions[v as usize];
                let loc = mesh.locate(face, p);
                let mut want = Rgb::ZERO;
                for k in 0..4 {
                    if loc.weights[k] != 0.0 {
                        want += verts[loc.vertices[k] as usize] * loc.weights[k];
                    }
                }
                let got = baked.radiosity[v as usize];
                for c in 0..3 {
                    let tol = 1e-9 * (1.0 + want.0[c].abs());
                    assert!((got.0[c] - want.0[c]).abs() <= tol, "{got:?} vs {want:?}");
                }
            }
        }
        for (e, a) in area.iter().enumerate() {
            let want = mesh.element_area[e];
            assert!(
                (a - want).abs() <= 1e-9 * want,
                "element {e}: {a} vs {want}"
            );
        }
        let t = t_junctions(&baked.positions, &baked.triangles);
        assert!(t.is_empty(), "T-junctions left: {t:?}");
        for (c, r) in baked.colour.iter().zip(&baked.radiosity) {
            for k in 0..3 {
                let want = (r.0[k] / PI * baked.exposure_ev.exp2()).clamp(0.0, 1.0);
                assert!((c.0[k] - want).abs() < 1e-12);
            }
        }
        // The original vertices come first, unchanged.
        assert_eq!(baked.positions[..mesh.vertices.len()], mesh.vertices[..]);
        assert_eq!(baked.radiosity[..verts.len()], verts[..]);
    }

    /// The triangles of the elements as they are, without inserted vertices.
    fn naive(mesh: &Mesh) -> Vec<[u32; 3]> {
        let mut t = Vec::new();
        for (e, v) in mesh.element_vertices.iter().enumerate() {
            t.push([v[0], v[1], v[2]]);
            if mesh.element_kind[e] == ElementKind::Quad {
                t.push([v[0], v[2], v[3]]);
            }
        }
        t
    }

    fn face(geo: &Geometry, idx: &[u32], surface: u32) -> Face {
        let p: Vec<Vec3> = idx.iter().map(|&i| geo.positions[i as usize]).collect();
        let n = (p[1] - p[0]).cross(p[2] - p[0]);
        let mut vertices = [0; 4];
        vertices[..idx.len()].copy_from_slice(idx);
        Face {
            vertices,
            len: idx.len() as u8,
            surface: SurfaceId(surface),
            normal: n.normalize(),
            area: crate::geometry::polygon::area(&p),
            hidden: false,
        }
    }

    /// A 1 m floor square (2×2 elements at 0.5 m) and, on its edge y = z = 0, a
    /// triangle 6 m tall (7 segments a side): the common edge has vertices at x = k/2 on one side
    /// and k/7 on the other.
    fn floor_and_wall() -> Geometry {
        let mut geo = Geometry {
            positions: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(0.5, 0.0, 6.0),
            ],
            ..Geometry::default()
        };
        geo.faces = vec![face(&geo, &[0, 1, 2, 3], 0), face(&geo, &[4, 5, 6], 1)];
        geo.surfaces = vec![
            Surface {
                faces: vec![FaceId(0)],
            },
            Surface {
                faces: vec![FaceId(1)],
            },
        ];
        geo
    }

    #[test]
    fn surfaces_of_different_grids_share_their_common_vertices() {
        let geo = floor_and_wall();
        let mesh = Mesh::build(&geo, MeshSettings::MaxElementSize(0.5)).unwrap();
        assert_eq!(mesh.len(), 4 + 49);
        // Without inserted vertices the common edge is full of T-junctions: the wall's six
        // inner points inside the floor's two edges, the floor's midpoint inside a wall edge.
        assert_eq!(t_junctions(&mesh.vertices, &naive(&mesh)).len(), 7);
        // Per-surface constants (π and 5π W/m²), so a wrong side's value would show.
        let b: Vec<Rgb> = (0..mesh.len())
            .map(|e| {
                let s = geo.faces[mesh.element_face[e].index()].surface.0;
                Rgb::splat(PI * (1.0 + 4.0 * s as f64))
            })
            .collect();
        let baked = bake(&geo, &mesh, &b, -3.0).unwrap();
        check_bake(&mesh, &b, &baked);
        // 6 + 1 inserted vertices and no centre vertex (each element has a plain corner).
        assert_eq!(baked.positions.len(), mesh.vertices.len() + 7);
        for (t, el) in baked.triangles.iter().zip(&baked.triangle_element) {
            let s = geo.faces[mesh.element_face[el.index()].index()].surface.0;
            // Radiance 1 or 5 W/(m² sr) at −3 EV: 1/8 and 5/8.
            let k = 1.0 + 4.0 * s as f64;
            for &v in t {
                let (got, col) = (baked.radiosity[v as usize], baked.colour[v as usize]);
                for c in 0..3 {
                    assert!((got.0[c] - PI * k).abs() < 1e-14 * k, "{got:?}");
                    assert!((col.0[c] - k / 8.0).abs() < 1e-15, "{col:?}");
                }
            }
        }
        // Both sides of the common edge now have the same 9 points: k/7 and 1/2.
        let xs_of = |surface: u32| {
            let mut xs: Vec<f64> = Vec::new();
            for (t, el) in baked.triangles.iter().zip(&baked.triangle_element) {
                if geo.faces[mesh.element_face[el.index()].index()].surface.0 != surface {
                    continue;
                }
                for &v in t {
                    let p = baked.positions[v as usize];
                    if p.y == 0.0 && p.z == 0.0 {
                        xs.push(p.x);
                    }
                }
            }
            xs.sort_by(f64::total_cmp);
            xs.dedup();
            xs
        };
        let mut want: Vec<f64> = (0..=7).map(|k| k as f64 / 7.0).collect();
        want.push(0.5);
        want.sort_by(f64::total_cmp);
        for s in [0, 1] {
            let xs = xs_of(s);
            assert_eq!(xs.len(), 9, "{xs:?}");
            for (x, w) in xs.iter().zip(&want) {
                assert!((x - w).abs() < 1e-15, "{xs:?}");
            }
        }
    }

    #[test]
    fn cornell_box_bakes_without_cracks_and_interpolates_as_rendering_does() {
        let scene = crate::scene::cornell_box();
        let geo = scene.geometry();
        let mesh = Mesh::build(geo, MeshSettings::TargetElements(300)).unwrap();
        // The light and the ceiling around it, the walls at the corners: grids differ.
        let before = t_junctions(&mesh.vertices, &naive(&mesh)).len();
        assert!(before > 0);
        // A varying field, so that interpolated values are tested, not only constants.
        let b: Vec<Rgb> = (0..mesh.len())
            .map(|e| {
                let c = mesh.element_centroid[e];
                Rgb::new(1.0 + c.x, 2.0 + c.y * c.z, 0.5 + (e % 7) as f64)
            })
            .collect();
        for ev in [0.0, -1.5] {
            let baked = bake(geo, &mesh, &b, ev).unwrap();
            assert_eq!(baked.exposure_ev, ev);
            check_bake(&mesh, &b, &baked);
            assert!(baked.positions.len() > mesh.vertices.len());
            let bounds = baked.bounds();
            assert!((bounds.min - geo.bounds().min).length() < 1e-12);
            assert!((bounds.max - geo.bounds().max).length() < 1e-12);
        }
    }

    #[test]
    fn an_element_with_inserts_on_every_side_is_fanned_from_its_centre() {
        // A 1 m triangle (1 element at 1.5 m) sharing all three edges with three 3 m
        // triangles standing on them (several segments each).
        let mut geo = Geometry {
            positions: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            ],
            ..Geometry::default()
        };
        let mut faces = vec![face(&geo, &[0, 1, 2], 0)];
        for (k, (a, b)) in [(0usize, 1usize), (1, 2), (2, 0)].into_iter().enumerate() {
            let (pa, pb) = (geo.positions[a], geo.positions[b]);
            let base = geo.positions.len() as u32;
            geo.positions
                .extend([pb, pa, (pa + pb) * 0.5 + Vec3::new(0.0, 0.0, 3.0)]);
            faces.push(face(&geo, &[base, base + 1, base + 2], k as u32 + 1));
        }
        geo.faces = faces;
        geo.surfaces = (0..4)
            .map(|f| Surface {
                faces: vec![FaceId(f)],
            })
            .collect();
        let mesh = Mesh::build(&geo, MeshSettings::MaxElementSize(1.5)).unwrap();
        assert_eq!(mesh.face_elements(FaceId(0)).len(), 1);
        let b: Vec<Rgb> = (0..mesh.len()).map(|e| Rgb::splat(e as f64)).collect();
        let baked = bake(&geo, &mesh, &b, 2.0).unwrap();
        check_bake(&mesh, &b, &baked);
        // The small triangle: a centre vertex at its centroid, one triangle per ring edge.
        let own: Vec<&[u32; 3]> = baked
            .triangles
            .iter()
            .zip(&baked.triangle_element)
            .filter(|(_, e)| e.index() == 0)
            .map(|(t, _)| t)
            .collect();
        assert!(own.len() > 3);
        let centre = own[0][0];
        assert!(own.iter().all(|t| t[0] == centre));
        let p = baked.positions[centre as usize];
        assert!((p - Vec3::new(1.0 / 3.0, 1.0 / 3.0, 0.0)).length() < 1e-15);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let geo = floor_and_wall();
        let mesh = Mesh::build(&geo, MeshSettings::MaxElementSize(0.5)).unwrap();
        let b = vec![Rgb::ONE; mesh.len()];
        let e = bake(&geo, &mesh, &b[1..], 0.0).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Mismatch);
        let e = bake(&geo, &mesh, &b, f64::NAN).unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidConfig);
        let mut nan = b.clone();
        nan[3] = Rgb::new(1.0, f64::NAN, 0.0);
        let e = bake(&geo, &mesh, &nan, 0.0).unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidConfig);
        assert!(e.message.contains("element 3"), "{}", e.message);
        let mut other = geo.clone();
        other.faces.pop();
        let e = bake(&other, &mesh, &b, 0.0).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Mismatch);
    }

    #[test]
    fn display_colour_is_clamped_exposed_radiance() {
        assert_eq!(display_colour(Rgb::splat(PI), 0.0), Rgb::ONE);
        let c = display_colour(Rgb::new(PI * 0.25, PI * 4.0, -1.0), 1.0);
        assert!((c.0[0] - 0.5).abs() < 1e-15);
        assert_eq!(c.0[1], 1.0);
        assert_eq!(c.0[2], 0.0);
    }
}
