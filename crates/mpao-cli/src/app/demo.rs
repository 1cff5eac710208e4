//! `mpao demo`: one object of each articulation type from the embedded dataset (the first with
//! a feasible candidate, else the first, shown failing), one recording with a tab per type. The
//! embedded dataset is regenerated in memory (it equals `assets/dataset`, see the tests), so the
//! demo needs no files.

use mpao::args::LiveArgs;
use mpao::inspect::{Inspected, Place, best_candidate, inspect_object};
use mpao::object::{ArticulatedObject, Family};
use mpao::pipeline::{Decode, Decoder};
use mpao::record::{Sink, send_recording};
use mpao::scene::Scene;
use mpao::{Exit, Result};
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The recording file (default recordings/demo.rrd, unless streamed live).
    #[arg(short, long, visible_aliases = ["recording", "save"])]
    out: Option<PathBuf>,
    #[command(flatten)]
    live: LiveArgs,
}

impl Args {
    pub fn config(self) -> Result<Config> {
        let sink = self.live.sink(self.out)?.unwrap_or_else(|| Sink::File("recordings/demo.rrd".into()));
        Ok(Config { sink })
    }
}

pub struct Config {
    pub sink: Sink,
}

pub fn run(c: &Config) -> Result<Exit> {
    let t = Instant::now();
    // The default decoder, as `label` uses it.
    let d = Decode::preset(Decoder::default());
    let robots = d.robots()?;
    let generated: Vec<_> = (0..mpao::generate::DEFAULT_SCENES)
        .map(|i| mpao::generate::generate_scene(mpao::generate::DEFAULT_SEED, i))
        .collect();
    // One collision structure per scene, shared by its objects.
    let scenes: Vec<(Scene, &[ArticulatedObject])> =
        generated.iter().map(|g| Ok((Scene::new(g.mesh.clone())?, g.objects.as_slice()))).collect::<Result<_>>()?;
    let mut shown: Vec<(String, Inspected)> = Vec::new();
    for family in [Family::VerticalHinge, Family::Prismatic, Family::DownHinge, Family::UpHinge] {
        let mut first: Option<Inspected> = None;
        let mut chosen = None;
        'scan: for (sc, objects) in &scenes {
            for obj in objects.iter().filter(|o| o.articulation.family() == family) {
                let x = inspect_object(obj.clone(), sc, &robots, &d, &|l| vec![best_candidate(l)])?;
                if x.plans[0].outcome.success {
                    chosen = Some(x);
                    break 'scan;
                }
                if first.is_none() {
                    first = Some(x);
                }
            }
        }
        if let Some(x) = chosen.or(first) {
            shown.push((family.name().to_string(), x));
        }
    }
    let tabs: Vec<_> = shown
        .iter()
        .map(|(f, x)| {
            let place = Place { name: Some(f.clone()), prefix: format!("{f}/"), title: format!("{f}: {}", x.obj.id) };
            x.tab(0, place, &robots, &d, None)
        })
        .collect();
    let size = send_recording(&c.sink, "mpao-demo", &tabs)?;
    let mut say = super::report_stream(&c.sink);
    let _ = writeln!(say, "{:<16} {:<34} {:>9} {:<18} {:>6}", "type", "object", "candidate", "result", "steps");
    for (f, x) in &shown {
        let p = &x.plans[0];
        let _ = writeln!(
            say,
            "{:<16} {:<34} {:>9} {:<18} {:>6}",
            f,
            x.obj.id,
            p.candidate.index,
            p.outcome.reason_name(),
            p.steps.len()
        );
    }
    let _ = writeln!(say, "{} in {:.1} s", super::sent(&c.sink, size), t.elapsed().as_secs_f64());
    Ok(Exit::Ok)
}
