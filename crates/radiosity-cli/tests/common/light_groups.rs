//! The two-group room of the light-group tests (`tests/light_groups.rs`, and under
//! `mpirun` in `tests/mpi.rs`).

use super::TempDir;

/// One quad of the OBJ, wound so that its normal points towards `inside`.
fn quad(obj: &mut String, base: &mut usize, p: [[f64; 3]; 4], inside: [f64; 3]) {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let (u, v) = (sub(p[1], p[0]), sub(p[2], p[0]));
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let c = sub(inside, p[0]);
    let mut p = p.to_vec();
    if n[0] * c[0] + n[1] * c[1] + n[2] * c[2] < 0.0 {
        p.reverse();
    }
    for q in &p {
        obj.push_str(&format!("v {} {} {}\n", q[0], q[1], q[2]));
    }
    obj.push_str(&format!(
        "f {} {} {} {}\n",
        *base + 1,
        *base + 2,
        *base + 3,
        *base + 4
    ));
    *base += 4;
}

/// A 4 × 3 × 3 m room (reflectance 0.6), a 0.6 m ceiling panel facing down, and an
/// isotropic luminaire near a wall: `scene.toml` with the panel at `panel_lm` lumens, and
/// the groups named when `grouped`.
pub fn write_scene(dir: &TempDir, panel_lm: f64, grouped: bool) {
    let mut obj = String::from("mtllib room.mtl\no room\nusemtl wall\n");
    let mut base = 0;
    let c = [2.0, 1.5, 1.5];
    let (x, y, z) = (4.0, 3.0, 3.0);
    let walls = [
        [[0.0, 0.0, 0.0], [x, 0.0, 0.0], [x, 0.0, z], [0.0, 0.0, z]],
        [[0.0, y, 0.0], [x, y, 0.0], [x, y, z], [0.0, y, z]],
        [[0.0, 0.0, 0.0], [0.0, y, 0.0], [0.0, y, z], [0.0, 0.0, z]],
        [[x, 0.0, 0.0], [x, y, 0.0], [x, y, z], [x, 0.0, z]],
        [[0.0, 0.0, 0.0], [x, 0.0, 0.0], [x, y, 0.0], [0.0, y, 0.0]],
        [[0.0, 0.0, z], [x, 0.0, z], [x, y, z], [0.0, y, z]],
    ];
    for w in walls {
        quad(&mut obj, &mut base, w, c);
    }
    obj.push_str("o panel\nusemtl panel\n");
    let py = y - 0.01;
    quad(
        &mut obj,
        &mut base,
        [
            [0.7, py, 1.2],
            [1.3, py, 1.2],
            [1.3, py, 1.8],
            [0.7, py, 1.8],
        ],
        [1.0, 0.0, 1.5],
    );
    dir.write("room.obj", obj);
    dir.write(
        "room.mtl",
        "newmtl wall\nKd 0.6 0.6 0.6\nnewmtl panel\nKd 0.5 0.5 0.5\n",
    );
    // An isotropic 2000 lm point source: 2000 / 4π cd in every direction.
    let i = 2000.0 / (4.0 * std::f64::consts::PI);
    dir.write(
        "iso.ies",
        format!(
            "IESNA:LM-63-2002\n[TEST] 1\n[TESTLAB] lab\n[ISSUEDATE] 2026\n[MANUFAC] test\n\
             TILT=NONE\n1 -1 1 3 1 1 2 0 0 0\n1 1 20\n0 90 180\n0\n{i} {i} {i}\n"
        ),
    );
    let (g1, g2) = if grouped {
        ("group = \"panel\"\n", "group = \"lum\"\n")
    } else {
        ("", "")
    };
    dir.write(
        "scene.toml",
        format!(
            "[[mesh]]\nfile = \"room.obj\"\n\n[[light]]\nmaterial = \"panel\"\npower_lm = \
             {panel_lm}\n{g1}\n[[luminaire]]\nfile = \"iso.ies\"\nposition = [3.5, 2.0, \
             1.5]\n{g2}\n[meshing]\nmax_element_size = 0.5\n"
        ),
    );
}
