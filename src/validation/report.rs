//! The validation report: `report.md` (a table a case, figures, notes) and `report.json` (the
//! same rows).

use super::{fmt_num, CaseReport, Row, Size};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

/// What the report says about the run as a whole.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ReportMeta {
    /// The commit of the code (`git describe`), or "unknown".
    pub commit: String,
    /// The machine: CPU model, cores used.
    pub machine: String,
    /// The size run.
    pub size: Size,
    /// Threads of the runs.
    pub threads: usize,
    /// Wall-clock seconds of the whole validation.
    pub wall_seconds: f64,
    /// The command that reproduces the report.
    pub command: String,
}

/// The CPU model (from `/proc/cpuinfo` where there is one) and the number of cores.
pub fn machine_description() -> String {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string());
    format!("{model}, {cores} cores, {}", std::env::consts::OS)
}

fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

fn row_cells(r: &Row) -> String {
    let result = match &r.result {
        Some(v) => v.to_string(),
        None => "—".into(),
    };
    let verdict = if r.pass { "pass" } else { "**FAIL**" };
    let note = if r.note.is_empty() {
        String::new()
    } else {
        format!(" ({})", r.note)
    };
    format!(
        "| {} | {} | {}{} | {} | {} |",
        cell(&r.quantity),
        r.reference,
        result,
        cell(&note),
        r.band,
        verdict
    )
}

/// Writes the report as Markdown. `figure_prefix` is put before each figure's path (the
/// figures' folder relative to where the page will live).
pub fn write_markdown(
    path: &Path,
    meta: &ReportMeta,
    cases: &[CaseReport],
    figure_prefix: &str,
) -> std::io::Result<()> {
    let mut s = String::new();
    let rows: usize = cases.iter().map(|c| c.rows.len()).sum();
    let failed: usize = cases.iter().map(|c| c.rows.iter().filter(|r| !r.pass).count()).sum();
    let _ = writeln!(s, "# Validation report\n");
    let _ = writeln!(
        s,
        "What the code gives now, case by case, against analytic solutions and experiments. \
         Each case lives in `validation/<case>/` (its case file, `reference.toml` with the reference \
         values, bands and citation, and its reference data); the report is written by\n\n```sh\n{}\n```\n",
        meta.command
    );
    let _ = writeln!(s, "| | |\n|---|---|");
    let _ = writeln!(s, "| commit | `{}` |", meta.commit);
    let _ = writeln!(s, "| machine | {} |", cell(&meta.machine));
    let _ = writeln!(s, "| size | {} |", meta.size.name());
    let _ = writeln!(s, "| threads | {} |", meta.threads);
    let _ = writeln!(s, "| wall time | {:.0} s |", meta.wall_seconds);
    let _ = writeln!(s, "| rows | {rows}: {} pass, {failed} fail |\n", rows - failed);
    let _ = writeln!(
        s,
        "## Summary\n\n| case | rows | failing | wall time (s) | particle-steps |\n|---|---|---|---|---|"
    );
    for c in cases {
        let f = c.rows.iter().filter(|r| !r.pass).count();
        let _ = writeln!(
            s,
            "| [{}](#{}) | {} | {} | {:.0} | {:.2e} |",
            c.name,
            c.name.replace('_', "-"),
            c.rows.len(),
            if f == 0 { "0".to_string() } else { format!("**{f}**") },
            c.wall_seconds,
            c.particle_steps
        );
    }
    for c in cases {
        let _ = writeln!(s, "\n## {}\n", c.name);
        let _ = writeln!(s, "**{}.** Checks {}.\n", c.title, c.checks);
        let _ = writeln!(s, "Reference: {}\n", c.citation);
        let sets: String = c.overrides.iter().map(|o| format!(" --set '{o}'")).collect();
        let _ = writeln!(
            s,
            "Reproduce: `plunge validate{} --only {}` (the {} size: the case files{}).\n",
            if c.size == Size::Quick { " --quick" } else { "" },
            c.name,
            c.size.name(),
            if sets.is_empty() {
                " as shipped".to_string()
            } else {
                format!(" with{sets}")
            }
        );
        let _ = writeln!(
            s,
            "| quantity | reference | result | band | verdict |\n|---|---|---|---|---|"
        );
        for r in &c.rows {
            let _ = writeln!(s, "{}", row_cells(r));
        }
        if !c.notes.is_empty() {
            let _ = writeln!(s);
            for n in &c.notes {
                let _ = writeln!(s, "- {n}");
            }
        }
        for f in &c.figures {
            let _ = writeln!(
                s,
                "\n![{}]({figure_prefix}{})\n\n*{}*",
                cell(&f.caption),
                f.path,
                f.caption
            );
        }
        let _ = writeln!(
            s,
            "\nWall time {:.0} s, {} particle-steps.",
            c.wall_seconds,
            fmt_num(c.particle_steps)
        );
    }
    crate::io::atomic::write_atomic(path, s.as_bytes())
}

#[derive(Serialize)]
struct JsonReport<'a> {
    #[serde(flatten)]
    meta: &'a ReportMeta,
    rows: Vec<&'a Row>,
    cases: &'a [CaseReport],
}

/// Writes the report as JSON: the run's description, every row (`case`, `quantity`,
/// `reference`, `result`, `band`, `pass`) and each case's notes and figures.
pub fn write_json(path: &Path, meta: &ReportMeta, cases: &[CaseReport]) -> std::io::Result<()> {
    let rows = cases.iter().flat_map(|c| c.rows.iter()).collect();
    crate::io::json::write_json(path, &JsonReport { meta, rows, cases })
}

#[derive(Deserialize)]
struct JsonReportIn {
    #[serde(flatten)]
    meta: ReportMeta,
    cases: Vec<CaseReport>,
}

/// Reads the `report.json` of several validation runs (each a folder) and joins them into one
/// report: the cases in library order (a case in several runs: the last run's), every figure
/// copied into `out/figures/`, the runs' commits, machines and commands listed. For a library
/// split across runs or machines.
pub fn merge_reports(dirs: &[std::path::PathBuf], out: &Path) -> Result<(ReportMeta, Vec<CaseReport>), String> {
    let mut metas = Vec::new();
    let mut cases: Vec<CaseReport> = Vec::new();
    std::fs::create_dir_all(out.join("figures")).map_err(|e| format!("{}: {e}", out.display()))?;
    for d in dirs {
        let path = d.join("report.json");
        let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let r: JsonReportIn = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        for c in r.cases {
            for f in &c.figures {
                let (from, to) = (d.join(&f.path), out.join(&f.path));
                if from != to {
                    std::fs::copy(&from, &to).map_err(|e| format!("{}: {e}", from.display()))?;
                }
            }
            cases.retain(|k| k.name != c.name);
            cases.push(c);
        }
        metas.push(r.meta);
    }
    let Some(first) = metas.first() else {
        return Err("no report to merge".into());
    };
    let order: Vec<&str> = super::library().iter().map(|e| e.name).collect();
    cases.sort_by_key(|c| order.iter().position(|n| *n == c.name).unwrap_or(usize::MAX));
    let join = |f: &dyn Fn(&ReportMeta) -> String| {
        let mut v: Vec<String> = metas.iter().map(f).collect();
        v.dedup();
        v.join("; ")
    };
    let meta = ReportMeta {
        commit: join(&|m| m.commit.clone()),
        machine: join(&|m| m.machine.clone()),
        size: first.size,
        threads: first.threads,
        wall_seconds: metas.iter().map(|m| m.wall_seconds).sum(),
        command: metas.iter().map(|m| m.command.clone()).collect::<Vec<_>>().join("\n"),
    };
    Ok((meta, cases))
}
