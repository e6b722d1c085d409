# Everything taught survives a restart of the agent and the sim node.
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
  - restart: true
  - say: what do you know?
    expect: {reply: "sleeping pills.*coffee mug"}
  - arrange: {kind: heterogeneous, seed: 34, include: [pill_bottle_03]}
  - say: bring me my sleeping pills
    expect: {grounded: sleeping pills, held: pill_bottle_03}
