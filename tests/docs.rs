//! The README a newcomer reads: its commands are the ones CI runs, its first command leaves
//! a clone clean, and it holds no measurement log.

use std::path::Path;

fn readme() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap()
}

/// The commands of the README's "Two commands" block.
fn two_commands() -> Vec<String> {
    let text = readme();
    let block = text
        .split("## Two commands")
        .nth(1)
        .and_then(|s| s.split("```sh\n").nth(1))
        .and_then(|s| s.split("```").next())
        .expect("a Two commands section with a sh block");
    block
        .lines()
        .map(|l| l.split('#').next().unwrap().trim().to_string())
        .filter(|l| !l.is_empty())
        .collect()
}

#[test]
fn the_readme_test_command_is_the_one_ci_runs() {
    let cmds = two_commands();
    assert_eq!(cmds.len(), 2, "{cmds:?}");
    assert!(cmds[0].contains("figures --preset quick"), "{cmds:?}");
    let ci =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(".ci/run")).unwrap();
    assert!(
        ci.lines().any(|l| l.trim() == cmds[1]),
        "'{}' is not a line of .ci/run",
        cmds[1]
    );
}

#[test]
fn the_first_command_writes_only_below_ignored_directories() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let ignore = std::fs::read_to_string(root.join(".gitignore")).unwrap();
    assert!(
        ignore.lines().any(|l| l.trim() == "runs/"),
        "runs/ is ignored"
    );
    // figures --preset quick writes runs/quick/ and, unless --out is named, runs/quick/figures/:
    // both under runs/. (tests/tap_model.rs runs figures in a fresh directory and checks that
    // no figures/ appears.)
    let cmd = &two_commands()[0];
    assert!(!cmd.contains("--out"), "{cmd}");
}

#[test]
fn the_readme_keeps_no_measurement_log() {
    let text = readme();
    assert!(text.len() < 30_000, "README is {} bytes", text.len());
    // Commit hashes and instruction counts belong in docs/ (engine history), not here.
    for word in text.split(|c: char| !c.is_ascii_alphanumeric()) {
        let hexy = word.len() >= 7
            && word.chars().all(|c| c.is_ascii_hexdigit())
            && word.chars().any(|c| c.is_ascii_digit())
            && word.chars().any(|c| c.is_ascii_alphabetic());
        assert!(!hexy, "README names a commit-like '{word}'");
    }
    assert!(
        !text.contains("instructions per"),
        "instruction counts belong in docs/speed.md"
    );
}
