# %% [markdown]
# # Your hand against the presets
#
# A hand file of your own, beside the paper's designs and the commercial hands, on one grid.

# %%
# %matplotlib inline

# %%
import os
import tempfile

os.chdir(tempfile.mkdtemp(prefix="handsynth-gallery-"))  # what the examples write goes to a scratch folder

# %%
import pathlib

import handsynth as hs
from handsynth.cli.compare import compare_hands

pathlib.Path("my-hand.toml").write_text('''
name = "my-hand"
description = "a longer thumb on an abduction axis"
[manipulation]
kr = 4
tr = 0.8
[[finger]]
gamma = "pi"
radius = 0.62
l = 0.6
d = 0.55
axis = "abduction"
[[finger]]
gamma = "pi/3"
radius = 0.62
l = 0.5
d = 0.5
[[finger]]
gamma = "-pi/3"
radius = 0.62
l = 0.5
d = 0.5
[object]
contacts = [[-0.15, 0, 0], ["0.15*cos(pi/3)", "0.15*sin(pi/3)", 0], ["0.15*cos(pi/3)", "-0.15*sin(pi/3)", 0]]
''')
rows = compare_hands(["my-hand.toml", "paper-table3-best", "paper-symmetric", "ihy", "schunk-sdh2"], "coarse",
                     kp=100.0)
import pandas as pd

pd.DataFrame(rows)[["hand", "kr", "tr", "fully_actuated", "under_actuated", "held"]]

# %% [markdown]
# The same table from the command line: `handsynth compare my-hand.toml paper-table3-best
# paper-symmetric ihy schunk-sdh2 --grid coarse --stability --plot compare.png`.
#
# Your hand's workspace, drawn:

# %%
from handsynth.hands.handfile import load_hand

mine = load_hand("my-hand.toml")
hs.workspace(mine.hand, mine.params(), grid=hs.get_grid("coarse")).plot()
