//! Speech over ROS 2: [`RosSpeech`] implements the HAL [`Speech`]: `say` publishes a
//! sound_play/SoundRequest (sound SAY, command PLAY_ONCE) on `/robotsound`; `listen` takes the
//! next std_msgs/String from a speech recogniser (default `/recognizer/output`, as pocketsphinx
//! nodes publish it). Topic names are configurable.

use std::sync::Mutex;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use ros2_client::qos::{Durability, History};
use ros2_client::{Node, Publisher, QosProfile, Subscription};
use serde::{Deserialize, Serialize};
use teamtree_hal::{HalError, Speech, Time as HalTime, Utterance};

use crate::camera::{publish_on, subscribe};
use crate::node::{open_node, RosLink};
use crate::DriverError;

/// sound_play/SoundRequest.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SoundRequest {
    pub sound: i8,
    pub command: i8,
    pub volume: f32,
    pub arg: String,
    pub arg2: String,
}

impl SoundRequest {
    pub const SAY: i8 = -3;
    pub const PLAY_ONCE: i8 = 1;

    /// Say `text` once at `volume` (0..1).
    pub fn say(text: &str, volume: f32) -> SoundRequest {
        SoundRequest {
            sound: SoundRequest::SAY,
            command: SoundRequest::PLAY_ONCE,
            volume,
            arg: text.to_string(),
            arg2: String::new(),
        }
    }
}

/// std_msgs/String.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StringMsg {
    pub data: String,
}

/// Where speech goes and comes from (ROS names).
#[derive(Debug, Clone, PartialEq)]
pub struct SpeechTopics {
    pub say: String,
    pub listen: String,
    /// sound_play volume 0..1.
    pub volume: f32,
}

impl Default for SpeechTopics {
    fn default() -> Self {
        SpeechTopics {
            say: "/robotsound".into(),
            listen: "/recognizer/output".into(),
            volume: 1.0,
        }
    }
}

/// Reliable, volatile, keep-last 10 (rclcpp's default).
pub fn speech_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(ros2_client::qos::WhenFull::Fail)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// Speech through sound_play and a recogniser (see the module doc).
pub struct RosSpeech {
    name: String,
    volume: f32,
    say: Mutex<Publisher<SoundRequest>>,
    heard: Mutex<Subscription<StringMsg>>,
    _node: Node,
    _context: ros2_client::Context,
}

impl RosSpeech {
    pub fn new(topics: &SpeechTopics, link: &RosLink) -> Result<RosSpeech, DriverError> {
        if !(0.0..=1.0).contains(&topics.volume) {
            return Err(DriverError::Config {
                what: format!("speech volume {} is outside 0..1", topics.volume),
            });
        }
        let (context, mut node) = open_node(link)?;
        let qos = speech_qos();
        let say = publish_on(&mut node, &topics.say, "sound_play", "SoundRequest", &qos)?;
        let heard = subscribe(&mut node, &topics.listen, "std_msgs", "String", &qos)?;
        Ok(RosSpeech {
            name: link.node_name.clone(),
            volume: topics.volume,
            say: Mutex::new(say),
            heard: Mutex::new(heard),
            _node: node,
            _context: context,
        })
    }

    fn poisoned(&self) -> HalError {
        HalError::Connection {
            endpoint: self.name.clone(),
            reason: "lock poisoned".into(),
        }
    }
}

/// The other end of [`RosSpeech`]: someone beside the robot (a simulated person on the twin, a
/// test) who hears what robots say on the sound_play topic and answers on the recogniser's.
pub struct RosListener {
    name: String,
    heard: Mutex<Subscription<SoundRequest>>,
    answer: Mutex<Publisher<StringMsg>>,
    _node: Node,
    _context: ros2_client::Context,
}

impl RosListener {
    pub fn new(topics: &SpeechTopics, link: &RosLink) -> Result<RosListener, DriverError> {
        let (context, mut node) = open_node(link)?;
        let qos = speech_qos();
        let heard = subscribe(&mut node, &topics.say, "sound_play", "SoundRequest", &qos)?;
        let answer = publish_on(&mut node, &topics.listen, "std_msgs", "String", &qos)?;
        Ok(RosListener {
            name: link.node_name.clone(),
            heard: Mutex::new(heard),
            answer: Mutex::new(answer),
            _node: node,
            _context: context,
        })
    }

    fn poisoned(&self) -> HalError {
        HalError::Connection {
            endpoint: self.name.clone(),
            reason: "lock poisoned".into(),
        }
    }

    /// Every sentence robots said since the last call (SAY requests only), in order.
    pub fn heard(&self) -> Result<Vec<String>, HalError> {
        let s = self.heard.lock().map_err(|_| self.poisoned())?;
        let mut out = Vec::new();
        loop {
            match s.take() {
                Ok(Some((m, _))) if m.sound == SoundRequest::SAY => out.push(m.arg),
                Ok(Some(_)) => {}
                Ok(None) => return Ok(out),
                Err(e) => tracing::warn!("sound request rejected: {e}"),
            }
        }
    }

    /// Say `text` to the robots' recogniser.
    pub fn answer(&self, text: &str) -> Result<(), HalError> {
        let p = self.answer.lock().map_err(|_| self.poisoned())?;
        p.publish(StringMsg { data: text.into() })
            .map_err(|e| HalError::Connection {
                endpoint: self.name.clone(),
                reason: format!("publishing an answer: {e}"),
            })
    }
}

impl Speech for RosSpeech {
    fn say(&self, text: &str) -> Result<(), HalError> {
        let p = self.say.lock().map_err(|_| self.poisoned())?;
        p.publish(SoundRequest::say(text, self.volume))
            .map_err(|e| HalError::Connection {
                endpoint: self.name.clone(),
                reason: format!("publishing a SoundRequest: {e}"),
            })
    }

    fn listen(&self, timeout: Duration) -> Result<Option<Utterance>, HalError> {
        let start = Instant::now();
        loop {
            {
                let s = self.heard.lock().map_err(|_| self.poisoned())?;
                match s.take() {
                    Ok(Some((m, _))) => {
                        let now = SystemTime::now()
                            .duration_since(UNIX_EPOCH)
                            .map(|d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
                            .unwrap_or(0);
                        let text = m.data.trim().to_string();
                        if !text.is_empty() {
                            // A plain String carries no confidence: the recogniser already
                            // decided, so it counts as certain.
                            return Ok(Some(Utterance {
                                stamp: HalTime(now),
                                text,
                                confidence: 1.0,
                            }));
                        }
                    }
                    Ok(None) => {}
                    Err(e) => tracing::warn!("recogniser message rejected: {e}"),
                }
            }
            if start.elapsed() >= timeout {
                return Ok(None);
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }
}

/// Speech on a terminal: `say` hands the sentence to a printer (the agent prints it as one of
/// its lines), `listen` returns the next line typed on standard input (read by a thread of its
/// own, so listening never blocks the loop for longer than asked).
pub struct ConsoleSpeech {
    print: Box<dyn Fn(&str) + Send + Sync>,
    lines: Mutex<std::sync::mpsc::Receiver<String>>,
    epoch: Instant,
}

impl ConsoleSpeech {
    pub fn stdin(print: Box<dyn Fn(&str) + Send + Sync>) -> ConsoleSpeech {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            use std::io::BufRead;
            for line in std::io::stdin().lock().lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        ConsoleSpeech {
            print,
            lines: Mutex::new(rx),
            epoch: Instant::now(),
        }
    }
}

impl Speech for ConsoleSpeech {
    fn say(&self, text: &str) -> Result<(), HalError> {
        (self.print)(text);
        Ok(())
    }
    fn listen(&self, timeout: Duration) -> Result<Option<Utterance>, HalError> {
        let rx = self.lines.lock().unwrap_or_else(|p| p.into_inner());
        let got = if timeout.is_zero() {
            rx.try_recv().ok()
        } else {
            rx.recv_timeout(timeout).ok()
        };
        Ok(got
            .map(|t| t.trim().to_string())
            .filter(|t| !t.is_empty())
            .map(|text| Utterance {
                stamp: HalTime(self.epoch.elapsed().as_nanos() as u64),
                text,
                confidence: 1.0,
            }))
    }
}
