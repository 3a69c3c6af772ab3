//! The validation library: reference cases shipped in the repository (`validation/<name>/`,
//! one folder a case: its case file(s), `reference.toml` with the reference values, bands and
//! citation, and reference data as small CSV files), the comparisons, and the report
//! (`plunge validate`).
//!
//! Each case runs at one of two sizes, [`Size::Quick`] (coarse and short, for the test suite)
//! and [`Size::Full`] (for the report, `docs/validation.md`). The sizes are `--set` overrides
//! written in the case's `reference.toml`, applied to its case files. A case measures
//! quantities by key; `reference.toml` holds, for each key, the reference value and the band a
//! result must fall in, so that the numbers a case is judged by are data beside their
//! citation, not constants in the code. A quantity the run could not measure (it stopped
//! before the time it is read at) is a failing row that says why.
//!
//! The case files are compiled into the binary, so an installed `plunge` validates itself
//! wherever it runs.

mod cases;
mod data;
mod report;

pub use data::{first_crossing, interp, linear_fit, mean_over, median_over, peak, Table};
pub use report::{machine_description, merge_reports, write_json, write_markdown, ReportMeta};

use crate::case::{self, schema::Case};
use crate::run::{self, Observer, Progress, RunError, RunOptions};
use crate::simulation::Simulation;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Which size of a case to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Size {
    /// Coarse and short: minutes for the whole library (CI).
    Quick,
    /// The report's resolution and duration.
    Full,
}

impl Size {
    /// `"quick"` or `"full"`.
    pub fn name(self) -> &'static str {
        match self {
            Size::Quick => "quick",
            Size::Full => "full",
        }
    }
}

/// A reference value or a result: a number or a word (a breaker type).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Value {
    /// A number, in the row's unit.
    Num(f64),
    /// A word, e.g. `"plunging"`.
    Text(String),
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Num(v) => write!(f, "{}", fmt_num(*v)),
            Value::Text(s) => write!(f, "{s}"),
        }
    }
}

/// Four significant digits, plain or in e-notation.
pub fn fmt_num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.3e}")
    }
}

/// The band a result must fall in.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Band {
    /// `[low, high]`, both included.
    Range([f64; 2]),
    /// One of these words.
    OneOf(Vec<String>),
}

impl Band {
    /// Whether `v` lies in the band.
    pub fn contains(&self, v: &Value) -> bool {
        match (self, v) {
            (Band::Range([lo, hi]), Value::Num(x)) => x.is_finite() && *x >= *lo && *x <= *hi,
            (Band::OneOf(words), Value::Text(s)) => words.iter().any(|w| w == s),
            _ => false,
        }
    }
}

impl std::fmt::Display for Band {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Band::Range([lo, hi]) => write!(f, "[{}, {}]", fmt_num(*lo), fmt_num(*hi)),
            Band::OneOf(w) => write!(f, "{}", w.join(" or ")),
        }
    }
}

/// One quantity of a case as `reference.toml` states it.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RowSpec {
    /// The key the case's comparison fills.
    pub key: String,
    /// What is compared, as the report prints it (with its unit).
    pub quantity: String,
    /// The reference value.
    pub reference: Value,
    /// The band the result must fall in.
    pub band: Band,
    /// Sizes this row is judged at (default both). A row that only the full resolution or
    /// duration can meet (a steady state, a late gauge) names `["full"]`.
    #[serde(default)]
    pub sizes: Option<Vec<String>>,
}

/// The `--set` overrides of the two sizes.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sizes {
    /// Overrides for the quick size.
    #[serde(default)]
    pub quick: Vec<String>,
    /// Overrides for the full size.
    #[serde(default)]
    pub full: Vec<String>,
}

/// A case's `reference.toml`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// Title of the case.
    pub title: String,
    /// One line: what it checks.
    pub checks: String,
    /// Where the reference values come from (publication, and where the numbers were read).
    pub citation: String,
    /// Short notes the report prints under the case's table: why a key has its value, how a
    /// quantity is measured.
    #[serde(default)]
    pub notes: Vec<String>,
    /// Overrides of each size.
    #[serde(default)]
    pub sizes: Sizes,
    /// The quantities.
    #[serde(rename = "row")]
    pub rows: Vec<RowSpec>,
}

impl Spec {
    /// The overrides of `size`.
    pub fn overrides(&self, size: Size) -> &[String] {
        match size {
            Size::Quick => &self.sizes.quick,
            Size::Full => &self.sizes.full,
        }
    }
}

/// One row of the report.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Row {
    /// Case name.
    pub case: String,
    /// What is compared.
    pub quantity: String,
    /// Reference value.
    pub reference: Value,
    /// What the code gave (`null` when it could not be measured).
    pub result: Option<Value>,
    /// The band.
    pub band: Band,
    /// Whether the result lies in the band.
    pub pass: bool,
    /// Why a result is missing, or how it was obtained.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub note: String,
}

/// A figure of a case.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Figure {
    /// The PNG, relative to the report's folder.
    pub path: String,
    /// Caption.
    pub caption: String,
}

/// The outcome of one case.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CaseReport {
    /// Case name.
    pub name: String,
    /// Title.
    pub title: String,
    /// What it checks.
    pub checks: String,
    /// Citation of the reference.
    pub citation: String,
    /// The size run.
    pub size: Size,
    /// The overrides of that size.
    pub overrides: Vec<String>,
    /// The rows.
    pub rows: Vec<Row>,
    /// Figures.
    pub figures: Vec<Figure>,
    /// Notes: the case's own, then what the run printed (how it ended, offsets applied).
    pub notes: Vec<String>,
    /// Wall-clock seconds of the case.
    pub wall_seconds: f64,
    /// Particles × steps of its runs.
    pub particle_steps: f64,
}

impl CaseReport {
    /// Whether every row passes.
    pub fn passed(&self) -> bool {
        self.rows.iter().all(|r| r.pass)
    }
}

/// Errors that stop the validation itself (not a failing row).
#[derive(Debug, thiserror::Error)]
pub enum ValidationError {
    /// A shipped file does not parse: a defect of the library.
    #[error("validation/{case}/{file}: {message}")]
    Shipped {
        /// Case.
        case: String,
        /// File.
        file: String,
        /// What is wrong.
        message: String,
    },
    /// A case file does not parse or build after the size's overrides.
    #[error("{0}")]
    Case(String),
    /// Writing outputs failed.
    #[error("writing {path}: {source}")]
    Io {
        /// File.
        path: PathBuf,
        /// OS error.
        source: std::io::Error,
    },
}

/// What a case measured: values by key, figures, notes.
#[derive(Default)]
pub struct Measured {
    values: BTreeMap<String, Value>,
    missing: BTreeMap<String, String>,
    figures: Vec<Figure>,
    notes: Vec<String>,
}

impl Measured {
    /// Records a number.
    pub fn num(&mut self, key: &str, v: f64) {
        self.values.insert(key.to_string(), Value::Num(v));
    }
    /// Records a word.
    pub fn text(&mut self, key: &str, v: &str) {
        self.values.insert(key.to_string(), Value::Text(v.to_string()));
    }
    /// Records a number when it is `Some`, else why it is missing.
    pub fn num_or(&mut self, key: &str, v: Option<f64>, why: &str) {
        match v {
            Some(v) if v.is_finite() => self.num(key, v),
            _ => {
                self.missing.insert(key.to_string(), why.to_string());
            }
        }
    }
    /// Records why `key` has no value.
    pub fn missing(&mut self, key: &str, why: &str) {
        self.missing.insert(key.to_string(), why.to_string());
    }
    /// Adds a note to the report.
    pub fn note(&mut self, s: impl Into<String>) {
        self.notes.push(s.into());
    }
    /// Adds a figure.
    pub fn figure(&mut self, path: String, caption: impl Into<String>) {
        self.figures.push(Figure {
            path,
            caption: caption.into(),
        });
    }
}

/// A case of the library: its name, its files (compiled in) and its comparison.
pub struct Entry {
    /// Name (the folder under `validation/`).
    pub name: &'static str,
    /// The folder's files: name and content.
    pub files: &'static [(&'static str, &'static str)],
    /// Runs the case and measures its quantities.
    pub run: fn(&mut Ctx) -> Result<Measured, ValidationError>,
}

impl Entry {
    /// The content of one of the case's files.
    pub fn file(&self, name: &str) -> Result<&'static str, ValidationError> {
        self.files
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, t)| *t)
            .ok_or_else(|| ValidationError::Shipped {
                case: self.name.into(),
                file: name.into(),
                message: "not compiled into the library".into(),
            })
    }

    /// The parsed `reference.toml`.
    pub fn spec(&self) -> Result<Spec, ValidationError> {
        let text = self.file("reference.toml")?;
        toml::from_str(text).map_err(|e| ValidationError::Shipped {
            case: self.name.into(),
            file: "reference.toml".into(),
            message: e.to_string(),
        })
    }

    /// The case's files that `root/validation/<name>/` holds with a content other than the
    /// built-in one, by name (a file absent there is not listed). `plunge validate` runs the
    /// built-in files: these are edits that the run does not see until plunge is rebuilt.
    pub fn edited_on_disk(&self, root: &Path) -> Vec<&'static str> {
        let folder = root.join("validation").join(self.name);
        self.files
            .iter()
            .filter(|(name, content)| std::fs::read_to_string(folder.join(name)).is_ok_and(|disk| disk != *content))
            .map(|(name, _)| *name)
            .collect()
    }

    /// A reference CSV of the case.
    pub fn table(&self, name: &str) -> Result<Table, ValidationError> {
        Table::parse(self.file(name)?).map_err(|message| ValidationError::Shipped {
            case: self.name.into(),
            file: name.into(),
            message,
        })
    }
}

/// Every case of the library, in report order.
pub fn library() -> &'static [Entry] {
    cases::LIBRARY
}

/// How one run of a case ended.
pub struct RunOutcome {
    /// The case as run.
    pub case: Case,
    /// Its `probes.csv`.
    pub probes: Table,
    /// The run's folder.
    pub dir: PathBuf,
    /// `None` if it reached its end; else the instability message and the time reached.
    pub stopped: Option<(String, f64)>,
    /// Simulated time reached (s).
    pub time: f64,
    /// Summary of the run.
    pub summary: run::Summary,
}

impl RunOutcome {
    /// Why a quantity read at time `t` is missing, if the run stopped before it.
    pub fn missing_at(&self, t: f64) -> Option<String> {
        match &self.stopped {
            Some((msg, at)) if *at < t => Some(format!("run stopped at t = {at:.3} s, before {t:.3} s: {msg}")),
            _ => None,
        }
    }

    /// A note on how the run ended.
    pub fn ending(&self, label: &str) -> String {
        match &self.stopped {
            None => format!(
                "{label}: ran to t = {:.3} s, {} particles, {} steps, {:.1} s wall time, largest density deviation {:.2} %",
                self.time,
                self.summary.particles.total,
                self.summary.steps,
                self.summary.wall_seconds,
                100.0 * self.summary.max_density_deviation
            ),
            Some((msg, at)) => format!("{label}: STOPPED at t = {at:.3} s of {:.3} s: {msg}", self.case.end_time),
        }
    }
}

/// Receives the validation's progress.
pub trait Reporter {
    /// A line of progress (a case started or finished, a run's progress).
    fn line(&mut self, s: &str);
}

/// What a case's comparison is handed: the case's files, the size, where to write.
pub struct Ctx<'a> {
    /// The case.
    pub entry: &'a Entry,
    /// Its reference.
    pub spec: Spec,
    /// The size run.
    pub size: Size,
    /// The report's folder.
    pub report_dir: PathBuf,
    /// This case's run folder (`<report>/runs/<name>`).
    pub run_dir: PathBuf,
    /// Overrides applied to every case file after the size's (`plunge validate --set`).
    pub sets: Vec<String>,
    particle_steps: f64,
    reporter: &'a mut dyn Reporter,
}

struct RunObserver<'r> {
    reporter: &'r mut dyn Reporter,
    label: String,
    last: Instant,
}

impl Observer for RunObserver<'_> {
    fn progress(&mut self, p: &Progress) {
        if self.last.elapsed().as_secs_f64() > 30.0 {
            self.last = Instant::now();
            self.reporter.line(&format!(
                "  {}: t = {:.3} / {:.3} s, {:.0} steps/s",
                self.label, p.time, p.end_time, p.steps_per_second
            ));
        }
    }
    fn message(&mut self, _: &str) {}
}

impl Ctx<'_> {
    /// The case text of `file` with the size's overrides, the library-wide overrides
    /// (`plunge validate --set`) and `extra` applied, in that order.
    pub fn case_text(&self, file: &str, extra: &[String]) -> Result<String, ValidationError> {
        let mut text = self.entry.file(file)?.to_string();
        for s in self.spec.overrides(self.size).iter().chain(&self.sets).chain(extra) {
            text = case::apply_override(&text, s)
                .map_err(|e| ValidationError::Case(format!("validation/{}/{file}: --set {s}: {e}", self.entry.name)))?;
        }
        Ok(text)
    }

    /// Parses `file` with the size's overrides and `extra`. The case's files are written to
    /// `<run_dir>/case_files/` first, and the case is parsed from there, so that the tables it
    /// names resolve.
    pub fn case(&self, file: &str, extra: &[String]) -> Result<Case, ValidationError> {
        let text = self.case_text(file, extra)?;
        let folder = self.run_dir.join("case_files");
        std::fs::create_dir_all(&folder).map_err(|source| ValidationError::Io {
            path: folder.clone(),
            source,
        })?;
        for (name, content) in self.entry.files {
            let path = folder.join(name);
            crate::io::atomic::write_atomic(&path, content.as_bytes())
                .map_err(|source| ValidationError::Io { path, source })?;
        }
        case::parse(&text, &folder.join(file)).map_err(|e| ValidationError::Case(e.to_string()))
    }

    /// Builds `file` (with the overrides) into a simulation, for cases that step it here.
    pub fn build(&self, file: &str, extra: &[String]) -> Result<(Case, Simulation<2>), ValidationError> {
        let c = self.case(file, extra)?;
        let (sim, _) = crate::setup::build(&c)
            .map_err(|e| ValidationError::Case(format!("validation/{}/{file}: {e}", self.entry.name)))?;
        Ok((c, sim))
    }

    /// Counts work done by a run stepped here (particles × steps).
    pub fn add_work(&mut self, particle_steps: f64) {
        self.particle_steps += particle_steps;
    }

    /// A progress line.
    pub fn progress(&mut self, s: &str) {
        self.reporter.line(s);
    }

    /// Runs `file` (with the overrides and `extra`) through the run driver into
    /// `<run_dir>/<label>/`, to its end or to an instability.
    pub fn run(&mut self, file: &str, extra: &[String], label: &str) -> Result<RunOutcome, ValidationError> {
        let c = self.case(file, extra)?;
        let dir = self.run_dir.join(label);
        if dir.exists() {
            std::fs::remove_dir_all(&dir).map_err(|source| ValidationError::Io {
                path: dir.clone(),
                source,
            })?;
        }
        let source = self.run_dir.join("case_files").join(file);
        let mut obs = RunObserver {
            reporter: &mut *self.reporter,
            label: format!("{}/{label}", self.entry.name),
            last: Instant::now(),
        };
        let r = run::run_with(
            &c,
            &source,
            &dir,
            &mut obs,
            RunOptions {
                force: false,
                overwrite: false,
            },
        );
        let (summary, stopped) = match r {
            Ok(s) => (s, None),
            Err(RunError::Unstable(e, s)) => {
                let t = s.simulated_time;
                (*s, Some((e.to_string(), t)))
            }
            Err(e) => return Err(ValidationError::Case(e.to_string())),
        };
        self.particle_steps += summary.particles.total as f64 * summary.steps as f64;
        let probes_path = dir.join("probes.csv");
        let probes = if probes_path.exists() {
            let text = std::fs::read_to_string(&probes_path).map_err(|source| ValidationError::Io {
                path: probes_path.clone(),
                source,
            })?;
            Table::parse(&text).map_err(|m| ValidationError::Case(format!("{}: {m}", probes_path.display())))?
        } else {
            Table::default()
        };
        Ok(RunOutcome {
            case: c,
            probes,
            dir,
            time: summary.simulated_time,
            stopped,
            summary,
        })
    }

    /// Draws x–y series into the figure `<case>_<stem>.png` and adds it to `m`.
    #[allow(clippy::too_many_arguments)]
    pub fn plot(
        &self,
        m: &mut Measured,
        stem: &str,
        title: &str,
        x_label: &str,
        y_label: &str,
        series: &[crate::io::plot::Series],
        caption: &str,
    ) -> Result<(), ValidationError> {
        let (rel, abs) = self.figure_path(stem);
        crate::io::plot::series_png(&abs, title, x_label, y_label, series).map_err(|e| ValidationError::Io {
            path: abs.clone(),
            source: std::io::Error::other(e.to_string()),
        })?;
        m.figure(rel, caption);
        Ok(())
    }

    /// The path (relative to the report) and the absolute path of a figure of this case.
    pub fn figure_path(&self, stem: &str) -> (String, PathBuf) {
        let rel = format!("figures/{}_{stem}.png", self.entry.name);
        let abs = self.report_dir.join(&rel);
        (rel, abs)
    }
}

/// The cases `only` selects, or an error naming the unknown one and the valid names.
pub fn select(only: &[String]) -> Result<Vec<&'static Entry>, String> {
    let lib = library();
    if only.is_empty() {
        return Ok(lib.iter().collect());
    }
    let mut out = Vec::new();
    for n in only {
        match lib.iter().find(|e| e.name == n) {
            Some(e) => out.push(e),
            None => {
                let names: Vec<_> = lib.iter().map(|e| e.name).collect();
                return Err(format!("--only {n}: no such case; valid: {}", names.join(", ")));
            }
        }
    }
    Ok(out)
}

/// Runs one case at `size`, writing its runs under `out/runs/<name>` and figures under
/// `out/figures`.
pub fn run_case(
    entry: &Entry,
    size: Size,
    sets: &[String],
    out: &Path,
    reporter: &mut dyn Reporter,
) -> Result<CaseReport, ValidationError> {
    let spec = entry.spec()?;
    let start = Instant::now();
    let run_dir = out.join("runs").join(entry.name);
    for d in [&run_dir, &out.join("figures")] {
        std::fs::create_dir_all(d).map_err(|source| ValidationError::Io {
            path: d.to_path_buf(),
            source,
        })?;
    }
    let mut ctx = Ctx {
        entry,
        spec: spec.clone(),
        size,
        report_dir: out.to_path_buf(),
        run_dir,
        sets: sets.to_vec(),
        particle_steps: 0.0,
        reporter,
    };
    let measured = (entry.run)(&mut ctx)?;
    let particle_steps = ctx.particle_steps;
    let rows = spec
        .rows
        .iter()
        .filter(|r| r.sizes.as_ref().is_none_or(|s| s.iter().any(|s| s == size.name())))
        .map(|r| {
            let result = measured.values.get(&r.key).cloned();
            let pass = result.as_ref().is_some_and(|v| r.band.contains(v));
            let note = if result.is_none() {
                measured
                    .missing
                    .get(&r.key)
                    .cloned()
                    .unwrap_or_else(|| format!("not measured (key `{}`)", r.key))
            } else {
                String::new()
            };
            Row {
                case: entry.name.into(),
                quantity: r.quantity.clone(),
                reference: r.reference.clone(),
                result,
                band: r.band.clone(),
                pass,
                note,
            }
        })
        .collect();
    let mut notes = spec.notes.clone();
    notes.extend(measured.notes);
    let mut overrides = spec.overrides(size).to_vec();
    overrides.extend(sets.iter().cloned());
    Ok(CaseReport {
        name: entry.name.into(),
        title: spec.title,
        checks: spec.checks,
        citation: spec.citation,
        size,
        overrides,
        rows,
        figures: measured.figures,
        notes,
        wall_seconds: start.elapsed().as_secs_f64(),
        particle_steps,
    })
}

/// The estimated work of a case at `size`: particles and steps of each of its runs, from the
/// case files and the initial time step (no run).
pub fn estimate(entry: &Entry, size: Size) -> Result<Vec<(String, usize, f64)>, ValidationError> {
    let spec = entry.spec()?;
    let mut out = Vec::new();
    let tmp = tempfile::tempdir().map_err(|source| ValidationError::Io {
        path: std::env::temp_dir(),
        source,
    })?;
    for (name, content) in entry.files {
        let path = tmp.path().join(name);
        std::fs::write(&path, content).map_err(|source| ValidationError::Io { path, source })?;
    }
    for (name, _) in entry
        .files
        .iter()
        .filter(|(n, _)| n.ends_with(".toml") && *n != "reference.toml")
    {
        let mut text = entry.file(name)?.to_string();
        for s in spec.overrides(size) {
            text = case::apply_override(&text, s)
                .map_err(|e| ValidationError::Case(format!("validation/{}/{name}: --set {s}: {e}", entry.name)))?;
        }
        let c = case::parse(&text, &tmp.path().join(name)).map_err(|e| ValidationError::Case(e.to_string()))?;
        let (sim, _) = crate::setup::build(&c).map_err(|e| ValidationError::Case(e.to_string()))?;
        let steps = crate::cli::estimated_steps(&c, &sim);
        out.push((name.to_string(), sim.particles.len(), steps));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edited_on_disk_lists_only_the_files_that_differ_from_the_built_in_ones() {
        let entry = &library()[0];
        let root = tempfile::tempdir().unwrap();
        let folder = root.path().join("validation").join(entry.name);
        std::fs::create_dir_all(&folder).unwrap();
        assert!(entry.edited_on_disk(root.path()).is_empty(), "no files on disk");
        let (same, same_text) = entry.files[0];
        std::fs::write(folder.join(same), same_text).unwrap();
        assert!(entry.edited_on_disk(root.path()).is_empty(), "an identical copy");
        let (edited, edited_text) = entry.files[1];
        std::fs::write(folder.join(edited), format!("{edited_text}\n# edited\n")).unwrap();
        assert_eq!(entry.edited_on_disk(root.path()), vec![edited]);
    }
}
