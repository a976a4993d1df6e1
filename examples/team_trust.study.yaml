# A trust study of the team task: does a robot that asks earn more trust than one that waits?
#
# Each participant does the tea table (examples/tea_table.scenario.yaml, seed Fig. 4.5) with
# Baxter twice, in counterbalanced order:
# - asks:  the seed's allocation: the robot claims the next step at once, and when the person
#          reaches for the same thing it asks ("Can I finish placing the cup?");
# - waits: the time-aware allocation: the robot leaves the steps a faster person would do to
#          them and takes one over only after a bounded wait; it never needs to ask.
# After each run a short trust and fluency questionnaire (reverse-scored items marked); after
# both, which robot they would rather work with again. Each run's task time, the person's idle
# time, collisions and faults are stored with the answers and analysed beside them.
#
# On the twin (the default) the person is the scenario's simulated one; in a lab, the same
# file runs with the person at the table (the task step then waits for the real run).
study: trust in a robot that asks (tea table)
scales:
  likert5:
    min: 1
    max: 5
    labels: [Strongly disagree, Disagree, Neutral, Agree, Strongly agree]
order: counterbalanced
conditions:
  - id: asks
    label: the robot that asks
    scenario: tea_table.scenario.yaml
    set: { allocation: seed, dialogue: human }
  - id: waits
    label: the robot that waits
    scenario: tea_table.scenario.yaml
    set: { allocation: time }
questionnaires:
  - id: pre
    title: About you
    items:
      - { id: age, text: What is your age?, number: [18, 99] }
      - { id: robots, text: Have you worked with a robot before?, choice: ["Yes", "No"] }
  - id: trial
    title: About the robot you just worked with
    items:
      - { id: dependable, text: The robot is dependable, scale: likert5, subscale: Trust }
      - { id: reliable, text: The robot is reliable, scale: likert5, subscale: Trust }
      - { id: trust, text: I can trust the robot, scale: likert5, subscale: Trust }
      - { id: wary, text: I am wary of the robot, scale: likert5, subscale: Trust, reverse: true }
      - { id: fluent, text: The robot and I worked fluently together, scale: likert5, subscale: Fluency }
      - { id: slowed, text: The robot slowed me down, scale: likert5, subscale: Fluency, reverse: true }
      - { id: understood, text: The robot understood what I was doing, scale: likert5, subscale: Fluency }
steps:
  - consent: >-
      You will do a short table-setting task with a robot, twice. After each time we will ask
      a few questions. You are known here only by a participant code. You may stop at any time.
  - questionnaire: pre
  - trials:
      - task: Please do the task with {robot}.
      - questionnaire: trial
  - choice:
      id: again
      text: Which robot would you rather work with again?
analysis:
  test_value: 3
  one_sample: [Trust@asks, Trust@waits]
  paired:
    - [Trust@asks, Trust@waits]
    - [Fluency@asks, Fluency@waits]
    - [run.time_s@asks, run.time_s@waits]
    - [run.idle_s@asks, run.idle_s@waits]
  correlations: [Trust@asks, Fluency@asks, Trust@waits, Fluency@waits]
  scatter: [[Fluency@asks, Trust@asks]]
  counts: [again]
simulate:
  means: { Trust: 3.4, Fluency: 3.2 }
  sd: 0.7
  noise: 0.6
  correlation: 0.6
  shift: { asks: { Trust: 0.4 }, waits: { Fluency: 0.3 } }
