//! The robot: sensors, motors and collisions, as KSim 2.0's `robot.c`.
//!
//! One step, in KSim's order: remember the pose, read the sensors
//! ([`Robot::sense`]), let the controller choose wheel speeds, move
//! ([`Robot::act`]: `SolveEffectors`, then `TestCollision`).

use std::f64::consts::{FRAC_1_SQRT_2, PI};

use libm::{atan2, cos, sin, sqrt};
use rand::Rng;

use crate::world::{World, CELL_MM};

/// Robot diameter in mm (KSim `ROBOT_DIAMETER`).
pub const ROBOT_DIAMETER_MM: f64 = 55.0;
/// Wheel speeds are integers in `-MAX_SPEED..=MAX_SPEED`.
pub const MAX_SPEED: i32 = 10;

/// A sensor's mounting: x forward and y left of the centre (mm), and its
/// heading relative to the robot's, as (angle, cos, sin) with exact values.
struct Mount {
    x: f64,
    y: f64,
    angle: f64,
    cos: f64,
    sin: f64,
}

const H: f64 = FRAC_1_SQRT_2;
/// KSim's `CreateRobot`: 6 front sensors from left to right, 2 rear.
const MOUNTS: [Mount; 8] = [
    Mount {
        x: 9.5,
        y: 23.0,
        angle: PI / 2.0,
        cos: 0.0,
        sin: 1.0,
    },
    Mount {
        x: 18.0,
        y: 17.5,
        angle: PI / 4.0,
        cos: H,
        sin: H,
    },
    Mount {
        x: 24.5,
        y: 5.5,
        angle: 0.0,
        cos: 1.0,
        sin: 0.0,
    },
    Mount {
        x: 24.5,
        y: -5.5,
        angle: 0.0,
        cos: 1.0,
        sin: 0.0,
    },
    Mount {
        x: 18.0,
        y: -17.5,
        angle: -PI / 4.0,
        cos: H,
        sin: -H,
    },
    Mount {
        x: 9.5,
        y: -23.0,
        angle: -PI / 2.0,
        cos: 0.0,
        sin: -1.0,
    },
    Mount {
        x: -23.0,
        y: -9.5,
        angle: PI,
        cos: -1.0,
        sin: 0.0,
    },
    Mount {
        x: -23.0,
        y: 9.5,
        angle: PI,
        cos: -1.0,
        sin: 0.0,
    },
];

/// IR sample points: lateral offset, forward offset (cells) and value, for
/// the left, centre and right rays (KSim `IRSensorDistanceValue`).
const IR_SX: [i32; 15] = [-2, -4, -5, -7, -9, 0, 0, 0, 0, 0, 2, 4, 5, 7, 9];
const IR_SY: [i32; 15] = [2, 4, 8, 13, 20, 6, 10, 16, 22, 29, 2, 4, 8, 13, 20];
const IR_V: [u16; 15] = [1023, 800, 600, 400, 60, 900, 750, 650, 160, 40, 1023, 800, 600, 400, 60];
/// No IR sample point lies further than this (cells, Chebyshev) from the
/// robot's centre cell: 13 cells to the sensor, 30 along the ray, 2 for rounding.
const IR_REACH_CELLS: u8 = 46;
/// No sample point of a sensor's rays lies further than this (cells,
/// Chebyshev) from the sensor's own cell: at most |x| + |y| of the table.
const IR_SAMPLE_REACH_CELLS: u8 = 29;
/// Light sensors see lamps closer than this (mm).
pub const LIGHT_RANGE_MM: f64 = 250.0;
/// Light reading in the dark.
pub const LIGHT_DARK: i32 = 500;
/// Light reading in front of a lamp.
pub const LIGHT_BRIGHT: i32 = 50;
/// Collision test points around the centre (cells), KSim `TestCollision`.
const BUMP_OFFSETS: [(i32, i32); 8] = [
    (-15, 0),
    (-11, -11),
    (0, -15),
    (11, -11),
    (15, 0),
    (11, 11),
    (0, 15),
    (-11, 11),
];

/// Where the robot is: centre in mm (Y grows downwards) and heading in
/// radians, counter-clockwise on screen, in `[-pi, pi]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Centre x in mm.
    pub x: f64,
    /// Centre y in mm.
    pub y: f64,
    /// Heading in radians (0 faces +x, pi/2 faces up the screen).
    pub alpha: f64,
}

impl Pose {
    /// A pose from mm and degrees.
    pub fn from_degrees(x: f64, y: f64, deg: f64) -> Self {
        Self {
            x,
            y,
            alpha: norm_rad(deg.to_radians()),
        }
    }
}

impl Default for Pose {
    /// KSim's default pose: the centre of the arena, facing up.
    fn default() -> Self {
        Self {
            x: 500.0,
            y: 500.0,
            alpha: PI / 2.0,
        }
    }
}

/// KSim's `NormRad`: brings an angle into `[-pi, pi]`.
#[inline]
pub fn norm_rad(mut a: f64) -> f64 {
    while a > PI {
        a -= 2.0 * PI;
    }
    while a < -PI {
        a += 2.0 * PI;
    }
    a
}

/// The 8 IR proximity values (0..1023, high is near) and the 8 ambient light
/// values (50..500 before noise, low is bright), and whether the last move
/// was blocked.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SensorReadings {
    /// IR proximity, sensor order 0..7.
    pub ir: [u16; 8],
    /// Ambient light, sensor order 0..7.
    pub light: [u16; 8],
    /// The robot's last move hit an obstacle, so KSim's collision rule put
    /// it back ([`Robot::bumped`]). KSim 2.0 shows its user this but gives a
    /// controller no sensor for it; a real Khepera can tell from its wheel
    /// encoders (the wheels turn less than asked). Only the
    /// `light_and_ir_by_side_stall` inputs read it.
    pub stalled: bool,
}

impl SensorReadings {
    /// The largest IR value.
    pub fn max_ir(&self) -> u16 {
        *self.ir.iter().max().expect("8 sensors")
    }
    /// The smallest light value (the brightest sensor).
    pub fn min_light(&self) -> u16 {
        *self.light.iter().min().expect("8 sensors")
    }
}

/// The robot's state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Robot {
    /// Where it is.
    pub pose: Pose,
    /// Whether the last move hit an obstacle.
    pub bumped: bool,
}

impl Robot {
    /// A robot at `pose`.
    pub fn new(pose: Pose) -> Self {
        Self { pose, bumped: false }
    }

    /// Reads all 16 sensors (KSim `InitSensors`); draws noise from `rng` only
    /// when `noise` is on.
    pub fn sense<R: Rng>(&self, world: &World, rng: &mut R, noise: bool) -> SensorReadings {
        let mut out = SensorReadings {
            stalled: self.bumped,
            ..SensorReadings::default()
        };
        let p = &self.pose;
        let (sa, ca) = (sin(p.alpha), cos(p.alpha));
        let far = world.clearance((p.x / CELL_MM) as i32, (p.y / CELL_MM) as i32) > IR_REACH_CELLS;
        for (i, m) in MOUNTS.iter().enumerate() {
            let xc = (p.x - m.y * sa + m.x * ca) as i32;
            let yc = (p.y - m.y * ca - m.x * sa) as i32;
            let alpha = norm_rad(p.alpha + m.angle);
            // cos and sin of alpha by angle addition (alpha is within 2 pi of
            // p.alpha + m.angle, so the values are the same up to rounding).
            let (cosa, sina) = (ca * m.cos - sa * m.sin, sa * m.cos + ca * m.sin);
            // A sensor whose every sample point lies in free space reads 0.
            let clear = far || world.clearance(xc / 2, yc / 2) > IR_SAMPLE_REACH_CELLS;
            let raw = if clear { 0 } else { ir_raw(world, xc, yc, cosa, sina) };
            out.ir[i] = ir_noise(raw, rng, noise);
            out.light[i] = light_value(world, xc, yc, alpha, rng, noise);
        }
        out
    }

    /// Moves with wheel speeds `left`, `right` (clamped to -10..10) and applies
    /// KSim's collision rule; returns whether it bumped.
    pub fn act<R: Rng>(&mut self, world: &World, left: i32, right: i32, rng: &mut R, noise: bool) -> bool {
        let saved = self.pose;
        let (l, r) = (
            left.clamp(-MAX_SPEED, MAX_SPEED) as f64,
            right.clamp(-MAX_SPEED, MAX_SPEED) as f64,
        );
        let (n1, n2, n3) = if noise {
            (
                0.9 + rng.random_range(0..200) as f64 / 1000.0,
                0.9 + rng.random_range(0..200) as f64 / 1000.0,
                0.95 + rng.random_range(0..100) as f64 / 1000.0,
            )
        } else {
            (1.0, 1.0, 1.0)
        };
        // KSim: ROTATION_FACTOR * SPEED_FACTOR = 200, SPEED_FACTOR = 4.
        let delta = (r - l) / 200.0 * n3;
        let p = &mut self.pose;
        p.alpha = norm_rad(p.alpha + delta);
        p.x += (r + l) * n1 * cos(p.alpha) / 4.0;
        p.y -= (r + l) * n2 * sin(p.alpha) / 4.0;
        p.alpha = norm_rad(p.alpha + delta);
        self.bumped = self.collide(world, saved);
        self.bumped
    }

    /// KSim `TestCollision`: the first of 8 points around the centre that hits
    /// an obstacle restores the saved pose, then (unless it is the front or
    /// back point) slides the robot 1 mm away from it. The heading is restored.
    fn collide(&mut self, world: &World, saved: Pose) -> bool {
        let x = (self.pose.x / CELL_MM) as i32;
        let y = (self.pose.y / CELL_MM) as i32;
        let mut front = (0.5 + 4.0 * self.pose.alpha / PI) as i32;
        while front < 0 {
            front += 8;
        }
        while front > 7 {
            front -= 8;
        }
        let back = (front + 4) % 8;
        for (k, &(ox, oy)) in BUMP_OFFSETS.iter().enumerate() {
            if world.bitmap.get(x + ox, y + oy) {
                self.pose = saved;
                if k as i32 != front && k as i32 != back {
                    // C integer division: +-11 and +-15 give +-1, 0 gives 0.
                    self.pose.x -= (ox / 11) as f64;
                    self.pose.y -= (oy / 11) as f64;
                }
                return true;
            }
        }
        false
    }
}

/// The noiseless IR value of a sensor at `(xc, yc)` mm facing `(cosa, sina)`.
fn ir_raw(world: &World, xc: i32, yc: i32, cosa: f64, sina: f64) -> u16 {
    let (x, y) = (xc / 2, yc / 2);
    let mut value = 0;
    for ray in 0..3 {
        for j in 0..5 {
            let k = ray * 5 + j;
            let (sx, sy) = (IR_SX[k] as f64, IR_SY[k] as f64);
            let ex = x + (sy * cosa + sx * sina) as i32;
            let ey = y + (sx * cosa - sy * sina) as i32;
            if world.bitmap.get(ex, ey) {
                value += IR_V[k];
                break;
            }
        }
    }
    value
}

fn ir_noise<R: Rng>(value: u16, rng: &mut R, noise: bool) -> u16 {
    if !noise {
        return value.min(1023);
    }
    if value < 7 {
        rng.random_range(0..7)
    } else if value > 1022 {
        1023
    } else {
        let f = 0.90 + rng.random_range(0..2000) as f64 / 10000.0;
        ((value as f64 * f) as u16).min(1023)
    }
}

/// KSim `IRSensorLightValue` for a sensor at `(xc, yc)` mm with heading `alpha`.
fn light_value<R: Rng>(world: &World, xc: i32, yc: i32, alpha: f64, rng: &mut R, noise: bool) -> u16 {
    let mut value = LIGHT_DARK;
    for lamp in world.lamps().iter().filter(|l| l.on) {
        let (dx, dy) = (lamp.x - xc as f64, lamp.y - yc as f64);
        let r2 = dx * dx + dy * dy;
        if r2 >= LIGHT_RANGE_MM * LIGHT_RANGE_MM {
            continue;
        }
        let d = (LIGHT_RANGE_MM - sqrt(r2)) / LIGHT_RANGE_MM;
        let angle = norm_rad(atan2(-dy, dx) - alpha);
        if angle > -PI / 3.0 && angle < PI / 3.0 {
            value -= (cos(angle * 1.5) * d * 450.0) as i32;
        }
    }
    value = value.max(LIGHT_BRIGHT);
    if noise {
        value -= value * (rng.random_range(0..200) - 100) / 2000;
    }
    value as u16
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sample_reach_bounds_every_ray_point() {
        let reach = (0..15).map(|k| IR_SX[k].abs() + IR_SY[k].abs()).max().unwrap();
        assert_eq!(reach, IR_SAMPLE_REACH_CELLS as i32);
    }

    #[test]
    fn a_sensor_in_free_space_reads_what_the_full_rays_read() {
        // Next to a wall and far from it, at every heading: the shortcut and
        // the full ray walk agree.
        let world = World::walled("w");
        for (x, y) in [(60.0, 500.0), (100.0, 500.0), (150.0, 140.0), (500.0, 500.0)] {
            for deg in (0..360).step_by(7) {
                let p = Pose::from_degrees(x, y, deg as f64);
                let (sa, ca) = (sin(p.alpha), cos(p.alpha));
                for m in MOUNTS.iter() {
                    let xc = (p.x - m.y * sa + m.x * ca) as i32;
                    let yc = (p.y - m.y * ca - m.x * sa) as i32;
                    let (cosa, sina) = (ca * m.cos - sa * m.sin, sa * m.cos + ca * m.sin);
                    if world.clearance(xc / 2, yc / 2) > IR_SAMPLE_REACH_CELLS {
                        assert_eq!(ir_raw(&world, xc, yc, cosa, sina), 0, "at {x},{y} {deg}");
                    }
                }
            }
        }
    }

    #[test]
    fn norm_rad_keeps_angles_in_range() {
        assert!((norm_rad(3.0 * PI) - PI).abs() < 1e-12);
        assert!((norm_rad(-2.5 * PI) + 0.5 * PI).abs() < 1e-12);
        assert_eq!(norm_rad(1.0), 1.0);
    }
}
