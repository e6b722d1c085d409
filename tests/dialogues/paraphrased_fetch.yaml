# A paraphrase the person taught, then one they never said.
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
  - say: could you get me the pills I take at night
    expect: {intent: fetch, grounded: sleeping pills, held: pill_bottle_03}
  - arrange: {kind: heterogeneous, seed: 23, include: [mug_03]}
  - say: bring me the mug I drink my morning coffee from
    expect: {intent: fetch, grounded: coffee mug, held: mug_03}
