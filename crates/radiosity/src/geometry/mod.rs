//! Geometry: planar faces grouped into surfaces, and their subdivision into elements.
//!
//! Everything is stored in arrays indexed by newtype ids; nothing radiometric lives here
//! (materials belong to the scene, radiosity to the solution).
//!
//! * A [`Face`] is a planar convex polygon of 3 or 4 vertices, counter-clockwise seen from
//!   its front (the side its [`Face::normal`] points to).
//! * A [`Surface`] is a set of faces of one object and material that lie in one plane and
//!   share edges (or come from one input polygon). Radiosity is interpolated smoothly
//!   across a surface and never across surfaces (a crease or a material change is a
//!   discontinuity).
//! * An element is a cell of a face's subdivision grid ([`mesh::Mesh`]).

pub mod mesh;
pub mod polygon;
pub mod quadrature;
pub(crate) mod union_find;

pub use mesh::{ElementKind, Mesh, MeshSettings};

use crate::math::{Aabb, Vec3};

macro_rules! id_type {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default,
                 serde::Serialize, serde::Deserialize)]
        pub struct $name(pub u32);
        impl $name {
            /// The id as an array index.
            #[inline]
            pub fn index(self) -> usize {
                self.0 as usize
            }
        }
    };
}

id_type!(
    /// Index of a [`Face`] in [`Geometry::faces`].
    FaceId
);
id_type!(
    /// Index of a [`Surface`] in [`Geometry::surfaces`].
    SurfaceId
);
id_type!(
    /// Index of an element in a [`Mesh`].
    ElementId
);

/// A planar convex polygon with 3 or 4 vertices.
#[derive(Clone, Debug, PartialEq)]
pub struct Face {
    /// Indices into [`Geometry::positions`]; only the first [`Face::len`] are used.
    pub vertices: [u32; 4],
    /// Number of vertices, 3 or 4.
    pub len: u8,
    /// The surface the face belongs to.
    pub surface: SurfaceId,
    /// Unit normal of the front side (counter-clockwise winding).
    pub normal: Vec3,
    /// Area, m².
    pub area: f64,
    /// No light can reach the front of this face (it lies under or inside other geometry;
    /// see [`crate::scene::Scene::build`]): it blocks rays but gets no elements.
    pub hidden: bool,
}

impl Face {
    /// The vertex indices actually used.
    pub fn indices(&self) -> &[u32] {
        &self.vertices[..self.len as usize]
    }
    /// True for a triangle, false for a quadrilateral.
    pub fn is_triangle(&self) -> bool {
        self.len == 3
    }
}

/// A group of faces across which radiosity is interpolated.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    /// The faces of the surface.
    pub faces: Vec<FaceId>,
}

/// Positions, faces and surfaces of a scene, in metres.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Geometry {
    /// Vertex positions, m.
    pub positions: Vec<Vec3>,
    /// Faces.
    pub faces: Vec<Face>,
    /// Surfaces (each face belongs to exactly one).
    pub surfaces: Vec<Surface>,
    /// Per face, the number of segments the direct light asks for along the face's `u`
    /// (first edge) and `v` (second edge) directions ([`crate::scene`]'s grading; 0: no
    /// request). Empty: a uniform mesh. See [`Mesh::build`].
    pub light_steps: Vec<[f64; 2]>,
}

impl Geometry {
    /// Positions of a face's vertices.
    pub fn face_points(&self, f: FaceId) -> ([Vec3; 4], usize) {
        let face = &self.faces[f.index()];
        let mut p = [Vec3::ZERO; 4];
        for (k, &v) in face.indices().iter().enumerate() {
            p[k] = self.positions[v as usize];
        }
        (p, face.len as usize)
    }
    /// Bounding box of all face vertices, m.
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for f in &self.faces {
            for &v in f.indices() {
                b.grow(self.positions[v as usize]);
            }
        }
        b
    }
    /// Total area of all faces, m².
    pub fn total_area(&self) -> f64 {
        self.faces.iter().map(|f| f.area).sum()
    }
}
