"""A rendered frame of the exported MJCF: the hand holding the object at an under-actuated
pose, from the model's ``overview`` camera (``handsynth export --format mjcf --render``).

MuJoCo renders through OpenGL, and picks its back end when it is first imported: on a
machine without a display (no ``DISPLAY``), where ``MUJOCO_GL`` is not set and MuJoCo is not
yet imported, :func:`render_grasp` chooses ``egl``; without any context the error says so in
one line.
"""

from __future__ import annotations

import os

from ..design import DEFAULT_OPTIONS, SYMMETRIC_PARAMS, HandDesign, ManipulationParams, ModelOptions, ParameterError
from ..hands.hand import Hand
from .export import DEFAULT_FINGER_LENGTH

__all__ = ["render_grasp"]


def render_grasp(
    hand: Hand | HandDesign,
    path: str | os.PathLike[str],
    params: ManipulationParams = SYMMETRIC_PARAMS,
    options: ModelOptions = DEFAULT_OPTIONS,
    *,
    grid: str = "coarse",
    finger_length: float = DEFAULT_FINGER_LENGTH,
    seed: int = 0,
    size: tuple[int, int] = (640, 480),
    couplings=None,
) -> str:
    """Render the MJCF of ``hand`` holding the object at one under-actuated pose (drawn with
    ``seed`` from ``grid``) to ``path`` (.png); returns the path.

    With ``couplings`` (an :class:`~handsynth.hands.actuation.Actuation` with gears or fixed
    joints 1, a hand file's ``[actuation]``) the model carries them (:func:`to_mjcf`) and the
    pose is the coupled hand's central grasp (:func:`handsynth.manipulate.start_grasp`), which
    meets them: a free-joint-1 sample would not.

    Raises
    ------
    ParameterError
        Where MuJoCo cannot open an OpenGL context (the message says how to get one), or the
        hand has no under-actuated pose on the grid.
    """
    import sys

    if "mujoco" not in sys.modules and not os.environ.get("DISPLAY"):
        os.environ.setdefault("MUJOCO_GL", "egl")  # headless: before MuJoCo reads it
    import mujoco

    from ..io import atomic_path, check_output_file
    from ..model.kinematics import as_hand
    from .export import check_finger_length, to_mjcf
    from .mujoco_check import _place, _prepare

    check_output_file(path, "--render", (".png",))
    coupled = couplings is not None and not couplings.is_independent
    if coupled:
        h, L = as_hand(hand), check_finger_length(finger_length)
        sample = _coupled_grasp(h, params, options, grid, L, couplings)
    else:
        h, L, _, _, samples = _prepare(hand, params, options, grid, 1, seed, finger_length)
        sample = samples[0]
    model = mujoco.MjModel.from_xml_string(to_mjcf(h, params, options, finger_length=L,
                                                   couplings=couplings if coupled else None))  # fmt: skip
    data = mujoco.MjData(model)
    _place(model, data, sample)
    width, height = size
    try:
        renderer = mujoco.Renderer(model, height, width)
    except Exception as exc:  # noqa: BLE001 - GL back ends fail in many ways; all mean the same here
        raise ParameterError(f"MuJoCo cannot render here ({type(exc).__name__}: {str(exc)[:120]}); headless, "
                             "set MUJOCO_GL=egl (or osmesa) and install its library") from None  # fmt: skip
    try:
        renderer.update_scene(data, camera="overview")
        image = renderer.render()
    finally:
        renderer.close()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with atomic_path(path) as tmp:
        plt.imsave(tmp, image, format="png")
    return os.fspath(path)


def _coupled_grasp(hand, params, options, grid, L: float, couplings) -> dict:
    """The coupled hand's central grasp as a sample :func:`~handsynth.interop.mujoco_check._place`
    takes: joint angles, and the object pose in metres (``L`` the finger length)."""
    from ..grid import get_grid
    from ..manipulate import DEFAULT_KP, start_grasp
    from ..model.kinematics import solve_fingers

    kp = couplings.kp if couplings.kp is not None else DEFAULT_KP
    g = start_grasp(hand, "auto", params=params, options=options, kp=kp, actuation=couplings,
                    grid=get_grid(grid) if isinstance(grid, str) else grid)  # fmt: skip
    q = solve_fingers(hand, options, g.p[None], g.R[None]).q[0]
    return {"q": q, "R": g.R, "p": g.p * L}
