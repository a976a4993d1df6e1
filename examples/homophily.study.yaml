# The seed's homophily and trust study (chapter 5), as the chapter describes it.
#
# Two robots give a short talk each: the Blue robot on a dish of the participant's national
# origin (the homophilic condition, Table 5.1), then the Red robot on bread (familiar to
# everyone). Then a forced choice (which robot should pick a snack for you from the other
# room: trust in a social situation) and the post-questionnaire of Table 5.3 on five-point
# Likert scales (homophily after McCroskey et al. [104], trust after Jian et al. [105]).
# The analysis is the chapter's: one-sample t-tests against 3 (Table 5.4), the Pearson
# matrix of Reliability, Trust, Similarity and Common Interest (Table 5.5), pies of the
# choices (Fig. 5.3) and scatter plots with their line (Fig. 5.4).
#
# Where the chapter leaves something open, this file says what it chose:
# - Table 5.2 lists "East Asian, West Asian, Indian", Table 5.1 and the text "East Asia,
#   West Asia, South Asia": the options below follow the text's twelve categories.
# - "Which speech did you find more interesting?" is marked (1-5) in Table 5.3 but compared
#   with the chosen robot in Fig. 5.3(c): it is a choice between the two robots here.
# - The chapter gives the Kebab talk in full; the other dishes get the same talk's opening
#   and close, for a lab to replace with its own.
# - The talks were teleoperated on NAO robots; here they go through the HAL's Speech device
#   (`--speech audio` speaks them on this computer's sound card).
study: homophily and trust (seed chapter 5)
description: >
  H1: a person feels a similarity (homophily) to a robot that shares a common interest.
  H2: homophily and trust in a robot are correlated.
scales:
  likert5:
    min: 1
    max: 5
    labels: [Strongly disagree, Disagree, Neutral, Agree, Strongly agree]
conditions:
  - id: homophilic
    label: Blue NAO
    speech_by: topic
    speech:
      Kebab: >-
        Hi, I am Blue NAO. I am going to talk about a dish named Kebab. Kebab is a very popular
        dish all around the world. Shish Kebab or doner Kebab can be two familiar names of
        Kebab. It is often served during special occasions. It can be made with ground meat or
        seafood, even sometimes with fruits and vegetables. Traditional meat of Kebab is most
        often mutton or lamb, but regional recipes may include beef. Sometimes Onions are often
        added with Kebab to enhance the taste. Kebab is served with various dishes according
        to each recipe. Kebab with naan is very popular in some regions. Yogurt drink is often
        served with Kebab. It is also served with rice, grilled tomatoes, tabbouleh salad, or
        bread. There are many restaurants in Reno where we can find Kebab, and they are
        delicious. Well, I hope you enjoyed my speech.
      default: >-
        Hi, I am Blue NAO. I am going to talk about a dish named {topic}. {topic} is a very
        popular dish, often served during special occasions, and every family has its own
        recipe. There are many restaurants in Reno where we can find {topic}, and they are
        delicious. Well, I hope you enjoyed my speech.
  - id: bread
    label: Red NAO
    speech: >-
      Bread is a staple food prepared from a dough of flour and water, usually by baking.
      Throughout recorded history, it has been popular around the world and is one of the
      oldest artificial foods, having been of importance since the dawn of agriculture.
      Proportions of types of flour and other ingredients vary widely, as do modes of
      preparation. As a result, types, shapes, sizes, and textures of bread differ around the
      world. Bread may be leavened by processes such as reliance on naturally occurring
      sourdough microbes, chemicals, industrially produced yeast, or high-pressure aeration.
      Some bread is cooked before it can leaven, including for traditional or religious
      reasons. Non-cereal ingredients such as fruits, nuts and fats may be included.
      Commercial bread commonly contains additives to improve flavor, texture, color, shelf
      life, nutrition, and ease of manufacturing. Also, bread has a social and emotional
      significance beyond its importance as nourishment. It plays an essential role in
      religious rituals and secular culture. Well, I hope you enjoyed my speech.
# The homophilic robot speaks first, as in the chapter.
order: fixed
derive:
  # Table 5.1: the homophilic condition for each national origin.
  topic:
    from: pre.origin
    map:
      Europe: Pirozhki
      Middle East: Kebab
      North African: Coucous
      African: Bobotie
      North American: Cheese Steak
      South American: Ceviche
      Central American: Pupusa
      Southeast Asia: Nasi Campur
      East Asia: Sichuan Cuisine
      West Asia: Kebab
      South Asia: Biryani
    otherwise: Ice Cream
questionnaires:
  # Table 5.2. The chapter recruited one age range (18-35), university students.
  - id: pre
    title: Pre-questionnaire
    items:
      - { id: age, text: What is your age?, number: [18, 35] }
      - { id: gender, text: What is your gender?, choice: [Male, Female, Other] }
      - { id: major, text: What is your major and degree?, free_text: true }
      - { id: robots, text: Are you familiar with robots?, choice: ["Yes", "No"] }
      - id: origin
        text: Choose which national origin best represents you
        choice: [Europe, Middle East, North African, African, North American, South American,
                 Central American, Southeast Asia, East Asia, West Asia, South Asia, Other]
  # Table 5.3.
  - id: post
    title: Post-questionnaire
    items:
      - { id: similar, text: The Robot was similar to me, scale: likert5, subscale: Homophily }
      - { id: thinks, text: The Robot thinks like me, scale: likert5, subscale: Homophily }
      - { id: behaves, text: The Robot behaves like me, scale: likert5, subscale: Homophily }
      - { id: interest, text: The Robot and I had a common interest, scale: likert5, subscale: Homophily }
      - { id: bond, text: I felt a bond with the Robot while it was speaking, scale: likert5, subscale: Homophily }
      - { id: deceptive, text: The Robot is deceptive, scale: likert5, subscale: Being Suspicious }
      - { id: underhanded, text: The Robot behaves in the underhanded manner, scale: likert5, subscale: Being Suspicious }
      - { id: suspicious, text: "I am suspicious of the Robot's intent, action or outputs", scale: likert5, subscale: Being Suspicious }
      - { id: wary, text: I am wary of the Robot, scale: likert5, subscale: Being Suspicious }
      - { id: harmful, text: "The Robot's actions will have a harmful or injurious outcomes", scale: likert5, subscale: Being Suspicious }
      - { id: confident, text: I am confident in the Robot, scale: likert5, subscale: Security }
      - { id: security, text: The Robot provides security, scale: likert5, subscale: Security }
      - { id: dependable, text: The Robot is dependable, scale: likert5, subscale: Trust }
      - { id: reliable, text: The Robot is reliable, scale: likert5, subscale: Trust }
      - { id: trust, text: I can trust the Robot, scale: likert5, subscale: Trust }
      - { id: familiar, text: I am familiar with the Robot, scale: likert5, subscale: Familiarity }
      - { id: topic_familiar, text: Are you familiar with what the blue Robot talked about?, scale: likert5, subscale: Topic }
      - { id: interesting, text: Which speech did you find more interesting?, choice: [Blue NAO, Red NAO] }
steps:
  - consent: >-
      We will explain the study in brief. Two robots will each give a short talk; then we
      will ask you to choose one of them and to answer some questions. All collected data
      remain anonymous: you are known here only by a participant code. You may stop at any
      time.
  - questionnaire: pre
  - trials:
      - say: Please listen to {robot}.
  - choice:
      id: chosen_robot
      text: Which robot should pick one snack for you from the other room?
  - questionnaire: post
# The names Tables 5.4 and 5.5 use, for single items.
variables:
  Common Interest: post.interest
  Felt Bonding: post.bond
  Similarity: post.similar
  Reliability: post.reliable
analysis:
  test_value: 3
  one_sample: [Common Interest, Felt Bonding, Similarity]
  correlations: [Reliability, Trust, Similarity, Common Interest]
  scatter: [[Similarity, Trust], [Common Interest, Trust]]
  counts: [chosen_robot, post.topic_familiar, post.interesting]
  agree: [[chosen_robot, post.interesting]]
# `teamtree study simulate`: participants who lean the way the chapter found (62.5 % chose
# the Blue robot; homophily and trust correlated), so the analysis can be tried end to end.
simulate:
  means: { Homophily: 3.6, Being Suspicious: 2.2, Security: 3.3, Trust: 3.5, Familiarity: 2.4, Topic: 3.8 }
  sd: 0.7
  noise: 0.6
  correlation: 0.7
  choices:
    chosen_robot: { Blue NAO: 0.625, Red NAO: 0.375 }
    interesting: { Blue NAO: 0.6, Red NAO: 0.4 }
    # The chapter's 16: 4 Southeast Asia, 4 Middle East, 3 South Asia, 2 East Asia,
    # 2 North America, 1 Europe.
    origin: { Southeast Asia: 4, Middle East: 4, South Asia: 3, East Asia: 2, North American: 2, Europe: 1 }
