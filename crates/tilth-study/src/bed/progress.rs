//! Progress of the bed maker: which trial it is at (a bed is made for minutes). Off unless a
//! command line turns it on ([`enable`]); then each stage prints one line on standard error.

use std::sync::atomic::{AtomicBool, Ordering};

static ON: AtomicBool = AtomicBool::new(false);

/// Print the bed maker's progress on standard error from now on (`on`), or stop.
pub fn enable(on: bool) {
    ON.store(on, Ordering::Relaxed);
}

/// Say `text()` when progress is on.
pub(crate) fn say(text: impl FnOnce() -> String) {
    if ON.load(Ordering::Relaxed) {
        eprintln!("bed: {}", text());
    }
}
