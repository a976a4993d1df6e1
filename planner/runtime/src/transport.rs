//! How peer state travels. The runtime only needs [`Transport`]; the in-process network here is
//! for tests and `teamtree simulate` (with delay, reordering and loss), and the ROS 2 transport
//! in `drivers/` implements the same trait.

use std::collections::{BTreeMap, BinaryHeap};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use teamtree_hal::{Clock, Time};

use crate::{AgentId, PeerMessage, Rng, RuntimeError};

/// Publish this agent's state to every peer and collect what peers published.
/// Delivery may be late, out of order, duplicated or never: the runtime copes.
pub trait Transport: Send {
    fn publish(&mut self, msg: &PeerMessage) -> Result<(), RuntimeError>;
    /// Everything that has arrived since the last call, without blocking.
    fn drain(&mut self) -> Result<Vec<PeerMessage>, RuntimeError>;
}

/// Link behaviour of the in-process network.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkConfig {
    pub delay_min: Duration,
    pub delay_max: Duration,
    /// Probability that one message to one receiver is lost.
    pub loss: f64,
    /// Probability that one message to one receiver arrives twice (each copy with its own
    /// delay).
    pub duplicate: f64,
}

impl Default for LinkConfig {
    fn default() -> Self {
        LinkConfig {
            delay_min: Duration::from_millis(1),
            delay_max: Duration::from_millis(20),
            loss: 0.0,
            duplicate: 0.0,
        }
    }
}

#[derive(Debug, PartialEq, Eq, PartialOrd, Ord)]
struct Pending {
    // BinaryHeap is a max-heap: store the negated key via Reverse ordering below.
    at: std::cmp::Reverse<(Time, u64)>,
    idx: usize,
}

struct Net {
    link: LinkConfig,
    rng: Rng,
    counter: u64,
    store: Vec<Option<PeerMessage>>,
    queues: BTreeMap<AgentId, BinaryHeap<Pending>>,
    /// Endpoints cut off from the network (a killed agent, a broken cable).
    down: std::collections::BTreeSet<AgentId>,
    /// Directed links that carry nothing (from, to): a partition, a one-way cut.
    cut: std::collections::BTreeSet<(AgentId, AgentId)>,
    sent: u64,
    delivered: u64,
    lost: u64,
}

/// An in-process network: every endpoint receives every other endpoint's messages after a
/// random delay (so they may arrive out of order), or not at all with probability `loss`.
/// Deterministic for a given seed and call order.
#[derive(Clone)]
pub struct InProcNetwork {
    net: Arc<Mutex<Net>>,
    clock: Arc<dyn Clock>,
}

impl InProcNetwork {
    pub fn new(link: LinkConfig, seed: u64, clock: Arc<dyn Clock>) -> InProcNetwork {
        let net = Net {
            link,
            rng: Rng::new(seed ^ 0x006e_6574_776f_726b),
            counter: 0,
            store: Vec::new(),
            queues: BTreeMap::new(),
            down: Default::default(),
            cut: Default::default(),
            sent: 0,
            delivered: 0,
            lost: 0,
        };
        InProcNetwork {
            net: Arc::new(Mutex::new(net)),
            clock,
        }
    }

    pub fn endpoint(&self, id: &AgentId) -> InProcTransport {
        self.lock().queues.entry(id.clone()).or_default();
        InProcTransport {
            id: id.clone(),
            network: self.clone(),
        }
    }

    /// Cut (`true`) or restore an endpoint: nothing in or out while cut.
    pub fn set_down(&self, id: &AgentId, down: bool) {
        let mut n = self.lock();
        if down {
            n.down.insert(id.clone());
        } else {
            n.down.remove(id);
        }
    }

    /// Cut (`true`) or restore the link from `from` to `to` only: messages sent on it while
    /// cut are lost (those already under way still arrive).
    pub fn set_link_cut(&self, from: &AgentId, to: &AgentId, cut: bool) {
        let mut n = self.lock();
        let key = (from.clone(), to.clone());
        if cut {
            n.cut.insert(key);
        } else {
            n.cut.remove(&key);
        }
    }

    /// (messages published, deliveries made, deliveries lost)
    pub fn stats(&self) -> (u64, u64, u64) {
        let n = self.lock();
        (n.sent, n.delivered, n.lost)
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Net> {
        self.net.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// One agent's end of an [`InProcNetwork`].
pub struct InProcTransport {
    id: AgentId,
    network: InProcNetwork,
}

impl Transport for InProcTransport {
    fn publish(&mut self, msg: &PeerMessage) -> Result<(), RuntimeError> {
        let now = self.network.clock.now();
        let mut guard = self.network.lock();
        let n = &mut *guard;
        if n.down.contains(&self.id) {
            return Ok(());
        }
        n.sent += 1;
        let receivers: Vec<AgentId> = n
            .queues
            .keys()
            .filter(|k| **k != self.id)
            .cloned()
            .collect();
        let idx = n.store.len();
        let mut any = false;
        for r in receivers {
            if n.rng.chance(n.link.loss) || n.cut.contains(&(self.id.clone(), r.clone())) {
                n.lost += 1;
                continue;
            }
            let copies = if n.rng.chance(n.link.duplicate) { 2 } else { 1 };
            for _ in 0..copies {
                let span = n.link.delay_max.saturating_sub(n.link.delay_min).as_nanos() as f64;
                let delay = n.link.delay_min + Duration::from_nanos((span * n.rng.f64()) as u64);
                n.counter += 1;
                let key = (now + delay, n.counter);
                if let Some(q) = n.queues.get_mut(&r) {
                    q.push(Pending {
                        at: std::cmp::Reverse(key),
                        idx,
                    });
                    any = true;
                }
            }
        }
        n.store.push(any.then(|| msg.clone()));
        Ok(())
    }

    fn drain(&mut self) -> Result<Vec<PeerMessage>, RuntimeError> {
        let now = self.network.clock.now();
        let mut guard = self.network.lock();
        let n = &mut *guard;
        let down = n.down.contains(&self.id);
        let mut out = Vec::new();
        let Some(q) = n.queues.get_mut(&self.id) else {
            return Ok(out);
        };
        while q.peek().is_some_and(|p| p.at.0 .0 <= now) {
            let Some(p) = q.pop() else { break };
            if down {
                continue;
            }
            if let Some(Some(m)) = n.store.get(p.idx) {
                out.push(m.clone());
            }
        }
        n.delivered += out.len() as u64;
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::AgentKind;
    use teamtree_hal::SimClock;

    fn msg(from: &str, seq: u64) -> PeerMessage {
        PeerMessage {
            from: AgentId::new(from),
            kind: AgentKind::Robot,
            tree_hash: 1,
            incarnation: 1,
            seq,
            stamp: 0,
            seen: vec![],
            claim: None,
            working: None,
            done: vec![],
            skills: vec![],
            grants: vec![],
            plan: Vec::new(),
        }
    }

    #[test]
    fn delivers_after_delay_to_others_only() {
        let clock = SimClock::new();
        let link = LinkConfig {
            delay_min: Duration::from_millis(10),
            delay_max: Duration::from_millis(10),
            loss: 0.0,
            duplicate: 0.0,
        };
        let net = InProcNetwork::new(link, 1, Arc::new(clock.clone()));
        let mut a = net.endpoint(&AgentId::new("a"));
        let mut b = net.endpoint(&AgentId::new("b"));
        a.publish(&msg("a", 1)).expect("in-proc publish");
        assert!(b.drain().expect("drain").is_empty(), "not before the delay");
        clock.advance(Duration::from_millis(10));
        let got = b.drain().expect("drain");
        assert_eq!(got.iter().map(|m| m.seq).collect::<Vec<_>>(), vec![1]);
        assert!(
            a.drain().expect("drain").is_empty(),
            "no echo to the sender"
        );
    }

    #[test]
    fn loss_and_reordering_happen_at_the_configured_rate() {
        let clock = SimClock::new();
        let link = LinkConfig {
            delay_min: Duration::from_millis(1),
            delay_max: Duration::from_millis(50),
            loss: 0.3,
            duplicate: 0.0,
        };
        let net = InProcNetwork::new(link, 42, Arc::new(clock.clone()));
        let mut a = net.endpoint(&AgentId::new("a"));
        let mut b = net.endpoint(&AgentId::new("b"));
        for s in 0..2000 {
            a.publish(&msg("a", s)).expect("publish");
            clock.advance(Duration::from_millis(1));
        }
        clock.advance(Duration::from_secs(1));
        let got: Vec<u64> = b.drain().expect("drain").iter().map(|m| m.seq).collect();
        let rate = 1.0 - got.len() as f64 / 2000.0;
        assert!((0.25..0.35).contains(&rate), "loss {rate}");
        assert!(got.windows(2).any(|w| w[1] < w[0]), "random delays reorder");
    }

    #[test]
    fn a_one_way_cut_stops_one_direction_and_duplicates_arrive_twice() {
        let clock = SimClock::new();
        let link = LinkConfig {
            duplicate: 1.0,
            ..LinkConfig::default()
        };
        let net = InProcNetwork::new(link, 5, Arc::new(clock.clone()));
        let (ia, ib) = (AgentId::new("a"), AgentId::new("b"));
        let mut a = net.endpoint(&ia);
        let mut b = net.endpoint(&ib);
        net.set_link_cut(&ia, &ib, true);
        a.publish(&msg("a", 1)).expect("publish");
        b.publish(&msg("b", 1)).expect("publish");
        clock.advance(Duration::from_secs(1));
        assert!(b.drain().expect("drain").is_empty(), "a -> b is cut");
        assert_eq!(a.drain().expect("drain").len(), 2, "b -> a, duplicated");
        net.set_link_cut(&ia, &ib, false);
        a.publish(&msg("a", 2)).expect("publish");
        clock.advance(Duration::from_secs(1));
        assert_eq!(b.drain().expect("drain").len(), 2, "healed");
    }

    #[test]
    fn a_cut_endpoint_neither_sends_nor_receives() {
        let clock = SimClock::new();
        let net = InProcNetwork::new(LinkConfig::default(), 3, Arc::new(clock.clone()));
        let mut a = net.endpoint(&AgentId::new("a"));
        let mut b = net.endpoint(&AgentId::new("b"));
        net.set_down(&AgentId::new("a"), true);
        a.publish(&msg("a", 1)).expect("publish");
        b.publish(&msg("b", 1)).expect("publish");
        clock.advance(Duration::from_secs(1));
        assert!(b.drain().expect("drain").is_empty());
        assert!(a.drain().expect("drain").is_empty());
    }
}
