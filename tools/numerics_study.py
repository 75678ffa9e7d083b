#!/usr/bin/env python3
"""Accuracy against cost of granframe's integrators over a sweep of time steps (docs/numerics.md).

    tools/numerics_study.py [--build build] [--jobs 2] [--cases abcd] [--quick] [--no-doc] [--keep]

Runs `BUILD/bin/granframe run` on scene files generated into a temporary folder and reads the
results with h5py. Four cases, each against an independent reference:
  a  head-on collision of two 1 mm spheres: restitution coefficient and contact duration
     against the linear spring-dashpot closed form (alpha_n = 0.3 and the paper's 0.8);
  b  an undamped contact held by gravity (a sphere resting on a fixed sphere, kicked): energy
     error and drift over 200 periods, trajectory error against the harmonic solution, order;
  c  a wet collision at the sticking threshold (capillary/richefeu, one 1 nL bridge): the
     bisected threshold speed against a fine RK4 integration of the pair's equation of motion;
  d  the shared 8000-sphere packing relaxing from rest for 2 ms (the peer benchmark's run):
     coordination and mean pressure against a run at dt = 1.25e-7 s.
Writes docs/figures/numerics_<case>.png (error against wall time, log-log, Pareto front marked)
and the tables between the markers of docs/numerics.md. Wall time is the time the run spent in
its steps (/profile, output excluded), so process start-up does not hide the integrators' cost;
where a time step is run several times (contact placements, bisection) the smallest is kept,
the usual guard against a loaded machine.
Every run uses --force: the study maps accuracy up to and past the stated stability bounds (a
run stopped as unstable, exit 3, is reported as such).
"""
import argparse
import concurrent.futures
import datetime
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time

_MODULES = ("numpy", "h5py", "matplotlib")


def _ensure_interpreter():
    """Debian's numpy/h5py/matplotlib load only under /usr/bin/python3: re-run there if needed."""
    missing = []
    for name in _MODULES:
        try:
            __import__(name)
        except ImportError:
            missing.append(name)
    if not missing:
        return
    system = "/usr/bin/python3"
    if os.environ.get("GRANFRAME_NUMERICS_REEXEC") != "1" and os.access(system, os.X_OK) and \
            os.path.realpath(sys.executable) != os.path.realpath(system):
        os.environ["GRANFRAME_NUMERICS_REEXEC"] = "1"
        os.execv(system, [system, os.path.abspath(__file__)] + sys.argv[1:])
    sys.exit("numerics_study.py: missing Python module(s) {} under {} (and /usr/bin/python3 {}); install "
             "python3-numpy python3-h5py python3-matplotlib (tools/setup.sh) or pip install numpy h5py matplotlib"
             .format(", ".join(missing), sys.executable,
                     "lacks them too" if os.access(system, os.X_OK) else "does not exist"))


_ensure_interpreter()

import h5py  # noqa: E402
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# The schemes compared: label -> integrator keys (dt added per run).
SCHEMES = [
    ("velocity_verlet", "type: velocity_verlet"),
    ("velocity_verlet predicted", "type: velocity_verlet, velocity_estimate: predicted"),
    ("symplectic_euler", "type: symplectic_euler"),
    ("beeman", "type: beeman"),
    ("gear order 3", "type: gear, order: 3"),
    ("gear order 5", "type: gear, order: 5"),
]
MARKERS = dict(zip([s[0] for s in SCHEMES], "os^vDx"))
# Where contact starts and ends within a step changes an O(dt) error's constant: the collision
# and wet cases repeat each time step at dt = t_c/(n + offset) and report the RMS over offsets.
OFFSETS = (0.1, 0.37, 0.63, 0.89)

# The paper's pair: 1 mm glass spheres, kn = 1000 N/m (Table 1).
RADIUS, DENSITY, KN = 5e-4, 2700.0, 1000.0
MASS = DENSITY * 4.0 / 3.0 * math.pi * RADIUS ** 3
REDUCED_MASS = MASS / 2
OMEGA0 = math.sqrt(KN / REDUCED_MASS)
CONTACT_TIME = math.pi / OMEGA0  # undamped


class Run:
    """One `granframe run` of a generated scene; results read back when it ends."""

    def __init__(self, root, name, yaml):
        self.dir = os.path.join(root, name)
        os.makedirs(self.dir, exist_ok=True)
        self.scene = os.path.join(self.dir, "scene.yaml")
        with open(self.scene, "w") as f:
            # The study maps accuracy past the stability limits too: the contact-stability guard
            # would stop those runs at their first contact (docs/guards.md), so it is off here.
            f.write(yaml if "guards:" in yaml else yaml.rstrip("\n") + "\nguards: {contact_stability: false}\n")
        self.status = None
        self.compute_seconds = math.nan
        self.process_seconds = math.nan
        self.stderr = ""

    def execute(self, exe):
        t0 = time.perf_counter()
        p = subprocess.run([exe, "run", self.scene, "-o", os.path.join(self.dir, "out"), "--quiet", "--force"],
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        self.process_seconds = time.perf_counter() - t0
        self.status = p.returncode
        self.stderr = p.stderr[-2000:]
        if self.status in (0, 3, 4) and os.path.exists(self.results):
            with h5py.File(self.results, "r") as f:
                if "profile" in f:
                    names = f["profile/names"][()]
                    names = (names.decode() if isinstance(names, bytes) else str(names)).split("\n")
                    seconds = f["profile/seconds"][()]
                    # Output is not compute: the kernel's series/flush slot and the scenes' observers.
                    output = ("(kernel) series", "snapshot")
                    self.compute_seconds = float(sum(s for n, s in zip(names, seconds) if not n.startswith(output)))
        return self

    @property
    def results(self):
        return os.path.join(self.dir, "out", "results.h5")

    def ok(self):
        return self.status == 0


def run_all(runs, exe, jobs):
    with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as pool:
        return list(pool.map(lambda r: r.execute(exe), runs))


def last_snapshot(f):
    snaps = f["snapshots"]
    key = sorted(snaps.keys())[-1]
    g = snaps[key]["particles"]
    order = np.argsort(g["id"][()])
    return {k: g[k][()][order] for k in ("position", "velocity", "radius")}


def integrator(keys, dt):
    return "{%s, dt: %.17g}" % (keys, dt)


# ----------------------------------------------------------------------------------------------
# (a) collision: restitution and contact duration
def collision_scene(keys, alpha, dt, steps):
    # 2 um apart, approaching at 0.1 m/s: contact starts and ends at arbitrary places in a step.
    return f"""granframe: 1
name: collision
materials: {{glass: {{density: {DENSITY}}}}}
particles:
  - add: {{position: [-0.000501, 0, 0], radius: {RADIUS}, velocity: [0.05, 0, 0]}}
  - add: {{position: [0.000501, 0, 0], radius: {RADIUS}, velocity: [-0.05, 0, 0]}}
integrator: {integrator(keys, dt)}
interactions:
  - {{type: elastic/linear, kn: {KN}}}
  - {{type: damping/normal_viscous, alpha_n: {alpha}}}
run: {{steps: {steps}}}
observers:
  - {{type: snapshot, at: end}}
output: {{series_every: 1, checkpoint_every_s: 1.0e9}}
"""


def collision_exact(alpha):
    wd = OMEGA0 * math.sqrt(1 - alpha * alpha)
    return math.exp(-alpha * math.pi / math.sqrt(1 - alpha * alpha)), math.pi / wd


def case_collision(tmp, exe, jobs, quick):
    per_contact = [10, 20, 40, 80, 160, 320] if not quick else [20, 80]
    rows, runs = [], []
    for alpha in (0.3, 0.8):
        e_exact, t_exact = collision_exact(alpha)
        for label, keys in SCHEMES:
            for n in per_contact:
                row = dict(case="a", alpha=alpha, scheme=label, per_contact=n, dt=CONTACT_TIME / (n + 0.5),
                           e_exact=e_exact, t_exact=t_exact, runs=[])
                for k, offset in enumerate(OFFSETS):
                    dt = CONTACT_TIME / (n + offset)
                    steps = int(math.ceil((2e-5 + 3 * t_exact) / dt))
                    r = Run(tmp, f"a_{alpha}_{label.replace(' ', '_')}_{n}_{k}", collision_scene(keys, alpha, dt, steps))
                    r.dt = dt
                    runs.append(r)
                    row["runs"].append(r)
                rows.append(row)
    run_all(runs, exe, jobs)
    for row in rows:
        row["status"] = max((r.status for r in row["runs"]), key=lambda s: s != 0)
        row["seconds"] = float(np.min([r.compute_seconds for r in row["runs"]]))
        if not all(r.ok() for r in row["runs"]):
            row["e"] = row["t_contact"] = row["error"] = row["error_max"] = row["duration_error"] = math.nan
            continue
        e, durations = [], []
        for r in row["runs"]:
            with h5py.File(r.results, "r") as f:
                snap = last_snapshot(f)
                contacts = f["series/n_contacts"][()]
            e.append((snap["velocity"][1][0] - snap["velocity"][0][0]) / 0.1)
            durations.append(float((contacts > 0).sum()) * r.dt)  # to the step
        e_errors = np.abs(np.array(e) - row["e_exact"]) / row["e_exact"]
        row["e"] = float(np.mean(e))
        row["error"] = float(np.sqrt(np.mean(e_errors ** 2)))
        row["error_max"] = float(e_errors.max())
        row["duration_error"] = float(np.sqrt(np.mean(((np.array(durations) - row["t_exact"]) / row["t_exact"]) ** 2)))
        del row["runs"]
    return rows


# ----------------------------------------------------------------------------------------------
# (b) undamped contact held by gravity: energy over many periods
GRAVITY, KICK = 9.81, 2e-4
SAG = MASS * GRAVITY / KN
OMEGA_REST = math.sqrt(KN / MASS)  # the free sphere on a fixed one
PERIOD = 2 * math.pi / OMEGA_REST
PERIODS = 200


def resting_scene(keys, dt, steps, snapshot_every):
    return f"""granframe: 1
name: resting-pair
materials: {{glass: {{density: {DENSITY}}}}}
gravity: [0, 0, -{GRAVITY}]
particles:
  - add: {{position: [0, 0, 0], radius: {RADIUS}, fixed: true}}
  - add: {{position: [0, 0, {2 * RADIUS - SAG:.17g}], radius: {RADIUS}, velocity: [0, 0, {KICK}]}}
integrator: {integrator(keys, dt)}
interactions:
  - {{type: elastic/linear, kn: {KN}}}
run: {{steps: {steps}}}
observers:
  - {{type: snapshot, every: {snapshot_every}}}
output: {{series_every: {steps}, checkpoint_every_s: 1.0e9}}
"""


def case_oscillation(tmp, exe, jobs, quick):
    per_period = [10, 20, 40, 80, 160] if not quick else [20, 80]
    rows, runs = [], []
    for label, keys in SCHEMES:
        for n in per_period:
            dt = PERIOD / n
            steps = PERIODS * n
            # 8 samples per period at a phase that drifts (n/8 steps apart, not commensurate for n=10)
            every = max(1, n // 8 + (1 if n % 8 == 0 else 0))
            r = Run(tmp, f"b_{label.replace(' ', '_')}_{n}", resting_scene(keys, dt, steps, every))
            runs.append(r)
            rows.append(dict(case="b", scheme=label, per_period=n, dt=dt, run=r))
    run_all(runs, exe, jobs)
    e0 = 0.5 * MASS * KICK ** 2
    for row in rows:
        r = row["run"]
        row["status"] = r.status
        row["seconds"] = r.compute_seconds
        row.update(energy_error=math.nan, drift=math.nan, error=math.nan)
        if not r.ok():
            continue
        with h5py.File(r.results, "r") as f:
            times, energies, last = [], [], None
            for key in sorted(f["snapshots"].keys()):
                g = f["snapshots"][key]
                if g.attrs["step"] == 0:
                    continue
                p = g["particles"]
                ids = p["id"][()]
                k = int(np.where(ids == 1)[0][0])
                z, vz = p["position"][()][k][2], p["velocity"][()][k][2]
                u = z - (2 * RADIUS - SAG)
                times.append(float(g.attrs["time"]))
                energies.append((0.5 * MASS * vz * vz + 0.5 * KN * u * u) / e0)
                last = (float(g.attrs["time"]), u, vz)
        energies = np.array(energies)
        times = np.array(times)
        window = 20 * PERIOD
        row["energy_error"] = float(np.max(np.abs(energies - 1)))
        row["drift"] = float(energies[times > times[-1] - window].mean() - energies[times < window].mean())
        t, u, vz = last
        u_exact = KICK / OMEGA_REST * math.sin(OMEGA_REST * t)
        v_exact = KICK * math.cos(OMEGA_REST * t)
        row["error"] = math.hypot(OMEGA_REST * (u - u_exact), vz - v_exact) / KICK
    for label, _ in SCHEMES:
        mine = [r for r in rows if r["scheme"] == label]
        for a, b in zip(mine, mine[1:]):
            b["order"] = math.log(a["error"] / b["error"]) / math.log(a["dt"] / b["dt"]) \
                if a["error"] > 0 and b["error"] > 0 else math.nan
        mine[0]["order"] = math.nan
    return rows


# ----------------------------------------------------------------------------------------------
# (c) wet collision at the sticking threshold
KAPPA, VOLUME, ALPHA_WET = 0.4, 1e-12, 0.3
LAMBDA = 0.9 * math.sqrt(VOLUME / RADIUS)  # Richefeu, equal spheres
RUPTURE = VOLUME ** (1.0 / 3.0)
WET_TIME = 1e-3  # s: the first contact is over after ~0.1 ms; the outcome is then decided by the energy


def pair_force(x, v):
    if x < 0:
        return -KN * x - 2 * ALPHA_WET * math.sqrt(REDUCED_MASS * KN) * v - KAPPA * RADIUS
    if x <= RUPTURE:
        return -KAPPA * RADIUS * math.exp(-x / LAMBDA)
    return 0.0


def bridge_potential(x):
    """U(gap) of the bridge for 0 <= gap <= rupture, zero at rupture: outside contact the motion is
    conservative, so a pair that has left contact escapes iff m v^2/2 + U > 0."""
    return -KAPPA * RADIUS * LAMBDA * (math.exp(-x / LAMBDA) - math.exp(-RUPTURE / LAMBDA))


def escapes(gap, opening_speed):
    return gap > RUPTURE or (gap >= 0 and opening_speed > 0 and
                             0.5 * REDUCED_MASS * opening_speed ** 2 + bridge_potential(gap) > 0)


def rk4_separates(v0):
    """m x'' = F(x, x') from x = 0 (gap 0, touching), x' = -v0, ~16000 RK4 steps per contact,
    until the pair has left contact (then decided by its energy) or comes back."""
    h0 = 2e-4 / OMEGA0
    x, v, touched = 0.0, -v0, False
    m = REDUCED_MASS
    for _ in range(50_000_000):
        # The damping force jumps where the gap crosses 0: steps 1000 times finer there keep the
        # O(h) error of a step straddling the jump below 1e-7 of the threshold.
        h = h0 / 1000 if abs(x) < 3 * h0 * abs(v) else h0
        k1x, k1v = v, pair_force(x, v) / m
        k2x, k2v = v + 0.5 * h * k1v, pair_force(x + 0.5 * h * k1x, v + 0.5 * h * k1v) / m
        k3x, k3v = v + 0.5 * h * k2v, pair_force(x + 0.5 * h * k2x, v + 0.5 * h * k2v) / m
        k4x, k4v = v + h * k3v, pair_force(x + h * k3x, v + h * k3v) / m
        x += h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        if x < 0:
            touched = True
        if touched and x >= 0:
            return escapes(x, v)
    raise RuntimeError("RK4 reference did not settle")


def bisect(separates, lo, hi, rel):
    while hi - lo > rel * lo:
        mid = 0.5 * (lo + hi)
        if separates(mid):
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def wet_scene(keys, dt, v0):
    steps = int(math.ceil(WET_TIME / dt))
    return f"""granframe: 1
name: wet-impact
materials: {{glass: {{density: {DENSITY}}}}}
particles:
  - add: {{position: [0, 0, 0], radius: {RADIUS}, velocity: [{v0 / 2:.17g}, 0, 0]}}
  - add: {{position: [{2 * RADIUS:.17g}, 0, 0], radius: {RADIUS}, velocity: [{-v0 / 2:.17g}, 0, 0]}}
integrator: {integrator(keys, dt)}
interactions:
  - {{type: elastic/linear, kn: {KN}}}
  - {{type: damping/normal_viscous, alpha_n: {ALPHA_WET}}}
  - {{type: capillary/richefeu, kappa: {KAPPA}}}
liquid: {{type: liquid/homogeneous, bridge_volume: {VOLUME}}}
run: {{steps: {steps}}}
observers:
  - {{type: snapshot, at: end}}
output: {{series_every: {steps}, checkpoint_every_s: 1.0e9}}
"""


def case_sticking(tmp, exe, jobs, quick):
    t0 = time.perf_counter()
    reference = bisect(rk4_separates, 0.1, 2.0, 1e-6)
    print(f"  (c) RK4 reference threshold {reference:.6f} m/s ({time.perf_counter() - t0:.0f} s)", flush=True)
    per_contact = [10, 20, 40, 80, 160, 320] if not quick else [20, 80]
    rel = 2e-4 if not quick else 2e-3

    def threshold(label, keys, n, offset):
        dt = CONTACT_TIME / (n + offset)
        seconds, statuses = [], []

        def separates(v0):
            r = Run(tmp, f"c_{label.replace(' ', '_')}_{n}_{offset}_{v0:.9f}", wet_scene(keys, dt, v0)).execute(exe)
            statuses.append(r.status)
            if not r.ok():
                raise RuntimeError(f"run stopped ({r.status})")
            seconds.append(r.compute_seconds)
            with h5py.File(r.results, "r") as f:
                s = last_snapshot(f)
            gap = np.linalg.norm(s["position"][1] - s["position"][0]) - 2 * RADIUS
            opening = s["velocity"][1][0] - s["velocity"][0][0]
            shutil.rmtree(r.dir, ignore_errors=True)
            return escapes(gap, opening)

        try:
            lo, hi = 0.8 * reference, 1.25 * reference
            while separates(lo):
                lo *= 0.8
            while not separates(hi):
                hi *= 1.25
            return bisect(separates, lo, hi, rel), float(np.min(seconds)), 0
        except RuntimeError:
            return math.nan, math.nan, statuses[-1] if statuses else -1

    jobs_list = [(label, keys, n, offset) for label, keys in SCHEMES for n in per_contact for offset in OFFSETS]
    with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as pool:
        found = dict(zip([(a[0], a[2], a[3]) for a in jobs_list], pool.map(lambda a: threshold(*a), jobs_list)))
    rows = []
    for label, _ in SCHEMES:
        for n in per_contact:
            mine = [found[(label, n, offset)] for offset in OFFSETS]
            statuses = [m[2] for m in mine]
            row = dict(case="c", scheme=label, per_contact=n, dt=CONTACT_TIME / (n + 0.5), reference=reference,
                       status=max(statuses, key=lambda s: s != 0))
            if any(s != 0 for s in statuses):
                row.update(threshold=math.nan, error=math.nan, error_max=math.nan, seconds=math.nan)
            else:
                errors = np.abs(np.array([m[0] for m in mine]) - reference) / reference
                row.update(threshold=float(np.mean([m[0] for m in mine])), error=float(np.sqrt(np.mean(errors ** 2))),
                           error_max=float(errors.max()), seconds=float(np.min([m[1] for m in mine])))
            rows.append(row)
    return rows


# ----------------------------------------------------------------------------------------------
# (d) packing relaxation: the shared 8000-sphere packing (bench/), 2 ms from rest
PACKING_TIME = 2e-3


def packing_scene(keys, dt):
    steps = int(round(PACKING_TIME / dt))
    box = "1.4999053947708700e-02"
    return f"""granframe: 1
name: packing-relaxation
materials: {{glass: {{density: 2700}}}}
domain:
  box: [[-{box}, -{box}, -{box}], [{box}, {box}, {box}]]
  periodic: true
neighbour: {{skin: 1.0e-4}}
particles:
  - {{file: {os.path.join(ROOT, 'bench', 'packing8000.txt')}, material: glass}}
integrator: {integrator(keys, dt)}
interactions:
  - {{type: elastic/linear, kn: 1000}}
  - {{type: damping/normal_viscous, alpha_n: 0.8}}
  - {{type: friction/viscous_coulomb, gamma_t: 1.0, mu: 0.4}}
run: {{steps: {steps}}}
observers:
  - {{type: particle_stress, at: end}}
output: {{series_every: {steps // 10}, checkpoint_every_s: 1.0e9}}
"""


def case_packing(tmp, exe, jobs, quick):
    dts = [4e-6, 2e-6, 1e-6, 5e-7] if not quick else [2e-6]
    reference_dt = 1.25e-7 if not quick else 5e-7
    ref = Run(tmp, "d_reference", packing_scene(SCHEMES[1][1], reference_dt))
    runs, rows = [ref], []
    for label, keys in SCHEMES:
        for dt in dts:
            r = Run(tmp, f"d_{label.replace(' ', '_')}_{dt:g}", packing_scene(keys, dt))
            runs.append(r)
            rows.append(dict(case="d", scheme=label, dt=dt, run=r))
    run_all(runs, exe, jobs)

    def observables(r):
        with h5py.File(r.results, "r") as f:
            return float(f["series/coordination"][()][-1]), float(f["observers/particle_stress/mean_pressure"][()])

    if not ref.ok():
        raise RuntimeError("packing reference run failed:\n" + ref.stderr)
    z_ref, p_ref = observables(ref)
    print(f"  (d) reference (velocity_verlet predicted, dt = {reference_dt:g} s): z = {z_ref:.4f}, "
          f"p = {p_ref:.4f} Pa, {ref.compute_seconds:.1f} s", flush=True)
    for row in rows:
        r = row["run"]
        row.update(status=r.status, seconds=r.compute_seconds, z_ref=z_ref, p_ref=p_ref)
        if not r.ok():
            row.update(z=math.nan, p=math.nan, error=math.nan, z_error=math.nan)
            continue
        row["z"], row["p"] = observables(r)
        row["error"] = abs(row["p"] - p_ref) / p_ref
        row["z_error"] = abs(row["z"] - z_ref)
    return rows, dict(z=z_ref, p=p_ref, dt=reference_dt, seconds=ref.compute_seconds)


# ----------------------------------------------------------------------------------------------
def pareto(points):
    """Indices of the points no other point beats on both cost and error."""
    front = []
    for i, (c, e) in enumerate(points):
        if not (math.isfinite(c) and math.isfinite(e)):
            continue
        if not any(c2 <= c and e2 <= e and (c2, e2) != (c, e) for c2, e2 in points if math.isfinite(c2) and math.isfinite(e2)):
            front.append(i)
    return sorted(front, key=lambda i: points[i][0])


def plot(rows, key, ylabel, title, path):
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    for label, _ in SCHEMES:
        mine = [r for r in rows if r["scheme"] == label and math.isfinite(r.get(key, math.nan)) and r[key] > 0
                and math.isfinite(r["seconds"])]
        if mine:
            ax.loglog([r["seconds"] for r in mine], [r[key] for r in mine], marker=MARKERS[label], label=label, lw=1)
    good = [r for r in rows if math.isfinite(r.get(key, math.nan)) and r[key] > 0 and math.isfinite(r["seconds"])]
    front = pareto([(r["seconds"], r[key]) for r in good])
    if front:
        ax.loglog([good[i]["seconds"] for i in front], [good[i][key] for i in front], color="k", lw=3, alpha=0.25,
                  label="Pareto front")
    ax.set_xlabel("wall time in the steps (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def fmt(x, spec=".3g"):
    return "—" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def status_text(s):
    return {0: "ok", 3: "unstable (exit 3)", 2: "refused", 4: "limit"}.get(s, f"exit {s}")


def recommend(rows, key, target):
    """Per scheme, the largest time step whose error is below target; overall, the largest of
    those and the schemes reaching it (wall times of two-sphere runs are too noisy to rank)."""
    out = {}
    for label, _ in SCHEMES:
        ok = [r for r in rows if r["scheme"] == label and math.isfinite(r.get(key, math.nan)) and r[key] <= target]
        out[label] = max(ok, key=lambda r: r["dt"]) if ok else None
    found = [r for r in out.values() if r is not None]
    if not found:
        return out, None
    largest = max(r["dt"] for r in found)
    return out, (largest, [label for label, r in out.items() if r is not None and r["dt"] == largest])


def tables(results, meta):
    lines = [f"Made by `{meta['command']}` on {meta['machine']}, {meta['date']} "
             f"(total {meta['minutes']:.1f} min, {meta['jobs']} runs in parallel).", ""]
    if "a" in results:
        rows = results["a"]
        for alpha in (0.3, 0.8):
            e, t = collision_exact(alpha)
            lines += [f"**(a) Collision, alpha_n = {alpha}** (e = {e:.4f}, contact time {t * 1e6:.2f} us; relative "
                      f"errors, RMS and max over {len(OFFSETS)} placements of the contact within the steps; duration "
                      "counted in whole steps; dt is the middle of the range t_c/(n + 0.1 ... 0.89))", "",
                      "| scheme | steps per contact | dt (s) | mean e | error e (RMS) | error e (max) | error duration | "
                      "wall (ms) | status |",
                      "|---|---|---|---|---|---|---|---|---|"]
            for r in rows:
                if r["alpha"] != alpha:
                    continue
                lines.append(f"| {r['scheme']} | {r['per_contact']} | {r['dt']:.3g} | {fmt(r['e'], '.4f')} | "
                             f"{fmt(r['error'])} | {fmt(r['error_max'])} | {fmt(r['duration_error'])} | "
                             f"{fmt(r['seconds'] * 1e3)} | {status_text(r['status'])} |")
            lines.append("")
    if "b" in results:
        lines += [f"**(b) Undamped contact under gravity, {PERIODS} periods** (energy in units of the kick's; "
                  "trajectory error after the last period, in units of the kick; order from the previous row)", "",
                  "| scheme | steps per period | dt (s) | max abs(E/E0 - 1) | drift (last - first 20 periods) | "
                  "trajectory error | order | wall (ms) | status |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for r in results["b"]:
            lines.append(f"| {r['scheme']} | {r['per_period']} | {r['dt']:.3g} | {fmt(r['energy_error'])} | "
                         f"{fmt(r['drift'], '+.2g')} | {fmt(r['error'])} | {fmt(r.get('order'), '.2f')} | "
                         f"{fmt(r['seconds'] * 1e3)} | {status_text(r['status'])} |")
        lines.append("")
    if "c" in results:
        ref = results["c"][0]["reference"]
        lines += [f"**(c) Wet collision, sticking threshold** (alpha_n = {ALPHA_WET}, kappa = {KAPPA} N/m, "
                  f"V = {VOLUME:g} m^3; RK4 reference {ref:.6f} m/s; bisected to {2e-4:g}; relative errors, RMS and "
                  f"max over {len(OFFSETS)} placements of the contact within the steps; wall time of one run of "
                  f"{WET_TIME * 1e3:g} ms)", "",
                  "| scheme | steps per contact | dt (s) | mean threshold (m/s) | error (RMS) | error (max) | wall (ms) | "
                  "status |",
                  "|---|---|---|---|---|---|---|---|"]
        for r in results["c"]:
            lines.append(f"| {r['scheme']} | {r['per_contact']} | {r['dt']:.3g} | {fmt(r['threshold'], '.5f')} | "
                         f"{fmt(r['error'])} | {fmt(r['error_max'])} | {fmt(r['seconds'] * 1e3)} | "
                         f"{status_text(r['status'])} |")
        lines.append("")
    if "d" in results:
        rows, ref = results["d"]
        lines += [f"**(d) 8000-sphere packing, 2 ms from rest** (reference: velocity_verlet predicted at "
                  f"dt = {ref['dt']:g} s, z = {ref['z']:.4f}, p = {ref['p']:.3f} Pa, {ref['seconds']:.0f} s)", "",
                  "| scheme | dt (s) | z | abs error z | p (Pa) | relative error p | wall (s) | status |",
                  "|---|---|---|---|---|---|---|---|"]
        for r in rows:
            lines.append(f"| {r['scheme']} | {r['dt']:.3g} | {fmt(r['z'], '.4f')} | {fmt(r['z_error'], '.2g')} | "
                         f"{fmt(r['p'], '.3f')} | {fmt(r['error'])} | {fmt(r['seconds'], '.2f')} | "
                         f"{status_text(r['status'])} |")
        lines.append("")
    lines += ["**Largest time step per scheme meeting the target** (— : none in the sweep)", "",
              "| case (target) | " + " | ".join(s[0] for s in SCHEMES) + " | largest dt, by |",
              "|---|" + "---|" * (len(SCHEMES) + 1)]
    targets = []
    if "a" in results:
        targets.append(("(a) restitution, alpha_n = 0.3 (1 %)", [r for r in results["a"] if r["alpha"] == 0.3], "error", 0.01))
        targets.append(("(a) restitution, alpha_n = 0.8 (5 %)", [r for r in results["a"] if r["alpha"] == 0.8], "error", 0.05))
    if "b" in results:
        targets.append(("(b) energy (1 %)", results["b"], "energy_error", 0.01))
    if "c" in results:
        targets.append(("(c) sticking threshold (1 %)", results["c"], "error", 0.01))
    if "d" in results:
        targets.append(("(d) mean pressure (1 %)", results["d"][0], "error", 0.01))
    for name, rows, key, target in targets:
        per, best = recommend(rows, key, target)
        cells = [fmt(per[s[0]]["dt"] if per[s[0]] else None) for s in SCHEMES]
        largest = f"{best[0]:.3g} s: {', '.join(best[1])}" if best else "—"
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {largest} |")
    lines.append("")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default="build", help="build folder holding bin/granframe (default: build)")
    ap.add_argument("--jobs", type=int, default=2, help="runs in parallel (default 2)")
    ap.add_argument("--cases", default="abcd", help="which cases to run (default abcd)")
    ap.add_argument("--quick", action="store_true", help="two time steps per case: a smoke test, not the study")
    ap.add_argument("--no-doc", action="store_true", help="do not rewrite the tables in docs/numerics.md")
    ap.add_argument("--figures", default=os.path.join(ROOT, "docs", "figures"), help="where the PNGs go")
    ap.add_argument("--keep", action="store_true", help="keep the temporary folder of scenes and results")
    args = ap.parse_args()
    exe = os.path.join(args.build if os.path.isabs(args.build) else os.path.join(os.getcwd(), args.build), "bin", "granframe")
    if not os.access(exe, os.X_OK):
        sys.exit(f"numerics_study.py: no granframe executable at {exe} (build first, or pass --build)")
    tmp = tempfile.mkdtemp(prefix="granframe_numerics_")
    started = time.perf_counter()
    results = {}
    try:
        steps = [("a", "collision", case_collision), ("b", "undamped contact", case_oscillation),
                 ("c", "wet sticking threshold", case_sticking), ("d", "packing relaxation", case_packing)]
        for key, title, fn in steps:
            if key not in args.cases:
                continue
            t0 = time.perf_counter()
            print(f"({key}) {title} ...", flush=True)
            results[key] = fn(tmp, exe, args.jobs, args.quick)
            print(f"({key}) done in {time.perf_counter() - t0:.0f} s", flush=True)
        os.makedirs(args.figures, exist_ok=True)
        if "a" in results:
            for alpha in (0.3, 0.8):
                plot([r for r in results["a"] if r["alpha"] == alpha], "error", "relative error of e",
                     f"(a) collision, alpha_n = {alpha}: restitution error against cost",
                     os.path.join(args.figures, f"numerics_collision_alpha{int(alpha * 10)}.png"))
        if "b" in results:
            plot(results["b"], "energy_error", "max |E/E0 - 1| over 200 periods",
                 "(b) undamped contact under gravity: energy error against cost",
                 os.path.join(args.figures, "numerics_oscillation.png"))
        if "c" in results:
            plot(results["c"], "error", "relative error of the sticking speed",
                 "(c) wet collision: sticking threshold error against cost", os.path.join(args.figures, "numerics_sticking.png"))
        if "d" in results:
            plot(results["d"][0], "error", "relative error of the mean pressure",
                 "(d) 8000-sphere packing, 2 ms: pressure error against cost", os.path.join(args.figures, "numerics_packing.png"))
        meta = dict(command="tools/numerics_study.py " + " ".join(sys.argv[1:]),
                    machine=f"{platform.node()} ({_cpu()}, {os.cpu_count()} cores)",
                    date=datetime.date.today().isoformat(), minutes=(time.perf_counter() - started) / 60, jobs=args.jobs)
        text = tables(results, meta)
        print(text)
        if not args.no_doc:
            write_doc(text)
    finally:
        if args.keep:
            print(f"scenes and results kept in {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    print(f"numerics study: {(time.perf_counter() - started) / 60:.1f} min")


def _cpu():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


BEGIN, END = "<!-- numerics_study: begin (generated by tools/numerics_study.py) -->", "<!-- numerics_study: end -->"


def write_doc(text):
    path = os.path.join(ROOT, "docs", "numerics.md")
    if not os.path.exists(path):
        print(f"{path} does not exist: tables printed above only")
        return
    with open(path) as f:
        doc = f.read()
    if BEGIN not in doc or END not in doc:
        print(f"{path} has no generated-table markers: tables printed above only")
        return
    head, rest = doc.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    with open(path, "w") as f:
        f.write(head + BEGIN + "\n" + text + "\n" + END + tail)
    print(f"tables written into {path}")


if __name__ == "__main__":
    main()
