# Teach one object, then fetch it by a paraphrase from a table with other things on it.
household: demo
seed: 1
speaker: Alex
reminiscence: 40
config: {views: 4, finetune_epochs: 4}
turns:
  - arrange: sparse
  - show: pill_bottle_03
  - say: this is my sleeping pills
    expect: {intent: teach, reply: "Got it .* sleeping pills"}
  - arrange: {kind: heterogeneous, seed: 11, include: [pill_bottle_03]}
  - say: bring me the pills I take at night
    expect: {intent: fetch, grounded: sleeping pills, held: pill_bottle_03, reply: "Here's your sleeping pills"}
