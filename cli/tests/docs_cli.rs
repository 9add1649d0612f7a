//! The reference pages in `docs/` say what `--help` says: every flag `kiln <cmd> --help` lists
//! has a row in the options table of `docs/<cmd>.md`, and every row there is a flag of that
//! subcommand. The README's table of subcommands lists each subcommand once and links its page.

mod support;

use std::collections::BTreeSet;
use std::path::PathBuf;
use support::{kiln, subcommands, text};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The long flags of an options list in `--help` output (lines starting with `-x, --flag` or
/// `--flag`), without `--help` and `--version`.
fn help_flags(cmd: &str) -> BTreeSet<String> {
    let o = kiln().args([cmd, "--help"]).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter_map(|l| {
            let l = l.trim_start();
            let l = if l.starts_with('-') && !l.starts_with("--") { l.get(4..)? } else { l };
            let name = l.strip_prefix("--")?;
            Some(name.split(|c: char| !(c.is_ascii_alphanumeric() || c == '-')).next()?.to_string())
        })
        .filter(|f| f != "help" && f != "version")
        .collect()
}

/// The flags of the options table of a docs page: rows that start with `` | `--flag``
/// (or `` | `-o, --flag``).
fn doc_flags(page: &str) -> BTreeSet<String> {
    page.lines()
        .filter_map(|l| {
            let cell = l.strip_prefix("| `")?;
            let cell = cell.strip_prefix("-o, ").unwrap_or(cell);
            let name = cell.strip_prefix("--")?;
            Some(name.split(|c: char| !(c.is_ascii_alphanumeric() || c == '-')).next()?.to_string())
        })
        .collect()
}

#[test]
fn every_flag_in_help_is_documented_and_every_documented_flag_exists() {
    let mut problems = Vec::new();
    for cmd in subcommands() {
        let path = repo().join("docs").join(format!("{cmd}.md"));
        let Ok(page) = std::fs::read_to_string(&path) else {
            problems.push(format!("{}: missing (the reference of `kiln {cmd}`)", path.display()));
            continue;
        };
        let help = help_flags(&cmd);
        let docs = doc_flags(&page);
        assert!(!help.is_empty(), "kiln {cmd} --help lists no flags");
        for f in help.difference(&docs) {
            problems.push(format!("docs/{cmd}.md: `--{f}` (in `kiln {cmd} --help`) has no row"));
        }
        for f in docs.difference(&help) {
            problems.push(format!("docs/{cmd}.md: `--{f}` is not a flag of `kiln {cmd}`"));
        }
    }
    assert!(problems.is_empty(), "docs and --help disagree:\n{}", problems.join("\n"));
}

#[test]
fn the_readme_lists_every_subcommand_once_with_its_page() {
    let readme = std::fs::read_to_string(repo().join("README.md")).unwrap();
    for cmd in subcommands() {
        let rows: Vec<&str> = readme.lines().filter(|l| l.starts_with(&format!("| `kiln {cmd}`"))).collect();
        assert_eq!(rows.len(), 1, "README.md: one table row for `kiln {cmd}`, found {rows:?}");
        assert!(rows[0].contains(&format!("(docs/{cmd}.md)")), "README.md: `kiln {cmd}` links docs/{cmd}.md");
    }
}

/// `--help` usage lines name the required arguments and nothing optional beyond `[OPTIONS]`.
#[test]
fn usage_lines_show_required_arguments_only() {
    for cmd in subcommands() {
        let o = kiln().args([cmd.as_str(), "--help"]).output().unwrap();
        let out = String::from_utf8_lossy(&o.stdout);
        let usage = out.lines().find(|l| l.starts_with("Usage:")).unwrap_or_default();
        let rest = usage.trim_start_matches(&format!("Usage: kiln {cmd} [OPTIONS]"));
        assert_ne!(rest, usage, "kiln {cmd}: {usage}");
        assert!(!rest.contains('['), "kiln {cmd}: optional arguments in the usage line: {usage}");
    }
    let o = kiln().args(["atlas", "--help"]).output().unwrap();
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("Usage: kiln atlas [OPTIONS] <MESH> -o <OUT>"),
        "{}",
        text(&o)
    );
}
