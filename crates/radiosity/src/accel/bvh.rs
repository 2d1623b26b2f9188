//! A bounding volume hierarchy over triangles, built with binned SAH.
//!
//! The tree is a flat array of nodes. Every node stores its (slightly padded) box; an
//! interior node points at its two children, which sit next to each other in the array,
//! and a leaf points at a contiguous run of triangles. Triangles are copied into leaf order
//! together with the index they had in the input slice, so hits report the caller's index.
//!
//! Building is sequential and fully deterministic: the same input gives the same tree,
//! bit for bit, on every run and every machine that implements IEEE 754 `f64`.
//!
//! # Robustness
//!
//! * Degenerate triangles (zero or near-zero area, or any coordinate non-finite or beyond
//!   `1e300` in magnitude) are left out of the tree at build time, so they are never hit
//!   and cost nothing during traversal.
//! * The ray/triangle test is Möller–Trumbore in `f64`. It rejects rays that are parallel
//!   to the triangle plane (relative to the edge lengths) and accepts barycentrics a hair
//!   (`1e-10`) outside the triangle, so rays through an edge or vertex shared by two
//!   triangles of a mesh hit at least one of them: closed meshes built from shared vertices
//!   are watertight.
//! * Node boxes are padded by a tiny amount proportional to the scene size, which absorbs
//!   the rounding of the slab test and the tolerance above, also for geometry that lies
//!   exactly on a box face (walls, floor and ceiling of a closed room).
//! * Zero direction components are handled exactly (the slab test picks its near and far
//!   planes by the sign bit and ignores the `0 * inf = NaN` cases).
//! * Queries with a non-finite or zero ray, or NaN bounds on `t`, hit nothing; nothing here
//!   panics on user input.

use crate::math::{Aabb, Vec3};

/// A ray: the points `origin + t * direction`.
///
/// The direction need not be normalised; `t` is measured in units of `|direction|`, so with
/// a unit direction `t` is a distance in scene units (metres).
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    /// Start point, in scene units (metres).
    pub origin: Vec3,
    /// Direction of travel, in scene units per unit of `t`. Must be finite and non-zero for
    /// the ray to hit anything.
    pub direction: Vec3,
}

impl Ray {
    /// A ray from its origin (scene units, metres) and direction (scene units per unit `t`).
    pub const fn new(origin: Vec3, direction: Vec3) -> Ray {
        Ray { origin, direction }
    }

    /// The point at parameter `t`: `origin + t * direction`, in scene units (metres).
    pub fn at(&self, t: f64) -> Vec3 {
        self.origin + self.direction * t
    }
}

/// A ray/triangle hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Index of the triangle in the slice given to [`Bvh::build`].
    pub prim: u32,
    /// Ray parameter of the hit, in units of `|direction|` (scene units, metres, for a unit
    /// direction).
    pub t: f64,
    /// Barycentric weight of vertex `b`: the hit point is `(1 - u - v) a + u b + v c`.
    /// Clamped into the triangle (`u >= 0`, `v >= 0`, `u + v <= 1`).
    pub u: f64,
    /// Barycentric weight of vertex `c` (see [`Hit::u`]).
    pub v: f64,
    /// True when the ray hit the front side: the side from which `a, b, c` wind
    /// counter-clockwise, i.e. `dot(direction, cross(b - a, c - a)) < 0`.
    pub front: bool,
}

/// Work counters of one traversal (see [`Bvh::closest_hit_stats`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TraversalStats {
    /// Number of node boxes tested against the ray (the root, then both children of every
    /// interior node that was entered).
    pub nodes_visited: u32,
    /// Number of ray/triangle intersection tests performed.
    pub primitive_tests: u32,
}

/// Number of SAH bins per axis.
const BINS: usize = 16;
/// Largest leaf the builder makes, except at [`MAX_DEPTH`].
const MAX_LEAF: usize = 4;
/// Depth (root = 0) at which the builder stops splitting. Bounds the traversal stack.
const MAX_DEPTH: usize = 64;
/// SAH cost of visiting an interior node, relative to one triangle test.
const TRAVERSAL_COST: f64 = 1.0;
/// A triangle is degenerate when `|cross(e1, e2)| <= DEGENERATE_EPS * |e1| |e2|`, i.e. the
/// sine of its angle at `a` is below this.
const DEGENERATE_EPS: f64 = 1e-12;
/// A ray is parallel to a triangle when `|det| <= PARALLEL_EPS * |d| |e1| |e2|`, i.e. the
/// cosine between the ray and the plane normal (times the sine above) is below this.
const PARALLEL_EPS: f64 = 1e-12;
/// Barycentric tolerance that closes rounding gaps along shared edges.
const BARY_EPS: f64 = 1e-10;
/// Largest coordinate magnitude of a hittable triangle, in scene units; beyond it box
/// arithmetic could overflow.
const MAX_COORD: f64 = 1e300;
/// Relative padding of node boxes (times the scene scale).
const PAD_REL: f64 = 1e-9;
/// Relative slack of the slab test's far distance (a few ulps).
const SLAB_SLACK: f64 = 4.0 * f64::EPSILON;

/// One node of the flat tree.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Node {
    /// Padded box of everything below, in scene units.
    bounds: Aabb,
    /// Leaf: first triangle slot. Interior: index of the left child (the right one follows).
    offset: u32,
    /// Leaf: number of triangles (> 0). Interior: 0.
    count: u32,
}

/// A triangle prepared for Möller–Trumbore.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Tri {
    /// Vertex `a`.
    a: Vec3,
    /// `b - a`.
    e1: Vec3,
    /// `c - a`.
    e2: Vec3,
    /// `|e1| |e2|`, the scale of the determinant.
    scale: f64,
    /// Index in the input slice.
    prim: u32,
}

impl Tri {
    /// Prepare a triangle; `None` when it is degenerate or not finite (never hittable).
    fn new(t: &[Vec3; 3], prim: u32) -> Option<Tri> {
        let [a, b, c] = *t;
        let sane = |p: Vec3| p.is_finite() && p.abs().max_element() <= MAX_COORD;
        if !(sane(a) && sane(b) && sane(c)) {
            return None;
        }
        let e1 = b - a;
        let e2 = c - a;
        let scale = e1.length() * e2.length();
        let area2 = e1.cross(e2).length();
        let ok = scale.is_finite() && area2.is_finite() && area2 > DEGENERATE_EPS * scale;
        ok.then_some(Tri {
            a,
            e1,
            e2,
            scale,
            prim,
        })
    }

    /// The box of the triangle as intersected (`a`, `a + e1`, `a + e2`).
    fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        b.grow(self.a);
        b.grow(self.a + self.e1);
        b.grow(self.a + self.e2);
        b
    }

    /// Möller–Trumbore: `(t, u, v, front)` for a hit with `t` in `(t_min, t_max)`.
    #[inline(always)]
    fn intersect(&self, r: &PreparedRay, t_min: f64, t_max: f64) -> Option<(f64, f64, f64, bool)> {
        let p = r.direction.cross(self.e2);
        let det = self.e1.dot(p);
        let not_parallel = det.abs() > r.parallel_eps * self.scale;
        if !not_parallel {
            return None;
        }
        let inv_det = 1.0 / det;
        let s = r.origin - self.a;
        let u = s.dot(p) * inv_det;
        if !(-BARY_EPS..=1.0 + BARY_EPS).contains(&u) {
            return None;
        }
        let q = s.cross(self.e1);
        let v = r.direction.dot(q) * inv_det;
        if !(-BARY_EPS..=1.0 + BARY_EPS - u).contains(&v) {
            return None;
        }
        let t = self.e2.dot(q) * inv_det;
        let in_range = t > t_min && t < t_max;
        if !in_range {
            return None;
        }
        Some((t, u, v, det > 0.0))
    }
}

/// Per-ray data for traversal.
struct PreparedRay {
    origin: Vec3,
    direction: Vec3,
    o: [f64; 3],
    inv: [f64; 3],
    neg: [bool; 3],
    /// `PARALLEL_EPS * |direction|`.
    parallel_eps: f64,
}

impl PreparedRay {
    /// `None` for a ray that can hit nothing (non-finite, or zero direction).
    fn new(ray: &Ray) -> Option<PreparedRay> {
        let (o, d) = (ray.origin, ray.direction);
        if !(o.is_finite() && d.is_finite()) {
            return None;
        }
        let big = d.abs().max_element();
        if big <= 0.0 {
            return None;
        }
        // |d| without overflow or underflow of the squares.
        let len = big * (d / big).length();
        Some(PreparedRay {
            origin: o,
            direction: d,
            o: o.to_array(),
            inv: [1.0 / d.x, 1.0 / d.y, 1.0 / d.z],
            neg: [
                d.x.is_sign_negative(),
                d.y.is_sign_negative(),
                d.z.is_sign_negative(),
            ],
            parallel_eps: PARALLEL_EPS * len,
        })
    }

    /// Entry distance into `b` when the ray overlaps it within `[t_min, t_max]`.
    ///
    /// Near and far planes are picked by the sign of the direction, so a zero component
    /// gives `±inf` for an origin outside the slab and `NaN` (from `0 * inf`) only for an
    /// origin exactly on a slab plane; `f64::max`/`min` ignore that `NaN`, which correctly
    /// leaves the slab unbounded.
    #[inline(always)]
    fn hit_box(&self, b: &Aabb, t_min: f64, t_max: f64) -> Option<f64> {
        let lo = [b.min.x, b.min.y, b.min.z];
        let hi = [b.max.x, b.max.y, b.max.z];
        let mut t_near = t_min;
        let mut t_far = t_max;
        for i in 0..3 {
            let (near, far) = if self.neg[i] {
                (hi[i], lo[i])
            } else {
                (lo[i], hi[i])
            };
            t_near = t_near.max((near - self.o[i]) * self.inv[i]);
            t_far = t_far.min((far - self.o[i]) * self.inv[i]);
        }
        overlaps(t_near, t_far).then_some(t_near)
    }
}

/// Whether an entry distance `t_near` lies before the exit `t_far`, with a few ulps of slack.
#[inline(always)]
fn overlaps(t_near: f64, t_far: f64) -> bool {
    t_near < f64::INFINITY && t_near <= t_far + t_far.abs() * SLAB_SLACK
}

/// Work counters, compiled away for the plain queries.
trait Counter {
    fn nodes(&mut self, n: u32);
    fn prim(&mut self);
}

/// The no-op counter.
struct NoCount;

impl Counter for NoCount {
    #[inline(always)]
    fn nodes(&mut self, _: u32) {}
    #[inline(always)]
    fn prim(&mut self) {}
}

impl Counter for TraversalStats {
    #[inline(always)]
    fn nodes(&mut self, n: u32) {
        self.nodes_visited = self.nodes_visited.saturating_add(n);
    }
    #[inline(always)]
    fn prim(&mut self) {
        self.primitive_tests = self.primitive_tests.saturating_add(1);
    }
}

/// A bounding volume hierarchy over triangles (binned SAH, flat node array).
///
/// Build it once with [`Bvh::build`]; queries take `&self` and may run from many threads.
#[derive(Clone, Debug)]
pub struct Bvh {
    /// Nodes; the root is `nodes[0]`. Empty when no triangle can be hit.
    nodes: Vec<Node>,
    /// Hittable triangles in leaf order.
    tris: Vec<Tri>,
    /// Number of input triangles, degenerate ones included.
    len: usize,
    /// Unpadded box of the hittable triangles.
    bounds: Aabb,
}

impl Default for Bvh {
    /// The empty BVH, which hits nothing.
    fn default() -> Bvh {
        Bvh::build(&[])
    }
}

/// Per-primitive build data.
struct Builder<'a> {
    tris: &'a [Tri],
    bounds: Vec<Aabb>,
    centroids: Vec<Vec3>,
    order: Vec<u32>,
    nodes: Vec<Node>,
    pad: f64,
}

/// One SAH bin.
#[derive(Clone, Copy)]
struct Bin {
    bounds: Aabb,
    count: u32,
}

/// The bin of centroid coordinate `c` (same formula for binning and partitioning).
#[inline(always)]
fn bin_of(c: f64, c_min: f64, scale: f64) -> usize {
    // `as usize` saturates (negative and NaN give 0).
    (((c - c_min) * scale) as usize).min(BINS - 1)
}

/// Component `i` of a vector.
#[inline(always)]
fn comp(v: Vec3, i: usize) -> f64 {
    match i {
        0 => v.x,
        1 => v.y,
        _ => v.z,
    }
}

impl Builder<'_> {
    fn padded(&self, b: Aabb) -> Aabb {
        Aabb {
            min: b.min - Vec3::splat(self.pad),
            max: b.max + Vec3::splat(self.pad),
        }
    }

    /// Build the subtree of `order[start..end]` into `nodes[node]`.
    fn build(&mut self, node: usize, start: usize, end: usize, depth: usize) {
        let mut bounds = Aabb::EMPTY;
        let mut cbounds = Aabb::EMPTY;
        for &i in &self.order[start..end] {
            bounds = bounds.union(self.bounds[i as usize]);
            cbounds.grow(self.centroids[i as usize]);
        }
        self.nodes[node].bounds = self.padded(bounds);
        let count = end - start;
        debug_assert!(count > 0, "empty BVH node");
        if count == 1 || depth >= MAX_DEPTH {
            self.make_leaf(node, start, count);
            return;
        }

        // Best split over the three axes: (cost, axis, last bin of the left side).
        let mut best: Option<(f64, usize, usize)> = None;
        for axis in 0..3 {
            let c_min = comp(cbounds.min, axis);
            let extent = comp(cbounds.max, axis) - c_min;
            let splittable = extent > 0.0;
            if !splittable {
                continue;
            }
            let scale = BINS as f64 / extent;
            let mut bins = [Bin {
                bounds: Aabb::EMPTY,
                count: 0,
            }; BINS];
            for &i in &self.order[start..end] {
                let b = &mut bins[bin_of(comp(self.centroids[i as usize], axis), c_min, scale)];
                b.bounds = b.bounds.union(self.bounds[i as usize]);
                b.count += 1;
            }
            // right_*[k]: bins k.. together.
            let mut right_area = [0.0; BINS];
            let mut right_count = [0u32; BINS];
            let (mut acc, mut n) = (Aabb::EMPTY, 0u32);
            for k in (1..BINS).rev() {
                acc = acc.union(bins[k].bounds);
                n += bins[k].count;
                right_area[k] = acc.surface_area();
                right_count[k] = n;
            }
            let (mut acc, mut n) = (Aabb::EMPTY, 0u32);
            for k in 0..BINS - 1 {
                acc = acc.union(bins[k].bounds);
                n += bins[k].count;
                let rn = right_count[k + 1];
                if n == 0 || rn == 0 {
                    continue;
                }
                let cost = acc.surface_area() * f64::from(n) + right_area[k + 1] * f64::from(rn);
                if best.is_none_or(|(c, _, _)| cost < c) {
                    best = Some((cost, axis, k));
                }
            }
        }

        let area = bounds.surface_area();
        let leaf_cost = area * count as f64;
        let mid = match best {
            Some((cost, _, _))
                if count <= MAX_LEAF && leaf_cost <= TRAVERSAL_COST * area + cost =>
            {
                self.make_leaf(node, start, count);
                return;
            }
            Some((_, axis, split)) => {
                let c_min = comp(cbounds.min, axis);
                let scale = BINS as f64 / (comp(cbounds.max, axis) - c_min);
                let (mut i, mut j) = (start, end);
                while i < j {
                    let c = comp(self.centroids[self.order[i] as usize], axis);
                    if bin_of(c, c_min, scale) <= split {
                        i += 1;
                    } else {
                        j -= 1;
                        self.order.swap(i, j);
                    }
                }
                debug_assert!(i > start && i < end, "SAH split left a side empty");
                if i > start && i < end {
                    i
                } else {
                    start + count / 2
                }
            }
            // All centroids coincide: no plane separates them.
            None if count <= MAX_LEAF => {
                self.make_leaf(node, start, count);
                return;
            }
            None => start + count / 2,
        };

        let left = self.nodes.len();
        let placeholder = Node {
            bounds: Aabb::EMPTY,
            offset: 0,
            count: 0,
        };
        self.nodes.push(placeholder);
        self.nodes.push(placeholder);
        // At most 2^31 - 1 triangles, so fewer than 2^32 nodes: indices fit in u32.
        self.nodes[node].offset = left as u32;
        self.nodes[node].count = 0;
        self.build(left, start, mid, depth + 1);
        self.build(left + 1, mid, end, depth + 1);
    }

    fn make_leaf(&mut self, node: usize, start: usize, count: usize) {
        self.nodes[node].offset = start as u32;
        self.nodes[node].count = count as u32;
    }
}

impl Bvh {
    /// Build over triangles, each `[a, b, c]` in scene units (metres).
    ///
    /// Degenerate triangles (zero or near-zero area, or a coordinate that is not finite or
    /// exceeds `1e300` in magnitude) are allowed: they keep their index, count in
    /// [`Bvh::len`], and are never hit. An empty slice gives an empty BVH that hits nothing.
    /// Only the first `2^31 - 1` triangles can be hit (node and primitive indices are
    /// `u32`). Sequential and deterministic.
    pub fn build(triangles: &[[Vec3; 3]]) -> Bvh {
        let tris: Vec<Tri> = triangles
            .iter()
            .take((u32::MAX / 2) as usize)
            .enumerate()
            .filter_map(|(i, t)| Tri::new(t, i as u32))
            .collect();
        let len = triangles.len();
        if tris.is_empty() {
            return Bvh {
                nodes: Vec::new(),
                tris,
                len,
                bounds: Aabb::EMPTY,
            };
        }
        let bounds: Vec<Aabb> = tris.iter().map(Tri::bounds).collect();
        let centroids = bounds.iter().map(|b| b.center()).collect();
        let scene = bounds.iter().fold(Aabb::EMPTY, |acc, b| acc.union(*b));
        let scale = scene
            .min
            .abs()
            .max(scene.max.abs())
            .max_element()
            .max(scene.diagonal());
        let pad = (scale * PAD_REL).max(f64::MIN_POSITIVE);
        let mut builder = Builder {
            tris: &tris,
            bounds,
            centroids,
            order: (0..tris.len() as u32).collect(),
            nodes: Vec::with_capacity(tris.len()),
            pad,
        };
        builder.nodes.push(Node {
            bounds: Aabb::EMPTY,
            offset: 0,
            count: 0,
        });
        builder.build(0, 0, tris.len(), 0);
        builder.nodes.shrink_to_fit();
        let ordered = builder
            .order
            .iter()
            .map(|&i| builder.tris[i as usize])
            .collect();
        Bvh {
            nodes: builder.nodes,
            tris: ordered,
            len,
            bounds: scene,
        }
    }

    /// Number of triangles given to [`Bvh::build`], degenerate ones included.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when built from an empty slice.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Box of the triangles that can be hit, in scene units (metres);
    /// [`Aabb::EMPTY`] when there are none.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Nearest hit with `t` in the open interval `(t_min, t_max)` (units of
    /// `|ray.direction|`); `skip(prim)` returning true ignores that triangle (used to ignore
    /// the faces a ray starts and ends on).
    pub fn closest_hit(
        &self,
        ray: &Ray,
        t_min: f64,
        t_max: f64,
        skip: impl Fn(u32) -> bool,
    ) -> Option<Hit> {
        self.traverse::<false, _, _>(ray, t_min, t_max, &skip, &mut NoCount)
    }

    /// True when some triangle not skipped (`skip(prim)`) has a bounding box that overlaps
    /// the open box `b` (scene units): a conservative test for "something could be inside
    /// this box". Triangles that only touch `b`'s boundary do not count. Used to find
    /// pairs of faces that nothing can block (the segments between two convex faces lie in
    /// the box around both).
    pub fn any_overlapping(&self, b: Aabb, skip: impl Fn(u32) -> bool) -> bool {
        self.any_overlapping_where(b, |prim, _| !skip(prim))
    }

    /// Whether some triangle whose bounding box overlaps `b` (as for
    /// [`Bvh::any_overlapping`]) passes `test(prim, vertices)`; stops at the first.
    pub fn any_overlapping_where(&self, b: Aabb, test: impl Fn(u32, [Vec3; 3]) -> bool) -> bool {
        let mut any = false;
        self.visit_overlapping(b, true, |tri| {
            any = match tri {
                None => true,
                Some(t) => test(t.prim, [t.a, t.a + t.e1, t.a + t.e2]),
            };
            any
        });
        any
    }

    /// Calls `visit(prim)` for every triangle whose bounding box meets the closed box `b`
    /// (touching counts), each once, in a fixed order. (The builder's depth limit keeps the
    /// traversal stack from overflowing, so no triangle is left out.)
    pub fn for_each_overlapping(&self, b: Aabb, mut visit: impl FnMut(u32)) {
        self.visit_overlapping(b, false, |tri| {
            if let Some(t) = tri {
                visit(t.prim);
            }
            false
        });
    }

    /// The box query behind [`Bvh::any_overlapping`] (`open`: boxes must overlap with
    /// positive volume) and [`Bvh::for_each_overlapping`] (closed boxes); stops when
    /// `visit` returns true, or conservatively (`visit(None)`) past the depth limit.
    fn visit_overlapping(&self, b: Aabb, open: bool, mut visit: impl FnMut(Option<&Tri>) -> bool) {
        if self.nodes.is_empty() || self.tris.is_empty() {
            return;
        }
        let meets = |lo: Vec3, hi: Vec3| {
            if open {
                lo.x < b.max.x
                    && hi.x > b.min.x
                    && lo.y < b.max.y
                    && hi.y > b.min.y
                    && lo.z < b.max.z
                    && hi.z > b.min.z
            } else {
                lo.x <= b.max.x
                    && hi.x >= b.min.x
                    && lo.y <= b.max.y
                    && hi.y >= b.min.y
                    && lo.z <= b.max.z
                    && hi.z >= b.min.z
            }
        };
        let mut stack = [0u32; MAX_DEPTH + 1];
        let mut sp = 1;
        while sp > 0 {
            sp -= 1;
            let node = &self.nodes[stack[sp] as usize];
            if !meets(node.bounds.min, node.bounds.max) {
                continue;
            }
            if node.count > 0 {
                let first = node.offset as usize;
                for tri in &self.tris[first..first + node.count as usize] {
                    let (p1, p2) = (tri.a + tri.e1, tri.a + tri.e2);
                    if meets(tri.a.min(p1).min(p2), tri.a.max(p1).max(p2)) && visit(Some(tri)) {
                        return;
                    }
                }
            } else if sp + 2 <= stack.len() {
                stack[sp] = node.offset;
                stack[sp + 1] = node.offset + 1;
                sp += 2;
            } else if visit(None) {
                return; // deeper than the builder makes: be conservative
            }
        }
    }

    /// Whether anything is hit with `t` in the open interval `(t_min, t_max)`; stops at the
    /// first hit found. `skip` as for [`Bvh::closest_hit`].
    pub fn occluded(&self, ray: &Ray, t_min: f64, t_max: f64, skip: impl Fn(u32) -> bool) -> bool {
        self.traverse::<true, _, _>(ray, t_min, t_max, &skip, &mut NoCount)
            .is_some()
    }

    /// Kernel-weighted visibility of `points` on a surface of unit normal `ny`, seen from
    /// `x` on a surface of unit normal `nx` (all in metres): `(seen, total)` with
    /// `total = Σ w_k` and `seen` the same sum over the points whose segment from `x` is not
    /// blocked (`skip` as for [`Bvh::occluded`]), `w_k = (nx·d)(−ny·d)/|d|⁴` for
    /// `d = y_k − x` (the point-to-point kernel `cos θ_x cos θ_y / r²` up to a constant).
    /// Points not in front of both surfaces weigh nothing. `seen / total` is the visible
    /// fraction of a polygon sampled at `points`: exact when it is wholly visible or wholly
    /// hidden, the kernel-weighted ratio in between.
    pub fn weighted_visibility(
        &self,
        x: Vec3,
        nx: Vec3,
        ny: Vec3,
        points: impl IntoIterator<Item = Vec3>,
        skip: impl Fn(u32) -> bool,
    ) -> (f64, f64) {
        let (mut seen, mut total) = (0.0, 0.0);
        for y in points {
            let d = y - x;
            let r2 = d.length_squared();
            let w = d.dot(nx) * -d.dot(ny) / (r2 * r2);
            if !(w > 0.0 && w.is_finite()) {
                continue;
            }
            total += w;
            if !self.occluded(&Ray::new(x, d), 1e-9, 1.0 - 1e-9, &skip) {
                seen += w;
            }
        }
        (seen, total)
    }

    /// [`Bvh::closest_hit`] without a skip rule, also counting the work done.
    pub fn closest_hit_stats(
        &self,
        ray: &Ray,
        t_min: f64,
        t_max: f64,
    ) -> (Option<Hit>, TraversalStats) {
        let mut stats = TraversalStats::default();
        let hit = self.traverse::<false, _, _>(ray, t_min, t_max, &|_| false, &mut stats);
        (hit, stats)
    }

    /// The traversal behind every query; `ANY` stops at the first hit.
    #[inline(always)]
    fn traverse<const ANY: bool, F: Fn(u32) -> bool, C: Counter>(
        &self,
        ray: &Ray,
        t_min: f64,
        t_max: f64,
        skip: &F,
        counter: &mut C,
    ) -> Option<Hit> {
        let valid_range = t_min < t_max;
        if self.nodes.is_empty() || !valid_range {
            return None;
        }
        let r = PreparedRay::new(ray)?;
        counter.nodes(1);
        r.hit_box(&self.nodes[0].bounds, t_min, t_max)?;

        let mut best_t = t_max;
        let mut best: Option<(u32, f64, f64, bool)> = None;
        // Every push happens at a distinct interior depth below MAX_DEPTH.
        let mut stack = [(0u32, 0.0f64); MAX_DEPTH];
        let mut sp = 0usize;
        let mut current = 0usize;
        'outer: loop {
            let node = &self.nodes[current];
            if node.count > 0 {
                let first = node.offset as usize;
                for tri in &self.tris[first..first + node.count as usize] {
                    if skip(tri.prim) {
                        continue;
                    }
                    counter.prim();
                    if let Some((t, u, v, front)) = tri.intersect(&r, t_min, best_t) {
                        best_t = t;
                        best = Some((tri.prim, u, v, front));
                        if ANY {
                            break 'outer;
                        }
                    }
                }
            } else {
                let left = node.offset as usize;
                counter.nodes(2);
                let hl = r.hit_box(&self.nodes[left].bounds, t_min, best_t);
                let hr = r.hit_box(&self.nodes[left + 1].bounds, t_min, best_t);
                match (hl, hr) {
                    (Some(tl), Some(tr)) => {
                        let (near, far, t_far) = if tl <= tr {
                            (left, left + 1, tr)
                        } else {
                            (left + 1, left, tl)
                        };
                        debug_assert!(sp < MAX_DEPTH, "BVH deeper than MAX_DEPTH");
                        stack[sp] = (far as u32, t_far);
                        sp += 1;
                        current = near;
                        continue;
                    }
                    (Some(_), None) => {
                        current = left;
                        continue;
                    }
                    (None, Some(_)) => {
                        current = left + 1;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            loop {
                if sp == 0 {
                    break 'outer;
                }
                sp -= 1;
                let (n, t_near) = stack[sp];
                if overlaps(t_near, best_t) {
                    current = n as usize;
                    continue 'outer;
                }
            }
        }
        best.map(|(prim, u, v, front)| {
            let (mut u, mut v) = (u.max(0.0), v.max(0.0));
            let sum = u + v;
            if sum > 1.0 {
                u /= sum;
                v /= sum;
            }
            Hit {
                prim,
                t: best_t,
                u,
                v,
                front,
            }
        })
    }

    /// Check the structure's invariants: every hittable triangle referenced exactly once
    /// (degenerate ones are deliberately not stored), child boxes inside their parent's box,
    /// leaf triangle boxes inside the leaf box, all nodes reachable, depth bounded.
    /// `Err` describes the first violation found.
    pub fn validate(&self) -> Result<(), String> {
        let contains = |outer: &Aabb, inner: &Aabb| {
            outer.min.cmple(inner.min).all() && inner.max.cmple(outer.max).all()
        };
        if self.tris.len() > self.len {
            return Err(format!(
                "{} stored triangles but only {} input triangles",
                self.tris.len(),
                self.len
            ));
        }
        if self.nodes.is_empty() {
            return if self.tris.is_empty() {
                Ok(())
            } else {
                Err(format!("no nodes but {} triangles", self.tris.len()))
            };
        }
        let root = &self.nodes[0].bounds;
        if !contains(root, &self.bounds) {
            return Err(format!(
                "root box {root:?} does not contain the scene bounds {:?}",
                self.bounds
            ));
        }
        let mut node_seen = vec![false; self.nodes.len()];
        let mut slot_seen = vec![false; self.tris.len()];
        let mut prim_seen = vec![false; self.len];
        let mut stack = vec![(0usize, 0usize)];
        while let Some((ni, depth)) = stack.pop() {
            let Some(node) = self.nodes.get(ni) else {
                return Err(format!("node index {ni} out of range"));
            };
            if std::mem::replace(&mut node_seen[ni], true) {
                return Err(format!("node {ni} reached twice"));
            }
            if depth > MAX_DEPTH {
                return Err(format!("node {ni} at depth {depth} > {MAX_DEPTH}"));
            }
            let b = &node.bounds;
            if !(b.min.is_finite() && b.max.is_finite() && b.min.cmple(b.max).all()) {
                return Err(format!("node {ni} has an invalid box {b:?}"));
            }
            if node.count > 0 {
                let first = node.offset as usize;
                let end = first + node.count as usize;
                if end > self.tris.len() {
                    return Err(format!(
                        "leaf {ni} covers slots {first}..{end} of {}",
                        self.tris.len()
                    ));
                }
                for (slot, tri) in self.tris[first..end].iter().enumerate() {
                    let slot = first + slot;
                    if std::mem::replace(&mut slot_seen[slot], true) {
                        return Err(format!("triangle slot {slot} referenced twice"));
                    }
                    let p = tri.prim as usize;
                    if p >= self.len {
                        return Err(format!("slot {slot} holds primitive {p} >= {}", self.len));
                    }
                    if std::mem::replace(&mut prim_seen[p], true) {
                        return Err(format!("primitive {p} stored twice"));
                    }
                    let tb = tri.bounds();
                    if !contains(b, &tb) {
                        return Err(format!(
                            "primitive {p} box {tb:?} outside leaf {ni} box {b:?}"
                        ));
                    }
                    let area2 = tri.e1.cross(tri.e2).length();
                    let sound = tri.scale.is_finite() && area2 > DEGENERATE_EPS * tri.scale;
                    if !sound {
                        return Err(format!("primitive {p} is degenerate but stored"));
                    }
                }
            } else {
                let left = node.offset as usize;
                if left <= ni || left + 1 >= self.nodes.len() {
                    return Err(format!(
                        "interior node {ni} has children {left}, {} of {} nodes",
                        left + 1,
                        self.nodes.len()
                    ));
                }
                for c in [left, left + 1] {
                    let cb = &self.nodes[c].bounds;
                    if !contains(b, cb) {
                        return Err(format!(
                            "child {c} box {cb:?} outside parent {ni} box {b:?}"
                        ));
                    }
                    stack.push((c, depth + 1));
                }
            }
        }
        if let Some(ni) = node_seen.iter().position(|s| !s) {
            return Err(format!("node {ni} is unreachable"));
        }
        if let Some(slot) = slot_seen.iter().position(|s| !s) {
            return Err(format!("triangle slot {slot} is in no leaf"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// xorshift64* — deterministic, no dependencies.
    struct Rng(u64);

    impl Rng {
        fn next_u64(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
        }
        /// Uniform in [0, 1).
        fn f(&mut self) -> f64 {
            (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
        }
        fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.f()
        }
        fn in_box(&mut self, lo: Vec3, hi: Vec3) -> Vec3 {
            Vec3::new(
                self.range(lo.x, hi.x),
                self.range(lo.y, hi.y),
                self.range(lo.z, hi.z),
            )
        }
        /// Uniform on the unit sphere.
        fn dir(&mut self) -> Vec3 {
            loop {
                let v = self.in_box(Vec3::splat(-1.0), Vec3::splat(1.0));
                let l = v.length_squared();
                if l > 1e-6 && l <= 1.0 {
                    return v / l.sqrt();
                }
            }
        }
    }

    /// Brute force over every input triangle with the same primitive test.
    fn brute(
        tris: &[[Vec3; 3]],
        ray: &Ray,
        t_min: f64,
        t_max: f64,
        skip: impl Fn(u32) -> bool,
    ) -> Option<(u32, f64)> {
        let r = PreparedRay::new(ray)?;
        let mut best: Option<(u32, f64)> = None;
        for (i, t) in tris.iter().enumerate() {
            let Some(tri) = Tri::new(t, i as u32) else {
                continue;
            };
            if skip(i as u32) {
                continue;
            }
            let limit = best.map_or(t_max, |b| b.1);
            if let Some((t, ..)) = tri.intersect(&r, t_min, limit) {
                best = Some((i as u32, t));
            }
        }
        best
    }

    /// (max depth, largest leaf, number of leaves) of a tree.
    fn shape(bvh: &Bvh) -> (usize, usize, usize) {
        let (mut depth, mut leaf, mut leaves) = (0, 0, 0);
        if bvh.nodes.is_empty() {
            return (0, 0, 0);
        }
        let mut stack = vec![(0usize, 0usize)];
        while let Some((n, d)) = stack.pop() {
            depth = depth.max(d);
            let node = &bvh.nodes[n];
            if node.count > 0 {
                leaf = leaf.max(node.count as usize);
                leaves += 1;
            } else {
                stack.push((node.offset as usize, d + 1));
                stack.push((node.offset as usize + 1, d + 1));
            }
        }
        (depth, leaf, leaves)
    }

    fn unit_tri() -> [Vec3; 3] {
        [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ]
    }

    #[test]
    fn empty_bvh_hits_nothing() {
        let bvh = Bvh::build(&[]);
        assert_eq!(bvh.len(), 0);
        assert!(bvh.is_empty());
        assert_eq!(bvh.bounds(), Aabb::EMPTY);
        bvh.validate().unwrap();
        let ray = Ray::new(Vec3::ZERO, Vec3::X);
        assert_eq!(bvh.closest_hit(&ray, 0.0, f64::INFINITY, |_| false), None);
        assert!(!bvh.occluded(&ray, 0.0, f64::INFINITY, |_| false));
        let (hit, stats) = bvh.closest_hit_stats(&ray, 0.0, f64::INFINITY);
        assert_eq!(hit, None);
        assert_eq!(stats, TraversalStats::default());
        assert!(Bvh::default().is_empty());
    }

    #[test]
    fn single_triangle_hit_t_barycentrics_and_side() {
        let [a, b, c] = unit_tri();
        let ccw = Bvh::build(&[[a, b, c]]);
        let cw = Bvh::build(&[[a, c, b]]);
        ccw.validate().unwrap();
        cw.validate().unwrap();
        assert_eq!(ccw.len(), 1);
        assert!(!ccw.is_empty());
        assert_eq!(ccw.bounds().min, Vec3::ZERO);
        assert_eq!(ccw.bounds().max, Vec3::new(1.0, 1.0, 0.0));

        // From above (+z side: a, b, c counter-clockwise), direction with zero x and y.
        let down = Ray::new(Vec3::new(0.25, 0.5, 1.0), Vec3::new(0.0, 0.0, -1.0));
        let h = ccw
            .closest_hit(&down, 0.0, f64::INFINITY, |_| false)
            .unwrap();
        assert_eq!(h.prim, 0);
        assert!((h.t - 1.0).abs() < 1e-12, "{h:?}");
        assert!(
            (h.u - 0.25).abs() < 1e-12 && (h.v - 0.5).abs() < 1e-12,
            "{h:?}"
        );
        assert!(h.front);
        let p = (1.0 - h.u - h.v) * a + h.u * b + h.v * c;
        assert!((p - down.at(h.t)).length() < 1e-12);

        // Reversed winding: back side, and u, v swap roles.
        let h = cw
            .closest_hit(&down, 0.0, f64::INFINITY, |_| false)
            .unwrap();
        assert!(!h.front);
        assert!((h.t - 1.0).abs() < 1e-12);
        assert!(
            (h.u - 0.5).abs() < 1e-12 && (h.v - 0.25).abs() < 1e-12,
            "{h:?}"
        );

        // From below with a non-unit direction: t in units of |direction|.
        let up = Ray::new(Vec3::new(0.25, 0.5, -1.0), Vec3::new(0.0, 0.0, 2.0));
        let h = ccw.closest_hit(&up, 0.0, f64::INFINITY, |_| false).unwrap();
        assert!((h.t - 0.5).abs() < 1e-12, "{h:?}");
        assert!(!h.front);
        assert!(
            cw.closest_hit(&up, 0.0, f64::INFINITY, |_| false)
                .unwrap()
                .front
        );

        // Oblique ray: check against the hand-computed point.
        let target = Vec3::new(0.1, 0.2, 0.0);
        let o = Vec3::new(-1.0, 2.0, 3.0);
        let ray = Ray::new(o, target - o);
        let h = ccw
            .closest_hit(&ray, 0.0, f64::INFINITY, |_| false)
            .unwrap();
        assert!((h.t - 1.0).abs() < 1e-12 && (h.u - 0.1).abs() < 1e-12);
        assert!((h.v - 0.2).abs() < 1e-12 && h.front);

        // Misses beside the triangle, and behind the origin.
        let beside = Ray::new(Vec3::new(0.75, 0.75, 1.0), Vec3::new(0.0, 0.0, -1.0));
        assert_eq!(
            ccw.closest_hit(&beside, 0.0, f64::INFINITY, |_| false),
            None
        );
        let away = Ray::new(Vec3::new(0.25, 0.5, 1.0), Vec3::new(0.0, 0.0, 1.0));
        assert_eq!(ccw.closest_hit(&away, 0.0, f64::INFINITY, |_| false), None);
        assert!(!ccw.occluded(&away, 0.0, f64::INFINITY, |_| false));
    }

    #[test]
    fn parallel_rays_miss() {
        let bvh = Bvh::build(&[unit_tri()]);
        // In the plane of the triangle, through its interior.
        let in_plane = Ray::new(Vec3::new(-1.0, 0.25, 0.0), Vec3::X);
        assert_eq!(
            bvh.closest_hit(&in_plane, 0.0, f64::INFINITY, |_| false),
            None
        );
        assert!(!bvh.occluded(&in_plane, f64::NEG_INFINITY, f64::INFINITY, |_| false));
        // Parallel, just above.
        let above = Ray::new(Vec3::new(-1.0, -1.0, 1e-3), Vec3::new(1.0, 1.0, 0.0));
        assert_eq!(bvh.closest_hit(&above, 0.0, f64::INFINITY, |_| false), None);
        // Nearly parallel but not within tolerance: still hits.
        let grazing = Ray::new(
            Vec3::new(-1.0, 0.25, 1e-3),
            Vec3::new(1.0, 0.0, -1e-3 / 1.25),
        );
        let h = bvh
            .closest_hit(&grazing, 0.0, f64::INFINITY, |_| false)
            .unwrap();
        assert!((h.t - 1.25).abs() < 1e-9, "{h:?}");
    }

    #[test]
    fn t_range_is_open_and_respected() {
        let bvh = Bvh::build(&[unit_tri()]);
        let ray = Ray::new(Vec3::new(0.25, 0.25, 1.0), Vec3::new(0.0, 0.0, -1.0));
        let hit = |lo, hi| bvh.closest_hit(&ray, lo, hi, |_| false).map(|h| h.t);
        let occ = |lo, hi| bvh.occluded(&ray, lo, hi, |_| false);
        assert_eq!(hit(0.0, 1.0), None);
        assert!(!occ(0.0, 1.0));
        assert_eq!(hit(1.0, 2.0), None);
        assert!(!occ(1.0, 2.0));
        assert_eq!(hit(0.0, 1.0 + 1e-9), Some(1.0));
        assert!(occ(0.0, 1.0 + 1e-9));
        assert_eq!(hit(1.0 - 1e-9, 2.0), Some(1.0));
        assert!(occ(1.0 - 1e-9, 2.0));
        // A negative t_min finds hits behind the origin.
        let back = Ray::new(Vec3::new(0.25, 0.25, 1.0), Vec3::new(0.0, 0.0, 1.0));
        let h = bvh
            .closest_hit(&back, f64::NEG_INFINITY, 0.0, |_| false)
            .unwrap();
        assert!((h.t + 1.0).abs() < 1e-12);
        // Empty and NaN ranges.
        assert_eq!(hit(2.0, 0.5), None);
        assert_eq!(hit(f64::NAN, 2.0), None);
        assert_eq!(hit(0.0, f64::NAN), None);
        assert!(!occ(f64::NAN, f64::NAN));
    }

    #[test]
    fn skip_is_respected() {
        // Two stacked triangles; skipping the nearer one reports the farther one.
        let t0 = unit_tri();
        let t1 = t0.map(|p| p - Vec3::Z);
        let bvh = Bvh::build(&[t0, t1]);
        bvh.validate().unwrap();
        let ray = Ray::new(Vec3::new(0.25, 0.25, 1.0), Vec3::new(0.0, 0.0, -1.0));
        let h = bvh
            .closest_hit(&ray, 0.0, f64::INFINITY, |_| false)
            .unwrap();
        assert_eq!((h.prim, h.t), (0, 1.0));
        let h = bvh
            .closest_hit(&ray, 0.0, f64::INFINITY, |p| p == 0)
            .unwrap();
        assert_eq!((h.prim, h.t), (1, 2.0));
        assert_eq!(bvh.closest_hit(&ray, 0.0, f64::INFINITY, |_| true), None);
        assert!(bvh.occluded(&ray, 0.0, f64::INFINITY, |p| p == 0));
        assert!(!bvh.occluded(&ray, 0.0, f64::INFINITY, |_| true));
        // Skip plus range: the only remaining triangle is out of range.
        assert!(!bvh.occluded(&ray, 0.0, 1.5, |p| p == 0));
    }

    #[test]
    fn degenerate_and_invalid_input_never_hit_and_never_panic() {
        let good = unit_tri();
        let o = Vec3::new(0.2, 0.2, 0.0);
        let tris = [
            [o, o, o],                                              // a point
            [Vec3::ZERO, Vec3::X, Vec3::X * 2.0],                   // collinear
            [Vec3::ZERO, Vec3::X, Vec3::ZERO],                      // repeated vertex
            [Vec3::new(f64::NAN, 0.0, 0.0), Vec3::X, Vec3::Y],      // NaN
            [Vec3::new(f64::INFINITY, 0.0, 0.0), Vec3::X, Vec3::Y], // inf
            [Vec3::new(1e308, 0.0, 0.0), Vec3::X, Vec3::Y],         // overflow-prone
            good,
        ];
        let bvh = Bvh::build(&tris);
        bvh.validate().unwrap();
        assert_eq!(bvh.len(), tris.len());
        assert_eq!(bvh.tris.len(), 1);
        assert!(bvh.bounds().max.is_finite());
        let down = Vec3::new(0.0, 0.0, -1.0);
        let ray = Ray::new(Vec3::new(0.2, 0.2, 1.0), down);
        assert_eq!(
            bvh.closest_hit(&ray, 0.0, f64::INFINITY, |_| false)
                .unwrap()
                .prim,
            6
        );
        // Through the collinear and point triangles, outside the good one.
        for origin in [Vec3::new(0.5, 0.0, 1.0), Vec3::new(1.5, 0.0, 1.0)] {
            let r = Ray::new(origin, down);
            let h = bvh.closest_hit(&r, 0.0, f64::INFINITY, |_| false);
            assert!(h.is_none_or(|h| h.prim == 6), "{h:?}");
        }
        // Only degenerate triangles: an empty tree that still reports its length.
        let bad = Bvh::build(&tris[..6]);
        bad.validate().unwrap();
        assert_eq!(bad.len(), 6);
        assert!(!bad.is_empty());
        assert_eq!(bad.closest_hit(&ray, 0.0, f64::INFINITY, |_| false), None);
        // Invalid rays.
        for r in [
            Ray::new(Vec3::new(0.2, 0.2, 1.0), Vec3::ZERO),
            Ray::new(Vec3::new(f64::NAN, 0.2, 1.0), down),
            Ray::new(Vec3::new(0.2, 0.2, 1.0), Vec3::new(0.0, f64::NAN, -1.0)),
            Ray::new(Vec3::new(0.2, 0.2, f64::INFINITY), down),
        ] {
            assert_eq!(bvh.closest_hit(&r, 0.0, f64::INFINITY, |_| false), None);
            assert!(!bvh.occluded(&r, 0.0, f64::INFINITY, |_| false));
        }
        // Tiny and huge directions still work (t scales inversely).
        for s in [1e-200, 1e200] {
            let r = Ray::new(Vec3::new(0.2, 0.2, 1.0), down * s);
            let h = bvh.closest_hit(&r, 0.0, f64::INFINITY, |_| false);
            let h = h.unwrap_or_else(|| panic!("scale {s}: no hit"));
            assert!((h.t * s - 1.0).abs() < 1e-12, "scale {s}: {h:?}");
        }
    }

    #[test]
    fn slab_test_handles_zero_direction_components_exactly() {
        let b = Aabb {
            min: Vec3::new(0.0, 0.0, 0.0),
            max: Vec3::new(1.0, 1.0, 1.0),
        };
        let enters = |o: Vec3, d: Vec3| {
            PreparedRay::new(&Ray::new(o, d))
                .unwrap()
                .hit_box(&b, 0.0, f64::INFINITY)
        };
        // Origin exactly on a slab plane with a zero (or negative zero) component there:
        // `(plane - o) * inf` is NaN and must leave that slab unbounded.
        for d in [Vec3::X, Vec3::new(1.0, -0.0, -0.0)] {
            for y in [0.0, 1.0] {
                for z in [0.0, 1.0] {
                    let t = enters(Vec3::new(-2.0, y, z), d);
                    assert_eq!(t, Some(2.0), "y {y} z {z} d {d}");
                }
            }
        }
        // Outside the slab with a zero component: never enters, whatever the sign of 0.
        for d in [Vec3::X, Vec3::new(1.0, -0.0, 0.0)] {
            assert_eq!(enters(Vec3::new(-2.0, -1e-300, 0.5), d), None);
            assert_eq!(enters(Vec3::new(-2.0, 1.0 + 1e-15, 0.5), d), None);
        }
        // Exits are respected: behind the origin, or beyond t_max.
        assert_eq!(enters(Vec3::new(2.0, 0.5, 0.5), Vec3::X), None);
        let r = PreparedRay::new(&Ray::new(Vec3::new(-2.0, 0.5, 0.5), Vec3::X)).unwrap();
        assert_eq!(r.hit_box(&b, 0.0, 1.5), None);
        assert_eq!(r.hit_box(&b, 2.5, 10.0), Some(2.5));
        assert_eq!(r.hit_box(&b, 3.5, 10.0), None);
    }

    #[test]
    fn zero_direction_components_in_queries() {
        let t = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 1.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let bvh = Bvh::build(&[t]);
        // The triangle lies in the plane z = x. Straight up through edge a-c (x = 0).
        let r = Ray::new(Vec3::new(0.0, 0.5, -1.0), Vec3::new(0.0, 0.0, 1.0));
        let h = bvh.closest_hit(&r, 0.0, f64::INFINITY, |_| false).unwrap();
        assert!((h.t - 1.0).abs() < 1e-12 && h.u.abs() < 1e-12, "{h:?}");
        // Along x at y = 1 (the box's max-y plane), through vertex c.
        let r = Ray::new(Vec3::new(-1.0, 1.0, 0.0), Vec3::X);
        let h = bvh.closest_hit(&r, 0.0, f64::INFINITY, |_| false).unwrap();
        assert!((h.t - 1.0).abs() < 1e-12 && h.v > 1.0 - 1e-9, "{h:?}");
        // Negative zero components behave like positive ones.
        let r = Ray::new(Vec3::new(0.2, 0.2, 5.0), Vec3::new(-0.0, -0.0, -1.0));
        let h = bvh.closest_hit(&r, 0.0, f64::INFINITY, |_| false).unwrap();
        assert!((h.t - 4.8).abs() < 1e-12, "{h:?}");
    }

    #[test]
    fn edge_tolerance_hits_agree_with_brute_force() {
        // Rays passing a hair outside an edge that lies on the tree's bounds: the edge
        // tolerance of the triangle test may accept them, and the (padded) node boxes must
        // then not cull them, or the BVH would disagree with its own primitive test.
        let tris = [unit_tri(), unit_tri().map(|p| p + Vec3::new(3.0, 0.0, 0.0))];
        let bvh = Bvh::build(&tris);
        let down = Vec3::new(0.0, 0.0, -1.0);
        let mut accepted_outside = 0;
        for k in 0..200 {
            let off = (k as f64 - 100.0) * 2e-12;
            for origin in [
                Vec3::new(0.5, off, 1.0),             // edge a-b, on min y
                Vec3::new(off, 0.5, 1.0),             // edge a-c, on min x
                Vec3::new(3.5 + off, 0.5 - off, 1.0), // hypotenuse of the second
            ] {
                let ray = Ray::new(origin, down);
                let expect = brute(&tris, &ray, 0.0, f64::INFINITY, |_| false).map(|e| e.0);
                let got = bvh.closest_hit(&ray, 0.0, f64::INFINITY, |_| false);
                assert_eq!(expect, got.map(|h| h.prim), "origin {origin}");
                assert_eq!(expect.is_some(), bvh.occluded(&ray, 0.0, 2.0, |_| false));
                if off < 0.0 && expect.is_some() {
                    accepted_outside += 1;
                    // Reported barycentrics are clamped into the triangle.
                    let h = got.unwrap();
                    assert!(h.u >= 0.0 && h.v >= 0.0 && h.u + h.v <= 1.0, "{h:?}");
                }
            }
        }
        assert!(accepted_outside > 0, "the tolerance was never exercised");
    }

    /// Random triangles: centres in the unit cube, sizes up to 0.15, some slivers and
    /// duplicates and a few degenerate ones.
    fn soup(rng: &mut Rng, n: usize) -> Vec<[Vec3; 3]> {
        let mut tris = Vec::with_capacity(n);
        for i in 0..n {
            let c = rng.in_box(Vec3::ZERO, Vec3::ONE);
            let s = rng.range(0.005, 0.15);
            let mut t = [c + rng.dir() * s, c + rng.dir() * s, c + rng.dir() * s];
            match i % 97 {
                0 => t[2] = t[1],                       // degenerate
                1 => t[2] = t[0] + (t[1] - t[0]) * 0.5, // collinear
                2 if i > 0 => t = tris[i - 1],          // duplicate
                3 => t[1] = t[0] + Vec3::X * 0.2,       // shares an axis direction
                _ => {}
            }
            tris.push(t);
        }
        tris
    }

    #[test]
    fn random_soup_matches_brute_force() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let tris = soup(&mut rng, 2000);
        let bvh = Bvh::build(&tris);
        bvh.validate().unwrap();
        let (depth, leaf, _) = shape(&bvh);
        assert!(depth < 40 && leaf <= MAX_LEAF, "depth {depth}, leaf {leaf}");

        let axes = [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z];
        let (mut hits, mut ties) = (0, 0);
        let (mut n_stats, mut prim_tests) = (0u64, 0u64);
        for k in 0..2000 {
            let origin = rng.in_box(Vec3::splat(-0.2), Vec3::splat(1.2));
            // Every 8th ray is axis-aligned (zero direction components); others are not
            // normalised.
            let direction = if k % 8 == 0 {
                axes[k / 8 % 6]
            } else {
                rng.dir() * rng.range(0.1, 10.0)
            };
            let ray = Ray::new(origin, direction);
            let t_max = if k % 3 == 0 {
                rng.range(0.0, 1.5) / direction.length()
            } else {
                f64::INFINITY
            };
            let t_min = if k % 5 == 0 { 1e-3 } else { 0.0 };
            let skip = |p: u32| k % 4 == 0 && p.is_multiple_of(7);

            let expect = brute(&tris, &ray, t_min, t_max, skip);
            let got = bvh.closest_hit(&ray, t_min, t_max, skip);
            match (expect, got) {
                (None, None) => {}
                (Some((p, t)), Some(h)) => {
                    hits += 1;
                    assert!(h.t > t_min && h.t < t_max);
                    assert!(!skip(h.prim));
                    if p != h.prim {
                        ties += 1;
                        assert!((t - h.t).abs() <= 1e-9, "ray {k}: {p}@{t} vs {h:?}");
                    } else {
                        assert_eq!(t, h.t, "ray {k}");
                    }
                }
                (e, g) => panic!("ray {k}: brute force {e:?}, bvh {g:?}"),
            }
            assert_eq!(
                bvh.occluded(&ray, t_min, t_max, skip),
                expect.is_some(),
                "ray {k}"
            );
            if k % 4 != 0 {
                let (h, stats) = bvh.closest_hit_stats(&ray, t_min, t_max);
                assert_eq!(h, got, "ray {k}");
                assert_eq!(stats.nodes_visited >= 1, t_min < t_max, "ray {k}");
                if t_max == f64::INFINITY {
                    n_stats += 1;
                    prim_tests += u64::from(stats.primitive_tests);
                }
            }
        }
        // The test must actually exercise hits (and ties from the duplicates are rare).
        let mean_prims = prim_tests as f64 / n_stats as f64;
        println!(
            "random soup: {hits} of 2000 rays hit, {ties} ties; \
             {mean_prims:.1} primitive tests per unbounded closest-hit ray"
        );
        assert!(hits > 600, "only {hits} hits");
        // Brute force costs ~1950 tests per ray. Visiting the nearer child first and culling
        // by the best hit so far measured 3.9 here; visiting the farther child first
        // measured 7.9, so the bound catches a broken traversal order.
        assert!(mean_prims < 6.0, "{mean_prims} primitive tests per ray");
        assert!(ties < 50, "{ties} ties");
    }

    #[test]
    fn build_is_deterministic() {
        let tris = soup(&mut Rng(42), 1500);
        let a = Bvh::build(&tris);
        let b = Bvh::build(&tris);
        assert_eq!(a.nodes, b.nodes);
        assert_eq!(a.tris, b.tris);
        assert_eq!(a.bounds, b.bounds);
    }

    #[test]
    fn coincident_centroids_fall_back_to_median_split() {
        // 100 triangles with the same box centre: SAH cannot separate them.
        let mut tris = Vec::new();
        for i in 0..100 {
            let s = 1.0 + i as f64 * 0.01;
            tris.push([
                Vec3::new(-s, -s, 0.0),
                Vec3::new(s, -s, 0.0),
                Vec3::new(-s, s, 0.0),
            ]);
        }
        let bvh = Bvh::build(&tris);
        bvh.validate().unwrap();
        let (depth, leaf, leaves) = shape(&bvh);
        assert!(leaf <= MAX_LEAF, "leaf of {leaf}");
        assert!(depth <= 6 && leaves >= 25, "depth {depth}, {leaves} leaves");
        let ray = Ray::new(Vec3::new(-0.5, -0.5, 1.0), -Vec3::Z);
        let h = bvh
            .closest_hit(&ray, 0.0, f64::INFINITY, |_| false)
            .unwrap();
        assert!((h.t - 1.0).abs() < 1e-12, "{h:?}");
        assert!(bvh.occluded(&ray, 0.0, 2.0, |_| false));
    }

    #[test]
    fn skewed_input_respects_depth_limit() {
        // Geometrically spaced triangles make binned SAH peel one off per level; the
        // depth limit turns the rest into one big leaf, and queries stay exact.
        let mut tris = Vec::new();
        for k in 0..400 {
            let s = 1.5f64.powi(k);
            tris.push([
                Vec3::new(s, 0.0, 0.0),
                Vec3::new(s, 0.1 * s, 0.0),
                Vec3::new(s, 0.0, 0.1 * s),
            ]);
        }
        let bvh = Bvh::build(&tris);
        bvh.validate().unwrap();
        let (depth, leaf, _) = shape(&bvh);
        // The limit is reached, and the rest of the input ends up in one large leaf.
        assert_eq!(depth, MAX_DEPTH);
        assert!(leaf > MAX_LEAF, "largest leaf {leaf}");
        for k in 0..400 {
            let s = 1.5f64.powi(k);
            let ray = Ray::new(Vec3::new(0.0, 0.02 * s, 0.02 * s), Vec3::X);
            let expect = brute(&tris, &ray, 0.0, f64::INFINITY, |_| false);
            let got = bvh.closest_hit(&ray, 0.0, f64::INFINITY, |_| false);
            assert_eq!(expect.map(|e| e.0), got.map(|h| h.prim), "ray {k}");
            assert!(got.is_some());
        }
    }

    /// A closed box room: 6 walls, each 16 × 16 quads of 2 triangles from one shared vertex
    /// grid, wound to face inwards, lying exactly on the scene bounds.
    fn box_room(min: Vec3, size: Vec3) -> Vec<[Vec3; 3]> {
        const N: usize = 16;
        let vertex = |g: [usize; 3]| {
            min + size * Vec3::new(g[0] as f64, g[1] as f64, g[2] as f64) / N as f64
        };
        let centre = min + size * 0.5;
        let mut tris = Vec::new();
        for axis in 0..3 {
            let (a1, a2) = ((axis + 1) % 3, (axis + 2) % 3);
            for side in [0, N] {
                for i in 0..N {
                    for j in 0..N {
                        let corner = |di: usize, dj: usize| {
                            let mut g = [0; 3];
                            g[axis] = side;
                            g[a1] = i + di;
                            g[a2] = j + dj;
                            vertex(g)
                        };
                        let (p00, p10, p11, p01) =
                            (corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1));
                        for mut t in [[p00, p10, p11], [p00, p11, p01]] {
                            let n = (t[1] - t[0]).cross(t[2] - t[0]);
                            if n.dot(centre - t[0]) < 0.0 {
                                t.swap(1, 2);
                            }
                            tris.push(t);
                        }
                    }
                }
            }
        }
        tris
    }

    #[test]
    fn closed_box_is_watertight_and_cheap() {
        let min = Vec3::new(-1.3, 0.0, -2.7);
        let size = Vec3::new(4.3, 2.7, 5.1);
        let max = min + size;
        let tris = box_room(min, size);
        assert_eq!(tris.len(), 3072);
        let bvh = Bvh::build(&tris);
        bvh.validate().unwrap();
        let (depth, leaf, leaves) = shape(&bvh);
        assert!(leaf <= MAX_LEAF, "leaf of {leaf}");
        // A balanced tree over 3072 triangles in leaves of 2..4 has depth ~10..11.
        assert!(depth <= 16, "depth {depth} ({leaves} leaves)");
        assert!(bvh.bounds().min.abs_diff_eq(min, 1e-12));

        let mut rng = Rng(0x1234_5678_9abc_def1);
        let inner_lo = min + size * 0.01;
        let inner_hi = max - size * 0.01;
        let on_wall = |p: Vec3| {
            let d = (p - min).abs().min((max - p).abs()).min_element();
            d < 1e-9
        };

        let check = |ray: Ray, what: &str| -> TraversalStats {
            let (hit, stats) = bvh.closest_hit_stats(&ray, 0.0, f64::INFINITY);
            let h = hit.unwrap_or_else(|| panic!("{what}: ray {ray:?} escaped the box"));
            assert!(h.front, "{what}: hit the back of a wall: {h:?}");
            assert!(h.t > 0.0);
            let p = ray.at(h.t);
            assert!(on_wall(p), "{what}: hit point {p} is not on a wall");
            let tri = tris[h.prim as usize];
            let q = (1.0 - h.u - h.v) * tri[0] + h.u * tri[1] + h.v * tri[2];
            assert!(
                (p - q).length() < 1e-9,
                "{what}: barycentrics give {q}, not {p}"
            );
            assert!(bvh.occluded(&ray, 0.0, f64::INFINITY, |_| false), "{what}");
            assert!(!bvh.occluded(&ray, 0.0, h.t * 0.999, |_| false), "{what}");
            stats
        };

        // Random interior points, random directions: the statistics.
        let n_random = 4000;
        let (mut nodes, mut prims, mut worst) = (0u64, 0u64, 0u32);
        for k in 0..n_random {
            let ray = Ray::new(rng.in_box(inner_lo, inner_hi), rng.dir());
            let s = check(ray, "random");
            nodes += u64::from(s.nodes_visited);
            prims += u64::from(s.primitive_tests);
            worst = worst.max(s.primitive_tests);
            if k < 500 {
                let expect = brute(&tris, &ray, 0.0, f64::INFINITY, |_| false).unwrap();
                let got = bvh
                    .closest_hit(&ray, 0.0, f64::INFINITY, |_| false)
                    .unwrap();
                assert!((expect.1 - got.t).abs() < 1e-9, "ray {k}");
            }
        }
        let mean_nodes = nodes as f64 / n_random as f64;
        let mean_prims = prims as f64 / n_random as f64;
        println!(
            "closed box, {} triangles, depth {depth}, {leaves} leaves: \
             {mean_prims:.2} primitive tests/ray (max {worst}), {mean_nodes:.2} nodes/ray",
            tris.len()
        );
        // Each ray crosses the room's surface at exactly one point, and every leaf box is a
        // (padded) flat patch of wall, so a good tree makes the ray enter only the leaf
        // around that point: at most MAX_LEAF = 4 triangle tests, and more only for the
        // measure-zero rays that pass within the padding of a leaf border. The mean must
        // therefore stay below 5. A tree degraded by the walls lying on the scene bounds
        // (large overlapping subtrees, as Morton builders produce) costs far more.
        assert!(mean_prims < 5.0, "{mean_prims} primitive tests per ray");
        // Two child boxes per level along one root-to-leaf path of depth ≤ 16, plus a few
        // siblings whose boxes the ray also enters.
        assert!(mean_nodes < 45.0, "{mean_nodes} nodes per ray");

        // Rays aimed exactly at every grid vertex and edge midpoint on the surface
        // (including the room's edges and corners): where rounding gaps would show.
        let vertex = |g: [f64; 3]| min + size * Vec3::new(g[0], g[1], g[2]) / 16.0;
        let (mut aimed, mut aimed_prims) = (0u64, 0u64);
        for i in 0..=32 {
            for j in 0..=32 {
                for k in 0..=32 {
                    let g = [i, j, k];
                    let on_surface = g.iter().any(|&c| c == 0 || c == 32);
                    let halves = g.iter().filter(|&&c| c % 2 == 1).count();
                    if !on_surface || halves > 1 {
                        continue;
                    }
                    let target = vertex(g.map(|c| c as f64 / 2.0));
                    let origin = rng.in_box(inner_lo, inner_hi);
                    let s = check(Ray::new(origin, target - origin), "aimed");
                    aimed_prims += u64::from(s.primitive_tests);
                    aimed += 1;
                }
            }
        }
        assert!(aimed > 4000, "{aimed}");
        println!(
            "closed box, {aimed} rays aimed at grid vertices and edge midpoints: \
             {:.2} primitive tests/ray",
            aimed_prims as f64 / aimed as f64
        );

        // Axis-aligned rays (zero direction components) from points on interior grid planes.
        for k in 0..600 {
            let g = [1 + k % 15, 1 + (k / 15) % 15, 1 + (k / 225) % 15].map(|c| c as f64);
            let origin = vertex(g.map(|c| c * 2.0).map(|c| c / 2.0));
            let d = [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z][k % 6];
            check(Ray::new(origin, d), "axis");
        }
    }

    #[test]
    fn box_overlap_ignores_touching_and_skipped_triangles() {
        let tri = [Vec3::ZERO, Vec3::X, Vec3::Y]; // in the plane z = 0
        let bvh = Bvh::build(&[tri]);
        let b = |lo: [f64; 3], hi: [f64; 3]| Aabb {
            min: Vec3::from_array(lo),
            max: Vec3::from_array(hi),
        };
        // A box above the triangle that only touches its plane: nothing inside.
        assert!(!bvh.any_overlapping(b([0.0, 0.0, 0.0], [1.0, 1.0, 1.0]), |_| false));
        // A box through it: something inside, unless skipped.
        assert!(bvh.any_overlapping(b([0.1, 0.1, -0.5], [0.2, 0.2, 0.5]), |_| false));
        assert!(!bvh.any_overlapping(b([0.1, 0.1, -0.5], [0.2, 0.2, 0.5]), |_| true));
        // Far away, and an empty BVH.
        assert!(!bvh.any_overlapping(b([5.0, 5.0, -1.0], [6.0, 6.0, 1.0]), |_| false));
        assert!(!Bvh::build(&[]).any_overlapping(b([0.0; 3], [1.0; 3]), |_| false));
    }
}
