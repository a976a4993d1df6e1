//! `teamtree study` end to end, as a lab uses it: a simulated study of 16 participants goes
//! from the protocol to the tables (the seed's homophily study, and the tea-table trust study
//! with every task run on the kinematic twin); the numbers match SciPy's on the same data; a
//! session killed midway resumes with every stored answer; and the pages are answered in
//! headless Chromium, a wrong answer shown again with what was wrong.

mod browser;

use std::io::{BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use browser::{browser, chromedriver, free_port, Reaped};
use fantoccini::Locator;
use serde_json::Value;
use teamtree_study::Store;

const BIN: &str = env!("CARGO_BIN_EXE_teamtree");

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name)
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("teamtree-study-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// `teamtree ARGS`: stdout, asserting success.
fn teamtree(args: &[&str]) -> String {
    let out = Command::new(BIN)
        .args(args)
        .output()
        .expect("teamtree runs");
    assert!(
        out.status.success(),
        "teamtree {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8")
}

fn json_of(args: &[&str]) -> Value {
    serde_json::from_str(&teamtree(args)).expect("one JSON document")
}

/// `study simulate STUDY --db DB --participants N EXTRA...`.
fn simulate(study: &Path, db: &Path, n: usize, extra: &[&str]) -> String {
    let n = n.to_string();
    let mut args = vec![
        "study",
        "simulate",
        study.to_str().unwrap(),
        "--db",
        db.to_str().unwrap(),
    ];
    args.extend(["--participants", n.as_str()]);
    args.extend(extra);
    teamtree(&args)
}

/// `study export DB --out DIR EXTRA...`.
fn export(db: &Path, dir: &Path, extra: &[&str]) -> String {
    let mut args = vec![
        "study",
        "export",
        db.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ];
    args.extend(extra);
    teamtree(&args)
}

fn csv_rows(path: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .expect("csv")
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

#[test]
fn a_simulated_study_of_16_goes_from_protocol_to_tables() {
    let dir = scratch("sim16");
    let db = dir.join("homophily.db");
    let study = example("homophily.study.yaml");
    let sim: Value = serde_json::from_str(&simulate(&study, &db, 16, &["--json"])).expect("JSON");
    assert_eq!(sim["participants"].as_array().map(Vec::len), Some(16));
    let check = json_of(&["study", "check", study.to_str().unwrap(), "--json"]);
    assert_eq!(check["steps"].as_array().map(Vec::len), Some(6));
    assert_eq!(check["subscales"][0]["name"], "Homophily");
    let a = json_of(&["study", "analyze", db.to_str().unwrap(), "--json"]);
    assert_eq!(a["participants"], 16);
    assert_eq!(a["finished"], 16);
    let one: Vec<&str> = a["one_sample"]
        .as_array()
        .expect("one-sample tests")
        .iter()
        .map(|t| {
            assert_eq!(t["df"], 15.0, "{t}");
            assert!(t["ci_low"].as_f64() < t["ci_high"].as_f64());
            t["variable"].as_str().expect("name")
        })
        .collect();
    assert_eq!(one, ["Common Interest", "Felt Bonding", "Similarity"]);
    let m = &a["correlations"];
    assert_eq!(m["variables"].as_array().map(Vec::len), Some(4));
    for row in m["cells"].as_array().expect("rows") {
        for c in row.as_array().expect("cells") {
            assert_eq!(c["n"], 16);
        }
    }
    let chosen = &a["counts"][0];
    assert_eq!(chosen["of"], "chosen_robot");
    let total: u64 = chosen["counts"]
        .as_array()
        .expect("counts")
        .iter()
        .map(|c| c[1].as_u64().expect("n"))
        .sum();
    assert_eq!(total, 16);
    let out = dir.join("report");
    teamtree(&[
        "study",
        "analyze",
        db.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let md = std::fs::read_to_string(out.join("report.md")).expect("report.md");
    assert!(
        md.contains("## One-sample test (test value = 3)") && md.contains("| Common Interest |")
    );
    for svg in ["counts_chosen_robot.svg", "scatter_similarity_trust.svg"] {
        let s = std::fs::read_to_string(out.join(svg)).expect("chart");
        assert!(
            s.starts_with("<svg") && s.trim_end().ends_with("</svg>"),
            "{svg}"
        );
    }

    // The tea-table trust study: each participant does the task twice on the twin.
    let db = dir.join("trust.db");
    let study = example("team_trust.study.yaml");
    simulate(&study, &db, 16, &["--backend", "kinematic"]);
    let csv = dir.join("csv");
    let export: Value = serde_json::from_str(&export(&db, &csv, &["--json"])).expect("JSON");
    assert_eq!(export["participants"], 16);
    assert_eq!(export["files"].as_array().map(Vec::len), Some(2));
    let trials = csv_rows(&csv.join("trials.csv"));
    assert_eq!(
        trials.len(),
        1 + 32,
        "a header and two trials per participant"
    );
    let col = |name: &str| trials[0].iter().position(|h| h == name).expect(name);
    let (cond, done, time) = (col("condition"), col("completed"), col("time_s"));
    let firsts: Vec<&str> = trials[1..]
        .iter()
        .step_by(2)
        .map(|r| r[cond].as_str())
        .collect();
    assert_eq!(
        firsts.iter().filter(|c| **c == "asks").count(),
        8,
        "counterbalanced: half meet the robot that asks first ({firsts:?})"
    );
    assert!(
        trials[1..].iter().all(|r| r[done] == "true"),
        "every task run completed"
    );
    let a = json_of(&["study", "analyze", db.to_str().unwrap(), "--json"]);
    let time_pair = a["paired"]
        .as_array()
        .expect("paired")
        .iter()
        .find(|p| p["a"] == "run.time_s@asks")
        .expect("the task times compared");
    assert_eq!(time_pair["n"], 16);
    // The robot that asks runs into the person twice (Fig. 4.5) and is slower for it.
    assert!(
        time_pair["mean_difference"].as_f64().expect("diff") > 0.0,
        "{time_pair}"
    );
    let mean_time = |c: &str| {
        let xs: Vec<f64> = trials[1..]
            .iter()
            .filter(|r| r[cond] == c)
            .map(|r| r[time].parse::<f64>().expect("time"))
            .collect();
        xs.iter().sum::<f64>() / xs.len() as f64
    };
    let diff = mean_time("asks") - mean_time("waits");
    assert!((diff - time_pair["mean_difference"].as_f64().unwrap()).abs() < 1e-9);
}

/// The same data through SciPy (and numpy for Cronbach's alpha): every figure within 1e-6.
#[test]
fn the_statistics_match_scipy_on_the_same_data() {
    let dir = scratch("scipy");
    let db = dir.join("h.db");
    let study = example("homophily.study.yaml");
    simulate(&study, &db, 40, &["--seed", "11"]);
    let csv = dir.join("csv");
    export(&db, &csv, &[]);
    let ours = teamtree(&["study", "analyze", db.to_str().unwrap(), "--json"]);
    let script = r#"
import csv, json, sys
import numpy as np
from scipy import stats
ours = json.loads(sys.argv[2])
rows = list(csv.DictReader(open(sys.argv[1])))
col = lambda name: np.array([float(r[name]) for r in rows])
names = {"Common Interest": "post.interest", "Felt Bonding": "post.bond",
         "Similarity": "post.similar", "Reliability": "post.reliable", "Trust": "Trust"}
worst = 0.0
def close(what, a, b):
    global worst
    d = abs(a - b)
    worst = max(worst, d)
    if not d <= 1e-6:
        sys.exit(f"{what}: teamtree {a} scipy {b}")
for t in ours["one_sample"]:
    x = col(names[t["variable"]])
    r = stats.ttest_1samp(x, ours["test_value"])
    ci = r.confidence_interval(0.95)
    close(t["variable"] + " t", t["t"], r.statistic)
    close(t["variable"] + " p", t["p"], r.pvalue)
    close(t["variable"] + " ci_low", t["ci_low"], ci.low - ours["test_value"])
    close(t["variable"] + " ci_high", t["ci_high"], ci.high - ours["test_value"])
m = ours["correlations"]
for i, a in enumerate(m["variables"]):
    for j, b in enumerate(m["variables"]):
        if i == j:
            continue
        r = stats.pearsonr(col(names[a]), col(names[b]))
        close(f"r {a}/{b}", m["cells"][i][j]["r"], r.statistic)
        close(f"p {a}/{b}", m["cells"][i][j]["p"], r.pvalue)
items = {"Homophily": ["similar", "thinks", "behaves", "interest", "bond"],
         "Trust": ["dependable", "reliable", "trust"]}
for rel in ours["reliability"]:
    if rel["subscale"] not in items:
        continue
    x = np.array([col("post." + i) for i in items[rel["subscale"]]])
    k = x.shape[0]
    alpha = k / (k - 1) * (1 - x.var(axis=1, ddof=1).sum() / x.sum(axis=0).var(ddof=1))
    close(rel["subscale"] + " alpha", rel["alpha"], alpha)
d = {x["variable"]: x for x in ours["descriptives"]}
close("Trust mean", d["Trust"]["mean"], col("Trust").mean())
close("Trust sd", d["Trust"]["sd"], col("Trust").std(ddof=1))
a, b = col("post.similar"), col("post.interest")
r = stats.ttest_rel(a, b)
print(json.dumps({"worst": worst, "paired_t": r.statistic, "paired_p": r.pvalue}))
"#;
    let out = Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(csv.join("participants.csv"))
        .arg(&ours)
        .output()
        .expect("python3 (scripts/setup installs numpy and scipy)");
    assert!(
        out.status.success(),
        "SciPy disagrees or is missing: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let scipy: Value = serde_json::from_slice(&out.stdout).expect("the script's JSON");
    // The paired t-test, on two items of the same data.
    let rows = csv_rows(&csv.join("participants.csv"));
    let col = |name: &str| -> Vec<f64> {
        let k = rows[0].iter().position(|h| h == name).expect(name);
        rows[1..]
            .iter()
            .map(|r| r[k].parse().expect("number"))
            .collect()
    };
    let t = teamtree_study::stats::paired(&col("post.similar"), &col("post.interest"));
    assert!((t.t - scipy["paired_t"].as_f64().unwrap()).abs() < 1e-6);
    assert!((t.p - scipy["paired_p"].as_f64().unwrap()).abs() < 1e-6);
    println!(
        "FIGURES largest difference from SciPy: {:e}",
        scipy["worst"].as_f64().unwrap_or(f64::NAN)
    );
}

/// An HTTP/1.1 request on loopback: the status code and the body.
fn http(addr: &str, method: &str, path: &str, form: &[(&str, &str)]) -> (u16, String) {
    let enc = |s: &str| {
        s.bytes()
            .map(|b| match b {
                b'a'..=b'z' | b'A'..=b'Z' | b'0'..=b'9' | b'-' | b'_' | b'.' => {
                    (b as char).to_string()
                }
                b' ' => "+".into(),
                b => format!("%{b:02X}"),
            })
            .collect::<String>()
    };
    let body = form
        .iter()
        .map(|(k, v)| format!("{}={}", enc(k), enc(v)))
        .collect::<Vec<_>>()
        .join("&");
    let mut c = std::net::TcpStream::connect(addr).expect("the pages are served");
    write!(
        c,
        "{method} {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\nContent-Type: application/x-www-form-urlencoded\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    )
    .expect("send");
    let mut out = String::new();
    c.read_to_string(&mut out).expect("reply");
    let status = out
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(0);
    let body = out
        .split_once("\r\n\r\n")
        .map(|(_, b)| b.to_string())
        .unwrap_or_default();
    (status, body)
}

/// `study run` serving its pages: the process and the pages' path.
fn start_session(study: &Path, db: &Path, code: &str, port: u16, resume: bool) -> (Reaped, String) {
    let mut cmd = Command::new(BIN);
    cmd.args(["study", "run"])
        .arg(study)
        .arg("--db")
        .arg(db)
        .args([
            "--participant",
            code,
            "--serve",
            &format!("127.0.0.1:{port}"),
        ])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    if resume {
        cmd.arg("--resume");
    }
    let mut child = cmd.spawn().expect("teamtree study run");
    let stderr = child.stderr.take().expect("stderr");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if let Some((_, url)) = line.split_once("the pages are at http://") {
                let _ = tx.send(url.to_string());
            }
        }
    });
    let url = rx
        .recv_timeout(Duration::from_secs(30))
        .expect("the pages' address");
    let path = url
        .split_once('/')
        .map(|(_, p)| format!("/{p}"))
        .expect("a path");
    (Reaped(child), path)
}

fn state(addr: &str, path: &str) -> Value {
    let (code, body) = http(addr, "GET", &format!("{path}state"), &[]);
    assert_eq!(code, 200, "{body}");
    serde_json::from_str(&body).expect("state JSON")
}

fn wait_for_step(addr: &str, path: &str, index: u64) {
    let deadline = Instant::now() + Duration::from_secs(30);
    while state(addr, path)["next"]["index"] != index {
        assert!(
            Instant::now() < deadline,
            "step {index} never came: {}",
            state(addr, path)
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

const POST: &[&str] = &[
    "similar",
    "thinks",
    "behaves",
    "interest",
    "bond",
    "deceptive",
    "underhanded",
    "suspicious",
    "wary",
    "harmful",
    "confident",
    "security",
    "dependable",
    "reliable",
    "trust",
    "familiar",
    "topic_familiar",
];

#[test]
fn a_session_killed_midway_resumes_with_every_stored_answer() {
    let dir = scratch("kill");
    let db = dir.join("h.db");
    let study = example("homophily.study.yaml");
    let port = free_port();
    let addr = format!("127.0.0.1:{port}");
    let (mut child, path) = start_session(&study, &db, "P07", port, false);
    let (code, _) = http(
        &addr,
        "POST",
        &format!("{path}answer"),
        &[("step", "0"), ("consent", "yes")],
    );
    assert_eq!(code, 303);
    let pre = [
        ("step", "1"),
        ("age", "36"),
        ("gender", "Female"),
        ("major", "CS, MSc"),
        ("robots", "No"),
        ("origin", "Middle East"),
    ];
    let (code, body) = http(&addr, "POST", &format!("{path}answer"), &pre);
    assert_eq!(code, 422, "age 36 is out of the study's range");
    assert!(
        body.contains("pre.age") && body.contains("from 18 to 35"),
        "{body}"
    );
    let mut pre = pre;
    pre[1] = ("age", "24");
    let (code, _) = http(&addr, "POST", &format!("{path}answer"), &pre);
    assert_eq!(code, 303);
    // The two talks (text speech) go by themselves; then the choice.
    wait_for_step(&addr, &path, 4);
    let (code, _) = http(
        &addr,
        "POST",
        &format!("{path}answer"),
        &[("step", "4"), ("chosen_robot", "Blue NAO")],
    );
    assert_eq!(code, 303);
    wait_for_step(&addr, &path, 5);
    // Killed in the middle of the post-questionnaire (SIGKILL: nothing runs on the way out).
    child.0.kill().expect("kill");
    let _ = child.0.wait();
    {
        let (store, _) = Store::open(&db).expect("the study file");
        let answers = store.answers(Some("P07")).expect("answers");
        assert_eq!(
            answers.len(),
            1 + 5 + 1,
            "consent, the pre-questionnaire and the choice: {answers:?}"
        );
        assert!(answers.iter().any(|a| a.item == "age" && a.value == "24"));
        let steps = store.steps("P07").expect("steps");
        assert_eq!(steps.len(), 5);
        assert!(
            steps[2].detail.contains("named Kebab"),
            "the talk on the origin's dish: {}",
            steps[2].detail
        );
    }
    // The same code again without --resume is refused (exit 2), and changes nothing.
    let again = Command::new(BIN)
        .args(["study", "run"])
        .arg(&study)
        .arg("--db")
        .arg(&db)
        .args(["--participant", "P07", "--serve", "127.0.0.1:0"])
        .output()
        .expect("runs");
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("--resume"));
    let port = free_port();
    let addr = format!("127.0.0.1:{port}");
    let (mut child, path) = start_session(&study, &db, "P07", port, true);
    assert_eq!(
        state(&addr, &path)["next"]["index"],
        5,
        "it goes on at the post-questionnaire"
    );
    let mut form: Vec<(&str, &str)> = vec![("step", "5"), ("interesting", "Blue NAO")];
    form.extend(POST.iter().map(|i| (*i, "4")));
    let (code, _) = http(&addr, "POST", &format!("{path}answer"), &form);
    assert_eq!(code, 303);
    let (code, page) = http(&addr, "GET", &path, &[]);
    assert!(code == 200 && page.contains("Thank you"), "{code} {page}");
    let status = child.0.wait().expect("the session ends");
    assert!(status.success());
    let (store, _) = Store::open(&db).expect("the study file");
    assert_eq!(
        store.answers(Some("P07")).expect("answers").len(),
        7 + POST.len() + 1
    );
    assert!(store
        .participant("P07")
        .expect("read")
        .expect("P07")
        .finished
        .is_some());
}

#[test]
fn the_pages_are_answered_in_headless_chromium() {
    let dir = scratch("chromium");
    let db = dir.join("h.db");
    let study = example("homophily.study.yaml");
    let port = free_port();
    let (_session, path) = start_session(&study, &db, "C01", port, false);
    let url = format!("http://127.0.0.1:{port}{path}");
    let (_driver, driver_port) = chromedriver();
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .expect("runtime");
    rt.block_on(async {
        let c = browser(driver_port, &dir.join("profile")).await;
        c.goto(&url).await.expect("the consent page");
        let click = |id: String| {
            let c = c.clone();
            async move {
                c.find(Locator::Id(&id))
                    .await
                    .unwrap_or_else(|_| panic!("#{id}"))
                    .click()
                    .await
                    .expect("click");
            }
        };
        click("consent-yes".into()).await;
        click("next".into()).await;
        // The pre-questionnaire, first with the origin left out (the browser itself keeps
        // an age out of the field's range from being sent).
        c.wait()
            .for_element(Locator::Id("age"))
            .await
            .expect("the age field");
        c.find(Locator::Id("age"))
            .await
            .expect("age")
            .send_keys("22")
            .await
            .expect("type");
        c.find(Locator::Id("major"))
            .await
            .expect("major")
            .send_keys("Robotics, BSc")
            .await
            .expect("type");
        for id in ["gender-Female", "robots-Yes"] {
            click(id.into()).await;
        }
        click("next".into()).await;
        let problems = c
            .wait()
            .for_element(Locator::Id("problems"))
            .await
            .expect("what was wrong");
        let text = problems.text().await.expect("text");
        assert!(text.contains("pre.origin: no answer"), "{text}");
        let kept = c
            .find(Locator::Id("age"))
            .await
            .expect("age")
            .prop("value")
            .await
            .expect("value");
        assert_eq!(kept.as_deref(), Some("22"), "what was typed is shown again");
        click("origin-South_Asia".into()).await;
        click("next".into()).await;
        // The talks go by themselves (the page reloads); then the choice.
        c.wait()
            .at_most(Duration::from_secs(30))
            .for_element(Locator::Id("q-chosen_robot"))
            .await
            .expect("the choice page");
        click("chosen_robot-Red_NAO".into()).await;
        click("next".into()).await;
        c.wait()
            .for_element(Locator::Id("q-similar"))
            .await
            .expect("the post-questionnaire");
        for (k, item) in POST.iter().enumerate() {
            click(format!("{item}-{}", 1 + k % 5)).await;
        }
        click("interesting-Red_NAO".into()).await;
        click("next".into()).await;
        c.wait()
            .for_element(Locator::Id("done"))
            .await
            .expect("the last page");
        c.close().await.expect("close");
    });
    let (store, _) = Store::open(&db).expect("the study file");
    let answers = store.answers(Some("C01")).expect("answers");
    let value = |q: &str, i: &str| {
        answers
            .iter()
            .find(|a| a.questionnaire == q && a.item == i)
            .map(|a| a.value.clone())
            .unwrap_or_else(|| panic!("{q}.{i} stored"))
    };
    assert_eq!(value("pre", "age"), "22");
    assert_eq!(value("pre", "major"), "Robotics, BSc");
    assert_eq!(value("pre", "origin"), "South Asia");
    assert_eq!(value("choice", "chosen_robot"), "Red NAO");
    for (k, item) in POST.iter().enumerate() {
        assert_eq!(value("post", item), (1 + k % 5).to_string(), "{item}");
    }
    let steps = store.steps("C01").expect("steps");
    assert!(
        steps[2].detail.contains("named Biryani"),
        "{}",
        steps[2].detail
    );
}

/// A protocol with a mistake is refused with exit 2, naming the place; nothing is written.
#[test]
fn a_bad_protocol_is_named_and_refused() {
    let dir = scratch("bad");
    let text = std::fs::read_to_string(example("homophily.study.yaml")).expect("example");
    let bad = dir.join("bad.study.yaml");
    std::fs::write(
        &bad,
        text.replace(
            "scale: likert5, subscale: Trust }",
            "scale: likert7, subscale: Trust }",
        ),
    )
    .expect("write");
    let db = dir.join("bad.db");
    let out = Command::new(BIN)
        .args(["study", "simulate"])
        .arg(&bad)
        .arg("--db")
        .arg(&db)
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("questionnaires.post.dependable") && err.contains("unknown scale likert7"),
        "{err}"
    );
    assert!(
        !db.exists(),
        "nothing written for a protocol that does not parse"
    );
}

/// A session answered from a file (`--answers`), the tasks run on the kinematic twin: the
/// JSON at the end has both runs, in the participant's order.
#[test]
fn a_session_answered_from_a_file_runs_both_tasks() {
    let dir = scratch("answers");
    let db = dir.join("t.db");
    let answers = dir.join("answers.yaml");
    let trial =
        "{ dependable: 4, reliable: 4, trust: 5, wary: 2, fluent: 4, slowed: 2, understood: 4 }";
    std::fs::write(
        &answers,
        format!(
            "consent: yes\npre: {{ age: 30, robots: \"No\" }}\ntrial@asks: {trial}\ntrial@waits: {trial}\nchoice: {{ again: the robot that waits }}\n"
        ),
    )
    .expect("answers");
    let study = example("team_trust.study.yaml");
    let out = teamtree(&[
        "study",
        "run",
        study.to_str().unwrap(),
        "--db",
        db.to_str().unwrap(),
        "--participant",
        "F01",
        "--answers",
        answers.to_str().unwrap(),
        "--backend",
        "kinematic",
        "--json",
    ]);
    let v: Value = serde_json::from_str(&out).expect("JSON");
    assert_eq!(v["done"], 7);
    assert_eq!(v["conditions"], serde_json::json!(["asks", "waits"]));
    let runs = v["runs"].as_array().expect("runs");
    assert_eq!(runs.len(), 2);
    assert!(runs.iter().all(|r| r["completed"] == true));
    assert_eq!(runs[0]["condition"], "asks");
    assert_eq!(
        runs[0]["collisions"], 2,
        "Fig. 4.5's two collisions, settled by asking"
    );
    assert_eq!(
        runs[1]["collisions"], 0,
        "the robot that waits never needs to ask"
    );
}
