//! DDS Security for the team topic (`teamtree agent --security DIR`, cargo feature `security`).
//!
//! The test makes a PKI with openssl (package openssl): an identity CA, a permissions CA, a
//! governance document (join access control, discovery/liveliness/RTPS and data encrypted) and
//! a permissions document granting robot1 and robot2, both signed with S/MIME by the
//! permissions CA; one enclave directory per agent under the SROS2 file names. A rogue enclave
//! claims to be robot2 with a certificate from a different CA.
//!
//! The product build (`teamtree`) always has the feature; a build of teamtree-drivers
//! without it refuses `--security` with a message saying how to get it (drivers/src/node.rs).

mod agents;

use std::process::Command;

mod secure {
    use super::agents::{self, Spec, Team};
    use super::Command;
    use teamtree_drivers::netns::isolate;

    use std::net::{IpAddr, Ipv4Addr};
    use std::path::{Path, PathBuf};
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    use std::time::{Duration, Instant};

    use teamtree_drivers::types::PeerState;
    use teamtree_drivers::{DdsConfig, DdsTransport, DriverError, SECURITY_FILES};
    use teamtree_runtime::{AgentId, AgentKind, PeerMessage, Transport};
    use teamtree_tree::FlatTree;

    const TREE: &str = "((PLACE cup)THEN((PLACE tea)AND(PLACE sugar)))";

    fn openssl(dir: &Path, args: &str) {
        let out = Command::new("sh")
            .current_dir(dir)
            .args(["-c", &format!("openssl {args}")])
            .output()
            .expect("run openssl (Debian package openssl)");
        assert!(
            out.status.success(),
            "openssl {args}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }

    fn governance() -> String {
        r#"<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
"#
        .to_string()
    }

    fn permissions(names: &[&str]) -> String {
        let grants: String = names
            .iter()
            .map(|n| {
                format!(
                    r#"    <grant name="{n}_grant">
      <subject_name>CN={n}</subject_name>
      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2100-01-01T00:00:00</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>232</max></id_range></domains>
        <publish><topics><topic>*</topic></topics></publish>
        <subscribe><topics><topic>*</topic></topics></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
"#
                )
            })
            .collect();
        format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
{grants}  </permissions>
</dds>
"#
        )
    }

    /// A PKI in `root` (identity CA, permissions CA, signed governance and permissions for
    /// `names`) and one enclave directory per name; returns the enclave directories.
    fn pki(root: &Path, names: &[&str]) -> Vec<PathBuf> {
        std::fs::create_dir_all(root).expect("pki dir");
        std::fs::write(root.join("governance.xml"), governance()).expect("governance");
        std::fs::write(root.join("permissions.xml"), permissions(names)).expect("permissions");
        openssl(root, "ecparam -name prime256v1 -out ec.pem");
        for ca in ["identity_ca", "permissions_ca"] {
            openssl(
                root,
                &format!("req -x509 -newkey param:ec.pem -nodes -keyout {ca}.key.pem -out {ca}.cert.pem -days 3650 -subj /CN={ca}"),
            );
        }
        for doc in ["governance", "permissions"] {
            openssl(
                root,
                &format!("smime -sign -in {doc}.xml -text -out {doc}.p7s -signer permissions_ca.cert.pem -inkey permissions_ca.key.pem"),
            );
        }
        names
            .iter()
            .map(|n| {
                let d = root.join(n);
                std::fs::create_dir_all(&d).expect("enclave dir");
                openssl(
                    root,
                    &format!("req -newkey param:ec.pem -nodes -keyout {n}/key.pem -out {n}/req.pem -subj /CN={n}"),
                );
                openssl(
                    root,
                    &format!("x509 -req -days 3650 -in {n}/req.pem -CA identity_ca.cert.pem -CAkey identity_ca.key.pem -set_serial 1 -out {n}/cert.pem"),
                );
                for f in [
                    "identity_ca.cert.pem",
                    "permissions_ca.cert.pem",
                    "governance.p7s",
                    "permissions.p7s",
                ] {
                    std::fs::copy(root.join(f), d.join(f)).expect("copy into enclave");
                }
                for f in SECURITY_FILES {
                    assert!(d.join(f).is_file(), "{} missing", d.join(f).display());
                }
                d
            })
            .collect()
    }

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("teamtree-sec-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    fn transport(domain: u16, name: &str, security: Option<&Path>) -> DdsTransport {
        DdsTransport::new(&DdsConfig {
            domain_id: domain,
            node_name: name.into(),
            only_networks: vec![IpAddr::V4(Ipv4Addr::LOCALHOST)],
            security: security.map(Path::to_path_buf),
            ..DdsConfig::default()
        })
        .expect("participant")
    }

    fn state(from: &str, seq: u64, tree_hash: u64, done: Vec<u64>) -> PeerMessage {
        PeerMessage {
            from: AgentId::new(from),
            kind: AgentKind::Robot,
            tree_hash,
            seq,
            stamp: seq,
            seen: Vec::new(),
            claim: None,
            working: None,
            done,
            skills: Vec::new(),
            incarnation: 1,
            grants: Vec::new(),
            plan: Vec::new(),
        }
    }

    #[test]
    fn a_missing_security_file_is_named() {
        let d = tmp("missing");
        std::fs::create_dir_all(&d).expect("dir");
        std::fs::write(d.join("identity_ca.cert.pem"), "x").expect("file");
        let err = DdsTransport::new(&DdsConfig {
            domain_id: 45,
            only_networks: vec![IpAddr::V4(Ipv4Addr::LOCALHOST)],
            security: Some(d.clone()),
            ..DdsConfig::default()
        })
        .err()
        .expect("refused");
        match err {
            DriverError::Config { what } => assert!(what.contains("cert.pem"), "{what}"),
            other => panic!("{other}"),
        }
        let _ = std::fs::remove_dir_all(&d);
    }

    /// Two team members hear each other; a plain participant and one with a certificate from
    /// another CA hear nothing from them, and what they publish never reaches them.
    #[test]
    fn only_authenticated_participants_exchange_peer_state() {
        if !isolate("secure::only_authenticated_participants_exchange_peer_state") {
            return;
        }
        let root = tmp("pki-a");
        let team = pki(&root, &["robot1", "robot2"]);
        let rogue = pki(&tmp("rogue-a"), &["robot2"]);
        let mut a = transport(46, "robot1", Some(&team[0]));
        let mut b = transport(46, "robot2", Some(&team[1]));
        let mut plain = transport(46, "intruder", None);
        let mut fake = transport(46, "robot2", Some(&rogue[0]));
        // b and the intruders publish once first, so each knows its own name.
        b.publish(&state("robot2", 1, 7, vec![0])).expect("publish");
        plain
            .publish(&state("intruder", 1, 7, vec![0]))
            .expect("publish");
        fake.publish(&state("robot2", 1, 7, vec![0]))
            .expect("publish");
        // a: robot1's states, seq < 1000. The intruders forge "robot3" (a name a and b do not
        // drop as their own) saying everything is done: plain seq 1000.., rogue seq 2000...
        let deadline = Instant::now() + Duration::from_secs(20);
        let mut got: [Vec<PeerMessage>; 4] = Default::default();
        let mut seq = 1;
        let mut rounds_after = 0;
        while Instant::now() < deadline && rounds_after < 20 {
            seq += 1;
            a.publish(&state("robot1", seq, 7, vec![0]))
                .expect("publish a");
            plain
                .publish(&state("robot3", 1000 + seq, 7, vec![u64::MAX]))
                .expect("publish plain");
            fake.publish(&state("robot3", 2000 + seq, 7, vec![u64::MAX]))
                .expect("publish fake");
            for (g, t) in got.iter_mut().zip([&mut a, &mut b, &mut plain, &mut fake]) {
                g.extend(t.drain().expect("drain"));
            }
            // Once b has heard a well, listen 20 more rounds for anything late.
            if got[1].iter().any(|m| m.seq >= 20) {
                rounds_after += 1;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let [a_got, b_got, plain_got, fake_got] = got;
        let seqs = |v: &[PeerMessage], range: std::ops::Range<u64>| -> Vec<u64> {
            v.iter()
                .map(|m| m.seq)
                .filter(|s| range.contains(s))
                .collect()
        };
        assert!(
            b_got.iter().any(|m| m.seq >= 20),
            "robot2 never heard robot1 over DDS Security ({} samples)",
            b_got.len()
        );
        assert!(
            seqs(&b_got, 1000..u64::MAX).is_empty() && seqs(&a_got, 1000..u64::MAX).is_empty(),
            "an intruder reached the team: a {:?}, b {:?}",
            seqs(&a_got, 1000..u64::MAX),
            seqs(&b_got, 1000..u64::MAX)
        );
        // Each intruder hears at most itself (a reader does not drop a forged name as its own).
        assert!(
            seqs(&plain_got, 0..1000).is_empty() && seqs(&plain_got, 2000..u64::MAX).is_empty(),
            "the plain participant heard others: {:?}",
            seqs(&plain_got, 0..1000)
        );
        assert!(
            seqs(&fake_got, 0..2000).is_empty(),
            "the rogue participant heard others: {:?}",
            seqs(&fake_got, 0..2000)
        );
        let _ = std::fs::remove_dir_all(&root);
    }

    /// Two agents (secured when `dirs` is given) run the task while a plain participant keeps
    /// publishing a forged robot1 state that says every node is done. Returns the team (with
    /// its lines), the exit codes and how many forged states were published.
    fn run_with_forger(
        tree: &Arc<FlatTree>,
        domain: u16,
        dirs: Option<&[PathBuf]>,
    ) -> (Team, Vec<Option<i32>>, u64) {
        let names = ["robot1", "robot2"];
        let specs: Vec<Spec> = names
            .iter()
            .enumerate()
            .map(|(i, n)| {
                let mut args: Vec<String> = [
                    "--tree",
                    TREE,
                    "--domain",
                    &domain.to_string(),
                    "--only-network",
                    "127.0.0.1",
                    "--team",
                    &names.join(","),
                    "--durations",
                    "0.5..1",
                    "--seed",
                    &(i + 1).to_string(),
                    "--max-time",
                    "60",
                ]
                .iter()
                .map(|s| s.to_string())
                .collect();
                if let Some(d) = dirs {
                    args.push("--security".into());
                    args.push(d[i].display().to_string());
                }
                Spec {
                    name: n.to_string(),
                    prefix: Vec::new(),
                    args,
                }
            })
            .collect();
        let stop = Arc::new(AtomicBool::new(false));
        let forger = {
            let stop = stop.clone();
            let hash = tree.hash;
            let behaviors = tree.behaviors.len();
            std::thread::spawn(move || {
                let mut plain = transport(domain, "forger", None);
                let mut sent = 0;
                while !stop.load(Ordering::Relaxed) {
                    sent += 1;
                    // A state from "robot1" (a team member) saying every node is done (every
                    // behavior's bit, and no bit past them: such a state is refused as garbled).
                    let all = (1u64 << behaviors) - 1;
                    let forged =
                        PeerState::from(&state("robot1", 1_000_000 + sent, hash, vec![all]));
                    if plain.publish_state(forged).is_err() {
                        break;
                    }
                    let _ = plain.drain();
                    std::thread::sleep(Duration::from_millis(100));
                }
                sent
            })
        };
        // Let the forger's participant come up first.
        std::thread::sleep(Duration::from_millis(500));
        let mut team = Team::start(&specs);
        let codes = team.finish(Duration::from_secs(90));
        stop.store(true, Ordering::Relaxed);
        let forged = forger.join().expect("forger thread");
        team.dump();
        (team, codes, forged)
    }

    /// Control: over plain DDS the forged state fools robot2 (it never does the work). Then two
    /// `teamtree agent --security` processes finish the task as if the forger were not there.
    #[test]
    fn secure_agents_finish_the_task_despite_a_forged_state() {
        if !isolate("secure::secure_agents_finish_the_task_despite_a_forged_state") {
            return;
        }
        let tree = Arc::new(FlatTree::new(
            &teamtree_tree::load(TREE, "<test>").expect("tree"),
        ));

        println!("--- control: plain DDS ---");
        let (team, _codes, forged) = run_with_forger(&tree, 48, None);
        assert!(forged > 10, "the forger published only {forged} states");
        let finished = agents::finished_counts(&team);
        assert!(
            finished.len() < tree.behaviors.len(),
            "over plain DDS the forged state should have fooled the team, yet all was done: {finished:?}"
        );

        println!("--- with DDS Security ---");
        let root = tmp("pki-b");
        let dirs = pki(&root, &["robot1", "robot2"]);
        let (team, codes, forged) = run_with_forger(&tree, 47, Some(&dirs));
        for (i, n) in team.names.iter().enumerate() {
            assert_eq!(codes[i], Some(0), "{n} did not finish");
        }
        assert!(forged > 10, "the forger published only {forged} states");
        let finished = agents::finished_counts(&team);
        assert_eq!(
            finished.len(),
            tree.behaviors.len(),
            "every behavior really done: {finished:?}"
        );
        assert!(finished.values().all(|by| by.len() == 1), "{finished:?}");
        let violations = agents::violations(&team, &tree, true);
        assert!(violations.is_empty(), "violations: {violations:#?}");
        let _ = std::fs::remove_dir_all(&root);
    }
}
