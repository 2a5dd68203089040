//! The reports of the command line, one per command: a function that computes it, its text
//! (`Display`), its JSON (`to_json`, feature `serde`) and its figures.

mod analyze;
mod branch;
mod designs;
mod df;
mod equilibria;
mod figure;
mod forced;
#[cfg(feature = "serde")]
mod json;
mod linearise;
mod lyap;
mod lyapunov;
mod plant;
mod portrait;
mod roa_states;
mod sector;
mod simulate;
mod simulate_system;

pub use analyze::{analyze, predict_with_orbits, AnalyzeReport, Cycle};
pub use branch::{branch, BranchReport, ExactFold, ExactGainPoint, GainOrbit, DEFAULT_GAINS};
pub use designs::{
    antiwindup, autotune, compensate, schedule, sliding, AntiwindupReport, AutotuneReport, CompensateReport,
    ScheduleReport, SlidingReport, SlidingStop, SCHEDULE_WARNING,
};
pub use df::{df, DfPoint, DfReport};
pub use equilibria::{equilibria, EquilibriaReport, DEFAULT_EQUILIBRIUM_BOXES};
pub use figure::Figure;
pub use forced::{forced, grid_option, ForcedReport, DEFAULT_FREQUENCIES, MAX_FREQUENCIES, MAX_GAINS};
pub use linearise::{linearise, LineariseReport};
pub use lure_orbit::forced::sweep::{
    simulate_sweep, SimulatedSweep, SweepJump, SweepPoint, DEFAULT_SWEEP_RATE, MAX_SWEEP_CYCLES,
};
pub use lure_orbit::forced::{ExactForced, ExactJump, ForcedOrbit, Subharmonic};
pub use lyap::{check_order, lyap, LyapReport, MAX_ORDER};
pub use lyapunov::{roa, vdot, vdot_states, RoaReport, VdotReport, VdotStatesReport, VDOT_N_BOXES};
pub use plant::{max_frequency, plant, PlantReport};
pub use portrait::{check_trajectories, portrait, PortraitReport, MAX_TRAJECTORIES};
pub use roa_states::{
    krasovskii_planar, krasovskii_states, roa_states, KrasovskiiReport, RoaStatesReport, KRASOVSKII_BOXES, ROA_N_BOXES,
};
pub use sector::{absolute_stability, SectorCriteriaReport};
pub use simulate::{simulate, SimulateReport, MAX_SAMPLES, MAX_SWITCHES};
pub use simulate_system::{initial_state, simulate_system, SimulateSystemReport, MAX_SYSTEM_STEPS, MAX_SYSTEM_VALUES};
