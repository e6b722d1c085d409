# Two of the speaker's things fit the words: the agent asks, the answer decides.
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
  - arrange: sparse
  - show: pill_bottle_01
  - say: this is my allergy pills
    expect: {intent: teach, reply: "Got it .* allergy pills"}
  - arrange: {kind: heterogeneous, seed: 27, include: [pill_bottle_03, pill_bottle_01]}
  - say: bring me my pills
    expect: {reply: "Do you mean .*(sleeping pills|allergy pills)", held: none}
  - say: the sleeping pills
    expect: {held: pill_bottle_03}
