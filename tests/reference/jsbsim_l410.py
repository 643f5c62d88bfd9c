#!/usr/bin/env python3
"""JSBSim L410 reference harness for the `recon` Rust crate.

Produces (a) data the Rust L410 aircraft definition is built from and
(b) reference results the Rust tests compare against.

Subcommands (each writes one JSON document to --out):

    trim          settled level flight at three conditions A, B, C
    doublet       elevator-position doublet from condition B, 20 s time history
    thrust-table  single-engine thrust/torque/N1 map, spool times, windmill, reverse
    performance   stall speeds, takeoff ground roll, rate of climb AEO / OEI

See README.md next to this file for the methods, conventions and quirks.

The installed JSBSim package is never modified: the L410 aircraft, engine and
systems folders are copied into a temporary root directory, the propeller
diameter (which lacks a unit and is read as 99 ft) is patched to 99 in, and the
model is loaded from there.

Units: JSBSim works in ft / lbf / slug; the JSON carries SI values, with the
unit in the key suffix (_m, _m_s, _rad, _deg, _n, _kg, _s, ...). A few native
values (e.g. CG in inches, torque in ft*lbf) are given alongside, with the
native unit in the key.
"""

import argparse
import atexit
import contextlib
import json
import math
import os
import shutil
import sys
import tempfile
import time

import jsbsim

# --------------------------------------------------------------------------
# Constants and unit conversions
# --------------------------------------------------------------------------

DT = 1.0 / 120.0                    # integration step [s]
FT = 0.3048                         # m per ft
IN = 0.0254                         # m per in
KT = 1852.0 / 3600.0                # m/s per kt
LBF = 4.4482216152605               # N per lbf
LB = 0.45359237                     # kg per lb
SLUG_FT2 = 14.593902937206 * FT**2  # kg*m^2 per slug*ft^2
FTLBF = LBF * FT                    # N*m per ft*lbf
HP = 745.69987158227                # W per hp
PSF = LBF / FT**2                   # Pa per lbf/ft^2
SLUG_FT3 = 14.593902937206 / FT**3  # kg/m^3 per slug/ft^3
DEG = math.pi / 180.0

EMPTY_WEIGHT_LBS = 8467.0
TANK_CAPACITY_LBS = 981.0
FULL_WEIGHT_LBS = EMPTY_WEIGHT_LBS + 2 * TANK_CAPACITY_LBS   # 10429 lb
IELU_MAX_TORQUE_FTLB = 1751.0       # engtm601.xml <ielumaxtorque>
FLAP_MAX_DEG = 42.0                 # last detent of the flap kinematic

# Elevator FCS: <aerosurface_scale> with range [-0.35, +0.175] rad and the
# default (zero-centred) domain [-1, 1]. JSBSim maps the two halves separately:
#   norm < 0 -> pos = 0.35 * norm,  norm > 0 -> pos = 0.175 * norm
# (verified numerically by `doublet`, see "elevator_mapping" in its output).
ELEV_MIN_RAD, ELEV_MAX_RAD = -0.35, 0.175
AIL_MAX_RAD = 0.45                  # left aileron pos = 0.45 * aileron-cmd-norm
RUD_MAX_RAD = 0.35                  # rudder pos = 0.35 * rudder-cmd-norm

# Propeller lever: fcs/advance-cmd-norm selects the governed prop speed
# minrpm + (maxrpm - minrpm) * advance = 1600 .. 2080 rpm. JSBSim's default is
# 0 (1600 rpm), at which the IELU torque limiter caps full-throttle thrust at
# about half. All runs here use 1.0 (prop levers full forward, 2080 rpm).
PROP_ADVANCE = 1.0

# Reference runway / position (aircraft/L410/reset00.xml).
REF_LAT_DEG, REF_LON_DEG = 29.593978, -95.163839

# --------------------------------------------------------------------------
# Model loading
# --------------------------------------------------------------------------

_ROOT = None


def patched_root():
    """Copy the L410 model into a temp root and fix the propeller diameter."""
    global _ROOT
    if _ROOT is not None:
        return _ROOT
    pkg = os.path.dirname(jsbsim.__file__)
    root = tempfile.mkdtemp(prefix="recon_l410_")
    atexit.register(shutil.rmtree, root, True)
    for sub in ("aircraft/L410", "engine", "systems"):
        src = os.path.join(pkg, sub)
        if os.path.isdir(src):
            shutil.copytree(src, os.path.join(root, sub))
    prop = os.path.join(root, "engine", "vrtule2.xml")
    with open(prop) as f:
        text = f.read()
    old = "<diameter>   99 </diameter>"
    if old not in text:
        raise RuntimeError("vrtule2.xml: diameter line not found, patch needs review")
    with open(prop, "w") as f:
        f.write(text.replace(old, '<diameter unit="IN"> 99 </diameter>'))
    _ROOT = root
    return root


@contextlib.contextmanager
def quiet_stdout():
    """Silence JSBSim's C++ banner/notes written straight to fd 1 and 2."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in saved + [devnull]:
            os.close(fd)


def new_fdm():
    root = patched_root()
    with quiet_stdout():
        fdm = jsbsim.FGFDMExec(root)
        fdm.set_debug_level(0)
        fdm.set_aircraft_path("aircraft")
        fdm.set_engine_path("engine")
        fdm.set_systems_path("systems")
        if not fdm.load_model("L410"):
            raise RuntimeError("failed to load L410")
    fdm.set_dt(DT)
    return fdm


def geometric_from_pressure_alt_ft(hp_ft):
    """First guess of geometric altitude for an ISA pressure altitude."""
    r = 20925646.32546  # JSBSim sea-level radius [ft]
    return hp_ft * r / (r - hp_ft)


def init_air(fdm, hp_ft, cas_kt, flaps_deg, gear_down, fuel_each_lbs,
             gamma_deg=0.0, alpha_deg=3.0, throttle=0.5, terrain_ft=0.0,
             psi_deg=0.0):
    """Airborne initial condition at a given pressure altitude and CAS.

    Flaps and gear commands are set before run_ic(); their kinematic
    actuators still travel from the default position after the start, which
    the closed-loop settling absorbs.
    """
    fdm["ic/terrain-elevation-ft"] = terrain_ft
    fdm["ic/lat-geod-deg"] = REF_LAT_DEG
    fdm["ic/long-gc-deg"] = REF_LON_DEG
    fdm["ic/psi-true-deg"] = psi_deg
    fdm["ic/phi-deg"] = 0.0
    fdm["ic/beta-deg"] = 0.0
    fdm["ic/alpha-deg"] = alpha_deg
    fdm["ic/gamma-deg"] = gamma_deg
    for i in range(2):
        fdm[f"propulsion/tank[{i}]/contents-lbs"] = fuel_each_lbs
        fdm[f"fcs/throttle-cmd-norm[{i}]"] = throttle
        fdm[f"fcs/advance-cmd-norm[{i}]"] = PROP_ADVANCE
    # Flap kinematic input is NORMALISED (0..1, scaled by the 42 deg last
    # detent), not degrees.
    fdm["/controls/flight/flaps-cond"] = flaps_deg / FLAP_MAX_DEG
    fdm["/controls/gear/gear-down-cond"] = 1.0 if gear_down else 0.0
    h = geometric_from_pressure_alt_ft(hp_ft)
    for _ in range(3):       # correct geometric altitude to hit pressure altitude
        fdm["ic/h-sl-ft"] = h
        fdm["ic/vc-kts"] = cas_kt
        fdm.run_ic()
        h += hp_ft - fdm["atmosphere/pressure-altitude"]
    fdm["propulsion/set-running"] = -1
    fdm["propulsion/fuel_freeze"] = 1   # constant weight/CG during every run
    return h


# --------------------------------------------------------------------------
# Small helpers
# --------------------------------------------------------------------------

def clamp(x, lo, hi):
    return lo if x < lo else hi if x > hi else x


def elev_norm_from_pos(pos_rad):
    """Inverse of the elevator aerosurface_scale (piecewise linear)."""
    pos_rad = clamp(pos_rad, ELEV_MIN_RAD, ELEV_MAX_RAD)
    return pos_rad / -ELEV_MIN_RAD if pos_rad < 0 else pos_rad / ELEV_MAX_RAD


class PI:
    """PI controller with conditional-integration anti-windup."""

    def __init__(self, kp, ki, lo, hi, i0=0.0):
        self.kp, self.ki, self.lo, self.hi, self.i = kp, ki, lo, hi, i0

    def __call__(self, err, extra=0.0):
        u = self.kp * err + self.i + extra
        if (self.lo < u < self.hi) or (u >= self.hi and err < 0) or (u <= self.lo and err > 0):
            self.i += self.ki * err * DT
        return clamp(self.kp * err + self.i + extra, self.lo, self.hi)


def r6(x):
    """Round for JSON: deterministic, compact, ample precision."""
    if isinstance(x, float):
        return float(f"{x:.9g}")
    return x


def rlist(xs):
    return [r6(float(x)) for x in xs]


# --------------------------------------------------------------------------
# Autopilot used to "settle" (JSBSim's own trim does not converge for L410)
# --------------------------------------------------------------------------

class Autopilot:
    """Closed-loop flight controller.

    Pitch: elevator position = PI(theta - theta_cmd) + Kq*q (positive
    elevator = trailing edge down = nose down). theta_cmd comes from an outer
    loop: either altitude hold (PI on h error + hdot damping) or airspeed hold
    (PI on CAS error, "speed on elevator").
    Throttle: PI on CAS (speed on throttle), or fixed.
    Roll: aileron position = PI(phi_cmd - phi) - Kp*p; phi_cmd = 0, or from a
    heading hold (OEI).
    Yaw: rudder position = PI(beta_cmd - beta) + Kr*r (positive rudder =
    nose-left yaw moment in this model).
    """

    def __init__(self, fdm, mode_pitch="alt", mode_thr="speed", cas_ref=None,
                 h_ref=None, throttle=None, heading_hold=False, theta0=0.0,
                 de0=0.0, thr0=0.5, max_bank_deg=5.0):
        self.fdm = fdm
        self.mode_pitch, self.mode_thr = mode_pitch, mode_thr
        self.cas_ref = cas_ref
        self.h_ref = h_ref
        self.throttle = throttle
        self.heading_hold = heading_hold
        self.psi_ref = fdm["attitude/psi-rad"]
        self.pitch_inner = PI(1.5, 1.0, ELEV_MIN_RAD, ELEV_MAX_RAD, de0)
        self.alt = PI(0.0006, 0.00006, -10 * DEG, 20 * DEG, theta0)
        self.spd = PI(0.02, 0.004, -15 * DEG, 25 * DEG, theta0)
        self.thr = PI(0.04, 0.01, 0.0, 1.0, thr0)
        self.roll = PI(1.5, 0.5, -AIL_MAX_RAD, AIL_MAX_RAD)
        self.yaw = PI(6.0, 4.0, -RUD_MAX_RAD, RUD_MAX_RAD)
        self.hdg = PI(2.0, 1.0, -max_bank_deg * DEG, max_bank_deg * DEG)

    def step(self):
        f = self.fdm
        cas = f["velocities/vc-kts"]
        if self.mode_pitch == "alt":
            theta_cmd = self.alt(self.h_ref - f["position/h-sl-ft"],
                                 extra=-0.006 * f["velocities/h-dot-fps"])
        else:  # speed on elevator
            theta_cmd = self.spd(cas - self.cas_ref)
        de = self.pitch_inner(f["attitude/theta-rad"] - theta_cmd,
                              extra=0.6 * f["velocities/q-rad_sec"])
        f["fcs/elevator-cmd-norm"] = elev_norm_from_pos(de)

        if self.mode_thr == "speed":
            thr = self.thr(self.cas_ref - cas)
        else:
            thr = self.throttle
        for i in range(2):
            f[f"fcs/throttle-cmd-norm[{i}]"] = thr

        phi_cmd = 0.0
        if self.heading_hold:
            dpsi = math.remainder(self.psi_ref - f["attitude/psi-rad"], 2 * math.pi)
            # bank command integrates the yaw-rate / heading error
            phi_cmd = self.hdg(0.1 * dpsi - f["velocities/r-rad_sec"])
        da = self.roll(phi_cmd - f["attitude/phi-rad"],
                       extra=-0.6 * f["velocities/p-rad_sec"])
        f["fcs/aileron-cmd-norm"] = da / AIL_MAX_RAD
        dr = self.yaw(-f["aero/beta-rad"], extra=1.0 * f["velocities/r-rad_sec"])
        f["fcs/rudder-cmd-norm"] = dr / RUD_MAX_RAD


# Convergence criteria for the settled ("trimmed") state, evaluated over the
# last WINDOW_S seconds of closed-loop flight.
CONVERGENCE = {
    "window_s": 5.0,
    "min_time_s": 40.0,
    "max_time_s": 240.0,
    "max_cas_span_kt": 0.02,
    "max_abs_cas_error_kt": 0.05,
    "max_abs_alt_error_ft": 0.5,
    "max_abs_hdot_fps": 0.02,
    "max_abs_phi_deg": 0.01,
    "max_abs_beta_deg": 0.01,
    "max_throttle_span": 2e-4,
    "max_elevator_span_rad": 2e-5,
}


def settle(fdm, ap, check_alt=True):
    """Fly the autopilot until CONVERGENCE holds; return (time_s, converged)."""
    c = CONVERGENCE
    n_win = int(round(c["window_s"] / DT))
    hist = []
    t = 0.0
    while t < c["max_time_s"]:
        ap.step()
        fdm.run()
        t += DT
        hist.append((fdm["velocities/vc-kts"], fdm["position/h-sl-ft"],
                     fdm["velocities/h-dot-fps"], fdm["attitude/phi-rad"],
                     fdm["aero/beta-rad"], fdm["fcs/throttle-cmd-norm[0]"],
                     fdm["fcs/elevator-pos-rad"]))
        if len(hist) > n_win:
            hist.pop(0)
        if t < c["min_time_s"] or len(hist) < n_win or int(round(t / DT)) % 60:
            continue
        cas = [x[0] for x in hist]
        ok = (max(cas) - min(cas) < c["max_cas_span_kt"]
              and max(abs(x[2]) for x in hist) < c["max_abs_hdot_fps"]
              and max(abs(x[3]) for x in hist) < c["max_abs_phi_deg"] * DEG
              and max(abs(x[4]) for x in hist) < c["max_abs_beta_deg"] * DEG
              and max(x[5] for x in hist) - min(x[5] for x in hist) < c["max_throttle_span"]
              and max(x[6] for x in hist) - min(x[6] for x in hist) < c["max_elevator_span_rad"])
        if ap.cas_ref is not None and ap.mode_thr == "speed":
            ok = ok and max(abs(v - ap.cas_ref) for v in cas) < c["max_abs_cas_error_kt"]
        if check_alt and ap.h_ref is not None:
            ok = ok and max(abs(x[1] - ap.h_ref) for x in hist) < c["max_abs_alt_error_ft"]
        if ok:
            return t, True
    return t, False


# --------------------------------------------------------------------------
# State snapshots
# --------------------------------------------------------------------------

def mass_props(fdm):
    w = fdm["inertia/weight-lbs"]
    d = {
        "weight_lbs": w, "weight_n": w * LBF, "mass_kg": w * LB,
        "fuel_tank_lbs": [fdm[f"propulsion/tank[{i}]/contents-lbs"] for i in range(2)],
        "cg_x_in": fdm["inertia/cg-x-in"], "cg_y_in": fdm["inertia/cg-y-in"],
        "cg_z_in": fdm["inertia/cg-z-in"],
        "cg_m": [fdm["inertia/cg-x-in"] * IN, fdm["inertia/cg-y-in"] * IN,
                 fdm["inertia/cg-z-in"] * IN],
    }
    for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"):
        v = fdm[f"inertia/{k}-slugs_ft2"]
        d[f"{k}_slug_ft2"] = v
        d[f"{k}_kg_m2"] = v * SLUG_FT2
    return d


def engine_state(fdm, i):
    e = f"propulsion/engine[{i}]"
    thrust = fdm[f"{e}/thrust-lbs"]
    torque = fdm[f"{e}/propeller-torque-ftlb"]
    return {
        "throttle_cmd_norm": fdm[f"fcs/throttle-cmd-norm[{i}]"],
        "throttle_pos_norm": fdm[f"fcs/throttle-pos-norm[{i}]"],
        "thrust_lbs": thrust, "thrust_n": thrust * LBF,
        "shaft_power_hp": fdm[f"{e}/power-hp"],
        "shaft_power_w": fdm[f"{e}/power-hp"] * HP,
        "prop_torque_ftlb": torque, "prop_torque_nm": torque * FTLBF,
        "torque_pct_of_1751": abs(torque) / IELU_MAX_TORQUE_FTLB * 100.0,
        "prop_rpm": fdm[f"{e}/propeller-rpm"],
        "n1_pct": fdm[f"{e}/n1"],
        "blade_angle_deg": fdm[f"{e}/blade-angle"],
        "advance_ratio": fdm[f"{e}/advance-ratio"],
        "ielu_intervening": bool(fdm[f"{e}/ielu_intervent"]),
        # thrust power / shaft power; > 1 is unphysical (see README)
        "thrust_power_over_shaft_power":
            (thrust * fdm["velocities/u-aero-fps"] / (fdm[f"{e}/power-hp"] * 550.0))
            if fdm[f"{e}/power-hp"] > 1.0 else None,
    }


def flight_state(fdm):
    f = fdm
    return {
        "alpha_rad": f["aero/alpha-rad"], "alpha_deg": f["aero/alpha-deg"],
        "beta_rad": f["aero/beta-rad"], "beta_deg": f["aero/beta-deg"],
        "theta_rad": f["attitude/theta-rad"], "theta_deg": f["attitude/theta-deg"],
        "phi_rad": f["attitude/phi-rad"], "psi_rad": f["attitude/psi-rad"],
        "gamma_rad": f["flight-path/gamma-rad"],
        "tas_m_s": f["velocities/vtrue-fps"] * FT, "tas_kt": f["velocities/vtrue-kts"],
        "cas_m_s": f["velocities/vc-kts"] * KT, "cas_kt": f["velocities/vc-kts"],
        "eas_m_s": f["velocities/ve-fps"] * FT,
        "mach": f["velocities/mach"],
        "density_kg_m3": f["atmosphere/rho-slugs_ft3"] * SLUG_FT3,
        "pressure_pa": f["atmosphere/P-psf"] * PSF,
        "temperature_k": f["atmosphere/T-R"] * 5.0 / 9.0,
        "qbar_pa": f["aero/qbar-psf"] * PSF,
        "altitude_geometric_m": f["position/h-sl-ft"] * FT,
        "altitude_pressure_m": f["atmosphere/pressure-altitude"] * FT,
        "altitude_pressure_ft": f["atmosphere/pressure-altitude"],
        "elevator_pos_rad": f["fcs/elevator-pos-rad"],
        "elevator_cmd_norm": f["fcs/elevator-cmd-norm"],
        "left_aileron_pos_rad": f["fcs/left-aileron-pos-rad"],
        "right_aileron_pos_rad": f["fcs/right-aileron-pos-rad"],
        "aileron_cmd_norm": f["fcs/aileron-cmd-norm"],
        "rudder_pos_rad": f["fcs/rudder-pos-rad"],
        "rudder_cmd_norm": f["fcs/rudder-cmd-norm"],
        "flap_pos_deg": f["fcs/flap-pos-deg"],
        "gear_pos_norm": f["gear/gear-pos-norm"],
        "nz": f["accelerations/Nz"],
    }


def body_state(fdm):
    """Full kinematic state, enough to restart another simulator exactly."""
    f = fdm
    return {
        "u_m_s": f["velocities/u-fps"] * FT, "v_m_s": f["velocities/v-fps"] * FT,
        "w_m_s": f["velocities/w-fps"] * FT,
        "p_rad_s": f["velocities/p-rad_sec"], "q_rad_s": f["velocities/q-rad_sec"],
        "r_rad_s": f["velocities/r-rad_sec"],
        "phi_rad": f["attitude/phi-rad"], "theta_rad": f["attitude/theta-rad"],
        "psi_rad": f["attitude/psi-rad"],
        "altitude_geometric_m": f["position/h-sl-ft"] * FT,
        "altitude_pressure_m": f["atmosphere/pressure-altitude"] * FT,
        "latitude_geodetic_deg": f["position/lat-geod-deg"],
        "longitude_deg": f["position/long-gc-deg"],
        "v_north_m_s": f["velocities/v-north-fps"] * FT,
        "v_east_m_s": f["velocities/v-east-fps"] * FT,
        "v_down_m_s": f["velocities/v-down-fps"] * FT,
    }


def residuals(fdm):
    f = fdm
    return {
        "udot_m_s2": f["accelerations/udot-ft_sec2"] * FT,
        "vdot_m_s2": f["accelerations/vdot-ft_sec2"] * FT,
        "wdot_m_s2": f["accelerations/wdot-ft_sec2"] * FT,
        "pdot_rad_s2": f["accelerations/pdot-rad_sec2"],
        "qdot_rad_s2": f["accelerations/qdot-rad_sec2"],
        "rdot_rad_s2": f["accelerations/rdot-rad_sec2"],
        "hdot_m_s": f["velocities/h-dot-fps"] * FT,
        "p_rad_s": f["velocities/p-rad_sec"], "q_rad_s": f["velocities/q-rad_sec"],
        "r_rad_s": f["velocities/r-rad_sec"],
    }


def rounded(obj):
    if isinstance(obj, dict):
        return {k: rounded(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [rounded(v) for v in obj]
    return r6(obj)


def write_json(path, doc):
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w") as f:
        json.dump(rounded(doc), f, indent=1, sort_keys=False)
        f.write("\n")


def hold_controls(fdm):
    """Copy the current control commands so they can be held fixed."""
    keys = ["fcs/elevator-cmd-norm", "fcs/aileron-cmd-norm", "fcs/rudder-cmd-norm",
            "fcs/throttle-cmd-norm[0]", "fcs/throttle-cmd-norm[1]"]
    return {k: fdm[k] for k in keys}


# --------------------------------------------------------------------------
# trim
# --------------------------------------------------------------------------

TRIM_CASES = {
    "A": dict(cas_kt=100.0, hp_ft=1500.0, flaps_deg=18.0, gear_down=True,
              weight_lbs=9859.0),
    "B": dict(cas_kt=140.0, hp_ft=5000.0, flaps_deg=0.0, gear_down=False,
              weight_lbs=FULL_WEIGHT_LBS),
    "C": dict(cas_kt=170.0, hp_ft=8000.0, flaps_deg=0.0, gear_down=False,
              weight_lbs=FULL_WEIGHT_LBS),
}


def settle_level(case):
    """Initialise and settle one level-flight case; returns (fdm, info)."""
    fdm = new_fdm()
    fuel_each = (case["weight_lbs"] - EMPTY_WEIGHT_LBS) / 2.0
    h = init_air(fdm, case["hp_ft"], case["cas_kt"], case["flaps_deg"],
                 case["gear_down"], fuel_each, alpha_deg=2.0, throttle=0.5)
    ap = Autopilot(fdm, mode_pitch="alt", mode_thr="speed", cas_ref=case["cas_kt"],
                   h_ref=h, theta0=fdm["attitude/theta-rad"], thr0=0.5)
    t, ok = settle(fdm, ap)
    return fdm, ap, {"settle_time_s": t, "converged": ok, "altitude_ref_geometric_ft": h}


def trim_report(fdm, name, case, info):
    # Residual rates are those at the end of the closed-loop settle. Then the
    # controls are frozen at their settled values and the drift over 1 s of
    # open-loop flight is reported as a check.
    res = residuals(fdm)
    rec = {
        "name": name,
        "target": {"cas_kt": case["cas_kt"], "cas_m_s": case["cas_kt"] * KT,
                   "pressure_altitude_ft": case["hp_ft"],
                   "pressure_altitude_m": case["hp_ft"] * FT,
                   "flaps_deg": case["flaps_deg"], "gear_down": case["gear_down"],
                   "weight_lbs": case["weight_lbs"]},
        "settle": info,
        "state": flight_state(fdm),
        "body_state": body_state(fdm),
        "engines": [engine_state(fdm, i) for i in range(2)],
        "mass": mass_props(fdm),
        "residuals": res,
    }
    ctrl = hold_controls(fdm)
    h0, v0 = fdm["position/h-sl-ft"], fdm["velocities/vc-kts"]
    for _ in range(120):
        for k, v in ctrl.items():
            fdm[k] = v
        fdm.run()
    rec["open_loop_check_1s"] = {
        "delta_alt_m": (fdm["position/h-sl-ft"] - h0) * FT,
        "delta_cas_m_s": (fdm["velocities/vc-kts"] - v0) * KT,
        "delta_theta_rad": fdm["attitude/theta-rad"] - rec["state"]["theta_rad"],
    }
    return rec


def cmd_trim(args):
    t0 = time.time()
    out = {"description": "Settled wings-level, zero-sideslip level flight, ISA, no wind "
                          "(closed-loop settle; JSBSim trim does not converge for L410).",
           "dt_s": DT, "prop_advance_norm": PROP_ADVANCE,
           "convergence_criteria": CONVERGENCE, "cases": {}}
    for name, case in TRIM_CASES.items():
        fdm, ap, info = settle_level(case)
        out["cases"][name] = trim_report(fdm, name, case, info)
    out["wall_time_s"] = round(time.time() - t0, 2)
    write_json(args.out, out)


# --------------------------------------------------------------------------
# doublet
# --------------------------------------------------------------------------

def cmd_doublet(args):
    t0 = time.time()
    case = TRIM_CASES["B"]
    fdm, ap, info = settle_level(case)
    trim_report(fdm, "B", case, info)   # runs the same 1 s open-loop check
    # Re-settle briefly after the open-loop check so the start is steady.
    t_extra, ok = settle(fdm, ap)
    ctrl = hold_controls(fdm)
    de_trim = fdm["fcs/elevator-pos-rad"]

    # Verify the elevator aerosurface_scale mapping numerically, on a separate
    # FDM instance so the settled state above is not disturbed.
    chk = new_fdm()
    init_air(chk, 5000.0, 140.0, 0.0, False, TANK_CAPACITY_LBS)
    mapping = []
    for n in (-1.0, -0.5, -0.1, 0.0, 0.1, 0.5, 1.0):
        chk["fcs/elevator-cmd-norm"] = n
        chk.run()
        mapping.append({"cmd_norm": n, "pos_rad": chk["fcs/elevator-pos-rad"]})

    init = {"body_state": body_state(fdm), "flight_state": flight_state(fdm),
            "engines": [engine_state(fdm, i) for i in range(2)],
            "mass": mass_props(fdm), "residuals": residuals(fdm),
            "controls_held": ctrl}

    def de_offset(t):
        if 1.0 <= t < 2.0:
            return 1.0 * DEG
        if 2.0 <= t < 3.0:
            return -1.0 * DEG
        return 0.0

    cols = {k: [] for k in ("t_s", "tas_m_s", "alpha_rad", "beta_rad", "theta_rad",
                            "phi_rad", "q_rad_s", "p_rad_s", "r_rad_s", "h_m", "nz",
                            "u_m_s", "w_m_s", "elevator_pos_rad")}

    def record(t):
        f = fdm
        cols["t_s"].append(t)
        cols["tas_m_s"].append(f["velocities/vtrue-fps"] * FT)
        cols["alpha_rad"].append(f["aero/alpha-rad"])
        cols["beta_rad"].append(f["aero/beta-rad"])
        cols["theta_rad"].append(f["attitude/theta-rad"])
        cols["phi_rad"].append(f["attitude/phi-rad"])
        cols["q_rad_s"].append(f["velocities/q-rad_sec"])
        cols["p_rad_s"].append(f["velocities/p-rad_sec"])
        cols["r_rad_s"].append(f["velocities/r-rad_sec"])
        cols["h_m"].append(f["position/h-sl-ft"] * FT)
        cols["nz"].append(f["accelerations/Nz"])
        cols["u_m_s"].append(f["velocities/u-fps"] * FT)
        cols["w_m_s"].append(f["velocities/w-fps"] * FT)
        cols["elevator_pos_rad"].append(f["fcs/elevator-pos-rad"])

    n_steps = int(round(20.0 / DT))
    record(0.0)
    for k in range(1, n_steps + 1):
        t_cmd = (k - 1) * DT          # command applied over the step [t, t+dt)
        for key, v in ctrl.items():
            fdm[key] = v
        fdm["fcs/elevator-cmd-norm"] = elev_norm_from_pos(de_trim + de_offset(t_cmd))
        fdm.run()
        record(k * DT)

    out = {
        "description": "Elevator-position doublet from settled condition B. All "
                       "controls held at trim except elevator position = trim + "
                       "1 deg for t in [1,2) s, trim - 1 deg for t in [2,3) s. "
                       "Sample k is the state after k steps of dt; the elevator "
                       "value at sample k is the one used during step k.",
        "dt_s": DT, "prop_advance_norm": PROP_ADVANCE,
        "elevator_trim_rad": de_trim,
        "elevator_mapping": mapping,
        "trim": {"settle": info, "resettle_time_s": t_extra, "resettle_converged": ok},
        "initial": init,
        "columns": {k: rlist(v) for k, v in cols.items()},
        "wall_time_s": round(time.time() - t0, 2),
    }
    write_json(args.out, out)


# --------------------------------------------------------------------------
# thrust-table
# --------------------------------------------------------------------------

def frozen_engine_fdm(hp_m, tas_m_s):
    """Aircraft state frozen (all four integrators set to 'none').

    The engine/propeller models still integrate (N1 lag, prop RPM), so thrust
    settles at the given TAS / altitude with alpha = beta = 0.
    """
    fdm = new_fdm()
    fdm["ic/terrain-elevation-ft"] = -20000.0       # keep the gear well clear
    fdm["ic/lat-geod-deg"] = REF_LAT_DEG
    fdm["ic/long-gc-deg"] = REF_LON_DEG
    fdm["ic/psi-true-deg"] = 0.0
    fdm["ic/theta-deg"] = 0.0
    fdm["ic/phi-deg"] = 0.0
    for i in range(2):
        fdm[f"fcs/advance-cmd-norm[{i}]"] = PROP_ADVANCE
        fdm[f"fcs/throttle-cmd-norm[{i}]"] = 0.0
    fdm["/controls/gear/gear-down-cond"] = 0.0
    hp_ft = hp_m / FT
    h = geometric_from_pressure_alt_ft(hp_ft)
    for _ in range(3):
        fdm["ic/h-sl-ft"] = h
        fdm["ic/u-fps"] = tas_m_s / FT
        fdm["ic/v-fps"] = 0.0
        fdm["ic/w-fps"] = 0.0
        fdm.run_ic()
        h += hp_ft - fdm["atmosphere/pressure-altitude"]
    for k in ("rate/rotational", "rate/translational",
              "position/rotational", "position/translational"):
        fdm[f"simulation/integrator/{k}"] = 0      # eNone
    fdm["propulsion/set-running"] = -1
    fdm["propulsion/fuel_freeze"] = 1
    return fdm


def run_until_steady(fdm, i, t_min=4.0, t_max=60.0, tol_lbs=0.01):
    """Run until engine i thrust changes < tol over 1 s (after t_min)."""
    last = None
    t = 0.0
    while t < t_max:
        for _ in range(120):
            fdm.run()
        t += 1.0
        thr = fdm[f"propulsion/engine[{i}]/thrust-lbs"]
        if t >= t_min and last is not None and abs(thr - last) < tol_lbs:
            return t, True
        last = thr
    return t, False


def table_point(fdm, i):
    e = engine_state(fdm, i)
    return {k: e[k] for k in ("thrust_n", "thrust_lbs", "prop_torque_ftlb",
                              "torque_pct_of_1751", "n1_pct", "prop_rpm",
                              "shaft_power_hp", "blade_angle_deg", "ielu_intervening")}


def averaged_point(fdm, i, duration_s):
    """Mean of table_point() over duration_s (sampled every 0.1 s)."""
    acc, thr = [], []
    for _ in range(int(round(duration_s * 10))):
        for _ in range(12):
            fdm.run()
        p = table_point(fdm, i)
        acc.append(p)
        thr.append(p["thrust_n"])
    mean = {k: (sum(float(a[k]) for a in acc) / len(acc)) if k != "ielu_intervening"
            else any(a[k] for a in acc) for k in acc[0]}
    return mean, min(thr), max(thr)


def step_times(ts, ys, y0, y1):
    """Time for y to cover 63 % and 90 % of the change y0 -> y1."""
    out = {}
    for frac in (0.63, 0.90):
        target = y0 + frac * (y1 - y0)
        tt = None
        for k in range(1, len(ys)):
            a, b = ys[k - 1] - target, ys[k] - target
            if a == 0 or a * b < 0 or (b == 0):
                # linear interpolation between samples
                tt = ts[k - 1] + (ts[k] - ts[k - 1]) * (a / (a - b) if a != b else 1.0)
                break
        out[f"t{int(frac * 100)}_s"] = tt
    return out


def cmd_thrust_table(args):
    t0 = time.time()
    # Fine grid: at full power the IELU torque limiter makes thrust peak sharply
    # between 60 and 80 m/s, which a 20 m/s grid misses (6 % at 72 m/s).
    throttles = [round(0.05 * k, 2) for k in range(21)]
    tas_list = [5.0 * k for k in range(25)]
    alts = [0.0, 750.0, 1500.0, 2250.0, 3000.0, 4500.0]
    E = 0  # engine under test (both engines run identically; engine 1 mirrored)
    grid = {k: [] for k in ("thrust_n", "prop_torque_ftlb", "torque_pct_of_1751",
                            "n1_pct", "prop_rpm", "shaft_power_hp", "blade_angle_deg",
                            "ielu_intervening")}
    notes_conv = []
    for hp in alts:
        rows = {k: [] for k in grid}
        for tas in tas_list:
            fdm = frozen_engine_fdm(hp, tas)
            cells = {k: [] for k in grid}
            for thr in throttles:
                fdm[f"fcs/throttle-cmd-norm[{E}]"] = thr
                t, ok = run_until_steady(fdm, E)
                if ok:
                    p = table_point(fdm, E)
                else:
                    # IELU torque limiter limit cycle (period ~45 s, ~0.5 %):
                    # report the mean over 60 s and the thrust min/max.
                    p, lo, hi = averaged_point(fdm, E, 60.0)
                    notes_conv.append({"alt_m": hp, "tas_m_s": tas, "throttle": thr,
                                       "thrust_min_n": lo, "thrust_max_n": hi,
                                       "thrust_mean_n": p["thrust_n"]})
                for k in grid:
                    cells[k].append(p[k])
            for k in grid:
                rows[k].append(cells[k])
        for k in grid:
            grid[k].append(rows[k])

    # Spool response at sea level, 50 m/s.
    fdm = frozen_engine_fdm(0.0, 50.0)
    fdm[f"fcs/throttle-cmd-norm[{E}]"] = 0.2
    run_until_steady(fdm, E, t_min=10.0)
    spool = {}
    for name, (a, b) in (("up_0.2_to_1.0", (0.2, 1.0)), ("down_1.0_to_0.2", (1.0, 0.2))):
        fdm[f"fcs/throttle-cmd-norm[{E}]"] = a
        run_until_steady(fdm, E, t_min=10.0)
        y0 = fdm[f"propulsion/engine[{E}]/thrust-lbs"]
        n0 = fdm[f"propulsion/engine[{E}]/n1"]
        fdm[f"fcs/throttle-cmd-norm[{E}]"] = b
        ts, ys, ns = [0.0], [y0], [n0]
        for k in range(1, int(20.0 / DT) + 1):
            fdm.run()
            ts.append(k * DT)
            ys.append(fdm[f"propulsion/engine[{E}]/thrust-lbs"])
            ns.append(fdm[f"propulsion/engine[{E}]/n1"])
        y1, n1 = ys[-1], ns[-1]
        spool[name] = {
            "thrust_start_n": y0 * LBF, "thrust_end_n": y1 * LBF,
            "thrust": step_times(ts, ys, y0, y1),
            "n1_start_pct": n0, "n1_end_pct": n1,
            "n1": step_times(ts, ns, n0, n1),
            "history_every_0.1s": {
                "t_s": rlist(ts[::12]), "thrust_n": rlist([y * LBF for y in ys[::12]]),
                "n1_pct": rlist(ns[::12])},
        }

    # Windmilling (fuel cut off, prop governed at 2080 rpm -> fine pitch) and
    # feathered, at each TAS (every 10 m/s) and altitude: windmill[alt][tas].
    wind_tas = [10.0 * k for k in range(13)]
    wind = {"tas_m_s": wind_tas, "pressure_altitude_m": alts, "windmill": [], "feathered": []}
    for hp in alts:
        wrow, frow = [], []
        for tas in wind_tas:
            fdm = frozen_engine_fdm(hp, tas)
            run_until_steady(fdm, E)
            fdm["propulsion/active_engine"] = E
            fdm["propulsion/cutoff_cmd"] = 1
            fdm["propulsion/active_engine"] = -1
            run_until_steady(fdm, E, t_min=20.0, t_max=120.0, tol_lbs=0.01)
            wrow.append(table_point(fdm, E))
            fdm[f"fcs/feather-cmd-norm[{E}]"] = 1.0
            run_until_steady(fdm, E, t_min=20.0, t_max=120.0, tol_lbs=0.01)
            frow.append(table_point(fdm, E))
        wind["windmill"].append(wrow)
        wind["feathered"].append(frow)

    # Reverse: FGTurboProp's 'propulsion/engine[i]/reverser' (the FCS's
    # /controls/engines/engine[i]/reverser only drives a warning light).
    rev_tas = [10.0 * k for k in range(11)]
    rev = {"tas_m_s": rev_tas, "throttle": [0.0, 0.3, 0.64, 0.8, 1.0], "points": []}
    for tas in rev_tas:
        fdm = frozen_engine_fdm(0.0, tas)
        fdm[f"propulsion/engine[{E}]/reverser"] = 1
        row = []
        for thr in rev["throttle"]:
            fdm[f"fcs/throttle-cmd-norm[{E}]"] = thr
            run_until_steady(fdm, E, t_min=10.0, t_max=90.0)
            row.append(table_point(fdm, E))
        rev["points"].append(row)
    # FCS-level reverser property has no effect on thrust (checked here).
    fdm = frozen_engine_fdm(0.0, 0.0)
    fdm["/controls/engines/engine[0]/reverser"] = 1
    fdm[f"fcs/throttle-cmd-norm[{E}]"] = 1.0
    run_until_steady(fdm, E)
    rev["fcs_reverser_property_thrust_n_at_throttle_1_static"] = \
        fdm[f"propulsion/engine[{E}]/thrust-lbs"] * LBF

    out = {
        "description": "Steady single-engine (engine 0) thrust with the aircraft "
                       "state frozen (all JSBSim integrators = none, alpha = beta = 0), "
                       "ISA, prop lever full forward (2080 rpm governed). Grid "
                       "arrays are indexed [altitude][tas][throttle]. Thrust acts "
                       "along body x at the propeller (x=163 in, y=-105 in, z=35 in "
                       "for engine 0; y=+105 for engine 1).",
        "dt_s": DT, "prop_advance_norm": PROP_ADVANCE, "engine_index": E,
        "pressure_altitude_m": alts, "tas_m_s": tas_list, "throttle": throttles,
        "steady_criterion": "thrust change < 0.01 lbf over 1 s (min 4 s, max 60 s); "
                            "points that never settle (IELU limit cycle) are 60 s means",
        "ielu_limit_cycle_points": notes_conv,
        "grid": grid,
        "spool_sl_50m_s": spool,
        "cutoff": wind,
        "reverse_sl": rev,
        "wall_time_s": round(time.time() - t0, 2),
    }
    write_json(args.out, out)


# --------------------------------------------------------------------------
# performance
# --------------------------------------------------------------------------

def stall_run(flaps_deg, gear_down):
    """Idle power, elevator tracks CAS ramp of -1 kt/s until stall."""
    fdm = new_fdm()
    v0 = 130.0 if flaps_deg == 0 else 110.0
    h = init_air(fdm, 5000.0, v0, flaps_deg, gear_down, TANK_CAPACITY_LBS,
                 alpha_deg=4.0, throttle=0.3)
    # Settle in level flight at v0 first (speed on throttle, altitude on elevator).
    ap = Autopilot(fdm, mode_pitch="alt", mode_thr="speed", cas_ref=v0, h_ref=h,
                   theta0=fdm["attitude/theta-rad"], thr0=0.3)
    settle(fdm, ap)
    # Deceleration: throttle idle, elevator flies CAS = v0 - 1 kt/s * t.
    ap2 = Autopilot(fdm, mode_pitch="speed", mode_thr="fixed", cas_ref=v0,
                    throttle=0.0, theta0=fdm["attitude/theta-rad"],
                    de0=fdm["fcs/elevator-pos-rad"])
    ap2.roll.i = ap.roll.i
    ap2.yaw.i = ap.yaw.i
    t = 0.0
    best = None
    h_start = fdm["position/h-sl-ft"]
    reason = "time limit"
    trace = []
    while t < 120.0:
        ap2.cas_ref = v0 - 1.0 * t
        ap2.step()
        fdm.run()
        t += DT
        cas, alpha = fdm["velocities/vc-kts"], fdm["aero/alpha-rad"]
        if best is None or cas < best["cas_kt"]:
            best = {"t_s": t, "cas_kt": cas, "cas_m_s": cas * KT, "alpha_rad": alpha,
                    "alpha_deg": alpha * 180 / math.pi,
                    "elevator_pos_rad": fdm["fcs/elevator-pos-rad"],
                    "nz": fdm["accelerations/Nz"],
                    "cl_total": math.sqrt(fdm["aero/cl-squared"]),
                    "gamma_rad": fdm["flight-path/gamma-rad"],
                    "hdot_m_s": fdm["velocities/h-dot-fps"] * FT,
                    "altitude_change_m": (fdm["position/h-sl-ft"] - h_start) * FT,
                    "pressure_altitude_m": fdm["atmosphere/pressure-altitude"] * FT}
        if int(round(t / DT)) % 60 == 0:
            trace.append([t, cas, alpha, fdm["fcs/elevator-pos-rad"],
                          fdm["velocities/h-dot-fps"] * FT])
        if alpha >= 0.22:
            reason = "alpha reached CL peak 0.22 rad"
            break
        if t > 5.0 and cas > best["cas_kt"] + 2.0:
            reason = "CAS no longer decreasing (min passed)"
            break
    return {"flaps_deg": flaps_deg, "gear_down": gear_down, "start_cas_kt": v0,
            "stop_reason": reason, "at_stall": best,
            "weight_lbs": fdm["inertia/weight-lbs"],
            "trace_every_0.5s[t_s,cas_kt,alpha_rad,elevator_rad,hdot_m_s]":
                [rlist(x) for x in trace]}


def takeoff_run(vr_kt=85.0, theta_rot_deg=8.0, throttle=1.0):
    fdm = new_fdm()
    fdm["ic/terrain-elevation-ft"] = 0.0
    fdm["ic/lat-geod-deg"] = REF_LAT_DEG
    fdm["ic/long-gc-deg"] = REF_LON_DEG
    fdm["ic/h-agl-ft"] = 7.1
    fdm["ic/u-fps"] = 0.0
    fdm["ic/v-fps"] = 0.0
    fdm["ic/w-fps"] = 0.0
    fdm["ic/theta-deg"] = 0.0
    fdm["ic/phi-deg"] = 0.0
    fdm["ic/psi-true-deg"] = 0.0
    for i in range(2):
        fdm[f"propulsion/tank[{i}]/contents-lbs"] = TANK_CAPACITY_LBS
        fdm[f"fcs/advance-cmd-norm[{i}]"] = PROP_ADVANCE
        fdm[f"fcs/throttle-cmd-norm[{i}]"] = 0.0
    fdm["/controls/flight/flaps-cond"] = 18.0 / FLAP_MAX_DEG
    fdm["/controls/gear/gear-down-cond"] = 1.0
    fdm.run_ic()
    fdm["propulsion/set-running"] = -1
    fdm["propulsion/fuel_freeze"] = 1
    brakes = ("fcs/left-brake-cmd-norm", "fcs/right-brake-cmd-norm",
              "fcs/center-brake-cmd-norm")
    for b in brakes:
        fdm[b] = 1.0
    # 10 s on brakes at idle (flaps travel, gear settles), then full power on
    # brakes for 10 s (N1/RPM stabilise), then brake release.
    for k in range(int(20.0 / DT)):
        if k == int(10.0 / DT):
            for i in range(2):
                fdm[f"fcs/throttle-cmd-norm[{i}]"] = throttle
        fdm.run()
    static = {"thrust_n": [fdm[f"propulsion/engine[{i}]/thrust-lbs"] * LBF for i in range(2)],
              "creep_speed_m_s": fdm["velocities/vg-fps"] * FT,
              "flap_pos_deg": fdm["fcs/flap-pos-deg"]}
    for b in brakes:
        fdm[b] = 0.0
    lat0, lon0 = fdm["position/lat-geod-rad"], fdm["position/long-gc-rad"]
    x0 = fdm["position/distance-from-start-mag-mt"]
    h_cg0 = fdm["position/h-agl-ft"]
    pitch = PI(1.5, 1.0, ELEV_MIN_RAD, ELEV_MAX_RAD, 0.0)
    rotating = False
    t = 0.0
    events = {}
    while t < 90.0:
        cas = fdm["velocities/vc-kts"]
        if not rotating and cas >= vr_kt:
            rotating = True
            events["rotation"] = {"t_s": t, "cas_kt": cas, "cas_m_s": cas * KT,
                                  "distance_m": fdm["position/distance-from-start-mag-mt"] - x0}
        if rotating:
            de = pitch(fdm["attitude/theta-rad"] - theta_rot_deg * DEG,
                       extra=0.6 * fdm["velocities/q-rad_sec"])
        else:
            de = 0.0
        fdm["fcs/elevator-cmd-norm"] = elev_norm_from_pos(de)
        fdm["fcs/aileron-cmd-norm"] = clamp(-2.0 * fdm["attitude/phi-rad"], -1, 1)
        fdm.run()
        t += DT
        wow = [fdm[f"gear/unit[{i}]/WOW"] for i in range(3)]
        dist = fdm["position/distance-from-start-mag-mt"] - x0
        if "nosewheel_liftoff" not in events and not wow[0]:
            events["nosewheel_liftoff"] = {"t_s": t, "distance_m": dist,
                                           "cas_kt": fdm["velocities/vc-kts"]}
        if "liftoff" not in events and not any(wow):
            events["liftoff"] = {"t_s": t, "distance_m": dist,
                                 "cas_kt": fdm["velocities/vc-kts"],
                                 "cas_m_s": fdm["velocities/vc-kts"] * KT,
                                 "tas_m_s": fdm["velocities/vtrue-fps"] * FT,
                                 "theta_deg": fdm["attitude/theta-deg"],
                                 "alpha_deg": fdm["aero/alpha-deg"],
                                 "lateral_deviation_m": fdm["position/distance-from-start-lon-mt"]}
        if "liftoff" in events:
            dh = fdm["position/h-agl-ft"] - h_cg0
            for name, hh in (("height_35ft", 35.0), ("height_50ft", 50.0)):
                if name not in events and dh >= hh:
                    events[name] = {"t_s": t, "distance_m": dist,
                                    "cas_kt": fdm["velocities/vc-kts"]}
            if "height_50ft" in events:
                break
    return {"vr_kt": vr_kt, "rotation_pitch_target_deg": theta_rot_deg,
            "throttle": throttle,
            "weight_lbs": fdm["inertia/weight-lbs"], "flaps_deg": 18.0,
            "static_full_power_on_brakes": static, "events": events,
            "method": "ISA sea level, runway elevation 0, no wind. 10 s on brakes "
                      "at idle, 10 s at takeoff throttle on brakes, brake release at "
                      "t=0. Elevator neutral until VR, then pitch-attitude hold at "
                      f"{theta_rot_deg} deg. Ailerons keep wings level; rudder and "
                      "nose-wheel steering neutral. Distances are ground distance "
                      "of the CG from the brake-release point; height is CG height "
                      "gain above its on-ground value. Lift-off = all three "
                      "gear/unit[i]/WOW false."}


def climb_point(hp_ft, cas_kt, oei=None, max_bank_deg=15.0, settle_s=None,
                avg_s=10.0):
    """Steady climb at a CAS with the altitude pinned (see README).

    oei: None (both engines), "windmill" or "feathered" (engine 0 cut off).
    max_bank_deg: bank limit of the OEI heading hold.
    settle_s: closed-loop time after the engine cut (default 60 s AEO,
    100 s OEI: the heading hold needs ~80 s after the cut).
    """
    if settle_s is None:
        settle_s = 100.0 if oei else 60.0
    fdm = new_fdm()
    init_air(fdm, hp_ft, cas_kt, 0.0, False, TANK_CAPACITY_LBS,
             gamma_deg=2.0 if oei else 10.0, alpha_deg=4.0, throttle=1.0,
             terrain_ft=-5000.0)
    h_pin = fdm["position/h-sl-ft"]
    ap = Autopilot(fdm, mode_pitch="speed", mode_thr="fixed", cas_ref=cas_kt,
                   throttle=1.0, heading_hold=bool(oei), max_bank_deg=max_bank_deg,
                   theta0=fdm["attitude/theta-rad"])
    # 5 s with both engines running so the prop is spinning when cut.
    for _ in range(int(5.0 / DT)):
        ap.step()
        fdm.run()
        fdm["position/h-sl-ft"] = h_pin
    if oei:
        fdm["propulsion/active_engine"] = 0
        fdm["propulsion/cutoff_cmd"] = 1
        fdm["propulsion/active_engine"] = -1
        if oei == "feathered":
            fdm["fcs/feather-cmd-norm[0]"] = 1.0
    hist = []
    n = int(round(settle_s / DT))
    for k in range(n):
        ap.step()
        fdm.run()
        fdm["position/h-sl-ft"] = h_pin       # pin the altitude (atmosphere)
        if k >= n - int(avg_s / DT):
            hist.append((fdm["velocities/h-dot-fps"], fdm["velocities/vc-kts"],
                         fdm["velocities/r-rad_sec"]))
    roc = [x[0] for x in hist]
    cas = [x[1] for x in hist]
    rec = {
        "cas_kt": cas_kt,
        "roc_m_s": sum(roc) / len(roc) * FT,
        "roc_fpm": sum(roc) / len(roc) * 60.0,
        "roc_span_m_s": (max(roc) - min(roc)) * FT,
        "cas_span_kt": max(cas) - min(cas),
        "cas_mean_kt": sum(cas) / len(cas),
        "alpha_deg": fdm["aero/alpha-deg"], "theta_deg": fdm["attitude/theta-deg"],
        "beta_deg": fdm["aero/beta-deg"], "phi_deg": fdm["attitude/phi-deg"],
        "elevator_pos_rad": fdm["fcs/elevator-pos-rad"],
        "left_aileron_pos_rad": fdm["fcs/left-aileron-pos-rad"],
        "rudder_pos_rad": fdm["fcs/rudder-pos-rad"],
        "rudder_saturated": abs(fdm["fcs/rudder-pos-rad"]) > RUD_MAX_RAD - 1e-4,
        "yaw_rate_mean_deg_s": sum(x[2] for x in hist) / len(hist) * 180 / math.pi,
        "heading_held": abs(sum(x[2] for x in hist) / len(hist)) < 0.05 * DEG,
        "thrust_n": [fdm[f"propulsion/engine[{i}]/thrust-lbs"] * LBF for i in range(2)],
        "torque_pct_of_1751": [abs(fdm[f"propulsion/engine[{i}]/propeller-torque-ftlb"])
                               / IELU_MAX_TORQUE_FTLB * 100 for i in range(2)],
        "n1_pct": [fdm[f"propulsion/engine[{i}]/n1"] for i in range(2)],
        "pressure_altitude_m": fdm["atmosphere/pressure-altitude"] * FT,
    }
    return rec


def _climb_point_job(job):
    return climb_point(*job)


# (key, pressure altitude ft, oei mode, max bank deg, CAS list)
CLIMB_SWEEPS = [
    # 90..140 kt as specified, extended to 170 kt because the AEO optimum
    # lies at the top of the specified range.
    ("aeo_sl", 0.0, None, 0.0, range(90, 171, 5)),
    ("aeo_5000ft", 5000.0, None, 0.0, range(90, 171, 5)),
    ("oei_windmill_sl", 0.0, "windmill", 15.0, range(90, 141, 5)),
    ("oei_windmill_5000ft", 5000.0, "windmill", 15.0, range(90, 141, 5)),
    ("oei_feathered_sl", 0.0, "feathered", 15.0, range(90, 141, 5)),
    ("oei_feathered_5000ft", 5000.0, "feathered", 15.0, range(90, 141, 5)),
    ("oei_feathered_bank5_sl", 0.0, "feathered", 5.0, range(90, 141, 5)),
]


def climb_sweeps():
    """Run all climb points, two at a time (the machine has 2 cores).

    Results do not depend on the process that computed them (each point
    is an independent, deterministic JSBSim run).
    """
    patched_root()  # created once in the parent, inherited by the workers
    jobs = [(hp, float(v), oei, bank) for _, hp, oei, bank, speeds in CLIMB_SWEEPS
            for v in speeds]
    try:
        import multiprocessing as mp
        with mp.get_context("fork").Pool(2) as pool:
            results = pool.map(_climb_point_job, jobs)
    except (ImportError, ValueError, OSError):
        results = [climb_point(*j) for j in jobs]
    by_job = dict(zip(jobs, results))
    out = {}
    for key, hp, oei, bank, speeds in CLIMB_SWEEPS:
        pts = [by_job[(hp, float(v), oei, bank)] for v in speeds]
        best = max(pts, key=lambda p: p["roc_m_s"])
        spec = max((p for p in pts if p["cas_kt"] <= 140.0), key=lambda p: p["roc_m_s"])
        out[key] = {
            "pressure_altitude_ft": hp, "pressure_altitude_m": hp * FT,
            "oei": oei, "max_bank_deg": bank, "points": pts,
            "max": {"cas_kt": best["cas_kt"], "roc_m_s": best["roc_m_s"],
                    "roc_fpm": best["roc_fpm"]},
            "max_90_to_140kt": {"cas_kt": spec["cas_kt"], "roc_m_s": spec["roc_m_s"],
                                "roc_fpm": spec["roc_fpm"]},
        }
    return out


def cmd_performance(args):
    t0 = time.time()
    out = {"dt_s": DT, "prop_advance_norm": PROP_ADVANCE}
    out["stall"] = {
        "method": "10429 lb, 5000 ft ISA. Settle level, then throttle idle (0) and "
                  "elevator flies CAS = V0 - 1 kt/s * t (pitch attitude follows). "
                  "Stops when alpha >= 0.22 rad (CLalpha table peak) or CAS rises "
                  "2 kt above its minimum. Reports the state at minimum CAS.",
        "cases": [stall_run(0.0, False), stall_run(18.0, True), stall_run(42.0, True)],
    }
    out["takeoff"] = takeoff_run()
    # Static thrust peaks near throttle 0.8 (prop blade stall at high power
    # and low J, see thrust-table), so also show a throttle-0.8 takeoff.
    out["takeoff_throttle_0.8"] = takeoff_run(throttle=0.8)
    out["climb"] = {
        "method": "Flaps 0, gear up, 10429 lb, both throttles 1.0 (IELU torque "
                  "limiter active), prop 2080 rpm. CAS held by elevator (speed on "
                  "elevator), wings level / zero sideslip (AEO). The geometric "
                  "altitude is reset to the start value after every step "
                  "('pinned') so the atmosphere stays at the target pressure "
                  "altitude while the aircraft flies a steady climb; ROC = mean "
                  "h-dot over the last 10 s of the run (5 s AEO lead-in, then 60 s "
                  "AEO / 100 s OEI). OEI: engine 0 fuel "
                  "cut off (propulsion/cutoff_cmd with active_engine = 0); "
                  "'windmill' = prop left governed (fine pitch, windmilling), "
                  "'feathered' = fcs/feather-cmd-norm[0] = 1. OEI lateral: "
                  "rudder drives beta to 0 (saturates), ailerons bank to hold "
                  "heading, |phi| <= 15 deg (enough for straight flight), and "
                  "variants limited to |phi| <= 5 deg (cannot hold heading: "
                  "steady turn towards the dead engine).",
        **climb_sweeps(),
    }
    out["wall_time_s"] = round(time.time() - t0, 2)
    write_json(args.out, out)


# --------------------------------------------------------------------------

def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    for name, fn in (("trim", cmd_trim), ("doublet", cmd_doublet),
                     ("thrust-table", cmd_thrust_table),
                     ("performance", cmd_performance)):
        p = sub.add_parser(name)
        p.add_argument("--out", required=True, help="output JSON path")
        p.set_defaults(fn=fn)
    args = ap.parse_args(argv)
    args.fn(args)


if __name__ == "__main__":
    main()
