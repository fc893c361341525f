//! The three systems read from disk and checked before anything is computed or written: the
//! FE run (an FE run directory with a cohesive law), the BPM run (a particle run directory with
//! its bond law), the DIC source (a table or two) and, optionally, DIC's load–CMOD record.
//! Each run's states are picked on its own curve by load fraction of its own peak.

use std::path::Path;

use serde_json::Value;

use super::SystemsOptions;
use crate::error::{Error, Result};
use crate::output::report::csv_columns;
use crate::results::compare::CompareOptions;
use crate::results::measured::MeasuredField;
use crate::results::particle_run::{binned_run, BinnedRun};
use crate::results::run_dir::RunDir;
use crate::results::states::{choose, increment, ChosenState, Increment};

/// The FE run: its states A → B, the increment and its law's openings δ_0 = f_t/K_n, δ_c.
pub struct FeRun {
    pub run: RunDir,
    pub from: ChosenState,
    pub to: ChosenState,
    pub inc: Increment,
    pub delta_0: f64,
    pub delta_c: f64,
}

/// The BPM run binned onto the lines and its normal bond's openings: δ_0 the opening at the
/// bond strength (`law.strength_opening_mm`), δ_c the critical opening
/// (`law.critical_opening_mm`).
pub struct BpmRun {
    pub run: RunDir,
    pub binned: BinnedRun,
    pub delta_0: f64,
    pub delta_c: f64,
}

/// All inputs of `fpz systems`.
pub struct Inputs {
    pub fe: FeRun,
    pub bpm: BpmRun,
    pub dic: MeasuredField,
    /// DIC's (CMOD, load) record, if given.
    pub dic_curve: Option<Vec<[f64; 2]>>,
}

/// Opens and checks every input (the cheap checks — run kinds, files — first).
pub fn open(o: &SystemsOptions, co: &CompareOptions) -> Result<Inputs> {
    // Which option named the bad path, in front of the reader's message.
    let flag = |f: &'static str| move |e: Error| Error::input(format!("{f}: {e}"));
    let fe_run = RunDir::open(&o.fe).map_err(flag("--fe"))?;
    if fe_run.is_particle_run() {
        return Err(Error::input(format!(
            "--fe {}: a bonded particle model run (steps/particles_*.vtu); give it as --bpm",
            o.fe.display()
        )));
    }
    let bpm_run = RunDir::open(&o.bpm).map_err(flag("--bpm"))?;
    if !bpm_run.is_particle_run() {
        return Err(Error::input(format!(
            "--bpm {}: an FE run (steps/step_*.vtu or fields.vtu), not a bonded particle \
             model run (steps/particles_*.vtu only); give it as --fe",
            o.bpm.display()
        )));
    }
    let (fe_dc, fe_ft, fe_kn) = fe_run.law().ok_or_else(|| {
        Error::input(format!(
            "--fe {}: summary.json has no cohesive law (law.critical_opening_mm, \
             law.strength_MPa, law.penalty_MPa_per_mm)",
            o.fe.display()
        ))
    })?;
    let (bpm_d0, bpm_dc) = bond_openings(&bpm_run, &o.bpm)?;
    let dic_spec = match o.dic.split_once('=') {
        Some((l, _)) if !l.contains(['/', '\\', ',']) => o.dic.clone(),
        _ => format!("DIC={}", o.dic),
    };
    let dic = crate::results::measured::load(&dic_spec, &co.import).map_err(flag("--dic"))?;
    let dic_curve = o
        .dic_curve
        .as_deref()
        .map(read_dic_curve)
        .transpose()
        .map_err(flag("--dic-curve"))?;
    let from = choose(&fe_run, co.from.parse()?, &co.from)?;
    let to = choose(&fe_run, co.to.parse()?, &co.to)?;
    let inc = increment(&from, &to)?;
    let binned = binned_run("BPM".into(), &o.bpm, co)?;
    Ok(Inputs {
        fe: FeRun {
            run: fe_run,
            from,
            to,
            inc,
            delta_0: fe_ft / fe_kn,
            delta_c: fe_dc,
        },
        bpm: BpmRun {
            run: bpm_run,
            binned,
            delta_0: bpm_d0,
            delta_c: bpm_dc,
        },
        dic,
        dic_curve,
    })
}

/// The BPM normal bond's (δ_0, δ_c) from `summary.json` `law`.
fn bond_openings(run: &RunDir, dir: &Path) -> Result<(f64, f64)> {
    let get = |k: &str| {
        run.summary
            .get("law")
            .and_then(|l| l.get(k))
            .and_then(Value::as_f64)
            .filter(|v| v.is_finite() && *v > 0.0)
            .ok_or_else(|| {
                Error::input(format!(
                    "--bpm {}: summary.json has no bond law opening `law.{k}` (a positive \
                     length, mm)",
                    dir.display()
                ))
            })
    };
    Ok((get("strength_opening_mm")?, get("critical_opening_mm")?))
}

/// DIC's load–CMOD record: a CSV whose header names `load_N` and `cmod_mm`; rows with both
/// finite, as (CMOD, |load|).
fn read_dic_curve(path: &Path) -> Result<Vec<[f64; 2]>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let header: Vec<&str> = text
        .lines()
        .next()
        .unwrap_or("")
        .split(',')
        .map(str::trim)
        .collect();
    for c in ["load_N", "cmod_mm"] {
        if !header.contains(&c) {
            return Err(Error::parse(
                path,
                1,
                format!("the header names no column `{c}` (expected load_N and cmod_mm)"),
            ));
        }
    }
    let cols = csv_columns(&text, &["load_N", "cmod_mm"]);
    let rows: Vec<[f64; 2]> = cols[0]
        .iter()
        .zip(&cols[1])
        .filter(|(p, c)| p.is_finite() && c.is_finite())
        .map(|(p, c)| [*c, p.abs()])
        .collect();
    if rows.is_empty() {
        return Err(Error::parse(
            path,
            2,
            "no row with a finite load_N and cmod_mm",
        ));
    }
    Ok(rows)
}
