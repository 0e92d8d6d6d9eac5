//! A routing task in domain types, independent of the wire format.
//!
//! The gRPC edge converts `cablebt.v1.Task` to and from these; everything past
//! the edge (validation, assembly, the simulator's scenarios) works on them.

use serde::{Deserialize, Serialize};

/// A pose on the board: position in B and yaw about B's z, metres and radians.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2D {
    /// x in B, m.
    pub x: f64,
    /// y in B, m.
    pub y: f64,
    /// Yaw about B's z, rad. Local +x points where the cable runs on.
    pub yaw: f64,
}

/// The four kinds of fixture on the board.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum FixtureType {
    /// The clamp holding the cable's fixed end.
    Start,
    /// A vertical peg the cable wraps around.
    Pivot,
    /// A horizontal channel the cable is pressed into.
    Slot,
    /// The USB-A socket the plug goes into.
    Connector,
}

impl FixtureType {
    /// The spec's upper-case name, as on the wire (`START`, `PIVOT`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Self::Start => "START",
            Self::Pivot => "PIVOT",
            Self::Slot => "SLOT",
            Self::Connector => "CONNECTOR",
        }
    }
}

/// Which way the cable turns around a pivot, seen from above.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum WrapDirection {
    /// Counter-clockwise: the peg is on the cable's left.
    Ccw,
    /// Clockwise: the peg is on the cable's right.
    Cw,
}

impl WrapDirection {
    /// +1 for counter-clockwise, -1 for clockwise.
    pub fn sign(self) -> f64 {
        match self {
            Self::Ccw => 1.0,
            Self::Cw => -1.0,
        }
    }
}

/// One fixture of the route.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fixture {
    /// Unique within the task.
    pub id: String,
    /// What kind of fixture; `None` stands for an unspecified or unknown wire value,
    /// which validation refuses.
    pub kind: Option<FixtureType>,
    /// Pose of the fixture frame F in B.
    pub pose: Pose2D,
    /// Wrap direction; required for pivots, ignored otherwise.
    pub wrap: Option<WrapDirection>,
}

/// A routing task: the fixtures in the order the cable passes them.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Task {
    /// Which board this is (free text, for records).
    pub board_id: String,
    /// Cable order: first START, last CONNECTOR.
    pub route: Vec<Fixture>,
}
