//! The physics: the cable and plug as an XPBD Cosserat rod, the board and
//! fixtures as static shapes, contacts with friction, the arm and gripper
//! dynamics, and the world that steps them all together.

pub mod arm;
pub mod cable;
pub mod cable_contacts;
pub mod contacts;
pub mod finger_shape;
pub mod gripper;
pub mod plug;
pub mod receptacle;
pub mod statics;
pub mod world;
