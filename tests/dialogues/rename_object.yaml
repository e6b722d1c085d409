# Renaming keeps what was learned under the new name.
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
  - say: rename my coffee mug to lucky mug
    expect: {intent: rename, reply: "now called lucky mug"}
  - arrange: {kind: heterogeneous, seed: 30, include: [mug_03]}
  - say: where is my lucky mug?
    expect: {intent: inspect, grounded: lucky mug}
