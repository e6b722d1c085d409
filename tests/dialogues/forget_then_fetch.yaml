# Forgetting is a real edit: the object is gone afterwards.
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
  - say: forget my coffee mug
    expect: {intent: forget, reply: "Forget your coffee mug"}
  - say: "yes"
    expect: {reply: "forgotten your coffee mug"}
  - arrange: {kind: heterogeneous, seed: 29, include: [mug_03]}
  - say: bring me my coffee mug
    expect: {reply: "don't know your coffee mug", held: none}
  - say: what do you know?
    expect: {reply: "sleeping pills", no_reply: "coffee mug"}
