//! Peer-state latency between two processes: one publishes time-stamped
//! `teamtree_msgs/PeerState` samples on the team topic (the team's QoS), the other takes them
//! and measures how long each took to arrive.
//!
//! Both processes read the same kernel clock (`CLOCK_REALTIME` through [`SystemTime`]), so one
//! process's send stamp and the other's receive time are comparable: this measures one-way
//! latency on one machine (or namespaces of one machine), not across hosts.
//!
//! The publisher first sends warm-up samples (`seq` 0) for [`LatencyConfig::warmup`] so that
//! discovery and matching are over before anything is measured; the receiver skips them (and
//! any transient-local replay of them).

use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};

use crate::dds::{DdsConfig, DdsTransport};
use crate::types::{Ack, ClaimMsg, GrantMsg, PeerState, PlannedDuration};
use crate::DriverError;

/// The publisher's agent name on the wire (the receiver takes only its samples).
pub const PUBLISHER_NAME: &str = "latency_pub";

/// One run of the benchmark.
#[derive(Debug, Clone, PartialEq)]
pub struct LatencyConfig {
    /// The DDS side (domain, topic, interfaces); the node name is set per role.
    pub dds: DdsConfig,
    /// Measured samples.
    pub count: u64,
    /// Publishing rate, samples per second (> 0).
    pub rate_hz: f64,
    /// Warm-up before the first measured sample.
    pub warmup: Duration,
    /// The receiver gives up this long after the last sample should have been sent.
    pub grace: Duration,
}

impl Default for LatencyConfig {
    fn default() -> Self {
        LatencyConfig {
            dds: DdsConfig::default(),
            count: 1000,
            rate_hz: 100.0,
            warmup: Duration::from_secs(2),
            grace: Duration::from_secs(5),
        }
    }
}

impl LatencyConfig {
    fn validate(&self) -> Result<(), DriverError> {
        if self.count == 0 {
            return Err(DriverError::Config {
                what: "latency: count must be at least 1".into(),
            });
        }
        if !(self.rate_hz > 0.0 && self.rate_hz.is_finite()) {
            return Err(DriverError::Config {
                what: format!("latency: rate {} Hz must be positive", self.rate_hz),
            });
        }
        Ok(())
    }

    fn period(&self) -> Duration {
        Duration::from_secs_f64(1.0 / self.rate_hz)
    }
}

/// What the receiver measured. Latencies in microseconds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LatencyReport {
    /// Measured samples the publisher sent (`count`).
    pub expected: u64,
    /// Distinct measured samples that arrived.
    pub received: u64,
    /// Samples that arrived more than once (counted once in `received`).
    pub duplicates: u64,
    /// Samples that arrived after a sample with a higher `seq`.
    pub reordered: u64,
    pub min_us: f64,
    pub median_us: f64,
    pub p99_us: f64,
    pub max_us: f64,
    pub mean_us: f64,
}

/// Nanoseconds since the Unix epoch on the kernel's real-time clock.
pub fn unix_nanos() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

/// The `q` quantile (0..=1) of sorted values, nearest rank; `None` when empty.
pub fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let q = q.clamp(0.0, 1.0);
    let rank = (q * sorted.len() as f64).ceil() as usize;
    sorted
        .get(rank.saturating_sub(1).min(sorted.len() - 1))
        .copied()
}

/// A sample shaped like a real agent's state in a three-robot team (claim, acks, done bits).
fn sample(seq: u64, stamp: u64) -> PeerState {
    PeerState {
        from: PUBLISHER_NAME.into(),
        kind: PeerState::KIND_ROBOT,
        tree_hash: 0x5eed_1a7e_0c1e_0001,
        seq,
        stamp,
        seen: vec![
            Ack {
                agent: "robot2".into(),
                seq: seq.saturating_sub(1),
                incarnation: 1,
            },
            Ack {
                agent: "robot3".into(),
                seq: seq.saturating_sub(2),
                incarnation: 1,
            },
        ],
        claim: vec![ClaimMsg {
            node: 3,
            potential: 0.75,
            seq,
        }],
        working: vec![2],
        done: vec![0b1011],
        skills: Vec::new(),
        incarnation: 1,
        // Its own grant and another robot's, as in a three-robot team.
        grants: vec![
            GrantMsg {
                holder: PUBLISHER_NAME.into(),
                incarnation: 1,
                node: 2,
                seq: seq.saturating_sub(3),
            },
            GrantMsg {
                holder: "robot2".into(),
                incarnation: 1,
                node: 5,
                seq: seq.saturating_sub(1),
            },
        ],
        // A time-aware robot tells its plan: one duration per behavior it can do.
        plan: (0..6)
            .map(|node| PlannedDuration { node, seconds: 7.5 })
            .collect(),
    }
}

/// Publish `warmup` of seq-0 samples, then `count` stamped samples at `rate_hz`. Returns how
/// many measured samples the writer accepted (a full send window drops one; see [`DdsTransport`]).
pub fn publish(cfg: &LatencyConfig) -> Result<u64, DriverError> {
    cfg.validate()?;
    let mut dds = cfg.dds.clone();
    dds.node_name = PUBLISHER_NAME.into();
    let mut t = DdsTransport::new(&dds)?;
    let period = cfg.period();
    let start = Instant::now();
    let mut next = start;
    while start.elapsed() < cfg.warmup {
        t.publish_state(sample(0, unix_nanos()))?;
        next += period;
        sleep_until(next);
    }
    let before = t.stats();
    for seq in 1..=cfg.count {
        t.publish_state(sample(seq, unix_nanos()))?;
        next += period;
        sleep_until(next);
    }
    let after = t.stats();
    // Stay a moment so the reliable writer can repair the last samples.
    std::thread::sleep(Duration::from_millis(500));
    Ok(after.published - before.published)
}

fn sleep_until(t: Instant) {
    let now = Instant::now();
    if t > now {
        std::thread::sleep(t - now);
    }
}

/// Take samples until the last measured one arrived or the run is over, and summarise.
/// `ready` is called once the reader exists (the caller starts the publisher then).
pub fn receive(cfg: &LatencyConfig, ready: &mut dyn FnMut()) -> Result<LatencyReport, DriverError> {
    cfg.validate()?;
    let mut dds = cfg.dds.clone();
    dds.node_name = "latency_sub".into();
    let mut t = DdsTransport::new(&dds)?;
    ready();
    let run = cfg.warmup + cfg.period().mul_f64(cfg.count as f64);
    // The publisher may start a little later than `ready`: allow a warm-up's worth of slack.
    let deadline = Instant::now() + run + cfg.warmup + cfg.grace;
    let mut seen = vec![false; cfg.count as usize + 1];
    let mut lat_us = Vec::with_capacity(cfg.count as usize);
    let (mut duplicates, mut reordered, mut highest) = (0u64, 0u64, 0u64);
    while Instant::now() < deadline && !seen[cfg.count as usize] {
        let batch = t.drain_states();
        let now = unix_nanos();
        for s in batch {
            if s.from != PUBLISHER_NAME || s.seq == 0 || s.seq > cfg.count {
                continue;
            }
            let i = s.seq as usize;
            if seen[i] {
                duplicates += 1;
                continue;
            }
            seen[i] = true;
            if s.seq < highest {
                reordered += 1;
            }
            highest = highest.max(s.seq);
            lat_us.push(now.saturating_sub(s.stamp) as f64 / 1000.0);
        }
        // Poll fast: the poll interval adds to the measured latency (at most 50 µs here).
        std::thread::sleep(Duration::from_micros(50));
    }
    lat_us.sort_by(f64::total_cmp);
    let q = |x| quantile(&lat_us, x).unwrap_or(f64::NAN);
    let mean = if lat_us.is_empty() {
        f64::NAN
    } else {
        lat_us.iter().sum::<f64>() / lat_us.len() as f64
    };
    Ok(LatencyReport {
        expected: cfg.count,
        received: lat_us.len() as u64,
        duplicates,
        reordered,
        min_us: q(0.0),
        median_us: q(0.5),
        p99_us: q(0.99),
        max_us: q(1.0),
        mean_us: mean,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_by_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(quantile(&v, 0.5), Some(50.0));
        assert_eq!(quantile(&v, 0.99), Some(99.0));
        assert_eq!(quantile(&v, 1.0), Some(100.0));
        assert_eq!(quantile(&v, 0.0), Some(1.0));
        assert_eq!(quantile(&[7.0], 0.99), Some(7.0));
        assert_eq!(quantile(&[], 0.5), None);
    }

    #[test]
    fn bad_configs_are_refused() {
        let zero = LatencyConfig {
            count: 0,
            ..LatencyConfig::default()
        };
        assert!(matches!(publish(&zero), Err(DriverError::Config { .. })));
        let slow = LatencyConfig {
            rate_hz: 0.0,
            ..LatencyConfig::default()
        };
        assert!(matches!(
            receive(&slow, &mut || {}),
            Err(DriverError::Config { .. })
        ));
    }
}
