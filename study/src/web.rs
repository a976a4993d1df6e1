//! The participant's pages (served beside the live view: `teamtree study run --serve`): one
//! page per step, under a path with a random token (`/study/TOKEN/`), plain HTML forms that
//! work in any browser without scripts. A consent, questionnaire or choice page posts its
//! answers; they are checked and stored in one transaction, and a wrong answer shows the page
//! again with what was wrong. While a robot speaks or a task runs, the page says so and
//! reloads itself. `GET /study/TOKEN/state` tells a program where the session is (JSON).

use std::collections::BTreeMap;
use std::fmt::Write;
use std::sync::{Arc, Mutex};

use axum::extract::{Form, Path, State};
use axum::http::StatusCode;
use axum::response::{Html, IntoResponse, Redirect, Response};
use axum::routing::{get, post};
use axum::{Json, Router};

use crate::protocol::Study;
use crate::session::{Planned, PlannedStep, QuestionKind, Session};
use crate::store::{Participant, Store};
use crate::StudyError;

/// What the pages serve: one participant's session.
pub struct Desk {
    pub study: Arc<Study>,
    pub store: Arc<Mutex<Store>>,
    pub participant: Participant,
    pub token: String,
    /// The last page ("Thank you") has been shown: the pages may stop being served.
    pub farewell: std::sync::atomic::AtomicBool,
}

impl Desk {
    /// The participant's pages, at `/study/{token}/`.
    pub fn path(&self) -> String {
        format!("/study/{}/", self.token)
    }
}

/// 128 random bits, hex: the pages' path, so only the screen it was opened on answers.
pub fn new_token() -> Result<String, StudyError> {
    let mut bytes = [0u8; 16];
    getrandom::fill(&mut bytes).map_err(|e| StudyError::Token {
        reason: e.to_string(),
    })?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

pub fn router(desk: Arc<Desk>) -> Router {
    Router::new()
        .route("/study/{token}/", get(page))
        .route("/study/{token}/answer", post(answer))
        .route("/study/{token}/state", get(state))
        .with_state(desk)
}

fn not_found() -> Response {
    (
        StatusCode::NOT_FOUND,
        Html("<p>No such page.</p>".to_string()),
    )
        .into_response()
}

fn locked(desk: &Desk) -> std::sync::MutexGuard<'_, Store> {
    desk.store.lock().unwrap_or_else(|p| p.into_inner())
}

async fn page(State(desk): State<Arc<Desk>>, Path(token): Path<String>) -> Response {
    if token != desk.token {
        return not_found();
    }
    let session = Session::of(&desk.study, desk.participant.clone());
    let store = locked(&desk);
    match session.next(&store) {
        Ok(next) => {
            if next.is_none() {
                desk.farewell
                    .store(true, std::sync::atomic::Ordering::SeqCst);
            }
            Html(render(
                &session,
                &store,
                next.as_ref(),
                &[],
                &BTreeMap::new(),
            ))
            .into_response()
        }
        Err(e) => (
            StatusCode::INTERNAL_SERVER_ERROR,
            Html(format!("<p>{}</p>", esc(&e.to_string()))),
        )
            .into_response(),
    }
}

async fn answer(
    State(desk): State<Arc<Desk>>,
    Path(token): Path<String>,
    Form(fields): Form<Vec<(String, String)>>,
) -> Response {
    if token != desk.token {
        return not_found();
    }
    let form: BTreeMap<String, String> = fields.into_iter().collect();
    let session = Session::of(&desk.study, desk.participant.clone());
    let mut store = locked(&desk);
    let next = match session.next(&store) {
        Ok(n) => n,
        Err(e) => {
            return (StatusCode::INTERNAL_SERVER_ERROR, Html(esc(&e.to_string()))).into_response()
        }
    };
    // A page sent twice (a double click, the back button) changes nothing.
    let Some(step) = next.filter(|s| form.get("step") == Some(&s.index.to_string())) else {
        return Redirect::to(&desk.path()).into_response();
    };
    match session.submit(&mut store, &step, &form) {
        Ok(()) => Redirect::to(&desk.path()).into_response(),
        Err(StudyError::Answers { problems, .. }) => (
            StatusCode::UNPROCESSABLE_ENTITY,
            Html(render(&session, &store, Some(&step), &problems, &form)),
        )
            .into_response(),
        Err(e) => (StatusCode::INTERNAL_SERVER_ERROR, Html(esc(&e.to_string()))).into_response(),
    }
}

async fn state(State(desk): State<Arc<Desk>>, Path(token): Path<String>) -> Response {
    if token != desk.token {
        return not_found();
    }
    let session = Session::of(&desk.study, desk.participant.clone());
    let store = locked(&desk);
    let done = store
        .done_steps(&desk.participant.code)
        .map(|d| d.len())
        .unwrap_or(0);
    let next = session.next(&store).ok().flatten();
    Json(serde_json::json!({
        "code": desk.participant.code,
        "steps": session.steps.len(),
        "done": done,
        "next": next.as_ref().map(|n| serde_json::json!({
            "index": n.index,
            "kind": n.step.kind(),
            "condition": n.condition,
        })),
    }))
    .into_response()
}

fn esc(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// An option as part of an element id: letters and digits, the rest '_' ("Red NAO" ->
/// "Red_NAO").
fn ident(value: &str) -> String {
    value
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

const STYLE: &str =
    "body{font-family:sans-serif;max-width:46em;margin:2em auto;padding:0 1em;line-height:1.4}\
fieldset{border:1px solid #ccc;margin:1em 0;padding:.6em 1em}legend{font-weight:bold}\
label{display:inline-block;margin:.2em 1em .2em 0}.problems{color:#b00}\
button{font-size:1.1em;padding:.4em 1.4em}";

/// The page for `next` (None: the session is over).
fn render(
    session: &Session<'_>,
    store: &Store,
    next: Option<&Planned>,
    problems: &[String],
    given: &BTreeMap<String, String>,
) -> String {
    let total = session.steps.len();
    let mut s = format!(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>{}</title><style>{STYLE}</style>",
        esc(&session.study.name)
    );
    let Some(step) = next else {
        let _ = write!(
            s,
            "</head><body><h1 id=\"done\">Thank you</h1><p>The session is over. Please tell the experimenter.</p></body></html>"
        );
        return s;
    };
    if !step.step.is_page() {
        s.push_str("<meta http-equiv=\"refresh\" content=\"2\">");
    }
    let _ = write!(s, "</head><body><p>Step {} of {total}</p>", step.index + 1);
    let vars = session.derived(store).unwrap_or_default();
    let condition = step
        .condition
        .as_deref()
        .and_then(|c| session.study.condition(c));
    match &step.step {
        PlannedStep::Say(text) | PlannedStep::Task(text) => {
            let _ = write!(
                s,
                "<h1 id=\"robot\">{}</h1><p>This page moves on by itself.</p></body></html>",
                esc(&session.fill(text, condition, &vars))
            );
            return s;
        }
        PlannedStep::Consent(text) => {
            let _ = write!(s, "<h1>Consent</h1><p>{}</p>", esc(text));
        }
        PlannedStep::Questionnaire(q) => {
            let title = session
                .study
                .questionnaire(q)
                .map(|q| q.title.as_str())
                .unwrap_or(q);
            let _ = write!(s, "<h1>{}</h1>", esc(title));
        }
        PlannedStep::Choice { .. } => {
            s.push_str("<h1>Your choice</h1>");
        }
    }
    if !problems.is_empty() {
        s.push_str("<ul class=\"problems\" id=\"problems\">");
        for p in problems {
            let _ = write!(s, "<li>{}</li>", esc(p));
        }
        s.push_str("</ul>");
    }
    let _ = write!(
        s,
        "<form method=\"post\" action=\"answer\"><input type=\"hidden\" name=\"step\" value=\"{}\">",
        step.index
    );
    for q in session.questions(step) {
        question(
            &mut s,
            &session.fill(&q.text, condition, &vars),
            &q.field,
            &q.kind,
            given.get(&q.field),
        );
    }
    s.push_str("<button type=\"submit\" id=\"next\">Next</button></form></body></html>");
    s
}

fn question(s: &mut String, text: &str, field: &str, kind: &QuestionKind, given: Option<&String>) {
    let f = esc(field);
    let _ = write!(s, "<fieldset id=\"q-{f}\"><legend>{}</legend>", esc(text));
    let radio = |s: &mut String, value: &str, label: &str| {
        let checked = if given.is_some_and(|g| g == value) {
            " checked"
        } else {
            ""
        };
        let v = esc(value);
        let id = ident(value);
        let _ = write!(
            s,
            "<label><input type=\"radio\" name=\"{f}\" value=\"{v}\" id=\"{f}-{id}\"{checked}> {}</label>",
            esc(label)
        );
    };
    match kind {
        QuestionKind::Rating { min, max, labels } => {
            for v in *min..=*max {
                let label = labels
                    .get((v - min) as usize)
                    .map(|l| format!("{v} {l}"))
                    .unwrap_or_else(|| v.to_string());
                radio(s, &v.to_string(), &label);
            }
        }
        QuestionKind::Choice(options) => {
            for o in options {
                radio(s, o, o);
            }
        }
        QuestionKind::Number { min, max } => {
            let _ = write!(
                s,
                "<input type=\"number\" name=\"{f}\" id=\"{f}\" min=\"{min}\" max=\"{max}\" value=\"{}\">",
                esc(given.map(String::as_str).unwrap_or(""))
            );
        }
        QuestionKind::Text => {
            let _ = write!(
                s,
                "<input type=\"text\" name=\"{f}\" id=\"{f}\" size=\"40\" value=\"{}\">",
                esc(given.map(String::as_str).unwrap_or(""))
            );
        }
        QuestionKind::Agree => {
            let checked = if given.is_some_and(|g| g == "yes") {
                " checked"
            } else {
                ""
            };
            let _ = write!(
                s,
                "<label><input type=\"checkbox\" name=\"{f}\" value=\"yes\" id=\"{f}-yes\"{checked}> {}</label>",
                esc(text)
            );
        }
    }
    s.push_str("</fieldset>");
}
