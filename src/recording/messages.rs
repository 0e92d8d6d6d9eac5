//! The recording's channels: their topics, schemas (JSON Schema, the
//! `jsonschema` encoding Foxglove reads) and messages (JSON).
//!
//! | topic | schema | what |
//! | --- | --- | --- |
//! | `/tree/transitions` | `cablebt.NodeTransition` | each node status change |
//! | `/events` | `cablebt.ExecutionEvent` | every event of the log, as `cablebt::events::Event` serialises |
//! | `/gelsight/image` | `foxglove.CompressedImage` | GelSight frames, PNG (lossless), base64 |
//! | `/tactile/state` | `cablebt.TactileState` | the tactile state the tree reads, as `cablebt_hw::TactileState` serialises |
//! | `/arm/tcp_pose` | `foxglove.PoseInFrame` | measured TCP pose in the robot base frame (`base`) |
//! | `/gripper` | `cablebt.GripperState` | width, grip force, status |
//!
//! Log and publish times are rig time in nanoseconds (the simulator's and the
//! mock's time start at zero).

use cablebt_hw::{ArmState, GripperState, TactileFrame, TactileState};
use serde_json::{Value, json};

use crate::events::{Event, EventKind};

/// A channel of the recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Topic {
    /// Node status changes.
    Transitions,
    /// The whole event log.
    Events,
    /// GelSight frames.
    Image,
    /// The tactile state.
    Tactile,
    /// The TCP pose.
    TcpPose,
    /// The gripper.
    Gripper,
}

impl Topic {
    /// Every topic, in channel order.
    pub const ALL: [Topic; 6] = [
        Topic::Transitions,
        Topic::Events,
        Topic::Image,
        Topic::Tactile,
        Topic::TcpPose,
        Topic::Gripper,
    ];

    /// Its topic name.
    pub fn name(self) -> &'static str {
        match self {
            Topic::Transitions => "/tree/transitions",
            Topic::Events => "/events",
            Topic::Image => "/gelsight/image",
            Topic::Tactile => "/tactile/state",
            Topic::TcpPose => "/arm/tcp_pose",
            Topic::Gripper => "/gripper",
        }
    }

    /// Its schema's name and JSON Schema.
    pub fn schema(self) -> (&'static str, Value) {
        let time = json!({
            "type": "object",
            "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}
        });
        let vector3 = json!({
            "type": "object",
            "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}
        });
        match self {
            Topic::Transitions => (
                "cablebt.NodeTransition",
                json!({
                    "type": "object",
                    "properties": {
                        "tick": {"type": "integer"},
                        "node_id": {"type": "integer"},
                        "name": {"type": "string"},
                        "previous": {"type": "string"},
                        "status": {"type": "string"},
                        "detail": {"type": "string"}
                    }
                }),
            ),
            Topic::Events => (
                "cablebt.ExecutionEvent",
                json!({
                    "type": "object",
                    "properties": {
                        "sequence": {"type": "integer"},
                        "tick": {"type": "integer"},
                        "time_s": {"type": "number"},
                        "kind": {"type": "object"}
                    }
                }),
            ),
            Topic::Image => (
                "foxglove.CompressedImage",
                json!({
                    "title": "foxglove.CompressedImage",
                    "type": "object",
                    "properties": {
                        "timestamp": time,
                        "frame_id": {"type": "string"},
                        "format": {"type": "string"},
                        "data": {"type": "string", "contentEncoding": "base64"}
                    }
                }),
            ),
            Topic::Tactile => (
                "cablebt.TactileState",
                json!({"type": "object", "description": "cablebt_hw::TactileState, SI units, pad frame P"}),
            ),
            Topic::TcpPose => (
                "foxglove.PoseInFrame",
                json!({
                    "title": "foxglove.PoseInFrame",
                    "type": "object",
                    "properties": {
                        "timestamp": time,
                        "frame_id": {"type": "string"},
                        "pose": {
                            "type": "object",
                            "properties": {
                                "position": vector3,
                                "orientation": {
                                    "type": "object",
                                    "properties": {
                                        "x": {"type": "number"}, "y": {"type": "number"},
                                        "z": {"type": "number"}, "w": {"type": "number"}
                                    }
                                }
                            }
                        }
                    }
                }),
            ),
            Topic::Gripper => (
                "cablebt.GripperState",
                json!({
                    "type": "object",
                    "properties": {
                        "width_m": {"type": "number"},
                        "force_n": {"type": "number"},
                        "speed_m_per_s": {"type": "number"},
                        "status": {"type": "string"}
                    }
                }),
            ),
        }
    }
}

/// Rig time in nanoseconds (negative times clamp to zero).
pub fn nanos(time_s: f64) -> u64 {
    (time_s.max(0.0) * 1e9).round() as u64
}

fn stamp(time_s: f64) -> Value {
    let ns = nanos(time_s);
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

/// The messages an event gives: itself on `/events`, and a transition for a
/// node status change.
pub fn event_messages(event: &Event) -> Vec<(Topic, Value)> {
    let mut out = vec![(Topic::Events, json!(event))];
    if let EventKind::NodeStatus {
        node_id,
        name,
        previous,
        status,
        detail,
    } = &event.kind
    {
        out.push((
            Topic::Transitions,
            json!({
                "tick": event.tick,
                "node_id": node_id,
                "name": name,
                "previous": previous.to_string(),
                "status": status.to_string(),
                "detail": detail.clone().unwrap_or_default(),
            }),
        ));
    }
    out
}

/// A GelSight frame as a `foxglove.RawImage`, stamped with its capture time.
pub fn image(frame: &TactileFrame) -> Value {
    json!({
        "timestamp": stamp(frame.captured_at_s),
        "frame_id": "gelsight",
        "format": "png",
        "data": base64(&png_of(frame)),
    })
}

/// `frame` as a lossless RGB8 PNG (a raw frame is 230 kB; the demo's run
/// wrote 347 MB of them at 10 Hz), or no bytes if it cannot be encoded (a
/// frame whose size disagrees with its pixels).
fn png_of(frame: &TactileFrame) -> Vec<u8> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, frame.width, frame.height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    let written = encoder
        .write_header()
        .and_then(|mut w| w.write_image_data(&frame.rgb).and_then(|()| w.finish()));
    match written {
        Ok(()) => out,
        Err(e) => {
            tracing::warn!("recording: a GelSight frame could not be encoded as PNG: {e}");
            Vec::new()
        }
    }
}

/// The TCP pose as a `foxglove.PoseInFrame`.
pub fn tcp_pose(arm: &ArmState) -> Value {
    let t = arm.tcp_in_base.translation.vector;
    let q = arm.tcp_in_base.rotation.quaternion();
    json!({
        "timestamp": stamp(arm.stamp_s),
        "frame_id": "base",
        "pose": {
            "position": {"x": t.x, "y": t.y, "z": t.z},
            "orientation": {"x": q.i, "y": q.j, "z": q.k, "w": q.w}
        }
    })
}

/// The gripper's state.
pub fn gripper(g: &GripperState) -> Value {
    json!({
        "width_m": g.width_m,
        "force_n": g.force_n,
        "speed_m_per_s": g.speed_m_per_s,
        "status": format!("{:?}", g.status),
    })
}

/// The tactile state.
pub fn tactile(state: &TactileState) -> Value {
    json!(state)
}

/// Standard base64 with padding, as JSON carries bytes for Foxglove.
pub fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for (i, shift) in [18u32, 12, 6, 0].into_iter().enumerate() {
            if i <= chunk.len() {
                out.push(char::from(ALPHABET[((n >> shift) & 63) as usize]));
            } else {
                out.push('=');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_the_rfc_4648_vectors() {
        let cases = [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ];
        for (plain, encoded) in cases {
            assert_eq!(base64(plain.as_bytes()), encoded, "{plain:?}");
        }
    }
}
