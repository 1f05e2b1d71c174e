"""Variable-mass corrections to Pinocchio's rigid-body equations (paper eq. 9-10).

Pinocchio integrates d/dt (I w) = M for the *instantaneous* mass properties, i.e.
I w_dot + w x I w = M. For a body whose mass leaves through nozzle exits, Eke's control-volume
equations (NASA CR-1998-208246, 1998; Eke & Mao, Int. J. Mech. Eng. Educ. 28, 2000) about the
moving mass centre C read, with internal relative flow neglected except at the exits,

    I w_dot + w x I w = M_ext - Idot w - sum_e mdot_e J_e w,        (A)
    m a_C = F_ext + F_thrust - 2 sum_e mdot_e w x r_e,               (B)

mdot_e >= 0 the flow out of exit e, r_e the exit centre relative to C and
J_e = avg over the exit disk of (|r|^2 E - r r^T)
    = (|r_e|^2 + R_e^2/2) E - r_e r_e^T - (R_e^2/4)(E - n_e n_e^T)
(n_e the nozzle axis, R_e the exit radius; with n_e = x this is the matrix of paper eq. 10c).

Signs, derived for a body spinning about its symmetry axis x at rate p: its axial angular
momentum I_xx p changes only by what the leaving gas carries, mdot R_e^2/2 p, so
d(I_xx p)/dt = Idot_xx p + I_xx p_dot = -mdot J_xx p, which is (A). Hence the corrections applied
as external couples on the base body are

    M_Idot = -Idot w     (Idot = dI_C/dt from the tank models; Idot <= 0 as mass leaves),
    M_jet  = -sum_e mdot_e J_e w   (J_e positive semi-definite: always damping),

and the Coriolis force F_C2 = -2 sum_e mdot_e w x r_e acts at C (paper eq. 10a). For a
uniform-burn cylinder venting through its whole aft face these give a constant spin rate and a
transverse rate proportional to (m/m0)^(2 L^2 / (3 R^2 + L^2)) (see tests/validation).
"""

from __future__ import annotations

from .vehicle.layout import VehicleLayout
from .vehicle.tanks import tank_state


class TankRates:
    """Per-tank constants for dI/dt: origins (x, y, z) in the body frame and geometries."""

    def __init__(self, layout: VehicleLayout):
        self.geometries = [t.geometry for t in layout.tanks]
        self.origins = [tuple(float(c) for c in t.origin_A) for t in layout.tanks]


def inertia_rate(rates: TankRates, masses, mdots, mass: float, h, states=None) -> tuple:
    """dI_C/dt (kg m^2/s, body axes, 3 x 3 nested tuples) of the whole vehicle due to
    propellant flow.

    ``masses``/``mdots`` per tank (kg, kg/s, mdot <= 0 when draining), ``mass`` total mass (kg),
    ``h`` = mass x CoM position in the body frame (kg m), ``states`` the tanks' TankState
    records if already evaluated. Uses I_C = I_O - (|h|^2 E - h h^T)/m with I_O, h and m linear
    in the tank contents.
    """
    dixx = diyy = dizz = dixy = dixz = diyz = 0.0
    dm = dhx = dhy = dhz = 0.0
    if states is None:
        states = [tank_state(g, float(m)) for g, m in zip(rates.geometries, masses)]
    for (ox, oy, oz), s, md in zip(rates.origins, states, mdots):
        if md == 0.0:
            continue
        cx = ox + s.com_x
        dcx = s.dcom_x_dm * md
        dm += md
        dhx += md * cx + s.mass * dcx
        dhy += md * oy
        dhz += md * oz
        # d/dt [I_own + m (|c|^2 E - c c^T)], c = (cx, oy, oz), only cx moves inside the tank
        d_own_ax, d_own_tr = s.di_axial_dm * md, s.di_transverse_dm * md
        dixx += d_own_ax + md * (oy * oy + oz * oz)
        diyy += d_own_tr + md * (cx * cx + oz * oz) + s.mass * 2.0 * cx * dcx
        dizz += d_own_tr + md * (cx * cx + oy * oy) + s.mass * 2.0 * cx * dcx
        dixy -= md * cx * oy + s.mass * dcx * oy
        dixz -= md * cx * oz + s.mass * dcx * oz
        diyz -= md * oy * oz
    hx, hy, hz = h
    inv_m = 1.0 / mass
    e = (
        2.0 * (hx * dhx + hy * dhy + hz * dhz) - dm * (hx * hx + hy * hy + hz * hz) * inv_m
    ) * inv_m
    b = dm * inv_m * inv_m

    def corr(hi, hj, dhi, dhj):  # coefficient of the (i, j) entry of the h-terms, i != j
        return -(dhi * hj + hi * dhj) * inv_m + b * hi * hj

    cxx = e + corr(hx, hx, dhx, dhx)
    cyy = e + corr(hy, hy, dhy, dhy)
    czz = e + corr(hz, hz, dhz, dhz)
    cxy, cxz, cyz = corr(hx, hy, dhx, dhy), corr(hx, hz, dhx, dhz), corr(hy, hz, dhy, dhz)
    return (
        (dixx - cxx, dixy - cxy, dixz - cxz),
        (dixy - cxy, diyy - cyy, diyz - cyz),
        (dixz - cxz, diyz - cyz, dizz - czz),
    )
