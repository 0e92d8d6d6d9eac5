//! The `cablebt` command line: validate a task file, show its tree, serve the API.

use std::process::ExitCode;

use clap::Parser;

mod cli;

use cli::args::*;
use cli::bench::*;
use cli::hw::*;
use cli::run::*;
use cli::tactile::*;
use cli::tasks::*;
use cli::vision::parse;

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
        Command::Tree {
            command: TreeCommand::Watch { execution, client },
        } => cli::watch::watch(&client, execution),
        Command::Serve { listen, config } => serve(listen, config.as_deref()),
        Command::Hw {
            command: HwCommand::Probe { config },
        } => hw_probe(config.as_deref()),
        Command::Parse {
            scene,
            board_id,
            debug_png,
        } => parse(&scene, board_id.as_deref(), debug_png.as_deref()),
        Command::Demo { seed } => cli::demo::demo(seed),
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
            history_json,
        } => run(RunArgs {
            task,
            board,
            seed,
            touch,
            trees: TreeChoice { params, no_tactile },
            rate_hz,
            max_duration_s,
            verbose,
            history_json,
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
            command:
                BenchCommand::Pipeline {
                    boards,
                    sweep,
                    mode,
                },
        } => bench_pipeline(&boards, &sweep, mode),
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
                    params,
                    strict_params,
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
            params.as_deref(),
            strict_params,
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
