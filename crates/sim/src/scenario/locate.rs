//! Mapping byte offsets of a TOML document back to field paths and
//! line/column positions, for error messages.

use std::ops::Range;

use toml::de::{DeTable, DeValue};

/// A position in a text, both 1-based.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct LineColumn {
    /// 1-based line number.
    pub line: usize,
    /// 1-based column, counted in characters.
    pub column: usize,
}

/// The 1-based line and column of byte `offset` in `text` (clamped to the
/// text; never panics on offsets inside a multi-byte character).
pub(crate) fn line_column(text: &str, offset: usize) -> LineColumn {
    let mut offset = offset.min(text.len());
    while offset > 0 && !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    LineColumn { line, column }
}

/// One path segment.
#[derive(Debug, Clone)]
enum Segment {
    Key(String),
    Index(usize),
}

/// Render segments as `obstacles[2].std`.
fn render(segments: &[Segment]) -> String {
    let mut out = String::new();
    for segment in segments {
        match segment {
            Segment::Key(key) => {
                if !out.is_empty() {
                    out.push('.');
                }
                out.push_str(key);
            }
            Segment::Index(index) => {
                out.push('[');
                out.push_str(&index.to_string());
                out.push(']');
            }
        }
    }
    out
}

/// The best match found so far: the smallest span containing the offset.
struct Best {
    length: usize,
    path: String,
}

impl Best {
    fn offer(&mut self, span: &Range<usize>, offset: usize, segments: &[Segment]) {
        let contains =
            span.start <= offset && (offset < span.end || span.is_empty() && offset == span.start);
        if contains && span.len() < self.length {
            self.length = span.len();
            self.path = render(segments);
        }
    }
}

/// The path (`robot.std`, `obstacles[1].mean[0]`) of the innermost key or
/// value whose span contains `offset`; empty for the document root.
pub(crate) fn path_at(table: &DeTable<'_>, offset: usize) -> String {
    let mut best = Best {
        length: usize::MAX,
        path: String::new(),
    };
    let mut segments = Vec::new();
    visit_table(table, offset, &mut segments, &mut best);
    best.path
}

fn visit_table(table: &DeTable<'_>, offset: usize, segments: &mut Vec<Segment>, best: &mut Best) {
    for (key, value) in table.iter() {
        segments.push(Segment::Key(key.get_ref().to_string()));
        best.offer(&key.span(), offset, segments);
        best.offer(&value.span(), offset, segments);
        visit_value(value.get_ref(), offset, segments, best);
        segments.pop();
    }
}

fn visit_value(value: &DeValue<'_>, offset: usize, segments: &mut Vec<Segment>, best: &mut Best) {
    match value {
        DeValue::Table(table) => visit_table(table, offset, segments, best),
        DeValue::Array(items) => {
            for (index, item) in items.iter().enumerate() {
                segments.push(Segment::Index(index));
                best.offer(&item.span(), offset, segments);
                visit_value(item.get_ref(), offset, segments, best);
                segments.pop();
            }
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Guards the 1-based line/column arithmetic used in every syntax error.
    #[test]
    fn line_and_column_are_one_based() {
        let text = "a = 1\nbb = 2\n";
        assert_eq!(line_column(text, 0), LineColumn { line: 1, column: 1 });
        assert_eq!(line_column(text, 6), LineColumn { line: 2, column: 1 });
        assert_eq!(line_column(text, 9), LineColumn { line: 2, column: 4 });
        assert_eq!(line_column(text, 1000), LineColumn { line: 3, column: 1 });
    }

    // Guards the span → field-path mapping for nested tables and arrays.
    #[test]
    fn path_of_nested_value() {
        let text = "x = 1\n[[obs]]\nstd = 1\n[[obs]]\nstd = 2\nmean = [1, 2]\n";
        let table = DeTable::parse(text).expect("valid TOML");
        let offset = text.find("std = 2").expect("present") + 6;
        assert_eq!(path_at(table.get_ref(), offset), "obs[1].std");
        let offset = text.find("2]").expect("present");
        assert_eq!(path_at(table.get_ref(), offset), "obs[1].mean[1]");
    }
}
