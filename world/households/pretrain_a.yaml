# Pre-training home: only used to pre-train generic grounding. It shares no instance with the
# evaluation homes (kim, garcia); its look-alike groups are the pre-training ones.
name: pretrain_a
description: Pat's studio (pre-training only).
owners:
  Pat:
    objects:
      - name: water bottle
        instance: bottle_02
        paraphrases: [bottle, drinking bottle]
        heldout_paraphrases: [the bottle I take to the gym]
      - name: coffee mug
        instance: mug_08
        paraphrases: [mug, office mug]
        heldout_paraphrases: [the cup I have my coffee in]
others:
  # orange pill bottles
  - pill_bottle_07
  - pill_bottle_08
  - pill_bottle_09
  - pill_bottle_10
  - pill_bottle_11
  - pill_bottle_12
  # black mugs
  - mug_07
  - mug_09
  - mug_10
  - mug_11
  # grey cans
  - can_06
  - can_07
  - can_08
  - can_09
  - can_10
  # pink tubes
  - cosmetics_tube_06
  - cosmetics_tube_07
  - cosmetics_tube_08
  - cosmetics_tube_09
  # blue bottles
  - bottle_01
  - bottle_03
  - bottle_04
  # no look-alikes
  - cup_04
  - wallet_07
  - phone_07
  - remote_06
  - book_12
  - tennis_ball_03
  - keys_04
  - sponge_03
  - jar_07
  - box_07
