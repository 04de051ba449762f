//! Experimental designs: a table of coded levels (runs × columns) with named columns, a point
//! type per run, the standard order, and the real factors' ranges to produce actual values.

pub mod box_behnken;
pub mod central_composite;
pub mod factorial;
pub mod plackett_burman;

pub use box_behnken::box_behnken;
pub use central_composite::{central_composite, CcdType};
pub use factorial::{
    fractional_factorial, full_factorial, parse_generators, resolution, Generator,
};
pub use plackett_burman::plackett_burman;

use crate::factor::Factor;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// What kind of point a run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PointType {
    /// A corner of the (fractional) factorial cube or a two-level screening run.
    Factorial,
    /// An edge mid-point (Box-Behnken).
    Edge,
    /// A star point of a central composite design.
    Axial,
    /// The centre.
    Center,
}

impl PointType {
    /// Lower-case name used in CSV output.
    pub fn as_str(self) -> &'static str {
        match self {
            PointType::Factorial => "factorial",
            PointType::Edge => "edge",
            PointType::Axial => "axial",
            PointType::Center => "center",
        }
    }
}

/// A design: coded levels, row-major `n_runs × columns.len()`. The first `factors.len()` columns
/// are the real factors (with ranges); any further columns are dummies (Plackett-Burman).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Design {
    /// `plackett-burman-12`, `box-behnken`, `ccd-circumscribed`, `factorial`, `fractional-factorial`.
    pub kind: String,
    /// Real factors, in column order.
    pub factors: Vec<Factor>,
    /// All coded column names: real factors first, then dummies.
    pub columns: Vec<String>,
    /// Coded levels, row-major.
    pub coded: Vec<f64>,
    /// Point type of each run.
    pub point_types: Vec<PointType>,
    /// 1-based standard-order index of each run (equals the row number until randomised).
    pub std_order: Vec<usize>,
}

impl Design {
    /// Assemble a design in standard order.
    pub(crate) fn new(
        kind: impl Into<String>,
        factors: Vec<Factor>,
        columns: Vec<String>,
        coded: Vec<f64>,
        point_types: Vec<PointType>,
    ) -> Self {
        let n = point_types.len();
        debug_assert_eq!(coded.len(), n * columns.len());
        Design {
            kind: kind.into(),
            factors,
            columns,
            coded,
            point_types,
            std_order: (1..=n).collect(),
        }
    }

    /// Number of runs.
    pub fn n_runs(&self) -> usize {
        self.point_types.len()
    }

    /// Number of coded columns (real + dummy).
    pub fn n_columns(&self) -> usize {
        self.columns.len()
    }

    /// Coded levels of run `i` (all columns).
    pub fn row(&self, i: usize) -> &[f64] {
        let c = self.n_columns();
        &self.coded[i * c..(i + 1) * c]
    }

    /// Coded column `j` over all runs.
    pub fn column(&self, j: usize) -> Vec<f64> {
        (0..self.n_runs()).map(|i| self.row(i)[j]).collect()
    }

    /// Actual value of real factor `j` in run `i`.
    pub fn actual(&self, i: usize, j: usize) -> f64 {
        self.factors[j].to_actual(self.row(i)[j])
    }

    /// Append `n` centre points (all columns 0) — e.g. to a two-level factorial to test curvature.
    pub fn with_center_points(mut self, n: usize) -> Self {
        let c = self.n_columns();
        for _ in 0..n {
            self.coded.extend(std::iter::repeat_n(0.0, c));
            self.point_types.push(PointType::Center);
            self.std_order.push(self.std_order.len() + 1);
        }
        self
    }

    /// The whole design `r` times over, in blocks (runs 1…N, then 1…N again, …): every design
    /// point replicated r times, as true replicates whose scatter is the pure error of the
    /// analysis ([`crate::anova::pure_error`]). `std_order` repeats the standard order in each
    /// block. r = 1 (or 0) returns the design unchanged.
    pub fn replicated(mut self, r: usize) -> Self {
        if r <= 1 {
            return self;
        }
        let (coded, types, order) = (
            self.coded.clone(),
            self.point_types.clone(),
            self.std_order.clone(),
        );
        for _ in 1..r {
            self.coded.extend_from_slice(&coded);
            self.point_types.extend_from_slice(&types);
            self.std_order.extend_from_slice(&order);
        }
        self
    }

    /// The same runs in a random order drawn from `seed` (ChaCha8; deterministic across
    /// platforms). `std_order` keeps each run's standard-order index.
    pub fn randomized(mut self, seed: u64) -> Self {
        let n = self.n_runs();
        let c = self.n_columns();
        let mut perm: Vec<usize> = (0..n).collect();
        perm.shuffle(&mut ChaCha8Rng::seed_from_u64(seed));
        let mut coded = Vec::with_capacity(self.coded.len());
        for &i in &perm {
            coded.extend_from_slice(&self.coded[i * c..(i + 1) * c]);
        }
        self.coded = coded;
        self.point_types = perm.iter().map(|&i| self.point_types[i]).collect();
        self.std_order = perm.iter().map(|&i| self.std_order[i]).collect();
        self
    }

    /// CSV text: `run,std_order,point,<coded columns…>,<factor>_actual…`; numbers to 13 significant digits.
    pub fn to_csv(&self) -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        let mut header = vec!["run".to_string(), "std_order".into(), "point".into()];
        header.extend(self.columns.iter().cloned());
        header.extend(self.factors.iter().map(|f| format!("{}_actual", f.name)));
        w.write_record(&header).expect("in-memory write");
        for i in 0..self.n_runs() {
            let mut rec = vec![
                (i + 1).to_string(),
                self.std_order[i].to_string(),
                self.point_types[i].as_str().to_string(),
            ];
            rec.extend(self.row(i).iter().map(|&v| fmt_num(v)));
            rec.extend((0..self.factors.len()).map(|j| fmt_num(self.actual(i, j))));
            w.write_record(&rec).expect("in-memory write");
        }
        String::from_utf8(w.into_inner().expect("in-memory flush")).expect("ASCII")
    }
}

/// A level for CSV: rounded to 13 significant digits (removes float noise such as
/// 0.30000000000000004 from the coding arithmetic) and printed in the shortest form
/// (`1`, `-0.7071067811865`, `61.55`).
fn fmt_num(v: f64) -> String {
    let r: f64 = format!("{v:.12e}").parse().unwrap_or(v);
    let r = if r == 0.0 { 0.0 } else { r };
    format!("{r}")
}

/// Column name for position `j` (0-based) of a screening design: A, B, …, Z, then X27, X28…
pub(crate) fn letter(j: usize) -> String {
    if j < 26 {
        char::from(b'A' + j as u8).to_string()
    } else {
        format!("X{}", j + 1)
    }
}

/// Validate a list of factors for a design: unique names, `min..=max` of them.
pub(crate) fn check_factors(
    factors: &[Factor],
    min: usize,
    max: usize,
    design: &str,
) -> crate::Result<()> {
    if factors.len() < min || factors.len() > max {
        return Err(crate::DoeError::invalid(
            "number of factors",
            factors.len(),
            format!("a {design} design takes {min} to {max} factors"),
        ));
    }
    let names: Vec<String> = factors.iter().map(|f| f.name.clone()).collect();
    crate::factor::check_unique(&names, "factor")
}

#[cfg(test)]
pub(crate) mod testutil {
    use crate::factor::Factor;

    /// Factors A, B, … with range −1..1 (actual = coded).
    pub fn unit_factors(k: usize) -> Vec<Factor> {
        (0..k)
            .map(|j| Factor::new(super::letter(j), -1.0, 1.0).unwrap())
            .collect()
    }

    /// Σᵢ xᵢⱼ xᵢₗ for columns j, l.
    pub fn dot(d: &super::Design, j: usize, l: usize) -> f64 {
        (0..d.n_runs()).map(|i| d.row(i)[j] * d.row(i)[l]).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn randomisation_is_a_seeded_permutation() {
        let d = box_behnken(&testutil::unit_factors(3), 5).unwrap();
        let r1 = d.clone().randomized(42);
        let r2 = d.clone().randomized(42);
        let r3 = d.clone().randomized(7);
        assert_eq!(r1, r2);
        assert_ne!(r1.std_order, r3.std_order);
        // Every run of the standard design appears exactly once, unchanged.
        let mut seen = vec![false; d.n_runs()];
        for i in 0..r1.n_runs() {
            let s = r1.std_order[i] - 1;
            assert!(!seen[s]);
            seen[s] = true;
            assert_eq!(r1.row(i), d.row(s));
        }
    }

    #[test]
    fn csv_has_coded_and_actual_columns() {
        let f = vec![
            Factor::new("C", 0.01, 0.41).unwrap(),
            Factor::new("E", 0.1, 1.1).unwrap(),
            Factor::new("G", 50.0, 100.0).unwrap(),
        ];
        let csv = box_behnken(&f, 5).unwrap().to_csv();
        let mut lines = csv.lines();
        assert_eq!(
            lines.next().unwrap(),
            "run,std_order,point,C,E,G,C_actual,E_actual,G_actual"
        );
        assert_eq!(lines.next().unwrap(), "1,1,edge,-1,-1,0,0.01,0.1,75");
        assert_eq!(csv.lines().count(), 18);
    }
}
