//! Contour error at step edges as the edge's displacement, in pixels and in texels.
//!
//! Under strong magnification a contour's T goes from 0 to full scale within a pixel, so a
//! fixed-point T that lands on the other side of the edge at one pixel is a 255-code error
//! that says nothing about what a viewer sees: the edge moved by a fraction of a pixel.
//! This module measures that motion (docs/ARCHITECTURE.md section 2, "Contour edge
//! displacement"):
//!
//! - An *edge crossing* lies between two contour fragments of one plane that are
//!   neighbours along a row or a column, where T crosses half scale (127.5 codes): one at
//!   or above it, the other below. Its position on the line is found by linear
//!   interpolation of T between the two pixel centres; its direction is rising or falling.
//! - Each crossing of the f64 reference is matched to the nearest crossing of the same
//!   direction of the fixed-point T on the same line (same plane, same row or column)
//!   within [`MATCH_RADIUS`] pixels. The distance is the displacement in pixels; times the
//!   level-0 texel distance between the pair's two reference samples it is the
//!   displacement in texels. A reference crossing with no partner is *lost*; a fixed-point
//!   crossing with no reference one within the radius is *spurious*.
//!
//! Fragments arrive in row order (a streamed frame adds its bands in order); only the
//! previous row and the column crossings of the last few rows are kept, so the memory is
//! that of a few rows whatever the frame's height.

use serde::Serialize;
use std::collections::BTreeMap;
use tex_ref::RefSample;

/// Half scale of an 8-bit T, the edge's level (eq. 5: `T = 1/2` where `t = 1/2`).
pub const HALF: f64 = 127.5;

/// How far (pixels, along the line) a fixed-point crossing may sit from a reference one
/// and still be its partner.
pub const MATCH_RADIUS: f64 = 4.0;

/// The edge displacement figures of a frame's contour fragments.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct EdgeReport {
    /// Reference crossings (rows and columns).
    pub edges: usize,
    /// Reference crossings matched to a fixed-point one.
    pub matched: usize,
    /// Max and mean over matched crossings of the displacement, pixels.
    pub max_px: f64,
    pub mean_px: f64,
    /// Same, level-0 texels.
    pub max_texels: f64,
    pub mean_texels: f64,
    /// Reference crossings with no fixed-point partner within [`MATCH_RADIUS`].
    pub lost: usize,
    /// Fixed-point crossings with no reference one within [`MATCH_RADIUS`].
    pub spurious: usize,
}

#[derive(Clone, Copy, Debug)]
struct Point {
    x: u32,
    plane: u16,
    reference: f64,
    fixed: f64,
    u: f64,
    v: f64,
}

#[derive(Clone, Copy, Debug)]
struct Crossing {
    /// Position on the line, pixels (the pair's first pixel plus the interpolated part).
    pos: f64,
    rising: bool,
    /// Level-0 texels per pixel between the pair's two reference samples.
    texels_per_px: f64,
    /// The pair's first row (column crossings) or 0 (row crossings).
    first: u32,
    plane: u16,
    reference: bool,
    done: bool,
}

/// Streams fragments row by row; see the module documentation.
#[derive(Clone, Debug, Default)]
pub struct EdgeAcc {
    row_y: Option<u32>,
    row: Vec<Point>,
    prev_y: Option<u32>,
    prev: Vec<Point>,
    /// Column crossings not yet settled, per (plane, column).
    columns: BTreeMap<(u16, u32), Vec<Crossing>>,
    edges: usize,
    matched: usize,
    lost: usize,
    spurious: usize,
    sum_px: f64,
    max_px: f64,
    sum_tx: f64,
    max_tx: f64,
}

fn crossing_of(a: f64, b: f64) -> Option<(f64, bool)> {
    ((a >= HALF) != (b >= HALF)).then(|| ((HALF - a) / (b - a), b > a))
}

/// The crossings of the reference and of the fixed-point T between two neighbours.
fn pair(a: &Point, b: &Point, first: f64, row: u32, out: &mut Vec<Crossing>) {
    let texels_per_px = ((b.u - a.u).powi(2) + (b.v - a.v).powi(2)).sqrt();
    for (reference, ta, tb) in [(true, a.reference, b.reference), (false, a.fixed, b.fixed)] {
        if let Some((p, rising)) = crossing_of(ta, tb) {
            out.push(Crossing {
                pos: first + p,
                rising,
                texels_per_px,
                first: row,
                plane: a.plane,
                reference,
                done: false,
            });
        }
    }
}

impl EdgeAcc {
    /// Adds one contour fragment: its pixel, plane, reference sample and fixed-point T.
    /// Fragments must come in row order and, within a row, in column order.
    pub fn add(&mut self, x: u32, y: u32, plane: u16, s: &RefSample, fixed_t: u32) {
        if self.row_y != Some(y) {
            self.end_row();
            self.row_y = Some(y);
        }
        self.row.push(Point { x, plane, reference: s.rgbt[3], fixed: fixed_t as f64, u: s.u, v: s.v });
    }

    /// Settles the current row: its row crossings, the column crossings between it and the
    /// row above, and every column crossing no later row can match.
    fn end_row(&mut self) {
        let Some(y) = self.row_y.take() else { return };
        let mut row = std::mem::take(&mut self.row);
        row.sort_by_key(|p| (p.plane, p.x));
        // Row crossings: the whole line is here.
        let mut line = Vec::new();
        for w in row.windows(2) {
            if w[0].plane == w[1].plane && w[1].x == w[0].x + 1 {
                pair(&w[0], &w[1], w[0].x as f64, 0, &mut line);
            }
        }
        self.settle_line(&mut line, None);
        // Column crossings between the row above and this one.
        if self.prev_y.is_some_and(|p| p + 1 == y) {
            let mut j = 0;
            for b in &row {
                while j < self.prev.len() && (self.prev[j].plane, self.prev[j].x) < (b.plane, b.x) {
                    j += 1;
                }
                if j < self.prev.len() && self.prev[j].plane == b.plane && self.prev[j].x == b.x {
                    let mut found = Vec::new();
                    pair(&self.prev[j], b, (y - 1) as f64, y - 1, &mut found);
                    if !found.is_empty() {
                        self.columns.entry((b.plane, b.x)).or_default().extend(found);
                    }
                }
            }
        }
        // A column crossing of pair rows (r, r + 1) can be matched by crossings of pairs up
        // to (r + R + 1, r + R + 2), R = MATCH_RADIUS; pairs up to (y - 1, y) are in. A
        // crossing is kept until every crossing it could partner is settled.
        let radius = MATCH_RADIUS as u32;
        let settled = y.saturating_sub(radius + 1);
        let mut columns = std::mem::take(&mut self.columns);
        for line in columns.values_mut() {
            self.settle_line(line, Some(settled));
            line.retain(|c| c.first + 2 * radius + 2 >= y);
        }
        columns.retain(|_, l| !l.is_empty());
        self.columns = columns;
        self.prev = row;
        self.prev_y = Some(y);
    }

    /// Matches the crossings of one line whose pair starts before `before` (all when
    /// `None`) and that are not yet done.
    fn settle_line(&mut self, line: &mut [Crossing], before: Option<u32>) {
        for i in 0..line.len() {
            let c = line[i];
            if c.done || before.is_some_and(|b| c.first >= b) {
                continue;
            }
            let partner = line
                .iter()
                .filter(|o| o.plane == c.plane && o.reference != c.reference && o.rising == c.rising)
                .map(|o| (o.pos - c.pos).abs())
                .filter(|d| *d <= MATCH_RADIUS)
                .fold(None, |m: Option<f64>, d| Some(m.map_or(d, |m| m.min(d))));
            match (c.reference, partner) {
                (true, Some(d)) => {
                    self.edges += 1;
                    self.matched += 1;
                    self.sum_px += d;
                    self.max_px = self.max_px.max(d);
                    let t = d * c.texels_per_px;
                    self.sum_tx += t;
                    self.max_tx = self.max_tx.max(t);
                }
                (true, None) => {
                    self.edges += 1;
                    self.lost += 1;
                }
                (false, None) => self.spurious += 1,
                (false, Some(_)) => {}
            }
            line[i].done = true;
        }
    }

    pub fn finish(&self) -> EdgeReport {
        let mut a = self.clone();
        a.end_row();
        let mut columns = std::mem::take(&mut a.columns);
        for line in columns.values_mut() {
            a.settle_line(line, None);
        }
        let n = a.matched.max(1) as f64;
        EdgeReport {
            edges: a.edges,
            matched: a.matched,
            max_px: a.max_px,
            mean_px: a.sum_px / n,
            max_texels: a.max_tx,
            mean_texels: a.sum_tx / n,
            lost: a.lost,
            spurious: a.spurious,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t: f64, u: f64, v: f64) -> RefSample {
        RefSample { u, v, contour_active: true, ..RefSample::of_colour([0.0, 0.0, 0.0, t]) }
    }

    /// A vertical step edge at `edge` (pixels) in the reference and at `edge + shift` in
    /// the fixed T, both a linear ramp of `slope` codes per pixel, over `w` x `h` pixels,
    /// 0.5 texels per pixel.
    fn ramp(w: u32, h: u32, edge: f64, shift: f64, slope: f64) -> EdgeReport {
        let mut acc = EdgeAcc::default();
        for y in 0..h {
            for x in 0..w {
                let r = (HALF + slope * (x as f64 - edge)).clamp(0.0, 255.0);
                let f = (HALF + slope * (x as f64 - edge - shift)).clamp(0.0, 255.0).round();
                acc.add(x, y, 0, &sample(r, x as f64 * 0.5, y as f64 * 0.5), f as u32);
            }
        }
        acc.finish()
    }

    #[test]
    fn a_shifted_ramp_reports_its_shift() {
        // Slope 100 codes per pixel (no clamp within the crossing pair: a clamped pixel
        // bends the interpolation); the fixed edge 0.25 px to the right.
        let e = ramp(16, 5, 7.3, 0.25, 100.0);
        assert_eq!((e.edges, e.matched, e.lost, e.spurious), (5, 5, 0, 0));
        // Rounding the fixed T moves its crossing by up to 0.5 / 100 px.
        assert!((e.max_px - 0.25).abs() < 0.006, "{e:?}");
        assert!((e.max_texels - 0.125).abs() < 0.003, "{e:?}");
        assert!((e.mean_px - e.max_px).abs() < 1e-9);
    }

    #[test]
    fn a_step_flipped_by_one_pixel_is_one_pixel_not_255_codes() {
        // Slope so steep that T is 0 or 255 at every pixel; the fixed edge a pixel on.
        let e = ramp(12, 3, 5.5, 1.0, 1e6);
        assert_eq!((e.edges, e.matched), (3, 3));
        assert!((e.max_px - 1.0).abs() < 1e-9, "{e:?}");
    }

    #[test]
    fn identical_t_gives_zero_and_column_edges_count() {
        // A horizontal edge: crossings between rows, one per column.
        let mut acc = EdgeAcc::default();
        for y in 0..10u32 {
            for x in 0..6u32 {
                let t = if y < 4 { 0.0 } else { 255.0 };
                acc.add(x, y, 3, &sample(t, 0.0, y as f64), t as u32);
            }
        }
        let e = acc.finish();
        assert_eq!((e.edges, e.matched, e.lost, e.spurious), (6, 6, 0, 0));
        assert_eq!(e.max_px, 0.0);
    }

    #[test]
    fn a_vanished_edge_is_lost_and_an_extra_one_spurious() {
        let mut acc = EdgeAcc::default();
        for x in 0..20u32 {
            let r = if x < 5 { 0.0 } else { 255.0 };
            let f = if (12..14).contains(&x) { 0 } else { 255 };
            acc.add(x, 0, 0, &sample(r, x as f64, 0.0), f);
        }
        let e = acc.finish();
        // Reference: one rising edge at 4.5, lost. Fixed: falling at 11.5, rising at 13.5.
        assert_eq!((e.edges, e.matched, e.lost, e.spurious), (1, 0, 1, 2), "{e:?}");
    }

    #[test]
    fn planes_and_gaps_do_not_pair() {
        let mut acc = EdgeAcc::default();
        // Two planes interleaved per pixel, each constant: no crossing, though T flips
        // between them; a gap at x = 3 in plane 0 breaks the line.
        for x in 0..8u32 {
            acc.add(x, 0, 0, &sample(if x < 4 { 0.0 } else { 255.0 }, 0.0, 0.0), 0);
            acc.add(x, 0, 1, &sample(255.0, 0.0, 0.0), 255);
        }
        let e = acc.finish();
        assert_eq!((e.edges, e.lost, e.spurious), (1, 1, 0));
        let mut acc = EdgeAcc::default();
        for x in [0u32, 1, 2, 4, 5] {
            let t = if x < 3 { 0.0 } else { 255.0 };
            acc.add(x, 0, 0, &sample(t, 0.0, 0.0), t as u32);
        }
        assert_eq!(acc.finish().edges, 0);
    }
}
