# Seed Fig. 6.2(b): the input demonstrations of the GA validation experiment (chapter 6.2).
# Each demonstration is the order in which the objects were placed. Good ones are valid
# complete executions; bad ones are invalid (complete, or broken off part way).
#   teamtree learn examples/fig6_2_demos.yaml
#   teamtree learn examples/fig6_2_demos.yaml --truth examples/fig6_2_truth.tree --runs 100
good:
  - [blue_leg, green_leg, yellow_bar, pink_bar, orange_top]
  - [blue_leg, green_leg, pink_bar, yellow_bar, purple_top]
  - [green_leg, blue_leg, pink_bar, yellow_bar, orange_top]
bad:
  - [pink_bar, purple_top, yellow_bar, blue_leg, green_leg]
  - [yellow_bar, pink_bar, orange_top, blue_leg, green_leg]
