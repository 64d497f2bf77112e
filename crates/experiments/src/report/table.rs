//! The one Markdown table helper of the report.

use std::fmt::Write as _;

/// Column alignment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Align {
    /// Text.
    Left,
    /// Numbers.
    Right,
}

/// A Markdown table: a header and rows of cells.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Table {
    columns: Vec<(String, Align)>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with these columns.
    pub fn new(columns: &[(&str, Align)]) -> Self {
        Self {
            columns: columns.iter().map(|(c, a)| ((*c).to_owned(), *a)).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row (missing cells are empty, extra cells are dropped).
    pub fn row(&mut self, cells: Vec<String>) {
        let mut cells = cells;
        cells.resize(self.columns.len(), String::new());
        self.rows.push(cells);
    }

    /// Whether the table has no rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// The Markdown text, followed by a blank line.
    pub fn render(&self) -> String {
        let mut s = String::new();
        let line = |cells: &mut dyn Iterator<Item = &str>| {
            let v: Vec<&str> = cells.collect();
            format!("| {} |\n", v.join(" | "))
        };
        s.push_str(&line(&mut self.columns.iter().map(|(c, _)| c.as_str())));
        s.push('|');
        for (_, a) in &self.columns {
            let _ = write!(
                s,
                "{}|",
                match a {
                    Align::Left => "---",
                    Align::Right => "---:",
                }
            );
        }
        s.push('\n');
        for r in &self.rows {
            s.push_str(&line(&mut r.iter().map(String::as_str)));
        }
        s.push('\n');
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_markdown_with_alignment_and_padding() {
        let mut t = Table::new(&[("grid", Align::Left), ("mm", Align::Right)]);
        assert!(t.is_empty());
        t.row(vec!["3⁸".into(), "48.4".into()]);
        t.row(vec!["4⁸".into()]);
        assert_eq!(
            t.render(),
            "| grid | mm |\n|---|---:|\n| 3⁸ | 48.4 |\n| 4⁸ |  |\n\n"
        );
    }
}
