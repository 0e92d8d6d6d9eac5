//! Each primitive subtree ticked against the mock rig: scripted tactile worlds
//! drive its transitions and recoveries, and the commands sent to the arm and
//! the gripper are checked. Every run goes through the speed and workspace
//! limits.

mod scratch;
