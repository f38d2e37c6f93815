//! Progress bars for long jobs: on stderr, hidden when stderr is not a terminal or when the
//! caller asks for none.

use indicatif::{ProgressBar, ProgressStyle};

/// A bar of `len` steps with `what` before it and `unit` after the count; hidden when
/// `visible` is false.
pub fn bar(what: &str, unit: &str, len: u64, visible: bool) -> ProgressBar {
    let bar = if visible {
        ProgressBar::new(len)
    } else {
        ProgressBar::hidden()
    };
    if let Ok(style) = ProgressStyle::with_template(&format!(
        "{what} [{{wide_bar}}] {{pos}}/{{len}} {unit} {{elapsed_precise}} ETA {{eta_precise}}"
    )) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// A bar for the points of an amplitude–distance curve and the callback `(done, total)` that
/// advances it (the form the curve solvers of `nanopush-imaging` report in).
pub fn curve(visible: bool) -> (ProgressBar, impl FnMut(usize, usize)) {
    let bar = bar("amplitude-distance curve", "points", 0, visible);
    let handle = bar.clone();
    (bar, move |done: usize, total: usize| {
        handle.set_length(total as u64);
        handle.set_position(done as u64);
    })
}
