//! Loading schedules of the beam test: a latched switch from a fast rate to the nominal
//! (slow) rate before the peak, and optionally a latched switch to a post-peak rate.
//!
//! The peak of a quasi-brittle beam is rate-sensitive only where the fracture process zone
//! forms; the elastic and early hardening branch is not (docs/BPM.md, "Loading schedules").
//! The fast stage loads at `fast.rate` until its trigger fires, then the nominal rate applies
//! for good (the switch is latched: a trigger that would fire and un-fire under noise does not
//! switch back). The triggers, each a function of the step's state:
//!
//! * [`SwitchTrigger::Tangent`] (f): the tangent k = ΔP/Δx over one window of `window` steps
//!   (x the CMOD under CMOD control, the pin travel under pin control; the windows begin when
//!   the servo takes over, or at the first step under pin control) below f k₀, k₀ the tangent
//!   of the first window (the elastic slope). The peak is where k = 0, so f sets how close to
//!   it the switch comes, and no estimate of the peak is needed.
//! * [`SwitchTrigger::Dissipation`] (f): the bonds' dissipation since the start of loading
//!   D_softening ≥ f W, W the external work, once the servo has taken over (the open-loop
//!   start's first contacts dissipate a large share of a small W: 9 % within 1 000 steps,
//!   measured), or from the first step under pin control.
//! * [`SwitchTrigger::Load`] (P*): the load P ≥ P* (N): needs the peak in advance.
//! * [`SwitchTrigger::DissipationShare`] (f): the bonds' share of the external work over the
//!   last window, ΔD_softening/ΔW ≥ f (windows as for the tangent). It is 0 while the beam is
//!   elastic and ½ at the peak of a beam that unloads linearly to the origin: with the stored
//!   energy U = ½ P²C (C the secant compliance) and W' = P δ' = P (P C)', at P' = 0
//!   U' = ½ P² C' = ½ W', so D' = W' − U' = ½ W' — for any size and material, which makes f
//!   a fraction of the way to the peak in terms of the energy flow.
//!
//! The post-peak stage begins once the nominal stage runs and the load has fallen below
//! `fraction` × the largest load so far.

use super::checkpoint::{Decoder, Encoder};
use crate::error::{Error, Result};
use std::io::{Read, Write};

/// What ends the fast stage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SwitchTrigger {
    /// The load–CMOD tangent over one window below this fraction of the first window's (0 < f < 1).
    Tangent(f64),
    /// The bonds' dissipation since the start of loading at least this fraction of the
    /// external work (0 < f < 1).
    Dissipation(f64),
    /// The load at least this (N).
    Load(f64),
    /// The bonds' share of the external work over one window, ΔD_softening/ΔW, at least this
    /// (0 < f < 1).
    DissipationShare(f64),
}

/// The fast stage before the switch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FastStage {
    /// mm/s of pin or of CMOD (≥ the nominal rate).
    pub rate: f64,
    pub trigger: SwitchTrigger,
}

/// The post-peak stage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PostPeakStage {
    /// mm/s of pin or of CMOD.
    pub rate: f64,
    /// It begins when the load falls below this fraction of the largest load (0 < f < 1).
    pub fraction: f64,
}

/// The schedule: the nominal rate alone when both stages are `None`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RateSchedule {
    pub fast: Option<FastStage>,
    pub post_peak: Option<PostPeakStage>,
}

/// The stage in force.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    Fast,
    Nominal,
    PostPeak,
}

/// What the schedule observes of a step.
#[derive(Clone, Copy, Debug)]
pub struct Observation {
    pub step: u64,
    /// P (N).
    pub load: f64,
    /// The controlled quantity: CMOD or pin travel (mm).
    pub controlled: f64,
    /// D_softening and W (any common unit).
    pub dissipated_softening: f64,
    pub external_work: f64,
    /// Whether the tangent windows may run (the servo has taken over, or pin control).
    pub measuring: bool,
}

/// The schedule's latched state (checkpointed).
#[derive(Clone, Debug, PartialEq)]
pub struct ScheduleState {
    pub stage: Stage,
    /// The steps at which the nominal and the post-peak stages began.
    pub switched: [Option<u64>; 2],
    /// The largest load so far (N).
    pub largest_load: f64,
    /// The current window's start: (step, x, P, D_softening, W).
    window_start: Option<(u64, f64, f64, f64, f64)>,
    /// k₀, the first window's tangent (N/mm).
    pub elastic_tangent: Option<f64>,
    /// The last complete window's tangent (N/mm; 0 before the first).
    pub last_tangent: f64,
    /// The last complete window's ΔD_softening/ΔW (0 before the first).
    pub last_share: f64,
}

impl RateSchedule {
    /// `factor` × `rate` until `trigger` fires, then `rate`; no post-peak stage (factor 1:
    /// the nominal rate alone).
    pub fn fast(rate: f64, factor: f64, trigger: SwitchTrigger) -> Self {
        RateSchedule {
            fast: (factor != 1.0).then_some(FastStage {
                rate: factor * rate,
                trigger,
            }),
            post_peak: None,
        }
    }

    /// Value checks against the nominal rate; errors name the parameter.
    pub fn check(&self, rate: f64) -> Result<()> {
        let bad = |msg: String| Err(Error::input(format!("bpm loading schedule: {msg}")));
        let fraction = |name: &str, f: f64| -> Result<()> {
            if f.is_finite() && f > 0.0 && f < 1.0 {
                Ok(())
            } else {
                Err(Error::input(format!(
                    "bpm loading schedule: {name} must be in (0, 1), got {f}"
                )))
            }
        };
        if let Some(fast) = self.fast {
            if !(fast.rate.is_finite() && fast.rate >= rate) {
                return bad(format!(
                    "fast_rate must be ≥ the rate ({rate} mm/s), got {}",
                    fast.rate
                ));
            }
            match fast.trigger {
                SwitchTrigger::Tangent(f) => fraction("switch_tangent", f)?,
                SwitchTrigger::DissipationShare(f) => fraction("switch_dissipation_share", f)?,
                SwitchTrigger::Dissipation(f) => fraction("switch_dissipation", f)?,
                SwitchTrigger::Load(p) => {
                    if !(p.is_finite() && p > 0.0) {
                        return bad(format!("switch_load must be > 0, got {p}"));
                    }
                }
            }
        }
        if let Some(post) = self.post_peak {
            if !(post.rate.is_finite() && post.rate > 0.0) {
                return bad(format!("post_peak_rate must be > 0, got {}", post.rate));
            }
            fraction("post_peak_fraction", post.fraction)?;
        }
        Ok(())
    }

    /// The largest rate of the schedule with nominal rate `rate` (for the servo's speed cap).
    pub fn largest_rate(&self, rate: f64) -> f64 {
        let fast = self.fast.map_or(rate, |f| f.rate);
        let post = self.post_peak.map_or(rate, |p| p.rate);
        rate.max(fast).max(post)
    }

    pub(crate) fn write(&self, e: &mut Encoder<'_, impl Write>) -> Result<()> {
        e.bool(self.fast.is_some())?;
        let (kind, value, rate) = match self.fast {
            None => (0, 0.0, 0.0),
            Some(f) => match f.trigger {
                SwitchTrigger::Tangent(v) => (0, v, f.rate),
                SwitchTrigger::Dissipation(v) => (1, v, f.rate),
                SwitchTrigger::Load(v) => (2, v, f.rate),
                SwitchTrigger::DissipationShare(v) => (3, v, f.rate),
            },
        };
        e.u64(kind)?;
        e.f64(value)?;
        e.f64(rate)?;
        e.bool(self.post_peak.is_some())?;
        let post = self.post_peak.unwrap_or(PostPeakStage {
            rate: 0.0,
            fraction: 0.0,
        });
        e.f64(post.rate)?;
        e.f64(post.fraction)
    }

    pub(crate) fn read(d: &mut Decoder<'_, impl Read>) -> Result<Self> {
        let has_fast = d.bool()?;
        let (kind, value, rate) = (d.u64()?, d.f64()?, d.f64()?);
        let trigger = match kind {
            0 => SwitchTrigger::Tangent(value),
            1 => SwitchTrigger::Dissipation(value),
            2 => SwitchTrigger::Load(value),
            3 => SwitchTrigger::DissipationShare(value),
            k => return Err(d.error(&format!("switch trigger {k}"))),
        };
        let has_post = d.bool()?;
        let (post_rate, fraction) = (d.f64()?, d.f64()?);
        Ok(RateSchedule {
            fast: has_fast.then_some(FastStage { rate, trigger }),
            post_peak: has_post.then_some(PostPeakStage {
                rate: post_rate,
                fraction,
            }),
        })
    }
}

impl ScheduleState {
    /// The state at the start of loading: the fast stage if there is one.
    pub fn new(schedule: &RateSchedule) -> Self {
        ScheduleState {
            stage: if schedule.fast.is_some() {
                Stage::Fast
            } else {
                Stage::Nominal
            },
            switched: [None; 2],
            largest_load: 0.0,
            window_start: None,
            elastic_tangent: None,
            last_tangent: 0.0,
            last_share: 0.0,
        }
    }

    /// The rate in force (mm/s) with nominal rate `rate`.
    pub fn rate(&self, schedule: &RateSchedule, rate: f64) -> f64 {
        match (self.stage, schedule.fast, schedule.post_peak) {
            (Stage::Fast, Some(f), _) => f.rate,
            (Stage::PostPeak, _, Some(p)) => p.rate,
            _ => rate,
        }
    }

    /// Take in one step's state; latch a switch when its trigger fires. `window` is the
    /// tangent window in steps (≥ 1).
    pub fn observe(&mut self, schedule: &RateSchedule, window: u64, o: &Observation) {
        self.largest_load = self.largest_load.max(o.load);
        match self.stage {
            Stage::Fast => {
                let Some(fast) = schedule.fast else {
                    return;
                };
                let fire = match fast.trigger {
                    SwitchTrigger::Load(p) => o.load >= p,
                    SwitchTrigger::Dissipation(f) => {
                        o.measuring
                            && o.external_work > 0.0
                            && o.dissipated_softening >= f * o.external_work
                    }
                    SwitchTrigger::Tangent(f) => {
                        self.close_window(window, o) && self.tangent_below(f)
                    }
                    SwitchTrigger::DissipationShare(f) => {
                        self.close_window(window, o) && self.last_share >= f
                    }
                };
                if fire {
                    self.stage = Stage::Nominal;
                    self.switched[0] = Some(o.step);
                }
            }
            Stage::Nominal => {
                if let Some(post) = schedule.post_peak {
                    if o.load < post.fraction * self.largest_load {
                        self.stage = Stage::PostPeak;
                        self.switched[1] = Some(o.step);
                    }
                }
            }
            Stage::PostPeak => {}
        }
    }

    /// Whether a window ends at this step; if so, its tangent k = ΔP/Δx and its share
    /// ΔD/ΔW are measured (the first window's k is k₀) and the next window starts.
    fn close_window(&mut self, window: u64, o: &Observation) -> bool {
        if !o.measuring {
            return false;
        }
        let here = (
            o.step,
            o.controlled,
            o.load,
            o.dissipated_softening,
            o.external_work,
        );
        let Some((step0, x0, p0, d0, w0)) = self.window_start else {
            self.window_start = Some(here);
            return false;
        };
        if o.step < step0 + window.max(1) {
            return false;
        }
        self.window_start = Some(here);
        let (dx, dw) = (o.controlled - x0, o.external_work - w0);
        self.last_share = if dw > 0.0 {
            (o.dissipated_softening - d0) / dw
        } else {
            0.0
        };
        if dx <= 0.0 {
            return false;
        }
        self.last_tangent = (o.load - p0) / dx;
        if self.elastic_tangent.is_none() {
            self.elastic_tangent = Some(self.last_tangent);
        }
        true
    }

    /// Whether the last window's tangent is below f k₀.
    fn tangent_below(&self, f: f64) -> bool {
        match self.elastic_tangent {
            Some(k0) => self.last_tangent < f * k0,
            None => false,
        }
    }

    pub(crate) fn write(&self, e: &mut Encoder<'_, impl Write>) -> Result<()> {
        e.u64(match self.stage {
            Stage::Fast => 0,
            Stage::Nominal => 1,
            Stage::PostPeak => 2,
        })?;
        for s in self.switched {
            e.bool(s.is_some())?;
            e.u64(s.unwrap_or(0))?;
        }
        e.f64(self.largest_load)?;
        e.bool(self.window_start.is_some())?;
        let (step, x, p, dis, work) = self.window_start.unwrap_or((0, 0.0, 0.0, 0.0, 0.0));
        e.u64(step)?;
        for v in [x, p, dis, work] {
            e.f64(v)?;
        }
        e.bool(self.elastic_tangent.is_some())?;
        e.f64(self.elastic_tangent.unwrap_or(0.0))?;
        e.f64(self.last_tangent)?;
        e.f64(self.last_share)
    }

    pub(crate) fn read(d: &mut Decoder<'_, impl Read>) -> Result<Self> {
        let stage = match d.u64()? {
            0 => Stage::Fast,
            1 => Stage::Nominal,
            2 => Stage::PostPeak,
            s => return Err(d.error(&format!("schedule stage {s}"))),
        };
        let mut switched = [None; 2];
        for s in &mut switched {
            let has = d.bool()?;
            let step = d.u64()?;
            *s = has.then_some(step);
        }
        let largest_load = d.f64()?;
        let has_window = d.bool()?;
        let window = (d.u64()?, d.f64()?, d.f64()?, d.f64()?, d.f64()?);
        let has_tangent = d.bool()?;
        let tangent = d.f64()?;
        Ok(ScheduleState {
            stage,
            switched,
            largest_load,
            window_start: has_window.then_some(window),
            elastic_tangent: has_tangent.then_some(tangent),
            last_tangent: d.f64()?,
            last_share: d.f64()?,
        })
    }
}
