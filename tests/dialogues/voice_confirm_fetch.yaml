# A fetch heard only just clearly (push-to-talk, confidence under confirm_below) is asked
# about before the arm moves: "no" drops it, "yes" does it.
household: demo
seed: 1
speaker: Alex
reminiscence: 40
config: {views: 4, finetune_epochs: 4}
taught:
  - {owner: Alex, name: sleeping pills, instance: pill_bottle_03, paraphrases: [pills I take at night, sleep medication]}
  - {owner: Alex, name: coffee mug, instance: mug_03, paraphrases: [morning mug]}
  - {owner: Sam, name: vitamins, instance: pill_bottle_02, paraphrases: [daily vitamins]}
  - {owner: Sam, name: phone, instance: phone_02, paraphrases: [mobile]}
turns:
  - arrange: {kind: heterogeneous, seed: 22, include: [pill_bottle_03]}
  - say: bring me my sleeping pills
    unsure: true
    expect: {reply: "Did you say “bring me my sleeping pills”\\?", intent: fetch, held: none}
  - say: "no"
    expect: {reply: "say it again", held: none}
  - say: bring me my sleeping pills
    unsure: true
    expect: {reply: "Did you say", held: none}
  - say: "yes"
    expect: {grounded: sleeping pills, held: pill_bottle_03}
  - say: what do you know?
    unsure: true
    expect: {no_reply: "Did you say", intent: list}
