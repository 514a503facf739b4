//! Per-stage statistics with exactly the rows of Du–Wang 2003 Tables I–III
//! (element count, four quality bins, Q_min, bad %, good %, average Q) plus
//! vertex count and dihedral-angle extremes, serialised in the
//! `--stats-json` schema of DESIGN.md.
//!
//! Bins follow the paper: Q > 0.7, 0.4 < Q ≤ 0.7, 0.1 < Q ≤ 0.4, Q ≤ 0.1;
//! bad means Q < 0.1 and good means Q > 0.4. Tetrahedra are accumulated in
//! the order given, with a compensated sum, so the same mesh always gives
//! bit-identical figures.

use std::collections::BTreeMap;
use std::fmt;

use cvdt_tetmesh::{TetId, TetMesh};
use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Deserializer, Serialize};

use crate::tet::{measure, TetMeasures};

/// Lower bounds (exclusive) of the paper's bins, from best to worst.
pub const BIN_LOWER: [f64; 3] = [0.7, 0.4, 0.1];
/// Q below this is a bad element (paper: "badly shaped").
pub const BAD_BELOW: f64 = 0.1;
/// Q above this is a good element (paper: "well-shaped").
pub const GOOD_ABOVE: f64 = 0.4;

/// Keys the JSON object already uses; extra fields may not take them.
pub const RESERVED_KEYS: [&str; 12] = [
    "elements",
    "vertices",
    "bins",
    "q_min",
    "q_avg",
    "bad_pct",
    "good_pct",
    "dihedral_min_deg",
    "dihedral_max_deg",
    "seconds",
    "iterations",
    "extra",
];

/// Index of the paper's bin holding `q`: 0 for Q > 0.7, 1 for
/// 0.4 < Q ≤ 0.7, 2 for 0.1 < Q ≤ 0.4, 3 for Q ≤ 0.1.
pub fn bin_index(q: f64) -> usize {
    BIN_LOWER.iter().position(|&lo| q > lo).unwrap_or(3)
}

/// Element counts in the paper's four bins.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Bins {
    /// 0.7 < Q ≤ 1.
    #[serde(rename = "q_0.7_1.0")]
    pub above_0_7: u64,
    /// 0.4 < Q ≤ 0.7.
    #[serde(rename = "q_0.4_0.7")]
    pub above_0_4: u64,
    /// 0.1 < Q ≤ 0.4.
    #[serde(rename = "q_0.1_0.4")]
    pub above_0_1: u64,
    /// Q ≤ 0.1.
    #[serde(rename = "q_0.0_0.1")]
    pub at_most_0_1: u64,
}

impl Bins {
    /// The four counts, best bin first (index as [`bin_index`]).
    pub fn counts(&self) -> [u64; 4] {
        [self.above_0_7, self.above_0_4, self.above_0_1, self.at_most_0_1]
    }

    fn from_counts(c: [u64; 4]) -> Bins {
        Bins {
            above_0_7: c[0],
            above_0_4: c[1],
            above_0_1: c[2],
            at_most_0_1: c[3],
        }
    }
}

/// A named extra number of a [`Stats`]: a count or a measurement.
///
/// In JSON a count is an integer (`17`) and a measurement a number with a
/// fraction or an exponent (`17.0`, `1.5e-4`), as `serde_json` writes every
/// `f64`; reading back, an integer that fits a `u64` is a count and any
/// other number a measurement. A non-finite measurement is written as
/// `null`, which does not read back.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Extra {
    /// How many of something (Steiner points, flips, dropped vertices).
    Count(u64),
    /// A measured value (seconds, Lloyd's D and F, edge length over H).
    Measure(f64),
}

impl Extra {
    /// The count; `None` for a measurement.
    pub fn count(self) -> Option<u64> {
        match self {
            Extra::Count(n) => Some(n),
            Extra::Measure(_) => None,
        }
    }

    /// The measurement; `None` for a count.
    pub fn measure(self) -> Option<f64> {
        match self {
            Extra::Count(_) => None,
            Extra::Measure(x) => Some(x),
        }
    }
}

impl<'de> Deserialize<'de> for Extra {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Extra, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = Extra;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a count (integer) or a measurement (number)")
            }
            fn visit_u64<E>(self, n: u64) -> Result<Extra, E> {
                Ok(Extra::Count(n))
            }
            fn visit_i64<E>(self, n: i64) -> Result<Extra, E> {
                // Never written (counts are unsigned, measurements have a
                // fraction), but a number all the same.
                Ok(Extra::Measure(n as f64))
            }
            fn visit_f64<E>(self, x: f64) -> Result<Extra, E> {
                Ok(Extra::Measure(x))
            }
        }
        d.deserialize_any(Visitor)
    }
}

/// Statistics of one mesh (one stage), in the `--stats-json` schema.
///
/// The measured figures are read through getters; `seconds`, `iterations`
/// and named extra numbers (counts such as Steiner points and flips,
/// measurements such as Lloyd's last D and F, see [`Extra`]) are filled in
/// by the stage that produced the mesh. Extra numbers are written as
/// further top-level keys of the JSON object: counts as JSON integers,
/// measurements as floats. For an empty mesh every figure is 0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    elements: u64,
    vertices: u64,
    bins: Bins,
    q_min: f64,
    q_avg: f64,
    bad_pct: f64,
    good_pct: f64,
    dihedral_min_deg: f64,
    dihedral_max_deg: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    seconds: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    iterations: Option<u64>,
    #[serde(flatten)]
    extra: BTreeMap<String, Extra>,
}

impl Stats {
    /// Number of measured tetrahedra.
    pub fn elements(&self) -> u64 {
        self.elements
    }
    /// Number of distinct vertices used by the measured tetrahedra (0 when
    /// built with [`StatsBuilder::add`] only).
    pub fn vertices(&self) -> u64 {
        self.vertices
    }
    /// Counts in the paper's four bins.
    pub fn bins(&self) -> Bins {
        self.bins
    }
    /// Smallest Q.
    pub fn q_min(&self) -> f64 {
        self.q_min
    }
    /// Mean Q.
    pub fn q_avg(&self) -> f64 {
        self.q_avg
    }
    /// Percentage of elements with Q < 0.1.
    pub fn bad_pct(&self) -> f64 {
        self.bad_pct
    }
    /// Percentage of elements with Q > 0.4.
    pub fn good_pct(&self) -> f64 {
        self.good_pct
    }
    /// Smallest dihedral angle, degrees.
    pub fn dihedral_min_deg(&self) -> f64 {
        self.dihedral_min_deg
    }
    /// Largest dihedral angle, degrees.
    pub fn dihedral_max_deg(&self) -> f64 {
        self.dihedral_max_deg
    }
    /// Wall-clock seconds of the stage, if recorded.
    pub fn seconds(&self) -> Option<f64> {
        self.seconds
    }
    /// Iterations of the stage (Lloyd, flip passes), if recorded.
    pub fn iterations(&self) -> Option<u64> {
        self.iterations
    }
    /// Record the stage's wall-clock time.
    pub fn set_seconds(&mut self, seconds: f64) {
        self.seconds = Some(seconds);
    }
    /// Record the stage's iteration count.
    pub fn set_iterations(&mut self, iterations: u64) {
        self.iterations = Some(iterations);
    }
    /// Named extra numbers, sorted by name.
    pub fn extra(&self) -> &BTreeMap<String, Extra> {
        &self.extra
    }
    /// The named count, if recorded as one ([`Stats::set_count`]).
    pub fn count(&self, key: &str) -> Option<u64> {
        self.extra.get(key).and_then(|e| e.count())
    }
    /// The named measurement, if recorded as one ([`Stats::set_extra`]).
    pub fn measure(&self, key: &str) -> Option<f64> {
        self.extra.get(key).and_then(|e| e.measure())
    }
    /// Set a named count (written as a top-level JSON key, an integer).
    ///
    /// # Panics
    /// If `key` is one of [`RESERVED_KEYS`], as [`Stats::set_extra`].
    pub fn set_count(&mut self, key: &str, count: u64) {
        self.insert_extra(key, Extra::Count(count));
    }
    /// Set a named measurement (written as a top-level JSON key, a float;
    /// a non-finite value is written as `null` and does not read back).
    /// Counts go through [`Stats::set_count`].
    ///
    /// # Panics
    /// If `key` is one of [`RESERVED_KEYS`]: that is a programming error,
    /// since the JSON object would hold the key twice.
    pub fn set_extra(&mut self, key: &str, value: f64) {
        self.insert_extra(key, Extra::Measure(value));
    }
    fn insert_extra(&mut self, key: &str, value: Extra) {
        assert!(
            !RESERVED_KEYS.contains(&key),
            "Stats: extra key {key:?} is reserved"
        );
        self.extra.insert(key.to_owned(), value);
    }

    /// The JSON object (pretty-printed) of the `--stats-json` schema.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("Stats always serialises")
    }
}

/// Accumulates tetrahedra one at a time into a [`Stats`].
#[derive(Clone, Debug, Default)]
pub struct StatsBuilder {
    elements: u64,
    bins: [u64; 4],
    bad: u64,
    good: u64,
    q_min: f64,
    q_sum: f64,
    q_comp: f64,
    dihedral_min: f64,
    dihedral_max: f64,
    used: Vec<bool>,
    vertices: u64,
}

impl StatsBuilder {
    /// An empty accumulator.
    pub fn new() -> StatsBuilder {
        StatsBuilder {
            q_min: f64::INFINITY,
            dihedral_min: f64::INFINITY,
            dihedral_max: f64::NEG_INFINITY,
            ..StatsBuilder::default()
        }
    }

    /// Add one tetrahedron's measures (vertices not counted).
    pub fn add(&mut self, m: &TetMeasures) {
        self.elements += 1;
        self.bins[bin_index(m.q)] += 1;
        self.bad += u64::from(m.q < BAD_BELOW);
        self.good += u64::from(m.q > GOOD_ABOVE);
        self.q_min = self.q_min.min(m.q);
        // Neumaier's compensated sum: order-fixed and accurate on big meshes.
        let t = self.q_sum + m.q;
        if self.q_sum.abs() >= m.q.abs() {
            self.q_comp += (self.q_sum - t) + m.q;
        } else {
            self.q_comp += (m.q - t) + self.q_sum;
        }
        self.q_sum = t;
        self.dihedral_min = self.dihedral_min.min(m.min_dihedral());
        self.dihedral_max = self.dihedral_max.max(m.max_dihedral());
    }

    /// Add one tetrahedron with its vertex indices, which are counted once
    /// each towards [`Stats::vertices`].
    pub fn add_tet(&mut self, verts: [usize; 4], m: &TetMeasures) {
        for v in verts {
            if v >= self.used.len() {
                self.used.resize(v + 1, false);
            }
            if !self.used[v] {
                self.used[v] = true;
                self.vertices += 1;
            }
        }
        self.add(m);
    }

    /// The statistics of everything added so far.
    pub fn finish(&self) -> Stats {
        let n = self.elements;
        let pct = |k: u64| if n == 0 { 0.0 } else { 100.0 * k as f64 / n as f64 };
        let or_zero = |x: f64| if n == 0 { 0.0 } else { x };
        Stats {
            elements: n,
            vertices: self.vertices,
            bins: Bins::from_counts(self.bins),
            q_min: or_zero(self.q_min),
            q_avg: or_zero((self.q_sum + self.q_comp) / n.max(1) as f64),
            bad_pct: pct(self.bad),
            good_pct: pct(self.good),
            dihedral_min_deg: or_zero(self.dihedral_min.to_degrees()),
            dihedral_max_deg: or_zero(self.dihedral_max.to_degrees()),
            seconds: None,
            iterations: None,
            extra: BTreeMap::new(),
        }
    }
}

/// Why raw arrays could not be measured.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum QualityError {
    /// A tetrahedron names a vertex past the end of the point array.
    #[error("tetrahedron {tet} uses vertex {vertex}, but there are only {num_points} points")]
    VertexOutOfRange {
        /// Index of the tetrahedron (0-based).
        tet: usize,
        /// The offending vertex index (0-based).
        vertex: u32,
        /// Length of the point array.
        num_points: usize,
    },
    /// A tetrahedron uses a point with a NaN or infinite coordinate.
    #[error("tetrahedron {tet} uses vertex {vertex} with a non-finite coordinate")]
    NonFinitePoint {
        /// Index of the tetrahedron (0-based).
        tet: usize,
        /// The offending vertex index (0-based).
        vertex: u32,
    },
}

/// The corner points of raw tetrahedron `k`, checked.
fn corners(points: &[DVec3], k: usize, t: &[u32; 4]) -> Result<[DVec3; 4], QualityError> {
    let mut p = [DVec3::ZERO; 4];
    for (i, &v) in t.iter().enumerate() {
        let Some(&x) = points.get(v as usize) else {
            return Err(QualityError::VertexOutOfRange {
                tet: k,
                vertex: v,
                num_points: points.len(),
            });
        };
        if !x.is_finite() {
            return Err(QualityError::NonFinitePoint { tet: k, vertex: v });
        }
        p[i] = x;
    }
    Ok(p)
}

/// Q of every tetrahedron given as raw arrays, in order (e.g. cell data
/// for a `.vtu` file).
pub fn tets_qualities(points: &[DVec3], tets: &[[u32; 4]]) -> Result<Vec<f64>, QualityError> {
    tets.iter()
        .enumerate()
        .map(|(k, t)| corners(points, k, t).map(|p| crate::tet::quality(&p)))
        .collect()
}

/// Statistics of tetrahedra given as raw arrays (0-based vertex indices).
/// Orientation does not matter: a negatively oriented tetrahedron measures
/// the same as its mirror image.
pub fn tets_stats(points: &[DVec3], tets: &[[u32; 4]]) -> Result<Stats, QualityError> {
    let mut b = StatsBuilder::new();
    for (k, t) in tets.iter().enumerate() {
        let p = corners(points, k, t)?;
        b.add_tet(t.map(|v| v as usize), &measure(&p));
    }
    Ok(b.finish())
}

/// Measures of a mesh tetrahedron; `None` for a hull tetrahedron (one
/// holding the vertex at infinity).
pub fn measure_tet(mesh: &TetMesh, t: TetId) -> Option<TetMeasures> {
    let v = mesh.tet(t);
    if v.iter().any(|v| v.is_infinite()) {
        return None;
    }
    Some(measure(&v.map(|v| mesh.point(v))))
}

/// Statistics of the domain of a mesh: the live tetrahedra of every region
/// but the exterior (region 0), in id order; hull tetrahedra are never
/// measured.
pub fn mesh_stats(mesh: &TetMesh) -> Stats {
    // Measured in parallel, added in id order: the same sums for any
    // number of threads.
    let measured: Vec<(TetId, TetMeasures)> = mesh
        .domain_tets()
        .collect::<Vec<_>>()
        .into_par_iter()
        .filter_map(|t| measure_tet(mesh, t).map(|m| (t, m)))
        .collect();
    let mut b = StatsBuilder::new();
    for (t, m) in &measured {
        b.add_tet(mesh.tet(*t).map(|v| v.idx()), m);
    }
    b.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use cvdt_tetmesh::VertId;

    fn check_bin(q: f64, want: usize) {
        assert_eq!(bin_index(q), want, "Q = {q}");
    }

    #[test]
    fn bin_boundaries_follow_the_paper() {
        // The next f64 above x.
        let up = |x: f64| f64::from_bits(x.to_bits() + 1);
        check_bin(1.0, 0);
        check_bin(up(0.7), 0);
        check_bin(0.7, 1);
        check_bin(0.5, 1);
        check_bin(up(0.4), 1);
        check_bin(0.4, 2);
        check_bin(0.2, 2);
        check_bin(up(0.1), 2);
        check_bin(0.1, 3);
        check_bin(0.05, 3);
        check_bin(0.0, 3);
    }

    /// A measure with only Q set (dihedral angles 60°), for counting tests.
    fn q_only(q: f64) -> TetMeasures {
        TetMeasures {
            q,
            volume: 1.0,
            inradius: 1.0,
            circumradius: 1.0,
            longest_edge: 1.0,
            radius_ratio: 1.0,
            dihedral: [60f64.to_radians(); 6],
        }
    }

    fn stats_of(qs: &[f64]) -> Stats {
        let mut b = StatsBuilder::new();
        qs.iter().for_each(|&q| b.add(&q_only(q)));
        b.finish()
    }

    #[test]
    fn boundary_values_land_in_lower_bin_and_bad_good_are_strict() {
        let s = stats_of(&[0.7, 0.4, 0.1, 0.0, 0.9]);
        assert_eq!(s.bins().counts(), [1, 1, 1, 2]);
        // bad = Q < 0.1: only 0.0 (0.1 is in the last bin but not bad).
        assert_eq!(s.bad_pct(), 20.0);
        // good = Q > 0.4: 0.7 and 0.9 (0.4 itself is not good).
        assert_eq!(s.good_pct(), 40.0);
        assert_eq!(s.q_min(), 0.0);
        assert!((s.q_avg() - 2.1 / 5.0).abs() < 1e-15);
        assert_eq!(s.elements(), 5);
        assert_eq!(s.bins().counts().iter().sum::<u64>(), s.elements());
    }

    #[test]
    fn paper_table_one_initial_column_percentages() {
        // 3410 / 3505 / 318 / 30 elements (Table I, initial mesh) give
        // good = 95.2 %; with all 30 last-bin elements bad, bad = 0.4 %.
        let qs: Vec<f64> = [(0.8, 3410), (0.5, 3505), (0.2, 318), (0.05, 30)]
            .iter()
            .flat_map(|&(q, n)| vec![q; n])
            .collect();
        let s = stats_of(&qs);
        assert_eq!(s.elements(), 7263);
        assert_eq!(format!("{:.1}", s.good_pct()), "95.2");
        assert_eq!(format!("{:.1}", s.bad_pct()), "0.4");
    }

    #[test]
    fn empty_stats_are_zero_not_nan() {
        let s = StatsBuilder::new().finish();
        assert_eq!(s.elements(), 0);
        for x in [
            s.q_min(),
            s.q_avg(),
            s.bad_pct(),
            s.good_pct(),
            s.dihedral_min_deg(),
            s.dihedral_max_deg(),
        ] {
            assert_eq!(x, 0.0);
        }
        let back: Stats = serde_json::from_str(&s.to_json()).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn json_has_exactly_the_design_schema() {
        let mut s = stats_of(&[0.8, 0.5, 0.2, 0.05]);
        s.set_seconds(0.41);
        s.set_iterations(143);
        let v: serde_json::Value = serde_json::from_str(&s.to_json()).unwrap();
        let obj = v.as_object().unwrap();
        let mut keys: Vec<&str> = obj.keys().map(String::as_str).collect();
        keys.sort_unstable();
        assert_eq!(
            keys,
            [
                "bad_pct",
                "bins",
                "dihedral_max_deg",
                "dihedral_min_deg",
                "elements",
                "good_pct",
                "iterations",
                "q_avg",
                "q_min",
                "seconds",
                "vertices"
            ]
        );
        let bins = obj["bins"].as_object().unwrap();
        assert_eq!(bins["q_0.7_1.0"], 1);
        assert_eq!(bins["q_0.4_0.7"], 1);
        assert_eq!(bins["q_0.1_0.4"], 1);
        assert_eq!(bins["q_0.0_0.1"], 1);
        assert_eq!(bins.len(), 4);
        assert_eq!(obj["elements"], 4);
        assert_eq!(obj["seconds"], 0.41);
        assert_eq!(obj["iterations"], 143);
        assert_eq!(obj["q_min"], 0.05);
    }

    #[test]
    fn optional_fields_are_omitted_and_extras_round_trip() {
        let s = stats_of(&[0.8]);
        let v: serde_json::Value = serde_json::from_str(&s.to_json()).unwrap();
        assert!(v.get("seconds").is_none());
        assert!(v.get("iterations").is_none());

        let mut s = stats_of(&[0.8, 0.3]);
        s.set_extra("lloyd_d", 1.5e-4);
        s.set_count("steiner_points", 12);
        let json = s.to_json();
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert_eq!(v["lloyd_d"], 1.5e-4);
        assert_eq!(v["steiner_points"], 12);
        let back: Stats = serde_json::from_str(&json).unwrap();
        assert_eq!(back, s);
        assert_eq!(back.extra().len(), 2);
    }

    #[test]
    fn counts_are_json_integers_and_measurements_floats_both_round_trip() {
        let mut s = stats_of(&[0.8]);
        s.set_count("flips_32", 639);
        s.set_count("lloyd_boundary_moved", 0);
        s.set_count("big", u64::MAX);
        s.set_extra("lloyd_d", 1.5e-4);
        // A measurement that happens to be whole stays a float.
        s.set_extra("lloyd_boundary_seconds", 0.0);
        s.set_extra("whole", 639.0);
        let json = s.to_json();
        for line in [
            "\"flips_32\": 639,",
            "\"lloyd_boundary_moved\": 0,",
            "\"big\": 18446744073709551615,",
            "\"lloyd_d\": 0.00015,",
            "\"lloyd_boundary_seconds\": 0.0,",
            "\"whole\": 639.0",
        ] {
            assert!(json.contains(line), "no {line} in\n{json}");
        }
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert!(v["flips_32"].is_u64() && v["lloyd_boundary_moved"].is_u64());
        assert!(v["lloyd_d"].is_f64() && v["whole"].is_f64());

        let back: Stats = serde_json::from_str(&json).unwrap();
        assert_eq!(back, s);
        assert_eq!(back.count("flips_32"), Some(639));
        assert_eq!(back.count("big"), Some(u64::MAX));
        assert_eq!(back.measure("whole"), Some(639.0));
        assert_eq!(back.count("whole"), None);
        assert_eq!(back.measure("flips_32"), None);
        assert_eq!(back.count("missing"), None);
        assert_eq!(back.to_json(), json);
    }

    #[test]
    fn non_finite_measurements_are_null_and_do_not_read_back() {
        let mut s = stats_of(&[0.8]);
        s.set_extra("nan", f64::NAN);
        s.set_extra("inf", f64::INFINITY);
        let json = s.to_json();
        assert!(
            json.contains("\"nan\": null") && json.contains("\"inf\": null"),
            "{json}"
        );
        assert!(serde_json::from_str::<Stats>(&json).is_err());
    }

    fn check_extra(json: &str, want: Option<Extra>) {
        assert_eq!(serde_json::from_str::<Extra>(json).ok(), want, "{json}");
    }

    #[test]
    fn extra_reads_integers_as_counts_and_other_numbers_as_measurements() {
        check_extra("0", Some(Extra::Count(0)));
        check_extra("17", Some(Extra::Count(17)));
        check_extra("18446744073709551615", Some(Extra::Count(u64::MAX)));
        check_extra("17.0", Some(Extra::Measure(17.0)));
        check_extra("1e3", Some(Extra::Measure(1e3)));
        check_extra("-3", Some(Extra::Measure(-3.0)));
        // Past u64: serde_json reads it as a float.
        check_extra(
            "18446744073709551616",
            Some(Extra::Measure(18446744073709551616.0)),
        );
        check_extra("null", None);
        check_extra("\"3\"", None);
        check_extra("true", None);
    }

    #[test]
    fn design_md_example_deserialises() {
        let json = r#"{ "elements": 6858, "vertices": 1570,
          "bins": { "q_0.7_1.0": 4851, "q_0.4_0.7": 1883, "q_0.1_0.4": 124, "q_0.0_0.1": 0 },
          "q_min": 0.237, "q_avg": 0.774, "bad_pct": 0.0, "good_pct": 98.2,
          "dihedral_min_deg": 12.3, "dihedral_max_deg": 160.1,
          "seconds": 0.41, "iterations": 143 }"#;
        let s: Stats = serde_json::from_str(json).unwrap();
        assert_eq!(s.elements(), 6858);
        assert_eq!(s.bins().counts(), [4851, 1883, 124, 0]);
        assert_eq!(s.iterations(), Some(143));
        assert_eq!(s.seconds(), Some(0.41));
        assert!(s.extra().is_empty());
    }

    #[test]
    fn tets_stats_counts_used_vertices_and_rejects_bad_indices() {
        let points = vec![
            DVec3::ZERO,
            DVec3::X,
            DVec3::Y,
            DVec3::Z,
            DVec3::ONE,
            DVec3::new(9.0, 9.0, 9.0), // unused
        ];
        // Second tet negatively oriented on purpose.
        let tets = [[0, 1, 2, 3], [1, 2, 3, 4], [2, 1, 3, 4]];
        let s = tets_stats(&points, &tets).unwrap();
        assert_eq!(s.elements(), 3);
        assert_eq!(s.vertices(), 5);
        // Tets 1 and 2 are the same tet, opposite orientations.
        let q1 = crate::quality(&[points[1], points[2], points[3], points[4]]);
        let q0 = crate::quality(&[points[0], points[1], points[2], points[3]]);
        assert!((s.q_min() - q0.min(q1)).abs() < 1e-15);
        assert!((s.q_avg() - (q0 + 2.0 * q1) / 3.0).abs() < 1e-15);

        assert_eq!(
            tets_stats(&points, &[[0, 1, 2, 6]]),
            Err(QualityError::VertexOutOfRange {
                tet: 0,
                vertex: 6,
                num_points: 6
            })
        );
        let qs = tets_qualities(&points, &tets).unwrap();
        assert_eq!(qs, [q0, q1, q1]);
        assert!(tets_qualities(&points, &[[0, 1, 2, 6]]).is_err());
        let mut nan = points.clone();
        nan[2].y = f64::NAN;
        assert_eq!(
            tets_stats(&nan, &[[0, 1, 3, 4], [0, 1, 2, 3]]),
            Err(QualityError::NonFinitePoint { tet: 1, vertex: 2 })
        );
    }

    #[test]
    fn mesh_stats_skips_exterior_and_hull() {
        let points = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z, DVec3::ONE];
        let v = |i: u32| VertId(i);
        let inner = [v(0), v(1), v(2), v(3)];
        // Positively oriented second tet, put in the exterior region.
        let outer = [v(1), v(2), v(3), v(4)];
        let outer = if crate::signed_volume(&outer.map(|x| points[x.idx()])) > 0.0 {
            outer
        } else {
            [v(2), v(1), v(3), v(4)]
        };
        let mut mesh = TetMesh::from_tets(points, &[inner, outer], &[1, 0]);
        // And a hull tet in a domain region: never measured.
        let hull = mesh.alloc_tet([v(0), v(1), v(2), VertId::INFINITE]);
        mesh.set_region(hull, 1);
        let s = mesh_stats(&mesh);
        assert_eq!(s.elements(), 1);
        assert_eq!(s.vertices(), 4);
        let q = crate::quality(&[DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z]);
        assert_eq!(s.q_min(), q);
        assert_eq!(s.q_avg(), q);
        assert!(measure_tet(&mesh, hull).is_none());
        // Right corner: dihedral 90° and acos(1/√3) = 54.7356°.
        assert!((s.dihedral_max_deg() - 90.0).abs() < 1e-12);
        assert!((s.dihedral_min_deg() - (1.0 / 3f64.sqrt()).acos().to_degrees()).abs() < 1e-12);
    }

    #[test]
    fn stats_are_deterministic() {
        let qs: Vec<f64> = (0..10_000).map(|i| ((i * 7919) % 1000) as f64 / 1000.0).collect();
        let a = stats_of(&qs);
        let b = stats_of(&qs);
        assert_eq!(a.to_json(), b.to_json());
        assert_eq!(a.q_avg().to_bits(), b.q_avg().to_bits());
        let exact: f64 = qs.iter().sum::<f64>() / qs.len() as f64;
        assert!((a.q_avg() - exact).abs() < 1e-12);
    }
}
