# Teaching an object by describing it instead of putting it on the show spot.
household: demo
seed: 1
speaker: Alex
reminiscence: 40
config: {views: 4, finetune_epochs: 4}
turns:
  - arrange: {kind: sparse, seed: 37, include: [book_10]}
  - say: the red book is my recipe book
    expect: {intent: teach, reply: "Got it .* recipe book"}
  - say: what do you know?
    expect: {reply: "recipe book"}
