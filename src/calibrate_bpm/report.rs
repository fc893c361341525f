//! A calibration's outputs: `calibration.json` (the fitted micro-parameters, the properties
//! reached against the targets with their relative errors M/M* − 1, the sensitivity matrix,
//! the lab runs and their times), `particles_law.toml` (the fitted `[particles.law]`, to paste
//! into the scene) and a text table; both files written atomically (`crate::atomic_file`).

use super::micro::{Micro, Parameter};
use super::target::Property;
use super::Calibration;
use crate::error::{Error, Result};
use serde_json::{json, Value};
use std::path::Path;

/// `v` with `n` significant digits, without trailing zeros.
fn significant(v: f64, n: usize) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let decimals = (n as i32 - 1 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn micro_json(m: &Micro) -> Value {
    json!({
        "kn_mpa": m.kn, "ks_mpa": m.ks(), "ks_over_kn": m.ks_ratio,
        "nb_n_per_mm": m.nb, "sb_n_per_mm": m.sb(), "sb_over_nb": m.sb_ratio,
        "knp_mpa": m.knp(), "kn_over_knp": m.knp_ratio, "friction": m.friction,
    })
}

impl Calibration {
    /// Relative error M/M* − 1 of each targeted property at the fit.
    pub fn relative_error(&self, p: Property) -> Option<f64> {
        Some(self.reached[p.index()]? / self.targets.get(p)? - 1.0)
    }

    /// Whether every target is reached within the fit's tolerance (on ln M).
    pub fn reached_all(&self) -> bool {
        Property::ALL.iter().all(|&p| match self.relative_error(p) {
            Some(e) => (1.0 + e).ln().abs() <= self.settings.tolerance,
            None => true,
        }) && self.beam.as_ref().is_none_or(|b| b.converged)
    }

    pub fn to_json(&self) -> Value {
        let properties: Vec<Value> = Property::ALL
            .iter()
            .filter_map(|&p| {
                let reached = self.reached[p.index()]?;
                Some(json!({
                    "key": p.key(), "unit": p.unit(), "reached": reached,
                    "target": self.targets.get(p), "relative_error": self.relative_error(p),
                }))
            })
            .collect();
        let runs: Vec<Value> = self
            .runs
            .iter()
            .map(|r| {
                let measured: serde_json::Map<String, Value> = r
                    .measured
                    .iter()
                    .map(|(p, v)| (p.key().to_string(), json!(v)))
                    .collect();
                json!({"test": r.test, "micro": micro_json(&r.micro), "measured": measured,
                       "steps": r.steps, "seconds": r.seconds})
            })
            .collect();
        let sensitivity: Vec<Value> = self
            .sensitivity
            .iter()
            .map(|e| {
                json!({"property": e.property.key(), "parameter": e.parameter.key(),
                       "d_ln_property_d_ln_parameter": e.value, "how": e.how})
            })
            .collect();
        json!({
            "title": self.title,
            "sample": self.sample,
            "start": micro_json(&self.start),
            "fitted": micro_json(&self.fitted.micro),
            "fitted_parameters": self.fitted.fitted.iter().map(|p| p.key()).collect::<Vec<_>>(),
            "held": if self.beam.is_some() {
                "μ; the parameters not in fitted_parameters at the scene's (K_n/K_np fitted to the beam's peak: beam_peak)"
            } else {
                "K_n/K_np and μ; the parameters not in fitted_parameters at the scene's"
            },
            "properties": properties,
            "reached_all_targets": self.reached_all(),
            "beam_peak": self.beam,
            "genesis_stiffness_mpa": self.genesis_stiffness,
            "sensitivity": sensitivity,
            "sensitivity_note": "d ln(property)/d ln(parameter), the other parameters \
                (K_n, K_s/K_n, n_b, s_b/n_b) held, K_n/K_np and μ held throughout",
            "fit": {"settings": self.settings, "newton_iterations": self.fitted.iterations},
            "lab_runs": self.runs.len(),
            "lab_seconds": self.runs.iter().map(|r| r.seconds).sum::<f64>(),
            "runs": runs,
            "seconds": self.seconds,
        })
    }

    /// The fitted `[particles.law]` table.
    pub fn snippet(&self) -> String {
        let m = &self.fitted.micro;
        let fitted: Vec<&str> = self.fitted.fitted.iter().map(|p| p.key()).collect();
        let genesis = self.genesis_stiffness.map_or(String::new(), |k| {
            format!(
                "# In [particles.genesis], the packing this fit was made on (K_n enters \
                 genesis: another K_n\n# would be another realization of the cell; \
                 docs/BPM.md, \"The calibration by command\"):\n#   stiffness = \"{} GPa\"\n",
                significant(k / 1e3, 6)
            )
        });
        format!(
            "{genesis}[particles.law]          # fpz calibrate-bpm: {} fitted on the {} × {} mm \
             lab sample of this scene's packing\n\
             kn = \"{} GPa\"\nks = \"{} GPa\"\nnb = \"{} N/mm\"\nsb = \"{} N/mm\"\n\
             knp = \"{} GPa\"\nfriction = {}\n",
            fitted.join(", "),
            significant(self.sample.width_mm, 4),
            significant(self.sample.height_mm, 4),
            significant(m.kn / 1e3, 5),
            significant(m.ks() / 1e3, 5),
            significant(m.nb, 5),
            significant(m.sb(), 5),
            significant(m.knp() / 1e3, 5),
            m.friction
        )
    }

    /// The table of the fit (parameters, properties, sensitivity, cost).
    pub fn table(&self) -> String {
        let (s, f) = (&self.start, &self.fitted.micro);
        let mut t = String::from("| parameter | start | fitted |\n|---|---|---|\n");
        for p in Parameter::ALL {
            let mark = if self.fitted.fitted.contains(&p) {
                ""
            } else {
                " (held)"
            };
            t += &format!(
                "| {} | {} | {}{mark} |\n",
                p.key(),
                significant(s.get(p), 5),
                significant(f.get(p), 5)
            );
        }
        t += "\n| property | target | reached | error |\n|---|---|---|---|\n";
        for p in Property::ALL {
            if let Some(v) = self.reached[p.index()] {
                let target = self
                    .targets
                    .get(p)
                    .map_or("–".into(), |x| significant(x, 5));
                let err = self
                    .relative_error(p)
                    .map_or("–".into(), |e| format!("{:+.2} %", 100.0 * e));
                t += &format!(
                    "| {} {} | {target} | {} | {err} |\n",
                    p.key(),
                    p.unit(),
                    significant(v, 5)
                );
            }
        }
        t += "\n| d ln M / d ln q | kn | ks/kn | nb | sb/nb |\n|---|---|---|---|---|\n";
        for p in Property::ALL {
            let row: Vec<String> = Parameter::ALL
                .iter()
                .map(|&q| {
                    self.sensitivity
                        .iter()
                        .find(|e| e.property == p && e.parameter == q)
                        .map_or("–".into(), |e| format!("{:+.3}", e.value))
                })
                .collect();
            if row.iter().any(|c| c != "–") {
                t += &format!("| {} | {} |\n", p.key(), row.join(" | "));
            }
        }
        if let Some(b) = &self.beam {
            t += &format!(
                "\nbeam peak: target {} N, reached {} N at K_n/K_np = {} (the scene's {}; \
                 d ln P/d ln(K_n/K_np) = {}; {} beam runs, {:.0} s)\n",
                significant(b.target_n, 5),
                significant(b.peak_n, 5),
                significant(b.knp_ratio, 5),
                significant(s.knp_ratio, 5),
                b.d_ln_peak_d_ln_knp_ratio
                    .map_or("–".into(), |d| format!("{d:+.3}")),
                b.runs.len(),
                b.runs.iter().map(|r| r.seconds).sum::<f64>()
            );
            if let Some(note) = &b.note {
                t += &format!("beam peak not reached: {note}\n");
            }
        }
        t += &format!(
            "\n{} lab runs, {:.0} s of lab tests, {:.0} s in all\n",
            self.runs.len(),
            self.runs.iter().map(|r| r.seconds).sum::<f64>(),
            self.seconds
        );
        t
    }

    /// Write `calibration.json` and `particles_law.toml` into `out` (created if needed).
    pub fn write(&self, out: &Path) -> Result<()> {
        std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
        let json = serde_json::to_string_pretty(&self.to_json()).expect("json");
        crate::atomic_file::write_atomic(&out.join("calibration.json"), json.as_bytes())?;
        crate::atomic_file::write_atomic(&out.join("particles_law.toml"), self.snippet().as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::significant;

    #[test]
    fn significant_digits() {
        assert_eq!(significant(10.95, 5), "10.95");
        assert_eq!(significant(0.054751234, 4), "0.05475");
        assert_eq!(significant(43.0, 5), "43");
        assert_eq!(significant(6877.4, 5), "6877.4");
    }
}
