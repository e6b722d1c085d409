# 'Stop' halts the arm mid-fetch.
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
  - arrange: {kind: heterogeneous, seed: 33, include: [mug_03]}
  - say: bring me my coffee mug
    stop_after: 0.3
    expect: {reply: "Stopp", held: none}
  - say: what do you know?
    expect: {reply: "coffee mug"}
