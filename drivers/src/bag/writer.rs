//! [`BagWriter`]: record messages to an MCAP file with ROS 2 schemas.
//!
//! Profile `ros2`, channel message encoding `cdr`, schema encoding `ros2msg` (the definition
//! and every nested type after a line of 80 `=` and `MSG: pkg/Type`), payloads CDR with the
//! 4-byte encapsulation header. Chunks are small and uncompressed, and the writer closes the
//! open chunk and flushes the file at least once per `flush_interval` (wall time): a recorder
//! killed with SIGKILL leaves a file that [`crate::bag::read_bag`] reads up to its last flush.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use teamtree_runtime::PeerMessage;

use crate::msg::MsgRegistry;
use crate::types::{PeerState, RosMessage};
use crate::DriverError;

use super::bag_error;
use super::schemas::full_registry;

/// The team topic name used for peer states in bags (ROS name, no `rt/`).
pub const PEER_STATE_TOPIC: &str = "/teamtree/peer_state";

/// How a [`BagWriter`] writes.
#[derive(Debug, Clone, PartialEq)]
pub struct BagOptions {
    /// Close a chunk when it holds this many bytes (uncompressed).
    pub chunk_size: u64,
    /// Close the open chunk and flush the file at least this often.
    pub flush_interval: Duration,
}

impl Default for BagOptions {
    fn default() -> Self {
        BagOptions {
            chunk_size: 256 * 1024,
            flush_interval: Duration::from_secs(1),
        }
    }
}

/// What a writer wrote.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct BagStats {
    pub messages: u64,
    /// Payload bytes (encapsulation headers included).
    pub payload_bytes: u64,
    pub channels: usize,
    pub flushes: u64,
}

struct Channel {
    id: u16,
    type_name: String,
    sequence: u32,
}

/// An MCAP recorder for ROS 2 messages (see the module doc).
pub struct BagWriter {
    // `None` once finished.
    out: Option<mcap::Writer<BufWriter<File>>>,
    path: PathBuf,
    registry: MsgRegistry,
    schemas: HashMap<String, u16>,
    channels: HashMap<String, Channel>,
    options: BagOptions,
    last_flush: Instant,
    stats: BagStats,
}

fn mcap_err(path: &Path, what: &str, e: mcap::McapError) -> DriverError {
    bag_error(path, format!("{what}: {e}"))
}

impl BagWriter {
    /// Create (truncate) `path` with the crate's registry ([`full_registry`]).
    pub fn create(path: &Path, options: BagOptions) -> Result<BagWriter, DriverError> {
        BagWriter::with_registry(path, options, full_registry()?)
    }

    /// Create `path`; schemas come from `registry`.
    pub fn with_registry(
        path: &Path,
        options: BagOptions,
        registry: MsgRegistry,
    ) -> Result<BagWriter, DriverError> {
        if options.chunk_size == 0 {
            return Err(DriverError::Config {
                what: "bag chunk size must be > 0".into(),
            });
        }
        let file =
            File::create(path).map_err(|e| bag_error(path, format!("cannot create: {e}")))?;
        let out = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("teamtree-drivers ", env!("CARGO_PKG_VERSION")))
            .compression(None)
            .chunk_size(Some(options.chunk_size))
            .create(BufWriter::new(file))
            .map_err(|e| mcap_err(path, "writing the header", e))?;
        Ok(BagWriter {
            out: Some(out),
            path: path.to_path_buf(),
            registry,
            schemas: HashMap::new(),
            channels: HashMap::new(),
            options,
            last_flush: Instant::now(),
            stats: BagStats::default(),
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn registry(&self) -> &MsgRegistry {
        &self.registry
    }

    pub fn stats(&self) -> BagStats {
        self.stats.clone()
    }

    fn writer(&mut self) -> Result<&mut mcap::Writer<BufWriter<File>>, DriverError> {
        let err = bag_error(&self.path, "the bag is already finished".into());
        self.out.as_mut().ok_or(err)
    }

    /// Declare `topic` (a ROS name such as `/joint_states`) carrying `type_name` (`pkg/Type`).
    /// Declaring it again with the same type is a no-op; another type is an error.
    pub fn add_topic(&mut self, topic: &str, type_name: &str) -> Result<u16, DriverError> {
        if let Some(c) = self.channels.get(topic) {
            if c.type_name == type_name {
                return Ok(c.id);
            }
            return Err(DriverError::Config {
                what: format!(
                    "topic '{topic}' is recorded as {} and cannot also carry {type_name}",
                    c.type_name
                ),
            });
        }
        let schema_id = match self.schemas.get(type_name) {
            Some(id) => *id,
            None => {
                let text = self.registry.schema_text(type_name)?;
                let path = self.path.clone();
                let id = self
                    .writer()?
                    .add_schema(type_name, "ros2msg", text.as_bytes())
                    .map_err(|e| mcap_err(&path, "adding a schema", e))?;
                self.schemas.insert(type_name.to_string(), id);
                id
            }
        };
        let path = self.path.clone();
        let id = self
            .writer()?
            .add_channel(schema_id, topic, "cdr", &BTreeMap::new())
            .map_err(|e| mcap_err(&path, "adding a channel", e))?;
        self.channels.insert(
            topic.to_string(),
            Channel {
                id,
                type_name: type_name.to_string(),
                sequence: 0,
            },
        );
        self.stats.channels = self.channels.len();
        Ok(id)
    }

    /// Record a payload (CDR with its 4-byte encapsulation header) on a declared topic.
    /// Times are nanoseconds (log time: when it was recorded; publish time: the sender's stamp).
    pub fn write_raw(
        &mut self,
        topic: &str,
        log_time: u64,
        publish_time: u64,
        payload: &[u8],
    ) -> Result<(), DriverError> {
        let Some(ch) = self.channels.get_mut(topic) else {
            return Err(DriverError::Config {
                what: format!("topic '{topic}' was not added to the bag"),
            });
        };
        if payload.len() < 4 || payload[0] != 0 || payload[1] > 3 {
            return Err(DriverError::Encapsulation {
                found: payload.iter().take(4).copied().collect(),
            });
        }
        let header = mcap::records::MessageHeader {
            channel_id: ch.id,
            sequence: ch.sequence,
            log_time,
            publish_time,
        };
        ch.sequence = ch.sequence.wrapping_add(1);
        let path = self.path.clone();
        self.writer()?
            .write_to_known_channel(&header, payload)
            .map_err(|e| mcap_err(&path, "writing a message", e))?;
        self.stats.messages += 1;
        self.stats.payload_bytes += payload.len() as u64;
        if self.last_flush.elapsed() >= self.options.flush_interval {
            self.flush()?;
        }
        Ok(())
    }

    /// Encode and record a typed message; declares the topic on first use.
    pub fn write<M: RosMessage>(
        &mut self,
        topic: &str,
        log_time: u64,
        msg: &M,
    ) -> Result<(), DriverError> {
        self.add_topic(topic, M::TYPE)?;
        let payload = msg.to_payload(&self.registry)?;
        self.write_raw(topic, log_time, log_time, &payload)
    }

    /// Encode and record a dynamically typed value of `type_name`.
    pub fn write_value(
        &mut self,
        topic: &str,
        type_name: &str,
        log_time: u64,
        value: &crate::cdr::Value,
    ) -> Result<(), DriverError> {
        self.add_topic(topic, type_name)?;
        let payload = crate::cdr::encode_payload(&self.registry, type_name, value)?;
        self.write_raw(topic, log_time, log_time, &payload)
    }

    /// Record a runtime peer message as teamtree_msgs/PeerState on [`PEER_STATE_TOPIC`].
    pub fn write_peer(&mut self, log_time: u64, msg: &PeerMessage) -> Result<(), DriverError> {
        self.write(PEER_STATE_TOPIC, log_time, &PeerState::from(msg))
    }

    /// Record a named map of strings (an MCAP Metadata record), e.g. the task tree a run
    /// executes, so that a reader of the bag knows it without the scenario.
    pub fn write_metadata(
        &mut self,
        name: &str,
        entries: BTreeMap<String, String>,
    ) -> Result<(), DriverError> {
        let path = self.path.clone();
        self.writer()?
            .write_metadata(&mcap::records::Metadata {
                name: name.to_string(),
                metadata: entries,
            })
            .map_err(|e| mcap_err(&path, "writing metadata", e))
    }

    /// Close the open chunk and flush the file to the OS.
    pub fn flush(&mut self) -> Result<(), DriverError> {
        let path = self.path.clone();
        self.writer()?
            .flush()
            .map_err(|e| mcap_err(&path, "flushing", e))?;
        self.last_flush = Instant::now();
        self.stats.flushes += 1;
        Ok(())
    }

    /// Flush if `flush_interval` has passed since the last flush (call it when idle).
    pub fn flush_if_due(&mut self) -> Result<bool, DriverError> {
        if self.out.is_some() && self.last_flush.elapsed() >= self.options.flush_interval {
            self.flush()?;
            return Ok(true);
        }
        Ok(false)
    }

    /// Write the summary and footer and close the file.
    pub fn finish(mut self) -> Result<BagStats, DriverError> {
        self.finish_inner()?;
        Ok(self.stats.clone())
    }

    fn finish_inner(&mut self) -> Result<(), DriverError> {
        if let Some(mut w) = self.out.take() {
            w.finish()
                .map_err(|e| mcap_err(&self.path, "writing the summary", e))?;
        }
        Ok(())
    }
}

impl Drop for BagWriter {
    fn drop(&mut self) {
        if let Err(e) = self.finish_inner() {
            tracing::warn!("{e}");
        }
    }
}
