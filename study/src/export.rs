//! CSV for R, SPSS or pandas: `participants.csv` (one row per participant: order of
//! conditions, every answer given once, every choice, every subscale score) and `trials.csv`
//! (one row per participant and condition: the position in their order, the task run's
//! figures, the per-trial answers and subscale scores). An empty cell is a missing value.

use std::path::Path;

use crate::analysis::{Data, Variable};
use crate::protocol::{Study, CHOICE};
use crate::StudyError;

/// Write both files into `dir`; their paths.
pub fn write_csv(study: &Study, data: &Data, dir: &Path) -> Result<Vec<String>, StudyError> {
    std::fs::create_dir_all(dir).map_err(|source| StudyError::Io {
        path: dir.display().to_string(),
        source,
    })?;
    let a = dir.join("participants.csv");
    let b = dir.join("trials.csv");
    write(&a, participants(study, data))?;
    write(&b, trials(study, data))?;
    Ok(vec![a.display().to_string(), b.display().to_string()])
}

fn write(path: &Path, rows: Vec<Vec<String>>) -> Result<(), StudyError> {
    let io = |e: csv::Error| StudyError::Io {
        path: path.display().to_string(),
        source: std::io::Error::other(e),
    };
    let mut w = csv::Writer::from_path(path).map_err(io)?;
    for r in rows {
        w.write_record(&r).map_err(io)?;
    }
    w.flush().map_err(|source| StudyError::Io {
        path: path.display().to_string(),
        source,
    })
}

fn num(v: Option<f64>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

/// Rows of `participants.csv`, the header first.
pub fn participants(study: &Study, data: &Data) -> Vec<Vec<String>> {
    let per_trial = study.per_trial();
    let items: Vec<(String, String)> = study
        .questionnaires
        .iter()
        .filter(|q| !per_trial.contains(&q.id))
        .flat_map(|q| q.items.iter().map(move |i| (q.id.clone(), i.id.clone())))
        .chain(
            study
                .choices()
                .iter()
                .map(|c| (CHOICE.to_string(), c.id.clone())),
        )
        .collect();
    let scores: Vec<Variable> = study
        .subscales()
        .iter()
        .filter_map(|(s, _)| Variable::resolve(study, s).ok())
        .collect();
    let mut header = vec![
        "code".into(),
        "position".into(),
        "order".into(),
        "enrolled".into(),
        "finished".into(),
    ];
    header.extend(items.iter().map(|(q, i)| format!("{q}.{i}")));
    header.extend(scores.iter().map(|v| v.name.clone()));
    let mut rows = vec![header];
    for p in &data.participants {
        let mut row = vec![
            p.code.clone(),
            p.position.to_string(),
            p.conditions.join(" "),
            p.enrolled.to_string(),
            num(p.finished),
        ];
        row.extend(items.iter().map(|(q, i)| {
            data.answer(&p.code, q, "", i)
                .map(|a| a.value.clone())
                .unwrap_or_default()
        }));
        row.extend(scores.iter().map(|v| num(v.value(study, data, &p.code))));
        rows.push(row);
    }
    rows
}

/// Rows of `trials.csv`, the header first.
pub fn trials(study: &Study, data: &Data) -> Vec<Vec<String>> {
    let per_trial = study.per_trial();
    let items: Vec<(String, String)> = study
        .questionnaires
        .iter()
        .filter(|q| per_trial.contains(&q.id))
        .flat_map(|q| q.items.iter().map(move |i| (q.id.clone(), i.id.clone())))
        .collect();
    let subscales: Vec<String> = study
        .subscales()
        .into_iter()
        .filter(|(_, items)| {
            items
                .iter()
                .any(|i| per_trial.contains(i.split('.').next().unwrap_or("")))
        })
        .map(|(s, _)| s)
        .collect();
    let mut header: Vec<String> = [
        "code",
        "condition",
        "trial",
        "completed",
        "time_s",
        "idle_s",
        "collisions",
        "faults",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    header.extend(items.iter().map(|(q, i)| format!("{q}.{i}")));
    header.extend(subscales.iter().cloned());
    let mut rows = vec![header];
    for p in &data.participants {
        for (k, c) in p.conditions.iter().enumerate() {
            let run = data
                .runs
                .iter()
                .find(|r| r.code == p.code && &r.condition == c);
            let mut row = vec![p.code.clone(), c.clone(), (k + 1).to_string()];
            match run {
                Some(r) => row.extend([
                    r.completed.to_string(),
                    r.time_s.to_string(),
                    r.idle_s.to_string(),
                    r.collisions.to_string(),
                    r.faults.to_string(),
                ]),
                None => row.extend(std::iter::repeat_n(String::new(), 5)),
            }
            row.extend(items.iter().map(|(q, i)| {
                data.answer(&p.code, q, c, i)
                    .map(|a| a.value.clone())
                    .unwrap_or_default()
            }));
            row.extend(subscales.iter().map(|s| {
                Variable::resolve(study, &format!("{s}@{c}"))
                    .ok()
                    .and_then(|v| v.value(study, data, &p.code))
                    .map(|v| v.to_string())
                    .unwrap_or_default()
            }));
            rows.push(row);
        }
    }
    rows
}
