//! Reading MCAP files record by record, so that a file without its summary and footer (a
//! recorder that was killed) or with a damaged chunk still gives every message that is intact.
//!
//! The reader never trusts the summary section: it walks the data section from the magic,
//! collecting schemas, channels and messages, in and outside of chunks. Each record is parsed
//! by the `mcap` crate (`mcap::read::parse_record`, the same crate that writes our bags); the
//! walk itself is here because the crate's readers stop at the first bad chunk, and this one
//! skips it and goes on. Problems are
//! [`DriverError`]s in [`BagScan::problems`], each naming the file offset:
//! - a record cut short (the file ends inside it): the scan stops there;
//! - a chunk whose CRC does not match, whose compression this reader lacks (it reads none,
//!   zstd and lz4, as `ros2 bag record` and Foxglove write them, with the pure-Rust ruzstd and
//!   lz4_flex), or whose records do not parse: the chunk is skipped and counted, the scan goes
//!   on after it;
//! - a message on a channel nobody declared: skipped and counted.

use std::collections::BTreeMap;
use std::path::Path;

use mcap::records::{op, Record};

use crate::DriverError;

use super::bag_error;

/// The 8-byte MCAP magic (`\x89MCAP0\r\n`).
pub const MAGIC: [u8; 8] = [0x89, b'M', b'C', b'A', b'P', b'0', b'\r', b'\n'];

/// A schema record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SchemaInfo {
    pub id: u16,
    /// `pkg/Type` for ROS 2 bags.
    pub name: String,
    /// `ros2msg` for ROS 2 bags.
    pub encoding: String,
    pub data: Vec<u8>,
}

/// A channel record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelInfo {
    pub id: u16,
    pub schema_id: u16,
    pub topic: String,
    pub message_encoding: String,
    pub metadata: BTreeMap<String, String>,
}

/// One message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagMessage {
    pub channel_id: u16,
    pub sequence: u32,
    /// Nanoseconds.
    pub log_time: u64,
    pub publish_time: u64,
    pub data: Vec<u8>,
}

/// What a scan found besides the messages.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BagScan {
    /// The header's profile (`ros2`), if the header was read.
    pub profile: Option<String>,
    pub library: Option<String>,
    pub schemas: BTreeMap<u16, SchemaInfo>,
    pub channels: BTreeMap<u16, ChannelInfo>,
    /// Messages handed to the callback.
    pub messages: u64,
    /// Chunks read / skipped because they were damaged or unsupported.
    pub chunks: u64,
    pub chunks_skipped: u64,
    /// Metadata records by name (e.g. `teamtree`: the tree a run executed).
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Messages skipped (unknown channel, bad record).
    pub messages_skipped: u64,
    /// The data section ended properly (a DataEnd or Footer record was reached).
    pub complete: bool,
    /// Everything that was wrong, in file order.
    pub problems: Vec<DriverError>,
}

impl BagScan {
    /// The schema of a channel.
    pub fn schema_of(&self, channel_id: u16) -> Option<&SchemaInfo> {
        let ch = self.channels.get(&channel_id)?;
        self.schemas.get(&ch.schema_id)
    }
}

fn record_name(op: u8) -> &'static str {
    match op {
        op::HEADER => "Header",
        op::FOOTER => "Footer",
        op::SCHEMA => "Schema",
        op::CHANNEL => "Channel",
        op::MESSAGE => "Message",
        op::CHUNK => "Chunk",
        op::DATA_END => "DataEnd",
        op::METADATA => "Metadata",
        _ => "record",
    }
}

/// One record: opcode, content, file offset of the content.
type RawRecord<'a> = (u8, &'a [u8], usize);

/// Split `buf` (starting at file offset `base`) into records: `Ok((op, content, content
/// offset))` or the error of a record cut short, after which nothing more can be read.
fn next_record(buf: &[u8], pos: usize, base: usize) -> Option<Result<RawRecord<'_>, DriverError>> {
    if pos >= buf.len() {
        return None;
    }
    let have = buf.len() - pos;
    if have < 9 {
        return Some(Err(DriverError::Truncated {
            field: "mcap record header".into(),
            offset: base + pos,
            need: 9,
            have,
        }));
    }
    let op = buf[pos];
    let mut a = [0u8; 8];
    a.copy_from_slice(&buf[pos + 1..pos + 9]);
    let len = u64::from_le_bytes(a);
    let left = (have - 9) as u64;
    if len > left {
        return Some(Err(DriverError::Truncated {
            field: format!("mcap {} (opcode 0x{op:02x})", record_name(op)),
            offset: base + pos,
            need: usize::try_from(len).unwrap_or(usize::MAX),
            have: have - 9,
        }));
    }
    let start = pos + 9;
    Some(Ok((op, &buf[start..start + len as usize], base + start)))
}

/// What a record in the data section means for the scan.
enum Step {
    Go,
    End,
}

/// Walk an MCAP file in memory; `on_message` gets each message with its channel.
pub fn scan_bytes(
    bytes: &[u8],
    mut on_message: impl FnMut(&ChannelInfo, &BagMessage),
) -> Result<BagScan, DriverError> {
    if bytes.len() < MAGIC.len() || bytes[..MAGIC.len()] != MAGIC {
        return Err(DriverError::Invalid {
            field: "mcap magic".into(),
            offset: 0,
            what: format!(
                "file starts with {:02x?}, not the MCAP magic",
                &bytes[..bytes.len().min(8)]
            ),
        });
    }
    let mut scan = BagScan::default();
    let mut pos = MAGIC.len();
    while let Some(rec) = next_record(bytes, pos, 0) {
        let (op, content, at) = match rec {
            Ok(r) => r,
            Err(e) => {
                scan.problems.push(e);
                break;
            }
        };
        pos = at + content.len();
        if op == op::CHUNK {
            match read_chunk(content, at) {
                Ok(records) => {
                    scan.chunks += 1;
                    let mut p = 0;
                    // Offsets in a compressed chunk count from the chunk's start.
                    let cbase = match &records {
                        std::borrow::Cow::Borrowed(r) => at + (content.len() - r.len()),
                        std::borrow::Cow::Owned(_) => at,
                    };
                    let records: &[u8] = &records;
                    while let Some(inner) = next_record(records, p, cbase) {
                        match inner {
                            Ok((iop, icontent, iat)) => {
                                p = iat - cbase + icontent.len();
                                if let Err(e) =
                                    apply(&mut scan, iop, icontent, iat, &mut on_message)
                                {
                                    scan.messages_skipped += u64::from(iop == op::MESSAGE);
                                    scan.problems.push(e);
                                }
                            }
                            Err(e) => {
                                scan.problems.push(e);
                                break;
                            }
                        }
                    }
                }
                Err(e) => {
                    scan.chunks_skipped += 1;
                    scan.problems.push(e);
                }
            }
            continue;
        }
        match apply(&mut scan, op, content, at, &mut on_message) {
            Ok(Step::Go) => {}
            Ok(Step::End) => {
                scan.complete = true;
                break;
            }
            Err(e) => {
                scan.messages_skipped += u64::from(op == op::MESSAGE);
                scan.problems.push(e);
            }
        }
    }
    if !scan.complete && !matches!(scan.problems.last(), Some(DriverError::Truncated { .. })) {
        // Cut at a record boundary: nothing is half-written, but the file was not closed.
        scan.problems.push(DriverError::Truncated {
            field: "mcap data section (no DataEnd record)".into(),
            offset: bytes.len(),
            need: 9,
            have: 0,
        });
    }
    Ok(scan)
}

/// `records` decompressed as `compression` says (MCAP: "" none, "zstd", "lz4" frames).
fn decompress<'a>(
    compression: &str,
    records: &'a [u8],
    size: u64,
    at: usize,
) -> Result<std::borrow::Cow<'a, [u8]>, DriverError> {
    use std::io::Read;
    let bad = |what: String| DriverError::Invalid {
        field: "mcap Chunk records".into(),
        offset: at,
        what,
    };
    let cap = usize::try_from(size).unwrap_or(usize::MAX).min(1 << 30);
    let mut out = Vec::with_capacity(cap);
    match compression {
        "" => return Ok(std::borrow::Cow::Borrowed(records)),
        "zstd" => {
            let d = ruzstd::decoding::StreamingDecoder::new(records)
                .map_err(|e| bad(format!("not zstd: {e}")))?;
            // No more than the chunk says (a byte over shows the lie): no decompression bomb.
            d.take(size.saturating_add(1))
                .read_to_end(&mut out)
                .map_err(|e| bad(format!("zstd: {e}")))?;
        }
        "lz4" => {
            lz4_flex::frame::FrameDecoder::new(records)
                .take(size.saturating_add(1))
                .read_to_end(&mut out)
                .map_err(|e| bad(format!("lz4: {e}")))?;
        }
        other => {
            return Err(DriverError::Invalid {
                field: "mcap Chunk compression".into(),
                offset: at,
                what: format!("'{other}' is not a compression this reader knows (zstd, lz4)"),
            })
        }
    }
    Ok(std::borrow::Cow::Owned(out))
}

/// The records of a chunk (decompressed) whose size and CRC (if set) match.
fn read_chunk(content: &[u8], at: usize) -> Result<std::borrow::Cow<'_, [u8]>, DriverError> {
    let (header, stored) = match parse(op::CHUNK, content, at)? {
        Record::Chunk {
            header,
            data: std::borrow::Cow::Borrowed(stored),
        } => (header, stored),
        other => {
            return Err(DriverError::Invalid {
                field: "mcap Chunk".into(),
                offset: at,
                what: format!("the mcap crate read it as {:?}", other.opcode()),
            })
        }
    };
    let size = header.uncompressed_size;
    let records = decompress(&header.compression, stored, size, at)?;
    if size != records.len() as u64 {
        return Err(DriverError::Invalid {
            field: "mcap Chunk uncompressed_size".into(),
            offset: at,
            what: format!("says {size} bytes, records hold {}", records.len()),
        });
    }
    let crc = header.uncompressed_crc;
    if crc != 0 {
        let got = crc32fast::hash(&records);
        if got != crc {
            return Err(DriverError::Invalid {
                field: "mcap Chunk records".into(),
                offset: at,
                what: format!("CRC {got:08x} does not match the recorded {crc:08x}"),
            });
        }
    }
    Ok(records)
}

/// The record `op` with `content` (at file offset `at`), parsed by the `mcap` crate.
fn parse(op: u8, content: &[u8], at: usize) -> Result<Record<'_>, DriverError> {
    mcap::read::parse_record(op, content).map_err(|e| DriverError::Invalid {
        field: format!("mcap {}", record_name(op)),
        offset: at,
        what: e.to_string(),
    })
}

fn apply(
    scan: &mut BagScan,
    op: u8,
    content: &[u8],
    at: usize,
    on_message: &mut impl FnMut(&ChannelInfo, &BagMessage),
) -> Result<Step, DriverError> {
    match parse(op, content, at)? {
        Record::Header(h) => {
            scan.profile = Some(h.profile);
            scan.library = Some(h.library);
        }
        Record::Schema { header, data } => {
            scan.schemas.insert(
                header.id,
                SchemaInfo {
                    id: header.id,
                    name: header.name,
                    encoding: header.encoding,
                    data: data.into_owned(),
                },
            );
        }
        Record::Channel(c) => {
            scan.channels.insert(
                c.id,
                ChannelInfo {
                    id: c.id,
                    schema_id: c.schema_id,
                    topic: c.topic,
                    message_encoding: c.message_encoding,
                    metadata: c.metadata,
                },
            );
        }
        Record::Message { header, data } => {
            let Some(ch) = scan.channels.get(&header.channel_id) else {
                return Err(DriverError::Invalid {
                    field: "mcap Message channel_id".into(),
                    offset: at,
                    what: format!("channel {} was never declared", header.channel_id),
                });
            };
            let msg = BagMessage {
                channel_id: header.channel_id,
                sequence: header.sequence,
                log_time: header.log_time,
                publish_time: header.publish_time,
                data: data.into_owned(),
            };
            on_message(ch, &msg);
            scan.messages += 1;
        }
        Record::Metadata(m) => {
            scan.metadata.insert(m.name, m.metadata);
        }
        Record::DataEnd(_) | Record::Footer(_) => return Ok(Step::End),
        // Indexes, attachments, statistics: not needed to read the messages.
        _ => {}
    }
    Ok(Step::Go)
}

/// Read a file from disk and scan it (see [`scan_bytes`]).
pub fn scan_file(
    path: &Path,
    on_message: impl FnMut(&ChannelInfo, &BagMessage),
) -> Result<BagScan, DriverError> {
    let bytes = std::fs::read(path).map_err(|e| bag_error(path, format!("cannot read: {e}")))?;
    scan_bytes(&bytes, on_message).map_err(|e| bag_error(path, e.to_string()))
}

/// Every message of a file, in file order, with the scan.
pub fn read_bag(path: &Path) -> Result<(BagScan, Vec<BagMessage>), DriverError> {
    let mut out = Vec::new();
    let scan = scan_file(path, |_, m| out.push(m.clone()))?;
    Ok((scan, out))
}
