//! What a scene contains, for `radiosity inspect` and similar reports.

use super::{Scene, SceneDesc};
use crate::geometry::FaceId;
use crate::math::{photometry, Aabb, Rgb};

/// One object's counts.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ObjectSummary {
    /// Name as loaded.
    pub name: String,
    /// Input polygons (any vertex count) in the description.
    pub polygons: usize,
    /// Input polygons that were triangles.
    pub input_triangles: usize,
    /// Faces after validation: triangles.
    pub triangles: usize,
    /// Faces after validation: convex planar quads.
    pub quads: usize,
    /// Surface area that light can reach, m² (both sides counted for two-sided faces).
    pub area_m2: f64,
    /// Area of its faces' hidden parts (under or inside other geometry: not solved), m².
    pub hidden_area_m2: f64,
}

/// One material's use and emission.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct MaterialSummary {
    /// Name as loaded.
    pub name: String,
    /// Reflectance, 0..1 per channel.
    pub reflectance: [f64; 3],
    /// Emitted radiance, W/(m² sr).
    pub emission: [f64; 3],
    /// Two-sided.
    pub two_sided: bool,
    /// Faces using it (after validation; hidden ones left out).
    pub faces: usize,
    /// Area using it that light can reach, m².
    pub area_m2: f64,
    /// Emitted power, W per channel (π L A).
    pub power_w: [f64; 3],
    /// Luminous flux, lm (179 lm/W convention).
    pub power_lm: f64,
}

/// A scene's contents.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SceneSummary {
    /// Per object.
    pub objects: Vec<ObjectSummary>,
    /// Per material (in description order).
    pub materials: Vec<MaterialSummary>,
    /// Bounding box minimum, m.
    pub bounds_min: [f64; 3],
    /// Bounding box maximum, m.
    pub bounds_max: [f64; 3],
    /// Total emitted power, W per channel.
    pub emitted_w: [f64; 3],
    /// Total luminous flux, lm.
    pub emitted_lm: f64,
}

impl SceneSummary {
    /// Summarise a built scene and the description it came from.
    pub fn of(desc: &SceneDesc, scene: &Scene) -> SceneSummary {
        let g = scene.geometry();
        let mut objects: Vec<ObjectSummary> = desc
            .objects
            .iter()
            .map(|o| ObjectSummary {
                name: o.name.clone(),
                polygons: o.faces.len(),
                input_triangles: o.faces.iter().filter(|f| f.vertices.len() == 3).count(),
                triangles: 0,
                quads: 0,
                area_m2: 0.0,
                hidden_area_m2: 0.0,
            })
            .collect();
        let mut materials: Vec<MaterialSummary> = scene
            .materials()
            .iter()
            .map(|m| MaterialSummary {
                name: m.name.clone(),
                reflectance: m.reflectance.0,
                emission: m.emission.0,
                two_sided: m.two_sided,
                faces: 0,
                area_m2: 0.0,
                power_w: [0.0; 3],
                power_lm: 0.0,
            })
            .collect();
        for (i, f) in g.faces.iter().enumerate() {
            let id = FaceId(i as u32);
            let o = &mut objects[scene.face_object[i] as usize];
            if f.is_triangle() {
                o.triangles += 1;
            } else {
                o.quads += 1;
            }
            if f.hidden {
                o.hidden_area_m2 += f.area;
                continue;
            }
            o.area_m2 += f.area;
            let m = &mut materials[scene.face_material(id).index()];
            m.faces += 1;
            m.area_m2 += f.area;
            let p = scene.face_emission(id) * f.area;
            for c in 0..3 {
                m.power_w[c] += p.0[c];
            }
        }
        for m in &mut materials {
            m.power_lm =
                photometry::photometric(Rgb(m.power_w), photometry::WHITE_EFFICACY_LM_PER_W);
        }
        let b: Aabb = scene.bounds();
        let e = scene.emitted_power();
        SceneSummary {
            objects,
            materials,
            bounds_min: b.min.to_array(),
            bounds_max: b.max.to_array(),
            emitted_w: e.0,
            emitted_lm: photometry::photometric(e, photometry::WHITE_EFFICACY_LM_PER_W),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cornell_box_summary_counts_and_power() {
        let d = super::super::presets::cornell_box_desc();
        let s = Scene::build(&d).unwrap();
        let sum = SceneSummary::of(&d, &s);
        let red = sum.objects.iter().find(|o| o.name == "red_wall").unwrap();
        assert_eq!((red.polygons, red.triangles, red.quads), (1, 2, 0));
        let ceiling = sum.objects.iter().find(|o| o.name == "ceiling").unwrap();
        assert_eq!(ceiling.quads, 8);
        // The floor is split where the blocks stand on it; what lies under them is hidden.
        let floor = sum.objects.iter().find(|o| o.name == "floor").unwrap();
        assert!(floor.quads + floor.triangles > 1);
        assert!(floor.hidden_area_m2 > 0.05 && floor.hidden_area_m2 < 0.06);
        let light = sum.materials.iter().find(|m| m.name == "light").unwrap();
        assert_eq!(light.faces, 1);
        let expect = std::f64::consts::PI * 18.387 * 0.130 * 0.105;
        assert!((light.power_w[0] - expect).abs() < 1e-12);
        assert!((sum.emitted_w[0] - expect).abs() < 1e-12);
        assert!((sum.bounds_max[1] - 0.5488).abs() < 1e-12);
    }
}
