# Skills offered under the SKILL node (seed chapter 7, Fig. 7.4). `teamtree ask` chooses one
# from what is said and the objects on the table.
#   name:  the skill's name
#   words: optional; what the robot calls it ("Do you want tea?"); default: the name
#   tree:  the task tree, in notation or the YAML tree form
# Object names that end in digits (bread1, bread2) are two uses of one object class (bread).
skills:
  - name: tea making
    words: [tea]
    tree: "((Place Cup)THEN((Place Tea)AND(Place Sugar)))"
  - name: sandwich making
    words: [a sandwich]
    tree: "((Place Bread1)THEN((Place Meat)OR(Place Lettuce))THEN(Place Bread2))"
