//! `add_skill_to_file`: a learned tree becomes a skill in a file that keeps what it said.

use teamtree_semantic::{add_skill_to_file, Skill, SkillSet};

fn skill(name: &str, tree: &str) -> Skill {
    Skill {
        name: name.to_string(),
        tree: match teamtree_tree::parse(tree) {
            Ok(t) => t,
            Err(e) => panic!("{e}"),
        },
        words: vec!["the \"tabletop\"".to_string()],
        description: Some("assemble: legs, bars, top".to_string()),
        examples: vec!["build the table".to_string()],
    }
}

#[test]
fn a_new_file_then_an_added_skill_then_a_refused_duplicate() {
    let dir = std::env::temp_dir().join(format!("teamtree-skills-file-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join("skills.yaml");
    let _ = std::fs::remove_file(&path);
    let first = skill("tabletop", "((PLACE leg)THEN(PLACE top))");
    let set = match add_skill_to_file(&path, &first) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    assert_eq!(set.skills, vec![first.clone()], "quotes and colons survive");
    let mut text = std::fs::read_to_string(&path).unwrap_or_default();
    text.push_str("# a comment the person wrote\n");
    let _ = std::fs::write(&path, &text);
    let second = skill("shelf", "((PLACE board)AND(PLACE bracket))");
    let set = match add_skill_to_file(&path, &second) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    };
    assert_eq!(set.skills.len(), 2);
    let err = add_skill_to_file(&path, &first)
        .err()
        .map(|e| e.to_string());
    assert!(
        err.as_deref()
            .is_some_and(|e| e.contains("already has a skill named 'tabletop'")),
        "{err:?}"
    );
    let after = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(after.contains("# a comment the person wrote"));
    assert_eq!(
        SkillSet::load(&path).map(|s| s.skills.len()).ok(),
        Some(2),
        "the refused add left the file as it was"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
