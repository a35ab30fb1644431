//! Everything the CLI prints to stdout goes through here: a closed pipe (`msqs ... | head`)
//! ends the process quietly with exit code 141 (128 + SIGPIPE, what a shell reports for a
//! Unix tool killed by SIGPIPE) instead of a panic; any other write error is a message and
//! exit code 1.

use std::io::{self, BufWriter, Write};

/// Ends the process after a failed write to stdout.
pub fn write_failed(error: &io::Error) -> ! {
    if error.kind() == io::ErrorKind::BrokenPipe {
        std::process::exit(141);
    }
    eprintln!("msqs: cannot write the output: {error}");
    std::process::exit(1);
}

/// Writes formatted text to stdout (the body of [`out!`] and [`outln!`]).
pub fn print_fmt(args: std::fmt::Arguments) {
    let mut stdout = io::stdout().lock();
    if let Err(e) = stdout.write_fmt(args) {
        write_failed(&e);
    }
}

/// Writes `value` as pretty JSON and a newline to stdout, streamed through a buffer.
pub fn json<T: serde::Serialize + ?Sized>(value: &T) {
    let mut w = BufWriter::new(io::stdout().lock());
    if let Err(e) = serde_json::to_writer_pretty(&mut w, value) {
        match e.io_error_kind() {
            Some(kind) => write_failed(&io::Error::from(kind)),
            None => {
                eprintln!("msqs: cannot write the output as JSON: {e}");
                std::process::exit(1);
            }
        }
    }
    if let Err(e) = w.write_all(b"\n").and_then(|()| w.flush()) {
        write_failed(&e);
    }
}

/// `print!` to stdout, ending the process quietly on a closed pipe.
macro_rules! out {
    ($($arg:tt)*) => { $crate::cli::output::print_fmt(format_args!($($arg)*)) };
}

/// `println!` to stdout, ending the process quietly on a closed pipe.
macro_rules! outln {
    () => { $crate::cli::output::print_fmt(format_args!("\n")) };
    ($($arg:tt)*) => {
        $crate::cli::output::print_fmt(format_args!("{}\n", format_args!($($arg)*)))
    };
}
