//! Recording live DDS topics into a bag and playing a bag back onto DDS, for any message type:
//! samples travel as raw CDR bytes (RustDDS readers and writers with a pass-through adapter),
//! so nothing is decoded or re-encoded on the way. A topic's type comes from the command line
//! (`/joint_states:sensor_msgs/JointState`) or from discovery (the writers' DDS type name
//! `pkg::msg::dds_::Type_`); its schema comes from the crate's registry
//! ([`super::full_registry`]) when recording, from the bag when playing.
//!
//! QoS: reliable (or best-effort on request: a reliable reader never hears a best-effort
//! writer), volatile, keep-last `depth`.

use std::collections::BTreeMap;
use std::net::IpAddr;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use rustdds::no_key::{
    DataReader, DataWriter, Decode, DefaultDecoder, DeserializerAdapter, SerializerAdapter,
};
use rustdds::policy::{Durability, History};
use rustdds::{
    DomainParticipant, DomainParticipantBuilder, QosPolicies, QosPolicyBuilder,
    RepresentationIdentifier, Subscriber, Timestamp, TopicKind,
};

use crate::DriverError;

use super::reader::read_bag;
use super::schemas::ros_type_from_dds;
use super::BagWriter;

/// One sample as it was on the wire: the representation id and the CDR body.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawSample {
    /// The first two bytes of the encapsulation header (`00 01`: CDR little-endian).
    pub representation: [u8; 2],
    pub body: Vec<u8>,
}

impl RawSample {
    /// The MCAP payload: the 4-byte encapsulation header and the body.
    pub fn to_payload(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.body.len() + 4);
        out.extend_from_slice(&self.representation);
        out.extend_from_slice(&[0, 0]);
        out.extend_from_slice(&self.body);
        out
    }

    /// Split a payload; only CDR little-endian (`00 01 00 00`) is accepted for publishing.
    pub fn from_payload(payload: &[u8]) -> Result<RawSample, DriverError> {
        match payload.get(..4) {
            Some(h) if h[..2] == [0, 1] => Ok(RawSample {
                representation: [0, 1],
                body: payload[4..].to_vec(),
            }),
            Some(h) => Err(DriverError::Encapsulation { found: h.to_vec() }),
            None => Err(DriverError::Truncated {
                field: "<encapsulation header>".into(),
                offset: 0,
                need: 4,
                have: payload.len(),
            }),
        }
    }
}

/// The pass-through adapter (both directions).
pub struct RawAdapter;

#[derive(Clone, Copy)]
pub struct RawDecoder;

const RAW_ENCODINGS: [RepresentationIdentifier; 2] = [
    RepresentationIdentifier::CDR_LE,
    RepresentationIdentifier::CDR_BE,
];

impl DeserializerAdapter<RawSample> for RawAdapter {
    type Error = DriverError;
    type Decoded = RawSample;
    fn supported_encodings() -> &'static [RepresentationIdentifier] {
        &RAW_ENCODINGS
    }
    fn transform_decoded(decoded: RawSample) -> RawSample {
        decoded
    }
}

impl<'de> Decode<'de, RawSample> for RawDecoder {
    type Error = DriverError;
    fn decode_bytes(
        self,
        input_bytes: &'de [u8],
        encoding: RepresentationIdentifier,
    ) -> Result<RawSample, DriverError> {
        Ok(RawSample {
            representation: encoding.to_bytes(),
            body: input_bytes.to_vec(),
        })
    }
}

impl DefaultDecoder<RawSample> for RawAdapter {
    type Decoder = RawDecoder;
    const DECODER: RawDecoder = RawDecoder;
}

impl SerializerAdapter<RawSample> for RawAdapter {
    type Error = DriverError;
    fn output_encoding() -> RepresentationIdentifier {
        RepresentationIdentifier::CDR_LE
    }
    fn to_bytes(value: &RawSample) -> Result<rustdds::bytes::Bytes, DriverError> {
        Ok(rustdds::bytes::Bytes::from(value.body.clone()))
    }
}

/// Where and how to meet the DDS graph.
#[derive(Debug, Clone, PartialEq)]
pub struct DdsLink {
    pub domain_id: u16,
    /// Restrict RustDDS to these interface addresses (`127.0.0.1`: this machine only).
    pub only_networks: Vec<IpAddr>,
    pub best_effort: bool,
    pub depth: i32,
}

impl Default for DdsLink {
    fn default() -> Self {
        DdsLink {
            domain_id: 0,
            only_networks: Vec::new(),
            best_effort: false,
            depth: 100,
        }
    }
}

fn dds_err(what: &str, e: impl std::fmt::Display) -> DriverError {
    DriverError::Dds {
        what: what.to_string(),
        reason: e.to_string(),
    }
}

fn participant(link: &DdsLink) -> Result<DomainParticipant, DriverError> {
    if link.domain_id > 232 {
        return Err(DriverError::Config {
            what: format!("domain id {} is above 232", link.domain_id),
        });
    }
    let mut b = DomainParticipantBuilder::new(link.domain_id);
    if !link.only_networks.is_empty() {
        b = b.with_only_networks(link.only_networks.iter().copied());
    }
    b.build()
        .map_err(|e| dds_err("creating the participant", format!("{e:?}")))
}

fn qos(link: &DdsLink) -> QosPolicies {
    let b = QosPolicyBuilder::new()
        .durability(Durability::Volatile)
        .history(History::KeepLast {
            depth: link.depth.max(1),
        });
    if link.best_effort {
        b.best_effort().build()
    } else {
        b.reliable(rustdds::Duration::from_millis(100)).build()
    }
}

/// `/a/b` or `a/b` -> (`/a/b`, DDS `rt/a/b`).
pub fn ros_topic(name: &str) -> Result<(String, String), DriverError> {
    let t = name.trim().trim_start_matches('/');
    let ok = !t.is_empty()
        && t.split('/').all(|p| {
            p.chars()
                .next()
                .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
                && p.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        });
    if !ok {
        return Err(DriverError::Config {
            what: format!("'{name}' is not a ROS topic name"),
        });
    }
    Ok((format!("/{t}"), format!("rt/{t}")))
}

/// A topic to record: `/name` or `/name:pkg/Type`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicSpec {
    /// ROS name with a leading `/`.
    pub name: String,
    pub type_name: Option<String>,
}

impl TopicSpec {
    pub fn parse(s: &str) -> Result<TopicSpec, DriverError> {
        let (n, t) = match s.split_once(':') {
            Some((n, t)) => (n, Some(t.trim())),
            None => (s, None),
        };
        if let Some(t) = t {
            super::schemas::split_type(t)?;
        }
        Ok(TopicSpec {
            name: ros_topic(n)?.0,
            type_name: t.map(str::to_string),
        })
    }
}

/// What a recorder did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RecordStats {
    pub messages: u64,
    pub bytes: u64,
    /// Samples the reader could not take (reported and skipped).
    pub rejected: u64,
    /// Topics subscribed so far (ROS name -> type).
    pub topics: BTreeMap<String, String>,
}

struct Sub {
    topic: String,
    reader: DataReader<RawSample, RawAdapter>,
}

/// Subscribes to topics as their types become known and writes every sample into a bag.
pub struct Recorder {
    subs: Vec<Sub>,
    pending: Vec<TopicSpec>,
    subscriber: Subscriber,
    participant: DomainParticipant,
    qos: QosPolicies,
    stats: RecordStats,
}

fn ns_since_epoch() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
        .unwrap_or(0)
}

fn timestamp_ns(t: Timestamp) -> u64 {
    let ticks = t.to_ticks();
    let secs = ticks >> 32;
    let frac = ticks & 0xFFFF_FFFF;
    secs * 1_000_000_000 + ((frac * 1_000_000_000) >> 32)
}

impl Recorder {
    pub fn new(link: &DdsLink, topics: Vec<TopicSpec>) -> Result<Recorder, DriverError> {
        if topics.is_empty() {
            return Err(DriverError::Config {
                what: "no topics to record".into(),
            });
        }
        let participant = participant(link)?;
        let q = qos(link);
        let subscriber = participant
            .create_subscriber(&q)
            .map_err(|e| dds_err("creating the subscriber", e))?;
        Ok(Recorder {
            subs: Vec::new(),
            pending: topics,
            subscriber,
            participant,
            qos: q,
            stats: RecordStats::default(),
        })
    }

    pub fn stats(&self) -> &RecordStats {
        &self.stats
    }

    /// Topics whose type is not known yet (no writer discovered).
    pub fn pending(&self) -> &[TopicSpec] {
        &self.pending
    }

    fn subscribe(
        &mut self,
        spec: &TopicSpec,
        type_name: &str,
        bag: &mut BagWriter,
    ) -> Result<(), DriverError> {
        bag.add_topic(&spec.name, type_name)?;
        let (pkg, ty) = super::schemas::split_type(type_name)?;
        let (_, dds_name) = ros_topic(&spec.name)?;
        let topic = self
            .participant
            .create_topic(
                dds_name,
                format!("{pkg}::msg::dds_::{ty}_"),
                &self.qos,
                TopicKind::NoKey,
            )
            .map_err(|e| dds_err("creating a topic", e))?;
        let reader = self
            .subscriber
            .create_datareader_no_key::<RawSample, RawAdapter>(&topic, Some(self.qos.clone()))
            .map_err(|e| dds_err("creating a reader", e))?;
        self.stats
            .topics
            .insert(spec.name.clone(), type_name.to_string());
        self.subs.push(Sub {
            topic: spec.name.clone(),
            reader,
        });
        Ok(())
    }

    /// Subscribe to the topics whose type is now known, then write every sample waiting.
    /// A topic that cannot be recorded (type not in the registry) is an error naming it.
    pub fn poll(&mut self, bag: &mut BagWriter) -> Result<u64, DriverError> {
        if !self.pending.is_empty() {
            let writers = self.participant.discovered_writers();
            let pending = std::mem::take(&mut self.pending);
            for spec in pending {
                let ty = spec.type_name.clone().or_else(|| {
                    let dds = format!("rt{}", spec.name);
                    writers
                        .iter()
                        .find(|w| w.publication_topic_data.topic_name == dds)
                        .and_then(|w| ros_type_from_dds(&w.publication_topic_data.type_name))
                });
                match ty {
                    Some(t) => self.subscribe(&spec, &t, bag)?,
                    None => self.pending.push(spec),
                }
            }
        }
        let mut n = 0;
        for sub in &mut self.subs {
            loop {
                match sub.reader.take_next_sample() {
                    Ok(Some(sample)) => {
                        let now = ns_since_epoch();
                        let publish = sample
                            .sample_info()
                            .source_timestamp()
                            .map_or(now, timestamp_ns);
                        let payload = sample.into_value().to_payload();
                        bag.write_raw(&sub.topic, now, publish, &payload)?;
                        n += 1;
                        self.stats.messages += 1;
                        self.stats.bytes += payload.len() as u64;
                    }
                    Ok(None) => break,
                    Err(e) => {
                        self.stats.rejected += 1;
                        tracing::warn!("{}: sample rejected: {e}", sub.topic);
                        break;
                    }
                }
            }
        }
        bag.flush_if_due()?;
        Ok(n)
    }

    /// Poll every `period` until `stop` is set or `duration` (if any) has passed; `progress`
    /// hears what is recorded so far after every poll that recorded something.
    pub fn run(
        &mut self,
        bag: &mut BagWriter,
        period: Duration,
        duration: Option<Duration>,
        stop: &AtomicBool,
        progress: &mut dyn FnMut(&RecordStats),
    ) -> Result<RecordStats, DriverError> {
        let start = Instant::now();
        while !stop.load(Ordering::Relaxed) && duration.is_none_or(|d| start.elapsed() < d) {
            if self.poll(bag)? == 0 {
                std::thread::sleep(period);
            } else {
                progress(&self.stats);
            }
        }
        self.poll(bag)?;
        Ok(self.stats.clone())
    }
}

/// How to play a bag.
#[derive(Debug, Clone, PartialEq)]
pub struct PlayOptions {
    /// Speed factor (2.0: twice as fast). > 0.
    pub rate: f64,
    /// Wait this long before the first message for readers to be discovered.
    pub lead_in: Duration,
}

impl Default for PlayOptions {
    fn default() -> Self {
        PlayOptions {
            rate: 1.0,
            lead_in: Duration::from_secs(1),
        }
    }
}

/// What a player did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct PlayStats {
    pub published: u64,
    /// Messages not published: a channel that is not ROS 2 CDR, a payload that is not CDR_LE,
    /// a writer that refused.
    pub skipped: u64,
    pub problems: Vec<String>,
}

/// Publish every message of `path` on its topic, paced by log time / `rate`; `progress`
/// hears (messages handled, messages in the bag) after each.
pub fn play(
    path: &Path,
    link: &DdsLink,
    options: &PlayOptions,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<PlayStats, DriverError> {
    if !(options.rate > 0.0 && options.rate.is_finite()) {
        return Err(DriverError::Config {
            what: format!("play rate {} must be a positive number", options.rate),
        });
    }
    let (scan, mut messages) = read_bag(path)?;
    let mut stats = PlayStats {
        problems: scan.problems.iter().map(|e| e.to_string()).collect(),
        ..PlayStats::default()
    };
    let participant = participant(link)?;
    let q = qos(link);
    let publisher = participant
        .create_publisher(&q)
        .map_err(|e| dds_err("creating the publisher", e))?;
    let mut writers: BTreeMap<u16, DataWriter<RawSample, RawAdapter>> = BTreeMap::new();
    for (id, ch) in &scan.channels {
        let Some(schema) = scan.schema_of(*id) else {
            stats
                .problems
                .push(format!("channel {} has no schema: not played", ch.topic));
            continue;
        };
        if ch.message_encoding != "cdr" || schema.encoding != "ros2msg" {
            stats.problems.push(format!(
                "channel {} is {}/{}, not cdr/ros2msg: not played",
                ch.topic, ch.message_encoding, schema.encoding
            ));
            continue;
        }
        let (pkg, ty) = super::schemas::split_type(&schema.name)?;
        let (_, dds_name) = ros_topic(&ch.topic)?;
        let topic = participant
            .create_topic(
                dds_name,
                format!("{pkg}::msg::dds_::{ty}_"),
                &q,
                TopicKind::NoKey,
            )
            .map_err(|e| dds_err("creating a topic", e))?;
        let w = publisher
            .create_datawriter_no_key::<RawSample, RawAdapter>(&topic, Some(q.clone()))
            .map_err(|e| dds_err("creating a writer", e))?;
        writers.insert(*id, w);
    }
    // Discovery takes ~0.1 s on loopback; messages sent before a reader is matched are lost.
    std::thread::sleep(options.lead_in);
    messages.sort_by_key(|m| m.log_time);
    let t0 = messages.first().map_or(0, |m| m.log_time);
    let start = Instant::now();
    let total = messages.len() as u64;
    for (i, m) in messages.into_iter().enumerate() {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        progress(i as u64 + 1, total);
        let Some(w) = writers.get(&m.channel_id) else {
            stats.skipped += 1;
            continue;
        };
        let due = Duration::from_secs_f64((m.log_time - t0) as f64 / 1e9 / options.rate);
        if let Some(wait) = due.checked_sub(start.elapsed()) {
            std::thread::sleep(wait);
        }
        let sample = match RawSample::from_payload(&m.data) {
            Ok(s) => s,
            Err(e) => {
                stats.skipped += 1;
                stats
                    .problems
                    .push(format!("channel {} seq {}: {e}", m.channel_id, m.sequence));
                continue;
            }
        };
        match w.write(sample, None) {
            Ok(()) => stats.published += 1,
            Err(e) => {
                stats.skipped += 1;
                stats.problems.push(format!(
                    "channel {} seq {}: write failed: {e:?}",
                    m.channel_id, m.sequence
                ));
            }
        }
    }
    // Let reliable readers fetch what is still in the send window.
    for w in writers.values() {
        let _ = w.wait_for_acknowledgments(Duration::from_secs(2));
    }
    // Keep the writers alive a little longer: a reader that missed the tail asks for it on the
    // next heartbeat exchange, which needs the writer still there.
    std::thread::sleep(options.lead_in.min(Duration::from_secs(1)));
    Ok(stats)
}
