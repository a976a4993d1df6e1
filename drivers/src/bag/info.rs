//! `bag info`: channels, schemas, message counts and time ranges of a bag, with every message
//! decoded against its own schema so that malformed payloads are counted.

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use crate::cdr;
use crate::msg::{parse_msg, MsgRegistry};
use crate::DriverError;

use super::reader::scan_file;

/// Parse a `ros2msg` schema (the type, then nested types after 80 `=` and `MSG: pkg/Type`)
/// into a registry holding all of them.
pub fn registry_from_schema(name: &str, text: &str) -> Result<MsgRegistry, DriverError> {
    let mut reg = MsgRegistry::new();
    let sep = "=".repeat(80);
    let mut current = name.to_string();
    let mut body = String::new();
    let mut first_line = 1;
    let file = format!("<schema {name}>");
    for (i, line) in text.lines().enumerate() {
        if line.trim_end() == sep {
            reg.add(parse_msg(&current, &body, &format!("{file}+{first_line}"))?);
            body.clear();
            current.clear();
            first_line = i + 2;
            continue;
        }
        if current.is_empty() {
            let Some(t) = line.trim().strip_prefix("MSG:") else {
                return Err(DriverError::MsgParse {
                    file,
                    line: i + 1,
                    what: format!("expected 'MSG: pkg/Type' after the separator, got '{line}'"),
                });
            };
            current = t.trim().to_string();
            first_line = i + 2;
            continue;
        }
        body.push_str(line);
        body.push('\n');
    }
    if current.is_empty() {
        return Err(DriverError::MsgParse {
            file,
            line: text.lines().count(),
            what: "the schema ends after a separator".into(),
        });
    }
    reg.add(parse_msg(&current, &body, &format!("{file}+{first_line}"))?);
    reg.check()?;
    Ok(reg)
}

/// One channel's figures.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize)]
pub struct ChannelSummary {
    pub topic: String,
    pub schema: String,
    pub message_encoding: String,
    pub schema_encoding: String,
    pub messages: u64,
    /// Messages whose payload did not decode with the channel's schema.
    pub malformed: u64,
    pub bytes: u64,
    pub first_log_time: Option<u64>,
    pub last_log_time: Option<u64>,
}

/// What `bag info` prints (`--json`: these fields; times in nanoseconds).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct BagInfo {
    pub path: String,
    pub profile: Option<String>,
    pub channels: BTreeMap<u16, ChannelSummary>,
    pub messages: u64,
    pub malformed: u64,
    pub start: Option<u64>,
    pub end: Option<u64>,
    pub chunks: u64,
    pub chunks_skipped: u64,
    pub messages_skipped: u64,
    /// The file had its data-end record (it was closed properly).
    pub complete: bool,
    /// Problems as text, in file order (scan problems, then the first decode error of each
    /// channel and schema problems).
    pub problems: Vec<String>,
}

/// Scan `path` and summarise it; messages are decoded when the schema is `ros2msg` + `cdr`.
/// Two passes: the first counts and collects the schemas, the second decodes.
pub fn bag_info(path: &Path) -> Result<BagInfo, DriverError> {
    let mut summaries: BTreeMap<u16, ChannelSummary> = BTreeMap::new();
    let scan = scan_file(path, |ch, m| {
        let s = summaries.entry(ch.id).or_default();
        s.messages += 1;
        s.bytes += m.data.len() as u64;
        s.first_log_time = Some(s.first_log_time.map_or(m.log_time, |t| t.min(m.log_time)));
        s.last_log_time = Some(s.last_log_time.map_or(m.log_time, |t| t.max(m.log_time)));
    })?;
    let mut info = BagInfo {
        path: path.display().to_string(),
        profile: scan.profile.clone(),
        chunks: scan.chunks,
        chunks_skipped: scan.chunks_skipped,
        messages_skipped: scan.messages_skipped,
        complete: scan.complete,
        problems: scan.problems.iter().map(|e| e.to_string()).collect(),
        ..BagInfo::default()
    };
    let mut regs: BTreeMap<u16, (String, MsgRegistry)> = BTreeMap::new();
    for (id, ch) in &scan.channels {
        let Some(schema) = scan.schema_of(*id) else {
            continue;
        };
        if schema.encoding != "ros2msg" || ch.message_encoding != "cdr" {
            continue;
        }
        let text = String::from_utf8_lossy(&schema.data);
        match registry_from_schema(&schema.name, &text) {
            Ok(reg) => {
                regs.insert(*id, (schema.name.clone(), reg));
            }
            Err(e) => info
                .problems
                .push(format!("channel {id} ({}) schema: {e}", ch.topic)),
        }
    }
    let mut decode_errors: BTreeMap<u16, String> = BTreeMap::new();
    if !regs.is_empty() {
        scan_file(path, |ch, m| {
            let Some((name, reg)) = regs.get(&ch.id) else {
                return;
            };
            if let Err(e) = cdr::decode_payload(reg, name, &m.data) {
                if let Some(s) = summaries.get_mut(&ch.id) {
                    s.malformed += 1;
                }
                decode_errors
                    .entry(ch.id)
                    .or_insert_with(|| format!("{} seq {}: {e}", ch.topic, m.sequence));
            }
        })?;
    }
    for (id, ch) in &scan.channels {
        let mut s = summaries.remove(id).unwrap_or_default();
        s.topic = ch.topic.clone();
        s.message_encoding = ch.message_encoding.clone();
        if let Some(schema) = scan.schema_of(*id) {
            s.schema = schema.name.clone();
            s.schema_encoding = schema.encoding.clone();
        }
        info.messages += s.messages;
        info.malformed += s.malformed;
        info.start = min_opt(info.start, s.first_log_time);
        info.end = max_opt(info.end, s.last_log_time);
        info.channels.insert(*id, s);
    }
    info.problems.extend(decode_errors.into_values());
    Ok(info)
}

fn min_opt(a: Option<u64>, b: Option<u64>) -> Option<u64> {
    match (a, b) {
        (Some(x), Some(y)) => Some(x.min(y)),
        (x, None) => x,
        (None, y) => y,
    }
}

fn max_opt(a: Option<u64>, b: Option<u64>) -> Option<u64> {
    match (a, b) {
        (Some(x), Some(y)) => Some(x.max(y)),
        (x, None) => x,
        (None, y) => y,
    }
}

fn secs(ns: u64) -> String {
    format!("{}.{:09}", ns / 1_000_000_000, ns % 1_000_000_000)
}

impl fmt::Display for BagInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "file:      {}", self.path)?;
        writeln!(
            f,
            "profile:   {}",
            self.profile.as_deref().unwrap_or("<no header>")
        )?;
        writeln!(
            f,
            "state:     {}",
            if self.complete {
                "complete"
            } else {
                "no data end (recovered by scanning)"
            }
        )?;
        writeln!(
            f,
            "messages:  {} ({} malformed)",
            self.messages, self.malformed
        )?;
        match (self.start, self.end) {
            (Some(s), Some(e)) => writeln!(
                f,
                "time:      {} .. {} ({:.3} s)",
                secs(s),
                secs(e),
                (e - s) as f64 / 1e9
            )?,
            _ => writeln!(f, "time:      <no messages>")?,
        }
        writeln!(
            f,
            "chunks:    {} read, {} skipped; {} messages skipped",
            self.chunks, self.chunks_skipped, self.messages_skipped
        )?;
        writeln!(f, "channels:")?;
        for (id, c) in &self.channels {
            writeln!(
                f,
                "  {id:>3} {:<32} {:<32} {:>8} msgs {:>10} B  [{} / {}]{}",
                c.topic,
                c.schema,
                c.messages,
                c.bytes,
                c.message_encoding,
                c.schema_encoding,
                if c.malformed > 0 {
                    format!("  {} malformed", c.malformed)
                } else {
                    String::new()
                }
            )?;
        }
        if !self.problems.is_empty() {
            writeln!(f, "problems:")?;
            for p in &self.problems {
                writeln!(f, "  {p}")?;
            }
        }
        Ok(())
    }
}
