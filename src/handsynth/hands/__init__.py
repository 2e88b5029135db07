"""What a hand is: its geometry, its actuation and the files that describe it.

- :mod:`~handsynth.hands.hand`: :class:`~handsynth.hands.hand.Hand` and
  :class:`~handsynth.hands.hand.Finger`, any three-fingered hand (the paper's shorthand,
  :class:`handsynth.design.HandDesign`, is one);
- :mod:`~handsynth.hands.actuation`: the actuators as a linear map (tendons, motors, gears,
  fixed joints);
- :mod:`~handsynth.hands.handfile`: hand files (TOML) and the shipped presets;
- :mod:`~handsynth.hands.published`: the numbers and designs the paper publishes.
"""
