# Synthetic home: only used to train the instance encoder (`pga train instance`). Its
# objects are the catalog's synthetic look-alike groups (world/designs.py, synthetic_groups),
# which no other home uses.
name: synthetic_c
description: A shop shelf of look-alikes (instance-encoder training only).
owners:
  Ari:
    objects: []
others:
  # synthetic_pill_bottle_1
  - pill_bottle_15
  - pill_bottle_16
  - pill_bottle_17
  - pill_bottle_18
  - pill_bottle_19
  - pill_bottle_20
  # synthetic_mug_2
  - mug_21
  - mug_22
  - mug_23
  - mug_24
  - mug_25
  - mug_26
  # synthetic_phone_1
  - phone_09
  - phone_10
  - phone_11
  - phone_12
  - phone_13
  - phone_14
  # synthetic_remote_2
  - remote_14
  - remote_15
  - remote_16
  - remote_17
  - remote_18
  - remote_19
  # synthetic_book_1
  - book_14
  - book_15
  - book_16
  - book_17
  - book_18
  - book_19
  # synthetic_toothbrush_2
  - toothbrush_15
  - toothbrush_16
  - toothbrush_17
  - toothbrush_18
  - toothbrush_19
  - toothbrush_20
  # synthetic_box_1
  - box_09
  - box_10
  - box_11
  - box_12
  - box_13
  - box_14
  # synthetic_can_2
  - can_21
  - can_22
  - can_23
  - can_24
  - can_25
  - can_26
