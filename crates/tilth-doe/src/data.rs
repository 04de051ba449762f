//! Tabular data: CSV text parsed into named columns, with errors that name the column and the
//! line; and atomic file writes (write a temporary file in the same folder, then rename).

use crate::error::{DoeError, Result};
use std::io::Write;
use std::path::Path;

/// A CSV table held as text cells; columns are converted to numbers on request, so that a
/// non-numeric cell is an error only when its column is used.
#[derive(Debug, Clone)]
pub struct DataTable {
    header: Vec<String>,
    /// Row-major cells, `rows × header.len()`.
    cells: Vec<Vec<String>>,
    /// 1-based file line of each row.
    lines: Vec<u64>,
}

impl DataTable {
    /// Parse CSV text with a header row. Cells are trimmed; lines starting with `#` are comments;
    /// a leading byte-order mark is ignored.
    pub fn from_csv_str_raw(text: &str) -> Result<Self> {
        // A spreadsheet's UTF-8 byte-order mark would otherwise stick to the first column name.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut rdr = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(text.as_bytes());
        let header: Vec<String> = rdr
            .headers()
            .map_err(csv_err)?
            .iter()
            .map(str::to_string)
            .collect();
        if header.is_empty() || header.iter().all(String::is_empty) {
            return Err(DoeError::Csv {
                line: Some(1),
                message: "no header row".into(),
            });
        }
        for (i, h) in header.iter().enumerate() {
            if h.is_empty() {
                return Err(DoeError::Csv {
                    line: Some(1),
                    message: format!("header column {} has no name", i + 1),
                });
            }
            if header[..i].contains(h) {
                return Err(DoeError::Csv {
                    line: Some(1),
                    message: format!("column `{h}` appears twice in the header"),
                });
            }
        }
        let mut cells = Vec::new();
        let mut lines = Vec::new();
        for rec in rdr.records() {
            let rec = rec.map_err(csv_err)?;
            lines.push(rec.position().map(|p| p.line()).unwrap_or(0));
            cells.push(rec.iter().map(str::to_string).collect());
        }
        if cells.is_empty() {
            return Err(DoeError::Csv {
                line: None,
                message: "the file has a header but no data rows".into(),
            });
        }
        Ok(DataTable {
            header,
            cells,
            lines,
        })
    }

    /// Read and parse a CSV file.
    pub fn from_path(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            DoeError::invalid("data file", path.display(), format!("cannot be read: {e}"))
        })?;
        Self::from_csv_str_raw(&text)
    }

    /// Column names in file order.
    pub fn header(&self) -> &[String] {
        &self.header
    }

    /// Number of data rows.
    pub fn n_rows(&self) -> usize {
        self.cells.len()
    }

    fn index(&self, name: &str) -> Result<usize> {
        self.header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| DoeError::MissingColumn {
                column: name.to_string(),
                available: self.header.clone(),
            })
    }

    /// The cells of a column as text.
    pub fn raw_column(&self, name: &str) -> Result<Vec<String>> {
        let j = self.index(name)?;
        Ok(self.cells.iter().map(|r| r[j].clone()).collect())
    }

    /// The cells of a column as finite numbers; the error names the column, the line and the text.
    pub fn numeric_column(&self, name: &str) -> Result<Vec<f64>> {
        let j = self.index(name)?;
        self.cells
            .iter()
            .zip(&self.lines)
            .map(|(r, &line)| {
                let s = &r[j];
                s.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| DoeError::NonNumeric {
                        column: name.to_string(),
                        line,
                        value: s.clone(),
                    })
            })
            .collect()
    }

    /// Several numeric columns as a row-major flat array `rows × names.len()`.
    pub fn numeric_matrix(&self, names: &[String]) -> Result<Vec<f64>> {
        let cols: Vec<Vec<f64>> = names
            .iter()
            .map(|n| self.numeric_column(n))
            .collect::<Result<_>>()?;
        let mut out = Vec::with_capacity(self.n_rows() * names.len());
        for i in 0..self.n_rows() {
            for c in &cols {
                out.push(c[i]);
            }
        }
        Ok(out)
    }
}

fn csv_err(e: csv::Error) -> DoeError {
    let line = e.position().map(|p| p.line());
    let message = match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("row has {len} fields but the header has {expected_len}"),
        csv::ErrorKind::Utf8 { .. } => "the file is not valid UTF-8".to_string(),
        _ => e.to_string(),
    };
    DoeError::Csv { line, message }
}

/// Write `bytes` to `path` atomically: write a temporary file in the same directory, flush it to
/// disk, then rename it over `path`. On any failure the temporary file is removed and `path` is
/// left as it was (nothing half-written).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let file_name = path
        .file_name()
        .ok_or_else(|| std::io::Error::other(format!("{} has no file name", path.display())))?;
    let tmp = dir.join(format!(
        ".{}.tmp-{}",
        file_name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_and_errors_name_the_column_and_line() {
        let t = DataTable::from_csv_str_raw("run,A,Q\n1,1,3.5\n2,-1,x\n").unwrap();
        assert_eq!(t.numeric_column("A").unwrap(), vec![1.0, -1.0]);
        let e = t.numeric_column("Q").unwrap_err();
        assert_eq!(
            e,
            DoeError::NonNumeric {
                column: "Q".into(),
                line: 3,
                value: "x".into()
            }
        );
        let e = t.numeric_column("B").unwrap_err().to_string();
        assert!(e.contains("`B`") && e.contains("run, A, Q"), "{e}");
    }

    #[test]
    fn ragged_rows_and_nan_are_rejected() {
        let e = DataTable::from_csv_str_raw("A,Q\n1,2\n1,2,3\n").unwrap_err();
        assert!(
            matches!(e, DoeError::Csv { line: Some(3), .. }),
            "{e:?}: {e}"
        );
        let t = DataTable::from_csv_str_raw("A,Q\n1,NaN\n2,\n").unwrap();
        assert!(t.numeric_column("Q").is_err());
        let t = DataTable::from_csv_str_raw("A,Q\n1,inf\n2,\n").unwrap();
        assert!(t
            .numeric_column("Q")
            .unwrap_err()
            .to_string()
            .contains("line 2"));
        let t = DataTable::from_csv_str_raw("A,Q\n1,2\n2,\n").unwrap();
        let e = t.numeric_column("Q").unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("empty"), "{e}");
        // Byte-order mark from a spreadsheet export.
        let t = DataTable::from_csv_str_raw("\u{feff}A,Q\n1,2\n").unwrap();
        assert_eq!(t.header()[0], "A");
        assert!(DataTable::from_csv_str_raw("A,A\n1,2\n").is_err());
        assert!(DataTable::from_csv_str_raw("A,Q\n").is_err());
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp() {
        let dir = std::env::temp_dir().join(format!("tilth-doe-aw-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("out.csv");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "two");
        let n = std::fs::read_dir(&dir).unwrap().count();
        assert_eq!(n, 1);
        // A write into a missing directory fails and creates nothing.
        assert!(write_atomic(&dir.join("no/such/dir.csv"), b"x").is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
