//! One SQLite file per study: the protocol it was run with, every participant (their code,
//! enrolment position and order of conditions), every answer, every step done and every task
//! run's report, each with its time. Every page of answers, and every step with what it
//! produced, is written in one transaction: a crash loses at most the page being filled in.
//! The schema's version is SQLite's `user_version`; a file from a newer teamtree is refused.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use rusqlite::{params, Connection, OptionalExtension};
use serde::Serialize;

use crate::protocol::Study;
use crate::StudyError;

/// The schema this build writes.
pub const SCHEMA_VERSION: i64 = 1;

const SCHEMA: &str = "
CREATE TABLE study(
    id INTEGER PRIMARY KEY CHECK (id = 1),
    name TEXT NOT NULL,
    protocol TEXT NOT NULL,
    source TEXT NOT NULL,
    created REAL NOT NULL);
CREATE TABLE participants(
    code TEXT PRIMARY KEY,
    position INTEGER NOT NULL UNIQUE,
    conditions TEXT NOT NULL,
    enrolled REAL NOT NULL,
    finished REAL);
CREATE TABLE answers(
    code TEXT NOT NULL REFERENCES participants(code),
    questionnaire TEXT NOT NULL,
    condition TEXT NOT NULL,
    item TEXT NOT NULL,
    value TEXT NOT NULL,
    number REAL,
    at REAL NOT NULL,
    PRIMARY KEY(code, questionnaire, condition, item));
CREATE TABLE steps(
    code TEXT NOT NULL REFERENCES participants(code),
    step INTEGER NOT NULL,
    kind TEXT NOT NULL,
    condition TEXT NOT NULL,
    detail TEXT NOT NULL,
    done REAL NOT NULL,
    PRIMARY KEY(code, step));
CREATE TABLE runs(
    code TEXT NOT NULL REFERENCES participants(code),
    condition TEXT NOT NULL,
    scenario TEXT NOT NULL,
    completed INTEGER NOT NULL,
    time_s REAL NOT NULL,
    idle_s REAL NOT NULL,
    collisions INTEGER NOT NULL,
    faults INTEGER NOT NULL,
    dialogue TEXT NOT NULL,
    report TEXT NOT NULL,
    at REAL NOT NULL,
    PRIMARY KEY(code, condition));
";

/// A study's file.
pub struct Store {
    conn: Connection,
    path: PathBuf,
}

/// One participant.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Participant {
    pub code: String,
    /// 0 for the first enrolled.
    pub position: usize,
    /// Condition ids in the order this participant meets them.
    pub conditions: Vec<String>,
    pub enrolled: f64,
    pub finished: Option<f64>,
}

/// One stored answer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Answer {
    pub code: String,
    pub questionnaire: String,
    /// The condition of a per-trial questionnaire, else empty.
    pub condition: String,
    pub item: String,
    pub value: String,
    pub number: Option<f64>,
    pub at: f64,
}

/// What a task run in a trial measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunRecord {
    pub code: String,
    pub condition: String,
    pub scenario: String,
    pub completed: bool,
    pub time_s: f64,
    /// The participant's (the scenario's people's) idle time.
    pub idle_s: f64,
    pub collisions: u32,
    pub faults: u32,
    /// The dialogue turns, "speaker: text" per line.
    pub dialogue: String,
    /// The whole run report (JSON).
    pub report: String,
}

/// A step as stored.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepRecord {
    pub step: usize,
    pub kind: String,
    pub condition: String,
    pub detail: String,
    pub done: f64,
}

/// Seconds since the Unix epoch.
pub fn now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

impl Store {
    /// Open `path` for `study` (from the text `protocol`), creating it if it is new. A file
    /// that holds another protocol is refused: a study's protocol does not change midway.
    pub fn open_for(path: &Path, protocol: &str, source: &str) -> Result<Store, StudyError> {
        let store = Store::connect(path)?;
        let stored: Option<String> = store
            .conn
            .query_row("SELECT protocol FROM study WHERE id = 1", [], |r| r.get(0))
            .optional()
            .map_err(|e| store.db(e))?;
        match stored {
            Some(p) if p == protocol => Ok(store),
            Some(_) => Err(StudyError::OtherProtocol {
                path: path.display().to_string(),
                source_name: source.to_string(),
            }),
            None => {
                let study = Study::parse(protocol, source)?;
                store
                    .conn
                    .execute(
                        "INSERT INTO study(id, name, protocol, source, created) VALUES (1, ?1, ?2, ?3, ?4)",
                        params![study.name, protocol, source, now()],
                    )
                    .map_err(|e| store.db(e))?;
                Ok(store)
            }
        }
    }

    /// Open an existing study file with the protocol it holds.
    pub fn open(path: &Path) -> Result<(Store, Study), StudyError> {
        if !path.exists() {
            return Err(StudyError::Io {
                path: path.display().to_string(),
                source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such study file"),
            });
        }
        let store = Store::connect(path)?;
        let (protocol, source): (String, String) = store
            .conn
            .query_row("SELECT protocol, source FROM study WHERE id = 1", [], |r| {
                Ok((r.get(0)?, r.get(1)?))
            })
            .optional()
            .map_err(|e| store.db(e))?
            .ok_or_else(|| StudyError::NotAStudy {
                path: path.display().to_string(),
            })?;
        let study = Study::parse(
            &protocol,
            &format!("{source} (as stored in {})", path.display()),
        )?;
        Ok((store, study))
    }

    fn connect(path: &Path) -> Result<Store, StudyError> {
        let conn = Connection::open(path).map_err(|source| StudyError::Database {
            path: path.display().to_string(),
            source,
        })?;
        let store = Store {
            conn,
            path: path.to_path_buf(),
        };
        store.migrate()?;
        Ok(store)
    }

    fn migrate(&self) -> Result<(), StudyError> {
        // WAL: a reader (analyze, export) never blocks a running session; FULL sync: a
        // committed page is on disk.
        self.conn
            .execute_batch(
                "PRAGMA journal_mode = WAL; PRAGMA synchronous = FULL; PRAGMA foreign_keys = ON;",
            )
            .map_err(|e| self.db(e))?;
        let version: i64 = self
            .conn
            .query_row("PRAGMA user_version", [], |r| r.get(0))
            .map_err(|e| self.db(e))?;
        match version {
            0 => self
                .conn
                .execute_batch(&format!(
                    "BEGIN; {SCHEMA} PRAGMA user_version = {SCHEMA_VERSION}; COMMIT;"
                ))
                .map_err(|e| self.db(e)),
            SCHEMA_VERSION => Ok(()),
            v => Err(StudyError::Schema {
                path: self.path.display().to_string(),
                found: v,
                known: SCHEMA_VERSION,
            }),
        }
    }

    fn db(&self, source: rusqlite::Error) -> StudyError {
        StudyError::Database {
            path: self.path.display().to_string(),
            source,
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Enrol a new participant; a code already used is refused.
    pub fn enroll(&self, code: &str, study: &Study) -> Result<Participant, StudyError> {
        if let Some(p) = self.participant(code)? {
            return Err(StudyError::CodeUsed {
                code: code.to_string(),
                path: self.path.display().to_string(),
                steps_done: self.done_steps(code)?.len(),
                finished: p.finished.is_some(),
            });
        }
        let position: usize = self
            .conn
            .query_row("SELECT COUNT(*) FROM participants", [], |r| {
                r.get::<_, i64>(0)
            })
            .map_err(|e| self.db(e))? as usize;
        let conditions: Vec<String> = crate::protocol::order_for(study, position)
            .into_iter()
            .map(|k| study.conditions[k].id.clone())
            .collect();
        let enrolled = now();
        let json = serde_json::to_string(&conditions).unwrap_or_default();
        self.conn
            .execute(
                "INSERT INTO participants(code, position, conditions, enrolled) VALUES (?1, ?2, ?3, ?4)",
                params![code, position as i64, json, enrolled],
            )
            .map_err(|e| self.db(e))?;
        Ok(Participant {
            code: code.to_string(),
            position,
            conditions,
            enrolled,
            finished: None,
        })
    }

    pub fn participant(&self, code: &str) -> Result<Option<Participant>, StudyError> {
        Ok(self
            .participants_where("WHERE code = ?1", params![code])?
            .pop())
    }

    /// Every participant, in enrolment order.
    pub fn participants(&self) -> Result<Vec<Participant>, StudyError> {
        self.participants_where("", params![])
    }

    fn participants_where(
        &self,
        filter: &str,
        args: impl rusqlite::Params,
    ) -> Result<Vec<Participant>, StudyError> {
        let sql = format!(
            "SELECT code, position, conditions, enrolled, finished FROM participants {filter} ORDER BY position"
        );
        let mut st = self.conn.prepare(&sql).map_err(|e| self.db(e))?;
        let rows = st
            .query_map(args, |r| {
                let json: String = r.get(2)?;
                Ok(Participant {
                    code: r.get(0)?,
                    position: r.get::<_, i64>(1)? as usize,
                    conditions: serde_json::from_str(&json).unwrap_or_default(),
                    enrolled: r.get(3)?,
                    finished: r.get(4)?,
                })
            })
            .map_err(|e| self.db(e))?;
        rows.collect::<Result<Vec<_>, _>>().map_err(|e| self.db(e))
    }

    /// A page's answers and the step they complete, in one transaction.
    pub fn record_page(
        &mut self,
        code: &str,
        step: &StepRecord,
        answers: &[Answer],
    ) -> Result<(), StudyError> {
        let path = self.path.display().to_string();
        let db = |source| StudyError::Database {
            path: path.clone(),
            source,
        };
        let tx = self.conn.transaction().map_err(db)?;
        for a in answers {
            tx.execute(
                "INSERT INTO answers(code, questionnaire, condition, item, value, number, at)
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
                params![
                    code,
                    a.questionnaire,
                    a.condition,
                    a.item,
                    a.value,
                    a.number,
                    a.at
                ],
            )
            .map_err(db)?;
        }
        insert_step(&tx, code, step).map_err(db)?;
        tx.commit().map_err(db)
    }

    /// A task run and the step it completes, in one transaction.
    pub fn record_run(&mut self, step: &StepRecord, run: &RunRecord) -> Result<(), StudyError> {
        let path = self.path.display().to_string();
        let db = |source| StudyError::Database {
            path: path.clone(),
            source,
        };
        let tx = self.conn.transaction().map_err(db)?;
        tx.execute(
            "INSERT INTO runs(code, condition, scenario, completed, time_s, idle_s, collisions, faults, dialogue, report, at)
             VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)",
            params![
                run.code,
                run.condition,
                run.scenario,
                run.completed,
                run.time_s,
                run.idle_s,
                run.collisions,
                run.faults,
                run.dialogue,
                run.report,
                now()
            ],
        )
        .map_err(db)?;
        insert_step(&tx, &run.code, step).map_err(db)?;
        tx.commit().map_err(db)
    }

    /// A step with no answers (a speech said).
    pub fn record_step(&mut self, code: &str, step: &StepRecord) -> Result<(), StudyError> {
        self.record_page(code, step, &[])
    }

    pub fn finish(&self, code: &str) -> Result<(), StudyError> {
        self.conn
            .execute(
                "UPDATE participants SET finished = ?2 WHERE code = ?1 AND finished IS NULL",
                params![code, now()],
            )
            .map_err(|e| self.db(e))?;
        Ok(())
    }

    pub fn done_steps(&self, code: &str) -> Result<BTreeSet<usize>, StudyError> {
        Ok(self.steps(code)?.into_iter().map(|s| s.step).collect())
    }

    pub fn steps(&self, code: &str) -> Result<Vec<StepRecord>, StudyError> {
        let mut st = self
            .conn
            .prepare("SELECT step, kind, condition, detail, done FROM steps WHERE code = ?1 ORDER BY step")
            .map_err(|e| self.db(e))?;
        let rows = st
            .query_map(params![code], |r| {
                Ok(StepRecord {
                    step: r.get::<_, i64>(0)? as usize,
                    kind: r.get(1)?,
                    condition: r.get(2)?,
                    detail: r.get(3)?,
                    done: r.get(4)?,
                })
            })
            .map_err(|e| self.db(e))?;
        rows.collect::<Result<Vec<_>, _>>().map_err(|e| self.db(e))
    }

    /// Every answer (of one participant, or of all), in time order.
    pub fn answers(&self, code: Option<&str>) -> Result<Vec<Answer>, StudyError> {
        let mut st = self
            .conn
            .prepare(
                "SELECT code, questionnaire, condition, item, value, number, at FROM answers
                 WHERE ?1 IS NULL OR code = ?1 ORDER BY at, rowid",
            )
            .map_err(|e| self.db(e))?;
        let rows = st
            .query_map(params![code], |r| {
                Ok(Answer {
                    code: r.get(0)?,
                    questionnaire: r.get(1)?,
                    condition: r.get(2)?,
                    item: r.get(3)?,
                    value: r.get(4)?,
                    number: r.get(5)?,
                    at: r.get(6)?,
                })
            })
            .map_err(|e| self.db(e))?;
        rows.collect::<Result<Vec<_>, _>>().map_err(|e| self.db(e))
    }

    /// Every task run, in time order.
    pub fn runs(&self) -> Result<Vec<RunRecord>, StudyError> {
        let mut st = self
            .conn
            .prepare(
                "SELECT code, condition, scenario, completed, time_s, idle_s, collisions, faults, dialogue, report
                 FROM runs ORDER BY at, rowid",
            )
            .map_err(|e| self.db(e))?;
        let rows = st
            .query_map([], |r| {
                Ok(RunRecord {
                    code: r.get(0)?,
                    condition: r.get(1)?,
                    scenario: r.get(2)?,
                    completed: r.get(3)?,
                    time_s: r.get(4)?,
                    idle_s: r.get(5)?,
                    collisions: r.get(6)?,
                    faults: r.get(7)?,
                    dialogue: r.get(8)?,
                    report: r.get(9)?,
                })
            })
            .map_err(|e| self.db(e))?;
        rows.collect::<Result<Vec<_>, _>>().map_err(|e| self.db(e))
    }
}

fn insert_step(
    tx: &rusqlite::Transaction<'_>,
    code: &str,
    s: &StepRecord,
) -> Result<usize, rusqlite::Error> {
    tx.execute(
        "INSERT INTO steps(code, step, kind, condition, detail, done) VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
        params![code, s.step as i64, s.kind, s.condition, s.detail, s.done],
    )
}
