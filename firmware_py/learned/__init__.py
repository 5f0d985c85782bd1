"""Learned controllers the firmware flies: what a policy sees (``observation``) and the
plain MLP weight file it is evaluated from (``mlp``), in numpy — no torch, no
stable-baselines3 in the firmware (tests/test_layout.py keeps that rule)."""
