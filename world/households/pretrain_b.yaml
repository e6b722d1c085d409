# Pre-training home: only used to pre-train generic grounding. It shares no instance with the
# evaluation homes (kim, garcia); its look-alike groups are the pre-training ones.
name: pretrain_b
description: Robin and Chris's cottage (pre-training only).
default_speaker: Robin
owners:
  Robin:
    objects:
      - name: tea box
        instance: box_02
        paraphrases: [box of tea, tea bags]
        heldout_paraphrases: [the box my tea bags are in]
      - name: sunglasses case
        instance: glasses_case_06
        paraphrases: [glasses case, case for my sunglasses]
        heldout_paraphrases: [the thing my sunglasses go in]
  Chris:
    objects:
      - name: jam
        instance: jar_02
        paraphrases: [jar of jam, strawberry jam]
        heldout_paraphrases: [what I spread on my toast]
others:
  # green books
  - book_06
  - book_07
  - book_08
  - book_09
  # black glasses cases
  - glasses_case_05
  - glasses_case_07
  - glasses_case_08
  # white boxes
  - box_01
  - box_03
  - box_04
  # red jars
  - jar_01
  - jar_03
  - jar_04
  # orange pill bottles
  - pill_bottle_07
  - pill_bottle_08
  - pill_bottle_09
  # black mugs
  - mug_07
  - mug_08
  # no look-alikes
  - bottle_07
  - bottle_08
  - pill_bottle_14
  - mug_13
  - cup_05
  - wallet_08
  - phone_08
  - remote_07
  - glasses_case_10
  - tennis_ball_04
  - toothbrush_07
  - cosmetics_tube_11
  - keys_05
  - can_13
