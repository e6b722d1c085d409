# The demo home: Alex (the default speaker) and Sam share a flat. Personal objects sit among
# look-alikes (white pill bottles, white mugs, brown glasses cases, black phones, keys).
name: demo
description: Alex and Sam's flat, used by `pga chat` and the demo script.
default_speaker: Alex
owners:
  Alex:
    objects:
      - name: sleeping pills
        instance: pill_bottle_03
        paraphrases: [pills I take at night, sleep medication, sleeping tablets]
        heldout_paraphrases: [the medicine that helps me sleep]
      - name: coffee mug
        instance: mug_03
        paraphrases: [mug, mug I drink coffee from, morning mug]
        heldout_paraphrases: [the cup I have my coffee in]
      - name: house keys
        instance: keys_01
        paraphrases: [keys, front door keys, key ring]
        heldout_paraphrases: [the keys that open our front door]
  Sam:
    objects:
      - name: vitamins
        instance: pill_bottle_02
        paraphrases: [vitamin pills, daily vitamins, multivitamins]
        heldout_paraphrases: [the pills I take every morning]
      - name: glasses case
        instance: glasses_case_02
        paraphrases: [case for my glasses, spectacles case]
        heldout_paraphrases: [the thing I keep my glasses in]
      - name: phone
        instance: phone_02
        paraphrases: [mobile, cell phone, smartphone]
        heldout_paraphrases: [the thing I call people with]
others:
  - pill_bottle_01
  - pill_bottle_04
  - pill_bottle_05
  - pill_bottle_06
  - mug_01
  - mug_02
  - mug_05
  - keys_02
  - keys_03
  - glasses_case_01
  - glasses_case_03
  - phone_01
  - phone_04
  - wallet_01
  - wallet_06
  - book_10
  - tennis_ball_01
  - toothbrush_05
  - cup_02
  - can_11
  - bottle_06
  - remote_05
  - sponge_01
  - jar_05
  - box_06
