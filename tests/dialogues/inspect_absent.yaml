# Asking for objects that are not on the table (and nothing that looks like them is).
# With an untaught look-alike on the table instead: inspect_absent_lookalike.yaml.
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
  - remove: mug_01  # the table's other white mug
  - say: where is my coffee mug?
    expect: {intent: inspect, reply: "can't see your coffee mug", held: none}
  - remove: phone_02
  - say: do you see Sam's phone?
    expect: {intent: inspect, reply: "can't see Sam's phone", held: none}
