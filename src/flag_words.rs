//! Library errors in the command line's words.

use archtap::error::Error;
use std::collections::BTreeSet;

/// A library error in the command line's words. The library names a parameter by its key
/// (`window_margin`, and `'width'` quoted within a valid range), the name campaign files
/// use; here a key that is a flag of some subcommand becomes that flag (`--window-margin`,
/// `--width`), and any other stays quoted. Only a parameter error is rewritten, never the
/// value given; other errors read as they are.
pub fn in_flag_words(e: &Error) -> String {
    match e {
        Error::Param {
            param,
            value,
            valid,
        } => {
            let flags = long_flags();
            let param = if param.starts_with("--") {
                param.to_string()
            } else {
                flag_or_quoted(param, &flags)
            };
            format!(
                "invalid {param} = {value}: must be {}",
                quoted_keys_as_flags(valid, &flags)
            )
        }
        other => other.to_string(),
    }
}

/// Every long flag of every subcommand, without its dashes.
fn long_flags() -> BTreeSet<String> {
    fn walk(c: &clap::Command, out: &mut BTreeSet<String>) {
        out.extend(
            c.get_arguments()
                .filter_map(|a| a.get_long().map(String::from)),
        );
        c.get_subcommands().for_each(|s| walk(s, out));
    }
    let mut out = BTreeSet::new();
    walk(
        &<crate::cli::Cli as clap::CommandFactory>::command(),
        &mut out,
    );
    out
}

/// `--key-as-kebab` when the command line has that flag, else `'key'`.
fn flag_or_quoted(key: &str, flags: &BTreeSet<String>) -> String {
    let kebab = key.replace('_', "-");
    if flags.contains(&kebab) {
        format!("--{kebab}")
    } else {
        format!("'{key}'")
    }
}

/// `text` with every quoted key (`'x_noise_width'`) that names a flag written as the flag.
fn quoted_keys_as_flags(text: &str, flags: &BTreeSet<String>) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find('\'') {
        out.push_str(&rest[..at]);
        let after = &rest[at + 1..];
        let end = after
            .find(|c: char| !(c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_'))
            .unwrap_or(after.len());
        let key = &after[..end];
        if !key.is_empty()
            && after[end..].starts_with('\'')
            && flags.contains(&key.replace('_', "-"))
        {
            out.push_str(&format!("--{}", key.replace('_', "-")));
            rest = &after[end + 1..];
        } else {
            out.push('\'');
            rest = after;
        }
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_parameter_error_names_flags_and_keeps_other_names_quoted() {
        let e = Error::param(
            "window_margin",
            9.0,
            "a number in [0, 5], less than 'width' / 2 (not 'sides', not 'wid')",
        );
        let m = in_flag_words(&e);
        assert!(m.starts_with("invalid --window-margin = 9"), "{m}");
        assert!(
            m.ends_with("less than --width / 2 (not 'sides', not 'wid')"),
            "{m}"
        );
        // A key with no flag stays quoted; a name already a flag is kept.
        let m = in_flag_words(&Error::param("shape_vertices", "x", "y"));
        assert!(m.starts_with("invalid 'shape_vertices' = x"), "{m}");
        let m = in_flag_words(&Error::param("--from", "x", "'x_noise_width' and 'from'"));
        assert!(m.ends_with("--x-noise-width and --from"), "{m}");
        // Other errors read as they are.
        let e = Error::NoSettle { grain: 3, moves: 5 };
        assert_eq!(in_flag_words(&e), e.to_string());
    }
}
