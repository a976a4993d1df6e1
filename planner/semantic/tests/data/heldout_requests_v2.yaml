# A second held-out set for skill selection with examples/skills-home.yaml (issue 17).
# Written on 2026-12-25, before the fused rule was changed a second time: the first held-out
# set (heldout_requests.yaml) had been measured once and so became a tuning set; this one is
# measured once after the change and never tuned on. Same format: `skill: none` means no skill
# fits and the robot should say so; every object of every skill is on the table. No request
# repeats one of the skills' own examples.
requests:
  - {say: "Could you steep a tea bag for me", skill: tea making}
  - {say: "My throat is sore, something warm like tea with honey would help", skill: tea making}
  - {say: "I'd like a pot of oolong", skill: tea making}
  - {say: "Tea time! Two sugars please", skill: tea making}
  - {say: "Can you make me a peppermint tea", skill: tea making}
  - {say: "I fancy a builder's brew", skill: tea making}
  - {say: "Boil some water and make me a mug of rooibos", skill: tea making}
  - {say: "I feel like a hot drink that isn't coffee", skill: tea making}

  - {say: "I need a pick-me-up, something with caffeine", skill: coffee making}
  - {say: "Could you make me an americano", skill: coffee making}
  - {say: "One mocha please", skill: coffee making}
  - {say: "I have an early meeting, brew me a cup of joe", skill: coffee making}
  - {say: "Can I get a macchiato", skill: coffee making}
  - {say: "Grind some beans and make me a coffee", skill: coffee making}
  - {say: "Coffee with a splash of milk, please", skill: coffee making}
  - {say: "I can barely keep my eyes open, I need my morning coffee", skill: coffee making}

  - {say: "Make me a peanut butter and jelly sandwich", skill: sandwich making}
  - {say: "Could you make me a grilled cheese", skill: sandwich making}
  - {say: "I want a tuna sandwich", skill: sandwich making}
  - {say: "Put some cheese and tomato between two slices of bread", skill: sandwich making}
  - {say: "I need a quick lunch I can take with me", skill: sandwich making}
  - {say: "A chicken sandwich on rye, please", skill: sandwich making}
  - {say: "Can you make a toastie for me", skill: sandwich making}
  - {say: "I'd like an egg sandwich", skill: sandwich making}

  - {say: "Could you make a Greek salad", skill: salad making}
  - {say: "I want to eat something green and crunchy", skill: salad making}
  - {say: "Mix some lettuce, cucumber and tomato for me", skill: salad making}
  - {say: "I'd like a light lunch, maybe some leaves with dressing", skill: salad making}
  - {say: "Can you prepare a bowl of mixed vegetables with olive oil", skill: salad making}
  - {say: "I am trying to eat healthier today", skill: salad making}
  - {say: "A side salad with my meal please", skill: salad making}
  - {say: "Toss a salad with tomatoes", skill: salad making}

  - {say: "Pour me some corn flakes with cold milk", skill: cereal breakfast}
  - {say: "I'd like a bowl of rice krispies", skill: cereal breakfast}
  - {say: "Make me breakfast, just cereal is fine", skill: cereal breakfast}
  - {say: "Can I have bran flakes this morning", skill: cereal breakfast}
  - {say: "I want a bowl of oat clusters with milk", skill: cereal breakfast}
  - {say: "Something quick to eat with a spoon before school", skill: cereal breakfast}
  - {say: "Shake some cereal into a bowl for me", skill: cereal breakfast}
  - {say: "I'd like crunchy nut cornflakes", skill: cereal breakfast}

  - {say: "Can you pour me a glass of grapefruit juice", skill: juice making}
  - {say: "I'm thirsty, something fruity and cold please", skill: juice making}
  - {say: "Make me a fresh carrot and apple juice", skill: juice making}
  - {say: "I'd like a tall glass of pineapple juice over ice", skill: juice making}
  - {say: "Could I have a glass of cranberry juice", skill: juice making}
  - {say: "Blend some fruit into a drink for me", skill: juice making}
  - {say: "Some freshly squeezed juice would be lovely", skill: juice making}
  - {say: "I want a cold glass of mango juice", skill: juice making}

  - {say: "Could you lay the table for four", skill: table setting}
  - {say: "Put the knives and forks on the table", skill: table setting}
  - {say: "We are eating soon, give me a place setting", skill: table setting}
  - {say: "Get out the plates and napkins for lunch", skill: table setting}
  - {say: "Prepare the table so we can eat", skill: table setting}
  - {say: "I need a fork and a plate at my seat", skill: table setting}
  - {say: "Set the dining table for breakfast", skill: table setting}
  - {say: "Lay out plates and cutlery for the guests", skill: table setting}

  - {say: "There are crumbs all over the table", skill: table cleaning}
  - {say: "Could you wipe the table after we eat", skill: table cleaning}
  - {say: "I knocked over my juice, please clean it up", skill: table cleaning}
  - {say: "Look at this grimy table", skill: table cleaning}
  - {say: "Sponge down the kitchen table", skill: table cleaning}
  - {say: "Clear away the mess on the table and wipe it", skill: table cleaning}
  - {say: "Dry the wet table with a towel", skill: table cleaning}
  - {say: "Give the table a good scrub", skill: table cleaning}

  - {say: "Turn up the heating", skill: none}
  - {say: "Read me the news", skill: none}
  - {say: "Remind me to take my pills", skill: none}
  - {say: "Walk the dog", skill: none}
  - {say: "What is the weather like tomorrow", skill: none}
  - {say: "Close the curtains", skill: none}
  - {say: "Tell me a joke", skill: none}
  - {say: "Water the plants", skill: none}
