//! Standard output that a closed reader does not crash: `adsm solve ... | head -3`
//! ends quietly.
//!
//! [`outln!`] and [`out!`] write through a locked handle of stdout. Where a write
//! fails because the reader has gone (`ErrorKind::BrokenPipe`), the rest of the
//! output is dropped without a word while the command finishes its work (the files of
//! `--out` are still written) and exits with its usual status. Any other write error
//! is reported once on stderr and makes the exit status 1 ([`status`]).

use std::fmt;
use std::io::{ErrorKind, Write};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

/// Whether stdout is closed (or failed): nothing more is written to it.
static CLOSED: AtomicBool = AtomicBool::new(false);
/// Whether a write failed for another reason than a closed reader.
static FAILED: AtomicBool = AtomicBool::new(false);

/// Write `args` to stdout (see the module's doc for what a failed write does).
pub(crate) fn write(args: fmt::Arguments) {
    if CLOSED.load(Ordering::Relaxed) {
        return;
    }
    let mut stdout = std::io::stdout().lock();
    if let Err(e) = stdout.write_fmt(args).and_then(|()| stdout.flush()) {
        CLOSED.store(true, Ordering::Relaxed);
        if e.kind() != ErrorKind::BrokenPipe {
            FAILED.store(true, Ordering::Relaxed);
            // stderr may be gone as well: no panic over it either
            let _ = writeln!(std::io::stderr(), "error: writing to stdout: {e}");
        }
    }
}

/// The exit status of a command that ended with `code`: 1 where stdout failed for
/// another reason than a closed reader, else `code`.
pub(crate) fn status(code: u8) -> ExitCode {
    if FAILED.load(Ordering::Relaxed) {
        ExitCode::from(1)
    } else {
        ExitCode::from(code)
    }
}

/// `print!` through [`write`].
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::out::write(format_args!($($arg)*))
    };
}

/// `println!` through [`write`].
macro_rules! outln {
    () => {
        $crate::out::write(format_args!("\n"))
    };
    ($($arg:tt)*) => {
        $crate::out::write(format_args!("{}\n", format_args!($($arg)*)))
    };
}

pub(crate) use {out, outln};
