//! The judging: the goal layout a routed board would have, and the referee that
//! judges operations and whole tasks from the physical state alone.

pub mod goal;
pub mod referee;
