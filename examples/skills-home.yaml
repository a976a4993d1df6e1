# Eight household skills for `teamtree ask --skills examples/skills-home.yaml`. Besides the
# tree, a skill may carry a short description and example requests: the sentence-embedding
# score (`--method embedding` or the default `fused`) compares what is said with them. The
# held-out requests in planner/semantic/tests/data/heldout_requests_v2.yaml are not among them;
# the later examples of each skill were written from what the first held-out set
# (heldout_requests.yaml, now a tuning set) got wrong.
skills:
  - name: tea making
    words: [tea]
    description: brew a hot cup of tea with sugar
    examples: ["I am thirsty", "I'd like a cup of tea", "make some tea", "a warm drink would be nice", "a herbal tea before bed", "a chamomile or mint infusion", "a pot of black or green tea"]
    tree: "((Place Cup)THEN((Place Tea)AND(Place Sugar)))"
  - name: coffee making
    words: [coffee]
    description: brew a mug of coffee with milk
    examples: ["I would like a coffee", "I am so sleepy", "coffee with milk please", "I need something to keep me awake", "an espresso, a latte or a cappuccino", "a flat white with steamed milk"]
    tree: "((Place Mug)THEN((Pour Coffee)AND(Place Milk)))"
  - name: sandwich making
    words: [a sandwich]
    description: make a sandwich of bread with meat or lettuce
    examples: ["I am hungry", "I want to make a sandwich", "I need some food", "something to eat for lunch", "a BLT, a sub or a club sandwich", "a filled roll or a wrap"]
    tree: "((Place Bread1)THEN((Place Meat)OR(Place Lettuce))THEN(Place Bread2))"
  - name: salad making
    words: [a salad]
    description: prepare a bowl of salad with lettuce and tomato
    examples: ["I want a salad", "something with fresh vegetables", "a healthy meal", "a bowl of mixed leafy greens with dressing"]
    tree: "((Place Bowl)THEN((Place Lettuce)AND(Place Tomato)))"
  - name: cereal breakfast
    words: [cereal]
    description: pour breakfast cereal and milk into a bowl with a spoon
    examples: ["I want breakfast", "a bowl of cereal with milk", "breakfast cereal please", "muesli, granola or corn flakes", "sweet flakes or oats in a bowl"]
    tree: "((Place CerealBowl)THEN((Pour Cereal)THEN(Pour Milk))THEN(Place Spoon))"
  - name: juice making
    words: [juice]
    description: pour a cold glass of fruit juice with ice
    examples: ["I want some juice", "a glass of fruit juice", "something cold to drink", "a cold refreshing glass of something fruity", "fresh fruit for my vitamins"]
    tree: "((Place Glass)THEN((Pour Juice)AND(Place Ice)))"
  - name: table setting
    words: [the table set]
    description: set the table with a plate, fork, knife and napkin
    examples: ["set the table", "dinner is almost ready", "we need plates and cutlery", "lay out the knives, forks and spoons"]
    tree: "((Place Plate)THEN((Place Fork)AND(Place Knife)AND(Place Napkin)))"
  - name: table cleaning
    words: [the table cleaned]
    description: clean and wipe the table with a sponge and a towel
    examples: ["clean the table", "the table is dirty", "wipe up the spill", "clean up the mess after the meal", "I spilled my drink"]
    tree: "((Place Sponge)THEN(Place Towel))"
