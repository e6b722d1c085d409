# A wrong answer is corrected and becomes training data.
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
  - arrange: {kind: homogeneous, seed: 28, include: [pill_bottle_03, pill_bottle_02]}
  - say: where are my sleeping pills?
    expect: {intent: inspect, grounded: sleeping pills}
  - say: no, that's not my sleeping pills — it's the other one
    expect: {intent: correct, reply: "Sorry"}
  - say: what do you know about my sleeping pills?
    expect: {reply: "sleeping pills: you showed it to me once"}
