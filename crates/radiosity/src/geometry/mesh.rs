//! Subdivision of faces into elements on a regular grid per face.
//!
//! A quadrilateral face becomes an `nu × nv` grid of quadrilateral elements (the bilinear
//! map of its corners), a triangle an `n × n` grid of triangles. The number of segments
//! along each edge is chosen so that **edges shared by faces of one surface are split the
//! same way from both sides**: grid counts are tied together across a surface by a
//! union-find over edges (opposite edges of a quad, all three edges of a triangle, and an
//! edge with its twin in the neighbouring face). Mesh vertices along shared edges are the
//! same vertex, so the mesh of a surface is conforming: no T-junctions inside a surface,
//! and values averaged at vertices interpolate smoothly across face boundaries.
//!
//! Rendering and form factors never rasterize elements: they rasterize or intersect the
//! watertight input faces and find the element (and the interpolation weights) from the
//! position in the face's grid ([`Mesh::locate`]), so there are no cracks either.
//!
//! **Grading by the light.** An edge class whose faces the direct light crosses fast
//! ([`Geometry::light_steps`], computed by [`crate::scene::grading`]) gets the segments
//! the light asks for, at most [`MAX_GRADING`] times the uniform count. A target element
//! count n sets the size `h` of the uniform mesh; the grading adds to it, up to a total of
//! [`MAX_GRADED_TOTAL`] × n (beyond that the uniform part is coarsened to fit: at coarse
//! targets the light asks for more nearly everywhere).

use super::polygon::basis;
use super::union_find::UnionFind;
use super::{ElementId, FaceId, Geometry};
use crate::error::{Error, ErrorKind, Result};
use crate::math::Vec3;
use std::collections::HashMap;

/// How finely to subdivide.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum MeshSettings {
    /// No element edge longer than this, in metres (typical: 0.01–0.1 for a room).
    MaxElementSize(f64),
    /// Aim for about this many elements in total (the nearest count reachable).
    TargetElements(usize),
}

/// The shape of an element.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ElementKind {
    /// Three vertices.
    Triangle,
    /// Four vertices (planar, convex).
    Quad,
}

/// The subdivision grid of one face.
#[derive(Clone, Debug, PartialEq)]
pub struct FaceGrid {
    /// Id of the first element of this face; its elements are contiguous.
    pub first_element: u32,
    /// Segments along the first parameter (edge v0→v1).
    pub nu: u32,
    /// Segments along the second parameter (edge v0→v3 of a quad, v0→v2 of a triangle;
    /// equal to `nu` for a triangle).
    pub nv: u32,
    /// Mesh vertex ids of the grid points, row by row.
    pub vertices: Vec<u32>,
    /// Whether the face is a triangle.
    pub triangle: bool,
    // Planar parameterisation: 2D coordinates in the face plane, relative to vertex 0.
    origin: Vec3,
    axis_u: Vec3,
    axis_v: Vec3,
    e: [f64; 2],
    f: [f64; 2],
    g: [f64; 2],
    /// The quad is a parallelogram (g ≈ 0): its bilinear map is affine.
    affine: bool,
}

/// A subdivided scene: mesh vertices and elements, in metres.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// Mesh vertex positions, m. Vertices are shared by the elements of one surface only.
    pub vertices: Vec<Vec3>,
    /// Per element: mesh vertex ids (counter-clockwise; the fourth is unused for triangles).
    pub element_vertices: Vec<[u32; 4]>,
    /// Per element: its shape.
    pub element_kind: Vec<ElementKind>,
    /// Per element: the face it subdivides.
    pub element_face: Vec<FaceId>,
    /// Per element: area, m².
    pub element_area: Vec<f64>,
    /// Per element: centroid, m.
    pub element_centroid: Vec<Vec3>,
    /// Per element: unit normal of the front side (the face's normal).
    pub element_normal: Vec<Vec3>,
    /// Per face: its grid.
    pub face_grids: Vec<FaceGrid>,
    /// Per mesh vertex: the elements that use it (for averaging element values).
    vertex_elements: Vec<Vec<u32>>,
}

/// Where a point lies in a face's grid: the element and interpolation weights over the
/// element's vertices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Location {
    /// The element containing the point.
    pub element: ElementId,
    /// Mesh vertex ids whose values are interpolated.
    pub vertices: [u32; 4],
    /// Weights of those vertices (sum to 1; the fourth is 0 for triangles).
    pub weights: [f64; 4],
}

/// Edge classes: per face, the class id of each of its edges, and per class the length
/// (m) it needs: the longest of its quads' edges, or for a triangle its area measure (see
/// [`edge_classes`]). A class's segment count is `ceil(length / h)`.
struct EdgeClasses {
    face_edge_class: Vec<[u32; 4]>,
    class_length: Vec<f64>,
    /// Per class, the segments the direct light asks for ([`Geometry::light_steps`]).
    class_steps: Vec<f64>,
}

/// A direction graded by the direct light ([`Geometry::light_steps`]) gets at most this
/// many times the segments of the uniform mesh.
pub const MAX_GRADING: f64 = 3.0;

/// With a target count n, the grading adds at most `(MAX_GRADED_TOTAL − 1) n` elements.
pub const MAX_GRADED_TOTAL: f64 = 2.0;

fn edge_classes(geo: &Geometry) -> EdgeClasses {
    let mut key_ids: HashMap<(u32, u32, u32), u32> = HashMap::new();
    let mut face_edges = Vec::with_capacity(geo.faces.len());
    let mut lengths: Vec<f64> = Vec::new();
    let mut steps: Vec<f64> = Vec::new();
    for (fi, face) in geo.faces.iter().enumerate() {
        let idx = face.indices();
        let n = idx.len();
        let mut ids = [0u32; 4];
        if face.hidden {
            face_edges.push(ids); // no elements: its edges tie nothing
            continue;
        }
        // A quad's edge needs ceil(length / h) segments. A triangle's n × n grid needs n
        // from its area, not its longest edge: sqrt(A) / h gives elements of the area of
        // an h × h square, as a quad's grid has (so a nearly planar quad split into two
        // triangles, or a floor cut into triangular pieces around a rotated block, meshes
        // at its neighbours' density per square metre), and at least half its longest
        // edge over h (slivers).
        let tri_need = if face.is_triangle() {
            let p: Vec<Vec3> = idx.iter().map(|&v| geo.positions[v as usize]).collect();
            let longest = (0..3)
                .map(|k| p[k].distance(p[(k + 1) % 3]))
                .fold(0.0, f64::max);
            Some(face.area.sqrt().max(0.5 * longest))
        } else {
            None
        };
        for k in 0..n {
            let (a, b) = (idx[k], idx[(k + 1) % n]);
            let key = (face.surface.0, a.min(b), a.max(b));
            let next = key_ids.len() as u32;
            let id = *key_ids.entry(key).or_insert(next);
            let need = tri_need
                .unwrap_or_else(|| geo.positions[a as usize].distance(geo.positions[b as usize]));
            let light = geo.light_steps.get(fi).map_or(0.0, |s| {
                if face.is_triangle() {
                    s[0].max(s[1])
                } else {
                    s[k % 2]
                }
            });
            if id as usize == lengths.len() {
                lengths.push(need);
                steps.push(light);
            } else {
                lengths[id as usize] = lengths[id as usize].max(need);
                steps[id as usize] = steps[id as usize].max(light);
            }
            ids[k] = id;
        }
        face_edges.push(ids);
    }
    let mut uf = UnionFind::new(lengths.len());
    for (face, ids) in geo.faces.iter().zip(&face_edges) {
        if face.hidden {
            continue;
        }
        if face.is_triangle() {
            uf.union(ids[0], ids[1]);
            uf.union(ids[0], ids[2]);
        } else {
            uf.union(ids[0], ids[2]);
            uf.union(ids[1], ids[3]);
        }
    }
    let (edge_class, classes) = uf.labels();
    let mut class_length = vec![0.0f64; classes];
    let mut class_steps = vec![0.0f64; classes];
    for ((&c, &length), &light) in edge_class.iter().zip(&lengths).zip(&steps) {
        class_length[c as usize] = class_length[c as usize].max(length);
        class_steps[c as usize] = class_steps[c as usize].max(light);
    }
    let face_edge_class = face_edges
        .iter()
        .map(|ids| ids.map(|e| edge_class.get(e as usize).copied().unwrap_or(0)))
        .collect();
    EdgeClasses {
        face_edge_class,
        class_length,
        class_steps,
    }
}

/// Segments of edge class `c` at element size `h` (m): `ceil(length / h)`, and when
/// `graded` raised to the count the direct light asks for, at most [`MAX_GRADING`] times
/// the former.
fn segments(ec: &EdgeClasses, c: u32, h: f64, graded: bool) -> u32 {
    let uniform = ((ec.class_length[c as usize] / h) * (1.0 - 1e-12)).ceil();
    if !graded {
        return uniform.clamp(1.0, 1e6) as u32;
    }
    let light = (ec.class_steps[c as usize] * (1.0 - 1e-12))
        .ceil()
        .min(uniform * MAX_GRADING);
    uniform.max(light).clamp(1.0, 1e6) as u32
}

fn count_elements(geo: &Geometry, ec: &EdgeClasses, h: f64, graded: bool) -> usize {
    geo.faces
        .iter()
        .zip(&ec.face_edge_class)
        .map(|(f, c)| {
            if f.hidden {
                return 0;
            }
            let nu = segments(ec, c[0], h, graded) as usize;
            if f.is_triangle() {
                nu * nu
            } else {
                nu * segments(ec, c[1], h, graded) as usize
            }
        })
        .sum()
}

fn cross2(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

impl Mesh {
    /// Subdivide every face of `geo`: each edge class gets `ceil(length / h)` segments,
    /// raised by the light's grading ([`Geometry::light_steps`]) to at most
    /// [`MAX_GRADING`] times that. `h` is the given largest edge, or the size whose
    /// uniform mesh (no grading) has about the target count n, coarsened where the graded
    /// total would exceed [`MAX_GRADED_TOTAL`] × n.
    ///
    /// Errors: a non-positive or non-finite size, a target of zero elements, or a mesh of
    /// more than 2³¹ elements.
    pub fn build(geo: &Geometry, settings: MeshSettings) -> Result<Mesh> {
        if !geo.faces.is_empty() && geo.faces.iter().all(|f| f.hidden) {
            return Err(Error::new(
                ErrorKind::InvalidScene,
                "every face is hidden (under or inside other geometry): nothing to mesh",
            ));
        }
        let ec = edge_classes(geo);
        let h = match settings {
            MeshSettings::MaxElementSize(h) => {
                if !(h.is_finite() && h > 0.0) {
                    return Err(Error::new(
                        ErrorKind::InvalidConfig,
                        format!("maximum element size must be a positive length, got {h}"),
                    ));
                }
                h
            }
            MeshSettings::TargetElements(n) => {
                if n == 0 {
                    return Err(Error::new(
                        ErrorKind::InvalidConfig,
                        "target element count must be at least 1",
                    ));
                }
                // The size of the uniform mesh of about n elements; the light's grading
                // then adds elements where it asks for them.
                let h = Self::size_for_count(geo, &ec, n, false);
                // At coarse targets the light asks for more everywhere: the total stays
                // within MAX_GRADED_TOTAL × n, the uniform part coarsened to fit.
                let cap = (n as f64 * MAX_GRADED_TOTAL) as usize;
                if count_elements(geo, &ec, h, true) > cap {
                    Self::size_for_count(geo, &ec, cap, true)
                } else {
                    h
                }
            }
        };
        let total = count_elements(geo, &ec, h, true);
        if total > i32::MAX as usize {
            return Err(Error::new(
                ErrorKind::InvalidConfig,
                format!(
                    "{total} elements is more than this engine supports (2^31): elements of at \
                     most {h:.3e} m on a scene {:.3e} m across; is the element size in the \
                     scene's length unit (a size in millimetres given to a scene in metres)?",
                    geo.bounds().diagonal()
                ),
            ));
        }
        Ok(Self::subdivide(geo, &ec, h, total))
    }

    /// The element size (m) whose element count, with the light's grading or without it
    /// (`graded`), is nearest to `n`.
    fn size_for_count(geo: &Geometry, ec: &EdgeClasses, n: usize, graded: bool) -> f64 {
        let longest = ec.class_length.iter().copied().fold(0.0, f64::max);
        let (mut lo, mut hi) = (longest * 1e-6, longest * (1.0 + 1e-9));
        // count(h) is non-increasing in h: find the boundary around n.
        for _ in 0..200 {
            let mid = (lo * hi).sqrt();
            if count_elements(geo, ec, mid, graded) > n {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi / lo < 1.0 + 1e-12 {
                break;
            }
        }
        let (c_lo, c_hi) = (
            count_elements(geo, ec, lo, graded),
            count_elements(geo, ec, hi, graded),
        );
        if c_lo.abs_diff(n) < c_hi.abs_diff(n) {
            lo
        } else {
            hi
        }
    }

    fn subdivide(geo: &Geometry, ec: &EdgeClasses, h: f64, total: usize) -> Mesh {
        let mut m = Mesh {
            vertices: Vec::new(),
            element_vertices: Vec::with_capacity(total),
            element_kind: Vec::with_capacity(total),
            element_face: Vec::with_capacity(total),
            element_area: Vec::with_capacity(total),
            element_centroid: Vec::with_capacity(total),
            element_normal: Vec::with_capacity(total),
            face_grids: Vec::with_capacity(geo.faces.len()),
            vertex_elements: Vec::new(),
        };
        // Shared vertices per surface: corners by scene vertex, edge points by edge.
        let mut corner: HashMap<(u32, u32), u32> = HashMap::new();
        let mut edge_points: HashMap<(u32, u32, u32), Vec<u32>> = HashMap::new();
        for (fi, face) in geo.faces.iter().enumerate() {
            let s = face.surface.0;
            let idx = face.indices();
            let n = idx.len();
            let p: Vec<Vec3> = idx.iter().map(|&v| geo.positions[v as usize]).collect();
            if face.hidden {
                // No elements; the frame is kept so that the face's coordinates exist.
                let (axis_u, axis_v) = basis(face.normal);
                m.face_grids.push(FaceGrid {
                    affine: true,
                    first_element: m.element_area.len() as u32,
                    nu: 0,
                    nv: 0,
                    vertices: Vec::new(),
                    triangle: face.is_triangle(),
                    origin: p[0],
                    axis_u,
                    axis_v,
                    e: [1.0, 0.0],
                    f: [0.0, 1.0],
                    g: [0.0, 0.0],
                });
                continue;
            }
            let classes = ec.face_edge_class[fi];
            let nu = segments(ec, classes[0], h, true);
            let nv = if face.is_triangle() {
                nu
            } else {
                segments(ec, classes[1], h, true)
            };
            // Points along each edge, from its first to its second vertex (shared).
            let mut edges: Vec<Vec<u32>> = Vec::with_capacity(n);
            for k in 0..n {
                let (a, b) = (idx[k], idx[(k + 1) % n]);
                let segs = if face.is_triangle() || k % 2 == 0 {
                    nu
                } else {
                    nv
                };
                let key = (s, a.min(b), a.max(b));
                let canon = edge_points.entry(key).or_insert_with(|| {
                    let (lo, hi) = (a.min(b), a.max(b));
                    let (plo, phi) = (geo.positions[lo as usize], geo.positions[hi as usize]);
                    let mut ids = Vec::with_capacity(segs as usize + 1);
                    for t in 0..=segs {
                        let id = if t == 0 || t == segs {
                            let sv = if t == 0 { lo } else { hi };
                            *corner.entry((s, sv)).or_insert_with(|| {
                                m.vertices.push(geo.positions[sv as usize]);
                                m.vertices.len() as u32 - 1
                            })
                        } else {
                            m.vertices.push(plo.lerp(phi, t as f64 / segs as f64));
                            m.vertices.len() as u32 - 1
                        };
                        ids.push(id);
                    }
                    ids
                });
                debug_assert_eq!(canon.len(), segs as usize + 1);
                let mut ids = canon.clone();
                if a > b {
                    ids.reverse();
                }
                edges.push(ids);
            }
            let first_element = m.element_area.len() as u32;
            let mut grid = Vec::new();
            if face.is_triangle() {
                let nn = nu as usize;
                for j in 0..=nn {
                    for i in 0..=(nn - j) {
                        let id = if j == 0 {
                            edges[0][i]
                        } else if i == 0 {
                            edges[2][nn - j]
                        } else if i + j == nn {
                            edges[1][j]
                        } else {
                            let pt = p[0]
                                + (p[1] - p[0]) * (i as f64 / nn as f64)
                                + (p[2] - p[0]) * (j as f64 / nn as f64);
                            m.vertices.push(pt);
                            m.vertices.len() as u32 - 1
                        };
                        grid.push(id);
                    }
                }
                let row = |j: usize| j * (nn + 1) - j * (j.saturating_sub(1)) / 2;
                for j in 0..nn {
                    for i in 0..(nn - j) {
                        let a = grid[row(j) + i];
                        let b = grid[row(j) + i + 1];
                        let c = grid[row(j + 1) + i];
                        m.push_element([a, b, c, u32::MAX], ElementKind::Triangle, fi, face.normal);
                        if i + 1 < nn - j {
                            let d = grid[row(j + 1) + i + 1];
                            m.push_element(
                                [b, d, c, u32::MAX],
                                ElementKind::Triangle,
                                fi,
                                face.normal,
                            );
                        }
                    }
                }
            } else {
                let (nu_, nv_) = (nu as usize, nv as usize);
                for j in 0..=nv_ {
                    for i in 0..=nu_ {
                        let id = if j == 0 {
                            edges[0][i]
                        } else if i == nu_ {
                            edges[1][j]
                        } else if j == nv_ {
                            edges[2][nu_ - i]
                        } else if i == 0 {
                            edges[3][nv_ - j]
                        } else {
                            let (s_, t_) = (i as f64 / nu_ as f64, j as f64 / nv_ as f64);
                            let pt = p[0] * ((1.0 - s_) * (1.0 - t_))
                                + p[1] * (s_ * (1.0 - t_))
                                + p[2] * (s_ * t_)
                                + p[3] * ((1.0 - s_) * t_);
                            m.vertices.push(pt);
                            m.vertices.len() as u32 - 1
                        };
                        grid.push(id);
                    }
                }
                for j in 0..nv_ {
                    for i in 0..nu_ {
                        let at = |i: usize, j: usize| grid[j * (nu_ + 1) + i];
                        m.push_element(
                            [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)],
                            ElementKind::Quad,
                            fi,
                            face.normal,
                        );
                    }
                }
            }
            let (axis_u, axis_v) = basis(face.normal);
            let to2 = |q: Vec3| [(q - p[0]).dot(axis_u), (q - p[0]).dot(axis_v)];
            let (e, f, g) = if face.is_triangle() {
                (to2(p[1]), to2(p[2]), [0.0, 0.0])
            } else {
                let (p1, p2, p3) = (to2(p[1]), to2(p[2]), to2(p[3]));
                (p1, p3, [-p1[0] + p2[0] - p3[0], -p1[1] + p2[1] - p3[1]])
            };
            let scale2 = cross2(e, f).abs();
            let affine = face.is_triangle()
                || cross2(g, f).abs() <= 1e-14 * scale2 && cross2(e, g).abs() <= 1e-14 * scale2;
            m.face_grids.push(FaceGrid {
                affine,
                first_element,
                nu,
                nv,
                vertices: grid,
                triangle: face.is_triangle(),
                origin: p[0],
                axis_u,
                axis_v,
                e,
                f,
                g,
            });
        }
        let mut vertex_elements = vec![Vec::new(); m.vertices.len()];
        for (e, vs) in m.element_vertices.iter().enumerate() {
            let k = if m.element_kind[e] == ElementKind::Triangle {
                3
            } else {
                4
            };
            for &v in &vs[..k] {
                vertex_elements[v as usize].push(e as u32);
            }
        }
        m.vertex_elements = vertex_elements;
        m
    }

    fn push_element(&mut self, v: [u32; 4], kind: ElementKind, face: usize, normal: Vec3) {
        let k = if kind == ElementKind::Triangle { 3 } else { 4 };
        let pts: Vec<Vec3> = v[..k].iter().map(|&i| self.vertices[i as usize]).collect();
        self.element_vertices.push(v);
        self.element_kind.push(kind);
        self.element_face.push(FaceId(face as u32));
        self.element_area.push(super::polygon::area(&pts));
        self.element_centroid.push(super::polygon::centroid(&pts));
        self.element_normal.push(normal);
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.element_area.len()
    }
    /// True when there are no elements.
    pub fn is_empty(&self) -> bool {
        self.element_area.is_empty()
    }
    /// Total element area, m².
    pub fn total_area(&self) -> f64 {
        self.element_area.iter().sum()
    }

    /// The corner positions of an element (3 or 4 of them), m.
    pub fn element_points(&self, e: ElementId) -> ([Vec3; 4], usize) {
        let vs = self.element_vertices[e.index()];
        let k = if self.element_kind[e.index()] == ElementKind::Triangle {
            3
        } else {
            4
        };
        let mut p = [Vec3::ZERO; 4];
        for i in 0..k {
            p[i] = self.vertices[vs[i] as usize];
        }
        (p, k)
    }

    /// A quadrature point of element e from Gauss–Legendre nodes `(u, wu)`, `(v, wv)` on
    /// [0, 1] (see [`quadrature::gauss_legendre`](super::quadrature::gauss_legendre)): the
    /// point and its weight, such that the weights of a tensor rule sum to 1 over the
    /// element (area-weighted: a triangle uses the collapsed square, a quad its bilinear
    /// map's Jacobian).
    pub fn element_gauss_point(
        &self,
        e: usize,
        (u, wu): (f64, f64),
        (v, wv): (f64, f64),
    ) -> (Vec3, f64) {
        let (p, _) = self.element_points(ElementId(e as u32));
        match self.element_kind[e] {
            ElementKind::Triangle => {
                // x = p0 + u (p1 − p0) + u v (p2 − p1), dA ∝ u.
                (
                    p[0] + (p[1] - p[0]) * u + (p[2] - p[1]) * (u * v),
                    wu * wv * 2.0 * u,
                )
            }
            ElementKind::Quad => {
                let x = p[0] * ((1.0 - u) * (1.0 - v))
                    + p[1] * (u * (1.0 - v))
                    + p[2] * (u * v)
                    + p[3] * ((1.0 - u) * v);
                let du = (p[1] - p[0]) * (1.0 - v) + (p[2] - p[3]) * v;
                let dv = (p[3] - p[0]) * (1.0 - u) + (p[2] - p[1]) * u;
                (x, wu * wv * du.cross(dv).length() / self.element_area[e])
            }
        }
    }

    /// Whether face `f` has elements (hidden faces have none; [`Mesh::element_at`] and
    /// [`Mesh::locate`] need a face that has).
    pub fn has_elements(&self, f: FaceId) -> bool {
        self.face_grids[f.index()].nu > 0
    }

    /// The range of element ids that subdivide a face.
    pub fn face_elements(&self, f: FaceId) -> std::ops::Range<usize> {
        let g = &self.face_grids[f.index()];
        let n = if g.triangle { g.nu * g.nu } else { g.nu * g.nv };
        g.first_element as usize..(g.first_element + n) as usize
    }

    /// Face parameters (s, t) of a point lying on (or near) face `f`, clamped to the face:
    /// for a quad, the bilinear coordinates of its corners; for a triangle, the weights of
    /// vertices 1 and 2.
    pub fn face_coords(&self, f: FaceId, point: Vec3) -> (f64, f64) {
        let g = &self.face_grids[f.index()];
        let d = point - g.origin;
        self.face_coords_2d(f, [d.dot(g.axis_u), d.dot(g.axis_v)])
    }

    /// The frame of a face's planar parameterisation: origin (vertex 0) and two unit axes
    /// in its plane; `h = [(p − origin)·u, (p − origin)·v]` are the coordinates that
    /// [`Mesh::face_coords_2d`] and [`Mesh::element_at_2d`] take.
    pub fn face_frame(&self, f: FaceId) -> (Vec3, Vec3, Vec3) {
        let g = &self.face_grids[f.index()];
        (g.origin, g.axis_u, g.axis_v)
    }

    /// [`Mesh::face_coords`] from in-plane coordinates (see [`Mesh::face_frame`]).
    #[inline]
    pub fn face_coords_2d(&self, f: FaceId, h: [f64; 2]) -> (f64, f64) {
        let g = &self.face_grids[f.index()];
        if g.triangle {
            let det = cross2(g.e, g.f);
            let s = cross2(h, g.f) / det;
            let t = cross2(g.e, h) / det;
            let (s, t) = (s.clamp(0.0, 1.0), t.clamp(0.0, 1.0));
            let sum = s + t;
            if sum > 1.0 {
                (s / sum, t / sum)
            } else {
                (s, t)
            }
        } else if g.affine {
            let det = cross2(g.e, g.f);
            let s = cross2(h, g.f) / det;
            let t = cross2(g.e, h) / det;
            (s.clamp(0.0, 1.0), t.clamp(0.0, 1.0))
        } else {
            let (e, f, gg) = (g.e, g.f, g.g);
            let k2 = cross2(gg, f);
            let k1 = cross2(h, gg) + cross2(e, f);
            let k0 = cross2(h, e);
            let t = if k2.abs() <= 1e-12 * k1.abs() {
                -k0 / k1
            } else {
                // The root in [0, 1] of k2 t² + k1 t + k0 (the other lies outside a convex
                // quad); the stable form avoids cancellation.
                let disc = (k1 * k1 - 4.0 * k2 * k0).max(0.0).sqrt();
                let q = -0.5 * (k1 + disc.copysign(k1));
                let t1 = q / k2;
                let t2 = k0 / q;
                let dist = |t: f64| (t.clamp(0.0, 1.0) - t).abs();
                if dist(t1) <= dist(t2) {
                    t1
                } else {
                    t2
                }
            };
            let t = if t.is_finite() {
                t.clamp(0.0, 1.0)
            } else {
                0.0
            };
            let dd = [e[0] + t * gg[0], e[1] + t * gg[1]];
            let r = [h[0] - t * f[0], h[1] - t * f[1]];
            let den = dd[0] * dd[0] + dd[1] * dd[1];
            let s = if den > 0.0 {
                (r[0] * dd[0] + r[1] * dd[1]) / den
            } else {
                0.0
            };
            (s.clamp(0.0, 1.0), t)
        }
    }

    /// The element containing a point of face `f` (clamped to the face).
    #[inline]
    pub fn element_at(&self, f: FaceId, point: Vec3) -> ElementId {
        let g = &self.face_grids[f.index()];
        let d = point - g.origin;
        self.element_at_2d(f, [d.dot(g.axis_u), d.dot(g.axis_v)])
    }

    /// [`Mesh::element_at`] from in-plane coordinates (see [`Mesh::face_frame`]).
    #[inline]
    pub fn element_at_2d(&self, f: FaceId, h: [f64; 2]) -> ElementId {
        let g = &self.face_grids[f.index()];
        if g.nu == 1 && (g.triangle || g.nv == 1) {
            // One element (the common case of finely tessellated objects): no coordinates.
            return ElementId(g.first_element);
        }
        let (s, t) = self.face_coords_2d(f, h);
        // s, t ≥ 0, so truncation is floor.
        if g.triangle {
            let n = g.nu as usize;
            let (x, y) = (s * n as f64, t * n as f64);
            let j = (y as usize).min(n - 1);
            let i = (x as usize).min(n - 1 - j);
            let (fx, fy) = (x - i as f64, y - j as f64);
            let base = g.first_element as usize + 2 * n * j - j * j;
            let down = fx + fy > 1.0 && i + 1 < n - j;
            ElementId((base + 2 * i + down as usize) as u32)
        } else {
            let (nu, nv) = (g.nu as usize, g.nv as usize);
            let i = ((s * nu as f64) as usize).min(nu - 1);
            let j = ((t * nv as f64) as usize).min(nv - 1);
            ElementId(g.first_element + (j * nu + i) as u32)
        }
    }

    /// The element containing a point of face `f`, and the weights that interpolate
    /// vertex values there.
    pub fn locate(&self, f: FaceId, point: Vec3) -> Location {
        let g = &self.face_grids[f.index()];
        let (s, t) = self.face_coords(f, point);
        if g.triangle {
            let n = g.nu as usize;
            let (x, y) = (s * n as f64, t * n as f64);
            let j = (y as usize).min(n - 1);
            let i = (x as usize).min(n - 1 - j);
            let (fx, fy) = (x - i as f64, y - j as f64);
            let row = |j: usize| j * (n + 1) - j * (j.saturating_sub(1)) / 2;
            let base = g.first_element as usize + 2 * n * j - j * j;
            if fx + fy <= 1.0 || i + 1 >= n - j {
                // Up triangle (i,j),(i+1,j),(i,j+1).
                let (fx, fy) = if fx + fy > 1.0 {
                    (fx / (fx + fy), fy / (fx + fy))
                } else {
                    (fx, fy)
                };
                Location {
                    element: ElementId((base + 2 * i) as u32),
                    vertices: [
                        g.vertices[row(j) + i],
                        g.vertices[row(j) + i + 1],
                        g.vertices[row(j + 1) + i],
                        u32::MAX,
                    ],
                    weights: [1.0 - fx - fy, fx, fy, 0.0],
                }
            } else {
                // Down triangle (i+1,j),(i+1,j+1),(i,j+1): weights from the far corner.
                let (a, b) = (1.0 - fx, 1.0 - fy);
                Location {
                    element: ElementId((base + 2 * i + 1) as u32),
                    vertices: [
                        g.vertices[row(j) + i + 1],
                        g.vertices[row(j + 1) + i + 1],
                        g.vertices[row(j + 1) + i],
                        u32::MAX,
                    ],
                    weights: [b, 1.0 - a - b, a, 0.0],
                }
            }
        } else {
            let (nu, nv) = (g.nu as usize, g.nv as usize);
            let (x, y) = (s * nu as f64, t * nv as f64);
            let i = (x as usize).min(nu - 1);
            let j = (y as usize).min(nv - 1);
            let (fx, fy) = (x - i as f64, y - j as f64);
            let at = |i: usize, j: usize| g.vertices[j * (nu + 1) + i];
            Location {
                element: ElementId(g.first_element + (j * nu + i) as u32),
                vertices: [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)],
                weights: [
                    (1.0 - fx) * (1.0 - fy),
                    fx * (1.0 - fy),
                    fx * fy,
                    (1.0 - fx) * fy,
                ],
            }
        }
    }

    /// The elements that use mesh vertex `v` (all of one surface), in element order.
    pub fn vertex_element_ids(&self, v: usize) -> &[u32] {
        &self.vertex_elements[v]
    }

    /// Per-vertex values from per-element values: the area-weighted mean over the
    /// elements that share the vertex (all of one surface).
    pub fn vertex_values<T>(&self, element_values: &[T]) -> Vec<T>
    where
        T: Copy + Default + std::ops::Add<Output = T> + std::ops::Mul<f64, Output = T>,
    {
        self.vertex_elements
            .iter()
            .map(|els| {
                let mut acc = T::default();
                let mut w = 0.0;
                for &e in els {
                    let a = self.element_area[e as usize];
                    acc = acc + element_values[e as usize] * a;
                    w += a;
                }
                if w > 0.0 {
                    acc * (1.0 / w)
                } else {
                    acc
                }
            })
            .collect()
    }
}
