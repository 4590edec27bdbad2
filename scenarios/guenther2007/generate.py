#!/usr/bin/env python3
"""Writes the scenarios that reproduce the piglet experiments of Guenther, Schmitt & Wank
(2007); see docs/experiments.md for every choice made here.

Run from the repository root after `cargo build`:  python3 scenarios/guenther2007/generate.py
The concentric release times (lift-off of the afterloaded load) are computed with the
sedof binary: the first grid time at which the isometric force reaches the load's weight.
"""
import csv, json, os, subprocess, sys, tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
SEDOF = os.environ.get("SEDOF", os.path.join(HERE, "..", "..", "target", "debug", "sedof"))
G = 9.81
L_REF = 0.06  # m: the muscle length taken as 100 % (the source gives none)

MUSCLE = {
    # Median piglet muscle, seed paper Section 3.1.
    "f_ae_max": 30.0, "d_pde_max": 1000.0, "r_pde": 0.01,
    # Bell curve (Haeufle et al. 2014 form) read off the isometric plateaus, see the docs.
    "force_length": {"law": "bell", "l_opt": 0.050,
                     "ascending": {"width": 0.127, "exponent": 2.1},
                     "descending": {"width": 0.127, "exponent": 1.4}},
    # Linear SE as in the core's shipped scenarios (an assumption; fit it).
    "serial": {"law": "linear", "slack_length": 0.01, "stiffness": 30000.0},
}
DYN = {"type": "first_order", "tau_act": 0.06, "tau_deact": 0.04}

def write(name, doc):
    with open(os.path.join(HERE, name + ".json"), "w") as f:
        json.dump(doc, f, indent=2)
        f.write("\n")

def isometric(label):
    return {
        "name": f"isometric-{label:03d}",
        "description": f"Isometric tetanus of the piglet muscle at {label} % of L_ref = {L_REF} m "
                       "(Guenther, Schmitt & Wank 2007): excitation 0.10-1.11 s through first-order activation dynamics."
                       " Valid for any duration (tested to 10 s): the bell force-length law stops the AE before zero length.",
        "duration": 1.5,
        "muscle": MUSCLE,
        "excitation": {"type": "steps", "points": [[0.0, 0.0], [0.1, 1.0], [1.11, 0.0]]},
        "activation_dynamics": DYN,
        "protocol": {"type": "isometric", "length": round(L_REF * label / 100.0, 6)},
        "output": {"rate": 1000},
    }

def quickrelease(grams):
    return {
        "name": f"quickrelease-{grams}",
        "description": f"Quick release of the fully active piglet muscle at L_ref against {grams} g under gravity "
                       "(Guenther, Schmitt & Wank 2007): isometric until 10 ms, then the mass hangs free."
                       " Valid for any duration (tested to 10 s): the bell force-length law stops the AE before zero length.",
        "duration": 0.11,
        "muscle": MUSCLE,
        "activation": 1.0,
        "protocol": {"type": "inertial", "length": L_REF, "release": 0.01, "mass": grams / 1000.0, "gravity": G},
        "output": {"rate": 10000},
    }

def lift_off_times(masses):
    """First grid time at which the afterloaded isometric rise reaches m g."""
    doc = concentric_doc(100, 1.0, 0.5)
    doc["protocol"] = {"type": "isometric", "length": L_REF}
    doc["duration"] = 0.5
    with tempfile.TemporaryDirectory() as d:
        sp, cp = os.path.join(d, "s.json"), os.path.join(d, "s.csv")
        with open(sp, "w") as f:
            json.dump(doc, f)
        subprocess.run([SEDOF, "run", sp, "--csv", cp], check=True, stdout=subprocess.DEVNULL)
        rows = list(csv.DictReader(open(cp)))
    out = {}
    for m in masses:
        w = m / 1000.0 * G
        out[m] = next(float(r["t"]) for r in rows if float(r["f_m"]) >= w)
    return out

def concentric_doc(grams, release, duration):
    return {
        "name": f"concentric-{grams}",
        "description": f"Afterloaded concentric contraction of the piglet muscle at L_ref against {grams} g "
                       "(Guenther, Schmitt & Wank 2007): excitation on at 50 ms, the load is released when the "
                       "isometric force reaches its weight (lift-off)."
                       " Valid for any duration (tested to 10 s): the bell force-length law stops the AE before zero length.",
        "duration": duration,
        "muscle": MUSCLE,
        "excitation": {"type": "steps", "points": [[0.0, 0.0], [0.05, 1.0]]},
        "activation_dynamics": DYN,
        "protocol": {"type": "inertial", "length": L_REF, "release": release, "mass": grams / 1000.0, "gravity": G},
        "output": {"rate": 2000},
    }

def main():
    for label in (85, 88, 91, 94, 100, 103, 108, 110):
        write(f"isometric-{label:03d}", isometric(label))
    for g in (200, 400, 600, 800, 1000, 1500):
        write(f"quickrelease-{g}", quickrelease(g))
    loads = (100, 200, 400, 600, 800, 1400, 1800)
    lift = lift_off_times(loads)
    for g in loads:
        t = round(lift[g], 4)
        write(f"concentric-{g}", concentric_doc(g, t, round(t + 0.165, 4)))
        print(f"concentric-{g}: lift-off at {t} s", file=sys.stderr)

if __name__ == "__main__":
    main()
