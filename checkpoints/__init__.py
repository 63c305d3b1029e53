"""Bundled reference checkpoints (package data): one folder per ``<policy>_<task>``.

Each folder holds ``config.json``, ``model.safetensors`` and ``provenance.json`` as written by
``vls train``; ``vls.policies.load_policy("diffusion_touch_cube")`` finds them by name.
"""
