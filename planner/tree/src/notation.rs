//! The seed's tree notation: infix `((A)THEN(B))`, prefix `(THEN(A)(B))`, and any mix.

use crate::model::{Action, Behavior, Goal, Node, NodeKind};
use crate::{validate, Pos, TreeError};

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Open,
    Close,
    Word(String),
}

struct Lexer {
    toks: Vec<(Tok, Pos)>,
}

fn is_word_char(c: char) -> bool {
    c.is_alphanumeric() || matches!(c, '_' | '-' | '.' | '/')
}

impl Lexer {
    fn new(text: &str) -> Result<Lexer, TreeError> {
        let mut toks = Vec::new();
        let (mut line, mut col) = (1usize, 1usize);
        let mut chars = text.chars().peekable();
        while let Some(c) = chars.next() {
            let pos = Pos { line, col };
            let advance = |c: char, line: &mut usize, col: &mut usize| {
                if c == '\n' {
                    *line += 1;
                    *col = 1;
                } else {
                    *col += 1;
                }
            };
            advance(c, &mut line, &mut col);
            match c {
                '(' => toks.push((Tok::Open, pos)),
                ')' => toks.push((Tok::Close, pos)),
                c if c.is_whitespace() => {}
                c if is_word_char(c) => {
                    let mut w = String::from(c);
                    while let Some(&n) = chars.peek() {
                        if !is_word_char(n) {
                            break;
                        }
                        w.push(n);
                        advance(n, &mut line, &mut col);
                        chars.next();
                    }
                    toks.push((Tok::Word(w), pos));
                }
                other => {
                    return Err(TreeError::Malformed {
                        pos,
                        what: format!("unexpected character '{other}'"),
                    })
                }
            }
        }
        Ok(Lexer { toks })
    }
}

struct Parser {
    toks: Vec<(Tok, Pos)>,
    at: usize,
    end: Pos,
}

impl Parser {
    fn peek(&self) -> Option<&(Tok, Pos)> {
        self.toks.get(self.at)
    }

    fn next(&mut self) -> Option<(Tok, Pos)> {
        let t = self.toks.get(self.at).cloned();
        self.at += 1;
        t
    }

    /// `(` ... `)`; `open` is the position of the `(` already consumed.
    fn group(&mut self, open: Pos) -> Result<Node, TreeError> {
        match self.peek().cloned() {
            None => Err(TreeError::Unclosed { pos: open }),
            Some((Tok::Close, _)) => Err(TreeError::EmptyNode { pos: open }),
            Some((Tok::Word(w), wpos)) => {
                self.at += 1;
                if let Some(goal) = Goal::from_keyword(&w) {
                    self.prefix(goal, open)
                } else if let Some(action) = Action::from_keyword(&w) {
                    self.leaf(action, &w, open)
                } else {
                    match self.peek() {
                        Some((Tok::Open, _)) => {
                            Err(TreeError::UnknownConstraint { pos: wpos, word: w })
                        }
                        Some((Tok::Word(_), _)) => Err(TreeError::UnknownBehavior {
                            pos: wpos,
                            word: w,
                            known: Action::known(),
                        }),
                        _ => Err(TreeError::Malformed {
                            pos: wpos,
                            what: format!("'{w}' alone is not a behavior; write it as (PLACE {w})"),
                        }),
                    }
                }
            }
            Some((Tok::Open, _)) => self.infix(open),
        }
    }

    fn leaf(&mut self, action: Action, word: &str, open: Pos) -> Result<Node, TreeError> {
        let object = match self.next() {
            Some((Tok::Word(o), _)) => o,
            Some((Tok::Close, pos)) => {
                return Err(TreeError::Malformed {
                    pos,
                    what: format!("behavior {word} needs an object, e.g. ({word} cup)"),
                })
            }
            Some((Tok::Open, pos)) => {
                return Err(TreeError::Malformed {
                    pos,
                    what: format!("behavior {word} takes an object name, not a group"),
                })
            }
            None => return Err(TreeError::Unclosed { pos: open }),
        };
        match self.next() {
            Some((Tok::Close, _)) => Ok(Node {
                kind: NodeKind::Behavior(Behavior {
                    action,
                    object: object.to_ascii_lowercase(),
                }),
                pos: open,
            }),
            Some((Tok::Word(extra), pos)) => Err(TreeError::Malformed {
                pos,
                what: format!("behavior {word} takes one object, found '{extra}' after '{object}'"),
            }),
            Some((Tok::Open, pos)) => Err(TreeError::Malformed {
                pos,
                what: format!("behavior ({word} {object}) cannot have children"),
            }),
            None => Err(TreeError::Unclosed { pos: open }),
        }
    }

    fn prefix(&mut self, goal: Goal, open: Pos) -> Result<Node, TreeError> {
        let mut children = Vec::new();
        loop {
            match self.next() {
                None => return Err(TreeError::Unclosed { pos: open }),
                Some((Tok::Close, _)) => break,
                Some((Tok::Open, p)) => children.push(self.group(p)?),
                Some((Tok::Word(w), pos)) => {
                    return Err(match Goal::from_keyword(&w) {
                        Some(g) if g != goal => TreeError::MixedOperators {
                            pos,
                            first: goal.to_string(),
                            second: g.to_string(),
                        },
                        Some(_) => TreeError::Malformed {
                            pos,
                            what: format!("prefix {goal} takes its children without repeating {w}"),
                        },
                        None => TreeError::Malformed {
                            pos,
                            what: format!("expected '(' or ')' in ({goal} ...), found '{w}'"),
                        },
                    })
                }
            }
        }
        if children.is_empty() {
            return Err(TreeError::EmptyNode { pos: open });
        }
        Ok(Node {
            kind: NodeKind::Goal { goal, children },
            pos: open,
        })
    }

    fn infix(&mut self, open: Pos) -> Result<Node, TreeError> {
        let mut children = Vec::new();
        let mut op: Option<(Goal, Pos)> = None;
        loop {
            match self.next() {
                Some((Tok::Open, p)) => children.push(self.group(p)?),
                Some((_, pos)) => {
                    return Err(TreeError::Malformed {
                        pos,
                        what: "expected '(' to start a child".into(),
                    })
                }
                None => return Err(TreeError::Unclosed { pos: open }),
            }
            match self.next() {
                None => return Err(TreeError::Unclosed { pos: open }),
                Some((Tok::Close, _)) => break,
                Some((Tok::Open, pos)) => return Err(TreeError::Malformed {
                    pos,
                    what:
                        "two children with no constraint between them (THEN, AND, OR, WHILE, SKILL)"
                            .into(),
                }),
                Some((Tok::Word(w), pos)) => {
                    let Some(g) = Goal::from_keyword(&w) else {
                        return Err(TreeError::UnknownConstraint { pos, word: w });
                    };
                    match op {
                        None => op = Some((g, pos)),
                        Some((first, _)) if first != g => {
                            return Err(TreeError::MixedOperators {
                                pos,
                                first: first.to_string(),
                                second: g.to_string(),
                            })
                        }
                        Some(_) => {}
                    }
                }
            }
        }
        match op {
            // `((PLACE cup))`: redundant parentheses around one node.
            None => Ok(children.pop().map(|mut c| {
                c.pos = open;
                c
            }))
            .transpose()
            .unwrap_or(Err(TreeError::EmptyNode { pos: open })),
            Some((goal, _)) => Ok(Node {
                kind: NodeKind::Goal { goal, children },
                pos: open,
            }),
        }
    }
}

/// Parse and validate a tree written in the seed's notation.
pub fn parse(text: &str) -> Result<Node, TreeError> {
    let lexer = Lexer::new(text)?;
    let end = text.lines().count().max(1);
    let end = Pos {
        line: end,
        col: text
            .lines()
            .last()
            .map(|l| l.chars().count() + 1)
            .unwrap_or(1),
    };
    let mut p = Parser {
        toks: lexer.toks,
        at: 0,
        end,
    };
    let root = match p.next() {
        Some((Tok::Open, pos)) => p.group(pos)?,
        Some((Tok::Close, pos)) => return Err(TreeError::UnmatchedClose { pos }),
        Some((Tok::Word(w), pos)) => {
            return Err(TreeError::Malformed {
                pos,
                what: format!("a tree starts with '(', found '{w}'"),
            })
        }
        None => return Err(TreeError::EmptyNode { pos: p.end }),
    };
    match p.next() {
        None => {}
        Some((Tok::Close, pos)) => return Err(TreeError::UnmatchedClose { pos }),
        Some((_, pos)) => {
            return Err(TreeError::Malformed {
                pos,
                what: "text after the end of the tree; wrap the parts in one group".into(),
            })
        }
    }
    validate(&root)?;
    Ok(root)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Goal::*;

    fn p(s: &str) -> Node {
        match parse(s) {
            Ok(n) => n,
            Err(e) => panic!("{s}: {e}"),
        }
    }

    #[test]
    fn seed_infix_forms() {
        let t = p("((Place Cup)THEN((Place Tea)AND(Place Sugar)))");
        assert_eq!(
            t,
            Node::goal(
                Then,
                vec![
                    Node::place("cup"),
                    Node::goal(And, vec![Node::place("tea"), Node::place("sugar")])
                ]
            )
        );
        assert_eq!(
            t.to_string(),
            "((PLACE cup)THEN((PLACE tea)AND(PLACE sugar)))"
        );
        let t = p(
            "(((PLACE blue_leg)AND(PLACE green_leg))THEN((PLACE yellow_bar)AND(PLACE pink_bar)))",
        );
        assert_eq!(t.behaviors().len(), 4);
        assert_eq!(t.as_goal(), Some(Then));
    }

    #[test]
    fn prefix_and_mixed_forms_and_any_case() {
        let a = p("(AND(PLACE yellow_bar)(PLACE pink_bar))");
        let b = p("((place yellow_bar) and (Place PINK_BAR))");
        assert_eq!(a, b);
        let mixed = p("((PLACE cup) then (and (PLACE tea) (PLACE sugar)))");
        assert_eq!(mixed, p("((Place Cup)THEN((Place Tea)AND(Place Sugar)))"));
    }

    #[test]
    fn any_arity() {
        let t = p("((PLACE a)THEN(PLACE b)THEN(PLACE c)THEN(PLACE d))");
        assert_eq!(t.children().len(), 4);
        assert_eq!(p("(OR (PLACE a) (PLACE b) (PLACE c))").children().len(), 3);
    }

    #[test]
    fn redundant_parentheses_are_harmless() {
        assert_eq!(
            p("(((PLACE a))THEN(PLACE b))"),
            p("((PLACE a)THEN(PLACE b))")
        );
    }

    #[test]
    fn while_hold_and_skill() {
        let t = p("((HOLD green_block)WHILE((PLACE red)THEN(PLACE blue)))");
        assert_eq!(t.as_goal(), Some(While));
        let s = p("(SKILL ((PLACE cup)THEN(PLACE tea)) ((PLACE bread1)THEN(PLACE bread2)))");
        assert_eq!(
            s.to_string(),
            "(((PLACE cup)THEN(PLACE tea))SKILL((PLACE bread1)THEN(PLACE bread2)))"
        );
        let one = p("(SKILL((PLACE cup)THEN(PLACE tea)))");
        assert_eq!(one.to_string(), "(SKILL((PLACE cup)THEN(PLACE tea)))");
        assert_eq!(p(&one.to_string()), one);
    }

    fn err(s: &str) -> TreeError {
        match parse(s) {
            Ok(n) => panic!("{s} parsed as {n}"),
            Err(e) => e,
        }
    }

    #[test]
    fn unbalanced_parentheses_name_the_place() {
        // The seed's Fig. 6.2 tree as printed has one parenthesis too many.
        let e = err("((PLACE a)THEN(PLACE b)))");
        assert_eq!(
            e,
            TreeError::UnmatchedClose {
                pos: Pos { line: 1, col: 25 }
            }
        );
        let e = err("((PLACE a)THEN(PLACE b)");
        assert_eq!(
            e,
            TreeError::Unclosed {
                pos: Pos { line: 1, col: 1 }
            }
        );
        let e = err("((PLACE a)THEN\n  (PLACE b)");
        assert_eq!(e.pos(), Some(Pos { line: 1, col: 1 }));
    }

    #[test]
    fn unknown_constraint_and_behavior() {
        assert_eq!(
            err("((PLACE a)XOR(PLACE b))"),
            TreeError::UnknownConstraint {
                pos: Pos { line: 1, col: 11 },
                word: "XOR".into()
            }
        );
        assert!(matches!(
            err("(XOR(PLACE a)(PLACE b))"),
            TreeError::UnknownConstraint { .. }
        ));
        assert!(
            matches!(err("((THROW a)AND(PLACE b))"), TreeError::UnknownBehavior { ref word, .. } if word == "THROW")
        );
    }

    #[test]
    fn empty_nodes() {
        assert_eq!(
            err("((PLACE a)AND())"),
            TreeError::EmptyNode {
                pos: Pos { line: 1, col: 14 }
            }
        );
        assert!(matches!(err("(AND)"), TreeError::EmptyNode { .. }));
        assert!(matches!(err(""), TreeError::EmptyNode { .. }));
        assert!(matches!(err("(PLACE)"), TreeError::Malformed { .. }));
    }

    #[test]
    fn mixed_operators_in_one_group() {
        let e = err("((PLACE a)THEN(PLACE b)AND(PLACE c))");
        assert_eq!(
            e,
            TreeError::MixedOperators {
                pos: Pos { line: 1, col: 24 },
                first: "THEN".into(),
                second: "AND".into()
            }
        );
        assert!(matches!(
            err("(THEN(PLACE a)AND(PLACE b))"),
            TreeError::MixedOperators { .. }
        ));
    }

    #[test]
    fn structural_rules() {
        assert!(
            matches!(err("((PLACE cup)THEN(PLACE Cup))"), TreeError::DuplicateObject { ref object, first: Pos { line: 1, col: 2 }, .. } if object == "cup")
        );
        assert!(matches!(
            err("((HOLD a)AND(PLACE b))"),
            TreeError::HoldOutsideWhile { .. }
        ));
        assert!(matches!(
            err("(AND(PLACE a))"),
            TreeError::TooFewChildren { min: 2, got: 1, .. }
        ));
        assert!(matches!(
            err("((PLACE a)THEN(PLACE b)) (PLACE c)"),
            TreeError::Malformed { .. }
        ));
        assert!(matches!(
            err("((PLACE a)(PLACE b))"),
            TreeError::Malformed { .. }
        ));
        assert!(matches!(
            err("((PLACE a) THEN (PLACE b%))"),
            TreeError::Malformed { .. }
        ));
    }

    #[test]
    fn same_object_may_appear_in_two_skills() {
        let t = p("(((PLACE cup)THEN(PLACE tea))SKILL((PLACE cup)THEN(PLACE coffee)))");
        assert_eq!(t.behaviors().len(), 4);
    }
}
