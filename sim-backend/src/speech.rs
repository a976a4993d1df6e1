//! The twin's speech: a [`SpeechRoom`] where the robot talks to simulated people through the
//! HAL [`Speech`] trait ([`SimSpeech`]), and the people answer by policy
//! ([`SpeechRoom::person_says`]).
//!
//! Two modes:
//! - [`SpeechMode::Text`]: utterances are passed as text (tests, CI, fast runs).
//! - [`SpeechMode::Audio`]: every utterance is spoken by `espeak-ng` into a WAV file in the
//!   given folder, and what the robot hears is what `pocketsphinx_continuous` transcribes from
//!   the person's WAV (resampled to 16 kHz mono by `sox`) with a small JSGF grammar of answers.
//!   Recognition can fail or mishear; the dialogue then re-asks, as it would on the robot.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use teamtree_hal::{Clock, HalError, SimClock, Speech, Time, Utterance};

#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum SpeechMode {
    #[default]
    Text,
    /// espeak-ng speaks into WAVs under this folder; pocketsphinx hears.
    Audio(PathBuf),
}

/// One utterance in the room.
#[derive(Debug, Clone, PartialEq)]
pub struct Said {
    pub at: Time,
    pub speaker: String,
    /// What was meant.
    pub text: String,
    /// What the robot heard (people's utterances; the transcript in audio mode).
    pub heard: Option<String>,
    /// The WAV in audio mode.
    pub wav: Option<PathBuf>,
}

struct Inner {
    log: Vec<Said>,
    /// People's utterances the robot has not listened to yet.
    pending: VecDeque<Utterance>,
}

/// The room the robot and the simulated people talk in (see the module doc).
pub struct SpeechRoom {
    clock: SimClock,
    mode: SpeechMode,
    robot: String,
    inner: Mutex<Inner>,
}

fn device(reason: String) -> HalError {
    HalError::Device {
        device: "speech".into(),
        reason,
    }
}

fn run_tool(cmd: &mut Command, tool: &str, package: &str) -> Result<String, HalError> {
    let out = cmd.output().map_err(|e| {
        device(format!(
            "cannot run {tool} ({e}): install the Debian package {package} (scripts/setup does)"
        ))
    })?;
    if !out.status.success() {
        return Err(device(format!(
            "{tool} failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    Ok(String::from_utf8_lossy(&out.stdout).trim().to_string())
}

impl SpeechRoom {
    /// A room on the twin's clock; `robot` is the name the robot's utterances are logged under.
    /// Audio mode creates its folder and writes the recogniser's grammar there.
    pub fn new(
        clock: SimClock,
        mode: SpeechMode,
        robot: &str,
    ) -> Result<Arc<SpeechRoom>, HalError> {
        if let SpeechMode::Audio(dir) = &mode {
            std::fs::create_dir_all(dir)
                .map_err(|e| device(format!("cannot create {}: {e}", dir.display())))?;
            let path = dir.join("answers.gram");
            std::fs::write(&path, teamtree_hal::answer_grammar())
                .map_err(|e| device(format!("cannot write {}: {e}", path.display())))?;
        }
        Ok(Arc::new(SpeechRoom {
            clock,
            mode,
            robot: robot.to_string(),
            inner: Mutex::new(Inner {
                log: Vec::new(),
                pending: VecDeque::new(),
            }),
        }))
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The robot's side, as a HAL device.
    pub fn robot_speech(self: &Arc<SpeechRoom>) -> SimSpeech {
        let name = self.robot.clone();
        self.speech_as(&name)
    }

    /// A robot speech device whose utterances are logged under `name` (one per arm agent).
    pub fn speech_as(self: &Arc<SpeechRoom>, name: &str) -> SimSpeech {
        SimSpeech {
            room: self.clone(),
            name: name.to_string(),
        }
    }

    /// Everything said so far, in order.
    pub fn log(&self) -> Vec<Said> {
        self.lock().log.clone()
    }

    fn wav_path(&self, dir: &Path, speaker: &str, n: usize) -> PathBuf {
        let safe: String = speaker
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        dir.join(format!("{n:04}_{safe}.wav"))
    }

    fn speak_wav(&self, dir: &Path, speaker: &str, text: &str) -> Result<PathBuf, HalError> {
        let n = self.lock().log.len();
        let wav = self.wav_path(dir, speaker, n);
        run_tool(
            Command::new("espeak-ng").arg("-w").arg(&wav).arg(text),
            "espeak-ng",
            "espeak-ng",
        )?;
        Ok(wav)
    }

    fn transcribe(&self, dir: &Path, wav: &Path) -> Result<String, HalError> {
        let resampled = wav.with_extension("16k.wav");
        run_tool(
            Command::new("sox")
                .arg(wav)
                .args(["-r", "16000", "-c", "1", "-b", "16"])
                .arg(&resampled),
            "sox",
            "sox",
        )?;
        run_tool(
            Command::new("pocketsphinx_continuous")
                .arg("-infile")
                .arg(&resampled)
                .arg("-jsgf")
                .arg(dir.join("answers.gram"))
                .args(["-logfn", "/dev/null"]),
            "pocketsphinx_continuous",
            "pocketsphinx pocketsphinx-en-us",
        )
    }

    /// A simulated person says `text` to the robot. In audio mode the robot will hear what the
    /// recogniser makes of it (possibly nothing, possibly another word).
    pub fn person_says(&self, speaker: &str, text: &str) -> Result<(), HalError> {
        let at = self.clock.now();
        let (heard, wav) = match &self.mode {
            SpeechMode::Text => (text.to_string(), None),
            SpeechMode::Audio(dir) => {
                let wav = self.speak_wav(dir, speaker, text)?;
                (self.transcribe(dir, &wav)?, Some(wav))
            }
        };
        let mut g = self.lock();
        g.log.push(Said {
            at,
            speaker: speaker.to_string(),
            text: text.to_string(),
            heard: Some(heard.clone()),
            wav,
        });
        g.pending.push_back(Utterance {
            stamp: at,
            text: heard,
            confidence: 1.0,
        });
        Ok(())
    }
}

/// The robot's speech device on the twin: `say` speaks into the room, `listen` takes the next
/// thing a person said. Simulated time does not pass while waiting: a person who has not
/// spoken yet gives `None` at once.
pub struct SimSpeech {
    room: Arc<SpeechRoom>,
    name: String,
}

impl Speech for SimSpeech {
    fn say(&self, text: &str) -> Result<(), HalError> {
        let room = &self.room;
        let wav = match &room.mode {
            SpeechMode::Text => None,
            SpeechMode::Audio(dir) => Some(room.speak_wav(dir, &self.name, text)?),
        };
        let at = room.clock.now();
        room.lock().log.push(Said {
            at,
            speaker: self.name.clone(),
            text: text.to_string(),
            heard: None,
            wav,
        });
        Ok(())
    }

    fn listen(&self, _timeout: Duration) -> Result<Option<Utterance>, HalError> {
        Ok(self.room.lock().pending.pop_front())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_mode_passes_what_people_say_to_the_robot_in_order() {
        let clock = SimClock::new();
        let room = SpeechRoom::new(clock.clone(), SpeechMode::Text, "left").expect("room");
        let robot = room.robot_speech();
        robot.say("Should I grab the cup?").expect("say");
        assert_eq!(robot.listen(Duration::ZERO).expect("listen"), None);
        clock.advance(Duration::from_millis(300));
        room.person_says("human", "Yes").expect("speak");
        room.person_says("human", "no").expect("speak");
        let heard = robot
            .listen(Duration::ZERO)
            .expect("listen")
            .expect("heard");
        assert_eq!(heard.text, "Yes");
        assert_eq!(heard.stamp, Time::from_millis(300));
        assert_eq!(
            robot
                .listen(Duration::ZERO)
                .expect("listen")
                .map(|u| u.text),
            Some("no".into())
        );
        let log = room.log();
        assert_eq!(
            log.iter()
                .map(|s| (s.speaker.as_str(), s.text.as_str()))
                .collect::<Vec<_>>(),
            vec![
                ("left", "Should I grab the cup?"),
                ("human", "Yes"),
                ("human", "no")
            ]
        );
    }

    fn have(tool: &str) -> bool {
        Command::new("sh")
            .args(["-c", &format!("command -v {tool}")])
            .output()
            .map(|o| o.status.success())
            .unwrap_or(false)
    }

    #[test]
    fn audio_mode_speaks_wavs_and_hears_through_the_recogniser() {
        // scripts/setup installs espeak-ng, sox and pocketsphinx; without them this mode reports
        // a clear error instead (checked below).
        let dir = std::env::temp_dir().join(format!("teamtree-speech-{}", std::process::id()));
        let room =
            SpeechRoom::new(SimClock::new(), SpeechMode::Audio(dir.clone()), "left").expect("room");
        let robot = room.robot_speech();
        if !(have("espeak-ng") && have("sox") && have("pocketsphinx_continuous")) {
            let e = robot.say("hello").expect_err("no espeak-ng");
            assert!(e.to_string().contains("install"), "{e}");
            return;
        }
        robot
            .say("It appears that you are going to grab the cup. Should I grab the cup?")
            .expect("say");
        room.person_says("human", "yes").expect("speak");
        room.person_says("human", "no").expect("speak");
        let heard: Vec<String> = std::iter::from_fn(|| robot.listen(Duration::ZERO).ok().flatten())
            .map(|u| u.text)
            .collect();
        assert_eq!(heard, ["yes", "no"]);
        for s in room.log() {
            let wav = s.wav.expect("a wav per utterance");
            let len = std::fs::metadata(&wav).map(|m| m.len()).unwrap_or(0);
            assert!(len > 1000, "{} is {len} bytes", wav.display());
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
