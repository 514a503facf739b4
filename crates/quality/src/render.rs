//! Rendering of stage statistics in the row layout of Du–Wang 2003 Tables
//! I–III: one column per stage, the paper's nine rows first, then vertex
//! count, dihedral extremes, seconds, iterations and extra numbers. As
//! markdown (like the paper's tables) or as aligned plain text.

use std::collections::BTreeSet;

use crate::paper::PaperColumn;
use crate::stats::{Extra, Stats};

/// Row labels of the paper's tables, in order.
pub const PAPER_ROWS: [&str; 9] = [
    "Elements number",
    "0.7 < Q <= 1.0",
    "0.4 < Q <= 0.7",
    "0.1 < Q <= 0.4",
    "0.0 <= Q <= 0.1",
    "Q_min",
    "Bad elements (%)",
    "Good elements (%)",
    "Average quality",
];

/// Text of a cell with no value (a paper column has no dihedral angles).
pub const EMPTY_CELL: &str = "-";

#[derive(Clone, Debug)]
enum Column {
    Stage(String, Stats),
    Paper(String, PaperColumn),
}

/// A table of stage columns and optional paper reference columns.
///
/// ```
/// # use cvdt_quality::{paper, Table, StatsBuilder};
/// let stats = StatsBuilder::new().finish();
/// let md = Table::new()
///     .stage("Initial mesh", &stats)
///     .reference("Paper", &paper::TABLE_I[0])
///     .to_markdown();
/// assert!(md.starts_with("|  | Initial mesh | Paper |"));
/// ```
#[derive(Clone, Debug, Default)]
pub struct Table {
    columns: Vec<Column>,
}

/// Q and quality averages: three decimals, as the paper prints them.
fn fmt_q(q: f64) -> String {
    format!("{q:.3}")
}

/// Percentages: one decimal, "0.0+" for a non-zero share that would print
/// as 0.0 (the paper's convention), and likewise "100.0-" for a share
/// short of all that would print as 100.0.
fn fmt_pct(p: f64) -> String {
    let s = format!("{p:.1}");
    if p > 0.0 && s == "0.0" {
        "0.0+".to_owned()
    } else if p < 100.0 && s == "100.0" {
        "100.0-".to_owned()
    } else {
        s
    }
}

/// Extra numbers: counts as integers; measurements that are whole as
/// integers too, moderate ones (0.01 to 10 000) with four significant
/// digits, anything else in short scientific notation.
fn fmt_extra(x: Extra) -> String {
    match x {
        Extra::Count(n) => n.to_string(),
        Extra::Measure(x) => fmt_measure(x),
    }
}

fn fmt_measure(x: f64) -> String {
    if x.fract() == 0.0 && x.abs() < 1e15 {
        format!("{}", x as i64)
    } else if (0.01..1e4).contains(&x.abs()) {
        let decimals = (3 - x.abs().log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.4e}")
    }
}

impl Table {
    /// An empty table.
    pub fn new() -> Table {
        Table::default()
    }

    /// Append a measured stage column.
    pub fn stage(mut self, name: &str, stats: &Stats) -> Table {
        self.columns.push(Column::Stage(name.to_owned(), stats.clone()));
        self
    }

    /// Append a reference column with the paper's printed figures.
    pub fn reference(mut self, name: &str, column: &PaperColumn) -> Table {
        self.columns.push(Column::Paper(name.to_owned(), *column));
        self
    }

    /// Column headings, in order.
    pub fn headings(&self) -> Vec<&str> {
        self.columns
            .iter()
            .map(|c| match c {
                Column::Stage(n, _) | Column::Paper(n, _) => n.as_str(),
            })
            .collect()
    }

    /// The table as rows of cells: the label first, then one cell per
    /// column. Rows after the paper's nine appear only when some stage
    /// column has them.
    pub fn rows(&self) -> Vec<Vec<String>> {
        let mut rows: Vec<Vec<String>> = PAPER_ROWS
            .iter()
            .enumerate()
            .map(|(r, label)| {
                let mut row = vec![(*label).to_owned()];
                row.extend(self.columns.iter().map(|c| match c {
                    Column::Stage(_, s) => paper_cell(s, r),
                    Column::Paper(_, p) => reference_cell(p, r),
                }));
                row
            })
            .collect();

        let stages: Vec<Option<&Stats>> = self
            .columns
            .iter()
            .map(|c| match c {
                Column::Stage(_, s) => Some(s),
                Column::Paper(..) => None,
            })
            .collect();
        let mut push = |label: &str, cell: &dyn Fn(&Stats) -> Option<String>| {
            if stages.iter().flatten().any(|s| cell(s).is_some()) {
                let mut row = vec![label.to_owned()];
                row.extend(
                    stages
                        .iter()
                        .map(|s| s.and_then(cell).unwrap_or_else(|| EMPTY_CELL.to_owned())),
                );
                rows.push(row);
            }
        };
        push("Vertices", &|s| Some(s.vertices().to_string()));
        push("Min dihedral (deg)", &|s| {
            Some(format!("{:.1}", s.dihedral_min_deg()))
        });
        push("Max dihedral (deg)", &|s| {
            Some(format!("{:.1}", s.dihedral_max_deg()))
        });
        push("Seconds", &|s| s.seconds().map(|x| format!("{x:.3}")));
        push("Iterations", &|s| s.iterations().map(|x| x.to_string()));
        let keys: BTreeSet<&String> = stages.iter().flatten().flat_map(|s| s.extra().keys()).collect();
        for key in keys {
            push(key, &|s| s.extra().get(key).copied().map(fmt_extra));
        }
        rows
    }

    /// Markdown, in the paper's layout (labels left, figures centred).
    pub fn to_markdown(&self) -> String {
        let mut out = String::new();
        out.push_str("|  |");
        for h in self.headings() {
            out.push_str(&format!(" {h} |"));
        }
        out.push_str("\n| :--- |");
        for _ in &self.columns {
            out.push_str(" :---: |");
        }
        out.push('\n');
        for row in self.rows() {
            out.push('|');
            for cell in row {
                out.push_str(&format!(" {cell} |"));
            }
            out.push('\n');
        }
        out
    }

    /// Plain text for a terminal: labels left-aligned, figures
    /// right-aligned, columns padded to a common width.
    pub fn to_text(&self) -> String {
        let mut lines = vec![{
            let mut h = vec![String::new()];
            h.extend(self.headings().into_iter().map(str::to_owned));
            h
        }];
        lines.extend(self.rows());
        let ncol = self.columns.len() + 1;
        let widths: Vec<usize> = (0..ncol)
            .map(|c| lines.iter().map(|l| l[c].chars().count()).max().unwrap_or(0))
            .collect();
        let mut out = String::new();
        for (i, line) in lines.iter().enumerate() {
            let mut s = format!("{:<w$}", line[0], w = widths[0]);
            for c in 1..ncol {
                s.push_str(&format!("  {:>w$}", line[c], w = widths[c]));
            }
            out.push_str(s.trim_end());
            out.push('\n');
            if i == 0 {
                let total = widths.iter().sum::<usize>() + 2 * (ncol - 1);
                out.push_str(&"-".repeat(total));
                out.push('\n');
            }
        }
        out
    }
}

fn paper_cell(s: &Stats, row: usize) -> String {
    let b = s.bins().counts();
    match row {
        0 => s.elements().to_string(),
        1..=4 => b[row - 1].to_string(),
        5 => fmt_q(s.q_min()),
        6 => fmt_pct(s.bad_pct()),
        7 => fmt_pct(s.good_pct()),
        _ => fmt_q(s.q_avg()),
    }
}

fn reference_cell(p: &PaperColumn, row: usize) -> String {
    match row {
        0 => p.elements.to_string(),
        1..=4 => p.bins[row - 1].to_string(),
        5 => fmt_q(p.q_min),
        6 => p.bad_pct.to_owned(),
        7 => p.good_pct.to_owned(),
        _ => fmt_q(p.q_avg),
    }
}

/// Markdown table with one column per `(name, stats)` stage.
pub fn render_markdown(stages: &[(&str, &Stats)]) -> String {
    stages
        .iter()
        .fold(Table::new(), |t, (n, s)| t.stage(n, s))
        .to_markdown()
}

/// Plain-text table with one column per `(name, stats)` stage.
pub fn render_text(stages: &[(&str, &Stats)]) -> String {
    stages
        .iter()
        .fold(Table::new(), |t, (n, s)| t.stage(n, s))
        .to_text()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paper::TABLE_I;
    use crate::stats::StatsBuilder;
    use crate::tet::measure;
    use glam::DVec3;

    fn sample() -> Stats {
        let mut b = StatsBuilder::new();
        let regular = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(1.0, 0.0, 1.0),
            DVec3::new(0.0, 1.0, 1.0),
        ];
        let corner = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        let sliver = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.01),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.01),
        ];
        // Q: regular 1, corner 0.732, tall corners 0.548 and 0.265, sliver 0.017.
        let tall = |z: f64| [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z * z];
        b.add_tet([0, 1, 2, 3], &measure(&regular));
        b.add_tet([0, 4, 5, 6], &measure(&corner));
        b.add_tet([0, 4, 5, 6], &measure(&tall(2.0)));
        b.add_tet([0, 4, 5, 6], &measure(&tall(5.0)));
        for _ in 0..995 {
            b.add_tet([0, 1, 2, 3], &measure(&regular));
        }
        b.add_tet([7, 8, 9, 10], &measure(&sliver));
        b.finish()
    }

    #[test]
    fn markdown_has_paper_rows_in_order() {
        let s = sample();
        let md = render_markdown(&[("Initial mesh", &s), ("Again", &s)]);
        let lines: Vec<&str> = md.lines().collect();
        assert_eq!(lines[0], "|  | Initial mesh | Again |");
        assert_eq!(lines[1], "| :--- | :---: | :---: |");
        assert_eq!(lines[2], "| Elements number | 1000 | 1000 |");
        assert_eq!(lines[3], "| 0.7 < Q <= 1.0 | 997 | 997 |");
        assert_eq!(lines[4], "| 0.4 < Q <= 0.7 | 1 | 1 |");
        assert_eq!(lines[5], "| 0.1 < Q <= 0.4 | 1 | 1 |");
        assert_eq!(lines[6], "| 0.0 <= Q <= 0.1 | 1 | 1 |");
        assert_eq!(lines[7], "| Q_min | 0.017 | 0.017 |");
        // One bad element in 1000: 0.1 %; 998 good.
        assert_eq!(lines[8], "| Bad elements (%) | 0.1 | 0.1 |");
        assert_eq!(lines[9], "| Good elements (%) | 99.8 | 99.8 |");
        // (996 + 0.732 + 0.548 + 0.265 + 0.017) / 1000 = 0.997562.
        assert_eq!(lines[10], "| Average quality | 0.998 | 0.998 |");
        assert_eq!(lines[11], "| Vertices | 11 | 11 |");
        // Sliver (e = 0.01): at a side edge the face normals (-e,±e,1) make
        // acos(1/(1+2e²)) ≈ 2e = 1.15°; at a diagonal the interior angle is
        // π − acos((1-2e²)/(1+2e²)) ≈ 180° − 2√2e = 178.38°.
        assert_eq!(lines[12], "| Min dihedral (deg) | 1.1 | 1.1 |", "{md}");
        assert_eq!(lines[13], "| Max dihedral (deg) | 178.4 | 178.4 |", "{md}");
        // No seconds, iterations or extras recorded: no such rows.
        assert_eq!(lines.len(), 14);
    }

    #[test]
    fn tiny_bad_share_prints_zero_plus() {
        assert_eq!(fmt_pct(0.0), "0.0");
        assert_eq!(fmt_pct(0.01), "0.0+");
        assert_eq!(fmt_pct(99.97), "100.0-");
        assert_eq!(fmt_pct(100.0), "100.0");
        assert_eq!(fmt_pct(0.05), "0.1");
        assert_eq!(fmt_pct(97.08), "97.1");
    }

    #[test]
    fn reference_columns_print_the_paper_verbatim() {
        let s = sample();
        let md = Table::new()
            .stage("ours", &s)
            .reference("paper", &TABLE_I[3])
            .to_markdown();
        assert!(md.contains("| Elements number | 1000 | 7209 |"), "{md}");
        assert!(md.contains("| Q_min | 0.017 | 0.079 |"), "{md}");
        assert!(md.contains("| Bad elements (%) | 0.1 | 0.0+ |"), "{md}");
        assert!(md.contains("| Vertices | 11 | - |"), "{md}");
    }

    #[test]
    fn optional_rows_appear_when_recorded() {
        let mut a = sample();
        a.set_seconds(1.25);
        a.set_iterations(40);
        a.set_count("steiner_points", 3);
        a.set_extra("lloyd_d", 2.5e-5);
        a.set_extra("lloyd_boundary_seconds", 0.0);
        let b = sample();
        let text = render_text(&[("ccvdt", &a), ("local", &b)]);
        let find = |label: &str| {
            text.lines()
                .find(|l| l.starts_with(label))
                .unwrap_or_else(|| panic!("no {label} row in\n{text}"))
                .split_whitespace()
                .rev()
                .take(2)
                .collect::<Vec<_>>()
        };
        assert_eq!(find("Seconds"), ["-", "1.250"]);
        assert_eq!(find("Iterations"), ["-", "40"]);
        assert_eq!(find("steiner_points"), ["-", "3"]);
        assert_eq!(find("lloyd_d"), ["-", "2.5000e-5"]);
        assert_eq!(find("lloyd_boundary_seconds"), ["-", "0"]);
    }

    #[test]
    fn counts_print_as_whole_measurements_did() {
        // A count prints as the same count recorded as a float used to
        // (docs/tables.md unchanged by the integer counts).
        for n in [0, 1, 17, 639, 1408, 123_456_789] {
            assert_eq!(fmt_extra(Extra::Count(n)), fmt_measure(n as f64), "{n}");
            assert_eq!(fmt_extra(Extra::Count(n)), n.to_string());
        }
        assert_eq!(fmt_extra(Extra::Count(u64::MAX)), "18446744073709551615");
        assert_eq!(fmt_extra(Extra::Measure(639.0)), "639");
        assert_eq!(fmt_measure(1.27784), "1.278");
        assert_eq!(fmt_measure(0.0123456), "0.01235");
        assert_eq!(fmt_measure(228.42), "228.4");
        assert_eq!(fmt_measure(-3.5), "-3.500");
    }

    #[test]
    fn text_is_aligned() {
        let s = sample();
        let text = render_text(&[("Initial mesh", &s)]);
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines[1].chars().all(|c| c == '-'));
        // Every figure ends in the same column (right-aligned).
        let width = lines[0].len();
        for l in &lines[2..] {
            assert_eq!(l.len(), width, "{l:?} in\n{text}");
        }
        assert!(lines[2].starts_with("Elements number"));
        assert!(lines[2].ends_with(" 1000"));
    }
}
