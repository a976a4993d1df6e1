//! The live view in a real browser: Debian's headless Chromium driven through ChromeDriver
//! (WebDriver, fantoccini) while `teamtree run --serve --answers page` runs the tea table of
//! Fig. 4.5 on the kinematic twin. The page shows both arms', the witness' and the person's
//! trees, their nodes change state as the run goes, a wrong token is refused and changes
//! nothing, pause holds the run's clock, the two collision questions appear and the answers
//! clicked on the page settle them the way they say; the end states on the page are the
//! report's. A screenshot of the end is kept under the test's target folder. A recorded run
//! replayed with `teamtree view RUN.mcap` ends in the report's states, and its slider goes
//! back to the start and forth to the end.

use std::collections::{BTreeMap, BTreeSet};
use std::io::{BufRead, BufReader, Read};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod browser;

use browser::{browser, chromedriver, Reaped};
use fantoccini::{Client, Locator};
use serde_json::Value;

/// What the page's script knows, read from the page.
async fn page(c: &Client, js: &str) -> Value {
    c.execute(js, vec![]).await.expect("script on the page")
}

/// Each agent panel's node states, as drawn: agent -> node -> state.
async fn drawn_states(c: &Client) -> BTreeMap<String, BTreeMap<u64, String>> {
    let v = page(
        c,
        "const out = {};
         for (const box of document.querySelectorAll('.agent')) {
           const s = {};
           for (const g of box.querySelectorAll('g.node')) s[g.dataset.node] = g.dataset.state;
           out[box.dataset.agent] = s;
         }
         return out;",
    )
    .await;
    serde_json::from_value::<BTreeMap<String, BTreeMap<String, String>>>(v)
        .expect("states")
        .into_iter()
        .map(|(a, s)| {
            let s = s
                .into_iter()
                .map(|(n, st)| (n.parse().expect("node id"), st))
                .collect();
            (a, s)
        })
        .collect()
}

async fn set_token(c: &Client, token: &str) {
    let input = c.find(Locator::Id("token")).await.expect("token field");
    input.clear().await.expect("clear");
    input.send_keys(token).await.expect("type the token");
}

async fn click(c: &Client, id: &str) {
    c.find(Locator::Id(id))
        .await
        .expect("button")
        .click()
        .await
        .expect("click");
}

async fn text_of(c: &Client, id: &str) -> String {
    c.find(Locator::Id(id))
        .await
        .expect("element")
        .text()
        .await
        .expect("text")
}

/// `teamtree ARGS` serving a page: the process, the page's address and token (from the line
/// on standard error "live view: http://127.0.0.1:PORT/  token: HEX"), and its stdout.
fn served(args: &[&str]) -> (Reaped, String, String, std::process::ChildStdout) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_teamtree"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("teamtree");
    let stdout = child.stdout.take().expect("stdout");
    let stderr = child.stderr.take().expect("stderr");
    let child = Reaped(child);
    let mut lines = BufReader::new(stderr).lines();
    let first = lines
        .by_ref()
        .map_while(Result::ok)
        .find(|l| l.starts_with("live view: "))
        .expect("the live view's address on stderr");
    let url = first
        .split_whitespace()
        .find(|w| w.starts_with("http://127.0.0.1:"))
        .unwrap_or_else(|| panic!("no address in {first:?}"))
        .to_string();
    let token = first
        .rsplit("token: ")
        .next()
        .unwrap_or_default()
        .trim()
        .to_string();
    assert_eq!(token.len(), 32, "{first:?}");
    std::thread::spawn(move || for _ in lines.by_ref() {});
    (child, url, token, stdout)
}

/// Wait until the page has drawn the tea table's four members.
async fn four_members(c: &Client) {
    let want: BTreeSet<String> = ["human1", "lab", "left", "right"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        let agents: BTreeSet<String> = drawn_states(c).await.into_keys().collect();
        if agents == want {
            return;
        }
        assert!(Instant::now() < deadline, "the page drew {agents:?}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// A browser profile folder; on drop, the Chromium that used it is ended (chromedriver killed
/// by its guard leaves its browser running) and the folder removed.
struct Profile(PathBuf);

impl Profile {
    fn path(&self) -> &std::path::Path {
        &self.0
    }
}

impl Drop for Profile {
    fn drop(&mut self) {
        let _ = Command::new("pkill")
            .args(["-f", &format!("user-data-dir={}", self.0.display())])
            .status();
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn profile(name: &str) -> Profile {
    Profile(std::env::temp_dir().join(format!("teamtree-{name}-{}", std::process::id())))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_follows_a_run_and_its_answers_settle_the_collisions() {
    let (run, url, token, stdout) = served(&[
        "run",
        "examples/tea_table.scenario.yaml",
        "--backend",
        "kinematic",
        "--json",
        "--serve",
        "--answers",
        "page",
        // Half the wall clock: the page's answers come a browser round trip after each
        // question, and on a loaded machine that took long enough in simulated time at pace 1
        // for the run to go another way (the person held still past the apple collision).
        "--pace",
        "0.5",
        "--linger",
        "60",
    ]);
    let (_driver, port) = chromedriver();
    let profile = profile("live-view");
    let c = browser(port, profile.path()).await;
    c.goto(&url).await.expect("the page");
    four_members(&c).await;

    // A wrong token is refused and changes nothing.
    set_token(&c, "0123456789abcdef0123456789abcdef").await;
    click(&c, "pause").await;
    tokio::time::sleep(Duration::from_millis(600)).await;
    let notice = text_of(&c, "notice").await;
    assert!(notice.contains("token"), "the page says why: {notice:?}");
    assert_eq!(text_of(&c, "status").await, "running");

    // Pause holds the run's clock; resume lets it go on.
    set_token(&c, &token).await;
    click(&c, "pause").await;
    let deadline = Instant::now() + Duration::from_secs(5);
    while text_of(&c, "status").await != "paused" {
        assert!(Instant::now() < deadline, "never paused");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let t0 = page(&c, "return window.teamtreeView.t;").await;
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let t1 = page(&c, "return window.teamtreeView.t;").await;
    assert_eq!(t0, t1, "the clock stood still while paused");
    click(&c, "resume").await;

    // Answer what is asked the way Fig. 4.5's person does: the robot takes the cup, the
    // person keeps the apple. Watch the node states change meanwhile.
    let mut answered = Vec::new();
    let mut seen: BTreeMap<(String, u64), BTreeSet<String>> = BTreeMap::new();
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        // The open question first: a person answers before looking around.
        let open = page(&c, "return window.teamtreeView.question;").await;
        if let Some(id) = open.get("id").and_then(Value::as_u64) {
            if !answered.iter().any(|(q, _)| *q == id) {
                let text = text_of(&c, "question-text").await;
                let yes = text.contains("cup");
                click(&c, if yes { "answer-yes" } else { "answer-no" }).await;
                answered.push((id, text));
            }
        }
        for (agent, states) in drawn_states(&c).await {
            for (node, st) in states {
                seen.entry((agent.clone(), node)).or_default().insert(st);
            }
        }
        let status = text_of(&c, "status").await;
        if status == "finished" || status == "stopped" {
            assert_eq!(status, "finished");
            break;
        }
        assert!(Instant::now() < deadline, "the run did not finish");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    assert!(
        answered.len() >= 2,
        "both collision questions were put on the page: {answered:?}"
    );
    // PLACE cup on the left arm's panel went from inactive through working to done.
    let tree = page(&c, "return window.teamtreeView.tree;").await;
    let cup = tree["nodes"]
        .as_array()
        .expect("nodes")
        .iter()
        .find(|n| n["label"] == "PLACE cup")
        .and_then(|n| n["id"].as_u64())
        .expect("PLACE cup");
    let cup_states = &seen[&("left".to_string(), cup)];
    for st in ["working", "done"] {
        assert!(
            cup_states.contains(st),
            "left's PLACE cup was {cup_states:?}"
        );
    }
    // Hovering a node tells its activation level and potential for that agent.
    let node = format!(".agent[data-agent=left] g.node[data-node='{cup}']");
    page(
        &c,
        &format!(
            "document.querySelector(\"{node}\").dispatchEvent(new MouseEvent('mouseover', {{ bubbles: true }})); return true;"
        ),
    )
    .await;
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let title = page(
            &c,
            &format!("return document.querySelector(\"{node} title\").textContent;"),
        )
        .await;
        let title = title.as_str().unwrap_or_default().to_string();
        if title.contains("activation level") && title.contains("potential") {
            assert!(title.starts_with("PLACE cup"), "{title}");
            break;
        }
        assert!(Instant::now() < deadline, "hover: {title:?}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    // The arms' joints, as the twin reports them.
    let joints = page(
        &c,
        "return [...document.querySelectorAll('#joints tbody tr')].map(r => r.dataset.joint);",
    )
    .await;
    let joints: Vec<String> = serde_json::from_value(joints).expect("joint rows");
    assert!(
        ["left_s0", "left_w2", "right_s0", "right_w2"]
            .iter()
            .all(|j| joints.iter().any(|n| n == j)),
        "{joints:?}"
    );
    let end = drawn_states(&c).await;
    // The object status table: the intent system's belief about the person and each object.
    let rows = page(
        &c,
        "return [...document.querySelectorAll('#objects tbody tr')].map(r => [r.dataset.person, r.dataset.object, r.dataset.done]);",
    )
    .await;
    let rows: Vec<(String, String, String)> = serde_json::from_value(rows).expect("rows");
    assert!(
        rows.iter()
            .any(|(p, o, done)| p == "human1" && o == "apple" && done == "true"),
        "{rows:?}"
    );

    let shots = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("live_view");
    std::fs::create_dir_all(&shots).expect("artifact folder");
    let png = c.screenshot().await.expect("screenshot");
    std::fs::write(shots.join("tea_table.png"), &png).expect("screenshot written");
    println!("screenshot: {}", shots.join("tea_table.png").display());

    // Stop ends the linger; the report is the run's.
    click(&c, "stop").await;
    let _ = c.close().await;
    let mut out = String::new();
    let mut stdout = stdout;
    stdout.read_to_string(&mut out).expect("report");
    drop(run);
    let report: Value = serde_json::from_str(out.trim()).expect("one JSON report");
    assert_eq!(report["completed"], true, "{report}");
    let settled: Vec<(String, String)> = report["collisions"]
        .as_array()
        .expect("collisions")
        .iter()
        .map(|c| {
            (
                c["object"].as_str().unwrap_or_default().to_string(),
                c["resolution"].as_str().unwrap_or_default().to_string(),
            )
        })
        .collect();
    assert!(
        settled.contains(&("cup".into(), "robot-continues".into())),
        "{settled:?}"
    );
    assert!(
        settled.contains(&("apple".into(), "human-continues".into())),
        "{settled:?}"
    );
    // The answers came from the page, not the simulated person.
    let heard: Vec<&str> = report["dialogue"]
        .as_array()
        .expect("dialogue")
        .iter()
        .filter(|t| t["speaker"] == "human1")
        .filter_map(|t| t["text"].as_str())
        .collect();
    assert!(heard.contains(&"Yes") && heard.contains(&"No"), "{heard:?}");
    // Every behavior ends done on every member's panel, as in the report.
    for (agent, states) in &end {
        for b in tree["behaviors"].as_array().expect("behaviors") {
            let b = b.as_u64().expect("id");
            assert_eq!(states[&b], "done", "{agent}'s node {b}");
        }
    }
}

/// Chromium on the page at `url` with `token` typed in: the driver and the profile (kept
/// for as long as the browser is used) and the client.
async fn page_with_token(url: &str, token: &str, name: &str) -> (Reaped, Profile, Client) {
    let (driver, port) = chromedriver();
    let profile = profile(name);
    let c = browser(port, profile.path()).await;
    c.goto(url).await.expect("the page");
    set_token(&c, token).await;
    (driver, profile, c)
}

/// Each drawn panel's node states: agent -> node -> state.
type Panels = BTreeMap<String, BTreeMap<u64, String>>;

/// Answer the page's open questions in order with `answers` ("Yes"/"No"), each after checking
/// it with `check` (question text, the page's drawn panels); returns the questions asked.
async fn answer_in_turn(
    c: &Client,
    answers: &[&str],
    check: &mut dyn FnMut(&str, &Panels, &Value),
) -> Vec<String> {
    let mut asked: Vec<(u64, String)> = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(60);
    while asked.len() < answers.len() {
        let open = page(c, "return window.teamtreeView.question;").await;
        if let Some(id) = open.get("id").and_then(Value::as_u64) {
            if !asked.iter().any(|(q, _)| *q == id) {
                let text = text_of(c, "question-text").await;
                let tree = page(c, "return window.teamtreeView.tree;").await;
                // A new tree comes with the question: drawn at the page's next frame.
                let drawn_by = Instant::now() + Duration::from_secs(5);
                let mut panels = drawn_states(c).await;
                while panels.is_empty() && Instant::now() < drawn_by {
                    tokio::time::sleep(Duration::from_millis(50)).await;
                    panels = drawn_states(c).await;
                }
                check(&text, &panels, &tree);
                let a = answers[asked.len()];
                click(
                    c,
                    if a == "Yes" {
                        "answer-yes"
                    } else {
                        "answer-no"
                    },
                )
                .await;
                asked.push((id, text));
            }
        }
        assert!(Instant::now() < deadline, "asked only {asked:?}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    asked.into_iter().map(|(_, q)| q).collect()
}

/// The labels of the tree's behaviors as the page knows them.
fn behavior_labels(tree: &Value) -> BTreeSet<String> {
    let nodes = tree["nodes"].as_array().cloned().unwrap_or_default();
    nodes
        .iter()
        .filter(|n| n["kind"] == "behavior")
        .filter_map(|n| n["label"].as_str().map(str::to_string))
        .collect()
}

/// Seed chapter 7 from the page: "I am thirsty" chooses tea making; the page draws the chosen
/// skill's tree (with the sugar) while nobody is on it, the refinement questions come on the
/// page, and Yes (tea) then No (sugar) make the tree that runs: no sugar in it, on the page
/// and in the report.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_skills_refinement_is_answered_on_the_page() {
    let (run, url, token, stdout) = served(&[
        "run",
        "examples/thirsty.scenario.yaml",
        "--backend",
        "kinematic",
        "--json",
        "--serve",
        "--answers",
        "page",
        "--pace",
        "0",
        "--linger",
        "2",
    ]);
    let (_driver, _profile, c) = page_with_token(&url, &token, "refine").await;
    let mut panels_seen = Vec::new();
    let asked = answer_in_turn(&c, &["Yes", "No"], &mut |_, panels, tree| {
        panels_seen.push(panels.keys().cloned().collect::<Vec<_>>());
        assert!(
            behavior_labels(tree).contains("PLACE sugar"),
            "the chosen skill's tree is drawn before the answers: {tree}"
        );
    })
    .await;
    assert!(
        panels_seen
            .iter()
            .all(|p| p == &["proposed tree".to_string()]),
        "the tree alone while nobody is on it: {panels_seen:?}"
    );
    assert!(asked[1].contains("sugar"), "{asked:?}");
    let mut out = String::new();
    let mut stdout = stdout;
    stdout.read_to_string(&mut out).expect("report");
    let tree = page(&c, "return window.teamtreeView.tree;").await;
    let _ = c.close().await;
    drop(run);
    let report: Value = serde_json::from_str(out.trim()).expect("one JSON report");
    assert_eq!(report["completed"], true, "{report}");
    let ran: BTreeSet<&str> = report["executions"]
        .as_array()
        .expect("executions")
        .iter()
        .filter_map(|e| e["object"].as_str())
        .collect();
    assert!(ran.contains("tea") && !ran.contains("sugar"), "{ran:?}");
    assert!(
        !behavior_labels(&tree).contains("PLACE sugar")
            && behavior_labels(&tree).contains("PLACE tea"),
        "the page shows the tree that ran: {tree}"
    );
}

/// Seed 6.3.2 from the page: the learned tree is drawn and the questions asked there: first
/// what the demonstrations leave open (was the first a mistake? may the top come before the
/// last bar? No to both), then the confirmation; No learns again (the tree on the page is
/// replaced), Yes runs it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_learned_tree_is_confirmed_on_the_page() {
    let (learn, url, token, stdout) = served(&[
        "learn",
        "examples/fig6_2_demos.yaml",
        "--confirm",
        "--serve",
        "--agents",
        "robot1,robot2",
    ]);
    let (_driver, _profile, c) = page_with_token(&url, &token, "confirm").await;
    let mut drawn = Vec::new();
    let asked = answer_in_turn(&c, &["No", "No", "No", "Yes"], &mut |_, panels, tree| {
        assert_eq!(
            panels.keys().collect::<Vec<_>>(),
            ["proposed tree"],
            "{panels:?}"
        );
        drawn.push(behavior_labels(tree));
    })
    .await;
    let _ = c.close().await;
    let mut out = String::new();
    let mut stdout = stdout;
    stdout.read_to_string(&mut out).expect("output");
    drop(learn);
    assert!(
        asked[0].starts_with("Was this demonstration a mistake: ")
            && asked[1].starts_with("May I also do it in this order: ")
            && asked[2..]
                .iter()
                .all(|q| q.starts_with("Is this the task you showed me?")),
        "{asked:?}"
    );
    let legs: BTreeSet<String> = ["PLACE blue_leg", "PLACE green_leg", "PLACE orange_top"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for d in &drawn {
        assert!(d.is_superset(&legs), "the learned tree is drawn: {d:?}");
    }
    assert_eq!(
        out.matches("robot: Is this the task you showed me?")
            .count(),
        2,
        "No learned again, Yes ran it: {out}"
    );
    assert!(
        out.contains("robot: Alright, let's do it.") && out.contains("invariants: all hold"),
        "{out}"
    );
}

/// A fault dialogue from the page: the arm drops the cup it carries (injected), "I dropped
/// the cup. Can we try again?" comes on the page, and the page's Yes settles it as
/// robot_retry in the report.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_fault_question_is_answered_on_the_page() {
    let dir = std::env::temp_dir().join(format!("teamtree-fault-page-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let scenario = dir.join("drop.scenario.yaml");
    std::fs::write(
        &scenario,
        "tree: \"(PLACE cup)\"\nallocation: seed\nagents:\n  robots: [{ name: left, arm: left }]\n  humans: [{ name: human1, start_after: 60.0 }]\nobjects:\n  - { name: cup, pose: [0.0, 0.10, 0.04], target: [-0.15, 0.0, 0.04] }\nfaults:\n  - { at: 6.0, agent: left, kind: drop }\nmax_time: 60\n",
    )
    .expect("scenario written");
    let (run, url, token, stdout) = served(&[
        "run",
        &scenario.to_string_lossy(),
        "--backend",
        "kinematic",
        "--json",
        "--serve",
        "--answers",
        "page",
        "--pace",
        "1",
        "--linger",
        "2",
    ]);
    let (_driver, _profile, c) = page_with_token(&url, &token, "fault").await;
    let mut asked: Vec<(u64, String)> = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        let open = page(&c, "return window.teamtreeView.question;").await;
        if let Some(id) = open.get("id").and_then(Value::as_u64) {
            if !asked.iter().any(|(q, _)| *q == id) {
                let text = text_of(&c, "question-text").await;
                click(&c, "answer-yes").await;
                asked.push((id, text));
            }
        }
        let status = text_of(&c, "status").await;
        if status == "finished" || status == "stopped" {
            break;
        }
        assert!(
            Instant::now() < deadline,
            "the run did not finish: {asked:?}"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let _ = c.close().await;
    let mut out = String::new();
    let mut stdout = stdout;
    stdout.read_to_string(&mut out).expect("report");
    drop(run);
    let report: Value = serde_json::from_str(out.trim()).expect("one JSON report");
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(
        asked.first().map(|(_, q)| q.as_str()),
        Some("I dropped the cup. Can we try again?"),
        "the fault's question came on the page: {asked:?}"
    );
    let faults = report["faults"].as_array().expect("faults");
    let dropped = faults
        .iter()
        .find(|f| {
            f["what"]
                .as_str()
                .is_some_and(|w| w.starts_with("dropped the cup"))
        })
        .unwrap_or_else(|| panic!("the dropped cup: {faults:?}"));
    assert_eq!(dropped["resolution"], "robot_retry", "{faults:?}");
    let heard: Vec<&str> = report["dialogue"]
        .as_array()
        .expect("dialogue")
        .iter()
        .filter(|t| t["speaker"] == "human1")
        .filter_map(|t| t["text"].as_str())
        .collect();
    assert_eq!(heard.first(), Some(&"Yes"), "the page's answer: {heard:?}");
    assert_eq!(report["completed"], true, "{report}");
}

/// A recorded run replayed: the end shows the report's states and who did what; the slider
/// takes the page back to the start (nothing done) and forth to the end.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_replayed_bag_ends_in_the_reports_states() {
    let dir = profile("replay-bag");
    std::fs::create_dir_all(dir.path()).expect("folder");
    let bag = dir.path().join("tea_table.mcap");
    let out = Command::new(env!("CARGO_BIN_EXE_teamtree"))
        .args([
            "run",
            "examples/tea_table.scenario.yaml",
            "--backend",
            "kinematic",
            "--json",
            "--record",
        ])
        .arg(&bag)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("teamtree run");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Value = serde_json::from_slice(&out.stdout).expect("report");
    let bag_arg = bag.to_string_lossy().to_string();
    let (_view, url, _token, _) = served(&["view", &bag_arg, "--for-secs", "120"]);
    let (_driver, port) = chromedriver();
    let c = browser(port, &dir.path().join("browser")).await;
    c.goto(&url).await.expect("the page");
    four_members(&c).await;

    let tree = page(&c, "return window.teamtreeView.tree;").await;
    let behaviors: Vec<u64> = tree["behaviors"]
        .as_array()
        .expect("behaviors")
        .iter()
        .filter_map(Value::as_u64)
        .collect();
    let all_done = |states: &BTreeMap<String, BTreeMap<u64, String>>| {
        states.values().all(|s| {
            behaviors
                .iter()
                .all(|b| s.get(b).map(String::as_str) == Some("done"))
        })
    };
    assert!(
        all_done(&drawn_states(&c).await),
        "{:?}",
        drawn_states(&c).await
    );
    // Who placed what, from the drawn bars, is the report's.
    let drawn = page(
        &c,
        "const out = {};
         for (const r of document.querySelectorAll('#timing rect.bar[data-outcome=done]')) {
           const b = window.teamtreeView.bars[r.dataset.bar];
           (out[r.dataset.agent] = out[r.dataset.agent] || []).push(b.label.replace(/^PLACE /, ''));
         }
         return out;",
    )
    .await;
    for a in report["agents"].as_array().expect("agents") {
        let name = a["name"].as_str().expect("name");
        let mut want: Vec<&str> = a["done"]
            .as_array()
            .expect("done")
            .iter()
            .filter_map(Value::as_str)
            .collect();
        let mut got: Vec<&str> = drawn[name]
            .as_array()
            .map(|v| v.iter().filter_map(Value::as_str).collect())
            .unwrap_or_default();
        want.sort();
        got.sort();
        assert_eq!(got, want, "{name}: drawn {drawn}");
    }

    // Back to the start, then to the end.
    for (to, done) in [("0", false), ("seek.max", true)] {
        page(
            &c,
            &format!(
                "const seek = document.getElementById('seek');
                 seek.value = {to};
                 seek.dispatchEvent(new Event('input'));
                 return true;"
            ),
        )
        .await;
        let deadline = Instant::now() + Duration::from_secs(10);
        loop {
            let states = drawn_states(&c).await;
            let any_done = states.values().any(|s| {
                behaviors
                    .iter()
                    .any(|b| s.get(b).map(String::as_str) == Some("done"))
            });
            if (done && all_done(&states)) || (!done && !any_done && states.len() == 4) {
                break;
            }
            assert!(Instant::now() < deadline, "seek to {to}: {states:?}");
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }
    let _ = c.close().await;
}

fn stats(v: &Value) -> (f64, f64, f64, usize) {
    let mut xs: Vec<f64> = v
        .as_array()
        .map(|a| a.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default();
    xs.sort_by(f64::total_cmp);
    let at = |p: f64| {
        xs.get(((xs.len().max(1) - 1) as f64 * p).round() as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    (
        at(0.5),
        at(0.99),
        xs.last().copied().unwrap_or(f64::NAN),
        xs.len(),
    )
}

/// Benchmark (run with `--ignored --nocapture`, release): the page in Chromium with 8 agents on
/// a 1 000-behavior tree, 80 state changes a second (`teamtree bench view`): how long one frame
/// takes to draw what came, and how long from the server sending an update to the frame that
/// drew it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore]
async fn bench_the_page_with_8_agents_on_1000_behaviors() {
    let (bench, url, _, stdout) = served(&[
        "bench",
        "view",
        "--agents",
        "8",
        "--behaviors",
        "1000",
        "--rate",
        "10",
        "--secs",
        "15",
        "--serve-wait",
        "6",
        "--json",
    ]);
    let (_driver, port) = chromedriver();
    let profile = profile("bench-view");
    let c = browser(port, profile.path()).await;
    c.goto(&url).await.expect("the page");
    // Steady state: measured once the eight trees are drawn (their first drawing is the
    // costly frame, reported apart).
    let deadline = Instant::now() + Duration::from_secs(60);
    while drawn_states(&c).await.len() < 8 {
        assert!(Instant::now() < deadline, "the page never drew eight trees");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let first = page(
        &c,
        "const v = window.teamtreeView; const m = Math.max(...v.frameMs); v.frameMs = []; v.latencyMs = []; return m;",
    )
    .await;
    let mut out = String::new();
    let mut stdout = stdout;
    stdout.read_to_string(&mut out).expect("the bench's report");
    drop(bench);
    let frames = page(&c, "return window.teamtreeView.frameMs;").await;
    let lat = page(&c, "return window.teamtreeView.latencyMs;").await;
    let (f50, f99, fmax, nf) = stats(&frames);
    let (l50, l99, lmax, nl) = stats(&lat);
    println!("FIGURES: server side {}", out.trim());
    println!(
        "FIGURES: Chromium, 8 agents x 1000 behaviors: costliest frame while the 8 trees were first drawn {first} ms; steady state; \
         per frame median {f50:.2} ms, p99 {f99:.2} ms, max {fmax:.2} ms ({nf} frames); \
         server send -> drawn median {l50:.1} ms, p99 {l99:.1} ms, max {lmax:.1} ms ({nl} events)"
    );
    let _ = c.close().await;
    assert!(nf > 0 && nl > 0);
}
