#!/usr/bin/env python3
"""Writes cases/aircraft/commuter.toml from public sources, with every number's
source in a comment.

Sources:
  * JSBSim 1.3.3's LET L-410 model (pip package `jsbsim==1.3.3`,
    aircraft/L410/L410.xml): mass, inertia, geometry, aerodynamic build-up,
    gear, engine positions, control ranges and actuator travel times.
  * tests/reference/l410_thrust_table.json, made by
    tests/reference/jsbsim_l410.py thrust-table: the steady thrust of JSBSim's
    Walter M601 turboprop + vrtule2 propeller (diameter read as 99 in, see
    tests/reference/README.md) on a throttle x TAS x pressure-altitude grid,
    its spool response, windmilling drag and reverse thrust.
  * Engineering estimates (stated where used): control rate classes of seed 000
    Table 4, ground effect on induced drag (McCormick, Aerodynamics,
    Aeronautics and Flight Mechanics, 2nd ed., eq. 4.94), rain increments
    (Haines & Luers, J. Aircraft 20(2), 1983; Bezos et al., NASA TP-3184, 1992).

Run from the repository root: .venv/bin/python cases/aircraft/sources/make_commuter.py
"""

import json
import os
import sys
import xml.etree.ElementTree as ET

import jsbsim

IN = 0.0254
FT = 0.3048
LB = 0.45359237
LBF = LB * 9.80665
SLUGFT2 = LBF / FT * FT * FT  # slug*ft^2 -> kg*m^2 (1 slug = lbf s^2/ft)

ROOT = os.path.dirname(jsbsim.__file__)
XML = os.path.join(ROOT, "aircraft", "L410", "L410.xml")
HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", "..", ".."))
THRUST = os.path.join(REPO, "tests", "reference", "l410_thrust_table.json")
OUT = os.path.join(REPO, "cases", "aircraft", "commuter.toml")

# JSBSim property -> recon aerodynamic input. The dimensional factors
# (qbar, Sw, bw, cbarw) are implied by the coefficient form.
DIMENSIONAL = {"aero/qbar-psf", "metrics/Sw-sqft", "metrics/bw-ft", "metrics/cbarw-ft"}
INPUTS = {
    "aero/alpha-rad": "alpha",
    "aero/alpha-wing-rad": "alpha",  # the model gives no wing incidence: alpha-wing = alpha
    "aero/beta-rad": "beta",
    "velocities/mach": "mach",
    "fcs/flap-pos-norm": "flap_norm",
    "gear/gear-pos-norm": "gear",
    "fcs/speedbrake-pos-norm": "airbrake_norm",
    "fcs/spoiler-pos-norm": "spoiler_norm",
    "fcs/mag-elevator-pos-rad": "abs_elevator",
    "fcs/elevator-pos-rad": "elevator",
    "fcs/left-aileron-pos-rad": "aileron",
    "fcs/rudder-pos-rad": "rudder",
    "attitude/roll-rad": "phi",
    "aero/cl-squared": "cl_squared",
}
RATES = {
    ("aero/bi2vel", "velocities/p-aero-rad_sec"): "p_hat",
    ("aero/bi2vel", "velocities/r-aero-rad_sec"): "r_hat",
    ("aero/ci2vel", "velocities/q-aero-rad_sec"): "q_hat",
    ("aero/ci2vel", "aero/alphadot-rad_sec"): "alpha_dot_hat",
}
AXES = {"LIFT": "lift", "DRAG": "drag", "SIDE": "side", "ROLL": "roll", "PITCH": "pitch", "YAW": "yaw"}
NOT_MODELLED = {
    "Clabc": "auto-bank-control system (fcs/abc-position) not modelled: zero unless that system is engaged",
    "Cnabc": "auto-bank-control system (fcs/abc-position) not modelled: zero unless that system is engaged",
}


def num(x):
    return float(x.strip())


def fmt(x):
    return repr(round(float(x), 10))


def parse_table(el):
    args = [i.text.strip() for i in el.findall("independentVar")]
    rows = [r.split() for r in el.find("tableData").text.strip().splitlines()]
    if len(args) != 1:
        raise SystemExit(f"only 1-D tables expected in the L410 aero, found {args}")
    bps = [num(r[0]) for r in rows]
    vals = [num(r[1]) for r in rows]
    return args[0], bps, vals


def aero_terms(root):
    out = {v: [] for v in AXES.values()}
    for axis in root.find("aerodynamics").findall("axis"):
        label = AXES[axis.get("name")]
        for fn in axis.findall("function"):
            name = fn.get("name").split("/")[-1]
            desc = fn.find("description").text.strip()
            prod = fn.find("product")
            props = [p.text.strip() for p in prod.findall("property")]
            values = [num(v.text) for v in prod.findall("value")]
            tables = prod.findall("table")
            if name in NOT_MODELLED:
                out[label].append({"skip": f"{name} ({desc}): {NOT_MODELLED[name]}"})
                continue
            rest = [p for p in props if p not in DIMENSIONAL]
            factors = []
            i = 0
            while i < len(rest):
                pair = tuple(rest[i : i + 2])
                if pair in RATES:
                    factors.append(RATES[pair])
                    i += 2
                    continue
                if rest[i] not in INPUTS:
                    raise SystemExit(f"unmapped JSBSim property {rest[i]} in {name}")
                factors.append(INPUTS[rest[i]])
                i += 1
            term = {"name": name, "desc": desc, "factors": factors, "value": values[0] if values else 1.0}
            if tables:
                arg, bps, vals = parse_table(tables[0])
                term["table"] = (INPUTS.get(arg, arg), bps, vals)
            out[label].append(term)
    return out


def vec_in(loc):
    return [num(loc.find(a).text) * IN for a in ("x", "y", "z")]


def main():
    root = ET.parse(XML).getroot()
    thrust = json.load(open(THRUST))
    m = root.find("metrics")
    mb = root.find("mass_balance")
    lines = []
    w = lines.append
    w("# Notional 19-seat twin-turboprop commuter (Let L-410 class).")
    w("#")
    w("# Written by cases/aircraft/sources/make_commuter.py; edit that script, not this file,")
    w("# when the sources change. Positions: structural frame, x aft, y right, z up, metres")
    w("# (JSBSim's frame; inches converted at 0.0254 m/in).")
    w("#")
    w("# Sources (each number below names its own):")
    w("#   [J]  JSBSim 1.3.3 aircraft/L410/L410.xml (public, educational model; its header says it")
    w("#        is built from public data and guesses and validated only to 'fly right').")
    w("#   [JT] tests/reference/l410_thrust_table.json: steady thrust of JSBSim's M601 + vrtule2")
    w("#        propeller (diameter 99 in), sampled by tests/reference/jsbsim_l410.py thrust-table.")
    w("#   [E]  engineering estimate, stated where used.")
    w("#")
    w("# Departures from the real L-410 UVP-E20 (published: MTOW 6,600 kg, 2 x M601E 560 kW,")
    w("# ROC about 7.4 m/s): JSBSim's model is light (3,840 kg empty, 4,730 kg with full fuel)")
    w("# and its propeller tables give thrust power above shaft power (efficiency 1.4-1.7 at")
    w("# cruise, see tests/reference/README.md), so climb performance is about twice the real")
    w("# aircraft's. The model is kept as JSBSim has it so that it can be validated against")
    w("# JSBSim; README.md tabulates model, JSBSim and published figures side by side.")
    w("")
    w("[aircraft]")
    w('name = "Notional twin-turboprop commuter (L-410 class)"')
    w('description = "Let L-410 class, 19 seats, 2 turboprops; data from JSBSim 1.3.3 L410 (see header)"')
    w("")
    w("[mass]")
    empty_lb = num(mb.find("emptywt").text)
    w(f"empty_mass_kg = {fmt(empty_lb * LB)}  # [J] emptywt {empty_lb} lb")
    cg = vec_in(mb.find("location"))
    w(f"empty_cg_m = [{', '.join(fmt(c) for c in cg)}]  # [J] CG location 212, 0, 0 in")
    ii = {k: num(mb.find(k).text) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
    izz_jsbsim = ii["izz"]
    ii["izz"] = 0.99 * (ii["ixx"] + ii["iyy"])
    w("# [J] slug*ft2 converted at 1.35581795 kg*m2 per slug*ft2; JSBSim, like recon, adds the")
    w("# fuel tanks as point masses to this empty-aircraft inertia.")
    w(f"# izz: [J] gives {izz_jsbsim:.0f} slug*ft2, more than ixx + iyy = {ii['ixx'] + ii['iyy']:.0f}; no rigid body has")
    w("# such principal moments (recon rejects them), so izz = 0.99 (ixx + iyy) [E], the value of a body whose")
    w(f"# mass lies close to the x-y plane, as an airplane's does ({ii['izz']:.0f} slug*ft2, {100 * (1 - ii['izz'] / izz_jsbsim):.1f} % lower).")
    w(
        "inertia_kg_m2 = { "
        + ", ".join(f"{k} = {fmt(v * SLUGFT2)}" for k, v in ii.items())
        + " }"
    )
    for k, tank in enumerate(root.find("propulsion").findall("tank")):
        pos = vec_in(tank.find("location"))
        cap = num(tank.find("capacity").text)
        w("")
        w("[[mass.tanks]]")
        w(f'name = "{"right" if pos[1] > 0 else "left"} wing tank"  # [J] tank {k}')
        w(f"position_m = [{', '.join(fmt(c) for c in pos)}]  # [J]")
        w(f"capacity_kg = {fmt(cap * LB)}  # [J] {cap} lb")
    w("")
    w("[geometry]")
    area = num(m.find("wingarea").text)
    span = num(m.find("wingspan").text)
    chord = num(m.find("chord").text)
    w(f"wing_area_m2 = {fmt(area * FT * FT)}  # [J] {area} ft2 (published L-410 UVP-E: 34.86 m2)")
    w(f"span_m = {fmt(span * FT)}  # [J] {span} ft (published: 19.98 m with tip tanks)")
    w(f"chord_m = {fmt(chord * FT)}  # [J] {chord} ft")
    arp = [l for l in m.findall("location") if l.get("name") == "AERORP"][0]
    w(f"aero_reference_m = [{', '.join(fmt(c) for c in vec_in(arp))}]  # [J] AERORP 220, 0, 20 in")
    w("")
    w("# Controls: ranges from the FCS of [J]. Rates per second in the control's unit for the")
    w("# rate classes of seed 000 Table 4 (slow, medium, normal, fast). 'fast' is also the")
    w("# actuator's limit. [E] for primary surfaces (manual, unboosted controls: a pilot moves")
    w("# them at up to ~40 deg/s); secondary controls from [J]'s actuator travel times.")
    controls = [
        ("elevator", "deg", -0.35 / 0.017453292519943295, 0.175 / 0.017453292519943295, (5, 10, 20, 40),
         "[J] aerosurface_scale -0.35..0.175 rad; rates [E]"),
        ("aileron", "deg", -0.45 / 0.017453292519943295, 0.45 / 0.017453292519943295, (5, 10, 20, 40),
         "[J] +-0.45 rad; rates [E]"),
        ("rudder", "deg", -0.35 / 0.017453292519943295, 0.35 / 0.017453292519943295, (5, 10, 20, 40),
         "[J] +-0.35 rad; rates [E]"),
        ("flap", "deg", 0.0, 42.0, (2.1, 3.15, 4.2, 5.25),
         "[J] 0..42 deg; travel 0->21 deg in 5 s (4.2 deg/s, normal), 21->42 in 4 s (5.25, fast); slow/medium [E]"),
        ("gear", "1", 0.0, 1.0, (0.1, 0.15, 0.2, 0.25), "[J] 0 up, 1 down; 5 s travel (0.2/s, normal); others [E]"),
        ("spoiler", "deg", 0.0, 50.0, (10, 15, 25, 50),
         "range: seed 000 Table 4 P8 (ground spoilers 50 deg); [J] 2 s travel (25 deg/s, normal)"),
        ("airbrake", "deg", 0.0, 60.0, (15, 30, 60, 120),
         "range: seed 000 Table 4 P5 (airbrake 60 deg); [J] speedbrake 1 s travel (60 deg/s, normal)"),
        ("brake", "1", 0.0, 1.0, (0.5, 1.0, 3.33, 6.67), "[J] brake kinematic 0.3 s (3.33/s, normal); others [E]"),
        ("steering", "deg", -45.0, 45.0, (5, 10, 20, 40), "[J] nose gear max_steer 45 deg; rates [E]"),
        ("throttle", "%", -100.0, 100.0, (10, 25, 50, 200),
         "power lever -100 (full reverse) .. 0 idle .. 100 max; slow 10 %/s (seed P1 'takeoff power, slow'), "
         "medium 25 %/s (the autothrottle limit of the shared L410 recording), others [E]"),
    ]
    for name, unit, lo, hi, rates, src in controls:
        w("")
        w(f"[controls.{name}]  # {src}")
        w(f'unit = "{unit}"')
        w(f"range = [{fmt(lo)}, {fmt(hi)}]")
        w(f"rate = {{ slow = {rates[0]}, medium = {rates[1]}, normal = {rates[2]}, fast = {rates[3]} }}")
    terms = aero_terms(root)
    for axis in ("lift", "drag", "side", "roll", "pitch", "yaw"):
        for t in terms[axis]:
            w("")
            if "skip" in t:
                w(f"# [J] not transcribed: {t['skip']}")
                continue
            w(f"[[aerodynamics.{axis}]]")
            w(f'name = "{t["name"]}"')
            w(f'source = "[J] aero/coefficient/{t["name"]}: {t["desc"]}"')
            if t["factors"]:
                w("factors = [" + ", ".join(f'"{f}"' for f in t["factors"]) + "]")
            if t["value"] != 1.0:
                w(f"value = {fmt(t['value'])}")
            if "table" in t:
                arg, bps, vals = t["table"]
                unit = "rad" if arg in ("alpha", "beta") else "1"
                w(
                    f'table = {{ args = ["{arg}"], units = ["{unit}"], breakpoints = [[{", ".join(fmt(b) for b in bps)}]], '
                    f'values = [{", ".join(fmt(v) for v in vals)}] }}'
                )
            if t["name"] == "Clroll":
                w("# note: a rolling moment proportional to bank angle is not a physical derivative; [J] uses it")
                w("# as spiral-stability aid. Kept to fly as JSBSim does; delete this term for a purely physical model.")
    # ground effect on induced drag [E]
    w("")
    w("[[aerodynamics.drag]]")
    w('name = "CDi_ground_effect"')
    w('source = "[E] McCormick eq. 4.94: induced drag x phi(h/b), phi = (16h/b)^2/(1+(16h/b)^2); term = -(1-phi) * 0.06 * CL^2"')
    w('factors = ["cl_squared"]')
    w("value = -0.06  # [J] CDi factor 0.06")
    hb = [0.0, 0.05, 0.1, 0.15, 0.2, 0.3, 0.5, 1.0]
    one_minus_phi = [1.0 - (16 * h) ** 2 / (1 + (16 * h) ** 2) for h in hb]
    w(
        f'table = {{ args = ["h_over_b"], units = ["1"], breakpoints = [[{", ".join(fmt(h) for h in hb)}]], '
        f'values = [{", ".join(fmt(v) for v in one_minus_phi)}] }}'
    )
    # rain increments [E]
    rain_src = ("[E] heavy-rain penalty, order of magnitude after Haines & Luers (J. Aircraft 20(2), 1983) and "
                "Bezos et al. (NASA TP-3184, 1992): at 1000 mm/h about -0.2 in CL and +0.04 in CD")
    for axis, name, vals in (
        ("lift", "dCL_rain", [0.0, -0.02, -0.1, -0.2, -0.3]),
        ("drag", "dCD_rain", [0.0, 0.004, 0.02, 0.04, 0.06]),
        ("pitch", "dCm_rain", [0.0, 0.001, 0.005, 0.01, 0.015]),
    ):
        w("")
        w(f"[[aerodynamics.{axis}]]")
        w(f'name = "{name}"')
        src = rain_src if axis != "pitch" else "[E] nose-up 5 % of the lift loss times a quarter chord (no published data for this class)"
        w(f'source = "{src}"')
        w(
            f'table = {{ args = ["rain"], units = ["mm/h"], breakpoints = [[0.0, 50.0, 250.0, 500.0, 1000.0]], '
            f'values = [{", ".join(fmt(v) for v in vals)}] }}'
        )
    # engines
    alts = thrust["pressure_altitude_m"]
    tases = thrust["tas_m_s"]
    thr = thrust["throttle"]
    grid = thrust["grid"]["thrust_n"]  # [alt][tas][throttle]
    fwd_vals = [grid[a][i][p] for p in range(len(thr)) for i in range(len(tases)) for a in range(len(alts))]
    rev = thrust["reverse_sl"]
    rev_vals = [rev["points"][i][p]["thrust_n"] for p in range(len(rev["throttle"])) for i in range(len(rev["tas_m_s"]))]
    cutoff = thrust["cutoff"]
    wind_tas = cutoff["tas_m_s"]
    wind_alts = cutoff["pressure_altitude_m"]
    wind_vals = [cutoff["windmill"][a][i]["thrust_n"] for i in range(len(wind_tas)) for a in range(len(wind_alts))]
    up = thrust["spool_sl_50m_s"]["up_0.2_to_1.0"]["thrust"]["t63_s"]
    down = thrust["spool_sl_50m_s"]["down_1.0_to_0.2"]["thrust"]["t63_s"]
    for k, eng in enumerate(root.find("propulsion").findall("engine")):
        loc = vec_in(eng.find("thruster").find("location"))
        w("")
        w("[[engines]]")
        w(f'name = "{"left" if loc[1] < 0 else "right"}"  # [J] engine {k}: engtm601 (Walter M601, 700 hp) + vrtule2')
        w(f"position_m = [{', '.join(fmt(c) for c in loc)}]  # [J] thruster location")
        w("thrust_pitch_deg = 0.0  # [J] orient 0, 0, 0")
        w("thrust_yaw_deg = 0.0")
        w(f"spool_up_s = {fmt(up)}  # [JT] thrust 63 % time, throttle 0.2 -> 1.0 at sea level, 50 m/s")
        w(f"spool_down_s = {fmt(down)}  # [JT] thrust 63 % time, throttle 1.0 -> 0.2")
        w("# [JT] steady thrust per engine, N; power = steady lever position 0 (idle, N1 60 %) .. 1 (max);")
        w("# at full power and low speed JSBSim's governor drives the blade past the thrust peak,")
        w("# so static thrust is highest near 0.8 (8.4 kN) and lower at 1.0 (4.4 kN), as in [J].")
        w(
            f'thrust_n = {{ args = ["power", "tas", "pressure_altitude"], units = ["1", "m/s", "m"], '
            f'breakpoints = [[{", ".join(fmt(x) for x in thr)}], [{", ".join(fmt(x) for x in tases)}], '
            f'[{", ".join(fmt(x) for x in alts)}]], values = [{", ".join(fmt(round(v, 1)) for v in fwd_vals)}] }}'
        )
        w("# [JT] reverser engaged (propulsion/engine[i]/reverser = 1), sea level; power = fraction of the reverse range")
        w(
            f'reverse_thrust_n = {{ args = ["power", "tas"], units = ["1", "m/s"], '
            f'breakpoints = [[{", ".join(fmt(x) for x in rev["throttle"])}], [{", ".join(fmt(x) for x in rev["tas_m_s"])}]], '
            f'values = [{", ".join(fmt(round(v, 1)) for v in rev_vals)}] }}'
        )
        w("# [JT] fuel cut off, propeller governed (not feathered, windmilling)")
        w(
            f'windmill_thrust_n = {{ args = ["tas", "pressure_altitude"], units = ["m/s", "m"], '
            f'breakpoints = [[{", ".join(fmt(x) for x in wind_tas)}], [{", ".join(fmt(x) for x in wind_alts)}]], '
            f'values = [{", ".join(fmt(round(v, 1)) for v in wind_vals)}] }}'
        )
    # gear
    w("")
    w("# Gear: [J] has each strut as one spring-damper with a rigid tyre; recon puts a tyre")
    w("# spring in series with it (src/dynamics/ground.rs). [E] tyre stiffness, the secant of")
    w("# the load-deflection curve at rated load: the L-410 UVP-E's tyre sizes (main 900 x 300 mm,")
    w("# nose 548 x 221 mm, as given in Jane's All the World's Aircraft; not checked against a")
    w("# tyre data book here), section height taken as 0.8 of the section width (bias-ply")
    w("# aircraft tyres, 0.75-0.85), rated deflection 32 % of the section height (the Goodyear")
    w("# Aircraft Tire Data Book 2002, section 8.7, for bias tyres), rated load the strut's")
    w("# static load at the real aircraft's MTOW 6,600 kg (CS/FAR 23.733 ask at least that)")
    w("# shared by statics between [J]'s gear positions about [J]'s empty CG (nose 33.5 %,")
    w("# each main 33.3 %: [J] puts a third of the weight on the nose, so a nose tyre rated")
    w("# for the real aircraft's share would be crushed). No tyre damping (a bias tyre's")
    w("# hysteresis is small beside the oleo's damper, and a linear tyre damper would make the")
    w("# force step at first contact).")
    mtow_n = 6600.0 * 9.80665
    contacts = root.find("ground_reactions").findall("contact")
    x_of = {c.get("name"): vec_in(c.find("location"))[0] for c in contacts}
    nose_share = (x_of["LEFT_MLG"] - cg[0]) / (x_of["LEFT_MLG"] - x_of["NOSE_LG"])
    tyres = {
        "NOSE_LG": ("548 x 221 mm", 0.221, nose_share * mtow_n),
        "LEFT_MLG": ("900 x 300 mm", 0.300, (1.0 - nose_share) / 2.0 * mtow_n),
        "RIGHT_MLG": ("900 x 300 mm", 0.300, (1.0 - nose_share) / 2.0 * mtow_n),
    }
    for c in root.find("ground_reactions").findall("contact"):
        name = c.get("name")
        pos = vec_in(c.find("location"))
        k = num(c.find("spring_coeff").text)
        b = num(c.find("damping_coeff").text)
        group = c.find("brake_group").text.strip()
        brake = {"LEFT": "left", "RIGHT": "right"}.get(group, "none")
        w("")
        w("[[gear]]")
        w(f'name = "{ {"NOSE_LG": "nose", "LEFT_MLG": "left main", "RIGHT_MLG": "right main"}[name] }"  # [J] contact {name}')
        w(f"position_m = [{', '.join(fmt(x) for x in pos)}]  # [J]")
        w(f"spring_n_m = {fmt(k * LBF / FT)}  # [J] {k} lbf/ft")
        w(f"damping_n_s_m = {fmt(b * LBF / FT)}  # [J] {b} lbf/ft/s")
        size, width_m, rated_n = tyres[name]
        deflection_m = 0.32 * 0.8 * width_m
        k_tyre = round(rated_n / deflection_m, -3)
        w(
            f"tyre_spring_n_m = {fmt(k_tyre)}  # [E] tyre {size}: rated load {rated_n / 1000:.1f} kN "
            f"at {deflection_m * 1000:.0f} mm (32 % of 0.8 x width), see the gear note above"
        )
        w(f"static_friction = {fmt(num(c.find('static_friction').text))}  # [J] (used as the braking coefficient)")
        w(f"dynamic_friction = {fmt(num(c.find('dynamic_friction').text))}  # [J] (used for cornering)")
        w(f"rolling_friction = {fmt(num(c.find('rolling_friction').text))}  # [J]")
        w(f"max_steer_deg = {fmt(num(c.find('max_steer').text))}  # [J]")
        w(f'brake = "{brake}"  # [J] brake_group {group}')
        w(f"retractable = {'true' if c.find('retractable').text.strip() == '1' else 'false'}  # [J]")
    text = "\n".join(lines) + "\n"
    with open(OUT, "w") as f:
        f.write(text)
    print(f"wrote {OUT}", file=sys.stderr)


if __name__ == "__main__":
    main()
