//! KSim 2.0 `.world` files.
//!
//! Layout (as `WriteWorldToFile` writes it):
//! 1. `hasObjects,currentObjectType`
//! 2. three construction-kit defaults, each a name line and a heading line
//!    (brick, lamp, cork);
//! 3. the bitmap: 16 x 500 hex words, comma-separated, word `i` of row `j` at
//!    position `500 * i + j`, bit `x % 32` of word `x / 32` for column `x`
//!    (files written on 64-bit hosts hold sign-extended 64-bit words: only the
//!    low 32 bits count);
//! 4. the objects, `type,X,Y,alphaDegrees,hasNext`, the last with `hasNext` 0.
//!
//! Some files put the first object on the bitmap's line, right after its last
//! comma, so the reader takes the file after the header as one stream of
//! comma- and line-separated fields, remembering each field's line.

use std::fmt::Write as _;
use std::path::Path;

use thiserror::Error;

use crate::world::{Bitmap, Object, ObjectKind, World, BITMAP_SIDE};

const WORDS_PER_ROW: usize = 16;
const BITMAP_WORDS: usize = WORDS_PER_ROW * BITMAP_SIDE;

/// A world file that cannot be used, with where and why.
#[derive(Debug, Error)]
pub enum WorldError {
    /// The file could not be read or written.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The file's content is not a KSim world.
    #[error("{file}:{line}: expected {expected}, found {found}")]
    Syntax {
        /// The file.
        file: String,
        /// 1-based line number.
        line: usize,
        /// What the format needs there.
        expected: String,
        /// What the file has there.
        found: String,
    },
}

/// Reads a world file.
pub fn load(path: &Path) -> Result<World, WorldError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| WorldError::Io {
        file: file.clone(),
        source,
    })?;
    parse(&text, &file)
}

/// Writes a world file.
pub fn save(world: &World, path: &Path) -> Result<(), WorldError> {
    std::fs::write(path, write(world)).map_err(|source| WorldError::Io {
        file: path.display().to_string(),
        source,
    })
}

struct Fields<'a> {
    file: &'a str,
    items: Vec<(usize, &'a str)>,
    pos: usize,
    last_line: usize,
}

impl<'a> Fields<'a> {
    fn err(&self, line: usize, expected: &str, found: &str) -> WorldError {
        WorldError::Syntax {
            file: self.file.to_string(),
            line,
            expected: expected.to_string(),
            found: if found.is_empty() {
                "an empty field".into()
            } else {
                format!("{found:?}")
            },
        }
    }
    fn next(&mut self, expected: &str) -> Result<(usize, &'a str), WorldError> {
        let item = self.items.get(self.pos).copied().ok_or_else(|| WorldError::Syntax {
            file: self.file.to_string(),
            line: self.last_line,
            expected: expected.to_string(),
            found: "the end of the file (is it truncated?)".into(),
        })?;
        self.pos += 1;
        Ok(item)
    }
    fn int(&mut self, expected: &str) -> Result<i64, WorldError> {
        let (line, s) = self.next(expected)?;
        s.trim().parse().map_err(|_| self.err(line, expected, s))
    }
}

/// Parses the text of a world file; `file` names it in errors.
pub fn parse(text: &str, file: &str) -> Result<World, WorldError> {
    let lines: Vec<&str> = text.lines().collect();
    let line_at = |i: usize| lines.get(i).copied().map(str::trim_end);
    let syntax = |line: usize, expected: &str, found: Option<&str>| WorldError::Syntax {
        file: file.to_string(),
        line,
        expected: expected.to_string(),
        found: match found {
            None => "the end of the file (is it truncated?)".into(),
            Some(s) => format!("{s:?}"),
        },
    };
    let head = line_at(0).ok_or_else(|| syntax(1, "the header `hasObjects,currentObjectType`", None))?;
    let parts: Vec<&str> = head.split(',').collect();
    let ints: Option<Vec<i64>> = parts.iter().map(|p| p.trim().parse().ok()).collect();
    let (has_objects, current) = match ints.as_deref() {
        Some([a, b]) if (0..=1).contains(a) => (*a == 1, *b as i32),
        _ => {
            return Err(syntax(
                1,
                "the header `hasObjects,currentObjectType` (two integers, the first 0 or 1)",
                Some(head),
            ))
        }
    };
    let mut kit: [(String, i32); 3] = Default::default();
    for (k, slot) in kit.iter_mut().enumerate() {
        let name = line_at(1 + 2 * k).ok_or_else(|| syntax(2 + 2 * k, "a construction-kit object name", None))?;
        let angle =
            line_at(2 + 2 * k).ok_or_else(|| syntax(3 + 2 * k, "a construction-kit heading in degrees", None))?;
        let angle: i32 = angle.trim().parse().map_err(|_| {
            syntax(
                3 + 2 * k,
                "a construction-kit heading in degrees (an integer)",
                Some(angle),
            )
        })?;
        *slot = (name.trim().to_string(), angle);
    }
    let mut items = Vec::new();
    for (i, l) in lines.iter().enumerate().skip(7) {
        for f in l.trim_end().split(',') {
            items.push((i + 1, f));
        }
        // A trailing comma leaves an empty last field: not a value.
        if l.trim_end().ends_with(',') || l.trim().is_empty() {
            items.pop();
        }
    }
    let mut fields = Fields {
        file,
        items,
        pos: 0,
        last_line: lines.len().max(1),
    };
    let mut bitmap = Bitmap::default();
    for k in 0..BITMAP_WORDS {
        let what = format!("bitmap word {} of {BITMAP_WORDS} (a hex number)", k + 1);
        let (line, s) = fields.next(&what)?;
        let v = u64::from_str_radix(s.trim(), 16).map_err(|_| fields.err(line, &what, s))?;
        let (i, j) = (k / BITMAP_SIDE, k % BITMAP_SIDE);
        let low = v as u32;
        for b in 0..32 {
            let x = i * 32 + b;
            if x < BITMAP_SIDE && low >> b & 1 == 1 {
                bitmap.set(x as i32, j as i32, true);
            }
        }
    }
    let mut objects = Vec::new();
    let mut more = has_objects;
    while more {
        let n = objects.len() + 1;
        let kind_at = fields.items.get(fields.pos).map_or(fields.last_line, |f| f.0);
        let code = fields.int(&format!(
            "the type of object {n} (0 brick, 1 lamp on, 2 cork, 3 lamp off)"
        ))?;
        let kind = ObjectKind::from_code(code)
            .ok_or_else(|| fields.err(kind_at, "an object type 0, 1, 2 or 3", &code.to_string()))?;
        let x = fields.int(&format!("the X (mm) of object {n}"))?;
        let y = fields.int(&format!("the Y (mm) of object {n}"))?;
        let a = fields.int(&format!("the heading (degrees) of object {n}"))?;
        let next_at = fields.items.get(fields.pos).map_or(fields.last_line, |f| f.0);
        let next = fields.int(&format!("the hasNext flag (0 or 1) of object {n}"))?;
        if !(0..=1).contains(&next) {
            return Err(fields.err(next_at, "a hasNext flag 0 or 1", &next.to_string()));
        }
        let coord = |v: i64| i32::try_from(v).ok().filter(|v| v.abs() <= 100_000);
        match (coord(x), coord(y), coord(a)) {
            (Some(x), Some(y), Some(alpha_deg)) => objects.push(Object { kind, x, y, alpha_deg }),
            _ => return Err(fields.err(kind_at, "object coordinates within +-100000", &format!("{x},{y},{a}"))),
        }
        more = next == 1;
    }
    if let Some(&(line, s)) = fields.items.get(fields.pos) {
        return Err(fields.err(line, "the end of the file after the last object (hasNext 0)", s));
    }
    let mut world = World::new(file, bitmap, objects);
    world.kit = kit;
    world.current_object_type = current;
    Ok(world)
}

/// The text of a world file (32-bit bitmap words, one object per line).
pub fn write(world: &World) -> String {
    let mut s = String::with_capacity(64 * 1024);
    let _ = writeln!(s, "{},{}", !world.objects.is_empty() as u8, world.current_object_type);
    for (name, angle) in &world.kit {
        let _ = writeln!(s, "{name}\n{angle}");
    }
    for i in 0..WORDS_PER_ROW {
        for j in 0..BITMAP_SIDE {
            let mut w = 0u32;
            for b in 0..32 {
                let x = i * 32 + b;
                if x < BITMAP_SIDE && world.bitmap.get(x as i32, j as i32) {
                    w |= 1 << b;
                }
            }
            let _ = write!(s, "{w:x},");
        }
    }
    s.push('\n');
    let n = world.objects.len();
    for (k, o) in world.objects.iter().enumerate() {
        let _ = writeln!(
            s,
            "{},{},{},{},{}",
            o.kind.code(),
            o.x,
            o.y,
            o.alpha_deg,
            (k + 1 < n) as u8
        );
    }
    s
}
