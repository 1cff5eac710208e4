//! Real objects (imported from a URDF or a PartNet-Mobility folder) placed in generated
//! kitchens where such an appliance belongs: a refrigerator in the tall slot at the run's end,
//! a storage furniture, dishwasher or oven as a base unit under the counter (scaled to the
//! counter's height), a microwave on the counter. Pure computation on imported geometry.

use super::layout::Run;
use crate::environment::file_safe;
use crate::geometry::TriMesh;
use crate::object::{ArticulatedObject, Category};
use nalgebra::{Matrix3, Rotation3, Similarity3, Translation3, UnitQuaternion, Vector3};

/// Where a real object goes in a kitchen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Slot {
    /// The fridge's place at an end of the back run, at the object's own size.
    Tall,
    /// A base unit under the counter, scaled so that its top meets the counter.
    UnderCounter,
    /// On the counter, at the object's own size.
    Counter,
}

impl Slot {
    /// The slot of a PartNet-Mobility `model_cat`, else of its objects' categories.
    pub fn of(model_cat: Option<&str>, categories: &[Category]) -> Option<Slot> {
        let key = model_cat.map(|c| c.chars().filter(|c| c.is_alphanumeric()).collect::<String>().to_ascii_lowercase());
        match key.as_deref() {
            Some("refrigerator") => return Some(Slot::Tall),
            Some("microwave") => return Some(Slot::Counter),
            Some("storagefurniture" | "dishwasher" | "oven" | "washingmachine") => return Some(Slot::UnderCounter),
            Some(_) => return None,
            None => {}
        }
        if categories.iter().any(|c| matches!(c, Category::Fridge | Category::Freezer)) {
            Some(Slot::Tall)
        } else if categories.contains(&Category::Microwave) {
            Some(Slot::Counter)
        } else if categories
            .iter()
            .any(|c| matches!(c, Category::Drawer | Category::CabinetDoor | Category::Dishwasher | Category::Oven))
        {
            Some(Slot::UnderCounter)
        } else {
            None
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Slot::Tall => "tall",
            Slot::UnderCounter => "under_counter",
            Slot::Counter => "counter",
        }
    }
}

/// A real object in its own frame: standing on z = 0, its front towards +y, its back at y = 0
/// and its bounds from x = 0 (its right side, seen from the front), so a run places it like a
/// unit.
#[derive(Debug, Clone)]
pub struct RealObject {
    /// Its name (the import's scene: `partnet_41083`), part of the placed objects' ids.
    pub name: String,
    /// Where it was read from, recorded in the dataset.
    pub source: String,
    pub slot: Slot,
    mesh: TriMesh,
    /// Each object with the joint it came from.
    objects: Vec<(ArticulatedObject, String)>,
    /// Width (x), depth (y), height (z), m.
    pub size: [f64; 3],
}

/// A real object's part of a generated scene: which objects are real, and from where.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct RealEntry {
    /// The object's id in the scene.
    pub object: String,
    /// The file or folder it was imported from.
    pub source: String,
    /// The joint of that file it is.
    pub joint: String,
}

impl RealObject {
    /// How many objects (movable parts) it brings.
    pub fn object_count(&self) -> usize {
        self.objects.len()
    }

    /// An imported object's `mesh` and `objects` (world coordinates, z up) in its own frame:
    /// turned about z so that its objects' mean horizontal face normal points along +y.
    pub fn new(
        name: &str,
        source: &str,
        slot: Slot,
        mesh: &TriMesh,
        objects: Vec<(ArticulatedObject, String)>,
    ) -> Result<Self, String> {
        let front = objects.iter().fold(Vector3::zeros(), |a, (o, _)| {
            let n = o.normal().into_inner();
            a + Vector3::new(n.x, n.y, 0.0)
        });
        if objects.is_empty() || front.norm() < 1e-6 {
            return Err(format!("{source}: no object faces a horizontal direction: cannot tell its front"));
        }
        let turn = std::f64::consts::FRAC_PI_2 - front.y.atan2(front.x);
        let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), turn);
        let turned = Similarity3::from_parts(Translation3::identity(), rot, 1.0);
        let mut m = mesh.clone().similar(&turned);
        let Some((lo, hi)) = m.bounds() else { return Err(format!("{source}: no geometry")) };
        let shift = Translation3::new(-lo[0] as f64, -lo[1] as f64, -lo[2] as f64);
        let own = Similarity3::from_parts(shift, UnitQuaternion::identity(), 1.0) * turned;
        m = mesh.clone().similar(&own);
        let size = [0, 1, 2].map(|k| (hi[k] - lo[k]) as f64);
        let objects = objects.into_iter().map(|(o, j)| (o.transformed(&own), j)).collect();
        Ok(RealObject { name: name.to_string(), source: source.to_string(), slot, mesh: m, objects, size })
    }

    /// The object at run coordinates (`x0` along the wall, `y0` out of it, `z0` up) scaled by
    /// `scale`: its mesh and objects in the world, ids `<scene>_<k>_<name>_<id>` from `first`.
    pub(super) fn place(
        &self,
        run: &Run,
        at: [f64; 3],
        scale: f64,
        scene: &str,
        first: usize,
    ) -> (TriMesh, Vec<ArticulatedObject>, Vec<RealEntry>) {
        // A run's (along, out, up) frame is left-handed: the object's front (+y) goes out of the
        // wall and its +x against `along`, so its x range [0, width] starts `width` further along.
        let out = run.w(0.0, 1.0, 0.0) - run.w(0.0, 0.0, 0.0);
        let cols = Matrix3::from_columns(&[-run.along, out, Vector3::z()]);
        let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(cols));
        let origin = run.w(at[0] + self.size[0] * scale, at[1], at[2]);
        let t = Similarity3::from_parts(Translation3::from(origin.coords), rot, scale);
        let mesh = self.mesh.clone().similar(&t);
        let mut objects = Vec::new();
        let mut entries = Vec::new();
        for (k, (o, joint)) in self.objects.iter().enumerate() {
            let mut placed = o.transformed(&t);
            placed.id = format!("{scene}_{:02}_{}_{}", first + k, file_safe(&self.name), file_safe(joint));
            placed.scene = scene.to_string();
            entries.push(RealEntry { object: placed.id.clone(), source: self.source.clone(), joint: joint.clone() });
            objects.push(placed);
        }
        (mesh, objects, entries)
    }
}

/// The real objects one kitchen gets: one per slot at most.
#[derive(Debug, Clone, Copy, Default)]
pub struct RealSlots<'a> {
    pub tall: Option<&'a RealObject>,
    pub under: Option<&'a RealObject>,
    pub counter: Option<&'a RealObject>,
}

impl<'a> RealSlots<'a> {
    /// Kitchen `k`'s share of `reals`: per slot, the objects of that slot in turn.
    pub fn for_kitchen(reals: &'a [RealObject], k: usize) -> Self {
        let pick = |slot: Slot| {
            let of: Vec<&RealObject> = reals.iter().filter(|r| r.slot == slot).collect();
            (!of.is_empty()).then(|| of[k % of.len()])
        };
        RealSlots { tall: pick(Slot::Tall), under: pick(Slot::UnderCounter), counter: pick(Slot::Counter) }
    }
}
