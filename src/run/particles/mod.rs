//! A particle run: a particle scene (`scene::particles`) end to end — genesis (a packed cell,
//! the beam filled with its mirror copies, `bpm::genesis`, `bpm::specimen`), the three-point
//! bending test (`bpm::beam_test`) advanced in chunks of `output.record_every` integrator
//! steps, each chunk a recorded row, and the same outputs as an FE run: `curve.csv` and
//! `crack_state.csv` (the FE columns), `summary.json` (the FE `peak.*` and `final.*` keys,
//! `energy.*`), `fields.pvd` with the particle and bond `.vtu` of `steps/`, `report.html`;
//! and the particle run's own `quasi_static.csv` and `breakage.csv`.
//!
//! **Quasi-static or nothing.** Near the peak — once a bond has broken, every row whose load
//! is at least [`summary::NEAR_PEAK`] of the peak so far — a row is written only
//! when the test's check passes (`bpm::beam_test::check_quasi_static`: the pin force against
//! the sum of the support reactions within `analysis.max_force_imbalance`, the kinetic over
//! the stored energy within `analysis.max_kinetic_ratio`). A row that fails it, or an unstable
//! step, stops the run as a numerical failure (`status` "failed: …", exit code 1); the last
//! good row, its checkpoint and its tables are kept. When the load has fallen from the peak
//! for good (the stop rule below), the peak row itself is checked too (a peak before any bond
//! breaks, as the seed's ductile bonds give, is then checked as well). The fast stage of a rate schedule
//! (`analysis.fast_rate`, before its switch) is not checked: it is not claimed quasi-static,
//! so a peak reached in it is no result — a run whose load falls from a peak there is a
//! numerical failure; `schedule.csv` lists the stages and their steps.
//!
//! **Stop rules** (checked after every row): the load below `stop_load_fraction` of the peak
//! after the peak (a row after the peak row, with bonds broken), `max_cmod`, `max_steps`
//! integrator steps. `resume` continues from `checkpoint.bin` with the scene's (possibly
//! raised) stop rules and gives the rows of the uninterrupted run.
//!
//! Files: `plan.rs` (scene → typed BPM inputs, predictions), `rows.rs` (a row and its table
//! rows), `recorder.rs`, `checkpoint.rs`, `summary.rs`.

mod checkpoint;
mod plan;
mod recorder;
mod rows;
mod summary;

pub use plan::{describe_schedule, plan, rate_schedule, Estimate, Plan};

use self::checkpoint::Recorded;
use self::recorder::{Recorder, Recording, Snapshot};
use self::rows::Sample;
use self::summary::{
    FailedState, GenesisSummary, ParticleEnergy, ParticleLawSummary, ParticleSolver,
    ParticleSummary, QuasiStaticSummary, NEAR_PEAK,
};
use super::summary::{FinalSummary, PeakSummary};
use super::RunOutcome;
use crate::bpm::beam_test::{
    check_quasi_static, BeamState, BeamTest, BpmControl, Breakage, LoadingSpec, QuasiStaticLimits,
};
use crate::bpm::condensed_beam::CondensationReport;
use crate::bpm::crack_state::{crack_state, BrokenBond, Notch};
use crate::bpm::genesis::pack_cell;
use crate::bpm::schedule::Stage;
use crate::bpm::specimen::{fill_beam, Specimen};
use crate::bpm::static_step::StaticSolver;
use crate::bpm::supports::BodyContact;
use crate::error::{Error, Result};
use crate::output::particles_vtu::{self, BpmFields};
use crate::post::crack_state::CrackState;
use crate::scene::particles::{ParticleControl, ParticleScene};
use std::path::Path;
use std::time::Instant;

/// Run a particle scene, writing into `out` (created if needed). Bad input fails before
/// anything is written.
pub fn run(scene: &ParticleScene, out: &Path, threads: usize) -> Result<RunOutcome> {
    let t0 = Instant::now();
    let plan = plan(scene)?;
    let pool = thread_pool(threads)?;
    let built = pool.install(|| Built::new(scene, &plan, threads))?;
    let existed = out.exists();
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let result = pool.install(|| execute(scene, &plan, built, out, threads, t0, None));
    if result.is_err() && !existed {
        // An error before anything was written leaves no empty directory behind.
        let _ = std::fs::remove_dir(out);
    }
    result
}

/// The beam test kept in a particle run's `OUT/checkpoint.bin` (whatever its scene), for
/// tools that measure a state without running on (`examples/bpm_far_field.rs`).
pub fn checkpointed_test(out: &Path) -> Result<BeamTest> {
    let p = checkpoint::path(out);
    let bytes = std::fs::read(&p).map_err(|e| Error::io(&p, e))?;
    let bad = |e: Error| Error::input(format!("{}: {e}", p.display()));
    let ck = checkpoint::decode(&bytes).map_err(bad)?;
    BeamTest::read_checkpoint(&mut ck.test.as_slice()).map_err(bad)
}

/// Continue a stopped particle run in `out` from its `checkpoint.bin`; the scene must be the
/// stopped run's (only its stop rules may change). Nothing is written when the checkpoint is
/// missing or belongs to another scene.
pub fn resume(scene: &ParticleScene, out: &Path, threads: usize) -> Result<RunOutcome> {
    let t0 = Instant::now();
    let plan = plan(scene)?;
    let mut ck = checkpoint::read(out, &fingerprint(scene))?;
    let bad = |e: Error| Error::input(format!("{}: {e}", checkpoint::path(out).display()));
    let saved = std::mem::take(&mut ck.test);
    let mut bytes = saved.as_slice();
    let mut test = BeamTest::read_checkpoint(&mut bytes).map_err(bad)?;
    let mut solver = static_solver(scene, threads)?;
    if let Some(s) = &mut solver {
        s.read_state(&mut bytes).map_err(bad)?;
    }
    drop(saved);
    let pool = thread_pool(threads)?;
    // The far field's condensation is a choice of the static step's, as its linear solver
    // is: a checkpoint of the whole beam at rest (before its first increment) goes on
    // condensed, as a fresh run would from the same beam.
    let mut far_field = None;
    match (scene.far_field()?, test.is_condensed()) {
        (Some(_), false) if test.state().step == 0 => {
            (test, far_field) = pool.install(|| condensed_if_asked(scene, test, threads))?;
        }
        (Some(_), false) => {
            return Err(bad(Error::input(
                "the checkpoint is of the whole beam past its first increment, and \
                 analysis.far_field_band condenses a beam at rest: resume without it, or \
                 start again",
            )))
        }
        (None, true) => {
            return Err(bad(Error::input(
                "the checkpoint is of a beam with its far field condensed \
                 (analysis.far_field_band), which the scene does not ask for",
            )))
        }
        _ => {}
    }
    let vertical = solver
        .as_ref()
        .is_some_and(|s| s.settings.body_contact == BodyContact::Vertical);
    if test.has_vertical_contact() != vertical && test.state().step > 0 {
        return Err(bad(Error::input(if vertical {
            "the checkpoint's bodies are exact cylinders past the first increment, and \
             analysis.body_contact = \"vertical\" freezes their contact when the loading \
             starts: resume without it, or start again"
        } else {
            "the checkpoint's bodies have a vertical contact (analysis.body_contact = \
             \"vertical\"), which the scene does not ask for"
        })));
    }
    let built = Built {
        test,
        solver,
        genesis: ck.genesis,
        genesis_s: 0.0,
        far_field,
    };
    pool.install(|| execute(scene, &plan, built, out, threads, t0, Some(ck.recorded)))
}

/// The scene's values a resumed run must share with the stopped one: all but the stop rules,
/// the static step's linear-solver backend and equilibrium tolerance (ways of computing the
/// same equilibria: a run that outgrew the direct backend's memory may go on with the
/// multigrid one, one whose Newton stalled at its rounding floor with a looser tolerance),
/// its far field's condensation and its bodies' contact (both checked against the checkpoint
/// by `resume`: a beam at rest may take them up).
fn fingerprint(scene: &ParticleScene) -> String {
    let mut a = scene.analysis.clone();
    a.stop_load_fraction = 0.0;
    a.max_cmod = None;
    a.max_steps = 0;
    a.linear_solver = None;
    a.equilibrium_tolerance = crate::scene::particles::DEFAULT_EQUILIBRIUM_TOLERANCE;
    a.body_contact = None;
    a.far_field_band = None;
    a.far_field_island = None;
    a.far_field_pieces = None;
    format!(
        "{:?}|{:?}|{:?}|{}",
        scene.particles, scene.thickness.0, a, scene.output.record_every
    )
    .replace(", linear_solver: None", "")
    .replace(", body_contact: None", "")
    .replace(
        ", far_field_band: None, far_field_island: None, far_field_pieces: None",
        "",
    )
    // The genesis stiffness key came later: a run without it resumes checkpoints made before.
    .replace(", stiffness: None", "")
}

/// A pool of `threads` threads (0: all cores): the integrator's parallel loops run in it.
fn thread_pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Numerical(format!("bpm: cannot start {threads} threads: {e}")))
}

/// The static solver of a scene with solver = "static".
fn static_solver(scene: &ParticleScene, threads: usize) -> Result<Option<StaticSolver>> {
    scene
        .static_settings()?
        .map(|s| StaticSolver::new(s, threads))
        .transpose()
}

/// The specimen made by genesis and the bending test built on it.
struct Built {
    test: BeamTest,
    /// The static solver (solver = "static").
    solver: Option<StaticSolver>,
    genesis: GenesisSummary,
    /// Seconds of genesis (0 for a resumed run: its test comes from the checkpoint).
    genesis_s: f64,
    /// The far field's condensation, when this process made it.
    far_field: Option<CondensationReport>,
}

impl Built {
    fn new(scene: &ParticleScene, plan: &Plan, threads: usize) -> Result<Built> {
        let solver = static_solver(scene, threads)?;
        let t = Instant::now();
        let cell = pack_cell(&plan.cell, &plan.genesis_law)?;
        let specimen = fill_beam(&cell, &plan.beam)?;
        let across = ligament_bonds(&specimen, plan.geometry.notch_length);
        let genesis =
            GenesisSummary::of(plan, &specimen.report, (cell.pressure, cell.steps), across);
        let test = BeamTest::new(specimen, plan.law.clone(), loading_spec(scene, plan))?;
        let genesis_s = t.elapsed().as_secs_f64();
        let (test, far_field) = condensed_if_asked(scene, test, threads)?;
        Ok(Built {
            test,
            solver,
            genesis,
            genesis_s,
            far_field,
        })
    }
}

/// The beam with its far field condensed when the scene asks for it
/// (`analysis.far_field_band`), and the condensation's report.
fn condensed_if_asked(
    scene: &ParticleScene,
    test: BeamTest,
    threads: usize,
) -> Result<(BeamTest, Option<CondensationReport>)> {
    match scene.far_field()? {
        Some(settings) => {
            let condensed = test.condense_far_field(settings, threads)?;
            Ok((condensed.test, Some(condensed.report)))
        }
        None => Ok((test, None)),
    }
}

/// The bonds across the ligament: their disks on either side of x = 0, the middle of their
/// centres above the notch (y > a).
fn ligament_bonds(specimen: &Specimen, notch_length: f64) -> usize {
    let x = &specimen.particles.x;
    let c = &specimen.contacts;
    c.pairs
        .iter()
        .zip(&c.history)
        .filter(|(&[i, j], h)| {
            let (a, b) = (x[i as usize], x[j as usize]);
            h.bonded && (a[0] < 0.0) != (b[0] < 0.0) && 0.5 * (a[1] + b[1]) > notch_length
        })
        .count()
}

/// `schedule.csv`: the integrator step at which each stage of the rate schedule began and its
/// rate (mm/s), rewritten whole at each switch.
fn write_schedule(out: &Path, test: &BeamTest) -> Result<()> {
    let spec = test.spec();
    let st = test.schedule_state();
    let mut text = String::from("stage,from_step,rate_mm_s\n");
    if let Some(f) = spec.schedule.fast {
        text += &format!("fast,0,{}\n", f.rate);
    }
    let first = if spec.schedule.fast.is_some() {
        st.switched[0]
    } else {
        Some(0)
    };
    if let Some(step) = first {
        text += &format!("nominal,{step},{}\n", spec.rate);
    }
    if let (Some(p), Some(step)) = (spec.schedule.post_peak, st.switched[1]) {
        text += &format!("post_peak,{step},{}\n", p.rate);
    }
    crate::atomic_file::write_replace(&out.join("schedule.csv"), text.as_bytes())
}

/// The bending test's loading from the scene.
fn loading_spec(scene: &ParticleScene, plan: &Plan) -> LoadingSpec {
    let a = &scene.analysis;
    let g = &plan.geometry;
    LoadingSpec {
        span: g.span,
        height: g.height,
        notch_width: g.notch_width,
        notch_depth: g.notch_length,
        pin_radius: g.pin_radius,
        support_radius: g.support_radius,
        body_stiffness: g.body_stiffness,
        control: match a.control {
            ParticleControl::Cmod => BpmControl::Cmod,
            ParticleControl::Pin => BpmControl::PinVelocity,
        },
        rate: a.rate.0,
        schedule: plan.schedule,
        time_step_factor: a.time_step_factor,
        damping: a.damping,
        mass_scale: a.mass_scale,
        skin: scene.skin(),
        servo_transits: a.servo_transits,
        relax_tolerance: a.relax_tolerance,
        relax_steps: a.relax_steps,
    }
}

/// The live bending test as the recorder sees it.
struct Live<'a> {
    test: &'a BeamTest,
    solver: Option<&'a StaticSolver>,
    porosity: f64,
}

impl Snapshot for Live<'_> {
    fn write_fields(&self, out: &Path, step: usize, broken: &[BrokenBond]) -> Result<()> {
        let t = self.test;
        let fields = BpmFields {
            particles: t.particles(),
            reference: t.reference_positions(),
            contacts: t.contacts(),
            forces: t.contact_forces(),
            law: t.law(),
            broken,
            porosity: self.porosity,
        };
        particles_vtu::write_step(out, step, &fields)
    }
    fn checkpoint(&self) -> Result<Vec<u8>> {
        let mut bytes = Vec::new();
        self.test.write_checkpoint(&mut bytes)?;
        if let Some(s) = self.solver {
            s.write_state(&mut bytes)?;
        }
        Ok(bytes)
    }
}

/// The crack state of the bonds (`bpm::crack_state`) in the FE record's terms.
fn bond_crack_state(test: &BeamTest, g: &Plan, broken: &[BrokenBond]) -> CrackState {
    let notch = Notch {
        tip: [0.0, g.geometry.notch_length],
        half_width: 0.5 * g.geometry.notch_width,
    };
    let c = crack_state(
        test.particles(),
        test.reference_positions(),
        test.contacts(),
        test.law(),
        broken,
        &notch,
    );
    CrackState {
        traction_free_length_mm: c.traction_free_length_mm,
        process_zone_length_mm: c.process_zone_length_mm,
        crack_tip_mm: c.crack_tip_mm,
        real_crack_tip_mm: c.real_crack_tip_mm,
        crack_tip_xy: c.crack_tip_xy,
        ctod_mm: c.ctod_mm,
    }
}

/// A row from the test's state.
fn sample(step: usize, previous: Option<&Sample>, s: &BeamState, crack: CrackState) -> Sample {
    let integrator_step = s.step as usize;
    Sample {
        step,
        integrator_step,
        steps_in_row: integrator_step - previous.map_or(0, |p| p.integrator_step),
        time: s.time,
        load: s.load,
        pin_displacement: s.pin_displacement,
        reactions: s.reactions,
        cmod: s.cmod,
        kinetic: s.kinetic,
        stored: s.stored,
        dissipated_softening: s.dissipated_softening,
        dissipated_friction: s.dissipated_friction,
        damping_work: s.damping_work,
        external_work: s.external_work,
        bonds_broken: s.bonds_broken,
        bonds_softening: s.bonds_softening,
        unbalanced_force_ratio: s.unbalanced_force_ratio,
        crack,
    }
}

/// Whether the load has fallen below `stop_load_fraction` of the peak after it, with bonds
/// broken.
fn fell_from_peak(scene: &ParticleScene, last: &Sample, peak: &Sample) -> bool {
    let broken = last.bonds_broken[0] + last.bonds_broken[1];
    last.step > peak.step
        && broken > 0
        && last.load.abs() < scene.analysis.stop_load_fraction * peak.load.abs()
}

/// Why the run stops after `last`, if it does.
fn stop_reason(scene: &ParticleScene, last: &Sample, peak: &Sample) -> Option<String> {
    let a = &scene.analysis;
    if fell_from_peak(scene, last, peak) {
        return Some(format!(
            "the load fell below {} of the peak after the peak",
            a.stop_load_fraction
        ));
    }
    if let Some(m) = a.max_cmod {
        if last.cmod >= m.0 {
            return Some(format!("reached max_cmod = {} mm", m.0));
        }
    }
    if last.integrator_step >= a.max_steps {
        return Some(format!("reached max_steps = {}", a.max_steps));
    }
    None
}

/// Whether the quasi-static check applies to `state` as it is recorded: near the peak — once
/// a bond has broken (bonds soften early under the bodies, where the contact is a point),
/// at a load of at least [`NEAR_PEAK`] of the peak so far.
fn near_peak(state: &BeamState, peak: &Sample) -> bool {
    let broken = state.bonds_broken.iter().sum::<usize>() > 0;
    broken && state.load > 0.0 && state.load >= NEAR_PEAK * peak.load
}

/// The quasi-static check of the peak row, once the load has fallen from it for good (the
/// peak may come before any bond breaks, as the seed's ductile bonds give).
fn peak_check(peak: &Sample, limits: &QuasiStaticLimits) -> Result<()> {
    let state = BeamState {
        step: peak.integrator_step as u64,
        load: peak.load,
        reactions: peak.reactions,
        kinetic: peak.kinetic,
        stored: peak.stored,
        ..BeamState::default()
    };
    check_quasi_static(&state, limits)
}

/// Whether the peak row was reached in the fast stage of the rate schedule (before its
/// switch, or at the step of it).
fn peak_in_fast_stage(test: &BeamTest, peak: &Sample) -> bool {
    test.spec().schedule.fast.is_some()
        && (test.schedule_state().switched[0]).is_none_or(|s| peak.integrator_step as u64 <= s)
}

/// The failure of a run whose load has fallen from a peak of the fast stage: that peak is
/// not quasi-static, and not a result.
fn fast_stage_peak(test: &BeamTest, last: &Sample, peak: &Sample) -> String {
    let rate = test.spec().schedule.fast.map_or(f64::NAN, |f| f.rate);
    format!(
        "the load peaked at {:.1} N (step {}) in the fast stage of the rate schedule \
         ({rate} mm/s, before its switch) and is {:.1} N at the end: that peak is not \
         quasi-static; lower analysis.fast_rate or the switch threshold",
        peak.load, peak.integrator_step, last.load
    )
}

/// How the loading ended: `Ok(why it stopped)` or `Err(why it failed)` (a numerical failure).
type Status = std::result::Result<String, String>;

/// The loading loop, the summary and the report.
fn execute(
    scene: &ParticleScene,
    plan: &Plan,
    built: Built,
    out: &Path,
    threads: usize,
    t0: Instant,
    resumed: Option<Recorded>,
) -> Result<RunOutcome> {
    let Built {
        test,
        solver,
        genesis,
        genesis_s,
        far_field,
    } = built;
    let far_field = far_field_report(out, far_field)?;
    let recorder = Recorder::new(
        out,
        scene.analysis.control,
        scene.output.vtk_every,
        fingerprint(scene),
        genesis.clone(),
        resumed,
    );
    let mut loading = Loading {
        scene,
        plan,
        out,
        test,
        solver,
        recorder,
        porosity: genesis.porosity,
    };
    let t_loading = Instant::now();
    let (last, peak) = loading.first_rows()?;
    let first_step = last.integrator_step;
    let (status, last) = loading.run_to_stop(last, peak)?;
    let loading_s = t_loading.elapsed().as_secs_f64();
    let Loading {
        test,
        solver,
        recorder,
        porosity,
        ..
    } = loading;
    let live = Live {
        test: &test,
        solver: solver.as_ref(),
        porosity,
    };
    let recording = recorder.finish(&live, status.is_ok())?;
    let failed_at = status.is_err().then(|| FailedState::of(test.state()));
    let steps = last.integrator_step;
    let solver = ParticleSolver {
        genesis_s,
        integrator_steps: steps,
        loading_s,
        particle_steps_per_s: (steps - first_step) as f64 * genesis.particles as f64
            / loading_s.max(1e-9),
        rows: last.step + 1,
        threads,
        time_step_s: test.time_step(),
        wall_s: t0.elapsed().as_secs_f64(),
        method: scene.analysis.solver,
        static_steps: solver.as_ref().map(|s| s.stats),
        linear_solver: solver.as_ref().and_then(|s| s.linear_backend()),
        far_field,
    };
    let summary = particle_summary(scene, plan, genesis, &recording, &status, solver);
    let warnings: Vec<String> = (test.band_edge_softening())
        .filter(|&n| n > 0)
        .map(|n| {
            format!(
                "{n} bonds between the live band and the condensed far field's layer soften or \
                 broke: the damage reached the band's edge, where the far field is taken as \
                 elastic (widen analysis.far_field_band)"
            )
        })
        .into_iter()
        .collect();
    let summary = ParticleSummary {
        failed_at,
        warnings: warnings.clone(),
        ..summary
    };
    let summary = super::summary::write(out, &summary)?;
    crate::output::report::write_run_report(out, &scene.title, &scene.source, &summary)?;
    Ok(RunOutcome {
        warnings,
        failed: status.err(),
        summary,
    })
}

/// The far field's condensation: this process's, written to `OUT/far_field.json`, or a
/// resumed run's, read from it.
fn far_field_report(
    out: &Path,
    made: Option<CondensationReport>,
) -> Result<Option<CondensationReport>> {
    let path = out.join("far_field.json");
    if let Some(report) = made {
        let text = serde_json::to_string_pretty(&report).expect("a report serializes");
        std::fs::write(&path, text).map_err(|e| Error::io(&path, e))?;
        return Ok(Some(report));
    }
    match std::fs::read_to_string(&path) {
        Ok(text) => serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| Error::input(format!("{}: {e}", path.display()))),
        Err(_) => Ok(None),
    }
}

/// The bending test under load, its static solver and the recorder of its rows.
struct Loading<'a> {
    scene: &'a ParticleScene,
    plan: &'a Plan,
    out: &'a Path,
    test: BeamTest,
    /// The static solver (solver = "static").
    solver: Option<StaticSolver>,
    recorder: Recorder<'a>,
    porosity: f64,
}

impl Loading<'_> {
    /// The last and the peak row so far: a resumed run's, else row 0 (the relaxed specimen on
    /// the rig, unloaded), recorded.
    fn first_rows(&mut self) -> Result<(Sample, Sample)> {
        if let (Some(l), Some(p)) = (self.recorder.last(), self.recorder.peak()) {
            return Ok((l.clone(), p.clone()));
        }
        let state = self.test.advance(0)?;
        let crack = bond_crack_state(&self.test, self.plan, self.recorder.broken());
        let row = sample(0, None, &state, crack);
        self.record(row.clone(), &[])?;
        Ok((row.clone(), row))
    }

    /// Rows after `last` (the peak so far `peak`) until a stop rule or a numerical failure:
    /// the status and the last row recorded. Schedule switches rewrite `schedule.csv`; rows
    /// near the peak past the fast stage must pass the quasi-static check.
    fn run_to_stop(&mut self, mut last: Sample, mut peak: Sample) -> Result<(Status, Sample)> {
        let limits = QuasiStaticLimits {
            force_imbalance: self.scene.analysis.max_force_imbalance,
            kinetic_ratio: self.scene.analysis.max_kinetic_ratio,
        };
        let mut stage = self.test.schedule_state().stage;
        let status = loop {
            if let Some(status) = self.stop(&last, &peak, &limits) {
                break status;
            }
            let state = match self.advance_row(&last) {
                Ok(state) => state,
                Err(Error::Numerical(why)) => break Err(why),
                Err(e) => return Err(e),
            };
            if self.test.schedule_state().stage != stage {
                stage = self.test.schedule_state().stage;
                write_schedule(self.out, &self.test)?;
            }
            // The fast stage of the schedule is not quasi-static and is not claimed to be: the
            // check applies from the switch to the nominal rate on.
            if stage != Stage::Fast && near_peak(&state, &peak) {
                if let Err(e) = check_quasi_static(&state, &limits) {
                    break Err(e.to_string());
                }
            }
            let row = self.record_row(&last, &state)?;
            if row.load.abs() > peak.load.abs() {
                peak = row.clone();
            }
            last = row;
        };
        Ok((status, last))
    }

    /// The status if the run stops after `last`: completed with the stop rule's reason, or
    /// failed when the load has fallen from a peak that is no result (reached in the fast
    /// stage, or not quasi-static).
    fn stop(&self, last: &Sample, peak: &Sample, limits: &QuasiStaticLimits) -> Option<Status> {
        let why = stop_reason(self.scene, last, peak)?;
        // The load has fallen from the peak for good: the peak row must be a result.
        if fell_from_peak(self.scene, last, peak) {
            if peak_in_fast_stage(&self.test, peak) {
                return Some(Err(fast_stage_peak(&self.test, last, peak)));
            }
            if let Err(e) = peak_check(peak, limits) {
                return Some(Err(format!("at the peak: {e}")));
            }
        }
        Some(Ok(why))
    }

    /// The state after the next row's steps: `record_every` integrator steps (at most up to
    /// `max_steps`), or one static increment.
    fn advance_row(&mut self, last: &Sample) -> Result<BeamState> {
        match &mut self.solver {
            Some(s) => self.test.advance_static(s),
            None => self.test.advance(
                (self.scene.output.record_every)
                    .min(self.scene.analysis.max_steps - last.integrator_step),
            ),
        }
    }

    /// The row after `last` at `state`, with the bonds broken in its steps and the crack state
    /// they give, recorded.
    fn record_row(&mut self, last: &Sample, state: &BeamState) -> Result<Sample> {
        let breakages = broken_bonds(&self.test.take_breakages());
        let mut broken = self.recorder.broken().to_vec();
        broken.extend(breakages.iter().map(|(_, b)| *b));
        let crack = bond_crack_state(&self.test, self.plan, &broken);
        let row = sample(last.step + 1, Some(last), state, crack);
        self.record(row.clone(), &breakages)?;
        Ok(row)
    }

    /// Record `row` and the breakages of its steps (`(step, bond)`).
    fn record(&mut self, row: Sample, breakages: &[(usize, BrokenBond)]) -> Result<()> {
        let live = Live {
            test: &self.test,
            solver: self.solver.as_ref(),
            porosity: self.porosity,
        };
        self.recorder.record(row, breakages, &live)
    }
}

/// The test's breakages as the recorder takes them: (step, bond).
fn broken_bonds(breakages: &[Breakage]) -> Vec<(usize, BrokenBond)> {
    breakages
        .iter()
        .map(|b| {
            let bond = BrokenBond {
                particles: [b.particles[0] as u32, b.particles[1] as u32],
                point: b.position,
                mode: b.mode,
            };
            (b.step as usize, bond)
        })
        .collect()
}

fn particle_summary(
    scene: &ParticleScene,
    plan: &Plan,
    genesis: GenesisSummary,
    recording: &Recording,
    status: &Status,
    solver: ParticleSolver,
) -> ParticleSummary {
    let control = scene.analysis.control;
    let rec = |s: &Sample| s.step_record(control);
    // ½ n_b δ_c per bond, per unit thickness → J for the thickness B.
    let law = &scene.particles.law;
    let per_bond = 0.5 * law.nb.0 * plan.estimate.critical_opening_mm;
    let ligament_j = 1e-3 * scene.thickness.0 * genesis.ligament_bonds as f64 * per_bond;
    ParticleSummary {
        analysis: "particles",
        control,
        energy: (recording.last.as_ref()).map(|s| ParticleEnergy::of(s, ligament_j)),
        failed_at: None, // the live state: `execute` has it
        last: (recording.last.as_ref()).map(|s| FinalSummary::of(&rec(s), 1.0)),
        genesis,
        law: ParticleLawSummary::of(scene, plan),
        peak: (recording.peak.as_ref())
            .map(|s| PeakSummary::of(&rec(s), &s.crack, 1.0, recording.interpolated)),
        quasi_static: (recording.peak.as_ref())
            .map(|p| QuasiStaticSummary::of(p, &recording.quasi_static_csv)),
        solver,
        status: match status {
            Ok(why) => format!("completed: {why}"),
            Err(why) => format!("failed: {why}"),
        },
        title: scene.title.clone(),
        warnings: Vec::new(),
    }
}
