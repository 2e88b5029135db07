# %% [markdown]
# # From a design to MuJoCo
#
# One design through everything handsynth does: its workspaces, what it can hold, a small
# sweep, a short optimization, and the hand exported for MuJoCo. The coarse grid keeps it
# quick; use `hs.get_grid("paper")` for the paper's numbers. This page is a notebook that the
# documentation build runs, so every output below is what the code gives today.

# %%
# %matplotlib inline

# %%
import os
import tempfile

os.chdir(tempfile.mkdtemp(prefix="handsynth-gallery-"))  # what the examples write goes to a scratch folder

# %%
import handsynth as hs

design = hs.HandDesign(Pr=1.25, l=0.5, Or=0.3)  # Table 3's best geometry (eq. 15)
params = hs.ManipulationParams(Kr=4, Tr=0.8)
grid = hs.get_grid("coarse")
result = hs.workspace(design, params, grid=grid)
result  # a notebook shows the counts (and, on the paper grid, the paper's beside them)

# %% [markdown]
# The position workspace, like the paper's Figure 13:

# %%
result.plot()

# %% [markdown]
# ## What the hand can hold
#
# No equilibrium is stable with the tendons held at constant tension: the motors must be
# stiff enough (`kp*`, in units of `k2`). The workspace held as a function of the servo
# stiffness:

# %%
from handsynth.model.stability import summarize

holding = summarize(result.stability(100.0))
print("stable under force control:", holding["stable"])
print("held at kp = 100 k2:", holding["held"], "of", holding["equilibria"])
print("kp that holds half / 90 %:", round(holding["kp_for_50"], 1), "/", round(holding["kp_for_90"], 1))

# %% [markdown]
# ## A small sweep
#
# Palm size against proximal link, at this object and these springs:

# %%
from handsynth import sweep
from handsynth.report import figures

spec = sweep.parse_spec({
    "sweep": {"name": "gallery", "grid": "coarse"},
    "fixed": {"or": 0.3, "kr": 4, "tr": 0.8},
    "axes": {"pr": [1.0, 1.25, 1.5], "l": [0.4, 0.5, 0.6]},
})
df = sweep.run(spec, "out/gallery-sweep", workers=1)
figures.contour_panels(df, "pr", "l", "under_actuated")

# %% [markdown]
# ## A short optimization
#
# CMA-ES over `Pr`, `l` and `Tr` for twelve evaluations: too few to beat the grid, and the
# summary says so.

# %%
from handsynth import optimize

spec = optimize.parse_spec({
    "optimize": {"name": "gallery", "grid": "coarse", "limits": "paper", "budget": 12, "seed": 1},
    "variables": {"pr": [1.0, 2.0], "l": [0.3, 0.7], "tr": [0.6, 1.2]},
    "fixed": {"or": 0.3, "kr": 4},
    "objective": {"maximize": "under_actuated"},
    "baseline": [{"label": "Table 3 best", "pr": 1.25, "l": 0.5, "tr": 0.8}],
})
run = optimize.run(spec, "out/gallery-opt", workers=1, plots=False)
print(run.message)

# %% [markdown]
# ## The hand for MuJoCo
#
# The MJCF has the springs, one tendon and motor per finger, the object as a free body; the
# same hand loads in MuJoCo as it would in your own simulation:

# %%
import mujoco

from handsynth.interop import to_mjcf

model = mujoco.MjModel.from_xml_string(to_mjcf(design, params, finger_length=0.1))
print(model.nbody, "bodies,", model.nu, "actuators,", model.ntendon, "tendons")
