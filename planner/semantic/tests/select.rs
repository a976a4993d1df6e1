//! Skill choice on real WordNet (Debian `wordnet-base`; `TEAMTREE_WORDNET` overrides the
//! directory). These tests fail, with the install hint, when WordNet is missing.

use std::sync::OnceLock;

use teamtree_semantic::{
    choose_skill, choose_skill_with, tag, Aggregation, Choice, DialogueOutcome, MemoryConfig,
    RefineDialogue, SemanticError, SemanticMemory, SkillSet, Turn,
};

const TABLE_7_1: [&str; 8] = [
    "bread", "cheese", "cup", "lettuce", "meat", "sugar", "tea", "teapot",
];

fn config() -> MemoryConfig {
    let mut c = MemoryConfig::default();
    if let Ok(dir) = std::env::var("TEAMTREE_WORDNET") {
        c.wordnet_dir = dir.into();
    }
    c
}

fn memory() -> &'static SemanticMemory {
    static MEM: OnceLock<SemanticMemory> = OnceLock::new();
    MEM.get_or_init(|| match SemanticMemory::load(&config()) {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    })
}

fn skills() -> SkillSet {
    SkillSet::from_yaml(
        include_str!("../../../examples/skills.yaml"),
        "examples/skills.yaml",
    )
    .unwrap()
}

fn objects(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| s.to_string()).collect()
}

fn choose(utterance: &str, on_table: &[&str]) -> Result<(String, Choice), SemanticError> {
    let set = skills();
    choose_skill(memory(), &set, utterance, &objects(on_table))
        .map(|c| (set.skills[c.skill].name.clone(), c))
}

/// The chosen skill's best object beats every object of the other skills.
fn assert_margin(c: &Choice, set: &SkillSet) {
    let mine = set.skills[c.skill].objects();
    let best = |objs: &[String]| {
        objs.iter()
            .filter_map(|o| c.table.object_score(o))
            .map(|(s, _)| s)
            .fold(0.0f64, f64::max)
    };
    let others: Vec<String> = set
        .objects()
        .into_iter()
        .filter(|o| !mine.contains(o))
        .collect();
    assert!(best(&mine) > best(&others), "{}", c.table.render());
}

#[test]
fn seed_utterances_with_table_7_1_objects() {
    let set = skills();
    for (utterance, skill, word) in [
        ("It is hot outside", "tea making", "hot"),
        ("I am thirsty", "tea making", "thirsty"),
        ("I need something to drink", "tea making", "drink"),
        ("I am hungry", "sandwich making", "hungry"),
        ("I want to make a sandwich", "sandwich making", "sandwich"),
        ("I need some food", "sandwich making", "food"),
    ] {
        let (name, c) = choose(utterance, &TABLE_7_1).unwrap();
        assert_eq!(name, skill, "{utterance}:\n{}", c.table.render());
        // The seed's own rule (best object) agrees.
        let by_max = choose_skill_with(
            memory(),
            &set,
            utterance,
            &objects(&TABLE_7_1),
            Aggregation::Max,
        )
        .unwrap();
        assert_eq!(set.skills[by_max.skill].name, skill, "{utterance} (max)");
        let top = &c.ranking[0];
        assert!(
            top.score > c.ranking[1].score && top.max > c.ranking[1].max,
            "{utterance}: {:?}",
            c.ranking
        );
        assert_eq!(c.explanation.word, word, "{utterance}");
        assert!(
            set.skills[c.skill].objects().contains(&c.object),
            "{utterance}: {}",
            c.object
        );
        assert!(
            c.explanation.score > 0.0 && !c.explanation.atoms.is_empty(),
            "{utterance}"
        );
        assert_eq!(c.table.objects.len(), 8);
        assert_margin(&c, &set);
        // The whole tree can run with all objects there.
        assert_eq!(c.tree, set.skills[c.skill].tree);
    }
}

#[test]
fn hot_scores_tea_above_every_sandwich_object() {
    let (_, c) = choose("It is hot outside", &TABLE_7_1).unwrap();
    assert_eq!(c.table.words, vec!["hot"]);
    let tea = c.table.get("hot", "tea").unwrap();
    for o in ["bread", "meat", "lettuce", "cheese"] {
        assert!(
            tea > c.table.get("hot", o).unwrap(),
            "{o}\n{}",
            c.table.render()
        );
    }
    assert_eq!(c.object, "tea");
    // The explanation shows the commonsense link.
    let atoms: Vec<String> = c.explanation.atoms.iter().map(|a| a.to_string()).collect();
    assert!(atoms.iter().any(|a| a.contains("hot")), "{atoms:?}");
}

#[test]
fn tagging_the_seed_utterances() {
    let wn = memory().wordnet();
    let tags = |s: &str| {
        tag(wn, s)
            .into_iter()
            .map(|w| format!("{}/{}", w.lemma, w.tag))
            .collect::<Vec<_>>()
            .join(" ")
    };
    assert_eq!(tags("It is hot outside"), "it/PRP is/AUX hot/JJ outside/RB");
    assert_eq!(tags("I am thirsty"), "i/PRP am/AUX thirsty/JJ");
    assert_eq!(
        tags("I need something to drink"),
        "i/PRP need/VBP something/PRP to/TO drink/VB"
    );
    assert_eq!(
        tags("I want to make a sandwich"),
        "i/PRP want/VBP to/TO make/VB a/DT sandwich/NN"
    );
    assert_eq!(tags("I need some food."), "i/PRP need/VBP some/DT food/NN");
    assert_eq!(
        tags("The cups were hotter"),
        "the/DT cup/NNS were/AUX hot/JJR"
    );
    assert_eq!(
        tags("I ate two sandwiches"),
        "i/PRP eat/VBD two/NN sandwich/NNS"
    );
}

#[test]
fn tea_without_sugar_on_the_table() {
    let (name, c) = choose(
        "It is hot outside",
        &["cup", "tea", "bread", "meat", "lettuce"],
    )
    .unwrap();
    assert_eq!(name, "tea making");
    assert_eq!(c.tree.to_string(), "((PLACE cup)THEN(PLACE tea))");
    let tea = c.ranking.iter().find(|r| r.skill == 0).unwrap();
    assert_eq!(tea.missing, vec!["sugar"]);
    // Sugar gets no column: only objects on the table count.
    assert!(c.table.get("hot", "sugar").is_none());
}

#[test]
fn sandwich_with_the_other_alternative() {
    let (name, c) = choose("I am hungry", &["bread", "lettuce", "cup", "tea", "sugar"]).unwrap();
    assert_eq!(name, "sandwich making");
    assert_eq!(
        c.tree.to_string(),
        "((PLACE bread1)THEN(PLACE lettuce)THEN(PLACE bread2))"
    );
    assert_eq!(c.object, "bread");
}

#[test]
fn only_one_skill_on_the_table() {
    let (name, _) = choose("I need some food", &["bread", "meat"]).unwrap();
    assert_eq!(name, "sandwich making");
    let (name, _) = choose("I am thirsty", &["cup", "tea", "sugar"]).unwrap();
    assert_eq!(name, "tea making");
}

#[test]
fn no_cup_means_no_tea_and_no_sandwich_for_thirst() {
    let e = choose(
        "I am thirsty",
        &["tea", "sugar", "bread", "meat", "lettuce"],
    )
    .unwrap_err();
    match &e {
        SemanticError::BestSkillLacks {
            best,
            missing,
            fallback,
            ..
        } => {
            assert_eq!(best, "tea making");
            assert_eq!(missing, "cup");
            assert_eq!(fallback, "sandwich making");
        }
        other => panic!("{other}"),
    }
}

#[test]
fn no_skill_can_run() {
    let e = choose("I am hungry", &["cheese", "teapot"]).unwrap_err();
    assert!(matches!(e, SemanticError::NoSkillAvailable { .. }), "{e}");
    assert!(e.to_string().contains("sandwich making lacks bread"), "{e}");
}

#[test]
fn unknown_words() {
    let e = choose("Xyzzy plugh!", &TABLE_7_1).unwrap_err();
    assert!(matches!(e, SemanticError::NoKnownWord { .. }), "{e}");
    let e = choose("it is", &TABLE_7_1).unwrap_err();
    assert!(matches!(e, SemanticError::NoKnownWord { .. }), "{e}");
}

#[test]
fn naming_an_object_picks_its_skill() {
    let (name, c) = choose("Could I have some tea", &TABLE_7_1).unwrap();
    assert_eq!(name, "tea making");
    assert_eq!(c.table.get("tea", "tea"), Some(1.0));
}

#[test]
fn more_skills_from_the_kitchen_file() {
    let set = SkillSet::from_yaml(
        include_str!("../../../examples/skills-kitchen.yaml"),
        "skills-kitchen.yaml",
    )
    .unwrap();
    assert_eq!(set.skills.len(), 4);
    let all = set.objects();
    let pick = |u: &str| {
        let c = choose_skill(memory(), &set, u, &all).unwrap();
        set.skills[c.skill].name.clone()
    };
    assert_eq!(pick("I am so sleepy"), "coffee making");
    assert_eq!(pick("I want a salad"), "salad making");
    assert_eq!(pick("I would like a coffee"), "coffee making");
    assert_eq!(pick("I want to make a sandwich"), "sandwich making");
    assert_eq!(pick("I need some food"), "sandwich making");
    // The seed's rule lets one object carry a skill: sugar (added to coffee) picks tea.
    let c = choose_skill_with(memory(), &set, "I am so sleepy", &all, Aggregation::Max).unwrap();
    assert_eq!(
        (set.skills[c.skill].name.as_str(), c.object.as_str()),
        ("tea making", "sugar")
    );
    assert_eq!(set.skill_node().children().len(), 4);
    assert!(teamtree_tree::validate(&set.skill_node()).is_ok());
}

#[test]
fn choose_then_refine() {
    let set = skills();
    let c = choose_skill(memory(), &set, "I am thirsty", &objects(&TABLE_7_1)).unwrap();
    let skill = &set.skills[c.skill];
    let mut d = RefineDialogue::new(skill, &c.tree, std::slice::from_ref(&c.object));
    assert_eq!(d.question(), Some("Do you want tea?"));
    assert_eq!(
        d.answer("yeah"),
        Turn::Ask("Perfect! Do you want sugar in your tea?".to_string())
    );
    let Turn::Done(DialogueOutcome::Run { tree, dropped, .. }) = d.answer("nope") else {
        panic!("not done")
    };
    assert_eq!(tree.to_string(), "((PLACE cup)THEN(PLACE tea))");
    assert_eq!(dropped, vec!["sugar"]);
}

#[test]
fn commonsense_table_can_be_replaced() {
    let dir = std::env::temp_dir().join(format!("teamtree-sem-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("cs.txt");
    std::fs::write(&path, "# music makes people want a sandwich\nmusic -> desires -> bread\nmusic -> desires -> meat\n").unwrap();
    let mut cfg = config();
    cfg.commonsense = Some(path.clone());
    let mem = SemanticMemory::load(&cfg).unwrap();
    assert_eq!(mem.commonsense_atoms(), 2);
    let set = skills();
    let c = choose_skill(&mem, &set, "I like music", &objects(&TABLE_7_1)).unwrap();
    assert_eq!(set.skills[c.skill].name, "sandwich making");
    std::fs::write(&path, "music causes bread\n").unwrap();
    let e = SemanticMemory::load(&cfg).unwrap_err();
    assert!(e.to_string().contains("cs.txt:1:"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}
