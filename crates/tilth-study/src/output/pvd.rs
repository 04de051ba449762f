//! ParaView time collections (`.pvd`): a list of `(time, file)` datasets, rewritten atomically
//! each time a frame is added, so a run killed at any moment leaves a valid collection of the
//! frames completely written so far.
//!
//! Format (ParaView's `vtkPVDReader`):
//! `<VTKFile type="Collection" version="0.1"><Collection><DataSet timestep=".." group="" part="0"
//! file=".."/>…</Collection></VTKFile>`, file names relative to the `.pvd`'s directory.

use std::path::{Path, PathBuf};

use super::atomic::write_atomic;
use super::OutputError;

/// One dataset of a collection.
#[derive(Clone, Debug, PartialEq)]
pub struct PvdEntry {
    /// Simulated time, s.
    pub time_s: f64,
    /// File relative to the `.pvd`'s directory, `/`-separated.
    pub file: String,
}

/// A `.pvd` collection and its path.
#[derive(Clone, Debug, PartialEq)]
pub struct Collection {
    path: PathBuf,
    entries: Vec<PvdEntry>,
}

impl Collection {
    /// An empty collection at `path`; nothing is written until [`Collection::push`] or
    /// [`Collection::save`].
    pub fn new(path: impl Into<PathBuf>) -> Collection {
        Collection {
            path: path.into(),
            entries: Vec::new(),
        }
    }

    /// Reads an existing collection (as written by [`Collection::save`] or by ParaView).
    pub fn load(path: impl Into<PathBuf>) -> Result<Collection, OutputError> {
        let path = path.into();
        let text = std::fs::read_to_string(&path).map_err(OutputError::io(&path))?;
        let parse = |line: usize, message: String| OutputError::Parse {
            path: path.clone(),
            line,
            message,
        };
        let doc = roxmltree::Document::parse(&text)
            .map_err(|e| parse(e.pos().row as usize, e.to_string()))?;
        let root = doc.root_element();
        if root.tag_name().name() != "VTKFile" || root.attribute("type") != Some("Collection") {
            return Err(parse(1, "not a VTKFile of type \"Collection\"".into()));
        }
        let mut entries = Vec::new();
        for node in root.descendants().filter(|n| n.has_tag_name("DataSet")) {
            let line = doc.text_pos_at(node.range().start).row as usize;
            let time = node
                .attribute("timestep")
                .ok_or_else(|| parse(line, "DataSet without timestep".into()))?;
            let time_s: f64 = time
                .parse()
                .map_err(|_| parse(line, format!("timestep {time:?} is not a number")))?;
            let file = node
                .attribute("file")
                .ok_or_else(|| parse(line, "DataSet without file".into()))?;
            entries.push(PvdEntry {
                time_s,
                file: file.to_string(),
            });
        }
        Ok(Collection { path, entries })
    }

    /// The `.pvd` file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The datasets in order of time.
    pub fn entries(&self) -> &[PvdEntry] {
        &self.entries
    }

    /// Time of the last dataset, s.
    pub fn last_time(&self) -> Option<f64> {
        self.entries.last().map(|e| e.time_s)
    }

    /// Checks that a dataset at `time_s` may follow the existing ones (finite, strictly later).
    pub fn check_next_time(&self, time_s: f64) -> Result<(), OutputError> {
        let after = self.last_time();
        if time_s.is_finite() && after.is_none_or(|t| time_s > t) {
            Ok(())
        } else {
            Err(OutputError::invalid(
                "pvd collection",
                format!("{}: timestep", self.path.display()),
                time_s,
                match after {
                    Some(t) => format!("a finite time later than the last one, {t} s"),
                    None => "a finite time".into(),
                },
            ))
        }
    }

    /// Adds a dataset (its file must already be complete) and rewrites the `.pvd` atomically.
    pub fn push(&mut self, time_s: f64, file: impl Into<String>) -> Result<(), OutputError> {
        self.check_next_time(time_s)?;
        self.entries.push(PvdEntry {
            time_s,
            file: file.into(),
        });
        if let Err(e) = self.save() {
            self.entries.pop();
            return Err(e);
        }
        Ok(())
    }

    /// Removes the datasets later than `time_s` (s) from memory and returns them; call
    /// [`Collection::save`] to rewrite the file.
    pub fn drop_after(&mut self, time_s: f64) -> Vec<PvdEntry> {
        let keep = self.entries.partition_point(|e| e.time_s <= time_s);
        self.entries.split_off(keep)
    }

    /// Writes the collection atomically. Times are written in Rust's shortest round-trip form.
    pub fn save(&self) -> Result<(), OutputError> {
        write_atomic(&self.path, |w| {
            use std::io::Write;
            writeln!(w, "<?xml version=\"1.0\"?>")?;
            writeln!(
                w,
                "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">"
            )?;
            writeln!(w, "  <Collection>")?;
            for e in &self.entries {
                writeln!(
                    w,
                    "    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>",
                    e.time_s,
                    escape_attr(&e.file)
                )?;
            }
            writeln!(w, "  </Collection>\n</VTKFile>")
        })
    }
}

/// Escapes the five XML special characters of an attribute value.
fn escape_attr(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}
