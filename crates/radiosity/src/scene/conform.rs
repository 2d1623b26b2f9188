//! Conforming faces at contacts: every face is split along the lines where other geometry
//! touches it or passes through it, and the pieces that no light can reach are marked
//! hidden (they keep blocking rays but get no elements).
//!
//! Without this, an element of a floor partly under a box has its one radiosity value
//! shot from the hidden part too, its hemicube points see the box from inside, and power
//! is lost into the box. These are the order-0 discontinuities of the discontinuity
//! meshing literature (Baum et al. 1991; Heckbert 1992; Lischinski, Tampieri & Greenberg
//! 1992): where surfaces meet, radiosity jumps.
//!
//! # Cut lines
//!
//! For a face F and another face G near it (their boxes within the gap below), with `s`
//! the signed distances of G's vertices from F's plane (positive in front of F):
//!
//! 1. G lies in F's plane facing the other way (back to back, like the bottom of a box on
//!    a floor): G's edges cut F, and the pieces of F inside G are hidden (they face G's
//!    back).
//! 2. G passes through F's plane: the segment where it crosses cuts F.
//! 3. G lies in front of F, at most the gap away:
//!    * G steep (more than 60° from F's plane, like the wall of a box standing on F): its
//!      lowest edge, projected onto F, cuts F;
//!    * G flat (within 60°) and wholly within the gap, its back towards F (a light panel
//!      hung just below a ceiling, whose outline is a dark patch on it): G's projected
//!      edges cut F.
//!
//! G behind F never cuts it (what lies behind a one-sided face cannot shade its front).
//! Faces that share an edge meet along it and do not cut each other.
//!
//! **The gap** is [`GAP_RATIO`] × the smaller of the two faces' diameters: it scales with
//! the size of what casts the contact, so a 13 cm light 1 cm below the Cornell box's
//! ceiling counts as touching it (gap 1.6 cm), and so does a 0.6 m panel 5 cm below a
//! ceiling (7.5 cm), while a table top 0.72 m above a floor does not.
//!
//! # Splitting
//!
//! Each face is split by its cut segments in turn, binary-space-partition style: a
//! segment splits every piece it passes through along its whole line (within that
//! piece), so pieces stay convex and every cut segment ends up on piece boundaries. A
//! split that would leave a piece thinner than [`SLIVER_RATIO`] × the smaller diameter of
//! the two faces is not made (the contact line is then within that distance of an existing edge, a
//! negligible straddle). Pieces of more than four vertices are peeled into quads and
//! triangles. Pieces of one face on the same side of its contact lines form one surface
//! (their mesh vertices are shared and radiosity is interpolated across them); pieces
//! separated by a contact line (a partition standing on a wall, a wall through a floor)
//! are surfaces of their own, so that no vertex averages the light on both sides of what
//! stands there. Where pieces meet with a T-junction their element grids do too (the mesh
//! stays watertight since elements are located on the faces, which are unchanged in
//! shape).
//!
//! # Hidden pieces
//!
//! A piece is hidden when no light can reach its front: it is covered by a back-to-back
//! face (case 1), or it does not emit and none of its test rays reaches an emitter or a
//! piece that light reaches. The test shoots [`TEST_POINTS`] × [`TEST_DIRECTIONS`] rays, uniform over the
//! hemisphere (so grazing gaps are sampled), from points just in front of the piece;
//! what each ray sees first is recorded, and reachability is propagated from the
//! emitters' fronts. Only pieces of faces that something touches are tested; the rest
//! count as reached. A ray that leaves the scene brings no light (there is none outside).
//! Hidden pieces stay in the geometry (they block rays, and a camera inside a closed box
//! sees them black) but get no elements: they are not solved, not counted in areas, and
//! are reported per object.

use crate::accel::{Bvh, Ray};
use crate::geometry::polygon;
use crate::geometry::union_find::UnionFind;
use crate::math::{mix64, Aabb, Vec3};
use std::collections::HashMap;

/// Contact gap as a fraction of the smaller face's diameter.
pub const GAP_RATIO: f64 = 0.125;
/// Thinnest piece a split may leave, as a fraction of the split face's diameter.
pub const SLIVER_RATIO: f64 = 1e-3;
/// Points per piece of the hidden test.
pub const TEST_POINTS: usize = 4;
/// Directions per point of the hidden test (stratified, uniform over the hemisphere).
pub const TEST_DIRECTIONS: usize = 32;

/// A planar convex polygon given to [`split`]: vertex ids, counter-clockwise about its
/// unit normal.
pub(super) struct InFace<'a> {
    pub points: &'a [u32],
    pub normal: Vec3,
}

/// One piece of a split face.
pub(super) struct Piece {
    /// Vertex ids (3 or 4, convex, counter-clockwise about the face's normal).
    pub points: Vec<u32>,
    /// Lies under a back-to-back face in its plane: hidden without a test.
    pub covered: bool,
    /// Which side of the face's contact lines it lies on: pieces of one face with the same
    /// region are joined by boundaries off every contact line (one surface, shared mesh
    /// vertices); across a contact line (a wall standing on the face) light jumps, and the
    /// pieces are meshed and interpolated apart.
    pub region: u32,
}

/// What [`split`] made.
pub(super) struct Split {
    /// Per input face, its pieces (the face itself when nothing cut it).
    pub pieces: Vec<Vec<Piece>>,
    /// Per input face: something touches it, so its pieces need the hidden test.
    pub touched: Vec<bool>,
    /// Per input face: the first face found crossing it, if any.
    pub crossed_by: Vec<Option<u32>>,
    /// Per input face: splits not made there because they would have left a sliver.
    pub slivers: Vec<u32>,
    /// Piece edges (vertex ids, smaller first) that lie on a contact line.
    pub contact_edges: std::collections::HashSet<(u32, u32)>,
}

type P2 = [f64; 2];

fn cross2(a: P2, b: P2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}
fn sub2(a: P2, b: P2) -> P2 {
    [a[0] - b[0], a[1] - b[1]]
}
fn lerp2(a: P2, b: P2, t: f64) -> P2 {
    [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t]
}

/// A face in its own plane.
struct Frame {
    origin: Vec3,
    u: Vec3,
    v: Vec3,
    normal: Vec3,
    poly: Vec<P2>,
    diameter: f64,
}

impl Frame {
    fn new(pts: &[Vec3], normal: Vec3) -> Frame {
        let (u, v) = polygon::basis(normal);
        let origin = pts[0];
        let poly = pts
            .iter()
            .map(|p| [(*p - origin).dot(u), (*p - origin).dot(v)])
            .collect();
        let mut diameter: f64 = 0.0;
        for a in pts {
            for b in pts {
                diameter = diameter.max(a.distance(*b));
            }
        }
        Frame {
            origin,
            u,
            v,
            normal,
            poly,
            diameter,
        }
    }
    fn to2(&self, p: Vec3) -> P2 {
        let d = p - self.origin;
        [d.dot(self.u), d.dot(self.v)]
    }
    fn to3(&self, p: P2) -> Vec3 {
        self.origin + self.u * p[0] + self.v * p[1]
    }
    fn height(&self, p: Vec3) -> f64 {
        (p - self.origin).dot(self.normal)
    }
}

/// The part of segment a→b inside the convex counter-clockwise polygon `poly` shrunk by
/// `margin` (Cyrus–Beck), as parameters `(t0, t1)` with `t0 < t1`, or None.
fn clip_segment(poly: &[P2], a: P2, b: P2, margin: f64) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    let d = sub2(b, a);
    let n = poly.len();
    for i in 0..n {
        let p = poly[i];
        let q = poly[(i + 1) % n];
        let e = sub2(q, p);
        let len = (e[0] * e[0] + e[1] * e[1]).sqrt();
        if len == 0.0 {
            continue;
        }
        // Inside: cross(e, x − p)/len ≥ margin.
        let f0 = cross2(e, sub2(a, p)) / len - margin;
        let fd = cross2(e, d) / len;
        if fd == 0.0 {
            if f0 < 0.0 {
                return None;
            }
            continue;
        }
        let t = -f0 / fd;
        if fd > 0.0 {
            t0 = t0.max(t);
        } else {
            t1 = t1.min(t);
        }
        if t0 >= t1 {
            return None;
        }
    }
    Some((t0, t1))
}

fn inside_convex(poly: &[P2], x: P2, margin: f64) -> bool {
    let n = poly.len();
    (0..n).all(|i| {
        let e = sub2(poly[(i + 1) % n], poly[i]);
        let len = (e[0] * e[0] + e[1] * e[1]).sqrt();
        len == 0.0 || cross2(e, sub2(x, poly[i])) / len >= margin
    })
}

/// Cut segments and back-to-back covers of face `fi` from the faces near it.
struct Contacts {
    /// Cut segments, each with the sliver width of its split (m).
    segments: Vec<(P2, P2, f64)>,
    covers: Vec<Vec<P2>>,
    touched: bool,
    crossed_by: Option<u32>,
}

fn contacts(
    fi: usize,
    frames: &[Frame],
    faces: &[InFace],
    positions: &[Vec3],
    candidates: &[u32],
    tol: f64,
) -> Contacts {
    let f = &frames[fi];
    let mut out = Contacts {
        segments: Vec::new(),
        covers: Vec::new(),
        touched: false,
        crossed_by: None,
    };
    let add = |out: &mut Contacts, a: P2, b: P2, eps: f64| {
        let Some((t0, t1)) = clip_segment(&f.poly, a, b, 0.0) else {
            return;
        };
        let (p, q) = (lerp2(a, b, t0), lerp2(a, b, t1));
        let d = sub2(q, p);
        if (d[0] * d[0] + d[1] * d[1]).sqrt() <= eps {
            return;
        }
        // Only a segment that reaches into the face's inside can split it.
        if clip_segment(&f.poly, p, q, eps).is_some() {
            out.touched = true;
            out.segments.push((p, q, eps));
        }
    };
    for &gi in candidates {
        let gi = gi as usize;
        if gi == fi {
            continue;
        }
        let shared = faces[gi]
            .points
            .iter()
            .filter(|v| faces[fi].points.contains(v))
            .count();
        if shared >= 2 {
            continue; // neighbours meet along their common edge
        }
        let g = &frames[gi];
        let gpts: Vec<Vec3> = faces[gi]
            .points
            .iter()
            .map(|&v| positions[v as usize])
            .collect();
        let s: Vec<f64> = gpts.iter().map(|&p| f.height(p)).collect();
        let (lo, hi) = s
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        let gap = GAP_RATIO * f.diameter.min(g.diameter);
        let eps = SLIVER_RATIO * f.diameter.min(g.diameter);
        let facing = g.normal.dot(f.normal);
        let edges = |out: &mut Contacts, pts: &[Vec3]| {
            let n = pts.len();
            for k in 0..n {
                add(out, f.to2(pts[k]), f.to2(pts[(k + 1) % n]), eps);
            }
        };
        if lo.abs() <= tol && hi.abs() <= tol {
            // 1. In F's plane.
            if facing < 0.0 {
                let cover: Vec<P2> = gpts.iter().rev().map(|&p| f.to2(p)).collect();
                if overlaps(&f.poly, &cover, eps) {
                    out.touched = true;
                }
                edges(&mut out, &gpts);
                out.covers.push(cover);
            }
        } else if lo < -tol && hi > tol {
            // 2. Crossing F's plane: the segment where G meets it.
            let mut crossing = Vec::with_capacity(2);
            let n = gpts.len();
            for k in 0..n {
                let (sa, sb) = (s[k], s[(k + 1) % n]);
                if (sa < 0.0) != (sb < 0.0) {
                    let t = sa / (sa - sb);
                    crossing.push(f.to2(gpts[k] + (gpts[(k + 1) % n] - gpts[k]) * t));
                }
            }
            if crossing.len() == 2 {
                let before = out.segments.len();
                add(&mut out, crossing[0], crossing[1], eps);
                if out.segments.len() > before && out.crossed_by.is_none() {
                    out.crossed_by = Some(gi as u32);
                }
            }
        } else if lo >= -tol && lo <= gap {
            // 3. In front of F, within the gap.
            if facing.abs() < 0.5 {
                let low: Vec<Vec3> = gpts
                    .iter()
                    .zip(&s)
                    .filter(|(_, &h)| h <= lo + tol.max(1e-6 * g.diameter))
                    .map(|(p, _)| *p)
                    .collect();
                if low.len() >= 2 {
                    // The two lowest vertices farthest apart (an edge of G).
                    let (mut a, mut b, mut best) = (low[0], low[1], -1.0);
                    for x in &low {
                        for y in &low {
                            let d = x.distance(*y);
                            if d > best {
                                (a, b, best) = (*x, *y, d);
                            }
                        }
                    }
                    add(&mut out, f.to2(a), f.to2(b), eps);
                }
            } else if hi <= gap && facing > 0.0 {
                let cover: Vec<P2> = gpts.iter().map(|&p| f.to2(p)).collect();
                if overlaps(&f.poly, &cover, eps) {
                    out.touched = true;
                }
                edges(&mut out, &gpts);
            }
        }
    }
    out
}

/// Whether two convex polygons (any winding) overlap by more than `eps` (separating axes).
fn overlaps(a: &[P2], b: &[P2], eps: f64) -> bool {
    for poly in [a, b] {
        let n = poly.len();
        for i in 0..n {
            let e = sub2(poly[(i + 1) % n], poly[i]);
            let len = (e[0] * e[0] + e[1] * e[1]).sqrt();
            if len == 0.0 {
                continue;
            }
            let axis = [-e[1] / len, e[0] / len];
            let proj = |s: &[P2]| {
                s.iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                        let d = v[0] * axis[0] + v[1] * axis[1];
                        (lo.min(d), hi.max(d))
                    })
            };
            let (alo, ahi) = proj(a);
            let (blo, bhi) = proj(b);
            if ahi.min(bhi) - alo.max(blo) <= eps {
                return false;
            }
        }
    }
    true
}

/// A piece during splitting: its corners, each an existing vertex id or a new point.
#[derive(Clone)]
struct Cell {
    corners: Vec<(Corner, P2)>,
}

#[derive(Clone, Copy, PartialEq)]
enum Corner {
    Old(u32),
    New(usize),
}

/// Split the convex polygon `poly` (corner ids `ids`) by `segments`; new points are
/// pushed to `new_points` (2D, in the face's frame). Returns the cells and the number of
/// splits refused as slivers.
fn split_face(
    poly: &[P2],
    ids: &[u32],
    segments: &[(P2, P2, f64)],
    new_points: &mut Vec<P2>,
) -> (Vec<Cell>, usize) {
    let mut cells = vec![Cell {
        corners: ids
            .iter()
            .zip(poly)
            .map(|(&i, &p)| (Corner::Old(i), p))
            .collect(),
    }];
    let mut slivers = 0;
    for &(a, b, eps) in segments {
        let d = sub2(b, a);
        let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
        let m = [-d[1] / len, d[0] / len];
        let mut next = Vec::with_capacity(cells.len() + 2);
        for cell in cells {
            let pts: Vec<P2> = cell.corners.iter().map(|c| c.1).collect();
            if clip_segment(&pts, a, b, 0.5 * eps).is_none() {
                next.push(cell);
                continue;
            }
            let dist: Vec<f64> = pts
                .iter()
                .map(|p| (p[0] - a[0]) * m[0] + (p[1] - a[1]) * m[1])
                .collect();
            let (lo, hi) = dist
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(x, y), &z| {
                    (x.min(z), y.max(z))
                });
            if hi < eps || lo > -eps {
                slivers += 1;
                next.push(cell);
                continue;
            }
            let on = |x: f64| x.abs() <= 0.1 * eps;
            let (mut left, mut right) = (Vec::new(), Vec::new());
            let n = pts.len();
            for k in 0..n {
                let (da, db) = (dist[k], dist[(k + 1) % n]);
                let ca = cell.corners[k];
                if on(da) {
                    left.push(ca);
                    right.push(ca);
                } else if da > 0.0 {
                    left.push(ca);
                } else {
                    right.push(ca);
                }
                if !on(da) && !on(db) && (da > 0.0) != (db > 0.0) {
                    let t = da / (da - db);
                    let p = lerp2(ca.1, cell.corners[(k + 1) % n].1, t);
                    new_points.push(p);
                    let c = (Corner::New(new_points.len() - 1), p);
                    left.push(c);
                    right.push(c);
                }
            }
            next.push(Cell { corners: left });
            next.push(Cell { corners: right });
        }
        cells = next;
    }
    (cells, slivers)
}

/// Split every face at its contacts. New vertices are appended to `positions` (welded to
/// each other where two faces make the same point).
pub(super) fn split(positions: &mut Vec<Vec3>, faces: &[InFace]) -> Split {
    let mut bounds = Aabb::EMPTY;
    for f in faces {
        for &v in f.points {
            bounds.grow(positions[v as usize]);
        }
    }
    let scale = bounds.diagonal().max(1e-300);
    let tol = 1e-6 * scale;
    let frames: Vec<Frame> = faces
        .iter()
        .map(|f| {
            let pts: Vec<Vec3> = f.points.iter().map(|&v| positions[v as usize]).collect();
            Frame::new(&pts, f.normal)
        })
        .collect();
    // Triangles of every face, for the box queries.
    let mut tris = Vec::new();
    let mut tri_face = Vec::new();
    for (i, f) in faces.iter().enumerate() {
        for k in 1..f.points.len() - 1 {
            tris.push([
                positions[f.points[0] as usize],
                positions[f.points[k] as usize],
                positions[f.points[k + 1] as usize],
            ]);
            tri_face.push(i as u32);
        }
    }
    let bvh = Bvh::build(&tris);
    let per_face = |i: usize| {
        let f = &faces[i];
        let mut b = Aabb::EMPTY;
        for &v in f.points {
            b.grow(positions[v as usize]);
        }
        let pad = Vec3::splat(GAP_RATIO * frames[i].diameter + tol);
        let query = Aabb {
            min: b.min - pad,
            max: b.max + pad,
        };
        let mut cand: Vec<u32> = Vec::new();
        bvh.for_each_overlapping(query, |t| cand.push(tri_face[t as usize]));
        cand.sort_unstable();
        cand.dedup();
        contacts(i, &frames, faces, positions, &cand, tol)
    };
    #[cfg(feature = "parallel")]
    let found: Vec<Contacts> = {
        use rayon::prelude::*;
        (0..faces.len()).into_par_iter().map(per_face).collect()
    };
    #[cfg(not(feature = "parallel"))]
    let found: Vec<Contacts> = (0..faces.len()).map(per_face).collect();

    let quantum = 1e-9 * scale;
    let mut weld: HashMap<[i64; 3], u32> = HashMap::new();
    let mut out = Split {
        pieces: Vec::with_capacity(faces.len()),
        touched: Vec::with_capacity(faces.len()),
        crossed_by: Vec::with_capacity(faces.len()),
        slivers: vec![0; faces.len()],
        contact_edges: Default::default(),
    };
    for (i, (f, c)) in faces.iter().zip(found).enumerate() {
        out.touched.push(c.touched);
        out.crossed_by.push(c.crossed_by);
        if c.segments.is_empty() {
            let covered = c
                .covers
                .iter()
                .any(|cv| inside_convex(cv, centroid2(&frames[i].poly), 0.0));
            out.pieces.push(vec![Piece {
                points: f.points.to_vec(),
                covered,
                region: 0,
            }]);
            continue;
        }
        let fr = &frames[i];
        let eps = c.segments.iter().map(|s| s.2).fold(f64::INFINITY, f64::min);
        let mut new_points = Vec::new();
        let (cells, slivers) = split_face(&fr.poly, f.points, &c.segments, &mut new_points);
        out.slivers[i] = slivers as u32;
        let ids: Vec<u32> = new_points
            .iter()
            .map(|&p| {
                let q = fr.to3(p);
                let key = [
                    (q.x / quantum).round() as i64,
                    (q.y / quantum).round() as i64,
                    (q.z / quantum).round() as i64,
                ];
                *weld.entry(key).or_insert_with(|| {
                    positions.push(q);
                    positions.len() as u32 - 1
                })
            })
            .collect();
        let on_contact = |x: P2| {
            c.segments.iter().any(|&(a, b, e)| {
                let d = sub2(b, a);
                let len2 = d[0] * d[0] + d[1] * d[1];
                let w = sub2(x, a);
                let t = (w[0] * d[0] + w[1] * d[1]) / len2;
                let off = cross2(d, w).abs() / len2.sqrt();
                let slack = 0.25 * e / len2.sqrt();
                off <= 0.25 * e && t >= -slack && t <= 1.0 + slack
            })
        };
        let region = regions(&cells, fr.diameter, &on_contact);
        let mut pieces = Vec::new();
        for (cell, region) in cells.into_iter().zip(region) {
            let corners: Vec<(u32, P2)> = cell
                .corners
                .iter()
                .map(|&(c, p)| {
                    (
                        match c {
                            Corner::Old(v) => v,
                            Corner::New(k) => ids[k],
                        },
                        p,
                    )
                })
                .collect();
            let pts2: Vec<P2> = corners.iter().map(|c| c.1).collect();
            let covered = c
                .covers
                .iter()
                .any(|cv| inside_convex(cv, centroid2(&pts2), 0.25 * eps));
            for part in peel(&corners, fr.diameter) {
                let at = |v: u32| corners.iter().find(|c| c.0 == v).map(|c| c.1);
                for k in 0..part.len() {
                    let (a, b) = (part[k], part[(k + 1) % part.len()]);
                    if let (Some(pa), Some(pb)) = (at(a), at(b)) {
                        if on_contact(lerp2(pa, pb, 0.5)) {
                            out.contact_edges.insert((a.min(b), a.max(b)));
                        }
                    }
                }
                pieces.push(Piece {
                    points: part,
                    covered,
                    region,
                });
            }
        }
        out.pieces.push(pieces);
    }
    out
}

/// Region labels of the cells of one face: cells are joined where their boundaries
/// share a stretch whose midpoint is off every contact line (`on_contact`).
fn regions(cells: &[Cell], diameter: f64, on_contact: &dyn Fn(P2) -> bool) -> Vec<u32> {
    let n = cells.len();
    let mut sets = UnionFind::new(n);
    let tol = 1e-7 * diameter;
    let edges = |c: &Cell| -> Vec<(P2, P2)> {
        let k = c.corners.len();
        (0..k)
            .map(|e| (c.corners[e].1, c.corners[(e + 1) % k].1))
            .collect()
    };
    let all: Vec<Vec<(P2, P2)>> = cells.iter().map(edges).collect();
    for i in 0..n {
        for j in i + 1..n {
            let shared = all[i].iter().any(|&(p0, p1)| {
                let d = sub2(p1, p0);
                let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
                if len <= tol {
                    return false;
                }
                all[j].iter().any(|&(q0, q1)| {
                    let off = |q: P2| cross2(d, sub2(q, p0)).abs() / len;
                    if off(q0) > tol || off(q1) > tol {
                        return false;
                    }
                    let t = |q: P2| {
                        let w = sub2(q, p0);
                        (w[0] * d[0] + w[1] * d[1]) / (len * len)
                    };
                    let (a, b) = (t(q0).min(t(q1)), t(q0).max(t(q1)));
                    let (lo, hi) = (a.max(0.0), b.min(1.0));
                    (hi - lo) * len > tol && !on_contact(lerp2(p0, p1, 0.5 * (lo + hi)))
                })
            });
            if shared {
                sets.union(i as u32, j as u32);
            }
        }
    }
    sets.labels().0
}

fn centroid2(p: &[P2]) -> P2 {
    let (mut cx, mut cy, mut a) = (0.0, 0.0, 0.0);
    for k in 1..p.len().saturating_sub(1) {
        let w = 0.5 * cross2(sub2(p[k], p[0]), sub2(p[k + 1], p[0]));
        cx += w * (p[0][0] + p[k][0] + p[k + 1][0]) / 3.0;
        cy += w * (p[0][1] + p[k][1] + p[k + 1][1]) / 3.0;
        a += w;
    }
    if a.abs() > 0.0 {
        [cx / a, cy / a]
    } else {
        let n = p.len().max(1) as f64;
        [
            p.iter().map(|q| q[0]).sum::<f64>() / n,
            p.iter().map(|q| q[1]).sum::<f64>() / n,
        ]
    }
}

/// A convex cell as triangles and strictly convex quads: quads peeled off its first
/// vertex's fan while more than four corners remain. Corners that are collinear with
/// their neighbours are dropped first; pieces of (nearly) no area are left out.
fn peel(corners: &[(u32, P2)], diameter: f64) -> Vec<Vec<u32>> {
    let tiny = 1e-12 * diameter * diameter;
    let mut c: Vec<(u32, P2)> = Vec::with_capacity(corners.len());
    for (k, &x) in corners.iter().enumerate() {
        let n = corners.len();
        let prev = corners[(k + n - 1) % n].1;
        let next = corners[(k + 1) % n].1;
        if cross2(sub2(x.1, prev), sub2(next, x.1)) > tiny {
            c.push(x);
        }
    }
    let mut out = Vec::new();
    if c.len() < 3 {
        return out;
    }
    let strictly_convex = |q: &[(u32, P2)]| {
        (0..q.len()).all(|i| {
            let (a, b, d) = (q[i].1, q[(i + 1) % q.len()].1, q[(i + 2) % q.len()].1);
            cross2(sub2(b, a), sub2(d, b)) > tiny
        })
    };
    let mut start = 1;
    while c.len() - start > 3 {
        let quad = [c[0], c[start], c[start + 1], c[start + 2]];
        if strictly_convex(&quad) {
            out.push(quad.iter().map(|x| x.0).collect());
            start += 2;
        } else {
            out.push(vec![c[0].0, c[start].0, c[start + 1].0]);
            start += 1;
        }
    }
    let rest: Vec<(u32, P2)> = std::iter::once(c[0])
        .chain(c[start..].iter().copied())
        .collect();
    if rest.len() == 4 && strictly_convex(&rest) {
        out.push(rest.iter().map(|x| x.0).collect());
    } else if rest.len() == 4 {
        out.push(vec![rest[0].0, rest[1].0, rest[2].0]);
        out.push(vec![rest[0].0, rest[2].0, rest[3].0]);
    } else if rest.len() == 3 {
        out.push(rest.iter().map(|x| x.0).collect());
    }
    out
}

/// A face given to [`hidden`]: vertex ids, unit normal, whether it emits, whether it is
/// to be tested (else it counts as reached), whether it is hidden without a test, and
/// the other side of a two-sided face.
pub(super) struct TestFace<'a> {
    pub points: &'a [u32],
    pub normal: Vec3,
    pub emits: bool,
    pub test: bool,
    pub covered: bool,
    pub twin: Option<u32>,
}

/// Which faces no light can reach (see the module documentation).
pub(super) fn hidden(positions: &[Vec3], faces: &[TestFace]) -> Vec<bool> {
    let n = faces.len();
    let mut out: Vec<bool> = faces.iter().map(|f| f.covered).collect();
    if !faces.iter().any(|f| f.test && !f.covered) {
        return out;
    }
    let mut bounds = Aabb::EMPTY;
    let mut tris = Vec::new();
    let mut tri_face = Vec::new();
    for (i, f) in faces.iter().enumerate() {
        for &v in f.points {
            bounds.grow(positions[v as usize]);
        }
        for k in 1..f.points.len() - 1 {
            tris.push([
                positions[f.points[0] as usize],
                positions[f.points[k] as usize],
                positions[f.points[k + 1] as usize],
            ]);
            tri_face.push(i as u32);
        }
    }
    let offset = 1e-6 * bounds.diagonal().max(1e-300);
    let bvh = Bvh::build(&tris);
    // What the rays of each tested face see first: fronts of faces (by id).
    const EMITTER: u32 = u32::MAX;
    let sees = |i: usize| -> Vec<u32> {
        let f = &faces[i];
        if !f.test || f.covered {
            return Vec::new();
        }
        let pts: Vec<Vec3> = f.points.iter().map(|&v| positions[v as usize]).collect();
        let (t, b) = polygon::basis(f.normal);
        let twin = f.twin.unwrap_or(u32::MAX);
        let mut seen = Vec::new();
        let side = (TEST_POINTS as f64).sqrt().round().max(1.0) as usize;
        let (zs, phis) = (4usize, TEST_DIRECTIONS / 4);
        for p in 0..side * side {
            let (pu, pv) = (
                (0.5 + (p % side) as f64) / side as f64,
                (0.5 + (p / side) as f64) / side as f64,
            );
            let x = polygon::point_at(&pts, pu, pv) + f.normal * offset;
            for k in 0..zs * phis {
                let r = mix64((i as u64) << 24 ^ (p as u64) << 12 ^ k as u64);
                let ju = (r >> 11) as f64 / (1u64 << 53) as f64;
                let jv = (mix64(r) >> 11) as f64 / (1u64 << 53) as f64;
                let z = ((k % zs) as f64 + ju) / zs as f64;
                let phi = std::f64::consts::TAU * ((k / zs) as f64 + jv) / phis as f64;
                let s = (1.0 - z * z).max(0.0).sqrt();
                let d = t * (s * phi.cos()) + b * (s * phi.sin()) + f.normal * z;
                let skip = |prim: u32| {
                    let h = tri_face[prim as usize];
                    h == i as u32 || h == twin
                };
                let Some(hit) = bvh.closest_hit(&Ray::new(x, d), 0.0, f64::INFINITY, skip) else {
                    continue;
                };
                let h = tri_face[hit.prim as usize] as usize;
                let front = d.dot(faces[h].normal) < 0.0;
                let h = match (front, faces[h].twin) {
                    (true, _) => h,
                    (false, Some(tw)) => tw as usize,
                    (false, None) => continue, // the back of a one-sided face
                };
                seen.push(if faces[h].emits { EMITTER } else { h as u32 });
            }
        }
        seen.sort_unstable();
        seen.dedup();
        seen
    };
    #[cfg(feature = "parallel")]
    let seen: Vec<Vec<u32>> = {
        use rayon::prelude::*;
        (0..n).into_par_iter().map(sees).collect()
    };
    #[cfg(not(feature = "parallel"))]
    let seen: Vec<Vec<u32>> = (0..n).map(sees).collect();
    // Reached: untested faces, emitters (their light leaves them whatever reaches them),
    // and tested faces that see an emitter or a reached face.
    let mut reached: Vec<bool> = faces
        .iter()
        .map(|f| !f.covered && (!f.test || f.emits))
        .collect();
    let mut seen_by: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut stack = Vec::new();
    for (i, s) in seen.iter().enumerate() {
        for &h in s {
            if h == EMITTER {
                if !reached[i] {
                    reached[i] = true;
                }
            } else {
                seen_by[h as usize].push(i as u32);
            }
        }
    }
    for (i, &r) in reached.iter().enumerate() {
        if r {
            stack.push(i);
        }
    }
    while let Some(h) = stack.pop() {
        for &i in &seen_by[h] {
            let i = i as usize;
            if !reached[i] && !faces[i].covered {
                reached[i] = true;
                stack.push(i);
            }
        }
    }
    for i in 0..n {
        if faces[i].test && !reached[i] {
            out[i] = true;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_segment_splits_a_square_in_two_and_slivers_are_refused() {
        let sq = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let mut np = Vec::new();
        let (cells, sl) = split_face(
            &sq,
            &[0, 1, 2, 3],
            &[([0.25, -1.0], [0.25, 2.0], 1e-3)],
            &mut np,
        );
        assert_eq!((cells.len(), sl, np.len()), (2, 0, 2));
        let mut np = Vec::new();
        // Within the margin (half the sliver width) of an edge: on the edge, no split.
        let (cells, sl) = split_face(
            &sq,
            &[0, 1, 2, 3],
            &[([1e-4, -1.0], [1e-4, 2.0], 1e-3)],
            &mut np,
        );
        assert_eq!((cells.len(), sl), (1, 0));
        // Inside, but nearer the edge than the sliver width: refused, and counted.
        let (cells, sl) = split_face(
            &sq,
            &[0, 1, 2, 3],
            &[([7e-4, -1.0], [7e-4, 2.0], 1e-3)],
            &mut np,
        );
        assert_eq!((cells.len(), sl), (1, 1));
    }

    #[test]
    fn a_footprint_inside_a_square_leaves_it_as_a_piece() {
        // The four edges of a box's base inside a floor: the base becomes a cell whose
        // corners are the footprint's.
        let sq = [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]];
        let f = [[1.0, 1.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0]];
        let segs: Vec<(P2, P2, f64)> = (0..4).map(|k| (f[k], f[(k + 1) % 4], 1e-3)).collect();
        let mut np = Vec::new();
        let (cells, _) = split_face(&sq, &[0, 1, 2, 3], &segs, &mut np);
        let area = |c: &Cell| {
            let p: Vec<P2> = c.corners.iter().map(|x| x.1).collect();
            0.5 * (1..p.len() - 1)
                .map(|k| cross2(sub2(p[k], p[0]), sub2(p[k + 1], p[0])))
                .sum::<f64>()
        };
        let total: f64 = cells.iter().map(area).sum();
        assert!((total - 16.0).abs() < 1e-12);
        let inner = cells
            .iter()
            .filter(|c| {
                let p: Vec<P2> = c.corners.iter().map(|x| x.1).collect();
                inside_convex(&f, centroid2(&p), 0.0)
            })
            .count();
        assert_eq!(inner, 1);
        assert!(cells.iter().any(|c| (area(c) - 1.0).abs() < 1e-12));
    }

    #[test]
    fn peeling_a_hexagon_keeps_its_area() {
        let c: Vec<(u32, P2)> = (0..6)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 6.0;
                (k as u32, [a.cos(), a.sin()])
            })
            .collect();
        let parts = peel(&c, 2.0);
        let area: f64 = parts
            .iter()
            .map(|p| {
                let q: Vec<P2> = p.iter().map(|&i| c[i as usize].1).collect();
                0.5 * (1..q.len() - 1)
                    .map(|k| cross2(sub2(q[k], q[0]), sub2(q[k + 1], q[0])))
                    .sum::<f64>()
            })
            .sum();
        assert!((area - 1.5 * 3f64.sqrt()).abs() < 1e-12);
        assert!(parts.iter().all(|p| p.len() == 3 || p.len() == 4));
    }
}
