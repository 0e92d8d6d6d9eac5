//! The command line's arguments (clap).

use std::net::SocketAddr;
use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};

/// A behaviour-tree skill server for tactile cable routing and assembly.
#[derive(Debug, Parser)]
#[command(name = "cablebt", version, about)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Debug, Subcommand)]
pub(crate) enum Command {
    /// Checks a task file (proto3 JSON of cablebt.v1.Task) and assembles its tree,
    /// without moving anything. Exits 1 listing every problem, by field path.
    Validate {
        /// The task file.
        task: PathBuf,
        /// The trees' parameter file (TOML); the shipped trees/params.toml by default.
        #[arg(long)]
        params: Option<PathBuf>,
        /// Check against the baseline's trees without tactile sensing (trees/baseline/).
        #[arg(long)]
        no_tactile: bool,
    },
    /// Behaviour trees of tasks.
    Tree {
        #[command(subcommand)]
        command: TreeCommand,
    },
    /// Runs a task on the built-in simulated cell, in this process, and has the
    /// simulator's referee judge the final physical state.
    Run {
        /// The task file.
        task: PathBuf,
        /// The physical board (a task file); the task's own fixtures by default.
        #[arg(long)]
        board: Option<PathBuf>,
        /// The trial's seed: fixture placement, calibration, cable, noise.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Tactile state from the perception on GelSight frames, or the
        /// simulator's ground truth (an oracle, for debugging only).
        #[arg(long, value_enum, default_value_t = Touch::Perception)]
        touch: Touch,
        /// The paper's baseline: no tactile sensing on the cell, the open-loop
        /// trees of trees/baseline/.
        #[arg(long, conflicts_with = "touch")]
        no_tactile: bool,
        /// The trees' parameter file (TOML); the shipped trees/params.toml by default.
        #[arg(long)]
        params: Option<PathBuf>,
        /// Control loop rate, Hz.
        #[arg(long, default_value_t = 250.0)]
        rate_hz: f64,
        /// Aborts a run still going after this much simulated time, s.
        #[arg(long, default_value_t = 300.0)]
        max_duration_s: f64,
        /// Print every node status transition, not only the primitives.
        #[arg(long)]
        verbose: bool,
        /// Also write the simulator's recorded physical history (one JSON
        /// snapshot a line: time, cable centreline, plug, TCP, gripper, pad
        /// contact) to this file, for plotting what happened.
        #[arg(long)]
        history_json: Option<PathBuf>,
    },
    /// The simulator.
    Sim {
        #[command(subcommand)]
        command: SimCommand,
    },
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        command: BenchCommand,
    },
    /// Tactile perception.
    Tactile {
        #[command(subcommand)]
        command: TactileCommand,
    },
    /// The cell's devices.
    Hw {
        #[command(subcommand)]
        command: HwCommand,
    },
    /// Parses a scene folder (scene.json and the clouds without and with the
    /// cable, as `sim render` writes them) into a task; prints it as proto3 JSON.
    Parse {
        /// The scene folder.
        #[arg(long)]
        scene: PathBuf,
        /// The task's board id; the folder's name by default.
        #[arg(long)]
        board_id: Option<String>,
        /// Also draw what was found (detections, the traced cable) into this PNG.
        #[arg(long)]
        debug_png: Option<PathBuf>,
    },
    /// The main job in one command: a server on the simulated cell in this
    /// process, the example board submitted over gRPC, a progress bar per
    /// primitive, the result and the referee's verdict.
    Demo {
        /// The simulated trial's seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Serves the cablebt.v1.SkillServer gRPC API, with health and reflection.
    Serve {
        /// Address to listen on.
        #[arg(long, default_value = "127.0.0.1:50051")]
        listen: SocketAddr,
        /// Server configuration (JSON: backend, control loop); defaults without.
        #[arg(long)]
        config: Option<PathBuf>,
    },
}

#[derive(Debug, Subcommand)]
pub(crate) enum HwCommand {
    /// Connects to each device the configuration names and prints its state,
    /// one line a device; exits 1 if any failed. Moves nothing, starts no
    /// program on the arm.
    Probe {
        /// Server configuration (JSON); the default (simulated) cell without.
        #[arg(long)]
        config: Option<PathBuf>,
    },
}

#[derive(Debug, Subcommand)]
pub(crate) enum TreeCommand {
    /// Prints the tree a task file assembles into.
    Show {
        /// The task file.
        task: PathBuf,
        /// Output format.
        #[arg(long, value_enum, default_value_t = Format::Text)]
        format: Format,
        /// The trees' parameter file (TOML); the shipped trees/params.toml by default.
        #[arg(long)]
        params: Option<PathBuf>,
        /// The baseline's tree without tactile sensing (trees/baseline/).
        #[arg(long)]
        no_tactile: bool,
    },
    /// Follows an execution's tree live in the terminal: node statuses, the
    /// current primitive and fixture, progress and a tactile readout. q quits.
    Watch {
        /// The execution; the running one, else the newest, by default.
        execution: Option<String>,
        /// How to reach the server.
        #[command(flatten)]
        client: crate::cli::watch::ClientArgs,
    },
}

#[derive(Debug, Subcommand)]
pub(crate) enum SimCommand {
    /// Renders a board's scene: the point clouds without the cable and with the
    /// cable routed as the goal, scene.json, and a PNG top view.
    Render {
        /// The board's task file.
        board: PathBuf,
        /// The trial's seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output folder (created).
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Debug, Subcommand)]
pub(crate) enum BenchCommand {
    /// The simulator's real-time factor on one core: a whole 6-fixture scenario
    /// with every sensor rendering, median over runs.
    Sim {
        /// The board (a task file); the first 6-fixture board in boards/ by default.
        #[arg(long)]
        board: Option<PathBuf>,
        /// The trial's seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Simulated seconds a run (30 s: five grasp-and-carry cycles).
        #[arg(long, default_value_t = 30.0)]
        sim_seconds: f64,
        /// Runs, one a scenario drawn from seeds `seed`, `seed + 1`, ...; the
        /// median is reported.
        #[arg(long, default_value_t = 5)]
        runs: usize,
        /// Also write the report as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Table I: each primitive on its own trial setup (fixture poses drawn per
    /// trial, the cable as the previous primitive would leave it), judged by
    /// the referee after release.
    Primitives {
        #[command(flatten)]
        sweep: SweepArgs,
        /// Only these rows (follow, pivot, slot, insert; comma separated).
        #[arg(long, value_delimiter = ',')]
        rows: Vec<String>,
    },
    /// Table II: every board file in a folder end to end, judged by the
    /// referee after release, failures by mode A to D.
    Pipeline {
        /// The folder of board files (task JSON).
        #[arg(long, default_value = "boards")]
        boards: PathBuf,
        /// `gt` runs each board's own task; `vision` renders the trial's
        /// scene, parses it and runs the parsed task on the true board.
        #[arg(long, default_value = "gt")]
        mode: cablebt::bench::pipeline::PipelineMode,
        #[command(flatten)]
        sweep: SweepArgs,
    },
    /// Joins the JSON reports of shards of one sweep into its table.
    Merge {
        /// The shards' reports.
        #[arg(required = true)]
        reports: Vec<PathBuf>,
        /// Also write the merged report as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// The behaviour-tree runtime's own cost: a task's whole tree ticked on the
    /// simulated cell, each tick's time less the time inside device calls
    /// (p50, p99, max).
    Tick {
        /// The task file.
        #[arg(default_value = "examples/task.json")]
        task: PathBuf,
        /// The trial's seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Control loop rate, Hz.
        #[arg(long, default_value_t = 250.0)]
        rate_hz: f64,
        /// Stops after this much simulated time, s.
        #[arg(long, default_value_t = 300.0)]
        max_sim_s: f64,
        /// Also write the figures as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
    },
}

/// What the Table I and Table II sweeps share.
#[derive(Debug, clap::Args)]
pub(crate) struct SweepArgs {
    /// Trials a row.
    #[arg(long)]
    pub(crate) trials: usize,
    /// The baseline without tactile sensing: the open-loop trees, and no
    /// tactile source on the rig.
    #[arg(long)]
    pub(crate) no_tactile: bool,
    /// The sweep's base seed (trial i of every row has seed + i).
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Also write the report (rows and every trial) as JSON here.
    #[arg(long)]
    pub(crate) json: Option<PathBuf>,
    /// Run only shard K of N (trial i of the sweep runs in shard i mod N).
    #[arg(long, default_value = "0/1")]
    pub(crate) shard: cablebt::bench::Shard,
    /// Trials run at once; every core by default.
    #[arg(long)]
    pub(crate) threads: Option<usize>,
    /// Aborts a trial still going after this much simulated time, s.
    #[arg(long, default_value_t = 300.0)]
    pub(crate) max_sim_s: f64,
    /// The trees' parameter file (TOML); the shipped trees/params.toml by default.
    #[arg(long)]
    pub(crate) params: Option<PathBuf>,
    /// Writes each trial's trace here: ROW-seedS.log (node transitions, the
    /// referee's reason) and ROW-seedS.jsonl (the simulator's snapshots).
    #[arg(long)]
    pub(crate) trace_dir: Option<PathBuf>,
}

#[derive(Debug, Subcommand)]
pub(crate) enum TactileCommand {
    /// Runs the perception on GelSight frames (a PNG, or a folder of PNGs in name
    /// order), draws what it sees and prints each state as JSON.
    View {
        /// A frame, or a folder of frames.
        frames: PathBuf,
        /// The no-contact reference frame; the calibration's by default.
        #[arg(long)]
        reference: Option<PathBuf>,
        /// A calibration file; the simulated sensor's calibration by default.
        #[arg(long)]
        calibration: Option<PathBuf>,
        /// Output image (one frame) or folder (several).
        #[arg(long)]
        out: PathBuf,
    },
    /// Calibrates a sensor (the simulated GelSight) and writes the calibration file.
    Calibrate {
        /// The simulated sensor's seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Where to write the calibration (JSON).
        #[arg(long)]
        out: PathBuf,
    },
    /// The conditions' thresholds from a calibration run on the simulated
    /// cell's perception: quiet episodes scripted as the trees hold and move
    /// the cable (close to the grip force, hold; loosen, hold, slide along;
    /// grip again, lift, hold), each signal's per-episode peak over the
    /// contexts the trees read it in, threshold = quantile x margin,
    /// false-trigger rate on held-out episodes; then each threshold of the
    /// trees' parameter file checked on the held-out episodes. Exits non-zero
    /// when an episode does not run through or a calibrated threshold fails
    /// the 2 % rule (and, with --strict-params, when a tree's threshold does).
    Thresholds {
        /// Calibration episodes (as many again are held out).
        #[arg(long, default_value_t = 50)]
        episodes: usize,
        /// Seed of the first calibration episode (held out: seed + 1000000 on).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The board (a task file); the reference board by default.
        #[arg(long)]
        board: Option<PathBuf>,
        /// Quantile of the calibration peaks the threshold starts from (1: the
        /// largest).
        #[arg(long, default_value_t = 1.0)]
        quantile: f64,
        /// Factor on that quantile.
        #[arg(long, default_value_t = 1.5)]
        margin: f64,
        /// The trees' parameter file (TOML) whose thresholds are checked; the
        /// shipped trees/params.toml by default.
        #[arg(long)]
        params: Option<PathBuf>,
        /// Also exit non-zero when a tree's threshold fails the 2 % rule.
        #[arg(long)]
        strict_params: bool,
        /// Also write the thresholds (keyed by signal), the parameter checks
        /// and the episodes as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
    },
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub(crate) enum Touch {
    /// Perception on the GelSight frames.
    Perception,
    /// The simulator's ground truth (oracle).
    GroundTruth,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub(crate) enum Format {
    /// Indented text, one node a line.
    Text,
    /// BehaviorTree.CPP v4 XML (opens in Groot2).
    Xml,
    /// Graphviz DOT.
    Dot,
}
