# Fetch a taught pill bottle from a table of look-alike pill bottles.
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
  - arrange: {kind: homogeneous, seed: 21, include: [pill_bottle_03]}
  - say: bring me my sleeping pills
    expect: {intent: fetch, grounded: sleeping pills, held: pill_bottle_03, reply: "Here's your sleeping pills"}
