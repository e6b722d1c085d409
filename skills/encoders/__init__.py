"""Crop -> embedding backends behind the `Encoder` seam; the public face is `skills.encoder`.

Modules: `base` (the `Encoder` protocol and the shared crop/cache/batch machinery),
`preprocess` (box checks, letterbox crops, the HSV colour histogram), `cache` (LRU + .npy
directory), `effnet` (EfficientNet-Lite0, the default), `hf` (any local `transformers` vision
model), `projection` (a linear head on top of any encoder). Only `effnet` and `hf` import torch.
"""
