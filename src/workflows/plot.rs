//! Two small plots drawn with the project's own bitmap font: a scatter of physical against
//! computed quality with Eq. 6's band, and a bar chart.

use crate::render::text::{draw_text, text_width};
use crate::render::Picture;

const INK: [u8; 3] = [25, 25, 25];

struct Canvas {
    rgba: Vec<u8>,
    w: usize,
    h: usize,
}

impl Canvas {
    fn new(w: usize, h: usize) -> Self {
        Canvas {
            rgba: vec![255; w * h * 4],
            w,
            h,
        }
    }

    fn set(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h {
            let i = (y as usize * self.w + x as usize) * 4;
            self.rgba[i..i + 3].copy_from_slice(&c);
        }
    }

    fn rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: [u8; 3]) {
        for y in y0.min(y1)..=y0.max(y1) {
            for x in x0.min(x1)..=x0.max(x1) {
                self.set(x, y, c);
            }
        }
    }

    fn text(&mut self, x: usize, y: usize, s: &str) {
        draw_text(&mut self.rgba, self.w, x, y, s, 2, INK);
    }

    fn picture(self) -> Picture {
        Picture {
            rgba: self.rgba,
            width: self.w,
            height: self.h,
            views: vec![],
            bar: crate::render::Rect {
                x: 0,
                y: 0,
                w: 0,
                h: 0,
            },
            engine: "cpu".into(),
        }
    }
}

/// Physical quality (y) against the computed measure (x), both over [0, 1], with the band
/// `|Q_PHYS − Q| ≤ tolerance` shaded.
pub fn scatter(points: &[(f32, f32)], tolerance: f32, x_label: &str, title: &str) -> Picture {
    let (w, h) = (640usize, 560usize);
    let (left, top, size) = (70i64, 50i64, 440i64);
    let mut c = Canvas::new(w, h);
    let to_px = |x: f32, y: f32| {
        (
            left + (x.clamp(0.0, 1.0) * size as f32) as i64,
            top + size - (y.clamp(0.0, 1.0) * size as f32) as i64,
        )
    };
    for i in 0..=size {
        let x = i as f32 / size as f32;
        let (px, _) = to_px(x, 0.0);
        let (_, lo) = to_px(x, (x - tolerance).max(0.0));
        let (_, hi) = to_px(x, (x + tolerance).min(1.0));
        c.rect(px, hi, px, lo, [222, 235, 247]);
    }
    c.rect(left, top + size, left + size, top + size, INK);
    c.rect(left, top, left, top + size, INK);
    for t in [0.0f32, 0.5, 1.0] {
        let (px, py) = to_px(t, t);
        c.rect(px, top + size, px, top + size + 5, INK);
        c.rect(left - 5, py, left, py, INK);
        let label = if t == 0.5 {
            "0.5".to_string()
        } else {
            format!("{t:.0}")
        };
        c.text(
            (px as usize).saturating_sub(text_width(&label, 2) / 2),
            (top + size + 10) as usize,
            &label,
        );
        c.text(
            (left as usize).saturating_sub(12 + text_width(&label, 2)),
            (py as usize).saturating_sub(7),
            &label,
        );
    }
    for &(x, y) in points {
        let (px, py) = to_px(x, y);
        c.rect(px - 3, py - 3, px + 3, py + 3, [200, 60, 30]);
    }
    c.text(
        left as usize + size as usize / 2 - text_width(x_label, 2) / 2,
        (top + size + 34) as usize,
        x_label,
    );
    c.text(6, 8, title);
    c.text(left as usize + 8, top as usize + 8, "Q_PHYS");
    c.picture()
}

/// A bar per `(label, value)` over [0, 1].
pub fn bars(items: &[(String, f32)], y_label: &str, title: &str) -> Picture {
    let n = items.len().max(1);
    let (left, top, plot_h) = (60i64, 50i64, 360i64);
    let bar_w = 60i64;
    let w = (left as usize + n * (bar_w as usize + 30) + 40).max(420);
    let h = 560usize;
    let mut c = Canvas::new(w, h);
    c.rect(left, top + plot_h, w as i64 - 20, top + plot_h, INK);
    c.rect(left, top, left, top + plot_h, INK);
    for t in [0.0f32, 0.5, 1.0] {
        let py = top + plot_h - (t * plot_h as f32) as i64;
        c.rect(left - 5, py, left, py, INK);
        let label = if t == 0.5 {
            "0.5".to_string()
        } else {
            format!("{t:.0}")
        };
        c.text(
            (left as usize).saturating_sub(10 + text_width(&label, 2)),
            (py as usize).saturating_sub(7),
            &label,
        );
    }
    for (k, (label, v)) in items.iter().enumerate() {
        let x0 = left + 20 + k as i64 * (bar_w + 30);
        let y0 = top + plot_h - (v.clamp(0.0, 1.0) * plot_h as f32) as i64;
        c.rect(x0, y0, x0 + bar_w, top + plot_h - 1, [49, 104, 142]);
        let value = format!("{v:.2}");
        c.text(x0 as usize + 4, (y0 as usize).saturating_sub(18), &value);
        for (line, part) in label.split('=').enumerate() {
            c.text(
                x0 as usize,
                (top + plot_h + 10 + 18 * line as i64) as usize,
                part,
            );
        }
    }
    c.text(6, 8, title);
    c.text(left as usize + 8, top as usize - 24, y_label);
    c.picture()
}
