//! A Khepera robot simulator faithful to Olivier Michel's Khepera Simulator 2.0.
//!
//! The arena is KSim's 1000 x 1000 mm playground on a 500 x 500 bitmap of
//! 2 mm cells, with Y growing downwards and headings counter-clockwise as seen
//! on the screen (90 degrees faces up). The robot has KSim's 8 IR proximity
//! sensors (3 rays of 5 sample points on the bitmap, +-10 % noise), 8 ambient
//! light sensors (500 dark, 50 bright, 250 mm reach, +-5 % noise), two motors
//! with speeds -10..10 (5 mm per step at full speed) and KSim's collision rule.
//!
//! # Layout
//! - [`world`]: the bitmap, objects and lamps; rasterising objects.
//! - [`worldfile`]: reading and writing KSim `.world` files.
//! - [`robot`]: sensors, motors and collisions, one step at a time.
//! - [`render`]: a world, the robot and a trajectory as PNG or SVG.
//!
//! # The one design decision
//! Every reading and move is a pure function of the world, the pose and the
//! draws from an RNG the caller owns; with noise off nothing is drawn. All
//! trigonometry goes through `libm`, so results are the same bit for bit on
//! every machine. Where KSim reads memory outside its bitmap (it has no bounds
//! check) we read an obstacle: the arena edge is a wall.

pub mod render;
pub mod robot;
pub mod world;
pub mod worldfile;

pub use robot::{Pose, Robot, SensorReadings};
pub use world::{Bitmap, Lamp, Object, ObjectKind, World};
pub use worldfile::WorldError;
