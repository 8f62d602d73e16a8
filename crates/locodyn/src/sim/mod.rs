//! The simulation kernel: the assembled system, discrete controllers, the integration loop, the
//! steady-state initialisation and the energy ledger.

pub mod adhesion;
pub mod controller;
pub mod dependencies;
pub mod ledger;
pub mod run;
pub mod sparse;
pub mod steady;
pub mod system;

pub use ledger::EnergyLedger;
pub use run::{
    check, run, run_interruptible, Failure, RunResult, SetupError, SolverStats, StopReason,
    TimeSeries,
};
pub use system::{Inputs, LedgerTerm, SignalBuffers, System};
