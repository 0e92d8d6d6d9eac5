//! A report as Markdown: the table a row a line, the failure modes' totals,
//! and for a pipeline the fixtures that held at the end and the scenes parsed.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use super::{FAILURE_MODES, PARSE_FAILURE_MODE, Report, fixtures};

impl Report {
    /// The table as Markdown: a row a line, successes of trials, failures by
    /// mode, median simulated and wall time, and the most common reasons.
    pub fn to_markdown(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "| {} | successes | A | B | C | D | median sim s | median wall s | most common failure |",
            if self.benchmark.starts_with("pipeline") {
                "board"
            } else {
                "primitive"
            }
        );
        let parses = self.rows.iter().any(|r| r.parses_ok.is_some());
        let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|");
        let mut total = (0, 0);
        let mut modes_total: BTreeMap<&str, usize> = BTreeMap::new();
        for row in &self.rows {
            total.0 += row.successes;
            total.1 += row.trials;
            let mode = |m: &str| row.failure_modes.get(m).copied().unwrap_or(0);
            for m in FAILURE_MODES {
                *modes_total.entry(m).or_default() += mode(m);
            }
            let common = row
                .failure_reasons
                .iter()
                .max_by_key(|(reason, n)| (**n, std::cmp::Reverse(reason.as_str())))
                .map(|(reason, n)| format!("{reason} ({n})"))
                .unwrap_or_default();
            let _ = writeln!(
                out,
                "| {} | {}/{} | {} | {} | {} | {} | {:.1} | {:.1} | {} |",
                row.name,
                row.successes,
                row.trials,
                mode("A"),
                mode("B"),
                mode("C"),
                mode("D"),
                row.median_sim_time_s,
                row.median_wall_time_s,
                common.replace('|', "/"),
            );
        }
        if self.rows.len() > 1 {
            let m = |k: &str| modes_total.get(k).copied().unwrap_or(0);
            let _ = writeln!(
                out,
                "| **all** | **{}/{}** | {} | {} | {} | {} | | | |",
                total.0,
                total.1,
                m("A"),
                m("B"),
                m("C"),
                m("D")
            );
        }
        if self.benchmark.starts_with("pipeline") {
            let held: Vec<String> = self
                .rows
                .iter()
                .filter_map(|row| {
                    let counts: Vec<(usize, usize)> = self
                        .trials
                        .iter()
                        .filter(|t| t.row == row.name)
                        .filter_map(|t| t.fixtures_held)
                        .collect();
                    let n = counts.len();
                    let of = counts.iter().map(|c| c.1).max()?;
                    let mean = counts.iter().map(|c| c.0).sum::<usize>() as f64 / n as f64;
                    Some(format!("{} {mean:.1} of {of}", row.name))
                })
                .collect();
            if !held.is_empty() {
                let _ = writeln!(
                    out,
                    "\nfixtures holding at the end (the referee, after the release), mean a trial: {}",
                    held.join(", ")
                );
            }
            if let Some(by_kind) = fixtures::summary(&self.trials) {
                let _ = writeln!(out, "fixtures by type over every trial: {by_kind}");
            }
        }
        if parses {
            let _ = writeln!(
                out,
                "\n| board | scenes parsed right (3 mm, 3 deg) | parse failures |"
            );
            let _ = writeln!(out, "|---|---|---|");
            let mut total = (0, 0, 0);
            for row in &self.rows {
                let ok = row.parses_ok.unwrap_or(0);
                let failed = row
                    .failure_modes
                    .get(PARSE_FAILURE_MODE)
                    .copied()
                    .unwrap_or(0);
                total = (total.0 + ok, total.1 + row.trials, total.2 + failed);
                let _ = writeln!(out, "| {} | {ok}/{} | {failed} |", row.name, row.trials);
            }
            if self.rows.len() > 1 {
                let _ = writeln!(
                    out,
                    "| **all** | **{}/{}** | {} |",
                    total.0, total.1, total.2
                );
            }
        }
        out
    }
}
