# Development requests for examples/skills-home.yaml: what the fused score's weight and the
# "no skill fits" threshold were chosen on (with the skills' own examples, each left out of
# its skill when scored). Not the held-out set (heldout_requests.yaml).
requests:
  - {say: "It is hot outside", skill: juice making}
  - {say: "I need something to drink", skill: tea making}
  - {say: "I want a hot drink with sugar", skill: tea making}
  - {say: "I am thirsty for an americano", skill: coffee making}
  - {say: "bread and meat please", skill: sandwich making}
  - {say: "I want to eat vegetables", skill: salad making}
  - {say: "a cereal breakfast", skill: cereal breakfast}
  - {say: "fresh orange juice", skill: juice making}
  - {say: "put the forks on the table", skill: table setting}
  - {say: "wipe the table", skill: table cleaning}
  - {say: "I am tired of walking", skill: none}
  - {say: "Take me to the doctor", skill: none}
  - {say: "How is the weather today", skill: none}
  - {say: "Read me a story", skill: none}
  - {say: "The car needs fuel", skill: none}
