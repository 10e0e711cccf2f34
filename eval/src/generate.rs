//! Arenas generated from a seed: cluttered rooms, corridors with turns,
//! mazes, lamps anywhere and survival arenas, all KSim worlds (1000 x 1000
//! mm inside KSim's wall of bricks) that save as `.world` files.
//!
//! # The one design decision
//! An arena is a pure function of its kind and a `u64` seed, so a stage can
//! name a *family* of arenas and every worker, coordinator and later reader
//! rebuilds the same ones. Each arena is checked before it is returned: the
//! free space a robot fits in is one connected region (nothing the robot
//! could start in is walled off), and a lamp lies in free space and can be
//! reached. A draw that fails the check is thrown away and the next one
//! taken from the same stream, so the result stays a function of the seed.
//!
//! Seeds with the top bit set ([`TRAINING_SEED_BIT`]) are the ones training
//! and selection draw; seeds without it are for test arenas. The two sets
//! never meet.

use std::fmt;
use std::str::FromStr;

use cambrain_khepera::world::{wall_bricks, BITMAP_SIDE, CELL_MM};
use cambrain_khepera::{Object, ObjectKind, World};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use crate::{arenas, REACH_MM};

/// Set in every seed that training and validation draw (never in a test
/// arena's seed).
pub const TRAINING_SEED_BIT: u64 = 1 << 63;

/// Cells of clearance the robot needs (as the start-pose rule: KSim's
/// collision points are 15 cells from its centre).
const ROBOT_CLEARANCE_CELLS: u8 = 17;

/// Draws thrown away before a generator gives up (it never has in testing:
/// most kinds pass on the first or second draw).
const MAX_DRAWS: u32 = 200;

/// What an arena is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ArenaKind {
    /// A room cluttered with bricks, short walls and corks.
    Room,
    /// A corridor 140 mm wide with three to six turns.
    Corridor,
    /// A maze of 200 mm cells with a few loops.
    Maze,
    /// A lamp anywhere (corners and walls included) in a room with a few
    /// obstacles.
    Lamp,
    /// A lamp anywhere (corners and walls included) in an empty room.
    OpenLamp,
    /// A survival arena: obstacles, and a lamp near a corner with its 150 mm
    /// recharge area kept clear.
    Survival,
    /// A lamp at least 250 mm from every wall, out of sight of a robot that
    /// keeps to the walls, in an empty room. (Last, so that adding it left
    /// the other kinds' seeds unchanged.)
    MiddleLamp,
}

impl ArenaKind {
    /// Every kind, in order.
    pub const ALL: [ArenaKind; 7] = [
        ArenaKind::Room,
        ArenaKind::Corridor,
        ArenaKind::Maze,
        ArenaKind::Lamp,
        ArenaKind::OpenLamp,
        ArenaKind::Survival,
        ArenaKind::MiddleLamp,
    ];

    /// Its name in files and on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            ArenaKind::Room => "room",
            ArenaKind::Corridor => "corridor",
            ArenaKind::Maze => "maze",
            ArenaKind::Lamp => "lamp",
            ArenaKind::OpenLamp => "open_lamp",
            ArenaKind::Survival => "survival",
            ArenaKind::MiddleLamp => "middle_lamp",
        }
    }
}

impl fmt::Display for ArenaKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ArenaKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let s = s.replace('-', "_");
        Self::ALL.into_iter().find(|k| k.name() == s).ok_or_else(|| {
            let all: Vec<&str> = Self::ALL.iter().map(|k| k.name()).collect();
            format!("{s:?}: not an arena kind (one of {})", all.join(", "))
        })
    }
}

/// The arena of `kind` for `seed`, named `<kind>-<seed>`.
pub fn generate(kind: ArenaKind, seed: u64) -> World {
    let mut r = Pcg64Mcg::seed_from_u64(crate::splitmix(seed ^ (kind as u64 + 1).wrapping_mul(0x9e37_79b9)));
    let name = format!("{kind}-{seed}");
    for _ in 0..MAX_DRAWS {
        let world = match kind {
            ArenaKind::Room => World::from_objects(name.clone(), room(&mut r, 12..20)),
            ArenaKind::Corridor => {
                let (objects, inside) = corridor(&mut r);
                sealed(&name, objects, inside)
            }
            ArenaKind::Maze => World::from_objects(name.clone(), maze(&mut r)),
            ArenaKind::Lamp => World::from_objects(name.clone(), with_lamp(&mut r, lamp_anywhere, 4..10, &[])),
            ArenaKind::OpenLamp => World::from_objects(name.clone(), with_lamp(&mut r, lamp_anywhere, 0..1, &[])),
            ArenaKind::MiddleLamp => {
                World::from_objects(name.clone(), with_lamp(&mut r, lamp_in_the_middle, 0..1, &[]))
            }
            ArenaKind::Survival => World::from_objects(
                name.clone(),
                with_lamp(&mut r, lamp_near_corner, 8..13, &SURVIVAL_STARTS),
            ),
        };
        if acceptable(&world, if kind == ArenaKind::Corridor { 0.05 } else { 0.2 }) {
            return world;
        }
    }
    // Fall back to something always acceptable, so a seed never fails.
    let mut w = match kind {
        ArenaKind::Lamp | ArenaKind::OpenLamp | ArenaKind::Survival | ArenaKind::MiddleLamp => arenas::lamp_centre(),
        _ => World::walled(""),
    };
    w.name = format!("{name}-fallback");
    w
}

/// A survival arena with its lamp near `corner` (0 top left, 1 top right, 2
/// bottom right, 3 bottom left, on screen), for `seed`.
pub fn survival_with_corner(corner: u8, seed: u64) -> World {
    let mut r = Pcg64Mcg::seed_from_u64(crate::splitmix(seed ^ 0x5u64.wrapping_mul(0x9e37_79b9) ^ corner as u64));
    let name = format!("survival-{seed}-corner{corner}");
    for _ in 0..MAX_DRAWS {
        let objects = with_lamp(&mut r, |r| corner_spot(r, corner % 4), 8..13, &SURVIVAL_STARTS);
        let world = World::from_objects(name.clone(), objects);
        if acceptable(&world, 0.2) {
            return world;
        }
    }
    arenas::survival_arena()
}

fn obj(kind: ObjectKind, x: f64, y: f64, alpha_deg: i32) -> Object {
    Object {
        kind,
        x: x.round() as i32,
        y: y.round() as i32,
        alpha_deg,
    }
}

/// An obstacle group: a brick, a short wall of 2-5 bricks, or a cork.
fn clutter(r: &mut Pcg64Mcg, x: f64, y: f64, out: &mut Vec<Object>) {
    match r.random_range(0..10) {
        0..=3 => out.push(obj(ObjectKind::Brick, x, y, 15 * r.random_range(0..12))),
        4..=6 => {
            let n = r.random_range(2..=5);
            let vertical = r.random_bool(0.5);
            for k in 0..n {
                let off = (k as f64 - (n - 1) as f64 / 2.0) * 50.0;
                let (bx, by) = if vertical { (x, y + off) } else { (x + off, y) };
                out.push(obj(ObjectKind::Brick, bx, by, if vertical { 90 } else { 0 }));
            }
        }
        _ => out.push(obj(ObjectKind::Cork, x, y, 0)),
    }
}

/// KSim's walls plus `n` obstacle groups whose centres are at least 130 mm
/// apart and keep off `keep_clear` (centre, radius) discs.
fn room_objects(r: &mut Pcg64Mcg, n: std::ops::Range<u32>, keep_clear: &[(f64, f64, f64)]) -> Vec<Object> {
    let mut out = wall_bricks();
    let want = r.random_range(n);
    let mut centres: Vec<(f64, f64)> = Vec::new();
    let mut tries = 0;
    while (centres.len() as u32) < want && tries < 1000 {
        tries += 1;
        let (x, y) = (r.random_range(130.0..870.0), r.random_range(130.0..870.0));
        let far = centres.iter().all(|&(a, b)| (a - x).hypot(b - y) >= 130.0);
        let clear = keep_clear
            .iter()
            .all(|&(a, b, rad)| (a - x).hypot(b - y) >= rad + 110.0);
        if far && clear {
            centres.push((x, y));
            clutter(r, x, y, &mut out);
        }
    }
    out
}

fn room(r: &mut Pcg64Mcg, n: std::ops::Range<u32>) -> Vec<Object> {
    room_objects(r, n, &[])
}

/// The world of `objects` with every free cell that cannot be reached from
/// `inside` (mm) filled: what lies outside a closed corridor is solid, so
/// the robot can only start in the corridor. The file keeps this bitmap.
fn sealed(name: &str, objects: Vec<Object>, inside: (i32, i32)) -> World {
    let drawn = World::from_objects(name, objects);
    let side = BITMAP_SIDE as i32;
    let mut bitmap = drawn.bitmap.clone();
    let mut reach = vec![false; (side * side) as usize];
    let start = ((inside.0 as f64 / CELL_MM) as i32, (inside.1 as f64 / CELL_MM) as i32);
    let mut stack = vec![start];
    reach[(start.1 * side + start.0) as usize] = true;
    while let Some((x, y)) = stack.pop() {
        for (nx, ny) in [(x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)] {
            if (0..side).contains(&nx) && (0..side).contains(&ny) {
                let k = (ny * side + nx) as usize;
                if !reach[k] && !bitmap.get(nx, ny) {
                    reach[k] = true;
                    stack.push((nx, ny));
                }
            }
        }
    }
    for y in 0..side {
        for x in 0..side {
            if !reach[(y * side + x) as usize] {
                bitmap.set(x, y, true);
            }
        }
    }
    World::new(name, bitmap, drawn.objects)
}

/// A corridor along a self-avoiding walk on a 5 x 5 grid of points 200 mm
/// apart, with at least three turns; and a point inside it.
fn corridor(r: &mut Pcg64Mcg) -> (Vec<Object>, (i32, i32)) {
    loop {
        let mut at = (r.random_range(0..5i32), r.random_range(0..5i32));
        let mut path = vec![at];
        let mut dir = (0, 0);
        for _ in 0..12 {
            let mut options: Vec<(i32, i32)> = [(1, 0), (-1, 0), (0, 1), (0, -1)]
                .into_iter()
                .filter(|d| {
                    let n = (at.0 + d.0, at.1 + d.1);
                    (0..5).contains(&n.0) && (0..5).contains(&n.1) && !path.contains(&n)
                })
                .collect();
            if options.is_empty() {
                break;
            }
            // Prefer going on (straight runs of more than one cell).
            if options.contains(&dir) && r.random_bool(0.4) {
                options = vec![dir];
            }
            dir = options[r.random_range(0..options.len())];
            at = (at.0 + dir.0, at.1 + dir.1);
            path.push(at);
        }
        // Keep only the corners of the walk.
        let mut centre: Vec<(i32, i32)> = vec![path[0]];
        for w in path.windows(3) {
            if (w[1].0 - w[0].0, w[1].1 - w[0].1) != (w[2].0 - w[1].0, w[2].1 - w[1].1) {
                centre.push(w[1]);
            }
        }
        centre.push(*path.last().expect("a walk has a start"));
        if path.len() >= 7 && centre.len() >= 5 {
            let pts: Vec<(i32, i32)> = centre.iter().map(|&(i, j)| (100 + 200 * i, 100 + 200 * j)).collect();
            return (arenas::corridor("corridor", &pts).objects, pts[0]);
        }
    }
}

/// A perfect maze of 5 x 5 cells of 200 mm (depth-first), then one to three
/// inner walls knocked out for loops.
fn maze(r: &mut Pcg64Mcg) -> Vec<Object> {
    const N: usize = 5;
    // walls_e[i][j]: wall east of cell (i, j); walls_s: south of it.
    let mut east = [[true; N]; N];
    let mut south = [[true; N]; N];
    let mut seen = [[false; N]; N];
    let mut stack = vec![(r.random_range(0..N), r.random_range(0..N))];
    seen[stack[0].0][stack[0].1] = true;
    while let Some(&(i, j)) = stack.last() {
        let mut next = Vec::new();
        if i + 1 < N && !seen[i + 1][j] {
            next.push((i + 1, j));
        }
        if i > 0 && !seen[i - 1][j] {
            next.push((i - 1, j));
        }
        if j + 1 < N && !seen[i][j + 1] {
            next.push((i, j + 1));
        }
        if j > 0 && !seen[i][j - 1] {
            next.push((i, j - 1));
        }
        if next.is_empty() {
            stack.pop();
            continue;
        }
        let (a, b) = next[r.random_range(0..next.len())];
        match (a as i64 - i as i64, b as i64 - j as i64) {
            (1, 0) => east[i][j] = false,
            (-1, 0) => east[a][b] = false,
            (0, 1) => south[i][j] = false,
            _ => south[a][b] = false,
        }
        seen[a][b] = true;
        stack.push((a, b));
    }
    for _ in 0..r.random_range(1..=3) {
        let (i, j) = (r.random_range(0..N - 1), r.random_range(0..N - 1));
        if r.random_bool(0.5) {
            east[i][j] = false;
        } else {
            south[i][j] = false;
        }
    }
    let mut out = wall_bricks();
    let cell = 200.0;
    for i in 0..N {
        for j in 0..N {
            // A wall of 200 mm is four bricks.
            for k in 0..4 {
                let along = j as f64 * cell + 25.0 + 50.0 * k as f64;
                if i + 1 < N && east[i][j] {
                    out.push(obj(ObjectKind::Brick, (i + 1) as f64 * cell, along, 90));
                }
                let across = i as f64 * cell + 25.0 + 50.0 * k as f64;
                if j + 1 < N && south[i][j] {
                    out.push(obj(ObjectKind::Brick, across, (j + 1) as f64 * cell, 0));
                }
            }
        }
    }
    out
}

/// A lamp spot: a third near a corner, a third along a wall, a third anywhere.
fn lamp_anywhere(r: &mut Pcg64Mcg) -> (f64, f64) {
    match r.random_range(0..3) {
        0 => {
            let c = r.random_range(0..4);
            corner_spot(r, c)
        }
        1 => {
            let along = r.random_range(60.0..940.0);
            let off = r.random_range(60.0..140.0);
            match r.random_range(0..4) {
                0 => (along, off),
                1 => (along, 1000.0 - off),
                2 => (off, along),
                _ => (1000.0 - off, along),
            }
        }
        _ => (r.random_range(60.0..940.0), r.random_range(60.0..940.0)),
    }
}

/// A spot at least 250 mm from every wall: farther than the light sensors
/// see from a path along the walls.
fn lamp_in_the_middle(r: &mut Pcg64Mcg) -> (f64, f64) {
    (r.random_range(250.0..750.0), r.random_range(250.0..750.0))
}

fn lamp_near_corner(r: &mut Pcg64Mcg) -> (f64, f64) {
    let c = r.random_range(0..4);
    corner_spot(r, c)
}

/// A spot 60-200 mm from both walls of corner `c` (0 top left, clockwise).
fn corner_spot(r: &mut Pcg64Mcg, c: u8) -> (f64, f64) {
    let (dx, dy) = (r.random_range(60.0..200.0), r.random_range(60.0..200.0));
    match c {
        0 => (dx, dy),
        1 => (1000.0 - dx, dy),
        2 => (1000.0 - dx, 1000.0 - dy),
        _ => (dx, 1000.0 - dy),
    }
}

/// Where the survival experiment may start the robot (the corner farthest
/// from the lamp, 120 mm from both walls), kept clear in survival arenas.
const SURVIVAL_STARTS: [(f64, f64, f64); 4] = [
    (120.0, 120.0, 60.0),
    (880.0, 120.0, 60.0),
    (120.0, 880.0, 60.0),
    (880.0, 880.0, 60.0),
];

/// A lamp (listed first, as KSim does) and a room around it whose
/// obstacles keep 150 mm off it and off the `clear` discs.
fn with_lamp(
    r: &mut Pcg64Mcg,
    spot: impl Fn(&mut Pcg64Mcg) -> (f64, f64),
    n: std::ops::Range<u32>,
    clear: &[(f64, f64, f64)],
) -> Vec<Object> {
    let (x, y) = spot(r);
    let mut out = vec![obj(ObjectKind::LampOn, x, y, 0)];
    let mut keep = vec![(x, y, 150.0)];
    keep.extend_from_slice(clear);
    out.extend(room_objects(r, n, &keep));
    out
}

/// The checks every generated arena passes: the free space the robot fits in
/// is one region, at least `min_share` of the arena, and a lit lamp (if any)
/// can be reached.
fn acceptable(w: &World, min_share: f64) -> bool {
    let side = BITMAP_SIDE as i32;
    let fits = |x: i32, y: i32| w.clearance(x, y) >= ROBOT_CLEARANCE_CELLS;
    let total = (0..side)
        .flat_map(|y| (0..side).map(move |x| (x, y)))
        .filter(|&(x, y)| fits(x, y))
        .count();
    if (total as f64) < min_share * (side * side) as f64 {
        return false;
    }
    let start = (0..side)
        .flat_map(|y| (0..side).map(move |x| (x, y)))
        .find(|&(x, y)| fits(x, y))
        .expect("some free space");
    let mut seen = vec![false; (side * side) as usize];
    let mut stack = vec![start];
    seen[(start.1 * side + start.0) as usize] = true;
    let mut reached = 0usize;
    while let Some((x, y)) = stack.pop() {
        reached += 1;
        for (nx, ny) in [(x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)] {
            if (0..side).contains(&nx) && (0..side).contains(&ny) {
                let k = (ny * side + nx) as usize;
                if !seen[k] && fits(nx, ny) {
                    seen[k] = true;
                    stack.push((nx, ny));
                }
            }
        }
    }
    if reached != total {
        return false;
    }
    // A lamp: some cell the robot fits in lies within reach of it.
    let reach_cells = (REACH_MM / CELL_MM) as i32 - 5;
    w.lamps().iter().filter(|l| l.on).all(|l| {
        let (cx, cy) = ((l.x / CELL_MM) as i32, (l.y / CELL_MM) as i32);
        (-reach_cells..=reach_cells).any(|dy| {
            (-reach_cells..=reach_cells)
                .any(|dx| dx * dx + dy * dy <= reach_cells * reach_cells && fits(cx + dx, cy + dy))
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use cambrain_khepera::worldfile;

    #[test]
    fn same_seed_same_file_and_every_kind_loads_back() {
        for kind in ArenaKind::ALL {
            for seed in [0, 1, 7, TRAINING_SEED_BIT | 3] {
                let w = generate(kind, seed);
                assert!(!w.name.ends_with("-fallback"), "{kind} {seed}: fell back");
                let a = worldfile::write(&w);
                assert!(
                    a == worldfile::write(&generate(kind, seed)),
                    "{kind} {seed}: not the same file"
                );
                let back = worldfile::parse(&a, "x.world").expect("a generated file loads");
                assert!(
                    worldfile::write(&back) == a,
                    "{kind} {seed}: the file does not round-trip"
                );
            }
            assert!(
                worldfile::write(&generate(kind, 1)) != worldfile::write(&generate(kind, 2)),
                "{kind}: the seed matters"
            );
        }
    }

    #[test]
    fn lamps_lie_in_free_space_anywhere_and_start_poses_can_be_drawn() {
        let mut corners = 0;
        for seed in 0..40 {
            for kind in [
                ArenaKind::Lamp,
                ArenaKind::OpenLamp,
                ArenaKind::Survival,
                ArenaKind::MiddleLamp,
            ] {
                let w = generate(kind, seed);
                assert!(!w.name.ends_with("-fallback"), "{kind} {seed} fell back");
                let lamps: Vec<_> = w.lamps().iter().filter(|l| l.on).collect();
                assert_eq!(lamps.len(), 1, "{kind} {seed}");
                let l = lamps[0];
                assert!((60.0..=940.0).contains(&l.x) && (60.0..=940.0).contains(&l.y));
                // No obstacle of the room within 150 mm of the lamp.
                for o in &w.objects[1..] {
                    if o.x > 30 && o.x < 970 && o.y > 30 && o.y < 970 {
                        assert!(
                            (o.x as f64 - l.x).hypot(o.y as f64 - l.y) >= 150.0,
                            "{kind} {seed}: {o:?}"
                        );
                    }
                }
                assert!(acceptable(&w, 0.2));
                if (l.x < 200.0 || l.x > 800.0) && (l.y < 200.0 || l.y > 800.0) {
                    corners += 1;
                }
                if kind == ArenaKind::MiddleLamp {
                    assert!(
                        (250.0..=750.0).contains(&l.x) && (250.0..=750.0).contains(&l.y),
                        "{seed}: {l:?} is not in the middle"
                    );
                }
            }
        }
        // Survival lamps are all near corners; a third of the others too.
        assert!(corners >= 50, "{corners} lamps near corners");
        let starts = crate::StartPoses::Random {
            region: [60.0, 60.0, 940.0, 940.0],
            away_from_lamp_mm: 200.0,
        };
        for kind in ArenaKind::ALL {
            for seed in 0..10 {
                let w = generate(kind, seed);
                let mut r = Pcg64Mcg::seed_from_u64(seed);
                for t in 0..20 {
                    let p = starts.draw(&w, t, &mut r).expect("a start pose");
                    assert!(w.clearance((p.x / CELL_MM) as i32, (p.y / CELL_MM) as i32) >= ROBOT_CLEARANCE_CELLS);
                }
            }
        }
    }

    #[test]
    fn kinds_parse_by_name() {
        for k in ArenaKind::ALL {
            assert_eq!(k.name().parse::<ArenaKind>(), Ok(k));
        }
        assert!("cave".parse::<ArenaKind>().unwrap_err().contains("room, corridor"));
    }

    #[test]
    fn survival_arenas_put_the_lamp_in_the_corner_asked_for() {
        for c in 0..4u8 {
            let w = survival_with_corner(c, 9);
            let l = w.lamps()[0];
            let (left, top) = (l.x < 500.0, l.y < 500.0);
            assert_eq!(
                (left, top),
                [(true, true), (false, true), (false, false), (true, false)][c as usize]
            );
            assert!(acceptable(&w, 0.2));
        }
    }
}
