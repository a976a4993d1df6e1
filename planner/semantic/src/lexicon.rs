//! Closed-class English words (pronouns, determiners, auxiliaries, prepositions, ...) with
//! their Penn Treebank tags. WordNet covers only nouns, verbs, adjectives and adverbs; these
//! words are the rest of the tagger's dictionary, and the stop words of gloss reading.

/// The Penn tag of a closed-class word, if `word` (lower case) is one.
pub fn closed_class(word: &str) -> Option<&'static str> {
    Some(match word {
        "i" | "you" | "he" | "she" | "it" | "we" | "they" | "me" | "him" | "her" | "us"
        | "them" | "myself" | "yourself" | "himself" | "herself" | "itself" | "ourselves"
        | "themselves" | "something" | "anything" | "nothing" | "everything" | "someone"
        | "anyone" | "everyone" | "somebody" | "anybody" | "nobody" | "one" | "mine" | "yours"
        | "ours" | "theirs" | "i'm" | "it's" | "i'd" | "i'll" | "you're" | "we're" | "they're"
        | "that's" | "what's" => "PRP",
        "my" | "your" | "his" | "its" | "our" | "their" => "PRP$",
        "a" | "an" | "the" | "this" | "that" | "these" | "those" | "some" | "any" | "no"
        | "every" | "each" | "all" | "both" | "either" | "neither" | "another" | "other"
        | "such" => "DT",
        "what" | "which" | "who" | "whom" | "whose" => "WP",
        "when" | "where" | "why" | "how" => "WRB",
        "there" => "EX",
        "to" => "TO",
        "can" | "could" | "may" | "might" | "must" | "shall" | "should" | "will" | "would"
        | "can't" | "cannot" | "won't" | "wouldn't" | "shouldn't" | "couldn't" => "MD",
        "and" | "or" | "but" | "nor" | "so" | "yet" => "CC",
        "of" | "in" | "on" | "at" | "by" | "for" | "with" | "from" | "into" | "onto" | "about"
        | "than" | "as" | "if" | "because" | "while" | "until" | "though" | "although"
        | "without" | "within" | "under" | "over" | "after" | "before" | "between" | "through"
        | "during" | "against" | "upon" | "like" | "off" | "out" | "up" | "down" => "IN",
        "am" | "is" | "are" | "was" | "were" | "be" | "been" | "being" | "'m" | "'s" | "'re" => {
            "AUX"
        }
        "do" | "does" | "did" | "don't" | "doesn't" | "didn't" => "AUX",
        "not" | "n't" | "very" | "too" | "also" | "just" | "really" | "quite" | "please"
        | "now" | "then" | "here" | "again" | "still" | "already" | "even" | "only" | "much"
        | "more" | "most" | "rather" | "somewhat" => "RB",
        "oh" | "hey" | "hi" | "hello" | "yes" | "ok" | "okay" | "well" | "thanks" | "yeah" => "UH",
        // Light verbs: they link or mark tense and say nothing about what is wanted.
        "have" | "get" | "feel" | "seem" | "become" => "VBP",
        "has" | "gets" | "feels" | "seems" | "becomes" => "VBZ",
        "had" | "got" | "felt" | "seemed" | "became" => "VBD",
        "having" | "getting" | "feeling" | "seeming" | "becoming" => "VBG",
        _ => return None,
    })
}

/// Words that say nothing about what is wanted: the closed-class words and a few frequent
/// gloss fillers.
pub fn is_stop_word(word: &str) -> bool {
    closed_class(word).is_some()
        || matches!(word, "usually" | "often" | "especially" | "etc" | "e" | "g")
}

/// Forms of `be` and similar linking verbs after which an adjective is expected.
pub fn is_copula(word: &str) -> bool {
    matches!(
        word,
        "am" | "is"
            | "are"
            | "was"
            | "were"
            | "be"
            | "been"
            | "being"
            | "'m"
            | "'s"
            | "'re"
            | "feel"
            | "feels"
            | "felt"
            | "feeling"
            | "seem"
            | "seems"
            | "look"
            | "looks"
            | "get"
            | "gets"
            | "got"
            | "getting"
            | "become"
            | "becomes"
            | "i'm"
            | "it's"
            | "you're"
            | "we're"
            | "they're"
    )
}
