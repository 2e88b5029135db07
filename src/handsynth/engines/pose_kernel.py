"""The one compiled pose routine: where the contact model lives.

:func:`solve_pose` solves the three fingers at an object pose and fills what every compiled
kernel builds on: the contacts, the distal joints, the joint axes, the joint angles, the
inward normals, the finger Jacobians' inverse transposes ``g_ij`` and the joint wrenches
``s_ij``; :func:`pose_jacobian` then the joint motion per object twist ``J_p`` (the
stability and manipulation kernels). The workspace kernels
(``fast_kernels``), the stability kernel (``stability_kernels``) and the manipulation
solver's linearization (``manipulation_kernels``) all call it, so a change of the contact
model is made here once. The NumPy reference of the same arithmetic is
:mod:`handsynth.model.kinematics`, :mod:`handsynth.model.jacobian` and :mod:`handsynth.model.statics`.

Two packed arrays carry a pose, with named slots (as ``geo``'s ``G_*``/``F_*``):

- ``V`` ``(NV_POSE, 3)`` or more rows, one 3-vector a row, finger ``i``'s at
  ``V_* + i``: ``V_C`` contacts ``c_i``, ``V_B`` distal joints ``b_i``, ``V_EU``/``V_EZ`` the
  flexion plane's in-plane directions, ``V_W`` flexion axes ``w_i = e_z x e_u``, ``V_TH`` joint
  angles ``(theta_i1, theta_i2, theta_i3)``, ``V_N`` inward unit normals, ``V_R`` contact
  offsets from the object centre ``r_i = c_i - p`` (with ``J_p``), and ``V_G + 3 i + j`` the
  ``g_ij`` (the columns of ``J_fi^-T``, eq. 6).
- ``J`` ``(NJ_POSE, 6)`` or more rows, one 6-vector a row: ``J_S + 3 i + j`` the joint wrench
  ``s_ij = (g_ij, c_i x g_ij)`` (moments about the palm origin, eqs. 3 and 5) and
  ``J_P + 3 i + j`` the row of ``J_p`` (docs/model.md S3: ``(g_ij, r_i x g_ij)``, moments
  about the object centre).

A kernel may append its own rows after ``NV_POSE`` and ``NJ_POSE``.

The scalars of the hand come in one float64 array ``geo`` (built by ``packing.pack_geometry``):
``NGLOBAL`` global slots (``G_*``), then ``FSTRIDE`` slots per finger, finger ``i``'s at
``NGLOBAL + FSTRIDE * i`` (offsets ``F_*``). Joint ranges are stored widened by the
boundary rule (``ModelOptions.limit_tol``), the contact bound with ``contact_tol`` applied.

The helpers are compiled once each and inlined by LLVM (``forceinline``), not by Numba, and
take no reference counts (``_nrt=False``): see ``fast_kernels``' module docstring.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

MODE_TOWARD, MODE_FRONT, MODE_ANY = 0, 1, 2
MARGIN = 1e-12

# global slots
G_COS_CONTACT = 0  # cos(contact_angle) + contact_tol
G_DELTA2 = 1  # spring rest angles
G_DELTA3 = 2
G_FINGER_TOL = 3
G_JA_TOL = 4
NGLOBAL = 5
# per-finger slots, at NGLOBAL + FSTRIDE * i
F_AX, F_AY = 0, 1  # base (in the palm plane)
F_L, F_D = 2, 3  # link lengths
F_SPSI, F_CPSI = 4, 5  # sin, cos of the joint-1 axis tilt
F_KX, F_KY, F_KZ = 6, 7, 8  # joint-1 axis k
F_W0X, F_W0Y = 9, 10  # flexion axis at theta1 = 0 (horizontal)
F_V0X, F_V0Y, F_V0Z = 11, 12, 13  # v0 = k x w0
F_TH1LO, F_TH1HI, F_TH2LO, F_TH2HI, F_TH3LO, F_TH3HI = 14, 15, 16, 17, 18, 19
F_TH2_HALF = 20  # 1.0 if the theta2 range holds [-pi/2, pi/2]
F_COS3_LO, F_COS3_HI = 21, 22  # cos of the theta3 range's ends (clipped to [0, pi])
F_TH1_FREE = 23  # 1.0 if the theta1 range holds [-pi, pi]
F_K2S, F_KRS, F_TRS = 24, 25, 26  # multipliers of k2, Kr and Tr (Finger.k2_scale, ...)
F_OFF = 27  # the DH offset between joints 1 and 2 (Finger.offset): joint 2 at a - offset v
F_TIP = 28  # the pad's radius (Finger.tip_radius): the finger reaches t = c + r n (P1)
F_COSC = 29  # the contact-angle bound on the cosine (Finger.contact_cos_bound: the pad's arc, P2)
FSTRIDE = 30
NGEO = NGLOBAL + 3 * FSTRIDE


# rows of the pose's 3-vectors V (finger i's at V_* + i)
V_C, V_B, V_EU, V_EZ, V_W, V_TH, V_N, V_R = 0, 3, 6, 9, 12, 15, 18, 21
V_G = 24  # g_ij at V_G + 3 i + j
NV_POSE = 33
# rows of the pose's 6-vectors J
J_S = 0  # s_ij at J_S + 3 i + j
J_P = 9  # J_p's row 3 i + j at J_P + 3 i + j
NJ_POSE = 18

POSE_OK, POSE_UNREACHED, POSE_SINGULAR = 0, 1, 2
"""What :func:`solve_pose` returns: every finger solved and passed; a finger failed its reach,
contact-angle or joint-limit test (the rest still filled); a finger Jacobian is singular."""


@njit(cache=True, fastmath=False, error_model="numpy", forceinline=True, _nrt=False)
def _branch_sign(geo, f, H, qx, qy, qz, rho, mode):
    """The branch ``s`` (``-1.0`` or ``+1.0``, ``h_perp = s rho v``) ``mode`` takes first.

    As :func:`handsynth.model.kinematics._branch_signs`: ``toward`` the branch whose in-plane
    reach ``r = sin psi H - cos psi (s rho + o)`` is not negative (``o`` the DH offset),
    ``front`` the one with ``cos theta1 >= 0``, each settling a tie by the other test. ``f`` is
    the finger's first slot.
    """
    sp, cp = geo[f + F_SPSI], geo[f + F_CPSI]
    shift = cp * geo[f + F_OFF]
    ahead1, ahead2 = sp * H + cp * rho - shift >= 0.0, sp * H - cp * rho - shift >= 0.0
    if mode != MODE_FRONT and ahead1 != ahead2:  # toward, no tie: no need for cos theta1
        return 1.0 if ahead2 else -1.0
    if rho > 0.0:
        cminus = -(qx * geo[f + F_V0X] + qy * geo[f + F_V0Y] + qz * geo[f + F_V0Z]) / rho
        cplus = -cminus
    else:
        cminus = cplus = 1.0
    front1, front2 = cminus >= 0.0, cplus >= 0.0
    if mode == MODE_FRONT:
        use2 = (ahead2 and not ahead1) if front1 == front2 else (front2 and not front1)
    else:
        use2 = front2 and not front1
    return 1.0 if use2 else -1.0


@njit(cache=True, fastmath=False, error_model="numpy", forceinline=True, _nrt=False)
def _solve_finger(geo, i, px, py, pz, Rc, Nc, mode, angles, V):
    """Finger ``i`` on the branch(es) of ``mode`` into ``V``'s rows; True when it passes.

    The finger reaches its contact ``c_i = p + R c~_i``, or with a pad of radius ``r`` (slot
    ``F_TIP``) the pad's centre ``t_i = c_i + r n_i``; ``V_C + i`` receives ``c_i`` either way
    (the forces act there, so the Jacobian is the contact point's). The reach test and the
    split ``h = H k + h_perp`` are done once for both branches.
    """
    f = NGLOBAL + FSTRIDE * i
    l, d = geo[f + F_L], geo[f + F_D]
    cx, cy, cz = px + Rc[i, 0], py + Rc[i, 1], pz + Rc[i, 2]
    r = geo[f + F_TIP]
    tx, ty, tz = cx, cy, cz  # the point the finger reaches: the contact, or its pad's centre (P1)
    if r != 0.0:
        tx, ty, tz = cx + r * Nc[i, 0], cy + r * Nc[i, 1], cz + r * Nc[i, 2]
    hx, hy, hz = tx - geo[f + F_AX], ty - geo[f + F_AY], tz  # bases lie in the palm plane
    D2 = (hx * hx + hy * hy) + hz * hz
    if geo[f + F_OFF] == 0.0 and (D2 < (l - d) * (l - d) or D2 > (l + d) * (l + d)):
        return False  # (with a DH offset the reach depends on the branch: _finger tests it)
    # h = H k + h_perp; the flexion plane holds k and v = sign h_perp / rho
    if geo[f + F_SPSI] == 0.0:  # the vertical axis: the same numbers, fewer operations
        H, qx, qy, qz = hz, hx, hy, 0.0
        rho = math.sqrt(qx * qx + qy * qy)
    else:
        kx, ky, kz = geo[f + F_KX], geo[f + F_KY], geo[f + F_KZ]
        H = hx * kx + hy * ky + hz * kz
        qx, qy, qz = hx - H * kx, hy - H * ky, hz - H * kz
        rho = math.sqrt(qx * qx + qy * qy + qz * qz)
    sign = _branch_sign(geo, f, H, qx, qy, qz, rho, mode)
    ok = _finger(geo, f, tx, ty, tz, D2, H, qx, qy, qz, rho, i, Nc, sign, angles, V)
    if not ok and mode == MODE_ANY:
        ok = _finger(geo, f, tx, ty, tz, D2, H, qx, qy, qz, rho, i, Nc, -sign, angles, V)
    if ok and r != 0.0 and angles > 0:  # the force acts at the contact, not at the pad's centre
        V[V_C + i, 0], V[V_C + i, 1], V[V_C + i, 2] = cx, cy, cz
    return ok


@njit(cache=True, fastmath=False, error_model="numpy", forceinline=True, _nrt=False)
def _finger(geo, f, cx, cy, cz, D2, H, qx, qy, qz, rho, i, Nc, sign, angles, V):
    """Solve the finger whose slots start at ``f`` on the branch ``sign`` and test it, from
    the point ``c`` it reaches (the contact, or a pad's centre), ``D2 = |c - a|^2`` and the
    split ``h = H k + h_perp`` (``rho = |h_perp|``).

    ``Nc`` (3, 3): the outward unit normals at the contacts for this orientation.
    ``angles``: 0 tests only, computing an angle only where a limit is too close to decide
    on cosines; 1 also stores ``theta2`` and ``theta3`` exactly (``theta1`` only where it is
    limited, else NaN); 2 stores all three.
    Where it passes with ``angles > 0``, ``V``'s rows ``V_C + i``, ``V_B + i``, ``V_EU + i``,
    ``V_EZ + i`` and ``V_TH + i`` receive ``c``, ``b``, ``e_u``, ``e_z`` and the angles.
    Returns True when reach, contact angle and joint limits pass.
    """
    l, d = geo[f + F_L], geo[f + F_D]
    ax, ay = geo[f + F_AX], geo[f + F_AY]
    kx, ky, kz = geo[f + F_KX], geo[f + F_KY], geo[f + F_KZ]
    if rho > 0.0:
        vx, vy, vz = sign * qx / rho, sign * qy / rho, sign * qz / rho
    else:
        vx, vy, vz = geo[f + F_V0X], geo[f + F_V0Y], geo[f + F_V0Z]
    sp, cp = geo[f + F_SPSI], geo[f + F_CPSI]
    if sp == 0.0:  # the vertical axis (e_z = z): what the general lines below give, exactly
        eux, euy, euz = -vx, -vy, 0.0
        ezx, ezy, ezz = 0.0, 0.0, 1.0
        r = -(sign * rho)
        dz = H
    else:
        eux, euy, euz = sp * kx - cp * vx, sp * ky - cp * vy, sp * kz - cp * vz
        ezx, ezy, ezz = cp * kx + sp * vx, cp * ky + sp * vy, cp * kz + sp * vz
        r = sp * H - sign * cp * rho
        dz = cp * H + sign * sp * rho
    off = geo[f + F_OFF]
    if off != 0.0:  # joint 2 at a - off v: seen from it, s rho + off for s rho (kinematics._branch)
        r, dz = r - cp * off, dz + sp * off
        D2 = H * H + (sign * rho + off) * (sign * rho + off)
        if D2 < (l - d) * (l - d) or D2 > (l + d) * (l + d):
            return False
        ax, ay = ax - off * vx, ay - off * vy
    D = math.sqrt(D2)
    if D == 0.0:
        return False
    # Proximal link direction: the target direction turned back by psi (theta3 >= 0 branch).
    cpsi = (l * l + D2 - d * d) / (2.0 * l * D)
    cpsi = min(1.0, max(-1.0, cpsi))
    spsi = math.sqrt(max(0.0, 1.0 - cpsi * cpsi))
    sphi, cphi = r / D, dz / D
    s2 = sphi * cpsi - cphi * spsi
    c2 = cphi * cpsi + sphi * spsi
    if sp == 0.0:  # e_z = z, e_u horizontal
        bx = ax + l * s2 * eux
        by = ay + l * s2 * euy
        bz = l * c2
    else:
        bx = ax + l * (s2 * eux + c2 * ezx)
        by = ay + l * (s2 * euy + c2 * ezy)
        bz = l * (s2 * euz + c2 * ezz)
    if off != 0.0:  # joint 2 off the palm plane where the joint-1 axis tilts
        bz -= off * vz
    # Contact angle: (c - b) . n <= d cos(limit), n the outward unit normal (a pad: its arc, P2)
    if (cx - bx) * Nc[i, 0] + (cy - by) * Nc[i, 1] + (cz - bz) * Nc[i, 2] > d * geo[f + F_COSC]:
        return False
    th2 = th3 = th1 = np.nan
    if angles > 0 or not (geo[f + F_TH2_HALF] > 0.0 and c2 > MARGIN):
        th2 = math.atan2(s2, c2)
        if th2 < geo[f + F_TH2LO] or th2 > geo[f + F_TH2HI]:
            return False
    c3 = min(1.0, max(-1.0, (D2 - l * l - d * d) / (2.0 * l * d)))
    if angles > 0 or not (c3 < geo[f + F_COS3_LO] - MARGIN and c3 > geo[f + F_COS3_HI] + MARGIN):
        if angles == 0 and (c3 > geo[f + F_COS3_LO] + MARGIN or c3 < geo[f + F_COS3_HI] - MARGIN):
            return False
        th3 = math.acos(c3)
        if th3 < geo[f + F_TH3LO] or th3 > geo[f + F_TH3HI]:
            return False
    if angles == 2 or geo[f + F_TH1_FREE] == 0.0:
        vw0 = vx * geo[f + F_W0X] + vy * geo[f + F_W0Y]
        vv0 = vx * geo[f + F_V0X] + vy * geo[f + F_V0Y] + vz * geo[f + F_V0Z]
        th1 = math.atan2(-vw0, vv0)
        if th1 < geo[f + F_TH1LO] or th1 > geo[f + F_TH1HI]:
            return False
    if angles == 0:
        return True
    V[V_C + i, 0], V[V_C + i, 1], V[V_C + i, 2] = cx, cy, cz
    V[V_B + i, 0], V[V_B + i, 1], V[V_B + i, 2] = bx, by, bz
    V[V_EU + i, 0], V[V_EU + i, 1], V[V_EU + i, 2] = eux, euy, euz
    V[V_EZ + i, 0], V[V_EZ + i, 1], V[V_EZ + i, 2] = ezx, ezy, ezz
    V[V_TH + i, 0], V[V_TH + i, 1], V[V_TH + i, 2] = th1, th2, th3
    return True


@njit(cache=True, fastmath=False, error_model="numpy", forceinline=True, _nrt=False)
def _finger_wrenches(geo, i, V, J, ftol):
    """The joint wrenches ``s_ij = (g_ij, c_i x g_ij)`` of finger ``i`` (eqs. 3 and 5).

    ``J_fi`` (3x3) has the columns ``k x (c - a)``, ``w x (c - a)``, ``w x (c - b)``; the
    ``g_ij`` are the columns of ``J_fi^{-T}``, from cross products of those columns over
    ``det J_fi``. Reads ``V``'s contact, distal joint and flexion axis of finger ``i``; fills
    ``V[V_G + 3 i + j] = g_ij`` and ``J[J_S + 3 i + j] = s_ij`` (moments about the palm origin);
    returns False, leaving them unfilled, where ``|det J_fi| < ftol`` (singular).
    """
    f = NGLOBAL + FSTRIDE * i
    cx, cy, cz = V[V_C + i, 0], V[V_C + i, 1], V[V_C + i, 2]
    kx, ky, kz = geo[f + F_KX], geo[f + F_KY], geo[f + F_KZ]
    wx, wy, wz = V[V_W + i, 0], V[V_W + i, 1], V[V_W + i, 2]
    rax, ray, raz = cx - geo[f + F_AX], cy - geo[f + F_AY], cz
    rbx, rby, rbz = cx - V[V_B + i, 0], cy - V[V_B + i, 1], cz - V[V_B + i, 2]
    # Columns of J_fi: k x (c - a), w x (c - o2), w x (c - b); o2 = a but for a DH offset
    j1x, j1y, j1z = ky * raz - kz * ray, kz * rax - kx * raz, kx * ray - ky * rax
    off = geo[f + F_OFF]
    if off != 0.0:  # o2 = a - off v, v = k x w (the plane's direction off the joint-1 axis)
        vx, vy, vz = ky * wz - kz * wy, kz * wx - kx * wz, kx * wy - ky * wx
        rax, ray, raz = rax + off * vx, ray + off * vy, raz + off * vz
    j2x, j2y, j2z = wy * raz - wz * ray, wz * rax - wx * raz, wx * ray - wy * rax
    j3x, j3y, j3z = wy * rbz - wz * rby, wz * rbx - wx * rbz, wx * rby - wy * rbx
    # Rows of J_fi^{-1} (columns of J_fi^{-T}): cross products / det
    k1x, k1y, k1z = j2y * j3z - j2z * j3y, j2z * j3x - j2x * j3z, j2x * j3y - j2y * j3x
    det = j1x * k1x + j1y * k1y + j1z * k1z
    if not abs(det) >= ftol:
        return False
    k2x, k2y, k2z = j3y * j1z - j3z * j1y, j3z * j1x - j3x * j1z, j3x * j1y - j3y * j1x
    k3x, k3y, k3z = j1y * j2z - j1z * j2y, j1z * j2x - j1x * j2z, j1x * j2y - j1y * j2x
    inv = 1.0 / det
    g = V_G + 3 * i
    V[g, 0], V[g, 1], V[g, 2] = k1x * inv, k1y * inv, k1z * inv
    V[g + 1, 0], V[g + 1, 1], V[g + 1, 2] = k2x * inv, k2y * inv, k2z * inv
    V[g + 2, 0], V[g + 2, 1], V[g + 2, 2] = k3x * inv, k3y * inv, k3z * inv
    for j in range(3):
        _wrench(V, g + j, cx, cy, cz, J, J_S + 3 * i + j)
    return True


@njit(cache=True, fastmath=False, error_model="numpy", forceinline=True, _nrt=False)
def _wrench(V, g, ox, oy, oz, J, row):
    """``J[row] = (g, o x g)``, ``g = V[g]``: a force through the point ``o`` as a wrench."""
    gx, gy, gz = V[g, 0], V[g, 1], V[g, 2]
    J[row, 0], J[row, 1], J[row, 2] = gx, gy, gz
    J[row, 3] = oy * gz - oz * gy
    J[row, 4] = oz * gx - ox * gz
    J[row, 5] = ox * gy - oy * gx


@njit(cache=True, fastmath=False, error_model="numpy", forceinline=True, _nrt=False)
def solve_pose(geo, mode, px, py, pz, Rc, Nc, angles, V, J):
    """Solve the three fingers at the object pose and fill the pose's ``V`` and ``J``.

    Parameters
    ----------
    geo : (NGEO,) float64
        The hand and options (``packing.pack_geometry``).
    mode : int
        ``MODE_TOWARD``, ``MODE_FRONT`` or ``MODE_ANY`` (``ModelOptions.theta1_mode``).
    px, py, pz : float
        The object centre ``p``.
    Rc : (3, 3) float64
        ``R c~_i``: the contacts' offsets from the centre (finger, xyz); ``c_i = p + R c~_i``.
    Nc : (3, 3) float64
        The outward unit normals at the contacts (finger, xyz).
    angles : int
        1: the joint angles ``theta_i2``, ``theta_i3`` (``theta_i1`` only where its range is
        limited, else NaN); 2: all three.
    V : (>= NV_POSE, 3) float64
    J : (>= NJ_POSE, 6) float64
        Filled as the module docstring lays them out.

    Returns
    -------
    int
        ``POSE_OK``; ``POSE_UNREACHED`` where a finger fails its reach, contact-angle or
        joint-limit test (that finger's rows keep what they held; the others and the
        wrenches are still filled, so a kernel that solves only kinematic poses may ignore
        it); ``POSE_SINGULAR`` where a finger Jacobian is singular (``|det J_fi| <
        G_FINGER_TOL``; ``g`` and ``s`` not filled from that finger on).

    See Also
    --------
    pose_jacobian : ``J_p`` from what this fills (the stability and manipulation kernels).
    """
    status = POSE_OK
    for i in range(3):
        if not _solve_finger(geo, i, px, py, pz, Rc, Nc, mode, angles, V):
            status = POSE_UNREACHED
        # w = e_z x e_u
        V[V_W + i, 0] = V[V_EZ + i, 1] * V[V_EU + i, 2] - V[V_EZ + i, 2] * V[V_EU + i, 1]
        V[V_W + i, 1] = V[V_EZ + i, 2] * V[V_EU + i, 0] - V[V_EZ + i, 0] * V[V_EU + i, 2]
        V[V_W + i, 2] = V[V_EZ + i, 0] * V[V_EU + i, 1] - V[V_EZ + i, 1] * V[V_EU + i, 0]
        for x in range(3):
            V[V_N + i, x] = -Nc[i, x]  # inward
    ftol = geo[G_FINGER_TOL]
    for i in range(3):
        if not _finger_wrenches(geo, i, V, J, ftol):
            return POSE_SINGULAR
    return status


@njit(cache=True, fastmath=False, error_model="numpy", forceinline=True, _nrt=False)
def pose_jacobian(px, py, pz, V, J):
    """The joint motion per object twist ``J_p`` (docs/model.md S3) of a pose :func:`solve_pose`
    solved at the object centre ``p``: row ``3 i + j`` is ``(g_ij, r_i x g_ij)``, ``r_i = c_i - p``,
    into ``J[J_P + 3 i + j]``, and ``r_i`` into ``V[V_R + i]``."""
    for i in range(3):
        rx, ry, rz = V[V_C + i, 0] - px, V[V_C + i, 1] - py, V[V_C + i, 2] - pz
        V[V_R + i, 0], V[V_R + i, 1], V[V_R + i, 2] = rx, ry, rz
        for j in range(3):
            _wrench(V, V_G + 3 * i + j, rx, ry, rz, J, J_P + 3 * i + j)
