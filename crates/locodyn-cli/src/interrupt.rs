//! Ctrl-C during a run or a sweep: the first asks the simulation to stop where it is and keep
//! what it has computed (the outputs up to then are written); the second ends the program at
//! once, as Ctrl-C does elsewhere.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

#[cfg(unix)]
extern "C" fn on_interrupt(_: libc::c_int) {
    REQUESTED.store(true, Ordering::SeqCst);
    // SAFETY: signal() is async-signal-safe; with the default action back, the next Ctrl-C
    // ends the program.
    unsafe {
        libc::signal(libc::SIGINT, libc::SIG_DFL);
    }
}

/// Takes over SIGINT for the rest of the program (a no-op where there are no signals).
pub fn install() {
    #[cfg(unix)]
    // SAFETY: the handler only stores to an atomic and restores the default action.
    unsafe {
        libc::signal(
            libc::SIGINT,
            on_interrupt as extern "C" fn(libc::c_int) as libc::sighandler_t,
        );
    }
}

/// Whether Ctrl-C was pressed.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}

/// What a run's progress callback answers: stop once Ctrl-C was pressed.
pub fn flow() -> ControlFlow<()> {
    if requested() {
        ControlFlow::Break(())
    } else {
        ControlFlow::Continue(())
    }
}

/// The exit code of a program ended by Ctrl-C (128 + SIGINT, as shells report it).
pub const EXIT_CODE: u8 = 130;
