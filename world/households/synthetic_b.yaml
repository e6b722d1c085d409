# Synthetic home: only used to train the instance encoder (`pga train instance`). Its
# objects are the catalog's synthetic look-alike groups (world/designs.py, synthetic_groups),
# which no other home uses.
name: synthetic_b
description: A shop shelf of look-alikes (instance-encoder training only).
owners:
  Noa:
    objects: []
others:
  # synthetic_bottle_2
  - bottle_15
  - bottle_16
  - bottle_17
  - bottle_18
  - bottle_19
  - bottle_20
  # synthetic_mug_1
  - mug_15
  - mug_16
  - mug_17
  - mug_18
  - mug_19
  - mug_20
  # synthetic_wallet_2
  - wallet_15
  - wallet_16
  - wallet_17
  - wallet_18
  - wallet_19
  - wallet_20
  # synthetic_remote_1
  - remote_08
  - remote_09
  - remote_10
  - remote_11
  - remote_12
  - remote_13
  # synthetic_glasses_case_2
  - glasses_case_17
  - glasses_case_18
  - glasses_case_19
  - glasses_case_20
  - glasses_case_21
  - glasses_case_22
  # synthetic_toothbrush_1
  - toothbrush_09
  - toothbrush_10
  - toothbrush_11
  - toothbrush_12
  - toothbrush_13
  - toothbrush_14
  # synthetic_cosmetics_tube_2
  - cosmetics_tube_19
  - cosmetics_tube_20
  - cosmetics_tube_21
  - cosmetics_tube_22
  - cosmetics_tube_23
  - cosmetics_tube_24
  # synthetic_can_1
  - can_15
  - can_16
  - can_17
  - can_18
  - can_19
  - can_20
  # synthetic_jar_2
  - jar_14
  - jar_15
  - jar_16
  - jar_17
  - jar_18
  - jar_19
