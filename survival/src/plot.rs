//! A small drawing list that renders to SVG and to PNG, so every figure
//! exists in both formats from one description.
//!
//! Coordinates are pixels, y down. The PNG backend draws text with a built-in
//! 5x7 pixel font (capitals, digits and common punctuation; lower case is
//! drawn as capitals), so no font files are needed.

use std::fmt::Write as _;
use std::io::BufWriter;
use std::path::Path;

/// An RGB colour.
pub type Rgb = [u8; 3];

/// How text is anchored at its point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// The point is the text's left end.
    Start,
    /// The point is the text's centre.
    Middle,
    /// The point is the text's right end.
    End,
}

#[derive(Clone, Debug)]
enum Item {
    Rect {
        x: f64,
        y: f64,
        w: f64,
        h: f64,
        fill: Rgb,
    },
    Line {
        pts: Vec<(f64, f64)>,
        stroke: Rgb,
        width: f64,
    },
    Circle {
        cx: f64,
        cy: f64,
        r: f64,
        fill: Option<Rgb>,
        stroke: Option<Rgb>,
    },
    Text {
        x: f64,
        y: f64,
        size: f64,
        anchor: Anchor,
        text: String,
        colour: Rgb,
    },
}

/// A figure: a size and a list of things to draw, in order.
#[derive(Clone, Debug)]
pub struct Figure {
    w: u32,
    h: u32,
    items: Vec<Item>,
}

/// Maps data coordinates to a pixel rectangle.
#[derive(Clone, Copy, Debug)]
pub struct Axes {
    /// Left pixel.
    pub x0: f64,
    /// Top pixel.
    pub y0: f64,
    /// Width in pixels.
    pub w: f64,
    /// Height in pixels.
    pub h: f64,
    /// Data x at the left edge.
    pub xmin: f64,
    /// Data x at the right edge.
    pub xmax: f64,
    /// Data y at the bottom edge.
    pub ymin: f64,
    /// Data y at the top edge.
    pub ymax: f64,
}

impl Axes {
    /// Pixel x of data x.
    pub fn px(&self, x: f64) -> f64 {
        self.x0 + (x - self.xmin) / (self.xmax - self.xmin).max(1e-12) * self.w
    }
    /// Pixel y of data y.
    pub fn py(&self, y: f64) -> f64 {
        self.y0 + self.h - (y - self.ymin) / (self.ymax - self.ymin).max(1e-12) * self.h
    }
    /// A pixel point of a data point.
    pub fn pt(&self, x: f64, y: f64) -> (f64, f64) {
        (self.px(x), self.py(y))
    }
}

/// Round tick values for a range: about `n` of them at 1, 2 or 5 times a
/// power of ten.
pub fn ticks(min: f64, max: f64, n: usize) -> Vec<f64> {
    let span = (max - min).abs().max(1e-9);
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut v = Vec::new();
    let mut t = (min / step).ceil() * step;
    while t <= max + step * 1e-9 {
        v.push(if t.abs() < step * 1e-9 { 0.0 } else { t });
        t += step;
    }
    v
}

/// A tick label without needless decimals.
pub fn label(v: f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        format!("{}", v.round() as i64)
    } else {
        let s = format!("{v:.2}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

impl Figure {
    /// An empty white figure of `w` x `h` pixels.
    pub fn new(w: u32, h: u32) -> Self {
        let mut f = Figure {
            w,
            h,
            items: Vec::new(),
        };
        f.rect(0.0, 0.0, w as f64, h as f64, [255, 255, 255]);
        f
    }
    /// A filled rectangle.
    pub fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, fill: Rgb) {
        self.items.push(Item::Rect { x, y, w, h, fill });
    }
    /// A polyline.
    pub fn line(&mut self, pts: Vec<(f64, f64)>, stroke: Rgb, width: f64) {
        if pts.len() >= 2 {
            self.items.push(Item::Line { pts, stroke, width });
        }
    }
    /// A circle, filled and/or stroked.
    pub fn circle(&mut self, cx: f64, cy: f64, r: f64, fill: Option<Rgb>, stroke: Option<Rgb>) {
        self.items.push(Item::Circle {
            cx,
            cy,
            r,
            fill,
            stroke,
        });
    }
    /// Text with its baseline at `y`.
    pub fn text(&mut self, x: f64, y: f64, size: f64, anchor: Anchor, text: impl Into<String>, colour: Rgb) {
        self.items.push(Item::Text {
            x,
            y,
            size,
            anchor,
            text: text.into(),
            colour,
        });
    }

    /// A frame with ticks and labels for `ax`.
    pub fn axes(&mut self, ax: &Axes, xlabel: &str, ylabel: &str, yticks: Option<&[(f64, String)]>) {
        let xt: Vec<(f64, String)> = ticks(ax.xmin, ax.xmax, 8).into_iter().map(|t| (t, label(t))).collect();
        self.axes_labelled(ax, xlabel, ylabel, &xt, yticks);
    }

    /// [`Figure::axes`] with the x ticks given: categories, say, each at
    /// its own x with its own name.
    pub fn axes_labelled(
        &mut self,
        ax: &Axes,
        xlabel: &str,
        ylabel: &str,
        xticks: &[(f64, String)],
        yticks: Option<&[(f64, String)]>,
    ) {
        const INK: Rgb = [60, 60, 60];
        const GRID: Rgb = [232, 232, 232];
        for (t, s) in xticks {
            let x = ax.px(*t);
            self.line(vec![(x, ax.y0), (x, ax.y0 + ax.h)], GRID, 1.0);
            self.line(vec![(x, ax.y0 + ax.h), (x, ax.y0 + ax.h + 4.0)], INK, 1.0);
            self.text(x, ax.y0 + ax.h + 17.0, 11.0, Anchor::Middle, s.clone(), INK);
        }
        let auto: Vec<(f64, String)>;
        let yt = match yticks {
            Some(t) => t,
            None => {
                auto = ticks(ax.ymin, ax.ymax, 5).into_iter().map(|t| (t, label(t))).collect();
                &auto
            }
        };
        for (t, s) in yt {
            let y = ax.py(*t);
            self.line(vec![(ax.x0, y), (ax.x0 + ax.w, y)], GRID, 1.0);
            self.line(vec![(ax.x0 - 4.0, y), (ax.x0, y)], INK, 1.0);
            self.text(ax.x0 - 7.0, y + 4.0, 11.0, Anchor::End, s.clone(), INK);
        }
        let (x0, y0, x1, y1) = (ax.x0, ax.y0, ax.x0 + ax.w, ax.y0 + ax.h);
        self.line(vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)], INK, 1.0);
        self.text((x0 + x1) / 2.0, y1 + 34.0, 12.0, Anchor::Middle, xlabel, INK);
        self.text(x0, y0 - 8.0, 12.0, Anchor::Start, ylabel, INK);
    }

    /// A legend: coloured squares with names, one per row from (x, y).
    pub fn legend(&mut self, x: f64, y: f64, entries: &[(&str, Rgb)]) {
        for (i, (name, c)) in entries.iter().enumerate() {
            let yy = y + i as f64 * 18.0;
            self.rect(x, yy - 10.0, 12.0, 12.0, *c);
            self.text(x + 18.0, yy, 12.0, Anchor::Start, *name, [40, 40, 40]);
        }
    }

    /// The SVG text.
    pub fn svg(&self) -> String {
        let hex = |c: &Rgb| format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2]);
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif">"#,
            w = self.w,
            h = self.h
        );
        for it in &self.items {
            match it {
                Item::Rect { x, y, w, h, fill } => {
                    let _ = writeln!(
                        s,
                        r#"<rect x="{x:.1}" y="{y:.1}" width="{w:.1}" height="{h:.1}" fill="{}"/>"#,
                        hex(fill)
                    );
                }
                Item::Line { pts, stroke, width } => {
                    let p: Vec<String> = pts.iter().map(|(x, y)| format!("{x:.1},{y:.1}")).collect();
                    let _ = writeln!(
                        s,
                        r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="{width}" stroke-linejoin="round"/>"#,
                        p.join(" "),
                        hex(stroke)
                    );
                }
                Item::Circle {
                    cx,
                    cy,
                    r,
                    fill,
                    stroke,
                } => {
                    let f = fill.as_ref().map_or("none".to_string(), hex);
                    let st = stroke.as_ref().map_or("none".to_string(), hex);
                    let _ = writeln!(
                        s,
                        r#"<circle cx="{cx:.1}" cy="{cy:.1}" r="{r:.1}" fill="{f}" stroke="{st}" stroke-width="1.5"/>"#
                    );
                }
                Item::Text {
                    x,
                    y,
                    size,
                    anchor,
                    text,
                    colour,
                } => {
                    let a = match anchor {
                        Anchor::Start => "start",
                        Anchor::Middle => "middle",
                        Anchor::End => "end",
                    };
                    let t = text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;");
                    let _ = writeln!(
                        s,
                        r#"<text x="{x:.1}" y="{y:.1}" font-size="{size}" text-anchor="{a}" fill="{}">{t}</text>"#,
                        hex(colour)
                    );
                }
            }
        }
        s.push_str("</svg>\n");
        s
    }

    /// The pixels, row by row.
    pub fn raster(&self) -> Vec<Rgb> {
        let mut cv = Raster {
            w: self.w as i64,
            h: self.h as i64,
            px: vec![[255; 3]; (self.w * self.h) as usize],
        };
        for it in &self.items {
            match it {
                Item::Rect { x, y, w, h, fill } => cv.fill_rect(*x, *y, *w, *h, *fill),
                Item::Line { pts, stroke, width } => {
                    for p in pts.windows(2) {
                        cv.segment(p[0], p[1], *width, *stroke);
                    }
                }
                Item::Circle {
                    cx,
                    cy,
                    r,
                    fill,
                    stroke,
                } => {
                    if let Some(f) = fill {
                        cv.disc(*cx, *cy, *r, *f);
                    }
                    if let Some(st) = stroke {
                        cv.ring(*cx, *cy, *r, *st);
                    }
                }
                Item::Text {
                    x,
                    y,
                    size,
                    anchor,
                    text,
                    colour,
                } => cv.text(*x, *y, *size, *anchor, text, *colour),
            }
        }
        cv.px
    }

    /// Writes both `<stem>.png` and `<stem>.svg`.
    pub fn write(&self, stem: &Path) -> std::io::Result<()> {
        std::fs::write(stem.with_extension("svg"), self.svg())?;
        let file = std::fs::File::create(stem.with_extension("png"))?;
        let mut enc = png::Encoder::new(BufWriter::new(file), self.w, self.h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(std::io::Error::other)?;
        let data: Vec<u8> = self.raster().iter().flatten().copied().collect();
        w.write_image_data(&data).map_err(std::io::Error::other)?;
        w.finish().map_err(std::io::Error::other)
    }
}

struct Raster {
    w: i64,
    h: i64,
    px: Vec<Rgb>,
}

impl Raster {
    fn put(&mut self, x: i64, y: i64, c: Rgb) {
        if x >= 0 && y >= 0 && x < self.w && y < self.h {
            self.px[(y * self.w + x) as usize] = c;
        }
    }
    fn fill_rect(&mut self, x: f64, y: f64, w: f64, h: f64, c: Rgb) {
        let (x0, x1) = (x.round() as i64, (x + w).round().max(x.round() + 1.0) as i64);
        let (y0, y1) = (y.round() as i64, (y + h).round().max(y.round() + 1.0) as i64);
        for yy in y0.max(0)..y1.min(self.h) {
            for xx in x0.max(0)..x1.min(self.w) {
                self.px[(yy * self.w + xx) as usize] = c;
            }
        }
    }
    fn disc(&mut self, cx: f64, cy: f64, r: f64, c: Rgb) {
        for y in (cy - r - 1.0) as i64..=(cy + r + 1.0) as i64 {
            for x in (cx - r - 1.0) as i64..=(cx + r + 1.0) as i64 {
                let d = ((x as f64 + 0.5 - cx).powi(2) + (y as f64 + 0.5 - cy).powi(2)).sqrt();
                if d <= r.max(0.5) {
                    self.put(x, y, c);
                }
            }
        }
    }
    fn ring(&mut self, cx: f64, cy: f64, r: f64, c: Rgb) {
        for y in (cy - r - 2.0) as i64..=(cy + r + 2.0) as i64 {
            for x in (cx - r - 2.0) as i64..=(cx + r + 2.0) as i64 {
                let d = ((x as f64 + 0.5 - cx).powi(2) + (y as f64 + 0.5 - cy).powi(2)).sqrt();
                if (d - r).abs() <= 0.75 {
                    self.put(x, y, c);
                }
            }
        }
    }
    fn segment(&mut self, a: (f64, f64), b: (f64, f64), width: f64, c: Rgb) {
        let n = ((b.0 - a.0).abs().max((b.1 - a.1).abs()) * 2.0).ceil().max(1.0) as usize;
        let half = (width / 2.0).max(0.5);
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let (x, y) = (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
            if half <= 0.75 {
                self.put(x as i64, y as i64, c);
            } else {
                self.disc(x, y, half, c);
            }
        }
    }
    fn text(&mut self, x: f64, y: f64, size: f64, anchor: Anchor, text: &str, c: Rgb) {
        // Glyphs are 5x7 on a 6-pixel advance; scale to the font size.
        let s = (size / 9.0).round().max(1.0) as i64;
        let n = text.chars().count() as i64;
        let width = n * 6 * s - s;
        let x0 = match anchor {
            Anchor::Start => x as i64,
            Anchor::Middle => x as i64 - width / 2,
            Anchor::End => x as i64 - width,
        };
        let top = y as i64 - 7 * s;
        for (i, ch) in text.chars().enumerate() {
            let g = glyph(ch);
            for (row, bits) in g.iter().enumerate() {
                for col in 0..5 {
                    if bits & (0b10000 >> col) != 0 {
                        for dy in 0..s {
                            for dx in 0..s {
                                self.put(x0 + (i as i64 * 6 + col) * s + dx, top + row as i64 * s + dy, c);
                            }
                        }
                    }
                }
            }
        }
    }
}

/// The 5x7 bitmap of a character, one row per byte, bit 4 leftmost.
fn glyph(c: char) -> [u8; 7] {
    match c.to_ascii_uppercase() {
        ' ' => [0; 7],
        '0' => [0b01110, 0b10001, 0b10011, 0b10101, 0b11001, 0b10001, 0b01110],
        '1' => [0b00100, 0b01100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110],
        '2' => [0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0b01000, 0b11111],
        '3' => [0b11110, 0b00001, 0b00001, 0b01110, 0b00001, 0b00001, 0b11110],
        '4' => [0b00010, 0b00110, 0b01010, 0b10010, 0b11111, 0b00010, 0b00010],
        '5' => [0b11111, 0b10000, 0b11110, 0b00001, 0b00001, 0b10001, 0b01110],
        '6' => [0b00110, 0b01000, 0b10000, 0b11110, 0b10001, 0b10001, 0b01110],
        '7' => [0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b01000, 0b01000],
        '8' => [0b01110, 0b10001, 0b10001, 0b01110, 0b10001, 0b10001, 0b01110],
        '9' => [0b01110, 0b10001, 0b10001, 0b01111, 0b00001, 0b00010, 0b01100],
        'A' => [0b01110, 0b10001, 0b10001, 0b11111, 0b10001, 0b10001, 0b10001],
        'B' => [0b11110, 0b10001, 0b10001, 0b11110, 0b10001, 0b10001, 0b11110],
        'C' => [0b01110, 0b10001, 0b10000, 0b10000, 0b10000, 0b10001, 0b01110],
        'D' => [0b11100, 0b10010, 0b10001, 0b10001, 0b10001, 0b10010, 0b11100],
        'E' => [0b11111, 0b10000, 0b10000, 0b11110, 0b10000, 0b10000, 0b11111],
        'F' => [0b11111, 0b10000, 0b10000, 0b11110, 0b10000, 0b10000, 0b10000],
        'G' => [0b01110, 0b10001, 0b10000, 0b10111, 0b10001, 0b10001, 0b01111],
        'H' => [0b10001, 0b10001, 0b10001, 0b11111, 0b10001, 0b10001, 0b10001],
        'I' => [0b01110, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110],
        'J' => [0b00111, 0b00010, 0b00010, 0b00010, 0b00010, 0b10010, 0b01100],
        'K' => [0b10001, 0b10010, 0b10100, 0b11000, 0b10100, 0b10010, 0b10001],
        'L' => [0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b11111],
        'M' => [0b10001, 0b11011, 0b10101, 0b10101, 0b10001, 0b10001, 0b10001],
        'N' => [0b10001, 0b10001, 0b11001, 0b10101, 0b10011, 0b10001, 0b10001],
        'O' => [0b01110, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01110],
        'P' => [0b11110, 0b10001, 0b10001, 0b11110, 0b10000, 0b10000, 0b10000],
        'Q' => [0b01110, 0b10001, 0b10001, 0b10001, 0b10101, 0b10010, 0b01101],
        'R' => [0b11110, 0b10001, 0b10001, 0b11110, 0b10100, 0b10010, 0b10001],
        'S' => [0b01111, 0b10000, 0b10000, 0b01110, 0b00001, 0b00001, 0b11110],
        'T' => [0b11111, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100],
        'U' => [0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01110],
        'V' => [0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01010, 0b00100],
        'W' => [0b10001, 0b10001, 0b10001, 0b10101, 0b10101, 0b10101, 0b01010],
        'X' => [0b10001, 0b10001, 0b01010, 0b00100, 0b01010, 0b10001, 0b10001],
        'Y' => [0b10001, 0b10001, 0b10001, 0b01010, 0b00100, 0b00100, 0b00100],
        'Z' => [0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b10000, 0b11111],
        '.' => [0, 0, 0, 0, 0, 0b01100, 0b01100],
        ',' => [0, 0, 0, 0, 0b01100, 0b00100, 0b01000],
        ':' => [0, 0b01100, 0b01100, 0, 0b01100, 0b01100, 0],
        '-' => [0, 0, 0, 0b11111, 0, 0, 0],
        '+' => [0, 0b00100, 0b00100, 0b11111, 0b00100, 0b00100, 0],
        '=' => [0, 0, 0b11111, 0, 0b11111, 0, 0],
        '_' => [0, 0, 0, 0, 0, 0, 0b11111],
        '/' => [0, 0b00001, 0b00010, 0b00100, 0b01000, 0b10000, 0],
        '(' => [0b00010, 0b00100, 0b01000, 0b01000, 0b01000, 0b00100, 0b00010],
        ')' => [0b01000, 0b00100, 0b00010, 0b00010, 0b00010, 0b00100, 0b01000],
        '%' => [0b11000, 0b11001, 0b00010, 0b00100, 0b01000, 0b10011, 0b00011],
        '#' => [0b01010, 0b01010, 0b11111, 0b01010, 0b11111, 0b01010, 0b01010],
        _ => [0b11111, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b11111],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        assert_eq!(ticks(0.0, 100.0, 5), vec![0.0, 20.0, 40.0, 60.0, 80.0, 100.0]);
        assert_eq!(ticks(0.0, 4690.0, 8), vec![0.0, 1000.0, 2000.0, 3000.0, 4000.0]);
        assert_eq!(label(0.5), "0.5");
        assert_eq!(label(3000.0), "3000");
    }

    #[test]
    fn both_backends_draw_the_same_items() {
        let mut f = Figure::new(40, 20);
        f.rect(2.0, 2.0, 5.0, 5.0, [255, 0, 0]);
        f.line(vec![(0.0, 15.0), (39.0, 15.0)], [0, 0, 255], 1.0);
        f.text(20.0, 12.0, 9.0, Anchor::Start, "A1", [0, 0, 0]);
        let px = f.raster();
        assert_eq!(px[3 * 40 + 3], [255, 0, 0]);
        assert_eq!(px[15 * 40 + 20], [0, 0, 255]);
        assert!(px.contains(&[0, 0, 0]), "text drawn");
        let svg = f.svg();
        assert!(svg.contains("<rect x=\"2.0\"") && svg.contains("<polyline") && svg.contains(">A1</text>"));
    }
}
