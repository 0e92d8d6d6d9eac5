//! The `cablebt` command line: validate a task file, show its tree, serve the API.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use cablebt::plan::SkillSet;
use cablebt::task_file::{TaskFileError, read_task_file};
use cablebt::{ApiError, ServerConfig};
use cablebt_core::ValidationError;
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
    },
    /// Behaviour trees of tasks.
    Tree {
        #[command(subcommand)]
        command: TreeCommand,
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
    },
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
        Command::Validate { task } => validate(&task),
        Command::Tree {
            command: TreeCommand::Show { task, format },
        } => show_tree(&task, format),
        Command::Serve { listen, config } => serve(listen, config.as_deref()),
    };
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// The problems as indented lines under a heading.
fn listing(heading: &str, errors: &[ValidationError]) -> String {
    let mut out = format!("{heading}: {} problem(s)", errors.len());
    for e in errors {
        out.push_str(&format!("\n  {}: {}", e.field, e.problem));
    }
    out
}

/// Reads, validates and assembles a task file.
fn plan_file(path: &Path) -> Result<(SkillSet, cablebt::plan::Plan, usize)> {
    let task = match read_task_file(path) {
        Ok(task) => task,
        Err(TaskFileError::Invalid { errors, .. }) => {
            bail!(listing(&format!("{} is invalid", path.display()), &errors))
        }
        Err(e) => return Err(e.into()),
    };
    let skills = SkillSet::standard().context("loading the tree library")?;
    match skills.plan(&task) {
        Ok(plan) => Ok((skills, plan, task.route.len())),
        Err(ApiError::InvalidTask { errors }) => {
            bail!(listing(&format!("{} is invalid", path.display()), &errors))
        }
        Err(e) => Err(e).with_context(|| format!("{}", path.display())),
    }
}

fn validate(path: &Path) -> Result<()> {
    let (_, plan, fixtures) = plan_file(path)?;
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

fn show_tree(path: &Path, format: Format) -> Result<()> {
    let (_, plan, _) = plan_file(path)?;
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
