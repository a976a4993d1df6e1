# Held-out requests for skill selection with examples/skills-home.yaml (issue 17).
# Written on 2026-12-18 before any scorer was tuned, and never tuned on: thresholds, weights and
# the skills' descriptions and example requests were chosen on the seed's six sentences and the
# skills' own examples only. `skill: none` means no skill fits and the robot should say so.
# Every object of every skill is on the table, so only the words decide.
requests:
  - {say: "I would like a cup of Earl Grey", skill: tea making}
  - {say: "Could you brew some green tea for me", skill: tea making}
  - {say: "Put the kettle on, I fancy a cuppa", skill: tea making}
  - {say: "I want something herbal to drink before bed", skill: tea making}
  - {say: "Make me a chamomile please", skill: tea making}
  - {say: "Let's have afternoon tea", skill: tea making}
  - {say: "Can I get a hot cup of black tea with sugar", skill: tea making}
  - {say: "I'd love some jasmine tea", skill: tea making}

  - {say: "I need an espresso to wake up", skill: coffee making}
  - {say: "Can you make me a latte", skill: coffee making}
  - {say: "I need caffeine, I'm falling asleep at my desk", skill: coffee making}
  - {say: "Brew a pot of coffee please", skill: coffee making}
  - {say: "I want a cappuccino with milk", skill: coffee making}
  - {say: "Could I have a flat white", skill: coffee making}
  - {say: "Make me a strong black coffee", skill: coffee making}
  - {say: "I didn't sleep last night and need a double shot", skill: coffee making}

  - {say: "I want a ham sandwich for lunch", skill: sandwich making}
  - {say: "Make me something I can eat with my hands between two slices of bread", skill: sandwich making}
  - {say: "Could you put together a BLT", skill: sandwich making}
  - {say: "I'd like a turkey sub", skill: sandwich making}
  - {say: "Pack me a sandwich for the train", skill: sandwich making}
  - {say: "I'm starving, make me a club sandwich", skill: sandwich making}
  - {say: "Some bread with meat and lettuce please", skill: sandwich making}
  - {say: "Give me a sandwich with cheese and ham", skill: sandwich making}

  - {say: "I want something light and healthy with vegetables", skill: salad making}
  - {say: "Toss some greens for me", skill: salad making}
  - {say: "I'm on a diet, make me something with lettuce and tomatoes", skill: salad making}
  - {say: "Can I have a Caesar salad", skill: salad making}
  - {say: "Something fresh and raw, lots of veggies", skill: salad making}
  - {say: "I'd like a side of mixed greens", skill: salad making}
  - {say: "Chop some tomatoes and lettuce into a bowl", skill: salad making}
  - {say: "Make me a garden salad", skill: salad making}

  - {say: "I want cornflakes for breakfast", skill: cereal breakfast}
  - {say: "Pour me a bowl of muesli", skill: cereal breakfast}
  - {say: "Something crunchy with milk for breakfast", skill: cereal breakfast}
  - {say: "I'd like some granola", skill: cereal breakfast}
  - {say: "Can I have Cheerios", skill: cereal breakfast}
  - {say: "Make me a quick breakfast with oats", skill: cereal breakfast}
  - {say: "I want frosted flakes", skill: cereal breakfast}
  - {say: "A bowl of cereal please", skill: cereal breakfast}

  - {say: "I'd like a glass of orange juice", skill: juice making}
  - {say: "Something cold and fruity to drink", skill: juice making}
  - {say: "I need vitamin C", skill: juice making}
  - {say: "Squeeze me some fresh oranges", skill: juice making}
  - {say: "Can I have apple juice with ice", skill: juice making}
  - {say: "A cold refreshing drink please", skill: juice making}
  - {say: "I want a smoothie", skill: juice making}
  - {say: "Pour me some lemonade", skill: juice making}

  - {say: "Guests are coming for dinner, get the table ready", skill: table setting}
  - {say: "Lay out the cutlery", skill: table setting}
  - {say: "Set places for dinner", skill: table setting}
  - {say: "Put the plates and forks out", skill: table setting}
  - {say: "We are about to eat, prepare the dining table", skill: table setting}
  - {say: "Arrange the silverware", skill: table setting}
  - {say: "Get the table ready for supper", skill: table setting}
  - {say: "Put out a plate and napkin for me", skill: table setting}

  - {say: "The table is sticky, can you clean it", skill: table cleaning}
  - {say: "I spilled milk everywhere", skill: table cleaning}
  - {say: "Wipe down the counter", skill: table cleaning}
  - {say: "Tidy up this mess", skill: table cleaning}
  - {say: "Please scrub the dirty surface", skill: table cleaning}
  - {say: "Clean up after dinner", skill: table cleaning}
  - {say: "Mop up the water I spilled", skill: table cleaning}
  - {say: "Dust the table", skill: table cleaning}

  - {say: "I am cold", skill: none}
  - {say: "Turn on the lights", skill: none}
  - {say: "What time is it", skill: none}
  - {say: "Play some music", skill: none}
  - {say: "Open the window", skill: none}
  - {say: "I have a headache", skill: none}
  - {say: "Call my daughter", skill: none}
  - {say: "Where are my keys", skill: none}
