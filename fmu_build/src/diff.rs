//! A small line diff for the `--check` message (longest common subsequence; files here are a few
//! hundred lines).

/// The differing lines of `old` and `new` as `-`/`+` lines with their line numbers, at most
/// `max_lines` of them; empty when the texts are equal.
pub fn line_diff(old: &str, new: &str, max_lines: usize) -> Vec<String> {
    let a: Vec<&str> = old.lines().collect();
    let b: Vec<&str> = new.lines().collect();
    // lcs[i][j]: length of the longest common subsequence of a[i..] and b[j..].
    let mut lcs = vec![vec![0usize; b.len() + 1]; a.len() + 1];
    for i in (0..a.len()).rev() {
        for j in (0..b.len()).rev() {
            lcs[i][j] = if a[i] == b[j] {
                lcs[i + 1][j + 1] + 1
            } else {
                lcs[i + 1][j].max(lcs[i][j + 1])
            };
        }
    }
    let mut out = Vec::new();
    let (mut i, mut j) = (0, 0);
    while (i < a.len() || j < b.len()) && out.len() < max_lines {
        if i < a.len() && j < b.len() && a[i] == b[j] {
            i += 1;
            j += 1;
        } else if i < a.len() && (j == b.len() || lcs[i + 1][j] >= lcs[i][j + 1]) {
            out.push(format!("-{:>5}: {}", i + 1, a[i]));
            i += 1;
        } else {
            out.push(format!("+{:>5}: {}", j + 1, b[j]));
            j += 1;
        }
    }
    if out.is_empty() && old != new {
        out.push("(the files differ in line endings or a final newline only)".to_owned());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::line_diff;

    #[test]
    fn equal_texts_have_no_diff() {
        assert!(line_diff("a\nb\n", "a\nb\n", 10).is_empty());
    }

    #[test]
    fn changed_inserted_and_removed_lines_are_listed() {
        let d = line_diff("a\nb\nc\n", "a\nB\nc\nd\n", 10);
        assert_eq!(d, vec!["-    2: b", "+    2: B", "+    4: d"]);
        assert_eq!(line_diff("x\n", "x", 10).len(), 1);
        assert_eq!(line_diff("", "1\n2\n3\n", 2).len(), 2);
    }
}
