//! What a run says as it goes: progress lines and dialogue turns, kept for the report and
//! given to the [`Observer`] (progress printing, the bag, ROS 2, the live view).

use teamtree_hal::Time;

use super::engine::Observer;
use super::error::RunError;
use super::report::{Line, Turn};

pub struct Log<'a> {
    pub lines: Vec<Line>,
    pub turns: Vec<Turn>,
    pub observer: &'a mut dyn Observer,
}

impl Log<'_> {
    /// A dialogue turn: a progress line, the report, and the observer (bag, ROS 2).
    #[allow(clippy::too_many_arguments)]
    pub fn turn(
        &mut self,
        at: Time,
        topic: &str,
        speaker: &str,
        text: &str,
        heard: Option<&str>,
        object: &str,
        resolution: Option<String>,
    ) -> Result<(), RunError> {
        let heard = heard
            .map(|h| format!(" (heard \"{h}\")"))
            .unwrap_or_default();
        self.say(at, speaker, format!("says \"{text}\"{heard}"));
        let turn = Turn {
            at: at.as_secs_f64(),
            topic: topic.to_string(),
            speaker: speaker.to_string(),
            text: text.to_string(),
            object: object.to_string(),
            resolution,
        };
        self.observer.dialogue(&turn).map_err(RunError::Record)?;
        if turn.resolution.is_some() {
            self.observer.question_closed();
        } else if turn.text.trim_end().ends_with('?') {
            self.observer.question(&turn.speaker, &turn.text);
        }
        self.turns.push(turn);
        Ok(())
    }

    pub fn say(&mut self, at: Time, agent: &str, text: String) {
        let line = Line {
            at: at.as_secs_f64(),
            agent: agent.to_string(),
            text,
        };
        self.observer.line(&line);
        self.lines.push(line);
    }
}
