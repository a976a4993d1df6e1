//! Three `teamtree agent` processes (timed executors) finish one task over DDS, on loopback
//! only (the test re-runs itself in a loopback-only network namespace): every behavior is
//! finished exactly once.

use std::collections::BTreeMap;
use std::process::Command;
use std::time::Instant;

use teamtree_drivers::netns::isolate;

#[test]
fn three_agent_processes_finish_the_task_once_each() {
    if !isolate("three_agent_processes_finish_the_task_once_each") {
        return;
    }
    let tree = "((PLACE cup)THEN((PLACE tea)AND(PLACE sugar)AND(PLACE milk)AND(PLACE spoon))THEN(PLACE tray))";
    let names = ["robot1", "robot2", "robot3"];
    let started = Instant::now();
    let children: Vec<_> = names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            Command::new(env!("CARGO_BIN_EXE_teamtree"))
                .args([
                    "agent",
                    "--name",
                    n,
                    "--tree",
                    tree,
                    "--domain",
                    "43",
                    "--only-network",
                    "127.0.0.1",
                    "--team",
                    &names.join(","),
                ])
                .args([
                    "--durations",
                    "0.5..1.5",
                    "--seed",
                    &(i + 1).to_string(),
                    "--max-time",
                    "90",
                    "--linger",
                    "2",
                ])
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .expect("spawn agent")
        })
        .collect();
    let outputs: Vec<_> = children
        .into_iter()
        .map(|c| c.wait_with_output().expect("agent output"))
        .collect();
    let wall = started.elapsed();
    let mut finished: BTreeMap<String, Vec<String>> = BTreeMap::new();
    let mut started_by: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for (n, o) in names.iter().zip(&outputs) {
        let text = String::from_utf8_lossy(&o.stdout);
        println!(
            "--- {n} (exit {:?}) ---\n{text}{}",
            o.status.code(),
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(o.status.success(), "{n} did not finish the task");
        assert!(
            text.lines().any(|l| l.ends_with(&format!("{n} task done"))),
            "{n} never saw the task done"
        );
        for l in text.lines() {
            let mut parts = l.splitn(3, ' ');
            let (_, who, rest) = (
                parts.next(),
                parts.next().unwrap_or(""),
                parts.next().unwrap_or(""),
            );
            if let Some(b) = rest.strip_prefix("finished ") {
                finished
                    .entry(b.to_string())
                    .or_default()
                    .push(who.to_string());
            }
            if let Some(b) = rest.strip_prefix("started ") {
                started_by
                    .entry(b.to_string())
                    .or_default()
                    .push(who.to_string());
            }
        }
    }
    let behaviors = [
        "PLACE cup",
        "PLACE tea",
        "PLACE sugar",
        "PLACE milk",
        "PLACE spoon",
        "PLACE tray",
    ];
    for b in behaviors {
        assert_eq!(
            finished.get(b).map(|v| v.len()),
            Some(1),
            "{b} finished by {:?}",
            finished.get(b)
        );
        assert_eq!(
            started_by.get(b).map(|v| v.len()),
            Some(1),
            "{b} started by {:?}",
            started_by.get(b)
        );
    }
    assert_eq!(finished.len(), behaviors.len());
    println!(
        "FIGURES: wall {:.2} s for 3 processes (incl. 2 s linger); finished by: {finished:?}",
        wall.as_secs_f64()
    );
}

/// GET `path` from `addr` (HTTP/1.1, loopback): the body.
fn http_get(addr: &str, path: &str) -> String {
    use std::io::{Read, Write};
    let mut c = std::net::TcpStream::connect(addr).expect("the view listens");
    write!(
        c,
        "GET {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n"
    )
    .expect("send");
    let mut out = String::new();
    c.read_to_string(&mut out).expect("reply");
    out.split_once("\r\n\r\n")
        .map(|(_, b)| b.to_string())
        .unwrap_or_default()
}

/// POST `body` to `path` on `addr` with the bearer `token`: the status line and the body.
fn http_post(addr: &str, path: &str, token: &str, body: &str) -> (String, String) {
    use std::io::{Read, Write};
    let mut c = std::net::TcpStream::connect(addr).expect("the view listens");
    write!(
        c,
        "POST {path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\nAuthorization: Bearer {token}\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    )
    .expect("send");
    let mut out = String::new();
    c.read_to_string(&mut out).expect("reply");
    let status = out.lines().next().unwrap_or_default().to_string();
    let body = out
        .split_once("\r\n\r\n")
        .map(|(_, b)| b.to_string())
        .unwrap_or_default();
    (status, body)
}

/// A robot's own page controls its arm: pause holds the behavior in hand (it ends later by
/// the pause) and starts nothing new until resume; stop ends the agent, not completed (exit 1),
/// while its teammate goes on. The agent's lines say each.
#[test]
fn a_robots_own_view_pauses_resumes_and_stops_it() {
    use std::io::BufRead;
    if !isolate("a_robots_own_view_pauses_resumes_and_stops_it") {
        return;
    }
    let tree =
        "((PLACE cup)AND(PLACE tea)AND(PLACE sugar)AND(PLACE milk)AND(PLACE spoon)AND(PLACE tray))";
    let names = ["robot1", "robot2"];
    let mut children: Vec<_> = names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            Command::new(env!("CARGO_BIN_EXE_teamtree"))
                .args(["agent", "--name", n, "--tree", tree, "--domain", "46"])
                .args(["--only-network", "127.0.0.1", "--team", &names.join(",")])
                .args(["--durations", "1.0..1.5", "--seed", &(i + 1).to_string()])
                .args(["--max-time", "60", "--linger", "1"])
                .args(if i == 0 { &["--serve"][..] } else { &[][..] })
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .expect("spawn agent")
        })
        .collect();
    let mut err = std::io::BufReader::new(children[0].stderr.take().expect("stderr")).lines();
    let (addr, token) = err
        .by_ref()
        .map_while(Result::ok)
        .find_map(|l| {
            let addr = l
                .split_whitespace()
                .find_map(|w| w.strip_prefix("http://"))?
                .trim_end_matches('/')
                .to_string();
            let token = l.split("token: ").nth(1)?.trim().to_string();
            Some((addr, token))
        })
        .expect("robot1 prints its view's address and token");
    std::thread::spawn(move || for _ in err.by_ref() {});
    let mut out = std::io::BufReader::new(children[0].stdout.take().expect("stdout")).lines();
    let mut seen: Vec<String> = Vec::new();
    let mut next_line = |seen: &mut Vec<String>| -> String {
        let l = out
            .next()
            .unwrap_or_else(|| panic!("robot1 ended early: {seen:?}"))
            .expect("stdout");
        seen.push(l.clone());
        l
    };
    // Pause as soon as robot1 is on a behavior.
    while !next_line(&mut seen).contains("robot1 started ") {}
    let control = |action: &str| {
        let (status, body) = http_post(
            &addr,
            "/api/control",
            &token,
            &format!("{{\"action\": \"{action}\"}}"),
        );
        assert!(status.contains("202"), "{action}: {status} {body}");
    };
    control("pause");
    while !next_line(&mut seen).contains("paused by the operator") {}
    let snap: serde_json::Value =
        serde_json::from_str(&http_get(&addr, "/api/snapshot")).expect("a JSON snapshot");
    assert_eq!(snap["controls"], true, "{snap}");
    assert_eq!(snap["status"], "paused", "{snap}");
    std::thread::sleep(std::time::Duration::from_secs(3));
    control("resume");
    while !next_line(&mut seen).contains("resumed by the operator") {}
    // The next start, then stop.
    while !next_line(&mut seen).contains("robot1 started ") {}
    control("stop");
    while !next_line(&mut seen).contains("stopped by the operator") {}
    let rest: Vec<String> = out.map_while(Result::ok).collect();
    seen.extend(rest);
    let status = children[0].wait().expect("robot1 exits");
    let _ = children[1].kill();
    let other = children.remove(1).wait_with_output().expect("robot2");
    let text = seen.join("\n");
    println!(
        "--- robot1 ---\n{text}\n--- robot2 ---\n{}",
        String::from_utf8_lossy(&other.stdout)
    );
    assert_eq!(
        status.code(),
        Some(1),
        "a stopped agent has not completed the task"
    );
    let time = |l: &str| l.split(' ').next().and_then(|t| t.parse::<f64>().ok());
    let at = |what: &str| {
        seen.iter()
            .position(|l| l.contains(what))
            .unwrap_or_else(|| panic!("no '{what}' in\n{text}"))
    };
    let (paused, resumed) = (at("paused by the operator"), at("resumed by the operator"));
    let first = at("robot1 started ");
    let label = seen[first]
        .split("started ")
        .nth(1)
        .expect("a label")
        .to_string();
    let finished = seen
        .iter()
        .position(|l| l.ends_with(&format!("robot1 finished {label}")))
        .unwrap_or_else(|| panic!("robot1 never finished {label}:\n{text}"));
    assert!(finished > resumed, "{label} finished while paused:\n{text}");
    let held = time(&seen[resumed])
        .zip(time(&seen[paused]))
        .map(|(r, p)| r - p);
    let took = time(&seen[finished])
        .zip(time(&seen[first]))
        .map(|(f, s)| f - s);
    assert!(
        held.is_some_and(|h| h >= 2.5) && took.zip(held).is_some_and(|(t, h)| t >= h + 0.9),
        "{label} took {took:?} s with {held:?} s paused (1.0-1.5 s of work):\n{text}"
    );
    assert!(
        !seen[paused..resumed]
            .iter()
            .any(|l| l.contains("robot1 started ")),
        "robot1 started something while paused:\n{text}"
    );
}

/// `teamtree view --ros-domain` watches two agent processes on DDS: it sees both, their work
/// as bars on the timing diagram (one per behavior, by whoever finished it) and every behavior
/// done in each one's state. The first agent serves a view of its own (`agent --serve`) that
/// hears the other too and, on a robot, takes controls.
#[test]
fn the_live_view_watches_a_team_on_its_domain() {
    use std::io::BufRead;
    if !isolate("the_live_view_watches_a_team_on_its_domain") {
        return;
    }
    let tree = "((PLACE cup)THEN((PLACE tea)AND(PLACE sugar)))";
    let mut view = Command::new(env!("CARGO_BIN_EXE_teamtree"))
        .args(["view", "--ros-domain", "44", "--tree", tree])
        .args(["--only-network", "127.0.0.1", "--for-secs", "120"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn the view");
    let mut lines = std::io::BufReader::new(view.stderr.take().expect("stderr")).lines();
    let first = lines.next().expect("a line").expect("stderr");
    let addr = first
        .split_whitespace()
        .find_map(|w| w.strip_prefix("http://"))
        .map(|w| w.trim_end_matches('/').to_string())
        .unwrap_or_else(|| panic!("no address in {first:?}"));
    std::thread::spawn(move || for _ in lines.by_ref() {});
    let names = ["robot1", "robot2"];
    let mut children: Vec<_> = names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            Command::new(env!("CARGO_BIN_EXE_teamtree"))
                .args(["agent", "--name", n, "--tree", tree, "--domain", "44"])
                .args(["--only-network", "127.0.0.1", "--team", &names.join(",")])
                .args(["--durations", "1.0..1.5", "--seed", &(i + 1).to_string()])
                .args(["--max-time", "60", "--linger", "3"])
                .args(if i == 0 { &["--serve"][..] } else { &[][..] })
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .expect("spawn agent")
        })
        .collect();
    // robot1's own view, while it works: both robots, and its controls.
    let mut err = std::io::BufReader::new(children[0].stderr.take().expect("stderr")).lines();
    let own = err
        .by_ref()
        .map_while(Result::ok)
        .find_map(|l| {
            l.split_whitespace()
                .find_map(|w| w.strip_prefix("http://"))
                .map(|w| w.trim_end_matches('/').to_string())
        })
        .expect("robot1 prints its view's address");
    // Keep reading: a closed pipe would end robot1 at its next warning.
    std::thread::spawn(move || for _ in err.by_ref() {});
    let deadline = Instant::now() + std::time::Duration::from_secs(30);
    loop {
        let snap: serde_json::Value =
            serde_json::from_str(&http_get(&own, "/api/snapshot")).expect("a JSON snapshot");
        let heard = snap["agents"].as_array().map_or(0, Vec::len);
        if heard == 2 {
            assert_eq!(snap["controls"], true);
            break;
        }
        assert!(Instant::now() < deadline, "robot1's view: {snap}");
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    let outputs: Vec<_> = children
        .into_iter()
        .map(|c| c.wait_with_output().expect("agent output"))
        .collect();
    let mut finished: BTreeMap<String, String> = BTreeMap::new();
    for (n, o) in names.iter().zip(&outputs) {
        assert!(o.status.success(), "{n} did not finish the task");
        for l in String::from_utf8_lossy(&o.stdout).lines() {
            let mut parts = l.splitn(3, ' ');
            let (_, who, rest) = (parts.next(), parts.next(), parts.next().unwrap_or(""));
            if let (Some(who), Some(b)) = (who, rest.strip_prefix("finished ")) {
                finished.insert(b.to_string(), who.to_string());
            }
        }
    }
    let snap: serde_json::Value =
        serde_json::from_str(&http_get(&addr, "/api/snapshot")).expect("a JSON snapshot");
    let _ = view.kill();
    let _ = view.wait();
    let agents: Vec<&str> = snap["agents"]
        .as_array()
        .expect("agents")
        .iter()
        .filter_map(|a| a["name"].as_str())
        .collect();
    assert_eq!(agents, names, "{snap}");
    for a in snap["agents"].as_array().expect("agents") {
        assert_eq!(
            a["done"].as_array().map(Vec::len),
            Some(3),
            "{} ends with every behavior done: {snap}",
            a["name"]
        );
    }
    let bars: BTreeMap<String, String> = snap["bars"]
        .as_array()
        .expect("bars")
        .iter()
        .filter(|b| b["outcome"] == "done")
        .map(|b| {
            (
                b["label"].as_str().unwrap_or_default().to_string(),
                b["agent"].as_str().unwrap_or_default().to_string(),
            )
        })
        .collect();
    assert_eq!(
        bars, finished,
        "the view's bars are the agents' own account"
    );
}

/// `teamtree view --ros-domain` hears what `teamtree run --ros-domain` publishes besides peer
/// states: the intent system's object status (the table ends with the apple done for
/// human1) and the dialogue turns (the collision question is in the transcript).
#[test]
fn the_live_view_on_a_domain_shows_object_status_and_dialogue() {
    use std::io::BufRead;
    if !isolate("the_live_view_on_a_domain_shows_object_status_and_dialogue") {
        return;
    }
    let root = env!("CARGO_MANIFEST_DIR");
    let tree = format!("{root}/examples/tea_table.tree");
    let mut view = Command::new(env!("CARGO_BIN_EXE_teamtree"))
        .args(["view", "--ros-domain", "47", "--tree", &tree])
        .args(["--only-network", "127.0.0.1", "--for-secs", "120"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn the view");
    let mut lines = std::io::BufReader::new(view.stderr.take().expect("stderr")).lines();
    let first = lines.next().expect("a line").expect("stderr");
    let addr = first
        .split_whitespace()
        .find_map(|w| w.strip_prefix("http://"))
        .map(|w| w.trim_end_matches('/').to_string())
        .unwrap_or_else(|| panic!("no address in {first:?}"));
    std::thread::spawn(move || for _ in lines.by_ref() {});
    // Discovery first: the run's publisher is volatile, a late reader misses what came before.
    std::thread::sleep(std::time::Duration::from_secs(2));
    let run = Command::new(env!("CARGO_BIN_EXE_teamtree"))
        .args(["run", &format!("{root}/examples/tea_table.scenario.yaml")])
        .args(["--backend", "kinematic", "--json"])
        .args(["--ros-domain", "47", "--only-network", "127.0.0.1"])
        // At the wall clock's pace, as in a lab: unpaced, the twin publishes a run's worth of
        // samples in a second and exits before a volatile keep-last-100 writer delivers them.
        .args(["--serve", "--pace", "1", "--linger", "1"])
        .output()
        .expect("run");
    assert!(
        run.status.success(),
        "the run: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).expect("the report");
    let deadline = Instant::now() + std::time::Duration::from_secs(10);
    let snap = loop {
        let snap: serde_json::Value =
            serde_json::from_str(&http_get(&addr, "/api/snapshot")).expect("a JSON snapshot");
        let apple_done = snap["objects"].as_array().is_some_and(|rows| {
            rows.iter()
                .any(|r| r["person"] == "human1" && r["object"] == "apple" && r["done"] == true)
        });
        if apple_done || Instant::now() > deadline {
            break snap;
        }
        std::thread::sleep(std::time::Duration::from_millis(200));
    };
    let _ = view.kill();
    let _ = view.wait();
    let rows = snap["objects"].as_array().expect("objects");
    assert!(
        rows.iter()
            .any(|r| r["person"] == "human1" && r["object"] == "apple" && r["done"] == true),
        "the table ends with the apple done for human1: {snap}"
    );
    let said: Vec<&str> = snap["lines"]
        .as_array()
        .expect("lines")
        .iter()
        .filter_map(|l| l["text"].as_str())
        .collect();
    let asked = report["dialogue"]
        .as_array()
        .map(|turns| {
            turns
                .iter()
                .filter_map(|t| t["text"].as_str())
                .filter(|t| t.ends_with('?'))
                .map(str::to_string)
                .collect::<Vec<_>>()
        })
        .unwrap_or_default();
    assert!(!asked.is_empty(), "the run asked nothing: {report}");
    for q in &asked {
        assert!(
            said.contains(&q.as_str()),
            "'{q}' is not in the page's transcript: {said:?}"
        );
    }
}
