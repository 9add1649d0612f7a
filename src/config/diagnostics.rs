//! Turning a TOML error into `file:line:column: key.path: problem` plus the offending line with a
//! caret, from the byte span the toml crate attaches to every parse and deserialisation error.

use std::ops::Range;
use std::path::Path;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// 1-based line and column (in characters) of byte offset `pos` in `text`.
pub fn line_col(text: &str, pos: usize) -> (usize, usize) {
    let pos = pos.min(text.len());
    let before = &text[..floor_char_boundary(text, pos)];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

fn floor_char_boundary(text: &str, mut pos: usize) -> usize {
    while pos > 0 && !text.is_char_boundary(pos) {
        pos -= 1;
    }
    pos
}

/// The dotted key path (`maps.ao.samples`, `textures[1].role`) whose key or value contains byte
/// `pos`, the deepest one when tables nest.
pub fn key_path_at(text: &str, pos: usize) -> Option<String> {
    let table = DeTable::parse(text).ok()?;
    let mut path = String::new();
    walk_table(table.get_ref(), pos, &mut path);
    (!path.is_empty()).then_some(path)
}

fn contains(span: Range<usize>, pos: usize) -> bool {
    span.start <= pos && pos < span.end.max(span.start + 1)
}

fn walk_table(table: &DeTable<'_>, pos: usize, path: &mut String) -> bool {
    for (key, value) in table {
        let in_key = contains(key.span(), pos);
        let mark = path.len();
        if !path.is_empty() {
            path.push('.');
        }
        path.push_str(key.get_ref());
        if in_key || walk_value(value, pos, path) || contains(value.span(), pos) {
            return true;
        }
        path.truncate(mark);
    }
    false
}

fn walk_value(value: &Spanned<DeValue<'_>>, pos: usize, path: &mut String) -> bool {
    match value.get_ref() {
        DeValue::Table(t) => walk_table(t, pos, path),
        DeValue::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                let mark = path.len();
                path.push_str(&format!("[{i}]"));
                if walk_value(item, pos, path) || contains(item.span(), pos) {
                    return true;
                }
                path.truncate(mark);
            }
            false
        }
        _ => false,
    }
}

/// Formats a toml error about `file` (whose content is `text`) as
/// `file:line:col: key: message` followed by the source line and a caret.
pub fn describe(file: &Path, text: &str, err: &toml::de::Error) -> String {
    // toml quotes the offending value in its message, and a TOML string may hold a newline.
    let message = kiln_bake::error::escape_controls(err.message().trim());
    let Some(span) = err.span() else {
        return format!("{}: {message}", file.display());
    };
    let (line, col) = line_col(text, span.start);
    let key = key_path_at(text, span.start).map(|k| format!("`{k}`: ")).unwrap_or_default();
    let source_line = text.lines().nth(line - 1).unwrap_or("");
    let width = text[span.clone()].chars().take_while(|&c| c != '\n').count().max(1);
    format!(
        "{}:{line}:{col}: {key}{message}\n   | {source_line}\n   | {}{}",
        file.display(),
        " ".repeat(col - 1),
        "^".repeat(width)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_from_one_in_characters() {
        let text = "a = 1\nbé = 2\n";
        assert_eq!(line_col(text, 0), (1, 1));
        assert_eq!(line_col(text, 6), (2, 1));
        assert_eq!(line_col(text, text.find('=').unwrap()), (1, 3));
        let second_eq = text.rfind('=').unwrap();
        assert_eq!(line_col(text, second_eq), (2, 4));
    }

    #[test]
    fn key_path_finds_nested_and_array_keys() {
        let text = "schema = 1\n[maps.ao]\nsamples = 3\n[[textures]]\nfile = 'a'\n[[textures]]\nrole = 'x'\n";
        assert_eq!(key_path_at(text, text.find("samples").unwrap()).as_deref(), Some("maps.ao.samples"));
        assert_eq!(key_path_at(text, text.find("'x'").unwrap()).as_deref(), Some("textures[1].role"));
        assert_eq!(key_path_at(text, 0).as_deref(), Some("schema"));
    }
}
