//! Reference figures of Du & Wang 2003, Tables I–III ("Elements quality
//! statistics" of Examples 1–3), as printed, for side-by-side comparison
//! columns in rendered tables.

/// One column of a paper table, as printed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperColumn {
    /// Column heading in the paper.
    pub name: &'static str,
    /// "Elements number".
    pub elements: u64,
    /// The four bins, best first (0.7–1.0, 0.4–0.7, 0.1–0.4, 0.0–0.1).
    pub bins: [u64; 4],
    /// "Q_min".
    pub q_min: f64,
    /// "Bad elements (%)" exactly as printed ("0.0+" means non-zero but
    /// below the printed precision).
    pub bad_pct: &'static str,
    /// "Good elements (%)" exactly as printed.
    pub good_pct: &'static str,
    /// "Average quality".
    pub q_avg: f64,
}

/// The paper's column headings, in order, with the stage keys of the
/// `--stats-json` object (DESIGN.md) they correspond to.
pub const STAGES: [(&str, &str); 4] = [
    ("initial", "Initial mesh"),
    ("ccvdt", "CCVDT"),
    ("ccvdt_local", "CCVDT + Local mesh"),
    ("local", "Local mesh"),
];

/// The paper's column heading for a `--stats-json` stage key.
pub fn stage_name(key: &str) -> Option<&'static str> {
    STAGES.iter().find(|(k, _)| *k == key).map(|(_, n)| *n)
}

const fn col(
    name: &'static str,
    elements: u64,
    bins: [u64; 4],
    q_min: f64,
    bad_pct: &'static str,
    good_pct: &'static str,
    q_avg: f64,
) -> PaperColumn {
    PaperColumn {
        name,
        elements,
        bins,
        q_min,
        bad_pct,
        good_pct,
        q_avg,
    }
}

/// Table I: Example 1, a cube with sizing refinement along one edge.
pub const TABLE_I: [PaperColumn; 4] = [
    col(
        "Initial mesh",
        7263,
        [3410, 3505, 318, 30],
        0.012,
        "0.4",
        "95.2",
        0.674,
    ),
    col("CCVDT", 6886, [4752, 1933, 201, 0], 0.145, "0.0", "97.1", 0.757),
    col(
        "CCVDT + Local mesh",
        6858,
        [4851, 1883, 124, 0],
        0.237,
        "0.0",
        "98.2",
        0.774,
    ),
    col(
        "Local mesh",
        7209,
        [3489, 3471, 247, 2],
        0.079,
        "0.0+",
        "96.5",
        0.705,
    ),
];

/// Table II: Example 2, intersecting hollow cylinders (boundary points fixed).
pub const TABLE_II: [PaperColumn; 4] = [
    col(
        "Initial mesh",
        9627,
        [848, 7016, 1703, 60],
        0.004,
        "0.6",
        "81.6",
        0.586,
    ),
    col("CCVDT", 9328, [2150, 5988, 1176, 14], 0.045, "0.1", "87.2", 0.699),
    col(
        "CCVDT + Local mesh",
        9214,
        [2269, 6023, 918, 4],
        0.076,
        "0.0+",
        "89.9",
        0.712,
    ),
    col(
        "Local mesh",
        9547,
        [871, 7369, 1286, 21],
        0.043,
        "0.2",
        "86.3",
        0.632,
    ),
];

/// Table III: Example 3, a unit cell with nine spherical inclusions.
///
/// The CCVDT + Local "Good elements" figure is printed as 9.5 in the paper;
/// its bins give (21215 + 5488) / 27108 = 98.5 %. It is kept as printed.
pub const TABLE_III: [PaperColumn; 4] = [
    col(
        "Initial mesh",
        28429,
        [12742, 13831, 1698, 158],
        0.005,
        "0.55",
        "93.4",
        0.661,
    ),
    col(
        "CCVDT",
        27126,
        [21197, 5471, 451, 7],
        0.052,
        "0.0+",
        "98.3",
        0.769,
    ),
    col(
        "CCVDT + Local mesh",
        27108,
        [21215, 5488, 405, 0],
        0.152,
        "0.0",
        "9.5",
        0.773,
    ),
    col(
        "Local mesh",
        28188,
        [15650, 11054, 1465, 19],
        0.049,
        "0.0+",
        "94.7",
        0.716,
    ),
];

/// The table of paper example 1, 2 or 3.
pub fn table(example: usize) -> Option<&'static [PaperColumn; 4]> {
    match example {
        1 => Some(&TABLE_I),
        2 => Some(&TABLE_II),
        3 => Some(&TABLE_III),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_sum_to_element_counts() {
        for ex in 1..=3 {
            for c in table(ex).unwrap() {
                assert_eq!(c.bins.iter().sum::<u64>(), c.elements, "example {ex} {}", c.name);
            }
        }
        assert!(table(4).is_none());
    }

    #[test]
    fn printed_good_percentages_match_bins_except_the_known_typo() {
        for ex in 1..=3 {
            for c in table(ex).unwrap() {
                let good = 100.0 * (c.bins[0] + c.bins[1]) as f64 / c.elements as f64;
                let printed: f64 = c.good_pct.parse().unwrap();
                if ex == 3 && c.name == "CCVDT + Local mesh" {
                    assert_eq!(format!("{good:.1}"), "98.5");
                } else {
                    // The paper sometimes rounds and sometimes truncates.
                    assert!((good - printed).abs() < 0.1, "example {ex} {}: {good}", c.name);
                }
            }
        }
    }

    #[test]
    fn stage_keys_map_to_paper_headings() {
        assert_eq!(stage_name("ccvdt_local"), Some("CCVDT + Local mesh"));
        assert_eq!(stage_name("initial"), Some(TABLE_I[0].name));
        assert_eq!(stage_name("nope"), None);
    }
}
