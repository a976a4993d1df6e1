//! Keep every DDS participant of a test on this machine: [`isolate`] re-runs a test inside a
//! fresh loopback-only network namespace. Used by the DDS integration tests of this crate and
//! of the root package (the `teamtree agent` processes).

use std::process::Command;

/// Network interfaces of this process's namespace.
fn interfaces() -> Vec<String> {
    let text = std::fs::read_to_string("/proc/self/net/dev").unwrap_or_default();
    text.lines()
        .skip(2)
        .filter_map(|l| l.split(':').next())
        .map(|s| s.trim().to_string())
        .collect()
}

/// `true`: run the test body in this process (only `lo` here). `false`: the body already ran,
/// and passed, in a child of this test binary inside a fresh loopback-only network namespace
/// (`unshare --net`, `lo` up with a multicast route), so discovery never leaves the machine.
pub fn isolate(test: &str) -> bool {
    isolate_tries(test, 1)
}

/// As [`isolate`], running the child up to `tries` times until it passes: for a test of
/// several processes on the wall clock whose known races (named where it is used) a loaded
/// machine makes likelier. Every failed try's output is printed.
pub fn isolate_tries(test: &str, tries: u32) -> bool {
    let ifs = interfaces();
    if !ifs.is_empty() && ifs.iter().all(|i| i == "lo") {
        return true;
    }
    assert!(
        std::env::var_os("TEAMTREE_NETNS_CHILD").is_none(),
        "re-run in a new namespace but it has interfaces {ifs:?}"
    );
    let tries = tries.max(1);
    for k in 1..=tries {
        let (passed, ran) = run_in_namespace(test);
        if passed {
            assert!(ran, "{test} did not run inside the namespace");
            return false;
        }
        if k < tries {
            eprintln!("--- {test}: try {k} of {tries} failed (see above); trying again ---");
        }
    }
    panic!(
        "{test} failed inside the namespace (needs root for `unshare --net`, or run the tests under shared/scripts/netns-run)"
    );
}

/// Run `test` alone in a child inside a fresh loopback-only namespace: whether it passed, and
/// whether it ran there at all.
fn run_in_namespace(test: &str) -> (bool, bool) {
    let exe = std::env::current_exe().expect("test binary path");
    let script = "ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo && exec \"$0\" \"$@\"";
    let out = Command::new("unshare")
        .args(["--net", "--", "sh", "-c", script])
        .arg(&exe)
        .args([
            test,
            "--exact",
            "--include-ignored",
            "--nocapture",
            "--test-threads=1",
        ])
        .env("TEAMTREE_NETNS_CHILD", "1")
        .output()
        .expect(
            "cannot run unshare (util-linux); DDS tests need a loopback-only network namespace",
        );
    let stdout = String::from_utf8_lossy(&out.stdout);
    println!("--- {test} in a loopback-only namespace ---\n{stdout}");
    eprintln!("{}", String::from_utf8_lossy(&out.stderr));
    (out.status.success(), stdout.contains("1 passed"))
}
