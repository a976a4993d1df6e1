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
    let ifs = interfaces();
    if !ifs.is_empty() && ifs.iter().all(|i| i == "lo") {
        return true;
    }
    assert!(
        std::env::var_os("TEAMTREE_NETNS_CHILD").is_none(),
        "re-run in a new namespace but it has interfaces {ifs:?}"
    );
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
    assert!(
        out.status.success(),
        "{test} failed inside the namespace (needs root for `unshare --net`, or run the tests under shared/scripts/netns-run)"
    );
    assert!(
        stdout.contains("1 passed"),
        "{test} did not run inside the namespace"
    );
    false
}
