//! The world: an occupancy bitmap, the objects drawn on it and the lamps.

use libm::{cos, sin};

/// Side of the arena in mm.
pub const ARENA_MM: f64 = 1000.0;
/// Side of the bitmap in cells.
pub const BITMAP_SIDE: usize = 500;
/// Size of one bitmap cell in mm.
pub const CELL_MM: f64 = 2.0;
/// Shapes are drawn this much larger on every side (mm), as KSim draws them.
const SLACK_MM: f64 = 1.0;
const ROW_WORDS: usize = BITMAP_SIDE.div_ceil(64);

/// Brick size in mm: length along its heading, then width.
pub const BRICK_MM: (f64, f64) = (50.0, 20.0);
/// Cork diameter in mm.
pub const CORK_DIAMETER_MM: f64 = 16.0;

/// The 500 x 500 occupancy bitmap; `true` is an obstacle.
#[derive(Clone, PartialEq, Eq)]
pub struct Bitmap {
    rows: Vec<[u64; ROW_WORDS]>,
}

impl std::fmt::Debug for Bitmap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Bitmap({} obstacle cells)", self.count())
    }
}

impl Default for Bitmap {
    fn default() -> Self {
        Self {
            rows: vec![[0; ROW_WORDS]; BITMAP_SIDE],
        }
    }
}

impl Bitmap {
    /// Whether cell `(x, y)` is an obstacle; outside the bitmap is an obstacle.
    #[inline]
    pub fn get(&self, x: i32, y: i32) -> bool {
        if x < 0 || y < 0 || x >= BITMAP_SIDE as i32 || y >= BITMAP_SIDE as i32 {
            return true;
        }
        let (x, y) = (x as usize, y as usize);
        self.rows[y][x >> 6] >> (x & 63) & 1 == 1
    }
    /// Marks or clears cell `(x, y)`; outside the bitmap is ignored.
    pub fn set(&mut self, x: i32, y: i32, v: bool) {
        if x < 0 || y < 0 || x >= BITMAP_SIDE as i32 || y >= BITMAP_SIDE as i32 {
            return;
        }
        let (x, y) = (x as usize, y as usize);
        let bit = 1u64 << (x & 63);
        if v {
            self.rows[y][x >> 6] |= bit;
        } else {
            self.rows[y][x >> 6] &= !bit;
        }
    }
    /// The obstacle cells as horizontal runs `(x, y, length)`, row by row,
    /// for drawing.
    pub fn runs(&self) -> Vec<(i32, i32, i32)> {
        let side = BITMAP_SIDE as i32;
        let mut out = Vec::new();
        for y in 0..side {
            let mut x = 0;
            while x < side {
                if self.get(x, y) {
                    let start = x;
                    while x < side && self.get(x, y) {
                        x += 1;
                    }
                    out.push((start, y, x - start));
                }
                x += 1;
            }
        }
        out
    }
    /// Number of obstacle cells.
    pub fn count(&self) -> usize {
        self.rows.iter().flatten().map(|w| w.count_ones() as usize).sum()
    }
}

/// The kind of a world object, numbered as in KSim files.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObjectKind {
    /// Type 0: a 20 x 50 mm brick.
    Brick,
    /// Type 1: a lamp that is on.
    LampOn,
    /// Type 2: a cork, a 16 mm disc.
    Cork,
    /// Type 3: a lamp that is off.
    LampOff,
}

impl ObjectKind {
    /// The KSim type number.
    pub fn code(&self) -> u8 {
        match self {
            ObjectKind::Brick => 0,
            ObjectKind::LampOn => 1,
            ObjectKind::Cork => 2,
            ObjectKind::LampOff => 3,
        }
    }
    /// The kind of a KSim type number.
    pub fn from_code(c: i64) -> Option<Self> {
        Some(match c {
            0 => ObjectKind::Brick,
            1 => ObjectKind::LampOn,
            2 => ObjectKind::Cork,
            3 => ObjectKind::LampOff,
            _ => return None,
        })
    }
}

/// An object: its kind, centre in mm and heading in degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Object {
    /// What it is.
    pub kind: ObjectKind,
    /// Centre x in mm.
    pub x: i32,
    /// Centre y in mm (growing downwards).
    pub y: i32,
    /// Heading in degrees, counter-clockwise on screen.
    pub alpha_deg: i32,
}

/// A lamp, as the light sensors see it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lamp {
    /// Centre x in mm.
    pub x: f64,
    /// Centre y in mm.
    pub y: f64,
    /// Whether it shines.
    pub on: bool,
}

/// A world: bitmap, objects, lamps, and what KSim's file header carries.
#[derive(Clone, Debug)]
pub struct World {
    /// Where it came from (a file path, or a name), for messages.
    pub name: String,
    /// The occupancy bitmap that the sensors and collisions read.
    pub bitmap: Bitmap,
    /// The objects, in file order.
    pub objects: Vec<Object>,
    /// The construction kit's default name and heading for brick, lamp, cork
    /// (KSim file header; kept so a file round-trips).
    pub kit: [(String, i32); 3],
    /// KSim's `currentObjectType` header field.
    pub current_object_type: i32,
    lamps: Vec<Lamp>,
    clearance: Vec<u8>,
}

impl World {
    /// A world from a bitmap and objects (the bitmap is used as given).
    pub fn new(name: impl Into<String>, bitmap: Bitmap, objects: Vec<Object>) -> Self {
        let mut w = Self {
            name: name.into(),
            bitmap,
            objects,
            kit: [("brick".into(), 0), ("lamp".into(), 0), ("cork".into(), 0)],
            current_object_type: 0,
            lamps: Vec::new(),
            clearance: Vec::new(),
        };
        w.refresh();
        w
    }

    /// A world whose bitmap is drawn from its objects.
    pub fn from_objects(name: impl Into<String>, objects: Vec<Object>) -> Self {
        let mut bitmap = Bitmap::default();
        for o in &objects {
            rasterise(&mut bitmap, o);
        }
        Self::new(name, bitmap, objects)
    }

    /// An empty arena with a wall of bricks around it, as KSim's default world.
    pub fn walled(name: impl Into<String>) -> Self {
        Self::from_objects(name, wall_bricks())
    }

    /// Recomputes the lamp list and the clearance map after a change.
    pub fn refresh(&mut self) {
        self.lamps = self
            .objects
            .iter()
            .filter(|o| matches!(o.kind, ObjectKind::LampOn | ObjectKind::LampOff))
            .map(|o| Lamp {
                x: o.x as f64,
                y: o.y as f64,
                on: o.kind == ObjectKind::LampOn,
            })
            .collect();
        self.clearance = clearance_map(&self.bitmap);
    }

    /// The lamps, in file order.
    pub fn lamps(&self) -> &[Lamp] {
        &self.lamps
    }

    /// Chebyshev distance in cells from cell `(x, y)` to the nearest obstacle
    /// (cells outside the bitmap count as obstacles), capped at 255.
    #[inline]
    pub fn clearance(&self, x: i32, y: i32) -> u8 {
        if x < 0 || y < 0 || x >= BITMAP_SIDE as i32 || y >= BITMAP_SIDE as i32 {
            return 0;
        }
        self.clearance[y as usize * BITMAP_SIDE + x as usize]
    }
}

/// KSim's default world walls: bricks along the four sides.
pub fn wall_bricks() -> Vec<Object> {
    let mut v = Vec::new();
    for k in 0..20 {
        let c = 25 + 50 * k;
        for (x, y, a) in [(c, 10, 0), (c, 990, 0), (10, c, 90), (990, c, 90)] {
            v.push(Object {
                kind: ObjectKind::Brick,
                x,
                y,
                alpha_deg: a,
            });
        }
    }
    v
}

/// Draws an object into the bitmap: a cell is filled when its centre lies in
/// the object's shape grown by [`SLACK_MM`] (bricks: rotated 50 x 20 mm
/// rectangles; corks and lamps: 16 mm discs).
///
/// Object headings turn clockwise on screen here: drawn that way our bitmaps
/// agree with the scanned bitmaps of KSim's own files on 90-97 % of obstacle
/// cells, drawn counter-clockwise only on 36-58 % of them for worlds with
/// slanted bricks (`Y.world`, `chaos.world`).
pub fn rasterise(bitmap: &mut Bitmap, o: &Object) {
    let (cx, cy) = (o.x as f64, o.y as f64);
    let a = -(o.alpha_deg as f64).to_radians();
    let (ca, sa) = (cos(a), sin(a));
    let (half_l, half_w, radius) = match o.kind {
        ObjectKind::Brick => (BRICK_MM.0 / 2.0, BRICK_MM.1 / 2.0, 0.0),
        _ => (0.0, 0.0, CORK_DIAMETER_MM / 2.0),
    };
    let reach = (half_l.hypot(half_w)).max(radius) + SLACK_MM + CELL_MM;
    let lo = |v: f64| ((v - reach) / CELL_MM).floor() as i32;
    let hi = |v: f64| ((v + reach) / CELL_MM).ceil() as i32;
    for py in lo(cy)..=hi(cy) {
        for px in lo(cx)..=hi(cx) {
            let (mx, my) = ((px as f64 + 0.5) * CELL_MM - cx, (py as f64 + 0.5) * CELL_MM - cy);
            let inside = if radius > 0.0 {
                mx * mx + my * my <= (radius + SLACK_MM) * (radius + SLACK_MM)
            } else {
                let along = mx * ca - my * sa;
                let across = mx * sa + my * ca;
                along.abs() <= half_l + SLACK_MM && across.abs() <= half_w + SLACK_MM
            };
            if inside {
                bitmap.set(px, py, true);
            }
        }
    }
}

fn clearance_map(b: &Bitmap) -> Vec<u8> {
    // The two-pass chamfer with unit steps in all eight directions, a row at
    // a time: each cell first from the three cells of the row before (in
    // this pass's direction), then along its row. It gives the same map as
    // the cell-at-a-time scan it replaced (a test compares the two), in a
    // fraction of the time: a world's map is made whenever a world is built,
    // so every generated arena and every new task at every worker pays it.
    let n = BITMAP_SIDE;
    // Outside the bitmap counts as an obstacle: a free cell starts at its
    // distance to the outside.
    let across: Vec<u8> = (0..n).map(|x| (x.min(n - 1 - x) + 1).min(255) as u8).collect();
    let mut d = vec![0u8; n * n];
    for (y, row) in d.chunks_exact_mut(n).enumerate() {
        let down = (y.min(n - 1 - y) + 1).min(255) as u8;
        let words = &b.rows[y];
        for (x, (v, &a)) in row.iter_mut().zip(&across).enumerate() {
            let obstacle = words[x >> 6] >> (x & 63) & 1 == 1;
            *v = if obstacle { 0 } else { a.min(down) };
        }
    }
    // From the row before (`prev`) into `row`, then along `row`.
    fn from_row(prev: &[u8], row: &mut [u8]) {
        let n = row.len();
        row[0] = row[0].min(prev[0].min(prev[1]).saturating_add(1));
        for x in 1..n - 1 {
            let m = prev[x - 1].min(prev[x]).min(prev[x + 1]);
            row[x] = row[x].min(m.saturating_add(1));
        }
        row[n - 1] = row[n - 1].min(prev[n - 2].min(prev[n - 1]).saturating_add(1));
    }
    // Down the rows, left to right along each.
    for y in 0..n {
        let (done, rest) = d.split_at_mut(y * n);
        let row = &mut rest[..n];
        if y > 0 {
            from_row(&done[(y - 1) * n..], row);
        }
        for x in 1..n {
            row[x] = row[x].min(row[x - 1].saturating_add(1));
        }
    }
    // Up the rows, right to left along each.
    for y in (0..n).rev() {
        let (head, tail) = d.split_at_mut((y + 1) * n);
        let row = &mut head[y * n..];
        if y + 1 < n {
            from_row(&tail[..n], row);
        }
        for x in (0..n - 1).rev() {
            row[x] = row[x].min(row[x + 1].saturating_add(1));
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cell-at-a-time scan that the row-at-a-time map replaced, kept to
    /// show that the two agree.
    fn clearance_map_by_cell(b: &Bitmap) -> Vec<u8> {
        // Two-pass chamfer with unit steps in all eight directions: Chebyshev distance.
        let n = BITMAP_SIDE;
        let mut d = vec![255u8; n * n];
        for y in 0..n {
            for x in 0..n {
                let edge = x.min(y).min(n - 1 - x).min(n - 1 - y) + 1;
                let v = if b.get(x as i32, y as i32) {
                    0
                } else {
                    edge.min(255) as u8
                };
                d[y * n + x] = v;
            }
        }
        let at = |x: isize, y: isize| -> Option<usize> {
            (x >= 0 && y >= 0 && (x as usize) < n && (y as usize) < n).then(|| y as usize * n + x as usize)
        };
        for pass in 0..2 {
            let ys: Vec<usize> = if pass == 0 {
                (0..n).collect()
            } else {
                (0..n).rev().collect()
            };
            let xs: Vec<usize> = if pass == 0 {
                (0..n).collect()
            } else {
                (0..n).rev().collect()
            };
            let dy: isize = if pass == 0 { -1 } else { 1 };
            for &y in &ys {
                for &x in &xs {
                    let (xi, yi) = (x as isize, y as isize);
                    let mut best = d[y * n + x];
                    for (ox, oy) in [(-dy, 0), (-1, dy), (0, dy), (1, dy)] {
                        if let Some(j) = at(xi + ox, yi + oy) {
                            best = best.min(d[j].saturating_add(1));
                        }
                    }
                    d[y * n + x] = best;
                }
            }
        }
        d
    }

    #[test]
    fn the_clearance_map_by_rows_is_the_map_by_cells() {
        use rand::{Rng, SeedableRng};
        let mut r = rand_pcg::Pcg64Mcg::seed_from_u64(5);
        let mut worlds = vec![
            World::walled("walled"),
            World::new("empty", Bitmap::default(), Vec::new()),
        ];
        for density in [0.0005, 0.002, 0.01, 0.05, 0.3] {
            let mut b = Bitmap::default();
            for y in 0..BITMAP_SIDE as i32 {
                for x in 0..BITMAP_SIDE as i32 {
                    if r.random_bool(density) {
                        b.set(x, y, true);
                    }
                }
            }
            worlds.push(World::new(format!("random {density}"), b, Vec::new()));
        }
        let mut full = Bitmap::default();
        for y in 0..BITMAP_SIDE as i32 {
            for x in 0..BITMAP_SIDE as i32 {
                full.set(x, y, true);
            }
        }
        worlds.push(World::new("full", full, Vec::new()));
        for w in &worlds {
            assert!(
                clearance_map(&w.bitmap) == clearance_map_by_cell(&w.bitmap),
                "{}",
                w.name
            );
        }
        // Far from every obstacle the map is capped: some cell of the empty
        // world is 250 cells from the nearest edge.
        assert_eq!(worlds[1].clearance.iter().copied().max(), Some(250));
    }

    #[test]
    fn clearance_is_chebyshev_distance_to_obstacles_and_edges() {
        let mut b = Bitmap::default();
        b.set(100, 100, true);
        let w = World::new("t", b, vec![]);
        assert_eq!(w.clearance(100, 100), 0);
        assert_eq!(w.clearance(103, 98), 3);
        assert_eq!(w.clearance(96, 104), 4);
        assert_eq!(w.clearance(0, 300), 1, "the edge counts as an obstacle");
        assert_eq!(w.clearance(250, 499), 1);
        assert_eq!(w.clearance(-1, 3), 0);
    }

    fn brick_at_centre(alpha_deg: i32) -> Bitmap {
        let mut b = Bitmap::default();
        rasterise(
            &mut b,
            &Object {
                kind: ObjectKind::Brick,
                x: 500,
                y: 500,
                alpha_deg,
            },
        );
        b
    }

    #[test]
    fn bricks_cover_50_by_20_mm() {
        let b = brick_at_centre(0);
        // 50 x 20 mm grown by 1 mm on each side (inclusive): cell centres within
        // 26 mm along and 11 mm across: cells 237..=262 by 244..=255.
        assert_eq!(b.count(), 26 * 12);
        assert!(b.get(237, 244) && b.get(262, 255) && !b.get(263, 250) && !b.get(250, 256));
        let b = brick_at_centre(90);
        assert!(b.get(250, 262) && !b.get(256, 250));
    }
}
