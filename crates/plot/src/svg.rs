//! A minimal SVG text writer: numbers with a fixed number of decimals (so
//! the output is byte-for-byte deterministic), XML escaping, and the few
//! elements the figures use.

use crate::colour::PAPER;
use std::fmt::Write as _;

/// Accumulates SVG markup.
pub(crate) struct SvgWriter {
    out: String,
}

/// A number with at most two decimals, trailing zeros removed, `-0` as `0`.
pub(crate) fn num(value: f64) -> String {
    let mut text = format!("{value:.2}");
    if text.contains('.') {
        while text.ends_with('0') {
            text.pop();
        }
        if text.ends_with('.') {
            text.pop();
        }
    }
    if text == "-0" { "0".to_owned() } else { text }
}

/// Escapes `&`, `<`, `>`, `"` and `'` for text and attribute values.
pub(crate) fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            // Control characters other than tab/newline are not allowed in XML 1.0.
            c if c.is_control() && c != '\t' && c != '\n' => {}
            c => out.push(c),
        }
    }
    out
}

/// The `d` attribute of a polyline through `points` (pixel coordinates).
pub(crate) fn polyline_data(points: &[(f64, f64)], closed: bool) -> String {
    let mut d = String::with_capacity(points.len() * 14);
    for (i, (x, y)) in points.iter().enumerate() {
        let _ = write!(
            d,
            "{}{} {}",
            if i == 0 { "M" } else { " L" },
            num(*x),
            num(*y)
        );
    }
    if points.len() == 1 {
        // A zero-length segment: drawn as a dot with round caps.
        let (x, y) = points[0];
        let _ = write!(d, " L{} {}", num(x), num(y));
    }
    if closed {
        d.push_str(" Z");
    }
    d
}

impl SvgWriter {
    /// Starts a document of `width` × `height` pixels with a white background.
    pub(crate) fn new(width: f64, height: f64) -> Self {
        let mut out = String::with_capacity(64 * 1024);
        let _ = write!(
            out,
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
             <svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"{w}\" height=\"{h}\" \
             viewBox=\"0 0 {w} {h}\" font-family=\"DejaVu Sans, Arial, Helvetica, sans-serif\">\n\
             <rect id=\"background\" x=\"0\" y=\"0\" width=\"{w}\" height=\"{h}\" fill=\"{bg}\"/>\n",
            w = num(width),
            h = num(height),
            bg = PAPER
        );
        SvgWriter { out }
    }

    /// Appends raw markup (callers escape their text).
    pub(crate) fn raw(&mut self, markup: &str) {
        self.out.push_str(markup);
    }

    /// `<g attrs>`.
    pub(crate) fn open_group(&mut self, attrs: &str) {
        let _ = writeln!(self.out, "<g {attrs}>");
    }

    /// `</g>`.
    pub(crate) fn close_group(&mut self) {
        self.out.push_str("</g>\n");
    }

    /// `<rect>`.
    pub(crate) fn rect(&mut self, x: f64, y: f64, width: f64, height: f64, attrs: &str) {
        let _ = writeln!(
            self.out,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" {attrs}/>",
            num(x),
            num(y),
            num(width.max(0.0)),
            num(height.max(0.0))
        );
    }

    /// `<circle>`.
    pub(crate) fn circle(&mut self, cx: f64, cy: f64, r: f64, attrs: &str) {
        let _ = writeln!(
            self.out,
            "<circle cx=\"{}\" cy=\"{}\" r=\"{}\" {attrs}/>",
            num(cx),
            num(cy),
            num(r.max(0.0))
        );
    }

    /// `<line>`.
    pub(crate) fn line(&mut self, x1: f64, y1: f64, x2: f64, y2: f64, attrs: &str) {
        let _ = writeln!(
            self.out,
            "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" {attrs}/>",
            num(x1),
            num(y1),
            num(x2),
            num(y2)
        );
    }

    /// `<path d=…>` through pixel `points`.
    pub(crate) fn path(&mut self, points: &[(f64, f64)], closed: bool, attrs: &str) {
        let _ = writeln!(
            self.out,
            "<path d=\"{}\" {attrs}/>",
            polyline_data(points, closed)
        );
    }

    /// `<polygon>` through pixel `points` (used for markers, so that
    /// `<path>` elements stay the curves of the figure).
    pub(crate) fn polygon(&mut self, points: &[(f64, f64)], attrs: &str) {
        let mut list = String::new();
        for (i, (x, y)) in points.iter().enumerate() {
            if i > 0 {
                list.push(' ');
            }
            let _ = write!(list, "{},{}", num(*x), num(*y));
        }
        let _ = writeln!(self.out, "<polygon points=\"{list}\" {attrs}/>");
    }

    /// `<text>` with escaped `content`.
    pub(crate) fn text(&mut self, x: f64, y: f64, content: &str, attrs: &str) {
        let _ = writeln!(
            self.out,
            "<text x=\"{}\" y=\"{}\" {attrs}>{}</text>",
            num(x),
            num(y),
            escape(content)
        );
    }

    /// Closes the document.
    pub(crate) fn finish(mut self) -> String {
        self.out.push_str("</svg>\n");
        self.out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_stable() {
        assert_eq!(num(1.0), "1");
        assert_eq!(num(1.5), "1.5");
        assert_eq!(num(-0.001), "0");
        assert_eq!(num(12.346), "12.35");
        assert_eq!(num(-3.1), "-3.1");
        assert_eq!(num(100.0), "100");
    }

    #[test]
    fn text_is_escaped() {
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
        assert_eq!(escape("x\u{1}y"), "xy");
    }
}
