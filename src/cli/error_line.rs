//! The one line of stderr an error of a subcommand becomes.

/// The error and its causes on one line, each cause once: a message that already quotes its
/// cause (as `FileError` does) is not followed by it again.
pub fn one_line(error: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in error.chain() {
        let text = cause.to_string();
        if line.contains(&text) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&text);
    }
    line.replace(['\n', '\r'], " ")
}
