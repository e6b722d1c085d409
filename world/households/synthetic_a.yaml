# Synthetic home: only used to train the instance encoder (`pga train instance`). Its
# objects are the catalog's synthetic look-alike groups (world/designs.py, synthetic_groups),
# which no other home uses.
name: synthetic_a
description: A shop shelf of look-alikes (instance-encoder training only).
owners:
  Lee:
    objects: []
others:
  # synthetic_bottle_1
  - bottle_09
  - bottle_10
  - bottle_11
  - bottle_12
  - bottle_13
  - bottle_14
  # synthetic_pill_bottle_2
  - pill_bottle_21
  - pill_bottle_22
  - pill_bottle_23
  - pill_bottle_24
  - pill_bottle_25
  - pill_bottle_26
  # synthetic_wallet_1
  - wallet_09
  - wallet_10
  - wallet_11
  - wallet_12
  - wallet_13
  - wallet_14
  # synthetic_phone_2
  - phone_15
  - phone_16
  - phone_17
  - phone_18
  - phone_19
  - phone_20
  # synthetic_glasses_case_1
  - glasses_case_11
  - glasses_case_12
  - glasses_case_13
  - glasses_case_14
  - glasses_case_15
  - glasses_case_16
  # synthetic_book_2
  - book_20
  - book_21
  - book_22
  - book_23
  - book_24
  - book_25
  # synthetic_cosmetics_tube_1
  - cosmetics_tube_13
  - cosmetics_tube_14
  - cosmetics_tube_15
  - cosmetics_tube_16
  - cosmetics_tube_17
  - cosmetics_tube_18
  # synthetic_box_2
  - box_15
  - box_16
  - box_17
  - box_18
  - box_19
  - box_20
  # synthetic_jar_1
  - jar_08
  - jar_09
  - jar_10
  - jar_11
  - jar_12
  - jar_13
