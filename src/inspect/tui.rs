//! What `cablebt tree watch` draws: a [`WatchModel`] (the tree, its nodes'
//! statuses, the execution's state, the current primitive, the tactile
//! samples) built from `GetTree` and fed the `WatchExecution` events, and
//! [`draw`], a pure function of it onto a ratatui frame (tested on ratatui's
//! `TestBackend`). The terminal, the connection and the keys are the command
//! line's (`src/cli/watch.rs`).

use std::collections::VecDeque;

use cablebt_proto::v1;
use cablebt_proto::v1::execution_event::Event as E;
use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Gauge, Paragraph, Sparkline};

/// Tactile samples kept for the sparklines (a minute at 10 a second).
pub const KEPT_SAMPLES: usize = 600;

/// One node of the tree as drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeView {
    /// Its id.
    pub id: u32,
    /// Its instance name.
    pub name: String,
    /// Its registered type.
    pub kind: String,
    /// Its children, in tick order.
    pub children: Vec<u32>,
    /// Its status now.
    pub status: v1::NodeStatus,
}

/// A tactile sample with its rig time.
#[derive(Debug, Clone, PartialEq)]
pub struct TimedSample {
    /// Rig time, s.
    pub time_s: f64,
    /// The sample.
    pub sample: v1::TactileSample,
}

/// Everything the watch view shows.
#[derive(Debug, Clone, PartialEq)]
pub struct WatchModel {
    /// The execution's id.
    pub execution_id: String,
    /// The nodes, by id (ids are 0, 1, 2, ...).
    pub nodes: Vec<NodeView>,
    /// The root's id.
    pub root_id: u32,
    /// The execution's state.
    pub state: v1::ExecutionState,
    /// Primitives done.
    pub primitives_done: u32,
    /// All primitives.
    pub primitives_total: u32,
    /// The primitive running now.
    pub primitive: Option<v1::PrimitiveRef>,
    /// The newest tactile samples, oldest first, at most [`KEPT_SAMPLES`].
    pub samples: VecDeque<TimedSample>,
    /// The final result, once it came.
    pub result: Option<v1::ExecutionResult>,
    /// Events applied.
    pub events: u64,
    /// Rig time of the newest event, s.
    pub time_s: f64,
}

impl WatchModel {
    /// The model of execution `execution_id` with `tree` as `GetTree` gave it.
    pub fn new(execution_id: &str, tree: &v1::Tree) -> WatchModel {
        let mut nodes: Vec<NodeView> = tree
            .nodes
            .iter()
            .map(|n| NodeView {
                id: n.id,
                name: n.name.clone(),
                kind: n.kind.clone(),
                children: n.children.clone(),
                status: n.status(),
            })
            .collect();
        nodes.sort_by_key(|n| n.id);
        let primitives = tree.nodes.iter().filter(|n| n.primitive.is_some()).count();
        WatchModel {
            execution_id: execution_id.to_owned(),
            nodes,
            root_id: tree.root_id,
            state: v1::ExecutionState::Unspecified,
            primitives_done: 0,
            primitives_total: u32::try_from(primitives).unwrap_or(u32::MAX),
            primitive: None,
            samples: VecDeque::new(),
            result: None,
            events: 0,
            time_s: 0.0,
        }
    }

    fn node_mut(&mut self, id: u32) -> Option<&mut NodeView> {
        match self.nodes.get(id as usize) {
            Some(n) if n.id == id => self.nodes.get_mut(id as usize),
            _ => self.nodes.iter_mut().find(|n| n.id == id),
        }
    }

    fn node(&self, id: u32) -> Option<&NodeView> {
        match self.nodes.get(id as usize) {
            Some(n) if n.id == id => Some(n),
            _ => self.nodes.iter().find(|n| n.id == id),
        }
    }

    /// Applies one event of the stream.
    pub fn apply(&mut self, event: &v1::ExecutionEvent) {
        self.events += 1;
        self.time_s = self.time_s.max(event.time_s);
        match &event.event {
            Some(E::NodeStatusChanged(c)) => {
                let status = c.status();
                if let Some(node) = self.node_mut(c.node_id) {
                    node.status = status;
                }
            }
            Some(E::StateChanged(s)) => self.state = s.state(),
            Some(E::Progress(p)) => {
                self.primitives_done = p.primitives_done;
                self.primitives_total = p.primitives_total;
            }
            Some(E::PrimitiveStarted(p)) => self.primitive = p.primitive.clone(),
            Some(E::PrimitiveFinished(p)) => {
                let finished = p.primitive.as_ref().map(|p| p.node_id);
                if self.primitive.as_ref().map(|p| p.node_id) == finished {
                    self.primitive = None;
                }
            }
            Some(E::Result(r)) => {
                self.state = r.state();
                if let Some(p) = &r.progress {
                    self.primitives_done = p.primitives_done;
                    self.primitives_total = p.primitives_total;
                }
                self.primitive = None;
                self.result = Some(r.clone());
            }
            Some(E::TactileSample(s)) => {
                if self.samples.len() == KEPT_SAMPLES {
                    self.samples.pop_front();
                }
                self.samples.push_back(TimedSample {
                    time_s: event.time_s,
                    sample: *s,
                });
            }
            None => {}
        }
    }

    /// The nodes in drawing order (depth first, children in tick order) with
    /// their depth.
    pub fn rows(&self) -> Vec<(usize, &NodeView)> {
        let mut rows = Vec::with_capacity(self.nodes.len());
        let mut stack = vec![(0_usize, self.root_id)];
        let mut seen = std::collections::HashSet::new();
        while let Some((depth, id)) = stack.pop() {
            let Some(node) = self.node(id) else { continue };
            // A malformed tree (a cycle) is drawn once per node.
            if !seen.insert(id) {
                continue;
            }
            rows.push((depth, node));
            for child in node.children.iter().rev() {
                stack.push((depth + 1, *child));
            }
        }
        rows
    }
}

/// The colour of a status.
fn status_style(status: v1::NodeStatus) -> Style {
    match status {
        v1::NodeStatus::Running => Style::new()
            .fg(Color::Black)
            .bg(Color::Yellow)
            .add_modifier(Modifier::BOLD),
        v1::NodeStatus::Success => Style::new().fg(Color::Green),
        v1::NodeStatus::Failure => Style::new().fg(Color::Red).add_modifier(Modifier::BOLD),
        v1::NodeStatus::Idle | v1::NodeStatus::Unspecified => Style::new().fg(Color::DarkGray),
    }
}

fn state_style(state: v1::ExecutionState) -> Style {
    match state {
        v1::ExecutionState::Succeeded => Style::new().fg(Color::Green),
        v1::ExecutionState::Aborted | v1::ExecutionState::Canceled => Style::new().fg(Color::Red),
        _ => Style::new().fg(Color::Yellow),
    }
    .add_modifier(Modifier::BOLD)
}

/// Short name of a status.
fn status_name(status: v1::NodeStatus) -> &'static str {
    match status {
        v1::NodeStatus::Running => "RUNNING",
        v1::NodeStatus::Success => "SUCCESS",
        v1::NodeStatus::Failure => "FAILURE",
        v1::NodeStatus::Idle | v1::NodeStatus::Unspecified => "IDLE",
    }
}

/// Draws `model` onto `frame`: the header (state, progress, primitive), the
/// tree (scrolled to keep the deepest running node in view), the tactile
/// readout and sparklines, and the result or the key help.
pub fn draw(frame: &mut Frame, model: &WatchModel) {
    let [head, gauge, body, foot] = Layout::vertical([
        Constraint::Length(2),
        Constraint::Length(1),
        Constraint::Min(5),
        Constraint::Length(1),
    ])
    .areas(frame.area());
    draw_head(frame, head, model);
    let ratio = if model.primitives_total == 0 {
        0.0
    } else {
        f64::from(model.primitives_done) / f64::from(model.primitives_total)
    };
    frame.render_widget(
        Gauge::default()
            .gauge_style(Style::new().fg(Color::Cyan))
            .ratio(ratio.clamp(0.0, 1.0))
            .label(format!(
                "primitives {} / {}",
                model.primitives_done, model.primitives_total
            )),
        gauge,
    );
    let [tree, tactile] =
        Layout::horizontal([Constraint::Percentage(60), Constraint::Percentage(40)]).areas(body);
    draw_tree(frame, tree, model);
    draw_tactile(frame, tactile, model);
    let footer = match &model.result {
        Some(r) => {
            let mut text = format!("result: {}", r.state().as_str_name());
            if r.fault_code() != v1::FaultCode::Unspecified {
                text.push_str(&format!(" ({})", r.fault_code().as_str_name()));
            }
            if !r.failure_reason.is_empty() {
                text.push_str(&format!(": {}", r.failure_reason));
            }
            Line::styled(text, state_style(r.state()))
        }
        None => Line::styled("q quits", Style::new().fg(Color::DarkGray)),
    };
    frame.render_widget(Paragraph::new(footer), foot);
}

fn draw_head(frame: &mut Frame, area: Rect, model: &WatchModel) {
    let state = model.state.as_str_name();
    let primitive = model.primitive.as_ref().map_or_else(
        || "-".to_owned(),
        |p| {
            format!(
                "{} at {} (route {})",
                p.primitive, p.fixture_id, p.route_index
            )
        },
    );
    let lines = vec![
        Line::from(vec![
            Span::raw(format!("execution {}  ", model.execution_id)),
            Span::styled(state, state_style(model.state)),
            Span::raw(format!(
                "  t {:.1} s  events {}",
                model.time_s, model.events
            )),
        ]),
        Line::from(vec![
            Span::raw("primitive "),
            Span::styled(primitive, Style::new().add_modifier(Modifier::BOLD)),
        ]),
    ];
    frame.render_widget(Paragraph::new(lines), area);
}

fn draw_tree(frame: &mut Frame, area: Rect, model: &WatchModel) {
    let block = Block::bordered().title(format!(" tree ({} nodes) ", model.nodes.len()));
    let inner = block.inner(area);
    frame.render_widget(block, area);
    let rows = model.rows();
    let height = usize::from(inner.height);
    // Keep the deepest running node (the running path's end) in view.
    let focus = rows
        .iter()
        .rposition(|(_, n)| n.status == v1::NodeStatus::Running)
        .unwrap_or(0);
    let offset = focus
        .saturating_sub(height / 2)
        .min(rows.len().saturating_sub(height));
    let lines: Vec<Line> = rows
        .iter()
        .skip(offset)
        .take(height)
        .map(|(depth, n)| {
            let running = n.status == v1::NodeStatus::Running;
            let name_style = if running {
                Style::new().fg(Color::Yellow).add_modifier(Modifier::BOLD)
            } else {
                Style::new()
            };
            let mut spans = vec![
                Span::raw("  ".repeat(*depth)),
                Span::styled(n.name.clone(), name_style),
            ];
            if n.kind != n.name && !n.kind.is_empty() {
                spans.push(Span::styled(
                    format!(" ({})", n.kind),
                    Style::new().fg(Color::DarkGray),
                ));
            }
            spans.push(Span::raw(" "));
            spans.push(Span::styled(status_name(n.status), status_style(n.status)));
            Line::from(spans)
        })
        .collect();
    frame.render_widget(Paragraph::new(lines), inner);
}

/// Values scaled to the sparkline's integers: `scale` units a unit, never below 0.
fn bars(model: &WatchModel, value: impl Fn(&v1::TactileSample) -> f64, scale: f64) -> Vec<u64> {
    model
        .samples
        .iter()
        .map(|s| {
            let v = value(&s.sample) * scale;
            if v.is_finite() && v > 0.0 {
                v.round() as u64
            } else {
                0
            }
        })
        .collect()
}

fn draw_tactile(frame: &mut Frame, area: Rect, model: &WatchModel) {
    let block = Block::bordered().title(format!(" tactile ({} samples) ", model.samples.len()));
    let inner = block.inner(area);
    frame.render_widget(block, area);
    let [readout, normal, shear] = Layout::vertical([
        Constraint::Length(7),
        Constraint::Min(3),
        Constraint::Min(3),
    ])
    .areas(inner);
    let lines = match model.samples.back() {
        None => vec![Line::raw("no samples yet")],
        Some(TimedSample { time_s, sample: s }) => {
            let gripper = match (s.gripper_width_m, s.gripper_force_n) {
                (Some(w), Some(f)) => format!("{:.2} mm, {f:.2} N", w * 1e3),
                _ => "-".to_owned(),
            };
            vec![
                Line::from(vec![
                    Span::raw("contact "),
                    Span::styled(
                        if s.contact { "yes" } else { "no" },
                        if s.contact {
                            Style::new().fg(Color::Green).add_modifier(Modifier::BOLD)
                        } else {
                            Style::new().fg(Color::DarkGray)
                        },
                    ),
                    Span::raw(format!("  at {time_s:.1} s")),
                ]),
                Line::raw(format!("normal  {:.3} N", s.normal_force_n)),
                Line::raw(format!(
                    "shear   {:.3}, {:.3} N  torque {:.2} mN m",
                    s.shear_x_n,
                    s.shear_y_n,
                    s.torque_nm * 1e3
                )),
                Line::raw(format!(
                    "centre  {:.2}, {:.2} mm  angle {:.3} rad",
                    s.contact_center_x_m * 1e3,
                    s.contact_center_y_m * 1e3,
                    s.contact_angle_rad
                )),
                Line::raw(format!("gripper {gripper}")),
            ]
        }
    };
    frame.render_widget(Paragraph::new(lines), readout);
    // Sparklines show the newest samples that fit.
    let fit = |values: Vec<u64>, width: u16| {
        let skip = values.len().saturating_sub(usize::from(width));
        values[skip..].to_vec()
    };
    let normal_bars = fit(bars(model, |s| s.normal_force_n, 1e3), normal.width);
    frame.render_widget(
        Sparkline::default()
            .block(Block::new().title("normal force (mN)"))
            .style(Style::new().fg(Color::Cyan))
            .data(&normal_bars),
        normal,
    );
    let shear_bars = fit(
        bars(model, |s| s.shear_x_n.hypot(s.shear_y_n), 1e3),
        shear.width,
    );
    frame.render_widget(
        Sparkline::default()
            .block(Block::new().title("shear |N| (mN)"))
            .style(Style::new().fg(Color::Magenta))
            .data(&shear_bars),
        shear,
    );
}

#[cfg(test)]
mod tests;
