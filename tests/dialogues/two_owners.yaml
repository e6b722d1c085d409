# One person's 'my' never fetches another's things.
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
  - arrange: {kind: heterogeneous, seed: 31, include: [pill_bottle_02, pill_bottle_03]}
  - say: bring me my vitamins
    expect: {reply: "only know Sam's vitamins", held: none}
  - say: bring me my vitamins
    speaker: Sam
    expect: {intent: fetch, grounded: vitamins, held: pill_bottle_02, reply: "Here's your vitamins"}
