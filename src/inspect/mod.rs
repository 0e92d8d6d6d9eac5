//! Live inspection: the tactile samples in the event stream ([`sample`]) and
//! the web page `/inspect` the server serves beside the gRPC API.

pub mod sample;
pub mod tui;
pub mod web;
