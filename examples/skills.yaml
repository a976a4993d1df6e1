# Skills offered under the SKILL node (seed chapter 7, Fig. 7.4). `teamtree ask` chooses one
# from what is said and the objects on the table.
#   name:  the skill's name
#   words: optional; what the robot calls it ("Do you want tea?"); default: the name
#   description, examples: optional; what the sentence-embedding score compares a request with
#   tree:  the task tree, in notation or the YAML tree form
# Object names that end in digits (bread1, bread2) are two uses of one object class (bread).
skills:
  - name: tea making
    words: [tea]
    description: brew a hot cup of tea with sugar
    tree: "((Place Cup)THEN((Place Tea)AND(Place Sugar)))"
  - name: sandwich making
    words: [a sandwich]
    description: make a sandwich of bread with meat or lettuce
    tree: "((Place Bread1)THEN((Place Meat)OR(Place Lettuce))THEN(Place Bread2))"
