//! Task files: validating them, showing their trees, serving the API.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use cablebt::plan::SkillSet;
use cablebt::{ApiError, ServerConfig};
use cablebt_core::ValidationError;
use cablebt_core::taskfile::read_task_file;

use super::args::Format;

/// The problems as indented lines under a heading.
pub(crate) fn listing(heading: &str, errors: &[ValidationError]) -> String {
    let mut out = format!("{heading}: {} problem(s)", errors.len());
    for e in errors {
        out.push_str(&format!("\n  {}: {}", e.field, e.problem));
    }
    out
}

/// Which trees a command runs: the tactile ones or the baseline's, and the
/// parameter file.
pub(crate) struct TreeChoice {
    pub(crate) params: Option<PathBuf>,
    pub(crate) no_tactile: bool,
}

impl TreeChoice {
    pub(crate) fn skill_set(&self) -> Result<SkillSet> {
        SkillSet::choose(!self.no_tactile, self.params.as_deref())
            .context("loading the tree library")
    }
}

/// Reads, validates and assembles a task file.
pub(crate) fn plan_file(
    path: &Path,
    trees: &TreeChoice,
) -> Result<(SkillSet, cablebt::plan::Plan, usize)> {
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

pub(crate) fn validate(path: &Path, trees: &TreeChoice) -> Result<()> {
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

pub(crate) fn show_tree(path: &Path, format: Format, trees: &TreeChoice) -> Result<()> {
    let (_, plan, _) = plan_file(path, trees)?;
    let text = match format {
        Format::Text => plan.tree.to_text(),
        Format::Xml => plan.tree.to_xml(),
        Format::Dot => plan.tree.to_dot(),
    };
    print!("{text}");
    Ok(())
}

pub(crate) fn serve(listen: SocketAddr, config_path: Option<&Path>) -> Result<()> {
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
pub(crate) fn read_task(path: &Path) -> Result<cablebt_core::Task> {
    Ok(read_task_file(path)?)
}
