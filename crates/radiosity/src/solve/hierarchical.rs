//! Hierarchical radiosity (Hanrahan, Salzman & Aupperle 1991) with BF refinement and
//! clustering (Smits, Arvo & Greenberg 1994; Sillion 1995).
//!
//! **Elements.** Every input face is the root of a quadtree of elements (a quad splits into
//! four at its edge midpoints, a triangle into four at its edge midpoints), down to a
//! smallest edge length.
//!
//! **Clusters.** Above the faces sits a binary tree of clusters, built by median splits of
//! the face centroids along the longest axis, with up to [`CLUSTER_LEAF`] faces per leaf
//! cluster (scenes of up to [`FLAT_FACES`] faces get one flat root instead, whose
//! children are the faces). A cluster exchanges energy as a whole: its members' areas
//! projected on the six axis directions, `P±x = Σ A max(0, ±n_x)` and so on (m²), give
//! its projected area toward a direction ω, `P(ω) = Σ_k |ω_k| P_{sign ω_k, k}`; what it
//! receives along a link is shared among its members in proportion to that (pushed down
//! as an irradiance per axis bin), and what it sends is the members' radiosity weighted
//! the same way. Scenes of many small triangles therefore start from one self-link of
//! the root cluster, not n² links between input polygons. That share is blind to what
//! each member sees, so after every refinement pass each face's projected areas are
//! scaled down where its clusters would credit it with more of its hemisphere than its
//! own links leave (`Hierarchical::bound_cluster_credit`). In the same way an element's
//! children share what they inherit from it (its links' and its ancestors' irradiance)
//! by the room their own links leave, instead of equally
//! (`Hierarchical::bound_inherited`).
//!
//! **Links.** Energy moves along links between nodes (elements or clusters) at whatever
//! level suffices. A link between p and q is refined — the larger of the two is split
//! (a cluster into its children, an element into four) and its children linked to the
//! other — while its estimated error, the radiosity it gives its receiver `ρ_p B_q F_pq`
//! (or the other way; BF refinement) times the square of how much the kernel can vary
//! over the pair, `min(1, (R_p + R_q) / d)²` (1 where visibility is partial; the square
//! root for links with a cluster, whose spreading over members is cruder), exceeds the
//! threshold ε (W/m²). Links with a cluster on either side are made only between nodes
//! whose bounding spheres are apart. Each link stores
//! `S_pq = A_p F_pq = A_q F_qp` (m²), so both directions share one number and energy is
//! conserved exactly. Between two elements S is the unoccluded factor from the same
//! error-controlled contour/area quadrature as [`crate::viewfactor`], multiplied by the
//! visible fraction sampled by rays through the BVH (a fraction, not a yes/no); with a
//! cluster on either side it is a Monte Carlo estimate over member point pairs, which
//! counts orientation and occlusion together.
//!
//! **No selection by noise.** A refinement pass re-tests a link with a cluster by the
//! same deterministic rule that made it (the bound of [`Hierarchical::estimate`] and the
//! size-to-distance variation), never by the link's own Monte Carlo factor or visible
//! fraction: were a link refined when its estimate happened to come out high and kept
//! when it came out low, the links that stay would be biased low as a set. On
//! `builtin:interior:1` that selection cost 0.6 % of all form-factor mass (area-weighted
//! row sum 0.9431 with 16 rays per cluster link against 0.9495 with 64) and up to 3–4 %
//! of single objects' power; re-tested by the rule, 16 rays agree with 64.
//!
//! **Solve.** A solve alternates **gather** sweeps (every link carries radiosity both ways;
//! then **push–pull**: irradiance pushed down to the leaves, `B = E + ρ H` there,
//! radiosity pulled up as area averages) with **refinement** passes that re-test every
//! link with the current radiosity, until a pass refines nothing and the sweep residual is
//! below the tolerance. [`Hierarchical::step`] does one sweep or one pass. The factors of
//! new links are computed in parallel (behind the `parallel` feature), in a fixed order,
//! so the result does not depend on the thread count.
//!
//! Row sums (`Σ_j F_ij` of a leaf over its own and its ancestors' links) come from the
//! same `S` (a gather of unit radiosity), so the energy balance measures convergence and
//! nothing else.

use crate::accel::{Bvh, Ray};
use crate::distribute::{Communicator, Single};
use crate::error::{Error, ErrorKind, Result};
use crate::geometry::FaceId;
use crate::math::{mix64, Rgb, SplitMix64, Vec3, PI};
use crate::scene::Scene;
use crate::solve::Progress;
use crate::viewfactor::pair::{self, Poly, Visibility};
use crate::viewfactor::VisibilityOptions;

/// Settings of the hierarchical solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HierarchicalConfig {
    /// Refinement threshold ε, W/m²: a link is refined while its estimated error — the
    /// radiosity it gives its receiver, `ρ_p B_q F_pq` (largest channel), times the square
    /// of how much the kernel can vary over the pair, `min(1, (R_p + R_q) / d)²` (1 where
    /// visibility is partial; for a link with a cluster, the variation's square root) —
    /// exceeds it. Typical: [`DEFAULT_THRESHOLD`] × the scene's mean emitted exitance
    /// (emitted power over total area); smaller is finer.
    pub threshold: f64,
    /// Smallest element edge, m: elements are not split below it.
    pub min_size: f64,
    /// Relative accuracy of each element-to-element link's unoccluded factor (1e-3: far
    /// below what the refinement threshold lets a link get wrong).
    pub tolerance: f64,
    /// Visibility rays per element-to-element link: a batch is `strata²` rays; see
    /// [`VisibilityOptions`]. Default: batches of 9 until the standard error is 0.015, at
    /// most 144 (with batches of 4 to 0.02, at most 64, a closed furnished room let 0.31 %
    /// of its power escape, the ratio estimator's bias; 0.13 % now).
    pub visibility: VisibilityOptions,
    /// Visibility rays per link with a cluster on either side (16).
    pub cluster_rays: usize,
    /// Seed of the visibility rays.
    pub seed: u64,
}

impl HierarchicalConfig {
    /// Defaults for a scene: ε = [`DEFAULT_THRESHOLD`] × the mean emitted exitance (the
    /// emitted power's largest channel, the luminaires' flux as white watts included,
    /// over the total area, W/m²), so that it scales with the light and not with the size
    /// of the scene.
    pub fn for_scene(scene: &Scene, min_size: f64) -> HierarchicalConfig {
        let area: f64 = scene.geometry().faces.iter().map(|f| f.area).sum();
        // The luminaires' flux in W of white light counts as emitted power too.
        let power = scene.emitted_power().max_channel()
            + scene.luminaire_flux_lm() / scene.luminaire_lm_per_w();
        let mean = power / area.max(f64::MIN_POSITIVE);
        HierarchicalConfig {
            threshold: DEFAULT_THRESHOLD * mean,
            min_size,
            tolerance: 1e-3,
            visibility: VisibilityOptions {
                strata: 3,
                min_batches: 2,
                max_samples: 144,
                target_error: 0.015,
            },
            cluster_rays: 16,
            seed: 1,
        }
    }
}

/// Default refinement threshold as a fraction of the scene's mean emitted exitance.
pub const DEFAULT_THRESHOLD: f64 = 1e-3;

/// A leaf's row sum may exceed 1 by this before the links that credit it are split
/// ([`Hierarchical::refine_all`], in scenes of at most [`FORCED_FACES`] faces): the
/// self-check's own limit ([`crate::selfcheck::ROW_SUM_LIMIT`]). Measured before
/// [`Hierarchical::bound_inherited`], which leaves fewer leaves to split: at 1e-3 it
/// chased the noise of the sampled visible fractions (their target error is 1.5 %): on
/// `validation/scenes/two_rooms --solver hierarchical` 28.9 M links and 141 s against
/// 12.1 M and 71 s at 1e-2, the largest row sum 1.049 against 1.042 and the image 4.47
/// against 4.42 %; the closed furnished room of `tests/contacts.rs` then lets 1.9e-3
/// escape instead of 1.3e-3 (5e-2: 2.0 M links, 18.5 s, but 3.7e-3 there and row sums
/// up to 1.028 on the adversarial scenes; no splitting at all: 5.8 %, row sums 1.44).
pub const ROW_SUM_SLACK: f64 = 1e-2;
/// How far a face's cluster credit may exceed its room before
/// [`Hierarchical::bound_cluster_credit`] scales its share.
const CREDIT_SLACK: f64 = 1e-3;
/// Excess (area-weighted, relative to what is passed down) below which
/// [`Hierarchical::bound_inherited`] leaves an element's children their equal shares.
const INHERIT_SLACK: f64 = 1e-6;
/// Rounds of [`Hierarchical::bound_cluster_credit`] after each refinement pass.
const BOUND_ROUNDS: usize = 4;
/// Scenes of more faces than this are not refined for row sums.
pub const FORCED_FACES: usize = 20_000;

/// Most faces in a leaf cluster.
pub const CLUSTER_LEAF: usize = 4;

/// Scenes with at most this many faces get no cluster tree (one flat root).
pub const FLAT_FACES: usize = 256;

const NONE: u32 = u32::MAX;

/// One node: an element of a face's quadtree, or a cluster of faces.
#[derive(Clone, Debug)]
struct Node {
    /// The element's polygon; `None` for a cluster.
    poly: Option<Poly>,
    /// The element's face; NONE for a cluster.
    face: u32,
    /// Children: `kids[first .. first + count]` (none yet for an unsplit element).
    first: u32,
    count: u32,
    /// Index into the cluster arrays; NONE for an element.
    cluster: u32,
    /// Longest edge of an element, diagonal of a cluster's box, m.
    size: f64,
    centroid: Vec3,
    /// Radius of a bounding sphere about the centroid, m.
    radius: f64,
    /// Area, m² (a cluster: its members').
    area: f64,
    /// Area projected on ±x, ±y, ±z: `Σ A max(0, ±n_k)`, m², bins 2k (+) and 2k + 1 (−).
    proj: [f64; 6],
    /// Largest reflectance of the members (any channel).
    rho_max: f64,
}

impl Node {
    fn is_cluster(&self) -> bool {
        self.poly.is_none()
    }
    /// An element not (yet) split.
    fn is_leaf(&self) -> bool {
        !self.is_cluster() && self.count == 0
    }
}

/// A link: `s = A_a F_ab = A_b F_ba` (m²) with the visible fraction `v` in it.
#[derive(Clone, Copy, Debug)]
struct Link {
    a: u32,
    b: u32,
    s: f64,
    v: f32,
    /// Made with the cheap factor (see [`CHEAP`]).
    cheap: bool,
}

/// A link to be made: its nodes and whether it may use the cheap factor.
type Pending = (u32, u32, bool);

/// A link whose estimated error is below this fraction of the threshold gets a cheap
/// factor between elements (a 2 × 2-point product rule instead of the error-controlled
/// integral); a refinement pass that finds it above recomputes it exactly.
const CHEAP: f64 = 0.05;

/// The cheap factor is used only for element pairs with `(R_p + R_q) / d` below this,
/// where the 2 × 2-point rule is within about 1e-4 (nearer pairs get the integral).
const CHEAP_RATIO: f64 = 0.1;

/// Per-cluster data.
#[derive(Clone, Debug)]
struct ClusterData {
    /// Members: `members[lo..hi]` (face ids), with area prefix sums in `member_cdf`.
    lo: u32,
    hi: u32,
    /// The parent cluster's node, NONE for the root.
    parent: u32,
}

/// Bin of direction `d` on axis k: 2k for d_k ≥ 0, 2k + 1 below.
#[inline]
fn bin(d: Vec3, k: usize) -> usize {
    2 * k + (d[k] < 0.0) as usize
}

/// Projected area toward `d` from the six axis bins, m².
#[inline]
fn proj_toward(proj: &[f64; 6], d: Vec3) -> f64 {
    (0..3).map(|k| d[k].abs() * proj[bin(d, k)]).sum()
}

type Bins = [Rgb; 6];
const NO_BINS: Bins = [Rgb::ZERO; 6];

/// Hierarchical radiosity on a scene.
pub struct Hierarchical<'a> {
    config: HierarchicalConfig,
    bvh: &'a Bvh,
    tri_face: &'a [u32],
    /// The scene, when it has luminaires (their direct light is integrated over every
    /// element made).
    lit_by: Option<&'a Scene>,
    /// The luminaires' direct irradiance averaged over each element node, W/m² (zero for
    /// clusters and without luminaires).
    direct: Vec<Rgb>,
    /// Emitted power of the faces themselves, W.
    surface_emitted: Rgb,
    nodes: Vec<Node>,
    kids: Vec<u32>,
    clusters: Vec<ClusterData>,
    members: Vec<u32>,
    member_cdf: Vec<f64>,
    root: u32,
    /// Reflectance and emitted exitance (W/m²) per face of the scene.
    face_rho: Vec<Rgb>,
    face_e: Vec<Rgb>,
    /// Faces with elements (hidden faces have none): nodes `0..n_faces` are their roots.
    n_faces: usize,
    /// Per face of the scene: its root node, or `NONE` for a hidden face.
    node_of_face: Vec<u32>,
    links: Vec<Link>,
    /// Radiosity per node (leaves: E + ρ H; above: area average), W/m².
    b: Vec<Rgb>,
    /// Irradiance gathered by an element's own links, W/m².
    h: Vec<Rgb>,
    /// Irradiance of leaves including their ancestors', W/m².
    h_total: Vec<Rgb>,
    /// Per cluster: `Σ B A_bin` over members, W per bin.
    m: Vec<Bins>,
    /// Per cluster: irradiance per projected m² in each bin gathered by its own links.
    g: Vec<Bins>,
    emitted: Rgb,
    iteration: usize,
    residual: f64,
    /// A refinement pass is due after the sweeps converge.
    refine_pending: bool,
    /// The last refinement pass changed nothing.
    settled: bool,
    /// Sweep tolerance (fraction of emitted power).
    tolerance: f64,
    /// Refinement passes done.
    pub passes: usize,
    /// Time spent on link factors and their exchange (see [`Hierarchical::link_time`]).
    link_time: std::time::Duration,
    /// Link factors computed by this rank.
    links_computed: usize,
    /// Per face root: its projected areas on the six axis bins before
    /// [`Hierarchical::bound_cluster_credit`] weighted them, m².
    face_proj: Vec<[f64; 6]>,
    /// Per element node: the factor on what it inherits from its parent (the parent's
    /// irradiance from above and its own links), 1 but where
    /// [`Hierarchical::bound_inherited`] moved credit between siblings; the area-weighted
    /// mean over a node's children is 1.
    inherit: Vec<f64>,
}

/// What a step did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepKind {
    /// A gather sweep with push–pull.
    Sweep,
    /// A refinement pass over every link.
    Refine,
}

impl<'a> Hierarchical<'a> {
    /// Build the face roots, the cluster tree and the initial links (refined against the
    /// emission from the root's self-link down), and push–pull the emission. `bvh` and
    /// `tri_face` are the scene's triangles and the face of each
    /// ([`crate::scene::Scene::triangles`]). `tolerance` is the sweep residual to reach
    /// before each refinement pass (fraction of emitted power).
    pub fn new(
        scene: &'a Scene,
        config: HierarchicalConfig,
        bvh: &'a Bvh,
        tri_face: &'a [u32],
        tolerance: f64,
    ) -> Result<Hierarchical<'a>> {
        Hierarchical::new_on(scene, config, bvh, tri_face, tolerance, &Single)
    }

    /// [`Hierarchical::new`] on the ranks of `comm`, each calling it alike: the initial
    /// links' factors are split over the ranks (see [`Hierarchical::step_on`]).
    pub fn new_on(
        scene: &'a Scene,
        config: HierarchicalConfig,
        bvh: &'a Bvh,
        tri_face: &'a [u32],
        tolerance: f64,
        comm: &dyn Communicator,
    ) -> Result<Hierarchical<'a>> {
        if !(config.threshold > 0.0 && config.threshold.is_finite()) {
            return Err(Error::new(
                ErrorKind::InvalidConfig,
                format!(
                    "hierarchical threshold {} W/m² must be positive",
                    config.threshold
                ),
            ));
        }
        if !(config.min_size > 0.0 && config.min_size.is_finite()) {
            return Err(Error::new(
                ErrorKind::InvalidConfig,
                format!(
                    "smallest element size {} m must be positive",
                    config.min_size
                ),
            ));
        }
        let g = scene.geometry();
        let all = g.faces.len();
        let active: Vec<u32> = (0..all as u32)
            .filter(|&f| !g.faces[f as usize].hidden)
            .collect();
        let mut node_of_face = vec![NONE; all];
        for (i, &f) in active.iter().enumerate() {
            node_of_face[f as usize] = i as u32;
        }
        let n = active.len();
        if n == 0 {
            return Err(Error::new(
                ErrorKind::InvalidConfig,
                "the hierarchical solver needs at least one face",
            ));
        }
        let face_rho: Vec<Rgb> = (0..all)
            .map(|f| scene.face_reflectance(FaceId(f as u32)))
            .collect();
        let face_e: Vec<Rgb> = (0..all)
            .map(|f| scene.face_emission(FaceId(f as u32)))
            .collect();
        let mut nodes = Vec::with_capacity(4 * n);
        let mut emitted = Rgb::ZERO;
        for &f in &active {
            let (p, k) = g.face_points(FaceId(f));
            nodes.push(node(&p[..k], f, face_rho[f as usize].max_channel()));
            emitted += face_e[f as usize] * g.faces[f as usize].area;
        }
        let surface_emitted = emitted;
        let lit_by = (!scene.luminaires().is_empty()).then_some(scene);
        let direct: Vec<Rgb> = nodes
            .iter()
            .map(|nd| direct_on(lit_by, bvh, tri_face, nd))
            .collect();
        for (nd, d) in nodes.iter().zip(&direct) {
            emitted += *d * nd.area;
        }
        let face_proj = nodes.iter().map(|nd| nd.proj).collect();
        let mut hr = Hierarchical {
            config,
            bvh,
            tri_face,
            lit_by,
            surface_emitted,
            b: nodes
                .iter()
                .zip(&direct)
                .map(|(nd, d)| face_e[nd.face as usize] + face_rho[nd.face as usize].mul_rgb(*d))
                .collect(),
            direct,
            h: vec![Rgb::ZERO; n],
            h_total: vec![Rgb::ZERO; n],
            inherit: vec![1.0; n],
            nodes,
            kids: Vec::new(),
            clusters: Vec::new(),
            members: (0..n as u32).collect(),
            member_cdf: Vec::new(),
            root: 0,
            face_rho,
            face_e,
            n_faces: n,
            node_of_face,
            links: Vec::new(),
            m: Vec::new(),
            g: Vec::new(),
            emitted,
            iteration: 0,
            residual: f64::INFINITY,
            refine_pending: false,
            settled: false,
            tolerance,
            passes: 0,
            link_time: std::time::Duration::ZERO,
            links_computed: 0,
            face_proj,
        };
        hr.root = if n == 1 {
            0
        } else if n <= FLAT_FACES {
            let kids: Vec<u32> = (0..n as u32).collect();
            hr.add_cluster(&kids, 0, n as u32)
        } else {
            let mut order: Vec<u32> = (0..n as u32).collect();
            let root = hr.build_clusters(&mut order, 0);
            hr.members = order;
            root
        };
        // Area prefix sums over the members, for sampling points in clusters.
        let mut acc = 0.0;
        hr.member_cdf = hr
            .members
            .iter()
            .map(|&f| {
                acc += hr.nodes[f as usize].area;
                acc
            })
            .collect();
        // Parents of clusters.
        for c in 0..hr.nodes.len() {
            let nd = &hr.nodes[c];
            if nd.is_cluster() {
                for k in nd.first..nd.first + nd.count {
                    let kid = hr.kids[k as usize] as usize;
                    if let Some(ci) = Some(hr.nodes[kid].cluster).filter(|&x| x != NONE) {
                        hr.clusters[ci as usize].parent = c as u32;
                    }
                }
            }
        }
        hr.m = vec![NO_BINS; hr.clusters.len()];
        hr.g = vec![NO_BINS; hr.clusters.len()];
        hr.pull();
        let mut pending = Vec::new();
        hr.refine_self(hr.root, &mut pending);
        hr.links = hr.timed_links(&pending, comm);
        hr.bound_credit();
        hr.push_pull();
        Ok(hr)
    }

    /// A cluster node over `kids` whose members are `members[lo..hi]`.
    fn add_cluster(&mut self, kids: &[u32], lo: u32, hi: u32) -> u32 {
        let mut area = 0.0;
        let mut proj = [0.0; 6];
        let mut rho_max: f64 = 0.0;
        let mut c = Vec3::ZERO;
        for &k in kids {
            let nd = &self.nodes[k as usize];
            area += nd.area;
            for (b, p) in proj.iter_mut().zip(nd.proj) {
                *b += p;
            }
            rho_max = rho_max.max(nd.rho_max);
            c += nd.centroid * nd.area;
        }
        let centroid = if area > 0.0 {
            c / area
        } else {
            self.nodes[kids[0] as usize].centroid
        };
        let radius = kids
            .iter()
            .map(|&k| {
                let nd = &self.nodes[k as usize];
                (nd.centroid - centroid).length() + nd.radius
            })
            .fold(0.0, f64::max);
        let first = self.kids.len() as u32;
        self.kids.extend_from_slice(kids);
        let id = self.nodes.len() as u32;
        self.clusters.push(ClusterData {
            lo,
            hi,
            parent: NONE,
        });
        self.nodes.push(Node {
            poly: None,
            face: NONE,
            first,
            count: kids.len() as u32,
            cluster: self.clusters.len() as u32 - 1,
            size: 2.0 * radius,
            centroid,
            radius,
            area,
            proj,
            rho_max,
        });
        self.b.push(Rgb::ZERO);
        self.direct.push(Rgb::ZERO);
        self.h.push(Rgb::ZERO);
        self.h_total.push(Rgb::ZERO);
        self.inherit.push(1.0);
        id
    }

    /// The cluster tree over `order` (face ids, reordered in place so that every cluster's
    /// members are contiguous), `offset` its position in the full order.
    fn build_clusters(&mut self, order: &mut [u32], offset: u32) -> u32 {
        if order.len() == 1 {
            return order[0];
        }
        let hi = offset + order.len() as u32;
        if order.len() <= CLUSTER_LEAF {
            let kids = order.to_vec();
            return self.add_cluster(&kids, offset, hi);
        }
        let mut lo_c = Vec3::splat(f64::INFINITY);
        let mut hi_c = Vec3::splat(f64::NEG_INFINITY);
        for &f in order.iter() {
            let c = self.nodes[f as usize].centroid;
            lo_c = lo_c.min(c);
            hi_c = hi_c.max(c);
        }
        let ext = hi_c - lo_c;
        let axis = if ext.x >= ext.y && ext.x >= ext.z {
            0
        } else if ext.y >= ext.z {
            1
        } else {
            2
        };
        let mid = order.len() / 2;
        let nodes = &self.nodes;
        order.select_nth_unstable_by(mid, |&a, &b| {
            nodes[a as usize].centroid[axis]
                .total_cmp(&nodes[b as usize].centroid[axis])
                .then(a.cmp(&b))
        });
        let (left, right) = order.split_at_mut(mid);
        let l = self.build_clusters(left, offset);
        let r = self.build_clusters(right, offset + mid as u32);
        self.add_cluster(&[l, r], offset, hi)
    }

    /// Number of nodes: elements at all levels and clusters.
    pub fn nodes(&self) -> usize {
        self.nodes.len()
    }
    /// Number of clusters.
    pub fn clusters(&self) -> usize {
        self.clusters.len()
    }
    /// Number of leaf elements.
    pub fn leaves(&self) -> usize {
        self.nodes.iter().filter(|n| n.is_leaf()).count()
    }
    /// Number of links.
    pub fn links(&self) -> usize {
        self.links.len()
    }
    /// Bytes held by nodes, links and radiosity arrays.
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        self.nodes.capacity() * size_of::<Node>()
            + self.kids.capacity() * 4
            + self.links.capacity() * size_of::<Link>()
            + (self.b.capacity() + self.h.capacity() + self.h_total.capacity()) * size_of::<Rgb>()
            + (self.m.capacity() + self.g.capacity()) * size_of::<Bins>()
            + self.clusters.capacity() * size_of::<ClusterData>()
            + self.members.capacity() * 4
            + self.member_cdf.capacity() * 8
    }
    /// Wall time this rank has spent computing link factors and exchanging them with the
    /// other ranks (nearly all of a solve's time; the rest is refinement decisions,
    /// sweeps and push–pull), and how many factors it computed.
    pub fn link_time(&self) -> (std::time::Duration, usize) {
        (self.link_time, self.links_computed)
    }

    /// True when the last refinement pass changed nothing and the sweeps have converged.
    pub fn converged(&self) -> bool {
        self.settled && self.residual <= self.tolerance
    }

    /// One sweep, or one refinement pass once the sweeps have converged.
    pub fn step(&mut self) -> (StepKind, Progress) {
        self.step_on(&Single)
    }

    /// [`Hierarchical::step`] on the ranks of `comm`, each calling it alike. The tree, the
    /// refinement decisions and the sweeps are replicated (every rank makes the same
    /// ones, from the same data); the factors of the links a refinement pass makes — the
    /// visibility rays and contour integrals that are nearly all of the solver's time —
    /// are dealt out round robin over the ranks and all-gathered, so every rank ends
    /// with the single process's links, bit for bit, at any rank count.
    pub fn step_on(&mut self, comm: &dyn Communicator) -> (StepKind, Progress) {
        if self.refine_pending && self.residual <= self.tolerance {
            self.refine_pending = false;
            let changed = self.refine_all(comm);
            self.passes += 1;
            self.settled = !changed;
            if changed {
                self.residual = f64::INFINITY;
            }
            return (
                StepKind::Refine,
                Progress {
                    iteration: self.iteration,
                    residual: self.residual.min(1.0),
                },
            );
        }
        self.sweep();
        self.iteration += 1;
        if self.residual <= self.tolerance && !self.settled {
            self.refine_pending = true;
        }
        (
            StepKind::Sweep,
            Progress {
                iteration: self.iteration,
                residual: self.residual,
            },
        )
    }

    /// Split an element into four (once).
    fn split(&mut self, i: u32) {
        let nd = &self.nodes[i as usize];
        if nd.count != 0 {
            return;
        }
        let Some(poly) = nd.poly.clone() else {
            return;
        };
        let face = nd.face;
        let rho_max = nd.rho_max;
        let p = poly.points();
        let kids: Vec<Vec<Vec3>> = if p.len() == 3 {
            let (ab, bc, ca) = (
                (p[0] + p[1]) * 0.5,
                (p[1] + p[2]) * 0.5,
                (p[2] + p[0]) * 0.5,
            );
            vec![
                vec![p[0], ab, ca],
                vec![ab, p[1], bc],
                vec![ca, bc, p[2]],
                vec![ab, bc, ca],
            ]
        } else {
            let m01 = (p[0] + p[1]) * 0.5;
            let m12 = (p[1] + p[2]) * 0.5;
            let m23 = (p[2] + p[3]) * 0.5;
            let m30 = (p[3] + p[0]) * 0.5;
            let c = (p[0] + p[1] + p[2] + p[3]) * 0.25;
            vec![
                vec![p[0], m01, c, m30],
                vec![m01, p[1], m12, c],
                vec![c, m12, p[2], m23],
                vec![m30, c, m23, p[3]],
            ]
        };
        let first = self.kids.len() as u32;
        let parent_b = self.b[i as usize];
        for k in kids {
            let id = self.nodes.len() as u32;
            let kid = node(&k, face, rho_max);
            self.direct
                .push(direct_on(self.lit_by, self.bvh, self.tri_face, &kid));
            self.nodes.push(kid);
            self.kids.push(id);
            self.b.push(parent_b);
            self.h.push(Rgb::ZERO);
            self.h_total.push(Rgb::ZERO);
            self.inherit.push(1.0);
        }
        let nd = &mut self.nodes[i as usize];
        nd.first = first;
        nd.count = 4;
    }

    fn splittable(&self, i: u32) -> bool {
        let nd = &self.nodes[i as usize];
        nd.is_cluster() || nd.size > self.config.min_size * 1.000_000_1
    }

    /// An upper bound of a node's projected area toward any direction within the cone of
    /// half-angle asin(`sin_a`) about `d` (unit), m²: an element's area times the largest
    /// cosine in the cone; a cluster's axis-bin estimate toward `d` plus `sin_a` times
    /// its area (members can face any way), at most its area.
    fn proj_bound(&self, i: u32, d: Vec3, sin_a: f64) -> f64 {
        let nd = &self.nodes[i as usize];
        match &nd.poly {
            Some(p) => {
                let c = p.normal.dot(d).clamp(-1.0, 1.0);
                let s = (1.0 - c * c).max(0.0).sqrt();
                let ca = (1.0 - sin_a * sin_a).max(0.0).sqrt();
                // cos(θ − α) = cos θ cos α + sin θ sin α, and 1 once α ≥ θ.
                let best = if c >= ca { 1.0 } else { c * ca + s * sin_a };
                p.area * best.max(0.0)
            }
            None => (proj_toward(&nd.proj, d) + sin_a * nd.area).min(nd.area),
        }
    }

    /// Estimated `S_pq = A_p F_pq` (m²) for the oracle: point-to-disk between elements,
    /// the projected-area formula with a cluster; never more than the smaller area.
    fn estimate(&self, p: u32, q: u32) -> f64 {
        let (a, b) = (&self.nodes[p as usize], &self.nodes[q as usize]);

        let d = b.centroid - a.centroid;
        let d2 = d.length_squared();
        if d2 == 0.0 {
            return a.area.min(b.area);
        }
        let dn = d / d2.sqrt();
        let s = match (&a.poly, &b.poly) {
            (Some(pa), Some(pb)) => {
                let cp = pa.normal.dot(dn).max(0.0);
                let cq = (-pb.normal.dot(dn)).max(0.0);
                // Large neighbours at grazing angles: the centroid cosines can be 0 though
                // the pair exchanges energy; use the size to keep the estimate from
                // vanishing.
                // So can one partly behind the other's plane (its centroid may be behind
                // though part of it is not).
                let (cp, cq) = if d2.sqrt() < 2.0 * (pa.radius + pb.radius)
                    || straddles(pa, pb)
                    || straddles(pb, pa)
                {
                    (cp.max(0.5), cq.max(0.5))
                } else {
                    (cp, cq)
                };
                pa.area * pb.area * cp * cq / (PI * d2 + pb.area)
            }
            _ => {
                // A bound: the nodes' projected areas toward any point of the other's
                // bounding sphere, over the gap between the spheres.
                let dist = d2.sqrt();
                let gap = dist - a.radius - b.radius;
                if gap <= 0.0 {
                    // Overlapping bounds: any orientation is possible.
                    a.area.min(b.area)
                } else {
                    let pa = self.proj_bound(p, dn, (b.radius / dist).min(1.0));
                    let pb = self.proj_bound(q, -dn, (a.radius / dist).min(1.0));
                    pa * pb / (PI * gap * gap)
                }
            }
        };
        s.min(a.area.min(b.area))
    }

    /// How much the kernel can vary over a pair: `min(1, (R_p + R_q) / d)`.
    fn variation(&self, p: u32, q: u32) -> f64 {
        let (a, b) = (&self.nodes[p as usize], &self.nodes[q as usize]);
        if a.is_cluster() || b.is_cluster() {
            // A cluster spreads what it receives over its members by their projected
            // areas alone, blind to where each member is and what shades it: an error
            // that falls off slowly with distance, so clusters are held to the square
            // root of the variation (their links, unlike elements', are refined sooner).
            let d = (b.centroid - a.centroid).length();
            return if d > 0.0 {
                ((a.radius + b.radius) / d).min(1.0).sqrt()
            } else {
                1.0
            };
        }
        let d = (b.centroid - a.centroid).length();
        if d > 0.0 {
            ((a.radius + b.radius) / d).min(1.0)
        } else {
            1.0
        }
    }

    /// The oracle (BF refinement): estimated error of a link carrying `s = A_p F_pq` (m²)
    /// in the radiosity it gives its receiver, `ρ_p B_q F_pq` (W/m², the larger of the two
    /// directions), times the square of the kernel's variation over the pair. Between
    /// elements S is exact for the pair, so a coarse link gets the power right and only
    /// its spread over the receiver wrong; the squared variation gave the same
    /// per-surface accuracy on the Cornell box as the plain one with 20–45 % fewer links.
    /// A radiosity (not power) error holds small objects to the same relative accuracy as
    /// large ones.
    fn link_error(&self, p: u32, q: u32, s: f64, variation: f64) -> f64 {
        let (np, nq) = (&self.nodes[p as usize], &self.nodes[q as usize]);
        let to_p = np.rho_max * self.b[q as usize].max_channel() * s / np.area;
        let to_q = nq.rho_max * self.b[p as usize].max_channel() * s / nq.area;
        to_p.max(to_q) * variation * variation
    }

    /// The self-interaction of a cluster: every pair of its children, and each child
    /// cluster's own.
    fn refine_self(&mut self, c: u32, out: &mut Vec<Pending>) {
        let nd = &self.nodes[c as usize];
        if !nd.is_cluster() {
            return; // a planar element does not see itself
        }
        let kids: Vec<u32> = self.kids[nd.first as usize..(nd.first + nd.count) as usize].to_vec();
        for a in 0..kids.len() {
            for b in a + 1..kids.len() {
                self.refine_pair(kids[a], kids[b], out);
            }
        }
        for &k in &kids {
            self.refine_self(k, out);
        }
    }

    /// Link p and q (pending its factor), or refine: split the larger and recurse.
    fn refine_pair(&mut self, p: u32, q: u32, out: &mut Vec<Pending>) {
        if let (Some(pp), Some(qq)) = (&self.nodes[p as usize].poly, &self.nodes[q as usize].poly) {
            // Facing away or coplanar: nothing to link.
            if !faces(pp, qq) {
                return;
            }
        }
        let (np, nq) = (&self.nodes[p as usize], &self.nodes[q as usize]);
        if np.is_cluster() || nq.is_cluster() {
            // Overlapping bounds: the Monte Carlo factor of a cluster link would have no
            // bound on its variance (points may be arbitrarily close). Always refined,
            // down to elements or to separated nodes.
            let gap = (nq.centroid - np.centroid).length() - np.radius - nq.radius;
            if gap <= 0.0 && self.split_link(p, q, out) {
                return;
            }
        }
        let s = self.estimate(p, q);
        if s <= 0.0 {
            return;
        }
        let err = self.link_error(p, q, s, self.variation(p, q));
        if err > self.config.threshold && self.split_link(p, q, out) {
            return;
        }
        out.push((p, q, err < CHEAP * self.config.threshold));
    }

    /// Split the larger splittable node of a pair and refine its children against the
    /// other; false if neither can be split.
    fn split_link(&mut self, p: u32, q: u32, out: &mut Vec<Pending>) -> bool {
        let (big, small) = if self.nodes[p as usize].radius >= self.nodes[q as usize].radius {
            (p, q)
        } else {
            (q, p)
        };
        let (split, other) = if self.splittable(big) {
            (big, small)
        } else if self.splittable(small) {
            (small, big)
        } else {
            return false;
        };
        self.split(split);
        let nd = &self.nodes[split as usize];
        let (first, count) = (nd.first, nd.count);
        for k in first..first + count {
            let c = self.kids[k as usize];
            self.refine_pair(c, other, out);
        }
        true
    }

    /// [`Hierarchical::make_links`], timed.
    fn timed_links(&mut self, pending: &[Pending], comm: &dyn Communicator) -> Vec<Link> {
        let start = std::time::Instant::now();
        let links = self.make_links(pending, comm);
        self.link_time += start.elapsed();
        self.links_computed += round_robin_share(pending.len(), comm.rank(), comm.size());
        links
    }

    /// The factors of pending links (in parallel, in order); links that carry nothing
    /// are dropped. With more than one rank, rank r computes the links `r, r + size, …`
    /// (round robin: neighbouring links cost alike, so every rank gets an even share of
    /// near and far, element and cluster pairs) and every rank receives all factors in
    /// one all-gather (16 bytes per link).
    fn make_links(&self, pending: &[Pending], comm: &dyn Communicator) -> Vec<Link> {
        let (rank, size) = (comm.rank(), comm.size().max(1));
        let mine: Vec<&Pending> = pending.iter().skip(rank).step_by(size).collect();
        let one = |&&(a, b, cheap): &&Pending| self.link_factor(a, b, cheap);
        #[cfg(feature = "parallel")]
        let factors: Vec<(f64, f64)> = {
            use rayon::prelude::*;
            mine.par_iter().with_min_len(64).map(one).collect()
        };
        #[cfg(not(feature = "parallel"))]
        let factors: Vec<(f64, f64)> = mine.iter().map(one).collect();
        let factors: Vec<(f64, f64)> = if size == 1 {
            factors
        } else {
            let local: Vec<f64> = factors.iter().flat_map(|&(s, v)| [s, v]).collect();
            let counts: Vec<usize> = (0..size)
                .map(|r| 2 * round_robin_share(pending.len(), r, size))
                .collect();
            let mut all = vec![0.0; 2 * pending.len()];
            comm.all_gather_into(&local, &counts, &mut all);
            let offsets: Vec<usize> = counts
                .iter()
                .scan(0, |at, &c| {
                    let o = *at;
                    *at += c;
                    Some(o)
                })
                .collect();
            (0..pending.len())
                .map(|k| {
                    let at = offsets[k % size] + 2 * (k / size);
                    (all[at], all[at + 1])
                })
                .collect()
        };
        pending
            .iter()
            .zip(factors)
            .filter(|(_, (s, _))| *s > 0.0)
            .map(|(&(a, b, cheap), (s, v))| Link {
                a,
                b,
                s,
                v: v as f32,
                cheap,
            })
            .collect()
    }

    /// `A_p F_pq × V` for a link (m²), and V. `cheap`: the link carries far less than the
    /// threshold, so between elements far apart a 2 × 2-point product rule stands in for
    /// the error-controlled integral (unless one is partly behind the other).
    fn link_factor(&self, p: u32, q: u32, cheap: bool) -> (f64, f64) {
        let (np, nq) = (&self.nodes[p as usize], &self.nodes[q as usize]);
        let key = mix64(((p as u64) << 32) | q as u64);
        if let (Some(pp), Some(qq)) = (&np.poly, &nq.poly) {
            let far = pp.radius + qq.radius < CHEAP_RATIO * (qq.centroid - pp.centroid).length();
            let value = if cheap && far && !straddles(pp, qq) && !straddles(qq, pp) {
                pair::area_rule(pp, qq, 2).min(pp.area.min(qq.area))
            } else {
                pair::unoccluded_with(pp, qq, self.config.tolerance, self.config.tolerance)
                    .0
                    .value
            };
            if value <= 0.0 {
                return (0.0, 0.0);
            }
            let vis = Visibility {
                bvh: self.bvh,
                tri_face: self.tri_face,
                polys: &[],
                options: self.config.visibility,
                seed: self.config.seed,
            };
            let (v, _, _) = vis.between(pp, np.face as usize, qq, nq.face as usize, key);
            return (value * v, v);
        }
        self.cluster_factor(p, q, key)
    }

    /// A random point of a node: (point, normal, face), uniform in area.
    fn sample(&self, i: u32, rng: &mut SplitMix64) -> (Vec3, Vec3, u32) {
        let nd = &self.nodes[i as usize];
        let (poly, face) = match &nd.poly {
            Some(p) => (p, nd.face),
            None => {
                let c = &self.clusters[nd.cluster as usize];
                let (lo, hi) = (c.lo as usize, c.hi as usize);
                let base = if lo > 0 { self.member_cdf[lo - 1] } else { 0.0 };
                let t = base + rng.next_f64() * (self.member_cdf[hi - 1] - base);
                let k = lo
                    + self.member_cdf[lo..hi]
                        .partition_point(|&x| x < t)
                        .min(hi - lo - 1);
                let f = self.members[k];
                (self.nodes[f as usize].poly.as_ref().unwrap(), f)
            }
        };
        let (u, v) = (rng.next_f64(), rng.next_f64());
        let x = crate::geometry::polygon::point_at(poly.points(), u, v);
        (x, poly.normal, face)
    }

    /// `S = A_p F_pq` (m²) between two nodes, at least one a cluster, by Monte Carlo:
    /// `A_p A_q` times the mean over `cluster_rays` pairs of member points (uniform in
    /// area) of `cos θ_x cos θ_y V / (π r²)`, which counts each member's orientation and
    /// what blocks it (the cluster's own members included) without bias; and the
    /// kernel-weighted visible fraction V. Such links join nodes with separated bounding
    /// spheres only (see [`Hierarchical::refine_pair`]), so every point pair is at least
    /// the gap apart and the estimate's variance is bounded.
    fn cluster_factor(&self, p: u32, q: u32, key: u64) -> (f64, f64) {
        let (np, nq) = (&self.nodes[p as usize], &self.nodes[q as usize]);
        let mut rng = SplitMix64(mix64(self.config.seed ^ key));
        let n = self.config.cluster_rays.max(1);
        let (mut sw, mut swv, mut sum) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let (x, nx, fx) = self.sample(p, &mut rng);
            let (y, ny, fy) = self.sample(q, &mut rng);
            let r = y - x;
            let r2 = r.length_squared();
            let (cx, cy) = (nx.dot(r), -ny.dot(r));
            if !(cx > 0.0 && cy > 0.0 && r2 > 0.0) {
                continue;
            }
            // cos θ_x cos θ_y / r² with unit vectors: (n·r)(−n·r) / r⁴.
            let w = cx * cy / (r2 * r2);
            sw += w;
            let skip = |t: u32| {
                let f = self.tri_face[t as usize];
                f == fx || f == fy
            };
            if !self.bvh.occluded(&Ray::new(x, r), 1e-9, 1.0 - 1e-9, skip) {
                swv += w;
                sum += w;
            }
        }
        if !(sw > 0.0) {
            return (0.0, 0.0);
        }
        let s = (np.area * nq.area * sum / (PI * n as f64)).min(np.area.min(nq.area));
        (s, swv / sw)
    }

    /// Leaves whose row sum exceeds 1 + [`ROW_SUM_SLACK`] (credited with more than they
    /// can see) and all their ancestors, elements and clusters.
    fn over_credited(&self) -> Vec<bool> {
        let rs = self.row_sums();
        let n = self.nodes.len();
        let mut parent = vec![NONE; n];
        for (i, nd) in self.nodes.iter().enumerate() {
            for k in nd.first..nd.first + nd.count {
                parent[self.kids[k as usize] as usize] = i as u32;
            }
        }
        let mut over = vec![false; n];
        for (i, &r) in rs.iter().enumerate().take(n) {
            if self.nodes[i].is_leaf() && r > 1.0 + ROW_SUM_SLACK {
                let mut j = i as u32;
                while j != NONE && !over[j as usize] {
                    over[j as usize] = true;
                    j = parent[j as usize];
                }
            }
        }
        over
    }

    /// Split node `s` and refine its children against `other`; false if it cannot be
    /// split.
    fn split_side(&mut self, s: u32, other: u32, out: &mut Vec<Pending>) -> bool {
        if !self.splittable(s) {
            return false;
        }
        self.split(s);
        let nd = &self.nodes[s as usize];
        for k in nd.first..nd.first + nd.count {
            let c = self.kids[k as usize];
            self.refine_pair(c, other, out);
        }
        true
    }

    /// Re-test every link with the current radiosity; true if any was refined. Links that
    /// credit a leaf with more than it can see — a row sum above 1 + [`ROW_SUM_SLACK`] —
    /// through an ancestor element's average factor are split on that side whatever they
    /// carry, so that the leaf gets its own factors.
    fn refine_all(&mut self, comm: &dyn Communicator) -> bool {
        // No splitting for row sums above FORCED_FACES faces: there most over-credit comes
        // through clusters, which this does not split, and chasing the rest multiplied the
        // links (builtin:interior:1: 15.5 M links, 896 s, row sums still up to 1.41).
        let over = if self.n_faces <= FORCED_FACES {
            self.over_credited()
        } else {
            vec![false; self.nodes.len()]
        };
        let old = std::mem::take(&mut self.links);
        let mut kept = Vec::with_capacity(old.len());
        let mut pending = Vec::new();
        let mut changed = false;
        for l in old {
            let (oa, ob) = (over[l.a as usize], over[l.b as usize]);
            if oa || ob {
                let (la, lb) = (
                    self.nodes[l.a as usize].is_leaf(),
                    self.nodes[l.b as usize].is_leaf(),
                );
                let (ca, cb) = (
                    self.nodes[l.a as usize].is_cluster(),
                    self.nodes[l.b as usize].is_cluster(),
                );
                // Only an element's average is split here: what a cluster spreads over its
                // members by projected area is the clustering's approximation, and
                // splitting every cluster link that over-credits a member would undo the
                // clustering (n² links).
                let split = if oa && !la && !ca {
                    self.split_side(l.a, l.b, &mut pending)
                } else if ob && !lb && !cb {
                    self.split_side(l.b, l.a, &mut pending)
                } else {
                    false
                };
                if split {
                    changed = true;
                    continue;
                }
            }
            let (na, nb) = (&self.nodes[l.a as usize], &self.nodes[l.b as usize]);
            let (s, variation) = if na.is_cluster() || nb.is_cluster() {
                // The rule that made it, not its own Monte Carlo factor or visible
                // fraction (see the module documentation).
                (self.estimate(l.a, l.b), self.variation(l.a, l.b))
            } else if l.v > 0.0 && l.v < 1.0 {
                // A partly hidden pair has a shadow edge across it: full variation.
                (l.s, 1.0)
            } else {
                (l.s, self.variation(l.a, l.b))
            };
            let err = self.link_error(l.a, l.b, s, variation);
            if err > self.config.threshold && self.split_link(l.a, l.b, &mut pending) {
                changed = true;
            } else if l.cheap && err >= CHEAP * self.config.threshold {
                // It matters now: the exact factor.
                pending.push((l.a, l.b, false));
                changed = true;
            } else {
                kept.push(l);
            }
        }
        let new = self.timed_links(&pending, comm);
        kept.extend(new);
        self.links = kept;
        if changed {
            self.bound_credit();
            self.push_pull();
        }
        changed
    }

    /// Both bounds on what a leaf is credited with beyond its own links, after the links
    /// change: the clusters' share per face, then the ancestors' share per element.
    fn bound_credit(&mut self) {
        self.inherit.iter_mut().for_each(|x| *x = 1.0);
        self.bound_cluster_credit();
        self.bound_inherited();
    }

    /// Share what an element's children inherit from it (its own links' and its
    /// ancestors' irradiance, W/m², the same for every child) by the room their own
    /// links leave, keeping its area-weighted total.
    ///
    /// A link at an element gives every part of it the element's mean factor. A part that
    /// its own finer links already credit with most of its hemisphere (a strip of floor
    /// beside an object, whose underside it sees) then gets more than it can see, and the
    /// other parts less. With unit radiosity, child c of an element that passes down `I`
    /// can take `r_c = 1 − D_c` (D_c: the largest credit of c's own links along any path
    /// to one of its leaves). Where some `r_c < I` and the others have room to spare,
    /// those children get `r_c` and the excess goes to the others in proportion to their
    /// spare room; where the room is not enough, every child is filled to one level
    /// `T > 1` of `D_c + I α_c` (`Σ A_c max(0, T − D_c) = A I`), the smallest largest row
    /// sum that keeps the total. What a child sends along its ancestors' links is
    /// weighted the same way in the pull, so S stays one number both ways and the energy
    /// a link carries is unchanged.
    ///
    /// Measured against equal shares (release, 2 threads, each pair run side by side but
    /// the last): the closed furnished room of `tests/contacts.rs` lets −1.1e-4 of its
    /// power escape instead of 1.9e-3; `builtin:cornell --solver hierarchical` largest
    /// row sum 1.0098 against 1.0089, 272 k links against 353 k (fewer are split for row
    /// sums), 2.7 against 3.0 s; `validation/scenes/interior`'s default render largest
    /// row sum 1.284 against 1.323, closure error −1.0e-3 against 1.0e-3 (its probe noise
    /// 1.4e-3), the same time; `builtin:interior:1 --hr-threshold 0.01` largest 1.353
    /// against 1.499, closure error 3.3e-3 against 1.64e-2;
    /// `validation/scenes/two_rooms --solver hierarchical` 3.9 M links, 36.6 s, closure
    /// error 4.1e-3, image 4.08 % (with equal shares, the day before: 12.1 M links, 71 s,
    /// 5.2e-3, 4.42 %). Sharing by the room only where there is enough of it, and
    /// equally elsewhere: 4.7e-4, 1.444, 1.47e-2, 4.25 % on the same; by the children's
    /// mean room instead of the largest credit along a path: −7.3e-4 in the furnished
    /// room and 1.67e-2 on interior:1.
    fn bound_inherited(&mut self) {
        let n = self.nodes.len();
        let (h, g) = self.unit_gather();
        let total = self.push(&h, &g);
        // D: a node's own links plus the largest D below (children come after parents).
        let mut down = vec![0.0f64; n];
        for i in (0..n).rev() {
            let nd = &self.nodes[i];
            if nd.is_cluster() {
                continue;
            }
            let below = (nd.first..nd.first + nd.count)
                .map(|k| down[self.kids[k as usize] as usize])
                .fold(0.0f64, f64::max);
            down[i] = h[i].0[0] + below;
        }
        // What each element passes down, top-down from the face roots.
        let mut here = vec![0.0f64; n];
        let mut room = Vec::new();
        for i in 0..n {
            let nd = &self.nodes[i];
            if nd.is_cluster() {
                continue;
            }
            if i < self.n_faces {
                here[i] = total[i].0[0];
            }
            if nd.count == 0 {
                continue;
            }
            let big_i = here[i];
            let kids: Vec<usize> = (nd.first..nd.first + nd.count)
                .map(|k| self.kids[k as usize] as usize)
                .collect();
            room.clear();
            room.extend(kids.iter().map(|&c| (1.0 - down[c]).max(0.0)));
            let (mut excess, mut spare) = (0.0, 0.0);
            for (&c, &r) in kids.iter().zip(&room) {
                let a = self.nodes[c].area;
                if r < big_i {
                    excess += a * (big_i - r);
                } else {
                    spare += a * (r - big_i);
                }
            }
            if big_i > 0.0 && excess > INHERIT_SLACK * big_i * nd.area {
                if spare >= excess {
                    for (&c, &r) in kids.iter().zip(&room) {
                        self.inherit[c] = if r < big_i {
                            r / big_i
                        } else {
                            1.0 + (excess / spare) * (r - big_i) / big_i
                        };
                    }
                } else {
                    // Not room enough: every child with any gets filled to one level T
                    // (above 1), `Σ A_c max(0, T − D_c) = A I`, the smallest largest row
                    // sum that keeps the total.
                    let mut active: Vec<bool> = vec![true; kids.len()];
                    let mut level = 0.0;
                    for _ in 0..=kids.len() {
                        let (mut a_sum, mut ad_sum) = (0.0, 0.0);
                        for (k, &c) in kids.iter().enumerate() {
                            if active[k] {
                                let a = self.nodes[c].area;
                                a_sum += a;
                                ad_sum += a * (1.0 - room[k]);
                            }
                        }
                        level = (nd.area * big_i + ad_sum) / a_sum;
                        let mut dropped = false;
                        for k in 0..kids.len() {
                            if active[k] && 1.0 - room[k] >= level {
                                active[k] = false;
                                dropped = true;
                            }
                        }
                        if !dropped {
                            break;
                        }
                    }
                    for (k, &c) in kids.iter().enumerate() {
                        self.inherit[c] = if active[k] {
                            (level - (1.0 - room[k])) / big_i
                        } else {
                            0.0
                        };
                    }
                }
            }
            for &c in &kids {
                here[c] = big_i * self.inherit[c] + h[c].0[0];
            }
        }
    }

    /// Weight each face's share of what its clusters receive and send so that no face is
    /// credited through clusters with more of its hemisphere than its own links leave.
    ///
    /// A cluster shares what arrives along a link among its members by projected area
    /// toward the source, whatever they see: a small face in a crevice, whose own
    /// element links already cover most of its hemisphere, is credited as if it saw
    /// the far source as well as the cluster's average member does.
    /// With unit radiosity everywhere, a leaf's row sum is `E_L`, from links at its
    /// element and above, plus `C_F`, from its face's clusters (the same for every
    /// leaf of a face). A face whose area-weighted `C_F` exceeds what its leaves leave,
    /// `Σ A_L max(0, 1 − E_L) / Σ A_L`, has its projected areas scaled down by the
    /// ratio — for sending as for receiving, so every link's `S` stays one number for
    /// both directions and what a cluster receives still goes to its members in full,
    /// now to the ones with room for it. The scaling is redone from 1 after every
    /// refinement pass, in [`BOUND_ROUNDS`] rounds (each lifts the others' shares).
    ///
    /// Measured (release, 2 threads): `builtin:interior:1 --hr-threshold 0.01`, leaves
    /// with row sums above 1.01 from 10 753 (100.3 of 371.4 m²) to 6 728 (92.8 m²), the
    /// largest 1.771 → 1.583, closure error 1.67e-2 → 1.64e-2, 21.4 → 22.1 s;
    /// `validation/scenes/two_rooms --solver hierarchical` largest 1.274 → 1.049, its
    /// image the same (4.48 → 4.47 %); the tiled closed boxes of
    /// `tests/hierarchical.rs` lose 0.09–0.24 % instead of 0.31–0.78 %. Still not the
    /// issue's 1.01 for every leaf: the bound is per face (every leaf of a face gets
    /// the same cluster credit) and blind to direction.
    fn bound_cluster_credit(&mut self) {
        if self.clusters.is_empty() {
            return;
        }
        let faces = self.n_faces;
        let mut share = vec![1.0f64; faces];
        self.apply_shares(&share);
        let leaf_face = self.leaf_faces();
        for _ in 0..BOUND_ROUNDS {
            let (h, g) = self.unit_gather();
            let total = self.push(&h, &g);
            let own = self.push(&h, &vec![NO_BINS; self.clusters.len()]);
            let mut room = vec![0.0f64; faces];
            let mut credit = vec![0.0f64; faces];
            for &(i, f) in &leaf_face {
                let (i, f) = (i as usize, f as usize);
                let a = self.nodes[i].area;
                let e = own[i].0[0];
                room[f] += a * (1.0 - e).max(0.0);
                credit[f] += a * (total[i].0[0] - e);
            }
            let mut changed = false;
            for f in 0..faces {
                if credit[f] > room[f] * (1.0 + CREDIT_SLACK) && credit[f] > 0.0 {
                    share[f] *= room[f] / credit[f];
                    changed = true;
                }
            }
            if !changed {
                break;
            }
            self.apply_shares(&share);
        }
    }

    /// (leaf node, face root) for every leaf element.
    fn leaf_faces(&self) -> Vec<(u32, u32)> {
        let mut out = Vec::new();
        let mut stack: Vec<(u32, u32)> = (0..self.n_faces as u32).map(|f| (f, f)).collect();
        while let Some((i, f)) = stack.pop() {
            let nd = &self.nodes[i as usize];
            if nd.count == 0 {
                out.push((i, f));
            }
            for k in nd.first..nd.first + nd.count {
                stack.push((self.kids[k as usize], f));
            }
        }
        out
    }

    /// Face roots' projected areas scaled by `share` (per face root), and every
    /// cluster's the sum of its children's.
    fn apply_shares(&mut self, share: &[f64]) {
        for (f, s) in share.iter().enumerate() {
            self.nodes[f].proj = self.face_proj[f].map(|p| p * s);
        }
        for i in self.n_faces..self.nodes.len() {
            if self.nodes[i].cluster == NONE {
                continue;
            }
            let nd = &self.nodes[i];
            let mut proj = [0.0; 6];
            for k in nd.first..nd.first + nd.count {
                let kid = self.kids[k as usize] as usize;
                for (b, p) in proj.iter_mut().zip(self.nodes[kid].proj) {
                    *b += p;
                }
            }
            self.nodes[i].proj = proj;
        }
    }

    /// Effective radiosity a node sends toward `d` (unit), W/m².
    #[inline]
    fn sends(&self, i: u32, d: Vec3, b: &[Rgb], m: &[Bins]) -> Rgb {
        let nd = &self.nodes[i as usize];
        if nd.cluster == NONE {
            return b[i as usize];
        }
        let p = proj_toward(&nd.proj, d);
        if p <= 0.0 {
            return Rgb::ZERO;
        }
        let mc = &m[nd.cluster as usize];
        let mut out = Rgb::ZERO;
        for k in 0..3 {
            out += mc[bin(d, k)] * d[k].abs();
        }
        out * (1.0 / p)
    }

    /// Deliver power `phi` (W) arriving from direction `d` (unit, toward the source).
    #[inline]
    fn deliver(&self, i: u32, d: Vec3, phi: Rgb, h: &mut [Rgb], g: &mut [Bins]) {
        let nd = &self.nodes[i as usize];
        if nd.cluster == NONE {
            h[i as usize] += phi * (1.0 / nd.area);
            return;
        }
        let p = proj_toward(&nd.proj, d);
        if p <= 0.0 {
            return;
        }
        let gc = &mut g[nd.cluster as usize];
        for k in 0..3 {
            gc[bin(d, k)] += phi * (d[k].abs() / p);
        }
    }

    /// Every link carries `b` (elements) and `m` (clusters) both ways: the irradiance
    /// gathered by each element's own links and each cluster's bins.
    fn gather(&self, b: &[Rgb], m: &[Bins]) -> (Vec<Rgb>, Vec<Bins>) {
        let mut h = vec![Rgb::ZERO; self.nodes.len()];
        let mut g = vec![NO_BINS; self.clusters.len()];
        for l in &self.links {
            let (na, nb) = (&self.nodes[l.a as usize], &self.nodes[l.b as usize]);
            if na.cluster == NONE && nb.cluster == NONE {
                h[l.a as usize] += b[l.b as usize] * (l.s / na.area);
                h[l.b as usize] += b[l.a as usize] * (l.s / nb.area);
                continue;
            }
            let d = (nb.centroid - na.centroid).normalize_or_zero();
            let to_a = self.sends(l.b, -d, b, m) * l.s;
            let to_b = self.sends(l.a, d, b, m) * l.s;
            self.deliver(l.a, d, to_a, &mut h, &mut g);
            self.deliver(l.b, -d, to_b, &mut h, &mut g);
        }
        (h, g)
    }

    /// Push the gathered irradiance down to the leaves: clusters' bins to their members
    /// and the faces, elements' irradiance to their children. Returns each leaf's total
    /// (other entries: the irradiance arriving at that node from above, W/m²).
    fn push(&self, h: &[Rgb], g: &[Bins]) -> Vec<Rgb> {
        let mut total = vec![Rgb::ZERO; self.nodes.len()];
        let mut g_total = vec![NO_BINS; self.clusters.len()];
        // Clusters top-down: a cluster's node comes after its children's, so in reverse.
        let faces = self.n_faces;
        for i in (faces..self.nodes.len()).rev() {
            let nd = &self.nodes[i];
            if nd.cluster == NONE {
                continue;
            }
            let c = nd.cluster as usize;
            let mut gt = g[c];
            let parent = self.clusters[c].parent;
            if parent != NONE {
                let pc = self.nodes[parent as usize].cluster as usize;
                for k in 0..6 {
                    gt[k] += g_total[pc][k];
                }
            }
            g_total[c] = gt;
            for k in nd.first..nd.first + nd.count {
                let kid = self.kids[k as usize];
                let kn = &self.nodes[kid as usize];
                if kn.cluster == NONE {
                    let mut phi = Rgb::ZERO;
                    for (bn, gb) in gt.iter().enumerate() {
                        phi += *gb * kn.proj[bn];
                    }
                    total[kid as usize] = phi * (1.0 / kn.area);
                }
            }
        }
        // Elements top-down from each face root.
        let mut stack: Vec<(u32, Rgb)> =
            (0..faces as u32).map(|f| (f, total[f as usize])).collect();
        while let Some((i, above)) = stack.pop() {
            let nd = &self.nodes[i as usize];
            let here = above * self.inherit[i as usize] + h[i as usize];
            total[i as usize] = here;
            for k in nd.first..nd.first + nd.count {
                stack.push((self.kids[k as usize], here));
            }
        }
        total
    }

    /// Radiosity up from the leaves (`B = E + ρ H` there, area averages above) and the
    /// clusters' bins.
    fn pull(&mut self) {
        let faces = self.n_faces;
        for f in 0..faces as u32 {
            self.pull_element(f);
        }
        for i in faces..self.nodes.len() {
            let nd = &self.nodes[i];
            if nd.cluster == NONE {
                continue;
            }
            let mut mc = NO_BINS;
            let mut sum = Rgb::ZERO;
            for k in nd.first..nd.first + nd.count {
                let kid = self.kids[k as usize] as usize;
                let kn = &self.nodes[kid];
                if kn.cluster == NONE {
                    for (bn, mb) in mc.iter_mut().enumerate() {
                        *mb += self.b[kid] * kn.proj[bn];
                    }
                } else {
                    for (bn, mb) in mc.iter_mut().enumerate() {
                        *mb += self.m[kn.cluster as usize][bn];
                    }
                }
                sum += self.b[kid] * kn.area;
            }
            let c = nd.cluster as usize;
            self.m[c] = mc;
            self.b[i] = if nd.area > 0.0 {
                sum * (1.0 / nd.area)
            } else {
                Rgb::ZERO
            };
        }
    }

    fn pull_element(&mut self, i: u32) -> Rgb {
        let i = i as usize;
        let nd = &self.nodes[i];
        let b = if nd.count == 0 {
            let f = nd.face as usize;
            self.face_e[f] + self.face_rho[f].mul_rgb(self.h_total[i] + self.direct[i])
        } else {
            let (first, count, area) = (nd.first, nd.count, nd.area);
            let mut sum = Rgb::ZERO;
            for k in first..first + count {
                let c = self.kids[k as usize];
                let bc = self.pull_element(c);
                // Weighted as it receives (`inherit`), so that each link's transfer stays
                // one S both ways.
                sum += bc * (self.nodes[c as usize].area * self.inherit[c as usize]);
            }
            sum * (1.0 / area)
        };
        self.b[i] = b;
        b
    }

    fn push_pull(&mut self) {
        let total = self.push(&self.h, &self.g);
        self.h_total = total;
        self.pull();
    }

    /// Gather over the links, then push–pull; the residual is the change of the leaves'
    /// radiosity, `Σ A |ΔB| / Σ A E`.
    fn sweep(&mut self) {
        let (h, g) = self.gather(&self.b, &self.m);
        self.h = h;
        self.g = g;
        let before: Vec<Rgb> = self.b.clone();
        self.push_pull();
        let mut change = Rgb::ZERO;
        for (i, nd) in self.nodes.iter().enumerate() {
            if nd.is_leaf() {
                change += (self.b[i] - before[i]).abs() * nd.area;
            }
        }
        self.residual = (0..3)
            .map(|c| {
                if self.emitted.0[c] > 0.0 {
                    change.0[c] / self.emitted.0[c]
                } else {
                    0.0
                }
            })
            .fold(0.0, f64::max);
    }

    /// `Σ_j F_ij` of every leaf over its own and its ancestors' links (other entries:
    /// meaningless): the irradiance a unit radiosity everywhere would give.
    pub fn row_sums(&self) -> Vec<f64> {
        let (h, g) = self.unit_gather();
        self.push(&h, &g).into_iter().map(|r| r.0[0]).collect()
    }

    /// [`Hierarchical::gather`] of unit radiosity everywhere (clusters' bins: their
    /// projected areas), before the push.
    fn unit_gather(&self) -> (Vec<Rgb>, Vec<Bins>) {
        let ones = vec![Rgb::ONE; self.nodes.len()];
        let m: Vec<Bins> = self
            .nodes
            .iter()
            .filter(|n| n.cluster != NONE)
            .map(|n| n.proj.map(|p| Rgb::ONE * p))
            .collect();
        // `m` above is in node order of clusters, which is cluster index order.
        self.gather(&ones, &m)
    }

    /// The leaf containing a point of face `f` (m): its radiosity and irradiance (W/m²)
    /// and its row sum (`rs` from [`Hierarchical::row_sums`]).
    pub fn at(&self, f: FaceId, x: Vec3, rs: &[f64]) -> (Rgb, Rgb, f64) {
        let mut i = self.node_of_face[f.index()];
        if i == NONE {
            return (Rgb::ZERO, Rgb::ZERO, 0.0); // a hidden face: no light reaches it
        }
        loop {
            let nd = &self.nodes[i as usize];
            if nd.count == 0 {
                let k = i as usize;
                return (self.b[k], self.h_total[k] + self.direct[k], rs[k]);
            }
            // The child whose polygon contains x best (largest smallest edge distance).
            let mut best = self.kids[nd.first as usize];
            let mut best_d = f64::NEG_INFINITY;
            for k in nd.first..nd.first + nd.count {
                let c = self.kids[k as usize];
                let d = inside(self.nodes[c as usize].poly.as_ref().unwrap(), x);
                if d > best_d {
                    best_d = d;
                    best = c;
                }
            }
            i = best;
        }
    }

    /// Where the emitted power went, over the leaves: absorbed `Σ A (1 − ρ) H`, escaped
    /// `Σ A B (1 − Σ_j F_ij)`, W per channel; `rs` from [`Hierarchical::row_sums`].
    pub fn energy_balance(&self, rs: &[f64]) -> crate::solve::EnergyBalance {
        let mut absorbed = Rgb::ZERO;
        let mut escaped = Rgb::ZERO;
        // The luminaires' light that reaches the leaves (their direct part, absorbed
        // or reflected), on top of the faces' own emission.
        let mut emitted = self.surface_emitted;
        for (i, nd) in self.nodes.iter().enumerate() {
            if !nd.is_leaf() {
                continue;
            }
            let rho = self.face_rho[nd.face as usize];
            let h = self.h_total[i] + self.direct[i];
            absorbed += (Rgb::ONE - rho).mul_rgb(h) * nd.area;
            escaped += self.b[i] * (nd.area * (1.0 - rs[i]));
            emitted += self.direct[i] * nd.area;
        }
        crate::solve::EnergyBalance::new(emitted, absorbed, escaped)
    }
}

/// How many of `len` items, dealt out round robin (item k to rank k mod `size`), rank
/// `rank` gets: ceil((len − rank) / size).
fn round_robin_share(len: usize, rank: usize, size: usize) -> usize {
    len.saturating_sub(rank).div_ceil(size.max(1))
}

/// How deep inside a convex polygon a point is: the smallest signed distance to its edges
/// in the polygon's plane (negative outside).
fn inside(p: &Poly, x: Vec3) -> f64 {
    let pts = p.points();
    let mut m = f64::INFINITY;
    for k in 0..pts.len() {
        let a = pts[k];
        let b = pts[(k + 1) % pts.len()];
        let e = b - a;
        let inward = p.normal.cross(e).normalize_or_zero();
        m = m.min((x - a).dot(inward));
    }
    m
}

/// The luminaires' direct irradiance averaged over element node `nd`, W/m² (white, at the
/// scene's [`Scene::luminaire_lm_per_w`]); zero for clusters and without luminaires.
fn direct_on(lit_by: Option<&Scene>, bvh: &Bvh, tri_face: &[u32], nd: &Node) -> Rgb {
    let (Some(scene), Some(poly)) = (lit_by, nd.poly.as_ref()) else {
        return Rgb::ZERO;
    };
    let lux = crate::photometry::direct::polygon_illuminance_lux(
        scene,
        crate::photometry::direct::Shadows { bvh, tri_face },
        poly.points(),
        poly.centroid,
        poly.normal,
        FaceId(nd.face),
    );
    crate::photometry::direct::irradiance_of_lux(lux, scene.luminaire_lm_per_w())
}

fn node(points: &[Vec3], face: u32, rho_max: f64) -> Node {
    let poly = Poly::new(points);
    let size = (0..points.len())
        .map(|k| (points[(k + 1) % points.len()] - points[k]).length())
        .fold(0.0, f64::max);
    let mut proj = [0.0; 6];
    for k in 0..3 {
        proj[2 * k] = poly.area * poly.normal[k].max(0.0);
        proj[2 * k + 1] = poly.area * (-poly.normal[k]).max(0.0);
    }
    Node {
        centroid: poly.centroid,
        radius: poly.radius,
        area: poly.area,
        poly: Some(poly),
        face,
        first: 0,
        count: 0,
        cluster: NONE,
        size,
        proj,
        rho_max,
    }
}

/// Whether `q` has points strictly on both sides of `p`'s plane.
fn straddles(p: &Poly, q: &Poly) -> bool {
    let eps = 1e-12 * p.scale.max(q.scale).max(f64::MIN_POSITIVE);
    let (mut front, mut behind) = (false, false);
    for v in q.points() {
        let d = (*v - p.centroid).dot(p.normal);
        front |= d > eps;
        behind |= d < -eps;
    }
    front && behind
}

/// Whether two polygons can exchange energy: each has a point strictly in front of the
/// other's plane.
fn faces(p: &Poly, q: &Poly) -> bool {
    let eps = 1e-12 * p.scale.max(q.scale).max(f64::MIN_POSITIVE);
    let front = |a: &Poly, b: &Poly| {
        b.points()
            .iter()
            .any(|v| (*v - a.centroid).dot(a.normal) > eps)
    };
    front(p, q) && front(q, p)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// In a closed unit box of 8 × 8 faces per wall (beyond the flat limit, so clustered)
    /// the links cover every pair of faces once: their factors add up to
    /// `Σ_pairs A_i F_ij = Σ_i A_i / 2 = 3 m²`; and the Monte Carlo factors of the links
    /// with a cluster add up to the exact factors of their members' pairs.
    #[test]
    fn links_cover_every_pair_once_and_cluster_factors_are_unbiased() {
        use crate::scene::presets::subdivided_box_desc;
        let scene = Scene::build_geometry(&subdivided_box_desc(8)).unwrap();
        let n = scene.geometry().faces.len();
        assert!(n > FLAT_FACES);
        let (tris, tf) = scene.triangles();
        let bvh = Bvh::build(&tris);
        let mut c = HierarchicalConfig::for_scene(&scene, 1.0);
        c.threshold = 1.0; // nothing emits: no refinement by radiosity, only by geometry
        let hr = Hierarchical::new(&scene, c, &bvh, &tf, 1e-6).unwrap();
        assert!(hr.clusters() > 1);
        let members = |i: u32| -> Vec<u32> {
            let nd = &hr.nodes[i as usize];
            if nd.is_cluster() {
                let cl = &hr.clusters[nd.cluster as usize];
                hr.members[cl.lo as usize..cl.hi as usize].to_vec()
            } else {
                vec![nd.face]
            }
        };
        let (mut mc, mut exact, mut cluster_links) = (0.0, 0.0, 0);
        for l in &hr.links {
            let (a, b) = (&hr.nodes[l.a as usize], &hr.nodes[l.b as usize]);
            if !(a.is_cluster() || b.is_cluster()) {
                continue;
            }
            for fa in members(l.a) {
                for fb in members(l.b) {
                    let pa = hr.nodes[fa as usize].poly.as_ref().unwrap();
                    let pb = hr.nodes[fb as usize].poly.as_ref().unwrap();
                    if faces(pa, pb) {
                        exact += pair::unoccluded_with(pa, pb, 1e-6, 1e-9).0.value;
                    }
                }
            }
            mc += l.s;
            cluster_links += 1;
        }
        let total: f64 = hr.links.iter().map(|l| l.s).sum();
        eprintln!(
            "{n} faces, {} links ({cluster_links} with a cluster): Σ S = {total:.5} m², cluster links {mc:.5} vs exact {exact:.5}",
            hr.links.len()
        );
        assert!(cluster_links > 100);
        assert!(hr.links.len() < n * n / 4, "{} links", hr.links.len());
        assert!((total / 3.0 - 1.0).abs() < 0.01, "Σ S = {total}");
        assert!((mc / exact - 1.0).abs() < 0.01, "{mc} vs {exact}");
    }

    /// On the Cornell box solved to the end: every element passes down to its children
    /// what it would with equal shares (`Σ A_c α_c = A_p`, an identity of the
    /// construction, checked against slips in it), the bound moved credit somewhere, and
    /// it leaves fewer leaves above a row sum of 1.01, and no larger a largest row sum,
    /// than equal shares give the same links.
    #[test]
    fn children_share_what_they_inherit_by_their_room_and_keep_its_total() {
        let scene = crate::scene::cornell_box();
        let (tris, tf) = scene.triangles();
        let bvh = Bvh::build(&tris);
        let c = HierarchicalConfig::for_scene(&scene, 0.02);
        let mut hr = Hierarchical::new(&scene, c, &bvh, &tf, 1e-4).unwrap();
        for _ in 0..200 {
            if hr.converged() {
                break;
            }
            hr.step();
        }
        assert!(hr.converged());
        let mut moved = 0;
        for nd in hr
            .nodes
            .iter()
            .filter(|nd| !nd.is_cluster() && nd.count > 0)
        {
            let kids = (nd.first..nd.first + nd.count).map(|k| hr.kids[k as usize] as usize);
            let sum: f64 = kids.clone().map(|k| hr.nodes[k].area * hr.inherit[k]).sum();
            assert!((sum / nd.area - 1.0).abs() < 1e-9, "{sum} vs {}", nd.area);
            moved += kids.filter(|&k| hr.inherit[k] != 1.0).count();
        }
        let over = |rs: &[f64]| {
            let leaves = (0..hr.nodes.len()).filter(|&i| hr.nodes[i].is_leaf());
            let count = leaves.clone().filter(|&i| rs[i] > 1.01).count();
            (count, leaves.map(|i| rs[i]).fold(0.0, f64::max))
        };
        let bounded = over(&hr.row_sums());
        hr.inherit.iter_mut().for_each(|x| *x = 1.0);
        let equal = over(&hr.row_sums());
        eprintln!("{moved} children moved; leaves over 1.01 and largest: {bounded:?} against equal shares {equal:?}");
        assert!(moved > 0);
        assert!(bounded.0 < equal.0 && bounded.1 <= equal.1 + 1e-12);
    }
}
