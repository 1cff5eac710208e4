//! Command-line interface: the list of commands and the dispatch. Each command's flags, their
//! checks and its work live in its own file under `app/` (`Args` → `Config` → `run`), so adding
//! a command touches that file and one line here. Exit codes: `mpao::Exit`, one meaning each
//! (docs/commands.md).

use crate::app;
use clap::{Parser, Subcommand};
use mpao::{Exit, Result};

#[derive(Parser, Debug)]
#[command(
    name = "mpao",
    version,
    about = "Motion plans for articulating everyday objects: Franka Panda SeqIK, feasibility labels and Rerun recordings"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// The command line as clap reads it: every command takes negative numbers as values, so
/// `--threads -2` is refused as an invalid value (exit 2, saying why) rather than as an unknown
/// argument `-2`.
pub fn command() -> clap::Command {
    fn negatives(c: clap::Command) -> clap::Command {
        c.allow_negative_numbers(true).mut_subcommands(negatives)
    }
    negatives(<Cli as clap::CommandFactory>::command())
}

/// The parsed command line (clap's own errors and `--help` exit here, as `Cli::parse` does).
pub fn parse() -> Cli {
    use clap::FromArgMatches;
    Cli::from_arg_matches(&command().get_matches()).unwrap_or_else(|e| e.exit())
}

/// `parse` of `args` (the program name first), for tests.
#[cfg(test)]
fn try_parse_from(args: impl IntoIterator<Item = String>) -> std::result::Result<Cli, clap::Error> {
    use clap::FromArgMatches;
    Cli::from_arg_matches(&command().try_get_matches_from(args)?)
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Robot description, kinematics and IK debugging commands.
    #[command(subcommand)]
    Robot(app::robot::RobotCommand),
    /// The demo: one object of each articulation type from the embedded dataset, labeled and
    /// inspected, in one recording (recordings/demo.rrd).
    Demo(app::demo::Args),
    /// A Rerun recording of one object: scene, object, quality report, heat maps of all
    /// candidates and an animated plan (the chosen candidate, or the best).
    Inspect(app::inspect::Args),
    /// A whole dataset in one recording: every scene side by side, objects coloured by state
    /// (solved, unsolved, unlabelled; red: a quality check failed), per-type bar charts and a
    /// table of quality-check failures.
    Overview(app::overview::Args),
    /// Recordings of failure cases of a dataset split for review, with an index.
    Failures(app::failures::Args),
    /// Annotation quality checks of one object in its scene.
    Check(app::check::Config),
    /// Ground-truth labels of all 7040 candidates of one object, or of a dataset split.
    Label(app::label::Args),
    /// One candidate decoded in full: base pose, waypoint and interpolated joints, deviations,
    /// collisions.
    Plan(app::plan::Args),
    /// Check any joint trajectory (a planner's, a network's, a plan file) with the method's
    /// criteria: goal error, deviation from the handle's path, collisions.
    CheckTrajectory(app::check_trajectory::Args),
    /// The classical baseline: RRT-Connect between each object's waypoint IK solutions, its
    /// paths checked with the method's criteria, per type.
    Rrt(app::rrt::Args),
    /// Success rates over Θ per articulation type and failure reason, from a labels folder.
    Stats(app::stats::Config),
    /// Check that every object of a dataset split has labels in DIR (after sharded runs) and
    /// write DIR/index.json.
    Merge(app::merge::Config),
    /// Choose the arm configurations as in the paper: sample 20 random joint vectors, keep the
    /// 10 with the most SeqIK successes over the split.
    ArmConfigs(app::arm_configs::Args),
    /// The paper's "No NN" baseline: each candidate's success rate per articulation type over
    /// a split's labels.
    Prior(app::prior::Config),
    /// A scorer's scores of one object's candidates, in index order.
    Score(app::score::Args),
    /// Decode one object's candidates in a scorer's order until the first feasible plan.
    Search(app::search::Args),
    /// Lift a 2D annotation (face polygon + handle line, `mpao.annotation`) to an `mpao.object`
    /// file with the image's camera and depth image.
    Lift(app::lift::Config),
    /// Import the paper's Scale annotation files: one `mpao.annotation` per face with a handle
    /// (handles matched to faces by containment), a summary; with --cameras the lifted objects;
    /// with --scenes-dict and --scene-dir (the release's camera poses and the HM3D meshes) every
    /// image rendered, every face lifted, parts merged and split: an `mpao.dataset`.
    ImportScale(app::import_scale::Args),
    /// An articulated environment described as URDF (a lab kitchen, a simulator export) as a
    /// one-scene dataset: the scene at the joints' zero, one object with the part's own meshes
    /// per movable joint whose links carry a handle, and import.json with what was left out.
    ImportUrdf(app::import_urdf::Args),
    /// The annotation round trip on a split: true corners and handle projected into view 0 with
    /// pixel noise, lifted, compared with the truth (median errors per type and noise level);
    /// with --decode, drawers decoded from the lift and re-checked against the true drawer.
    LiftEval(app::lift_eval::Args),
    /// Two label folders of a split compared candidate by candidate (e.g. `label --obstacles
    /// depth` against full-scene labels): per type false feasible / false infeasible candidates,
    /// objects solved, and each scorer's search on `--labels` re-checked against `--reference`.
    Compare(app::compare::Args),
    /// Tries each scorer needs on every object of a split: the paper's table and
    /// success-vs-tries curves (JSON, CSV, PNG, recording).
    Eval(app::eval::Args),
    /// RGB-D views of one object in its scene (closed part in place) with the paper's marker
    /// on the handle: PNG + depth .npy per view, and a views.json with the cameras.
    Render(app::render::Config),
    /// Training data for the learned scorer: per object of a split, rendered views as input
    /// tensors (4 × S × S: RGB + depth) and its labels as a 40 × 11 × 16 target, .npy files with
    /// a manifest.
    ExportTraining(app::export_training::Config),
    /// The face and handle detector's training data: rendered views of a split's objects and
    /// the true faces and handles each view shows.
    ExportDetection(app::export_detection::Config),
    /// Faces and handles found in a view by the learned detector: one `mpao.annotation` per
    /// face (with --marker: the one under the paper's marker), ready for `lift`.
    Detect(app::detect::Args),
    /// Generate a procedural dataset of kitchens and bathrooms.
    Generate(app::generate::Config),
}

/// Runs a command; Ok(code) is the exit code of a run that completed.
pub fn run(cli: Cli) -> Result<Exit> {
    match cli.command {
        Command::Robot(a) => app::robot::run(&a.config()?),
        Command::Demo(a) => app::demo::run(&a.config()?),
        Command::Inspect(a) => app::inspect::run(&a.config()?),
        Command::Overview(a) => app::overview::run(&a.config()?),
        Command::Failures(a) => app::failures::run(&a.config()?),
        Command::Check(a) => app::check::run(&a),
        Command::Label(a) => app::label::run(&a.config()?),
        Command::Plan(a) => app::plan::run(&a.config()?),
        Command::CheckTrajectory(a) => app::check_trajectory::run(&a.config()?),
        Command::Rrt(a) => app::rrt::run(&a.config()?),
        Command::Stats(a) => app::stats::run(&a),
        Command::Merge(a) => app::merge::run(&a),
        Command::ArmConfigs(a) => app::arm_configs::run(&a.config()?),
        Command::Prior(a) => app::prior::run(&a),
        Command::Score(a) => app::score::run(&a.config()?),
        Command::Search(a) => app::search::run(&a.config()?),
        Command::Lift(a) => app::lift::run(&a),
        Command::ImportScale(a) => app::import_scale::run(&a.config()?),
        Command::ImportUrdf(a) => app::import_urdf::run(&a.config()?),
        Command::LiftEval(a) => app::lift_eval::run(&a.config()?),
        Command::Compare(a) => app::compare::run(&a.config()?),
        Command::Eval(a) => app::eval::run(&a.config()?),
        Command::Render(a) => app::render::run(&a),
        Command::ExportTraining(a) => app::export_training::run(&a),
        Command::ExportDetection(a) => app::export_detection::run(&a),
        Command::Detect(a) => app::detect::run(&a.config()?),
        Command::Generate(a) => app::generate::run(&a),
    }
}

#[cfg(test)]
#[path = "../../../tests/it/common/book.rs"]
#[allow(dead_code)] // shared with tests/it/book.rs, which uses the rest
mod book;

#[cfg(test)]
mod tests {
    use super::book;

    /// Every `mpao` command in README and the book parses with the real parser: a renamed,
    /// removed or mistyped flag in the docs fails here (whether or not a test runs the block).
    #[test]
    fn every_documented_command_parses() {
        let root = &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap();
        let mut checked = 0;
        let mut bad = Vec::new();
        for file in book::markdown_files(root) {
            for b in book::blocks(&file).iter().filter(|b| b.is_commands()) {
                for args in b.mpao_commands() {
                    checked += 1;
                    let parsed = super::try_parse_from(std::iter::once("mpao".to_string()).chain(args.iter().cloned()));
                    if let Err(e) = parsed
                        && !matches!(
                            e.kind(),
                            clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion
                        )
                    {
                        let why = e.to_string().lines().next().unwrap_or("").to_string();
                        bad.push(format!("{}: mpao {}: {why}", b.at(), args.join(" ")));
                    }
                }
            }
        }
        assert!(checked > 20, "only {checked} documented commands found");
        assert!(bad.is_empty(), "documented commands the CLI does not parse:\n{}", bad.join("\n"));
    }

    /// Every flag and positional argument of every command says what it is in `--help`.
    #[test]
    fn every_argument_has_help() {
        fn walk(c: &clap::Command, path: &str, missing: &mut Vec<String>) {
            let here = format!("{path} {}", c.get_name());
            for a in
                c.get_arguments().filter(|a| !a.is_hide_set() && !matches!(a.get_id().as_str(), "help" | "version"))
            {
                if a.get_help().is_none_or(|h| h.to_string().trim().is_empty()) {
                    missing.push(format!(
                        "{here}: {}",
                        a.get_long().map_or_else(|| a.get_id().to_string(), |l| format!("--{l}"))
                    ));
                }
            }
            for sub in c.get_subcommands() {
                walk(sub, &here, missing);
            }
        }
        let mut missing = Vec::new();
        walk(&super::command(), "", &mut missing);
        assert!(missing.is_empty(), "{} arguments without help:\n{}", missing.len(), missing.join("\n"));
    }
}
