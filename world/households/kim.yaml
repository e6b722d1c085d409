# Evaluation home: every personal object has at least three look-alikes in the home
# (same look-alike group), so homogeneous tables can be laid out for each.
name: kim
description: Kim and Jordan's house (evaluation).
default_speaker: Kim
owners:
  Kim:
    objects:
      - name: sleeping pills
        instance: pill_bottle_06
        paraphrases: [pills I take at night, sleep medication, sleeping tablets]
        heldout_paraphrases: [the medicine that helps me sleep]
      - name: coffee mug
        instance: mug_02
        paraphrases: [mug I drink coffee from, morning mug, coffee cup]
        heldout_paraphrases: [the cup I have my coffee in]
      - name: hand cream
        instance: cosmetics_tube_03
        paraphrases: [hand lotion, cream for my hands]
        heldout_paraphrases: [the tube I put on my dry hands]
      - name: reading glasses case
        instance: glasses_case_04
        paraphrases: [glasses case, case for my reading glasses]
        heldout_paraphrases: [the thing my reading glasses go in]
      - name: phone
        instance: phone_03
        paraphrases: [mobile, cell phone, smartphone]
        heldout_paraphrases: [the thing I call people with]
  Jordan:
    objects:
      - name: vitamins
        instance: pill_bottle_04
        paraphrases: [vitamin pills, daily vitamins]
        heldout_paraphrases: [the pills I take every morning]
      - name: wallet
        instance: wallet_02
        paraphrases: [billfold, card wallet]
        heldout_paraphrases: [the thing I keep my cards in]
      - name: toothbrush
        instance: toothbrush_02
        paraphrases: [tooth brush, brush for my teeth]
        heldout_paraphrases: [what I brush my teeth with]
others:
  # white pill bottles
  - pill_bottle_01
  - pill_bottle_02
  - pill_bottle_03
  - pill_bottle_05
  # white mugs
  - mug_01
  - mug_03
  - mug_04
  - mug_05
  - mug_06
  # white tubes
  - cosmetics_tube_01
  - cosmetics_tube_02
  - cosmetics_tube_04
  - cosmetics_tube_05
  # brown glasses cases
  - glasses_case_01
  - glasses_case_02
  - glasses_case_03
  # black phones
  - phone_01
  - phone_02
  - phone_04
  - phone_05
  # black wallets
  - wallet_01
  - wallet_03
  - wallet_04
  - wallet_05
  # blue toothbrushes
  - toothbrush_01
  - toothbrush_03
  - toothbrush_04
  # no look-alikes
  - keys_01
  - book_10
  - bottle_05
  - sponge_01
