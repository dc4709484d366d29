//! The project's small file chores: reading genes (decimal bytes) and sensor CSVs, and writing a
//! file atomically.

use anyhow::{Context, Result, bail};
use std::io::Read;
use std::path::Path;

/// The most bytes a file read by [`read_input`] may hold, and what the file is (for the error).
/// Each bound keeps what the file becomes in memory within this machine.
#[derive(Clone, Copy, Debug)]
pub struct Limit {
    pub bytes: usize,
    pub what: &'static str,
}

impl Limit {
    /// A configuration or scene (TOML).
    pub const CONFIG: Limit = Limit {
        bytes: 1 << 20,
        what: "a configuration",
    };
    /// An automaton in the text form ([`robot_node::text::MAX_TEXT_LEN`]).
    pub const AUTOMATON: Limit = Limit {
        bytes: robot_node::text::MAX_TEXT_LEN,
        what: "an automaton",
    };
    /// A gene as decimal bytes: `MAX_GENE_LEN` bytes written `255, ` with room for comments.
    pub const GENE: Limit = Limit {
        bytes: 1 << 20,
        what: "a gene",
    };
    /// Rows of sensor values for `trace` (about 30 bytes a row: 2 million rows).
    pub const SENSORS: Limit = Limit {
        bytes: 64 << 20,
        what: "sensor rows",
    };
    /// A recorded trajectory (a paper run's is about 3 MB; parsed, a row takes some 30 bytes).
    pub const TRAJECTORY: Limit = Limit {
        bytes: 256 << 20,
        what: "a trajectory",
    };
}

/// Reads a whole file, or standard input for `-`, of at most `limit` bytes (more is an error
/// that names the file and the bound, before the rest is read).
pub fn read_input(path: &Path, limit: Limit) -> Result<String> {
    let origin = if path.as_os_str() == "-" {
        "standard input".to_string()
    } else {
        path.display().to_string()
    };
    let reader: Box<dyn Read> = if path.as_os_str() == "-" {
        Box::new(std::io::stdin())
    } else {
        Box::new(std::fs::File::open(path).with_context(|| format!("reading {origin}"))?)
    };
    let mut s = String::new();
    reader
        .take(limit.bytes as u64 + 1)
        .read_to_string(&mut s)
        .with_context(|| format!("reading {origin}"))?;
    if s.len() > limit.bytes {
        bail!(
            "{origin} holds more than {} bytes (allowed for {}: 0..={})",
            limit.bytes,
            limit.what,
            limit.bytes
        );
    }
    Ok(s)
}

/// Parses a gene: decimal bytes separated by spaces, commas or newlines; `#` starts a comment.
pub fn parse_gene(text: &str, origin: &str) -> Result<Vec<u8>> {
    let mut gene = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let content = line.split('#').next().unwrap_or("");
        for word in content.split(|c: char| c.is_whitespace() || c == ',') {
            if word.is_empty() {
                continue;
            }
            match word.parse::<u8>() {
                Ok(b) => gene.push(b),
                Err(_) => bail!(
                    "{origin}:{}: `{word}` is not a byte (expected a decimal number 0..=255)",
                    k + 1
                ),
            }
        }
    }
    Ok(gene)
}

/// Writes a gene as decimal bytes separated by spaces, on one line.
pub fn format_gene(gene: &[u8]) -> String {
    let words: Vec<String> = gene.iter().map(|b| b.to_string()).collect();
    words.join(" ")
}

/// Parses rows of 7 sensor values (0..=255), comma or space separated; blank lines and `#`
/// comments are skipped, and so is a first line that is not numeric (a header).
pub fn parse_sensor_rows(text: &str, origin: &str) -> Result<Vec<[u8; 7]>> {
    let mut rows = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let content = line.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        let words: Vec<&str> = content
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|w| !w.is_empty())
            .collect();
        if rows.is_empty() && k == 0 && words.iter().any(|w| w.parse::<f64>().is_err()) {
            continue; // header
        }
        if words.len() != 7 {
            bail!(
                "{origin}:{}: expected 7 sensor values (h1..h7), found {}",
                k + 1,
                words.len()
            );
        }
        let mut row = [0u8; 7];
        for (i, w) in words.iter().enumerate() {
            row[i] = w.parse::<u8>().map_err(|_| {
                anyhow::anyhow!(
                    "{origin}:{}: sensor h{} = `{w}` is out of range (expected 0..=255)",
                    k + 1,
                    i + 1
                )
            })?;
        }
        rows.push(row);
    }
    Ok(rows)
}

/// The numbers `n` of the files `<prefix><n><suffix>` in `dir`, smallest first (none when `dir`
/// does not exist).
pub fn numbered_files(dir: &Path, prefix: &str, suffix: &str) -> Result<Vec<u64>> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(e).with_context(|| format!("reading {}", dir.display())),
    };
    let mut found = Vec::new();
    for e in entries {
        let name = e?.file_name();
        if let Some(n) = name
            .to_string_lossy()
            .strip_prefix(prefix)
            .and_then(|n| n.strip_suffix(suffix))
            .and_then(|n| n.parse::<u64>().ok())
        {
            found.push(n);
        }
    }
    found.sort_unstable();
    Ok(found)
}

/// Writes `data` to `path` atomically (temporary file, then rename), so that a reader never sees
/// half a file and an interrupted write leaves the old one.
pub fn write_atomic(path: &Path, data: &[u8]) -> Result<()> {
    let tmp = path.with_extension(format!(
        "{}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    std::fs::write(&tmp, data).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path)
        .with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn genes_parse_with_any_separator_and_name_bad_bytes() {
        assert_eq!(
            parse_gene("1 2,3\n4, 5 # x\n", "g").unwrap(),
            vec![1, 2, 3, 4, 5]
        );
        let e = parse_gene("1 2\n3 256", "g.txt").unwrap_err().to_string();
        assert_eq!(
            e,
            "g.txt:2: `256` is not a byte (expected a decimal number 0..=255)"
        );
    }

    #[test]
    fn sensor_rows_skip_header_and_name_bad_values() {
        let rows = parse_sensor_rows("h1,h2,h3,h4,h5,h6,h7\n1,2,3,4,5,6,7\n", "s").unwrap();
        assert_eq!(rows, vec![[1, 2, 3, 4, 5, 6, 7]]);
        let e = parse_sensor_rows("1,2,3,4,5,6,300\n", "s.csv")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "s.csv:1: sensor h7 = `300` is out of range (expected 0..=255)"
        );
        let e = parse_sensor_rows("1,2,3\n", "s.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("expected 7 sensor values"));
    }
}
