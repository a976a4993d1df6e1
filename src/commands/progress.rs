//! The one progress bar of the command line, on standard error (indicatif draws nothing when
//! that is not a terminal): `WHAT [=====>    ] done/total  what now (elapsed, eta)`.

use indicatif::{ProgressBar, ProgressStyle};

const TEMPLATE: &str = "{prefix} [{bar:30}] {pos}/{len} {msg} ({elapsed}, eta {eta})";

/// A bar of `total` steps of `what`; `set_message` tells what is being done now.
pub fn bar(total: u64, what: &str) -> ProgressBar {
    let pb = ProgressBar::new(total);
    if let Ok(style) = ProgressStyle::with_template(TEMPLATE) {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_prefix(what.to_string());
    pb
}

const SPINNER: &str = "{prefix} {spinner} {msg} ({elapsed})";

/// For work of unknown length (a recording until Ctrl-C): what is done so far in the message.
pub fn spinner(what: &str) -> ProgressBar {
    let pb = ProgressBar::new_spinner();
    if let Ok(style) = ProgressStyle::with_template(SPINNER) {
        pb.set_style(style);
    }
    pb.set_prefix(what.to_string());
    pb
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_templates_are_valid() {
        assert!(indicatif::ProgressStyle::with_template(super::TEMPLATE).is_ok());
        assert!(indicatif::ProgressStyle::with_template(super::SPINNER).is_ok());
    }
}
