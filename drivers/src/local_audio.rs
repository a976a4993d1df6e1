//! [`LocalAudioSpeech`]: a robot's dialogues on the computer's own sound card, for a lab
//! without the robot's speech topics: `espeak-ng` speaks each line through the default audio
//! output, and `pocketsphinx_continuous` listens on the default microphone with a small JSGF
//! grammar of answers (yes, no, sure, ...); each hypothesis it prints is one utterance.
//!
//! Speaking does not block the member loop: lines are spoken one after the other by a thread
//! of their own. What the recogniser hears while the robot speaks, and for a moment after
//! ([`ECHO_GUARD`]), is dropped: it is the robot's own voice.
//!
//! Both commands can be replaced ([`AudioCommands`]); the tests speak into WAV files and feed
//! the recogniser a recorded answer, since this machine has no sound card.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use teamtree_hal::{HalError, Speech, Time as HalTime, Utterance};

/// After the robot stops speaking, what the recogniser reports for this long is dropped.
pub const ECHO_GUARD: Duration = Duration::from_millis(300);

/// How the device speaks and listens.
#[derive(Debug, Clone, PartialEq)]
pub struct AudioCommands {
    /// The speaker: run with the line as its last argument, once per line (default
    /// `espeak-ng`, which plays through the default output).
    pub say: Vec<String>,
    /// The recogniser: runs for as long as the device lives; every non-empty line it prints on
    /// standard output is an utterance. `{grammar}` is replaced by the grammar file's path.
    pub listen: Vec<String>,
}

impl Default for AudioCommands {
    fn default() -> AudioCommands {
        let s = |x: &[&str]| x.iter().map(|a| a.to_string()).collect();
        AudioCommands {
            say: s(&["espeak-ng"]),
            listen: s(&[
                "pocketsphinx_continuous",
                "-inmic",
                "yes",
                "-jsgf",
                "{grammar}",
                "-logfn",
                "/dev/null",
            ]),
        }
    }
}

fn device(reason: String) -> HalError {
    HalError::Device {
        device: "local audio".into(),
        reason,
    }
}

/// Until when what is heard is the robot's own voice.
type Speaking = Arc<Mutex<Option<Instant>>>;

pub struct LocalAudioSpeech {
    lines: Sender<String>,
    heard: Mutex<Receiver<(Instant, String)>>,
    recogniser: Mutex<Child>,
    speaking: Speaking,
    epoch: Instant,
}

impl LocalAudioSpeech {
    /// Open the sound card with the default commands; the grammar is written under `dir`.
    pub fn open(dir: &Path) -> Result<LocalAudioSpeech, HalError> {
        LocalAudioSpeech::with_commands(dir, &AudioCommands::default())
    }

    pub fn with_commands(dir: &Path, cmds: &AudioCommands) -> Result<LocalAudioSpeech, HalError> {
        let grammar = write_grammar(dir)?;
        let (Some(say), Some(listen)) = (cmds.say.first(), cmds.listen.first()) else {
            return Err(device(
                "the speak and listen commands must not be empty".into(),
            ));
        };
        let args: Vec<String> = cmds.listen[1..]
            .iter()
            .map(|a| a.replace("{grammar}", &grammar.display().to_string()))
            .collect();
        let mut child = Command::new(listen)
            .args(&args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .map_err(|e| {
                device(format!(
                    "cannot start the recogniser {listen} ({e}): install pocketsphinx and \
                     pocketsphinx-en-us (scripts/setup does)"
                ))
            })?;
        let out = child
            .stdout
            .take()
            .ok_or_else(|| device("the recogniser has no output".into()))?;
        let (heard_tx, heard_rx) = channel();
        std::thread::spawn(move || {
            for line in BufReader::new(out).lines().map_while(Result::ok) {
                if heard_tx.send((Instant::now(), line)).is_err() {
                    break;
                }
            }
        });
        let speaking: Speaking = Arc::new(Mutex::new(None));
        let lines = spawn_speaker(say.clone(), cmds.say[1..].to_vec(), speaking.clone());
        Ok(LocalAudioSpeech {
            lines,
            heard: Mutex::new(heard_rx),
            recogniser: Mutex::new(child),
            speaking,
            epoch: Instant::now(),
        })
    }

    /// Whether `at` falls while the robot spoke (or within [`ECHO_GUARD`] after).
    fn own_voice(&self, at: Instant) -> bool {
        let g = self.speaking.lock().unwrap_or_else(|p| p.into_inner());
        g.is_some_and(|until| at <= until + ECHO_GUARD)
    }

    fn recogniser_gone(&self) -> Option<String> {
        let mut c = self.recogniser.lock().unwrap_or_else(|p| p.into_inner());
        match c.try_wait() {
            Ok(Some(status)) => Some(format!("the recogniser stopped ({status})")),
            Ok(None) => None,
            Err(e) => Some(format!("the recogniser: {e}")),
        }
    }
}

fn write_grammar(dir: &Path) -> Result<PathBuf, HalError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| device(format!("cannot create {}: {e}", dir.display())))?;
    let path = dir.join("answers.gram");
    std::fs::write(&path, teamtree_hal::answer_grammar())
        .map_err(|e| device(format!("cannot write {}: {e}", path.display())))?;
    Ok(path)
}

/// A thread that speaks the lines sent to it one after the other, marking the time it speaks.
fn spawn_speaker(cmd: String, args: Vec<String>, speaking: Speaking) -> Sender<String> {
    let (tx, rx) = channel::<String>();
    std::thread::spawn(move || {
        for text in rx {
            let mark = |until: Instant| {
                *speaking.lock().unwrap_or_else(|p| p.into_inner()) = Some(until);
            };
            // Until it is done, count the whole next minute as speaking.
            mark(Instant::now() + Duration::from_secs(60));
            match Command::new(&cmd).args(&args).arg(&text).output() {
                Ok(o) if o.status.success() => {}
                Ok(o) => tracing::warn!(
                    "{cmd} failed on \"{text}\": {}",
                    String::from_utf8_lossy(&o.stderr).trim()
                ),
                Err(e) => tracing::warn!("cannot run {cmd} ({e}): install espeak-ng"),
            }
            mark(Instant::now());
        }
    });
    tx
}

impl Speech for LocalAudioSpeech {
    fn say(&self, text: &str) -> Result<(), HalError> {
        self.lines
            .send(text.to_string())
            .map_err(|_| device("the speaker thread has stopped".into()))
    }

    fn listen(&self, timeout: Duration) -> Result<Option<Utterance>, HalError> {
        let deadline = Instant::now() + timeout;
        let rx = self.heard.lock().unwrap_or_else(|p| p.into_inner());
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            let got = if left.is_zero() {
                rx.try_recv().map_err(|_| RecvTimeoutError::Timeout)
            } else {
                rx.recv_timeout(left)
            };
            match got {
                Ok((at, line)) => {
                    let text = line.trim().to_string();
                    if text.is_empty() || self.own_voice(at) {
                        continue;
                    }
                    return Ok(Some(Utterance {
                        stamp: HalTime(self.epoch.elapsed().as_nanos() as u64),
                        text,
                        confidence: 1.0,
                    }));
                }
                Err(RecvTimeoutError::Timeout) => return Ok(None),
                Err(RecvTimeoutError::Disconnected) => {
                    let why = self
                        .recogniser_gone()
                        .unwrap_or_else(|| "the recogniser closed its output".into());
                    return Err(device(why));
                }
            }
        }
    }
}

impl Drop for LocalAudioSpeech {
    fn drop(&mut self) {
        let mut c = self.recogniser.lock().unwrap_or_else(|p| p.into_inner());
        let _ = c.kill();
        let _ = c.wait();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn have(tool: &str) -> bool {
        Command::new("sh")
            .arg("-c")
            .arg(format!("command -v {tool}"))
            .output()
            .is_ok_and(|o| o.status.success())
    }

    /// The robot speaks into WAV files and the recogniser hears a recorded "yes" (this machine
    /// has no sound card): the real espeak-ng and pocketsphinx, the device's own plumbing.
    #[test]
    fn speaks_each_line_and_hears_a_recorded_answer() {
        let tools = ["espeak-ng", "sox", "pocketsphinx_continuous"];
        if let Some(missing) = tools.iter().find(|t| !have(t)) {
            eprintln!("skipped: {missing} is not installed (scripts/setup installs it)");
            return;
        }
        let dir = std::env::temp_dir().join(format!("teamtree-audio-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let answer = dir.join("answer.wav");
        let ok = Command::new("sh")
            .arg("-c")
            .arg(format!(
                "espeak-ng -w {0}/raw.wav yes && sox {0}/raw.wav -r 16000 -c 1 -b 16 {1}",
                dir.display(),
                answer.display()
            ))
            .status()
            .is_ok_and(|s| s.success());
        assert!(ok, "could not record the answer");
        let said = dir.join("said.wav");
        let cmds = AudioCommands {
            say: vec!["espeak-ng".into(), "-w".into(), said.display().to_string()],
            listen: vec![
                "sh".into(),
                "-c".into(),
                // The answer comes a second after the robot has asked.
                format!(
                    "sleep 1; pocketsphinx_continuous -infile {} -jsgf {{grammar}} -logfn /dev/null; sleep 30",
                    answer.display()
                ),
            ],
        };
        let speech = LocalAudioSpeech::with_commands(&dir, &cmds).expect("opens");
        speech.say("Should I grab the cup?").expect("says");
        let heard = speech
            .listen(Duration::from_secs(30))
            .expect("listens")
            .map(|u| u.text);
        assert_eq!(heard.as_deref(), Some("yes"));
        let spoken = std::fs::metadata(&said).map(|m| m.len()).unwrap_or(0);
        assert!(spoken > 1000, "the question was spoken into {said:?}");
        assert_eq!(speech.listen(Duration::ZERO).expect("listens"), None);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_missing_recogniser_is_named() {
        let cmds = AudioCommands {
            say: vec!["true".into()],
            listen: vec!["teamtree-no-such-recogniser".into()],
        };
        let e = LocalAudioSpeech::with_commands(&std::env::temp_dir(), &cmds)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(
            e.contains("teamtree-no-such-recogniser") && e.contains("pocketsphinx"),
            "{e}"
        );
    }
}
