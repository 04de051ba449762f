//! The run's time series (SPEC §5): one CSV row per save time, with a header fixed at
//! creation (units in the column names).
//!
//! Durability: the header is written atomically; each row is then appended with a single
//! `write` of the complete line (ending in `\n`) and `fdatasync`ed. A killed run therefore
//! leaves the rows written so far; at worst (power loss, a kill inside the one `write`) the last
//! line lacks its `\n`. Recovery: [`read_time_series`] ignores an unterminated last line, and
//! [`TimeSeries::resume`] truncates to the last complete row and drops the rows later than the
//! checkpoint time, rewriting the file atomically before appending again.
//!
//! Numbers are written with Rust's `{}` for `f64`, the shortest string that parses back to the
//! same bits, so outputs are bit-reproducible and exact on reading (counts print as integers).

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use super::atomic::write_atomic_bytes;
use super::error::check_name;
use super::OutputError;

const WHAT: &str = "time series";

/// The SPEC §5 columns, in order: `time_s`, `adhered_mass_kg`, `contact_mass_kg`,
/// `shell_mass_kg`, `adhered_<part>` per tool part, `adhered_<region>` per blade region,
/// `adhered_<zone>` and then `occupancy_<zone>` per zone, `force_x_N`, `force_y_N`, `force_z_N`,
/// `torque_axis_Nm`, `power_W`, `kinetic_energy_J`, `contacts`, `max_overlap_ratio`, then
/// `asleep_particles`, `loose_soil_rms_speed_m_s` (m/s), `wall_bridged_mass_kg` (soil on the
/// tool left out of the adhered mass because it also touches a wall) and `weighed_mass_kg` (the
/// tools' load along gravity over g, averaged over the steps since the reading before).
/// Counts are numbers of particles; `max_overlap_ratio` is the largest overlap / radius;
/// `contacts` counts particle–particle and particle–wall contacts with a non-zero normal force
/// (not particle–tool contacts).
pub fn standard_columns(parts: &[&str], regions: &[&str], zones: &[&str]) -> Vec<String> {
    let mut c: Vec<String> = [
        "time_s",
        "adhered_mass_kg",
        "contact_mass_kg",
        "shell_mass_kg",
    ]
    .map(String::from)
    .to_vec();
    c.extend(parts.iter().map(|p| format!("adhered_{p}")));
    c.extend(regions.iter().map(|r| format!("adhered_{r}")));
    c.extend(zones.iter().map(|z| format!("adhered_{z}")));
    c.extend(zones.iter().map(|z| format!("occupancy_{z}")));
    c.extend(
        [
            "force_x_N",
            "force_y_N",
            "force_z_N",
            "torque_axis_Nm",
            "power_W",
            "kinetic_energy_J",
            "contacts",
            "max_overlap_ratio",
            "asleep_particles",
            "loose_soil_rms_speed_m_s",
            "wall_bridged_mass_kg",
            "weighed_mass_kg",
        ]
        .map(String::from),
    );
    c
}

/// A time-series CSV open for appending.
#[derive(Debug)]
pub struct TimeSeries {
    path: PathBuf,
    columns: Vec<String>,
    file: File,
    rows: usize,
    last_time_s: Option<f64>,
    line: String,
}

/// The rows of a time series read back.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    pub columns: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// The index of a column by name.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }
}

impl TimeSeries {
    /// Creates (or replaces) the series at `path` with this header. The first column must be
    /// `time_s`; names must be distinct, of ASCII letters, digits, `_`, `-`, `.`.
    pub fn create(path: impl Into<PathBuf>, columns: &[String]) -> Result<TimeSeries, OutputError> {
        let path = path.into();
        check_columns(columns)?;
        write_atomic_bytes(&path, header_line(columns).as_bytes())?;
        Self::open_append(path, columns, 0, None)
    }

    /// Reopens an existing series to continue a run from a checkpoint at `checkpoint_time_s`:
    /// the header must equal `columns`; rows later than the checkpoint and an unterminated last
    /// line are dropped (the file is rewritten atomically), and later rows are appended.
    pub fn resume(
        path: impl Into<PathBuf>,
        columns: &[String],
        checkpoint_time_s: f64,
    ) -> Result<TimeSeries, OutputError> {
        let path = path.into();
        check_columns(columns)?;
        let text = std::fs::read_to_string(&path).map_err(OutputError::io(&path))?;
        let complete = parse(&path, &text)?;
        if complete.columns != columns {
            return Err(OutputError::invalid(
                WHAT,
                format!("{}: header", path.display()),
                complete.columns.join(","),
                format!("the run's columns {}", columns.join(",")),
            ));
        }
        let keep = complete
            .rows
            .partition_point(|row| row[0] <= checkpoint_time_s);
        // Keep the original bytes of the header and of the kept rows.
        let end = text
            .match_indices('\n')
            .nth(keep)
            .map_or(text.len(), |(i, _)| i + 1);
        write_atomic_bytes(&path, &text.as_bytes()[..end])?;
        let last = keep.checked_sub(1).map(|k| complete.rows[k][0]);
        Self::open_append(path, columns, keep, last)
    }

    fn open_append(
        path: PathBuf,
        columns: &[String],
        rows: usize,
        last_time_s: Option<f64>,
    ) -> Result<TimeSeries, OutputError> {
        let file = OpenOptions::new()
            .append(true)
            .open(&path)
            .map_err(OutputError::io(&path))?;
        Ok(TimeSeries {
            path,
            columns: columns.to_vec(),
            file,
            rows,
            last_time_s,
            line: String::new(),
        })
    }

    /// Appends one row, one value per column, `row[0]` the time in s (finite and later than the
    /// previous row's). Other values may be any `f64` (`NaN` and `inf` read back as such).
    pub fn append(&mut self, row: &[f64]) -> Result<(), OutputError> {
        if row.len() != self.columns.len() {
            return Err(OutputError::Length {
                what: WHAT,
                array: "row".into(),
                reference: "columns",
                expected: self.columns.len(),
                found: row.len(),
            });
        }
        let t = row[0];
        if !t.is_finite() || self.last_time_s.is_some_and(|last| t <= last) {
            return Err(OutputError::invalid(
                WHAT,
                "time_s",
                t,
                match self.last_time_s {
                    Some(last) => format!("a finite time later than the previous row's, {last} s"),
                    None => "a finite time".into(),
                },
            ));
        }
        use std::fmt::Write as _;
        self.line.clear();
        for (k, v) in row.iter().enumerate() {
            if k > 0 {
                self.line.push(',');
            }
            let _ = write!(self.line, "{v}");
        }
        self.line.push('\n');
        let io = OutputError::io(&self.path);
        (&self.file)
            .write_all(self.line.as_bytes())
            .and_then(|()| self.file.sync_data())
            .map_err(io)?;
        self.rows += 1;
        self.last_time_s = Some(t);
        Ok(())
    }

    /// The index of a column by name.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Number of data rows in the file.
    pub fn rows(&self) -> usize {
        self.rows
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Reads a time series back (complete rows only: an unterminated last line is ignored).
pub fn read_time_series(path: &Path) -> Result<Table, OutputError> {
    let text = std::fs::read_to_string(path).map_err(OutputError::io(path))?;
    parse(path, &text)
}

fn parse(path: &Path, text: &str) -> Result<Table, OutputError> {
    let err = |line: usize, message: String| OutputError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    };
    // Only lines terminated by '\n' are complete.
    let complete = match text.rfind('\n') {
        Some(i) => &text[..i],
        None => return Err(err(1, "no complete header line".into())),
    };
    let mut lines = complete.split('\n');
    let columns: Vec<String> = lines
        .next()
        .unwrap_or_default()
        .split(',')
        .map(String::from)
        .collect();
    if columns.first().map(String::as_str) != Some("time_s") {
        return Err(err(
            1,
            format!("header {:?} does not start with time_s", columns.join(",")),
        ));
    }
    let mut rows = Vec::new();
    for (k, line) in lines.enumerate() {
        let row: Vec<f64> = line
            .split(',')
            .map(|f| f.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| err(k + 2, format!("{e} in {line:?}")))?;
        if row.len() != columns.len() {
            return Err(err(
                k + 2,
                format!(
                    "{} fields, expected {} (the header's)",
                    row.len(),
                    columns.len()
                ),
            ));
        }
        rows.push(row);
    }
    Ok(Table { columns, rows })
}

fn header_line(columns: &[String]) -> String {
    let mut s = columns.join(",");
    s.push('\n');
    s
}

fn check_columns(columns: &[String]) -> Result<(), OutputError> {
    if columns.first().map(String::as_str) != Some("time_s") {
        return Err(OutputError::invalid(
            WHAT,
            "columns[0]",
            format!("{:?}", columns.first().map(String::as_str).unwrap_or("")),
            "\"time_s\"",
        ));
    }
    for (k, c) in columns.iter().enumerate() {
        check_name(WHAT, &format!("columns[{k}]"), c)?;
        if columns[..k].contains(c) {
            return Err(OutputError::invalid(
                WHAT,
                format!("columns[{k}]"),
                format!("{c:?}"),
                "a name not already used by an earlier column",
            ));
        }
    }
    Ok(())
}
