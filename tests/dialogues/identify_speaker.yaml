# 'This is Sam' changes who 'my' means.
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
  - say: this is Sam speaking
    expect: {intent: identify, speaker: Sam}
  - arrange: {kind: heterogeneous, seed: 32, include: [phone_02]}
  - say: where is my phone?
    expect: {intent: inspect, grounded: phone}
