//! Command-line errors as one line, like the scene's: clap's message, with
//! its tip and its list of possible values folded in, and no usage block.
//! A hint of where to read more may follow on a line of its own.

use clap::error::{ContextKind, ContextValue, ErrorKind};

/// What a command-line error prints: `stochray: MESSAGE` and, where clap
/// knows which command was being read, a hint line naming its `--help`.
pub fn describe(error: &clap::Error) -> String {
    let mut text = format!("stochray: {}", message(error));
    if let Some(hint) = hint(error) {
        text.push_str("\nstochray: ");
        text.push_str(&hint);
    }
    text
}

/// clap's message on one line: its first line, the lines it indents under
/// that line (the missing arguments) joined to it, and its tip and possible
/// values in parentheses. Names and values the user typed are shown as
/// [`stochray::error::printable`] shows any text: bounded and escaped.
pub fn message(error: &clap::Error) -> String {
    if error.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
        return "no command given: one of render, resume, merge, diff, convert, denoise, texture"
            .into();
    }
    let rendered = error.render().to_string();
    let mut lines = rendered.lines().map(str::trim_end);
    let mut message = lines
        .next()
        .unwrap_or("")
        .trim_start_matches("error: ")
        .to_string();
    let mut notes = Vec::new();
    for line in lines {
        let trimmed = line.trim();
        if trimmed.is_empty() || trimmed.starts_with("Usage:") || trimmed.starts_with("For more") {
            continue;
        }
        if let Some(tip) = trimmed.strip_prefix("tip: ") {
            notes.push(tip.to_string());
        } else if let Some(values) = trimmed
            .strip_prefix("[possible values: ")
            .and_then(|v| v.strip_suffix(']'))
        {
            notes.push(format!("possible values: {values}"));
        } else if line.starts_with(' ') {
            // An argument of the list under "the following required
            // arguments were not provided:".
            message.push(' ');
            message.push_str(trimmed);
        } else {
            notes.push(trimmed.to_string());
        }
    }
    if !notes.is_empty() {
        message = format!("{} ({})", message.trim_end_matches(':'), notes.join("; "));
    }
    stochray::error::printable(&message).into_owned()
}

/// `try 'stochray COMMAND --help'` for the command being read, if clap
/// names it in its usage line.
fn hint(error: &clap::Error) -> Option<String> {
    if matches!(
        error.kind(),
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion
    ) {
        return None;
    }
    let command = match error.get(ContextKind::Usage) {
        Some(ContextValue::StyledStr(usage)) => usage
            .to_string()
            .trim_start_matches("Usage: ")
            .split_whitespace()
            .skip(1)
            .take_while(|w| !w.starts_with(['[', '<', '-']))
            .map(|w| format!(" {w}"))
            .collect::<String>(),
        _ => String::new(),
    };
    Some(format!("try 'stochray{command} --help'"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    fn error_of(words: &[&str]) -> clap::Error {
        let args = std::iter::once("stochray").chain(words.iter().copied());
        match crate::Cli::try_parse_from(args) {
            Ok(_) => panic!("{words:?} parsed"),
            Err(e) => e,
        }
    }

    /// Every kind of mistake clap finds is one line and a hint, naming what
    /// was wrong (clap's own text spans three to seven lines).
    #[test]
    fn command_line_errors_are_one_line_and_a_hint() {
        for (words, says, hint) in [
            (&["render"][..], "<SCENE>", "try 'stochray render --help'"),
            (
                &["render", "s.ray", "--bogus"],
                "'--bogus'",
                "render --help",
            ),
            (&["render", "s.ray", "-S", "abc"], "'abc'", "--help"),
            (
                &["render", "-o", "-x.png", "s.ray"],
                "'-x'",
                "render --help",
            ),
            (&["render", "s.ray", "-R", "10"], "--resolution", "--help"),
            (
                &["render", "s.ray", "--sampler", "x"],
                "stratified",
                // clap names the subcommand only on some errors; a value
                // error's hint falls back to the top-level help.
                "--help",
            ),
            (&["frob"], "'frob'", "try 'stochray --help'"),
            (&[], "render, resume", "try 'stochray --help'"),
            (
                &["diff", "a.png"],
                "<REFERENCE>",
                "try 'stochray diff --help'",
            ),
        ] {
            let text = describe(&error_of(words));
            let lines: Vec<&str> = text.lines().collect();
            assert_eq!(lines.len(), 2, "{words:?}: {text}");
            assert!(lines[0].starts_with("stochray: "), "{text}");
            assert!(lines[0].contains(says), "{words:?}: {text}");
            assert!(!lines[0].contains("Usage"), "{text}");
            assert!(lines[1].contains(hint), "{words:?}: {text}");
        }
    }
}
