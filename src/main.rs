//! The `cablebt` command line: validate a task file, show its tree, serve the API.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use cablebt::plan::SkillSet;
use cablebt::{ApiError, ServerConfig};
use cablebt_core::ValidationError;
use cablebt_core::taskfile::read_task_file;
use clap::{Parser, Subcommand, ValueEnum};

/// A behaviour-tree skill server for tactile cable routing and assembly.
#[derive(Debug, Parser)]
#[command(name = "cablebt", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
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
enum TreeCommand {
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
}

#[derive(Debug, Subcommand)]
enum SimCommand {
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
enum BenchCommand {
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
struct SweepArgs {
    /// Trials a row.
    #[arg(long)]
    trials: usize,
    /// The baseline without tactile sensing: the open-loop trees, and no
    /// tactile source on the rig.
    #[arg(long)]
    no_tactile: bool,
    /// The sweep's base seed (trial i of every row has seed + i).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Also write the report (rows and every trial) as JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Run only shard K of N (trial i of the sweep runs in shard i mod N).
    #[arg(long, default_value = "0/1")]
    shard: cablebt::bench::Shard,
    /// Trials run at once; every core by default.
    #[arg(long)]
    threads: Option<usize>,
    /// Aborts a trial still going after this much simulated time, s.
    #[arg(long, default_value_t = 300.0)]
    max_sim_s: f64,
    /// The trees' parameter file (TOML); the shipped trees/params.toml by default.
    #[arg(long)]
    params: Option<PathBuf>,
}

#[derive(Debug, Subcommand)]
enum TactileCommand {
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
    /// cell's perception: quiet episodes (grasp at the clamp exit, hold, slide
    /// with a light grip, lift into free air), each signal's per-episode peak,
    /// threshold = quantile x margin, false-trigger rate on held-out episodes.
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
        /// Quantile of the calibration peaks the threshold starts from.
        #[arg(long, default_value_t = 0.95)]
        quantile: f64,
        /// Factor on that quantile.
        #[arg(long, default_value_t = 1.5)]
        margin: f64,
        /// Also write the thresholds (keyed by signal) and the episodes as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
    },
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Touch {
    /// Perception on the GelSight frames.
    Perception,
    /// The simulator's ground truth (oracle).
    GroundTruth,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum Format {
    /// Indented text, one node a line.
    Text,
    /// BehaviorTree.CPP v4 XML (opens in Groot2).
    Xml,
    /// Graphviz DOT.
    Dot,
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_writer(std::io::stderr)
        .init();
    let outcome = match Cli::parse().command {
        Command::Validate {
            task,
            params,
            no_tactile,
        } => validate(&task, &TreeChoice { params, no_tactile }),
        Command::Tree {
            command:
                TreeCommand::Show {
                    task,
                    format,
                    params,
                    no_tactile,
                },
        } => show_tree(&task, format, &TreeChoice { params, no_tactile }),
        Command::Serve { listen, config } => serve(listen, config.as_deref()),
        Command::Run {
            task,
            board,
            seed,
            touch,
            no_tactile,
            params,
            rate_hz,
            max_duration_s,
            verbose,
        } => run(RunArgs {
            task,
            board,
            seed,
            touch,
            trees: TreeChoice { params, no_tactile },
            rate_hz,
            max_duration_s,
            verbose,
        }),
        Command::Sim {
            command: SimCommand::Render { board, seed, out },
        } => sim_render(&board, seed, &out),
        Command::Bench {
            command:
                BenchCommand::Sim {
                    board,
                    seed,
                    sim_seconds,
                    runs,
                    json,
                },
        } => bench_sim(board.as_deref(), seed, sim_seconds, runs, json.as_deref()),
        Command::Bench {
            command:
                BenchCommand::Tick {
                    task,
                    seed,
                    rate_hz,
                    max_sim_s,
                    json,
                },
        } => bench_tick(&task, seed, rate_hz, max_sim_s, json.as_deref()),
        Command::Bench {
            command: BenchCommand::Primitives { sweep, rows },
        } => bench_primitives(&sweep, &rows),
        Command::Bench {
            command: BenchCommand::Pipeline { boards, sweep },
        } => bench_pipeline(&boards, &sweep),
        Command::Bench {
            command: BenchCommand::Merge { reports, json },
        } => bench_merge(&reports, json.as_deref()),
        Command::Tactile {
            command:
                TactileCommand::View {
                    frames,
                    reference,
                    calibration,
                    out,
                },
        } => tactile_view(&frames, reference.as_deref(), calibration.as_deref(), &out),
        Command::Tactile {
            command: TactileCommand::Calibrate { seed, out },
        } => tactile_calibrate(seed, &out),
        Command::Tactile {
            command:
                TactileCommand::Thresholds {
                    episodes,
                    seed,
                    board,
                    quantile,
                    margin,
                    json,
                },
        } => tactile_thresholds(
            board.as_deref(),
            cablebt_tactile_bench::thresholds::ThresholdOptions {
                episodes,
                seed,
                quantile,
                margin,
            },
            json.as_deref(),
        ),
    };
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", error_text(&e));
            ExitCode::FAILURE
        }
    }
}

/// An error and its causes on one line, leaving out a cause whose text the
/// message before it already includes (library errors that both show and
/// chain their source).
fn error_text(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let part = cause.to_string();
        if text.contains(&part) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&part);
    }
    text
}

/// The problems as indented lines under a heading.
fn listing(heading: &str, errors: &[ValidationError]) -> String {
    let mut out = format!("{heading}: {} problem(s)", errors.len());
    for e in errors {
        out.push_str(&format!("\n  {}: {}", e.field, e.problem));
    }
    out
}

/// Which trees a command runs: the tactile ones or the baseline's, and the
/// parameter file.
struct TreeChoice {
    params: Option<PathBuf>,
    no_tactile: bool,
}

impl TreeChoice {
    fn skill_set(&self) -> Result<SkillSet> {
        SkillSet::choose(!self.no_tactile, self.params.as_deref())
            .context("loading the tree library")
    }
}

/// Reads, validates and assembles a task file.
fn plan_file(path: &Path, trees: &TreeChoice) -> Result<(SkillSet, cablebt::plan::Plan, usize)> {
    let task = read_task_file(path)?;
    let skills = trees.skill_set()?;
    match skills.plan(&task) {
        Ok(plan) => Ok((skills, plan, task.route.len())),
        Err(ApiError::InvalidTask { errors }) => {
            bail!(listing(&format!("{} is invalid", path.display()), &errors))
        }
        Err(e) => Err(e).with_context(|| format!("{}", path.display())),
    }
}

fn validate(path: &Path, trees: &TreeChoice) -> Result<()> {
    let (_, plan, fixtures) = plan_file(path, trees)?;
    println!(
        "{}: valid: {fixtures} fixtures, {} primitives, {} tree nodes; the cable path needs \
         at least {:.3} m of the {:.2} m cable",
        path.display(),
        plan.primitive_count(),
        plan.nodes.len(),
        plan.cable_path_lower_bound_m,
        cablebt_core::spec::cable::LENGTH_M,
    );
    Ok(())
}

fn show_tree(path: &Path, format: Format, trees: &TreeChoice) -> Result<()> {
    let (_, plan, _) = plan_file(path, trees)?;
    let text = match format {
        Format::Text => plan.tree.to_text(),
        Format::Xml => plan.tree.to_xml(),
        Format::Dot => plan.tree.to_dot(),
    };
    print!("{text}");
    Ok(())
}

fn serve(listen: SocketAddr, config_path: Option<&Path>) -> Result<()> {
    let config = match config_path {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            ServerConfig::from_json(&text).with_context(|| format!("parsing {}", path.display()))?
        }
        None => ServerConfig::default(),
    };
    let runtime = tokio::runtime::Runtime::new().context("starting the async runtime")?;
    runtime.block_on(async {
        let listener = tokio::net::TcpListener::bind(listen)
            .await
            .with_context(|| format!("listening on {listen}"))?;
        let shutdown = async {
            if let Err(e) = tokio::signal::ctrl_c().await {
                tracing::error!("cannot wait for Ctrl-C: {e}");
                std::future::pending::<()>().await;
            }
        };
        cablebt::server::run(listener, config, shutdown)
            .await
            .context("serving")
    })
}

/// Reads a task file; a malformed one is refused naming the field.
fn read_task(path: &Path) -> Result<cablebt_core::Task> {
    Ok(read_task_file(path)?)
}

/// A line above the progress bar, or on stdout when the bar is hidden (not a terminal).
fn say(bar: &indicatif::ProgressBar, line: String) {
    if bar.is_hidden() {
        println!("{line}");
    } else {
        bar.println(line);
    }
}

struct RunArgs {
    task: PathBuf,
    board: Option<PathBuf>,
    seed: u64,
    touch: Touch,
    trees: TreeChoice,
    rate_hz: f64,
    max_duration_s: f64,
    verbose: bool,
}

fn run(args: RunArgs) -> Result<()> {
    use cablebt::events::EventKind;
    let task = read_task(&args.task)?;
    let board = match &args.board {
        Some(path) => read_task(path)?,
        None => task.clone(),
    };
    let control = cablebt::ControlConfig {
        rate_hz: args.rate_hz,
        realtime: false,
        max_duration_s: args.max_duration_s,
    };
    ServerConfig {
        control,
        ..ServerConfig::default()
    }
    .check()?;
    let options = cablebt::run::SimRunOptions {
        board,
        seed: args.seed,
        touch: match args.touch {
            _ if args.trees.no_tactile => cablebt::simulation::TouchSource::None,
            Touch::Perception => cablebt::simulation::TouchSource::Perception,
            Touch::GroundTruth => cablebt::simulation::TouchSource::GroundTruth,
        },
        control,
    };
    let skills = args.trees.skill_set()?;
    println!(
        "running {} ({} fixtures) on the simulated cell, seed {}, {}",
        args.task.display(),
        task.route.len(),
        args.seed,
        if args.trees.no_tactile {
            "baseline without tactile sensing (trees/baseline/)"
        } else {
            "tactile primitives"
        }
    );
    let bar = indicatif::ProgressBar::new(task.route.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} primitives  {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let started = std::time::Instant::now();
    let outcome =
        cablebt::run::run_on_sim_with(&task, &options, skills, |event| match &event.kind {
            EventKind::PrimitiveStarted { primitive } => {
                bar.set_message(format!(
                    "t = {:6.2} s  {} {}",
                    event.time_s, primitive.primitive, primitive.fixture_id
                ));
            }
            EventKind::PrimitiveFinished {
                primitive,
                status,
                detail,
            } => {
                say(
                    &bar,
                    format!(
                        "t = {:7.2} s  {:<6} {:<12} {:?}{}",
                        event.time_s,
                        primitive.primitive,
                        primitive.fixture_id,
                        status,
                        detail
                            .as_deref()
                            .map(|d| format!(": {d}"))
                            .unwrap_or_default()
                    ),
                );
                bar.inc(1);
            }
            EventKind::NodeStatus {
                name,
                previous,
                status,
                detail,
                ..
            } if args.verbose => say(
                &bar,
                format!(
                    "t = {:7.2} s    {name}: {previous:?} -> {status:?}{}",
                    event.time_s,
                    detail
                        .as_deref()
                        .map(|d| format!(" ({d})"))
                        .unwrap_or_default()
                ),
            ),
            _ => {}
        })?;
    bar.finish_and_clear();
    let execution = &outcome.execution;
    println!(
        "execution {}: {} after {:.2} s simulated ({} ticks, {:.1} s wall){}",
        execution.id,
        execution.state,
        execution.elapsed_s,
        execution.tick_count,
        started.elapsed().as_secs_f64(),
        execution
            .failure_reason
            .as_deref()
            .map(|r| format!(": {r}"))
            .unwrap_or_default()
    );
    match &outcome.release {
        Ok(r) => println!(
            "release: fingers opened to {:.1} mm, lifted {:.1} mm, settled at t = {:.2} s{}",
            r.opened_to_m * 1e3,
            r.lifted_m * 1e3,
            r.settled_at_s,
            if r.notes.is_empty() {
                String::new()
            } else {
                format!(" ({})", r.notes.join("; "))
            }
        ),
        Err(e) => println!("release: failed: {e}"),
    }
    println!(
        "referee (physical state only, {} recorded snapshots):",
        outcome.history_len
    );
    for fixture in &outcome.verdict.per_fixture {
        let held = fixture
            .first_held_s
            .map(|t| format!("held from t = {t:.2} s"))
            .unwrap_or_else(|| "never held".into());
        let at = fixture
            .at_arc_m
            .map(|s| format!(" at {s:.3} m"))
            .unwrap_or_default();
        println!(
            "  {:<12} {:<9} {}{at:<10} {held:<22} {}",
            fixture.id,
            fixture.kind.name(),
            if fixture.holds { "holds" } else { "no   " },
            fixture.detail
        );
    }
    match (&outcome.verdict.not_judged, &outcome.verdict.failure) {
        (Some(why), _) => println!("task: NOT JUDGED: {why}"),
        (None, None) => println!("task: SUCCESS"),
        (None, Some((mode, reason))) => {
            println!("task: FAILED, mode {}: {reason}", mode.letter())
        }
    }
    Ok(())
}

fn sim_render(board: &Path, seed: u64, out: &Path) -> Result<()> {
    let task = read_task(board)?;
    let report = cablebt_sim::sensors::render::render_scene(&task, seed, out)
        .with_context(|| format!("rendering {} into {}", board.display(), out.display()))?;
    println!(
        "{}: {} points without the cable, {} with it (slack {:.3} m)",
        report.scene_json.display(),
        report.empty_points,
        report.goal_points,
        report.slack_m
    );
    println!("top view: {}", report.top_view_png.display());
    Ok(())
}

/// The first board in boards/ with six fixtures between START and CONNECTOR.
fn default_bench_board() -> Result<PathBuf> {
    let dir = PathBuf::from("boards");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    paths.sort();
    for path in paths {
        if read_task(&path).is_ok_and(|t| t.route.len() == 8) {
            return Ok(path);
        }
    }
    bail!(
        "no board in {} has 6 fixtures between START and CONNECTOR; pass --board",
        dir.display()
    )
}

fn bench_tick(
    path: &Path,
    seed: u64,
    rate_hz: f64,
    max_sim_s: f64,
    json: Option<&Path>,
) -> Result<()> {
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        bail!("--rate-hz must be a positive number, not {rate_hz}");
    }
    if !(max_sim_s.is_finite() && max_sim_s > 0.0) {
        bail!("--max-sim-s must be a positive number, not {max_sim_s}");
    }
    let task = read_task(path)?;
    let progress = indicatif::ProgressBar::new_spinner();
    progress.set_message(format!("ticking {} at {rate_hz} Hz", path.display()));
    progress.enable_steady_tick(std::time::Duration::from_millis(200));
    let cost = cablebt::tick_cost::measure(
        &task,
        &task,
        seed,
        cablebt::simulation::TouchSource::Perception,
        rate_hz,
        max_sim_s,
    )?;
    progress.finish_and_clear();
    println!(
        "bench tick: {} ({} nodes), seed {seed}: {} ticks over {:.1} s simulated, tree ended {}",
        path.display(),
        cost.nodes,
        cost.ticks,
        cost.sim_time_s,
        cost.status
    );
    println!(
        "  tick cost without device calls: p50 {:.2} us, p99 {:.2} us, max {:.1} us (target p99 < 10 us)",
        cost.p50_us, cost.p99_us, cost.max_us
    );
    println!(
        "  device calls a tick: median {} taking {:.1} us",
        cost.median_device_calls, cost.median_device_us
    );
    if let Some(out) = json {
        std::fs::write(out, serde_json::to_string_pretty(&cost)?)
            .with_context(|| format!("writing {}", out.display()))?;
    }
    Ok(())
}

fn bench_sim(
    board: Option<&Path>,
    seed: u64,
    sim_seconds: f64,
    runs: usize,
    json: Option<&Path>,
) -> Result<()> {
    let path = match board {
        Some(path) => path.to_path_buf(),
        None => default_bench_board()?,
    };
    let task = read_task(&path)?;
    if !(sim_seconds.is_finite() && sim_seconds > 0.0) {
        bail!("--sim-seconds must be a positive number, not {sim_seconds}");
    }
    println!(
        "bench sim: {} ({} fixtures between START and CONNECTOR), seeds {seed}..{}, \
         {sim_seconds} s simulated a run",
        path.display(),
        task.route.len().saturating_sub(2),
        seed.wrapping_add(runs.max(1) as u64 - 1)
    );
    let progress = indicatif::ProgressBar::new_spinner();
    progress.set_message(format!("{runs} run(s) of {sim_seconds} s"));
    progress.enable_steady_tick(std::time::Duration::from_millis(200));
    let report = cablebt_sim::bench::real_time_factor(&task, seed, sim_seconds, runs.max(1));
    progress.finish_and_clear();
    let clock = if report.factor_from_cpu_time {
        "thread CPU time"
    } else {
        "wall clock"
    };
    for run in &report.runs {
        println!(
            "  seed {:>3}: {:5.1}x ({clock}), {:5.1}x wall; {} grasps held, {} missed, {} protective stops, \
             {} tactile frames, {} clouds ({:.2} s), asleep {:.0} %",
            run.seed,
            run.real_time_factor,
            run.wall_real_time_factor,
            run.grasps,
            run.failed_grasps,
            run.protective_stops,
            run.tactile_frames,
            run.camera_captures,
            run.camera_wall_s,
            100.0 * run.mean_asleep_fraction
        );
    }
    println!(
        "real-time factor {:.1} (median of {} runs, {clock}), {:.1} by the wall clock; \
         {} s simulated a run in steps of {} s x {} substeps, {} segments",
        report.real_time_factor,
        report.runs.len(),
        report.wall_real_time_factor,
        report.sim_seconds,
        report.dt_s,
        report.substeps,
        report.segments,
    );
    if let Some(json) = json {
        let text = serde_json::to_string_pretty(&report)?;
        std::fs::write(json, text).with_context(|| format!("writing {}", json.display()))?;
        println!("report: {}", json.display());
    }
    Ok(())
}

fn bench_run(sweep: &SweepArgs) -> Result<cablebt::bench::BenchRun> {
    if sweep.trials == 0 {
        bail!("--trials must be at least 1");
    }
    if !(sweep.max_sim_s.is_finite() && sweep.max_sim_s > 0.0) {
        bail!(
            "--max-sim-s must be a positive number, not {}",
            sweep.max_sim_s
        );
    }
    let mut run = cablebt::bench::BenchRun::new(sweep.seed, sweep.trials, !sweep.no_tactile);
    run.shard = sweep.shard;
    if let Some(threads) = sweep.threads {
        if threads == 0 {
            bail!("--threads must be at least 1");
        }
        run.threads = threads;
    }
    run.control.max_duration_s = sweep.max_sim_s;
    if let Some(params) = &sweep.params {
        // Refused once here, naming the key, rather than in every trial.
        SkillSet::choose(!sweep.no_tactile, Some(params))?;
        run.params = Some(params.clone());
    }
    Ok(run)
}

/// Prints a report's table (and writes its JSON when asked).
fn print_report(report: &cablebt::bench::Report, json: Option<&Path>) -> Result<()> {
    println!(
        "bench {}: seed {}, {} trial(s) a row, {} tactile, shard(s) {:?} of {}, {:.1} s wall",
        report.benchmark,
        report.seed,
        report.trials_per_row,
        if report.tactile { "with" } else { "without" },
        report.shards,
        report.shard_count,
        report.wall_time_s
    );
    print!("{}", report.to_markdown());
    if let Some(out) = json {
        std::fs::write(out, serde_json::to_string_pretty(report)?)
            .with_context(|| format!("writing {}", out.display()))?;
        println!("report: {}", out.display());
    }
    Ok(())
}

fn bench_primitives(sweep: &SweepArgs, rows: &[String]) -> Result<()> {
    let run = bench_run(sweep)?;
    let report = cablebt::bench::primitives::run(&run, rows)?;
    print_report(&report, sweep.json.as_deref())
}

fn bench_pipeline(boards: &Path, sweep: &SweepArgs) -> Result<()> {
    let run = bench_run(sweep)?;
    let report = cablebt::bench::pipeline::run(&run, boards)?;
    print_report(&report, sweep.json.as_deref())
}

fn bench_merge(paths: &[PathBuf], json: Option<&Path>) -> Result<()> {
    let mut reports = Vec::new();
    for path in paths {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let report: cablebt::bench::Report = serde_json::from_str(&text)
            .with_context(|| format!("{}: not a bench report", path.display()))?;
        reports.push(report);
    }
    let merged = cablebt::bench::Report::merge(reports)?;
    print_report(&merged, json)
}

fn tactile_view(
    frames: &Path,
    reference: Option<&Path>,
    calibration: Option<&Path>,
    out: &Path,
) -> Result<()> {
    let calibration = match calibration {
        Some(path) => cablebt_tactile::Calibration::load(path)
            .with_context(|| format!("loading {}", path.display()))?,
        None => cablebt_tactile_bench::calibrate_simulated(1)
            .context("calibrating the simulated sensor")?,
    };
    let paths = cablebt_tactile::frame_paths(frames)
        .with_context(|| format!("reading {}", frames.display()))?;
    let states = cablebt_tactile::view_frames(&paths, reference, &calibration, out)
        .with_context(|| format!("viewing {}", frames.display()))?;
    for state in states {
        println!("{}", serde_json::to_string(&state)?);
    }
    Ok(())
}

fn tactile_calibrate(seed: u64, out: &Path) -> Result<()> {
    let calibration = cablebt_tactile_bench::calibrate_simulated(seed)
        .context("calibrating the simulated sensor")?;
    calibration
        .save(out)
        .with_context(|| format!("writing {}", out.display()))?;
    println!(
        "calibration of the simulated GelSight (seed {seed}): {}",
        out.display()
    );
    Ok(())
}

fn tactile_thresholds(
    board: Option<&Path>,
    options: cablebt_tactile_bench::thresholds::ThresholdOptions,
    json: Option<&Path>,
) -> Result<()> {
    let task = match board {
        Some(path) => read_task_file(path)?,
        None => cablebt_sim::scenario::reference_task(),
    };
    let bar = indicatif::ProgressBar::new(2 * options.episodes as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} episodes  {elapsed} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let report = cablebt_tactile_bench::thresholds::calibrate_thresholds(&task, &options, &|e| {
        bar.inc(1);
        if !e.valid {
            bar.set_message(format!("seed {} did not run through", e.seed));
        }
    })
    .context("the threshold calibration run")?;
    bar.finish_and_clear();
    print!("{}", report.table());
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&report)?;
        std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    if !report.all_pass() {
        bail!("a threshold's false-trigger rate on the held-out episodes is 2 % or more");
    }
    Ok(())
}
