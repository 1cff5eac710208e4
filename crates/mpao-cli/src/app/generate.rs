//! `mpao generate`: a procedural dataset of kitchens and bathrooms.

use mpao::Exit;
use mpao::generate::real::{RealObject, Slot};
use mpao::importer::{Request, import_path};
use mpao::{Error, Result};
use std::path::PathBuf;

/// The command's flags; they need no check beyond clap's, so they are its config.
#[derive(clap::Args, Debug)]
pub struct Config {
    /// Folder of the new dataset.
    #[arg(long)]
    pub out: PathBuf,
    /// Number of scenes (every third a bathroom).
    #[arg(long, default_value_t = 4, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    pub scenes: usize,
    /// Seed of the generator (the same seed gives the same dataset).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// How much the scenes vary beyond their layout: classic (as always; the embedded
    /// dataset), varied (wider sizes, heights, handles, clutter, colours: training data),
    /// shifted (outside varied's ranges: evaluation on settings a model was not trained on).
    #[arg(long, value_enum, default_value_t = mpao::generate::Variety::Classic)]
    pub variety: mpao::generate::Variety,
    /// Real objects to place in the kitchens instead of procedural ones: PartNet-Mobility
    /// folders or object URDFs (imported as `import-urdf` does, at their real size). A
    /// refrigerator takes the fridge's place, a storage furniture, dishwasher or oven a base
    /// unit under the counter (scaled to meet it), a microwave the counter; kitchen k gets the
    /// k-th of each kind in turn.
    #[arg(long, num_args = 1.., value_name = "DIR|URDF")]
    pub objects: Vec<PathBuf>,
}

pub fn run(c: &Config) -> Result<Exit> {
    let (out, scenes, seed, variety) = (&c.out, c.scenes, c.seed, c.variety);
    let mut failed = Vec::new();
    let (generated, how) = if c.objects.is_empty() {
        mpao::generate::generate_dataset(scenes, seed, variety)
    } else {
        let mut reals = Vec::new();
        for path in &c.objects {
            // One object that cannot be imported or placed is left out (and recorded); the
            // others still go into the kitchens.
            let r = match real_object(path) {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("error: {e} (left out)");
                    failed.push(mpao::io::reports::SkippedObject {
                        object: path.display().to_string(),
                        error: e.to_string(),
                    });
                    continue;
                }
            };
            println!(
                "{}: {} objects, {:.2} × {:.2} × {:.2} m, for the {} slot",
                path.display(),
                r.object_count(),
                r.size[0],
                r.size[1],
                r.size[2],
                r.slot.name()
            );
            reals.push(r);
        }
        let generated = mpao::generate::generate_dataset_real(scenes, seed, variety, &reals);
        let how = mpao::generate::generator_command(scenes, seed, variety);
        let listed: Vec<String> = reals.iter().map(|r| r.source.clone()).collect();
        (generated, format!("{how} --objects {}", listed.join(" ")))
    };
    let m = mpao::io::dataset::write_dataset(out, &generated, &how)?;
    let mut counts = std::collections::BTreeMap::new();
    for s in &generated {
        for o in &s.objects {
            *counts.entry(o.articulation.family()).or_insert(0usize) += 1;
        }
    }
    let total: usize = counts.values().sum();
    let real: usize = generated.iter().map(|s| s.real.len()).sum();
    if real > 0 {
        println!("{real} of the objects are real (dataset.json lists them per scene)");
    }
    println!(
        "wrote {} scenes ({} objects) to {} (seed {seed}, {} variety)",
        m.scenes.len(),
        total,
        out.display(),
        variety.name()
    );
    for (k, v) in counts {
        println!("  {k:<16} {v}");
    }
    if !failed.is_empty() {
        let f = out.join("failures.json");
        mpao::io::write_json(&f, &failed)?;
        eprintln!("{} of the --objects left out: see {}", failed.len(), f.display());
        return Ok(Exit::BadInput);
    }
    Ok(Exit::Ok)
}

/// One `--objects` entry imported and given its kitchen slot.
fn real_object(path: &std::path::Path) -> Result<RealObject> {
    let o = import_path(&Request::new(path))?;
    for w in &o.warnings {
        eprintln!("warning: {w}");
    }
    let categories: Vec<_> = o.imported.objects.iter().map(|x| x.object.category).collect();
    let Some(slot) = Slot::of(o.category.as_deref(), &categories) else {
        return Err(Error::invalid(
            path,
            "--objects",
            format!(
                "no kitchen slot for it (category {}): refrigerators, storage furniture, dishwashers, ovens and microwaves are placed",
                o.category.as_deref().unwrap_or("not given")
            ),
        ));
    };
    let objects = o.imported.objects.iter().map(|x| (x.object.clone(), x.joint.clone())).collect();
    RealObject::new(&o.scene, &path.display().to_string(), slot, &o.imported.scene, objects)
        .map_err(|e| Error::invalid(path, "--objects", e))
}
