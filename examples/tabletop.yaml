# The tabletop assembly (seed Fig. 6.3): two legs, then two bars, then one of two tops.
tree:
  then:
    - and:
        - place: blue_leg
        - place: green_leg
    - and:
        - place: yellow_bar
        - place: pink_bar
    - or:
        - place: orange_top
        - place: purple_top
