# Evaluation home: every personal object has at least three look-alikes in the home
# (same look-alike group), so homogeneous tables can be laid out for each.
name: garcia
description: Maria and Luis Garcia's apartment (evaluation).
default_speaker: Maria
owners:
  Maria:
    objects:
      - name: blood pressure pills
        instance: pill_bottle_01
        paraphrases: [blood pressure medicine, heart pills]
        heldout_paraphrases: [the pills the doctor gave me for my blood pressure]
      - name: tea mug
        instance: mug_04
        paraphrases: [mug for tea, tea cup]
        heldout_paraphrases: [the one I drink my tea from]
      - name: recipe book
        instance: book_05
        paraphrases: [cookbook, book of recipes]
        heldout_paraphrases: [where I write down my recipes]
      - name: face cream
        instance: cosmetics_tube_05
        paraphrases: [moisturiser, face lotion]
        heldout_paraphrases: [the cream I put on my face]
  Luis:
    objects:
      - name: phone
        instance: phone_05
        paraphrases: [mobile, cell]
        heldout_paraphrases: [the thing I text with]
      - name: wallet
        instance: wallet_04
        paraphrases: [billfold, money wallet]
        heldout_paraphrases: [where I keep my money]
      - name: TV remote
        instance: remote_03
        paraphrases: [remote control, clicker]
        heldout_paraphrases: [the thing that changes the channel]
      - name: cola
        instance: can_02
        paraphrases: [soda, can of cola]
        heldout_paraphrases: [my fizzy drink]
others:
  # white pill bottles
  - pill_bottle_02
  - pill_bottle_03
  - pill_bottle_04
  - pill_bottle_05
  # white mugs
  - mug_01
  - mug_02
  - mug_05
  - mug_06
  # blue books
  - book_01
  - book_02
  - book_03
  - book_04
  # white tubes
  - cosmetics_tube_01
  - cosmetics_tube_02
  - cosmetics_tube_03
  - cosmetics_tube_04
  # black phones
  - phone_01
  - phone_02
  - phone_03
  # black wallets
  - wallet_01
  - wallet_02
  - wallet_03
  - wallet_05
  # black remotes
  - remote_01
  - remote_02
  - remote_04
  # red cans
  - can_01
  - can_03
  - can_04
  - can_05
  # no look-alikes
  - keys_02
  - tennis_ball_01
