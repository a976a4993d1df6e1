# A larger skill set for `teamtree ask --skills examples/skills-kitchen.yaml`: the seed's two
# skills plus two more. An object may appear in several skills (lettuce): only one skill runs.
skills:
  - name: tea making
    words: [tea]
    tree: "((Place Cup)THEN((Place Tea)AND(Place Sugar)))"
  - name: sandwich making
    words: [a sandwich]
    tree: "((Place Bread1)THEN((Place Meat)OR(Place Lettuce))THEN(Place Bread2))"
  - name: coffee making
    words: [coffee]
    tree: "((Place Mug)THEN((Pour Coffee)AND(Place Milk)))"
  - name: salad making
    words: [a salad]
    tree: "((Place Bowl)THEN((Place Lettuce)AND(Place Tomato)))"
