# A third held-out set for skill selection with examples/skills-home.yaml (issue 17).
# Written on 2026-12-25 (session 17) before any change to the selection made after the second
# set was measured: the first two sets (heldout_requests.yaml, heldout_requests_v2.yaml) have
# each been measured and are now tuning sets; this one is measured once after the changes and
# never tuned on. Same format: `skill: none` means no skill fits and the robot should say so;
# every object of every skill is on the table. Written to vary the way people ask: needs and
# situations rather than the dish, short commands, polite and roundabout forms.
requests:
  - {say: "Put the kettle on, would you", skill: tea making}
  - {say: "I could murder a cuppa", skill: tea making}
  - {say: "Something soothing before bed, maybe chamomile", skill: tea making}
  - {say: "My grandmother is visiting and she only drinks Earl Grey", skill: tea making}
  - {say: "A green tea without sugar", skill: tea making}
  - {say: "Brew a pot for the two of us", skill: tea making}
  - {say: "Could I have a chai latte", skill: tea making}
  - {say: "I'm chilly and want to hold a warm cup of tea", skill: tea making}

  - {say: "Espresso, double, no sugar", skill: coffee making}
  - {say: "I didn't sleep last night and have a long day ahead", skill: coffee making}
  - {say: "Make the coffee strong and black", skill: coffee making}
  - {say: "Can you run the coffee machine for me", skill: coffee making}
  - {say: "A cappuccino would be lovely", skill: coffee making}
  - {say: "I need a caffeine fix before my exam", skill: coffee making}
  - {say: "One flat white please", skill: coffee making}
  - {say: "Pour me a java with cream", skill: coffee making}

  - {say: "Slap some ham between two pieces of bread", skill: sandwich making}
  - {say: "I want a BLT", skill: sandwich making}
  - {say: "Pack me something to eat on the train", skill: sandwich making}
  - {say: "Make a club sandwich", skill: sandwich making}
  - {say: "Could you butter some bread and add cheese", skill: sandwich making}
  - {say: "A turkey sub for lunch", skill: sandwich making}
  - {say: "I'm hungry, just something quick in bread", skill: sandwich making}
  - {say: "Make the kids their school sandwiches", skill: sandwich making}

  - {say: "Throw together some rocket and spinach", skill: salad making}
  - {say: "I'm on a diet, something light with vegetables", skill: salad making}
  - {say: "Chop lettuce and cucumber into a bowl", skill: salad making}
  - {say: "A Caesar salad please", skill: salad making}
  - {say: "I want something fresh and raw, lots of leaves", skill: salad making}
  - {say: "Make a side salad to go with dinner", skill: salad making}
  - {say: "Mix tomatoes, onions and olive oil", skill: salad making}
  - {say: "I'd like a Greek salad with feta", skill: salad making}

  - {say: "Cornflakes with cold milk", skill: cereal breakfast}
  - {say: "Fix me a bowl of oats for the morning", skill: cereal breakfast}
  - {say: "I want granola and milk", skill: cereal breakfast}
  - {say: "Breakfast, the usual: cereal", skill: cereal breakfast}
  - {say: "Pour some flakes into a bowl", skill: cereal breakfast}
  - {say: "Can the children have their cereal now", skill: cereal breakfast}
  - {say: "Bran flakes please, I need the fibre", skill: cereal breakfast}
  - {say: "Something crunchy with milk to start the day", skill: cereal breakfast}

  - {say: "Squeeze me some oranges", skill: juice making}
  - {say: "A glass of fresh orange juice", skill: juice making}
  - {say: "I'd like something fruity and cold to drink", skill: juice making}
  - {say: "Blend some fruit into a drink", skill: juice making}
  - {say: "Press some apples for juice", skill: juice making}
  - {say: "Vitamin C, please, in a glass", skill: juice making}
  - {say: "Make a fresh lemonade", skill: juice making}
  - {say: "Could you make a smoothie", skill: juice making}

  - {say: "Lay the table for dinner", skill: table setting}
  - {say: "Put out plates and cutlery for four", skill: table setting}
  - {say: "Guests arrive soon, get the table ready", skill: table setting}
  - {say: "Set a fork and knife beside each plate", skill: table setting}
  - {say: "Could you put the napkins and glasses out", skill: table setting}
  - {say: "Get the dining table ready for lunch", skill: table setting}
  - {say: "Arrange the dishes for supper", skill: table setting}
  - {say: "Place the cutlery for breakfast", skill: table setting}

  - {say: "Wipe down the table", skill: table cleaning}
  - {say: "Clear away the dirty dishes", skill: table cleaning}
  - {say: "There are crumbs everywhere, tidy up", skill: table cleaning}
  - {say: "We're done eating, clean up please", skill: table cleaning}
  - {say: "Somebody knocked over the milk, can you mop it", skill: table cleaning}
  - {say: "Take the plates off the table and wipe it", skill: table cleaning}
  - {say: "The table is sticky", skill: table cleaning}
  - {say: "Tidy the kitchen table after dinner", skill: table cleaning}

  - {say: "Turn on the television", skill: none}
  - {say: "What's the weather tomorrow", skill: none}
  - {say: "Water the plants on the balcony", skill: none}
  - {say: "Call my sister", skill: none}
  - {say: "Play some jazz", skill: none}
  - {say: "My back hurts", skill: none}
  - {say: "Open the window, it's stuffy", skill: none}
  - {say: "Fold the laundry", skill: none}
