# Asking for an object that is not on the table while an untaught look-alike of it is.
known_limit: "another white mug (mug_01, a one-cue look-alike the person never taught) is taken for the coffee mug: the frozen features cannot tell them apart (docs/learning.md, Known limits)"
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
  - arrange: {kind: sparse, seed: 25}
  - remove: mug_03
  - say: where is my coffee mug?
    expect: {intent: inspect, reply: "can't see your coffee mug", held: none}
