//! A procedurally generated, furnished interior: the large benchmark scene.
//!
//! [`interior_desc`] builds, entirely in code and with no randomness other than a
//! [`SplitMix64`] of fixed seed ([`INTERIOR_SEED`]), a room of 10 m × 4 m × 8 m
//! (x × y × z, y up, metres) furnished with tessellated objects. The same `detail` always
//! gives the same description, bit for bit.
//!
//! What the room holds (every object is one [`ObjectDesc`], named for what it is):
//!
//! * `floor`, `ceiling`, `walls` (x = 0, x = 10 m, z = 0) and `window_wall` (z = 8 m):
//!   large quads facing inwards. The window wall is eight quads around a 4 m × 2 m
//!   opening ([`INTERIOR_WINDOW`]) through which light leaves: the scene is open.
//! * `light_0` … `light_5`: 0.6 m × 0.6 m emitting quads 1 cm below the ceiling, facing
//!   down, of radiance [`INTERIOR_LIGHT_RADIANCE`].
//! * `stairs`: twelve floating (cantilevered) steps along the x = 10 m wall, each a closed
//!   box with outward faces, 2 cm clear of the wall.
//! * `column_0` … `column_3`: floor-to-ceiling columns of grey stone, each a square plinth,
//!   a tessellated shaft (an n-gon prism cut into rings, with a slight taper) and a square
//!   capital; the shaft's ends are closed by the plinth's top and the capital's bottom.
//! * On a 5 × 4 grid of cells (the four column cells aside), one group per cell, placed
//!   with seeded jitter inside its cell with a margin so that nothing touches anything in
//!   another cell or a wall: a wooden `table_N` with a `chair_N`, a ceramic `vase_N`
//!   (a surface of revolution) and a small `sphere_N` on it; a `plant_N` (clay pot, stem,
//!   and a crown of small leaf triangles on three concentric shells, none touching
//!   another); a stone `plinth_N` carrying an upright `torus_N`; or a group of three stone
//!   `sphere_N`s on the floor.
//!
//! Objects resting on a support stand exactly on it and have no face there (table and
//! chair legs, pots, plinths, vases, column plinths; the capitals have no top face against
//! the ceiling), so that no two faces lie back to back in one plane; curved objects
//! (spheres, tori) are lifted 1 mm. The tessellation grows with `√detail` in each
//! direction and the number of leaves with `detail`, so the triangle count
//! ([`triangle_count`]) grows about linearly: about 35 000 at `detail = 1` and 283 000
//! at `detail = 8`.

use super::desc::{CameraDesc, FaceDesc, MaterialDesc, ObjectDesc, SceneDesc};
use super::Scene;
use crate::error::SourceLoc;
use crate::math::{Rgb, SplitMix64, Vec3, PI};

/// Inner size of the room, m: width (x) × height (y) × depth (z). The room spans
/// `[0, x] × [0, y] × [0, z]`.
pub const INTERIOR_ROOM: Vec3 = Vec3::new(10.0, 4.0, 8.0);

/// The window opening in the wall z = 8 m, m: `[x_min, x_max, y_min, y_max]`.
pub const INTERIOR_WINDOW: [f64; 4] = [3.0, 7.0, 1.0, 3.0];

/// Emitted radiance of the ceiling lights, W/(m² sr) per channel (exitance π × this).
pub const INTERIOR_LIGHT_RADIANCE: Rgb = Rgb::new(20.0, 20.0, 20.0);

/// Seed of the [`SplitMix64`] that places and jitters the furniture.
pub const INTERIOR_SEED: u64 = 0x5EED_1A7E_2105_0001;

/// Number of triangles of a description: a face of k vertices counts k − 2 (a quad is
/// two), which is what [`Scene::build`] makes of it when it splits the face.
pub fn triangle_count(desc: &SceneDesc) -> usize {
    desc.objects
        .iter()
        .flat_map(|o| &o.faces)
        .map(|f| f.vertices.len().saturating_sub(2))
        .sum()
}

/// The furnished interior (see the [module documentation](self)) as a scene description
/// in metres (`metres_per_unit = 1`). `detail` (0 counts as 1) scales the tessellation:
/// about 35 000 triangles at 1, growing about linearly (283 000 at 8).
pub fn interior_desc(detail: usize) -> SceneDesc {
    let detail = detail.max(1);
    let t = (detail as f64).sqrt();
    // A resolution (segments, rings) that grows with √detail, at least 3.
    let res = |base: f64| ((base * t).round() as usize).max(3);
    let mut g = Gen::new();
    let mut rng = SplitMix64(INTERIOR_SEED);
    let [rx, ry, rz] = INTERIOR_ROOM.to_array();

    // The shell, facing inwards: quad(o, u, v) faces along u × v.
    g.quad(Vec3::ZERO, Vec3::Z * rz, Vec3::X * rx, FLOOR);
    g.object("floor");
    g.quad(Vec3::Y * ry, Vec3::X * rx, Vec3::Z * rz, WHITE);
    g.object("ceiling");
    g.quad(Vec3::ZERO, Vec3::Y * ry, Vec3::Z * rz, WHITE);
    g.quad(Vec3::X * rx, Vec3::Z * rz, Vec3::Y * ry, WHITE);
    g.quad(Vec3::ZERO, Vec3::X * rx, Vec3::Y * ry, WHITE);
    g.object("walls");
    // The window wall: a 3 × 3 grid of quads without its centre, sharing vertices.
    let [wx0, wx1, wy0, wy1] = INTERIOR_WINDOW;
    let xs = [0.0, wx0, wx1, rx];
    let ys = [0.0, wy0, wy1, ry];
    let mut grid = [[0u32; 4]; 4];
    for (i, &x) in xs.iter().enumerate() {
        for (j, &y) in ys.iter().enumerate() {
            grid[i][j] = g.point(Vec3::new(x, y, rz));
        }
    }
    for i in 0..3 {
        for j in 0..3 {
            if i == 1 && j == 1 {
                continue;
            }
            // Up, then along +x: Y × X = −Z, into the room.
            let f = vec![
                grid[i][j],
                grid[i][j + 1],
                grid[i + 1][j + 1],
                grid[i + 1][j],
            ];
            g.face(f, WHITE);
        }
    }
    g.object("window_wall");

    // Ceiling lights: 2 rows of 3, clear of the column capitals and the stairs.
    let mut n_light = 0;
    for z in [2.0, 6.0] {
        for x in [1.6, 4.4, 7.2] {
            let half = 0.3;
            g.quad(
                Vec3::new(x - half, ry - 0.01, z - half),
                Vec3::X * (2.0 * half),
                Vec3::Z * (2.0 * half),
                LIGHT,
            );
            g.object(&format!("light_{n_light}"));
            n_light += 1;
        }
    }

    // Stairs: twelve floating steps rising along +z by the x = 10 m wall.
    for i in 0..12 {
        let top = 0.22 * (i + 1) as f64;
        let z0 = 0.8 + 0.3 * i as f64;
        g.cuboid(
            Vec3::new(8.7, top - 0.06, z0),
            Vec3::new(rx - 0.02, top, z0 + 0.3),
            WOOD,
            Faces::ALL,
        );
    }
    g.object("stairs");

    // The furniture grid: 5 × 4 cells over x ∈ [0.3, 8.5], z ∈ [0.3, 7.7].
    let (nx, nz) = (5, 4);
    let (gx0, gx1, gz0, gz1) = (0.3, 8.5, 0.3, 7.7);
    let (cw, ch) = ((gx1 - gx0) / nx as f64, (gz1 - gz0) / nz as f64);
    let column_cells = [(1, 1), (3, 1), (1, 2), (3, 2)];
    let mut kinds = Vec::new();
    kinds.extend([Kind::Table; 5]);
    kinds.extend([Kind::Plant; 4]);
    kinds.extend([Kind::Sculpture; 4]);
    kinds.extend([Kind::Spheres; 3]);
    for i in (1..kinds.len()).rev() {
        let j = rng.below(i + 1);
        kinds.swap(i, j);
    }
    let mut kinds = kinds.into_iter();
    let mut count = Counters::default();
    for j in 0..nz {
        for i in 0..nx {
            let cell = Cell {
                x0: gx0 + cw * i as f64,
                x1: gx0 + cw * (i + 1) as f64,
                z0: gz0 + ch * j as f64,
                z1: gz0 + ch * (j + 1) as f64,
            };
            if column_cells.contains(&(i, j)) {
                column(&mut g, &cell, res, &mut count);
                continue;
            }
            match kinds.next() {
                Some(Kind::Table) => table_group(&mut g, &mut rng, &cell, res, &mut count),
                Some(Kind::Plant) => plant(&mut g, &mut rng, &cell, res, detail, &mut count),
                Some(Kind::Sculpture) => sculpture(&mut g, &mut rng, &cell, res, &mut count),
                Some(Kind::Spheres) => sphere_group(&mut g, &mut rng, &cell, res, &mut count),
                None => {}
            }
        }
    }

    let mut d = g.desc;
    d.cameras.push(CameraDesc {
        name: "interior".into(),
        eye: Vec3::new(0.4, 2.2, 0.4),
        target: Vec3::new(7.0, 1.0, 5.0),
        up: Vec3::Y,
        fov_degrees: 75.0,
        film_px: None,
    });
    d
}

/// The furnished interior, built (in metres). See [`interior_desc`].
pub fn interior(detail: usize) -> Scene {
    // The preset is valid by construction; a failure here is a bug, caught by tests.
    Scene::build(&interior_desc(detail)).expect("the interior preset is a valid scene")
}

// Material indices, in the order of `materials()`.
const WHITE: u32 = 0;
const FLOOR: u32 = 1;
const WOOD: u32 = 2;
const LEAF: u32 = 3;
const STONE: u32 = 4;
const CERAMIC: u32 = 5;
const CLAY: u32 = 6;
const LIGHT: u32 = 7;

const FILE: &str = "<interior>";

fn materials() -> Vec<MaterialDesc> {
    let mat = |i: u32, name: &str, r: Rgb, e: Rgb| MaterialDesc {
        name: name.into(),
        reflectance: r,
        emission: e,
        two_sided: false,
        source: SourceLoc {
            file: FILE.into(),
            line: i,
        },
        specular: Default::default(),
    };
    vec![
        mat(WHITE, "white_wall", Rgb::splat(0.7), Rgb::ZERO),
        mat(FLOOR, "floor", Rgb::new(0.42, 0.4, 0.38), Rgb::ZERO),
        mat(WOOD, "wood", Rgb::new(0.5, 0.35, 0.2), Rgb::ZERO),
        mat(LEAF, "leaf", Rgb::new(0.12, 0.38, 0.08), Rgb::ZERO),
        mat(STONE, "grey_stone", Rgb::splat(0.5), Rgb::ZERO),
        mat(CERAMIC, "ceramic", Rgb::new(0.75, 0.72, 0.65), Rgb::ZERO),
        mat(CLAY, "terracotta", Rgb::new(0.55, 0.3, 0.2), Rgb::ZERO),
        mat(LIGHT, "light", Rgb::splat(0.8), INTERIOR_LIGHT_RADIANCE),
    ]
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    Table,
    Plant,
    Sculpture,
    Spheres,
}

/// Running numbers for object names, per kind.
#[derive(Default)]
struct Counters {
    column: usize,
    table: usize,
    chair: usize,
    vase: usize,
    sphere: usize,
    plant: usize,
    plinth: usize,
    torus: usize,
}

/// A grid cell's extent on the floor, m.
struct Cell {
    x0: f64,
    x1: f64,
    z0: f64,
    z1: f64,
}

/// Clearance kept between a group and its cell's border, m (so at least twice this
/// between groups of neighbouring cells).
const MARGIN: f64 = 0.08;

/// A rotation about +y by a quarter turn `k` (exact), as (cos, sin).
fn quarter(k: usize) -> (f64, f64) {
    [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)][k % 4]
}

impl Cell {
    /// An origin for a group whose footprint, in its own frame, is the rectangle
    /// `[xmin, xmax] × [zmin, zmax]` and which is turned by `rot`: the rotated footprint
    /// lies inside the cell less [`MARGIN`], jittered uniformly over the slack.
    fn place(&self, rng: &mut SplitMix64, foot: [f64; 4], rot: (f64, f64)) -> Vec3 {
        let [xmin, xmax, zmin, zmax] = foot;
        let (c, s) = rot;
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for (x, z) in [(xmin, zmin), (xmax, zmin), (xmax, zmax), (xmin, zmax)] {
            let w = [c * x + s * z, -s * x + c * z];
            for k in 0..2 {
                lo[k] = lo[k].min(w[k]);
                hi[k] = hi[k].max(w[k]);
            }
        }
        let slack_x = (self.x1 - self.x0 - 2.0 * MARGIN) - (hi[0] - lo[0]);
        let slack_z = (self.z1 - self.z0 - 2.0 * MARGIN) - (hi[1] - lo[1]);
        debug_assert!(
            slack_x >= 0.0 && slack_z >= 0.0,
            "a group does not fit its cell"
        );
        let ox = self.x0 + MARGIN - lo[0] + slack_x.max(0.0) * rng.next_f64();
        let oz = self.z0 + MARGIN - lo[1] + slack_z.max(0.0) * rng.next_f64();
        Vec3::new(ox, 0.0, oz)
    }
    fn centre(&self) -> Vec3 {
        Vec3::new(0.5 * (self.x0 + self.x1), 0.0, 0.5 * (self.z0 + self.z1))
    }
}

/// A floor-to-ceiling column at the centre of its cell.
fn column(g: &mut Gen, cell: &Cell, res: impl Fn(f64) -> usize, count: &mut Counters) {
    let ry = INTERIOR_ROOM.y;
    g.place(cell.centre(), (1.0, 0.0));
    let (base, neck) = (0.15, ry - 0.2);
    g.cuboid(
        Vec3::new(-0.35, 0.0, -0.35),
        Vec3::new(0.35, base, 0.35),
        STONE,
        Faces::NO_BOTTOM,
    );
    let rings = res(12.0);
    let profile: Vec<[f64; 2]> = (0..=rings)
        .map(|k| {
            let s = k as f64 / rings as f64;
            [0.25 - 0.03 * s * s, base + (neck - base) * s]
        })
        .collect();
    g.lathe(Vec3::ZERO, &profile, res(32.0), STONE);
    g.cuboid(
        Vec3::new(-0.35, neck, -0.35),
        Vec3::new(0.35, ry, 0.35),
        STONE,
        Faces::NO_TOP,
    );
    g.object(&format!("column_{}", count.column));
    count.column += 1;
}

/// A table with a vase and a small sphere on it, and a chair facing it.
fn table_group(
    g: &mut Gen,
    rng: &mut SplitMix64,
    cell: &Cell,
    res: impl Fn(f64) -> usize,
    count: &mut Counters,
) {
    let rot = quarter(rng.below(4));
    let origin = cell.place(rng, [-0.45, 0.45, -0.35, 0.83], rot);
    let top = 0.76;
    // Table: a top and four legs (no faces at their ends, which touch floor and top).
    g.place(origin, rot);
    g.cuboid(
        Vec3::new(-0.45, 0.72, -0.35),
        Vec3::new(0.45, top, 0.35),
        WOOD,
        Faces::ALL,
    );
    for (x, z) in [(-0.38, -0.28), (0.38, -0.28), (0.38, 0.28), (-0.38, 0.28)] {
        g.cuboid(
            Vec3::new(x - 0.025, 0.0, z - 0.025),
            Vec3::new(x + 0.025, 0.72, z + 0.025),
            WOOD,
            Faces::SIDES,
        );
    }
    g.object(&format!("table_{}", count.table));
    count.table += 1;
    // Chair: seat, four legs, backrest (no bottom face: it stands on the seat).
    g.place(origin, rot);
    g.cuboid(
        Vec3::new(-0.22, 0.42, 0.39),
        Vec3::new(0.22, 0.46, 0.83),
        WOOD,
        Faces::ALL,
    );
    for (x, z) in [(-0.19, 0.42), (0.19, 0.42), (0.19, 0.80), (-0.19, 0.80)] {
        g.cuboid(
            Vec3::new(x - 0.02, 0.0, z - 0.02),
            Vec3::new(x + 0.02, 0.42, z + 0.02),
            WOOD,
            Faces::SIDES,
        );
    }
    g.cuboid(
        Vec3::new(-0.22, 0.46, 0.79),
        Vec3::new(0.22, 0.95, 0.83),
        WOOD,
        Faces::NO_BOTTOM,
    );
    g.object(&format!("chair_{}", count.chair));
    count.chair += 1;
    // Vase: a closed bottle shape standing on the table top (open where it stands).
    let h = 0.25 + 0.1 * rng.next_f64();
    let vase_at = Vec3::new(
        0.15 + 0.05 * rng.next_f64(),
        top,
        0.1 * (2.0 * rng.next_f64() - 1.0),
    );
    let k = res(12.0).max(4);
    let mut profile: Vec<[f64; 2]> = (0..k)
        .map(|i| {
            let s = i as f64 / (k - 1) as f64;
            [
                0.035 + 0.06 * (PI * s.powf(0.7)).sin() * (1.0 - 0.35 * s),
                h * s,
            ]
        })
        .collect();
    profile.push([0.0, h]);
    g.place(origin, rot);
    g.lathe(vase_at, &profile, res(32.0), CERAMIC);
    g.object(&format!("vase_{}", count.vase));
    count.vase += 1;
    // A small ceramic sphere beside it, lifted 1 mm.
    let r = 0.07 + 0.02 * rng.next_f64();
    let at = Vec3::new(-0.22, top + 0.001 + r, 0.1 * (2.0 * rng.next_f64() - 1.0));
    g.place(origin, rot);
    g.sphere(at, r, res(20.0), res(10.0), CERAMIC);
    g.object(&format!("sphere_{}", count.sphere));
    count.sphere += 1;
}

/// A potted plant: a clay pot, a stem, and a crown of small leaf triangles.
fn plant(
    g: &mut Gen,
    rng: &mut SplitMix64,
    cell: &Cell,
    res: impl Fn(f64) -> usize,
    detail: usize,
    count: &mut Counters,
) {
    let big_r = 0.3 + 0.15 * rng.next_f64();
    let angle = 2.0 * PI * rng.next_f64();
    let rot = (angle.cos(), angle.sin());
    let reach = big_r + 0.03;
    let origin = cell.place(rng, [-reach, reach, -reach, reach], rot);
    g.place(origin, rot);
    // Pot: a truncated cone closed at the top by the soil, open where it stands.
    let pot_h = 0.3;
    let k = res(4.0).max(2);
    let mut profile: Vec<[f64; 2]> = (0..k)
        .map(|i| {
            let s = i as f64 / (k - 1) as f64;
            [0.13 + 0.05 * s, pot_h * s]
        })
        .collect();
    profile.push([0.0, pot_h]);
    g.lathe(Vec3::ZERO, &profile, res(32.0), CLAY);
    // Stem from the soil to the crown's centre, capped there.
    let centre = Vec3::new(0.0, pot_h + 0.2 + big_r, 0.0);
    let stem_r = 0.015;
    g.lathe(
        Vec3::ZERO,
        &[[stem_r, pot_h], [stem_r, centre.y], [0.0, centre.y]],
        res(8.0),
        WOOD,
    );
    // Crown: leaves on three concentric shells at the same spacing, each leaf inside a
    // ball of radius `leaf_r` about its point, and the balls disjoint: the shells are
    // further apart than 2 leaf_r, and two points of a Fibonacci lattice of n points on a
    // sphere of radius R are never closer than 0.872 √(4π/n) R > 2 leaf_r.
    let shells = [1.0, 0.8, 0.6];
    let norm: f64 = shells.iter().map(|f| f * f).sum();
    let total = 1800.0 * detail as f64;
    let n_outer = (total / norm).round().max(8.0);
    let leaf_r = 0.4 * (4.0 * PI / n_outer).sqrt() * big_r;
    let golden = PI * (3.0 - 5f64.sqrt());
    for f in shells {
        let rad = f * big_r;
        let n = ((total * f * f / norm).round() as usize).max(8);
        for i in 0..n {
            let y = 1.0 - (2 * i + 1) as f64 / n as f64;
            let ring = (1.0 - y * y).max(0.0).sqrt();
            let phi = golden * i as f64;
            let dir = Vec3::new(ring * phi.cos(), y, ring * phi.sin());
            let p = centre + dir * rad;
            // Keep clear of the stem below the centre.
            if p.y < centre.y && p.x.hypot(p.z) < stem_r + leaf_r + 0.01 {
                continue;
            }
            // Tilt the leaf up to 0.35 rad away from the radial direction, turn it freely.
            let (a, b) = crate::geometry::polygon::basis(dir);
            let beta = 2.0 * PI * rng.next_f64();
            let tilt = 0.35 * rng.next_f64();
            let nrm = (dir + (a * beta.cos() + b * beta.sin()) * tilt.tan()).normalize();
            let (u, v) = crate::geometry::polygon::basis(nrm);
            let alpha = 2.0 * PI * rng.next_f64();
            let at = |ang: f64, len: f64| p + (u * ang.cos() + v * ang.sin()) * (leaf_r * len);
            // Counter-clockwise about `nrm` (u × v = nrm): the front faces outwards.
            g.triangle(
                [at(alpha, 1.0), at(alpha + 2.3, 0.9), at(alpha + 4.0, 0.9)],
                LEAF,
            );
        }
    }
    g.object(&format!("plant_{}", count.plant));
    count.plant += 1;
}

/// A stone plinth with an upright ceramic torus on it.
fn sculpture(
    g: &mut Gen,
    rng: &mut SplitMix64,
    cell: &Cell,
    res: impl Fn(f64) -> usize,
    count: &mut Counters,
) {
    let angle = 2.0 * PI * rng.next_f64();
    let rot = (angle.cos(), angle.sin());
    let origin = cell.place(rng, [-0.3, 0.3, -0.3, 0.3], rot);
    let h = 0.8 + 0.2 * rng.next_f64();
    g.place(origin, rot);
    g.cuboid(
        Vec3::new(-0.3, 0.0, -0.3),
        Vec3::new(0.3, h, 0.3),
        STONE,
        Faces::NO_BOTTOM,
    );
    g.object(&format!("plinth_{}", count.plinth));
    count.plinth += 1;
    let (big, small) = (0.2, 0.07);
    g.place(origin, rot);
    g.torus(
        Vec3::new(0.0, h + 0.001 + big + small, 0.0),
        Vec3::X,
        Vec3::Y,
        [big, small],
        [res(48.0), res(24.0)],
        CERAMIC,
    );
    g.object(&format!("torus_{}", count.torus));
    count.torus += 1;
}

/// Three stone spheres on the floor (lifted 1 mm), apart along the group's x axis.
fn sphere_group(
    g: &mut Gen,
    rng: &mut SplitMix64,
    cell: &Cell,
    res: impl Fn(f64) -> usize,
    count: &mut Counters,
) {
    let rot = quarter(rng.below(4));
    let origin = cell.place(rng, [-0.66, 0.70, -0.34, 0.45], rot);
    for (x, z, r) in [(-0.36, 0.0, 0.3), (0.16, 0.25, 0.2), (0.56, -0.2, 0.14)] {
        g.place(origin, rot);
        g.sphere(Vec3::new(x, 0.001 + r, z), r, res(32.0), res(16.0), STONE);
        g.object(&format!("sphere_{}", count.sphere));
        count.sphere += 1;
    }
}

/// Which faces of a box to emit.
#[derive(Clone, Copy)]
struct Faces {
    bottom: bool,
    top: bool,
}

impl Faces {
    const ALL: Faces = Faces {
        bottom: true,
        top: true,
    };
    const NO_BOTTOM: Faces = Faces {
        bottom: false,
        top: true,
    };
    const NO_TOP: Faces = Faces {
        bottom: true,
        top: false,
    };
    const SIDES: Faces = Faces {
        bottom: false,
        top: false,
    };
}

/// The description being generated, the current object's faces, and the placement
/// (a translation after a rotation about +y) applied to the points added.
struct Gen {
    desc: SceneDesc,
    faces: Vec<FaceDesc>,
    line: u32,
    origin: Vec3,
    cos: f64,
    sin: f64,
}

impl Gen {
    fn new() -> Gen {
        Gen {
            desc: SceneDesc {
                metres_per_unit: 1.0,
                materials: materials(),
                ..Default::default()
            },
            faces: Vec::new(),
            line: 0,
            origin: Vec3::ZERO,
            cos: 1.0,
            sin: 0.0,
        }
    }

    /// Place the points that follow: rotate by `(cos, sin)` about +y, then translate.
    fn place(&mut self, origin: Vec3, (cos, sin): (f64, f64)) {
        self.origin = origin;
        self.cos = cos;
        self.sin = sin;
    }

    /// Add a point (in the current placement's frame); returns its index.
    fn point(&mut self, p: Vec3) -> u32 {
        let w = self.origin
            + Vec3::new(
                self.cos * p.x + self.sin * p.z,
                p.y,
                -self.sin * p.x + self.cos * p.z,
            );
        self.desc.positions.push(w);
        (self.desc.positions.len() - 1) as u32
    }

    fn face(&mut self, vertices: Vec<u32>, material: u32) {
        self.line += 1;
        self.faces.push(FaceDesc {
            vertices,
            material,
            source: SourceLoc {
                file: FILE.into(),
                line: self.line,
            },
        });
    }

    /// Close the current object under `name`; the placement goes back to the identity.
    fn object(&mut self, name: &str) {
        let faces = std::mem::take(&mut self.faces);
        self.desc.objects.push(ObjectDesc {
            name: name.into(),
            faces,
        });
        self.place(Vec3::ZERO, (1.0, 0.0));
    }

    /// The parallelogram o, o + u, o + u + v, o + v, facing along u × v.
    fn quad(&mut self, o: Vec3, u: Vec3, v: Vec3, material: u32) {
        let f = vec![
            self.point(o),
            self.point(o + u),
            self.point(o + u + v),
            self.point(o + v),
        ];
        self.face(f, material);
    }

    fn triangle(&mut self, p: [Vec3; 3], material: u32) {
        let f = p.iter().map(|&q| self.point(q)).collect();
        self.face(f, material);
    }

    /// An axis-aligned (in the placement's frame) box `lo..hi` with outward faces.
    fn cuboid(&mut self, lo: Vec3, hi: Vec3, material: u32, which: Faces) {
        let mut c = [0u32; 8];
        for (i, id) in c.iter_mut().enumerate() {
            let pick = |bit: usize, a: f64, b: f64| if i & bit == 0 { a } else { b };
            *id = self.point(Vec3::new(
                pick(1, lo.x, hi.x),
                pick(2, lo.y, hi.y),
                pick(4, lo.z, hi.z),
            ));
        }
        // Corner (x, y, z) ∈ {0, 1}³ is c[x + 2y + 4z].
        let at = |x: usize, y: usize, z: usize| c[x + 2 * y + 4 * z];
        if which.bottom {
            let f = vec![at(0, 0, 0), at(1, 0, 0), at(1, 0, 1), at(0, 0, 1)];
            self.face(f, material);
        }
        if which.top {
            let f = vec![at(0, 1, 0), at(0, 1, 1), at(1, 1, 1), at(1, 1, 0)];
            self.face(f, material);
        }
        let sides = [
            [at(0, 0, 0), at(0, 0, 1), at(0, 1, 1), at(0, 1, 0)], // −x
            [at(1, 0, 0), at(1, 1, 0), at(1, 1, 1), at(1, 0, 1)], // +x
            [at(0, 0, 0), at(0, 1, 0), at(1, 1, 0), at(1, 0, 0)], // −z
            [at(0, 0, 1), at(1, 0, 1), at(1, 1, 1), at(0, 1, 1)], // +z
        ];
        for f in sides {
            self.face(f.to_vec(), material);
        }
    }

    /// A surface of revolution about the vertical axis through `centre`: `profile` lists
    /// `[radius, height above centre]` from bottom to top, each turned into a ring of `n`
    /// points; a radius of exactly 0 is a single point on the axis (a pole, closing the
    /// surface with a fan of triangles). Faces point away from the axis (and, for a flat
    /// cap at the top, up). Quads between rings are isosceles trapezoids: planar.
    fn lathe(&mut self, centre: Vec3, profile: &[[f64; 2]], n: usize, material: u32) {
        let mut rings: Vec<Vec<u32>> = Vec::with_capacity(profile.len());
        for &[r, y] in profile {
            let mut ring = Vec::new();
            if r == 0.0 {
                ring.push(self.point(centre + Vec3::new(0.0, y, 0.0)));
            } else {
                for s in 0..n {
                    let a = 2.0 * PI * s as f64 / n as f64;
                    ring.push(self.point(centre + Vec3::new(r * a.cos(), y, r * a.sin())));
                }
            }
            rings.push(ring);
        }
        for w in rings.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            debug_assert!(a.len() > 1 || b.len() > 1, "two poles in a row");
            for s in 0..n {
                let s1 = (s + 1) % n;
                let f = match (a.len(), b.len()) {
                    (1, _) => vec![a[0], b[s], b[s1]],
                    (_, 1) => vec![a[s], b[0], a[s1]],
                    _ => vec![a[s], b[s], b[s1], a[s1]],
                };
                self.face(f, material);
            }
        }
    }

    /// A UV sphere: `segments` around, `rings` from pole to pole (triangles at the poles,
    /// trapezoids elsewhere), faces outwards.
    fn sphere(&mut self, centre: Vec3, radius: f64, segments: usize, rings: usize, m: u32) {
        let profile: Vec<[f64; 2]> = (0..=rings)
            .map(|k| {
                let th = PI * k as f64 / rings as f64;
                let r = if k == 0 || k == rings {
                    0.0
                } else {
                    radius * th.sin()
                };
                [r, -radius * th.cos()]
            })
            .collect();
        self.lathe(centre, &profile, segments, m);
    }

    /// A torus about the axis `e1 × e2` through `centre`, of radii `[major, minor]`,
    /// with `[around, across]` segments; quads, outwards (planar by symmetry).
    fn torus(&mut self, centre: Vec3, e1: Vec3, e2: Vec3, radii: [f64; 2], n: [usize; 2], m: u32) {
        let axis = e1.cross(e2);
        let [big, small] = radii;
        let [nu, nv] = n;
        let mut id = vec![0u32; nu * nv];
        for i in 0..nu {
            let u = 2.0 * PI * i as f64 / nu as f64;
            let radial = e1 * u.cos() + e2 * u.sin();
            for j in 0..nv {
                let v = 2.0 * PI * j as f64 / nv as f64;
                let p = centre + radial * (big + small * v.cos()) + axis * (small * v.sin());
                id[i * nv + j] = self.point(p);
            }
        }
        for i in 0..nu {
            let i1 = (i + 1) % nu;
            for j in 0..nv {
                let j1 = (j + 1) % nv;
                let f = vec![
                    id[i * nv + j],
                    id[i1 * nv + j],
                    id[i1 * nv + j1],
                    id[i * nv + j1],
                ];
                self.face(f, m);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::polygon;
    use crate::math::Aabb;

    fn built_triangles(s: &Scene) -> usize {
        s.geometry()
            .faces
            .iter()
            .map(|f| if f.len == 4 { 2 } else { 1 })
            .sum()
    }

    fn face_points(d: &SceneDesc, f: &FaceDesc) -> Vec<Vec3> {
        f.vertices
            .iter()
            .map(|&v| d.positions[v as usize])
            .collect()
    }

    fn object_box(d: &SceneDesc, o: &ObjectDesc) -> Aabb {
        let mut b = Aabb::EMPTY;
        for f in &o.faces {
            for p in face_points(d, f) {
                b.grow(p);
            }
        }
        b
    }

    /// Signed volume enclosed by the faces (positive when they face outwards).
    fn signed_volume(d: &SceneDesc) -> f64 {
        let mut v = 0.0;
        for f in d.objects.iter().flat_map(|o| &o.faces) {
            let p = face_points(d, f);
            for k in 1..p.len() - 1 {
                v += p[0].dot(p[k].cross(p[k + 1])) / 6.0;
            }
        }
        v
    }

    fn gen_with(f: impl FnOnce(&mut Gen)) -> SceneDesc {
        let mut g = Gen::new();
        f(&mut g);
        g.object("x");
        g.desc
    }

    #[test]
    fn interior_1_builds_without_warnings() {
        let d = interior_desc(1);
        let s = Scene::build(&d).expect("builds");
        for w in s.warnings() {
            eprintln!("warning: {w}");
        }
        assert!(s.warnings().is_empty());
        assert!(s.emitted_power().max_channel() > 0.0);
        // As given (faces are split at contacts only by Scene::build).
        let tris = built_triangles(&Scene::build_geometry(&d).unwrap());
        assert_eq!(tris, triangle_count(&d));
        assert!((20_000..=60_000).contains(&tris), "{tris} triangles");
        // Six 0.6 m × 0.6 m lights of radiance 20 W/(m² sr): 6 × π × 20 × 0.36 W.
        let p = s.emitted_power().0[0];
        assert!((p - 6.0 * PI * 20.0 * 0.36).abs() < 1e-9, "{p}");
        assert_eq!(s.cameras().len(), 1);
        let eye = s.cameras()[0].eye;
        assert!(eye.cmpgt(Vec3::ZERO).all() && eye.cmplt(INTERIOR_ROOM).all());
    }

    #[test]
    fn detail_8_has_at_least_250k_triangles() {
        let n = triangle_count(&interior_desc(8));
        assert!(n >= 250_000, "{n} triangles");
    }

    #[test]
    fn detail_8_builds_without_warnings() {
        let d = interior_desc(8);
        let s = Scene::build(&d).expect("builds");
        // Where a tessellated object stands on a tessellated cap, some of its contact
        // lines fall within a fraction of a millimetre of the cap's own edges: those are
        // not split along (the one warning expected, which says so).
        let other: Vec<_> = s
            .warnings()
            .iter()
            .filter(|w| !w.message.contains("contact line(s) lie nearer"))
            .collect();
        assert!(other.is_empty(), "{other:?}");
        assert_eq!(
            built_triangles(&Scene::build_geometry(&d).unwrap()),
            triangle_count(&d)
        );
    }

    #[test]
    #[ignore = "prints counts and timings; run with --release -- --ignored --nocapture"]
    fn counts_and_timings() {
        for detail in [1, 2, 4, 8] {
            let t0 = std::time::Instant::now();
            let d = interior_desc(detail);
            let t_desc = t0.elapsed();
            let t1 = std::time::Instant::now();
            let s = Scene::build(&d).expect("builds");
            let t_build = t1.elapsed();
            println!(
                "detail {detail}: {} triangles ({} faces, {} surfaces, {} objects), \
                 desc {:.3} s, build {:.3} s, {} warnings",
                built_triangles(&s),
                s.geometry().faces.len(),
                s.geometry().surfaces.len(),
                d.objects.len(),
                t_desc.as_secs_f64(),
                t_build.as_secs_f64(),
                s.warnings().len()
            );
            assert!(s.warnings().is_empty());
            assert_eq!(built_triangles(&s), triangle_count(&d));
        }
    }

    #[test]
    fn triangle_count_grows_about_linearly() {
        let n1 = triangle_count(&interior_desc(1)) as f64;
        let n2 = triangle_count(&interior_desc(2)) as f64;
        let n4 = triangle_count(&interior_desc(4)) as f64;
        assert!((1.7..2.3).contains(&(n2 / n1)), "{n1} {n2}");
        assert!((3.4..4.6).contains(&(n4 / n1)), "{n1} {n4}");
        assert_eq!(interior_desc(0), interior_desc(1));
    }

    #[test]
    fn the_same_detail_gives_the_same_description() {
        assert_eq!(interior_desc(2), interior_desc(2));
        assert_ne!(interior_desc(1), interior_desc(2));
    }

    #[test]
    fn faces_are_well_shaped_and_inside_the_room() {
        let d = interior_desc(2);
        let mut names = std::collections::HashSet::new();
        for o in &d.objects {
            assert!(names.insert(o.name.clone()), "duplicate object {}", o.name);
            assert!(!o.faces.is_empty(), "{} is empty", o.name);
            for f in &o.faces {
                let p = face_points(&d, f);
                assert!(p.len() == 3 || p.len() == 4, "{}", o.name);
                let size = p.iter().map(|q| q.distance(p[0])).fold(0.0, f64::max);
                let area = polygon::area(&p);
                assert!(
                    area > 1e-8 && area > 1e-3 * size * size,
                    "{}: face {} of area {area:e} m², size {size} m",
                    o.name,
                    f.source.line
                );
                for q in p {
                    assert!(
                        q.cmpge(Vec3::ZERO).all() && q.cmple(INTERIOR_ROOM).all(),
                        "{}: vertex {q} outside the room",
                        o.name
                    );
                }
            }
        }
    }

    #[test]
    fn objects_keep_apart() {
        let d = interior_desc(1);
        let shell = ["floor", "ceiling", "walls", "window_wall"];
        let boxes: Vec<(&str, Aabb)> = d
            .objects
            .iter()
            .filter(|o| !shell.contains(&o.name.as_str()))
            .map(|o| (o.name.as_str(), object_box(&d, o)))
            .collect();
        for (i, (na, a)) in boxes.iter().enumerate() {
            // Nothing touches the walls (the capitals touch the ceiling, by design).
            assert!(a.min.x > 0.01 && a.max.x < INTERIOR_ROOM.x - 0.01, "{na}");
            assert!(a.min.z > 0.01 && a.max.z < INTERIOR_ROOM.z - 0.01, "{na}");
            for (nb, b) in &boxes[i + 1..] {
                let overlap = a.max.min(b.max) - a.min.max(b.min);
                assert!(
                    overlap.min_element() <= 1e-12,
                    "{na} and {nb} overlap: {a:?} {b:?}"
                );
            }
        }
        let count = |p: &str| d.objects.iter().filter(|o| o.name.starts_with(p)).count();
        assert_eq!(count("column_"), 4);
        assert_eq!(count("light_"), 6);
        assert_eq!(count("table_"), 5);
        assert_eq!(count("chair_"), 5);
        assert_eq!(count("plant_"), 4);
        assert_eq!(count("torus_"), 4);
        assert_eq!(count("stairs"), 1);
    }

    /// Whether segment p–q crosses triangle t (Möller–Trumbore, endpoints included).
    fn segment_hits(p: Vec3, q: Vec3, t: &[Vec3]) -> bool {
        let (e1, e2) = (t[1] - t[0], t[2] - t[0]);
        let dir = q - p;
        let h = dir.cross(e2);
        let det = e1.dot(h);
        if det.abs() < 1e-18 {
            return false;
        }
        let s = p - t[0];
        let u = s.dot(h) / det;
        let qv = s.cross(e1);
        let v = dir.dot(qv) / det;
        let w = e2.dot(qv) / det;
        (0.0..=1.0).contains(&u) && v >= 0.0 && u + v <= 1.0 && (0.0..=1.0).contains(&w)
    }

    #[test]
    fn leaves_do_not_intersect() {
        for detail in [1, 8] {
            leaves_apart(&interior_desc(detail));
        }
    }

    fn leaves_apart(d: &SceneDesc) {
        for o in d.objects.iter().filter(|o| o.name.starts_with("plant_")) {
            let leaves: Vec<Vec<Vec3>> = o
                .faces
                .iter()
                .filter(|f| f.material == LEAF)
                .map(|f| face_points(d, f))
                .collect();
            assert!(leaves.len() > 1000);
            let balls: Vec<(Vec3, f64)> = leaves
                .iter()
                .map(|t| {
                    let c = (t[0] + t[1] + t[2]) / 3.0;
                    (c, t.iter().map(|p| p.distance(c)).fold(0.0, f64::max))
                })
                .collect();
            let mut order: Vec<usize> = (0..leaves.len()).collect();
            order.sort_by(|&a, &b| balls[a].0.x.total_cmp(&balls[b].0.x));
            let rmax = balls.iter().map(|b| b.1).fold(0.0, f64::max);
            for (k, &a) in order.iter().enumerate() {
                for &b in &order[k + 1..] {
                    if balls[b].0.x - balls[a].0.x > 2.0 * rmax {
                        break;
                    }
                    if balls[a].0.distance(balls[b].0) > balls[a].1 + balls[b].1 {
                        continue;
                    }
                    let (ta, tb) = (&leaves[a], &leaves[b]);
                    for (x, y) in [(ta, tb), (tb, ta)] {
                        for e in 0..3 {
                            assert!(
                                !segment_hits(x[e], x[(e + 1) % 3], y),
                                "{}: leaves intersect",
                                o.name
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn closed_primitives_face_outwards() {
        let b = gen_with(|g| {
            g.cuboid(Vec3::ZERO, Vec3::new(1.0, 2.0, 3.0), 0, Faces::ALL);
        });
        assert!((signed_volume(&b) - 6.0).abs() < 1e-12);
        let s = gen_with(|g| g.sphere(Vec3::new(1.0, 2.0, 3.0), 0.5, 64, 32, 0));
        let v = 4.0 / 3.0 * PI * 0.125;
        assert!((signed_volume(&s) / v - 1.0).abs() < 0.01);
        let t = gen_with(|g| {
            g.torus(Vec3::ONE, Vec3::Z, Vec3::X, [0.3, 0.1], [64, 32], 0);
        });
        let v = 2.0 * PI * PI * 0.3 * 0.01;
        assert!((signed_volume(&t) / v - 1.0).abs() < 0.01);
        // A capped cylinder, placed with a turn: r = 0.5, h = 2.
        let c = gen_with(|g| {
            g.place(Vec3::new(3.0, 0.0, 1.0), (0.6, 0.8));
            g.lathe(
                Vec3::ZERO,
                &[[0.0, 0.0], [0.5, 0.0], [0.5, 1.0], [0.5, 2.0], [0.0, 2.0]],
                128,
                0,
            );
        });
        let v = PI * 0.25 * 2.0;
        assert!((signed_volume(&c) / v - 1.0).abs() < 0.001);
        let scene = Scene::build_geometry(&c).unwrap();
        assert!(scene.warnings().is_empty());
    }

    #[test]
    fn the_shell_faces_inwards_and_the_lights_down() {
        let d = interior_desc(1);
        let centre = INTERIOR_ROOM * 0.5;
        for o in &d.objects {
            let inward = ["floor", "ceiling", "walls", "window_wall"].contains(&o.name.as_str());
            for f in &o.faces {
                let p = face_points(&d, f);
                let n = polygon::newell(&p).normalize();
                if inward {
                    assert!(n.dot(centre - polygon::centroid(&p)) > 0.0, "{}", o.name);
                }
                if o.name.starts_with("light_") {
                    assert!((n - Vec3::NEG_Y).length() < 1e-12);
                    assert_eq!(f.material, LIGHT);
                }
            }
        }
        // The window is open: the window wall's area is the wall's less the opening.
        let ww = d.objects.iter().find(|o| o.name == "window_wall").unwrap();
        let area: f64 = ww
            .faces
            .iter()
            .map(|f| polygon::area(&face_points(&d, f)))
            .sum();
        let [x0, x1, y0, y1] = INTERIOR_WINDOW;
        let full = INTERIOR_ROOM.x * INTERIOR_ROOM.y;
        assert!((area - (full - (x1 - x0) * (y1 - y0))).abs() < 1e-12);
    }
}
