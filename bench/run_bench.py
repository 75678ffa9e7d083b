#!/usr/bin/env python3
"""Peer benchmark: granframe and LAMMPS (Debian's lammps) on the shared 8000-sphere packing,
the paper's dry law, side by side in one session; writes bench/RESULTS.md (+ a PNG of time
per particle-step against N when matplotlib is available).

usage: bench/run_bench.py [--build build] [--steps 2000] [--reps 5] [--scaling] [--max-k 5]
Runs, in each repetition and within the same minute: granframe dry (1 and 2 threads), granframe
wet (capillary/richefeu + liquid/homogeneous, 1 and 2 threads), granframe dry with the peer's
friction arithmetic (viscous_update: explicit, 1 thread), LAMMPS pair granular (1 and 2 MPI
ranks); the one-core runs of both codes pinned, once on each of the first two cores (they need
not be equally fast). --scaling adds a periodic cube of about 1000 spheres cut from the packing and relaxed, and
periodic tilings of the packing, 8000 k^3 spheres for k = 1..max-k, granframe and LAMMPS once
on each core (the faster kept).
Timing only: nothing here is a test. Run it on a quiet machine.
"""
import argparse, os, platform, re, shutil, statistics, subprocess, sys, tempfile, time

HERE = os.path.dirname(os.path.abspath(__file__))
# RESULTS.md from this heading on is not this script's: it keeps it when it rewrites the file.
KEPT_HEADING = "## Measured by other commands"
ROOT = os.path.dirname(HERE)


def sh(cmd, cwd=None, cpu=None):
    """cpu: run pinned to that core (and its children), as the 1-core runs of both codes are."""
    t0 = time.time()
    pin = (lambda: os.sched_setaffinity(0, {cpu})) if cpu is not None else None
    r = subprocess.run(cmd, cwd=cwd, shell=True, capture_output=True, text=True, preexec_fn=pin)
    if r.returncode != 0:
        sys.exit(f"bench: command failed ({r.returncode}): {cmd}\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}")
    return r.stdout + r.stderr, time.time() - t0


def peak_rss_kb(cmd, cwd=None, cpu=None):
    out, _ = sh(f"/usr/bin/time -f 'PEAK_RSS_KB %M' {cmd}", cwd, cpu)
    m = re.search(r"PEAK_RSS_KB (\d+)", out)
    return int(m.group(1)) if m else None, out


def ensure_lammps():
    if shutil.which("lmp") and shutil.which("mpirun"):
        return
    print("bench: installing Debian's lammps and openmpi-bin")
    sudo = "" if os.geteuid() == 0 else "sudo "
    sh(f"{sudo}apt-get update -qq && DEBIAN_FRONTEND=noninteractive {sudo}apt-get install -y -qq lammps openmpi-bin")


def tile_packing(src, dst, k):
    """Periodic tiling k x k x k of the periodic packing: still a valid periodic packing."""
    lines = open(src).read().splitlines()
    head = lines[0].split()
    get = lambda key: float(head[head.index(key) + 1])
    lo, hi = get("xlo"), get("xhi")
    L = hi - lo
    body = [l for l in lines[1:] if l.strip() and not l.startswith("#")]
    with open(dst, "w") as f:
        n = len(body) * k ** 3
        nlo, nhi = lo, lo + k * L
        f.write(f"# N {n} periodic_box xlo {nlo:.16e} xhi {nhi:.16e} ylo {nlo:.16e} yhi {nhi:.16e} zlo {nlo:.16e} zhi {nhi:.16e} columns x y z radius (SI m)\n")
        for a in range(k):
            for b in range(k):
                for c in range(k):
                    for l in body:
                        x, y, z, r = map(float, l.split())
                        f.write(f"{x + a * L:.12e} {y + b * L:.12e} {z + c * L:.12e} {r:.12e}\n")
    return n, nlo, nhi


def small_packing(exe, src, dst, work):
    """About N/8 spheres for the small end of the N-scaling: the packing's corner cube of half its
    side, made periodic, relaxed by granframe itself. The cut is no packing across its new faces
    (spheres overlap their new periodic neighbours by up to a diameter), so every sphere is kept
    (same density, same sizes) and the dry law runs 20 000 steps from rest (overlap guard
    widened) until the cube is a packing again; its coordination comes back to that of the full
    packing within a few per cent (the table's candidate pairs per particle). Needs h5py to read
    the snapshot: returns None without it."""
    try:
        import h5py
    except ImportError:
        return None
    lines = open(src).read().splitlines()
    head = lines[0].split()
    get = lambda key: float(head[head.index(key) + 1])
    lo, hi = get("xlo"), get("xhi")
    h = 0.5 * (hi - lo)
    body = [l for l in lines[1:] if l.strip() and not l.startswith("#")]
    cube = [l for l in body if all(lo <= float(c) < lo + h for c in l.split()[:3])]
    header = (f"# N {len(cube)} periodic_box xlo {lo:.16e} xhi {lo + h:.16e} ylo {lo:.16e} yhi {lo + h:.16e} "
              f"zlo {lo:.16e} zhi {lo + h:.16e} columns x y z radius (SI m)\n")
    cut = os.path.join(work, "cut.txt")
    open(cut, "w").write(header + "\n".join(cube) + "\n")
    scene = granframe_scene(work, cut, lo, lo + h, 20000)
    text = open(scene).read() + "guards: {max_overlap_fraction: 2.5}\nobservers:\n  - {type: snapshot, at: end}\n"
    open(scene, "w").write(text)
    sh(f"{exe} run {scene} -o {work}/relax --quiet --threads 1")
    with h5py.File(os.path.join(work, "relax", "results.h5"), "r") as f:
        snap = f["snapshots"][sorted(f["snapshots"].keys())[-1]]["particles"]
        x, r = snap["position"][:], snap["radius"][:]
    with open(dst, "w") as f:
        f.write(header)
        for p, radius in zip(x, r):
            w = [lo + (c - lo) % h for c in p]
            f.write(f"{w[0]:.12e} {w[1]:.12e} {w[2]:.12e} {radius:.12e}\n")
    shutil.rmtree(os.path.join(work, "relax"), ignore_errors=True)
    return len(cube), lo, lo + h


def granframe_scene(work, packing, lo, hi, steps, template="dry_periodic_8000.yaml"):
    text = open(os.path.join(HERE, template)).read()
    text = text.replace("packing8000.txt", packing)
    text = re.sub(r"box: \[\[.*?\]\]", f"box: [[{lo}, {lo}, {lo}], [{hi}, {hi}, {hi}]]", text, flags=re.S)
    text = re.sub(r"run: \{steps: \d+\}", f"run: {{steps: {steps}}}", text)
    path = os.path.join(work, f"scene_{template.split('_')[0]}_{os.path.basename(packing)}.yaml")
    open(path, "w").write(text)
    return path


def run_granframe(exe, scene, threads, work, cpu=None, extra=""):
    rss, out = peak_rss_kb(f"{exe} run {scene} -o {work}/gf_out --quiet --threads {threads}{extra}", cpu=cpu)
    m = re.search(r"\(([0-9.e+-]+) s measured, ([0-9.e+-]+) s per particle-step\)", out)
    nb = re.search(r"neighbour search: (\d+) builds, (\d+) candidate pairs \(([0-9.]+) per particle\), (\d+) interacting", out)
    table = out[m.start():] if m else ""
    table = "\n".join(l.replace("[info] ", "") for l in table.splitlines() if "%" in l or "time per part" in l)
    return float(m.group(2)), rss, nb.groups() if nb else None, table


def run_lammps(work, ranks, steps, natoms, cpu=None, datafile=None):
    cmd = f"lmp -in lammps_bench.in -log none -screen none -var nsteps {steps}"
    if datafile:
        cmd += f" -var datafile {datafile}"
    if ranks > 1:
        cmd = f"mpirun --allow-run-as-root --oversubscribe -np {ranks} " + cmd.replace("-screen none", "-screen none")
    out, _ = sh(cmd.replace("-log none", "-log lmp.log"), cwd=work, cpu=cpu)
    log = open(os.path.join(work, "lmp.log")).read()
    m = re.search(r"Loop time of ([0-9.e+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", log)
    loop = float(m.group(1))
    z = re.search(r"RESULT .* z_mean=([0-9.]+)", log)
    return loop / (steps * natoms), (z.group(1) if z else "?")


def med(v):
    return statistics.median(v), min(v), max(v)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--scaling", action="store_true", help="also N-scaling (~1000, then 8000 x k^3, k = 1 .. max-k)")
    ap.add_argument("--max-k", type=int, default=5, help="largest tiling factor k for --scaling (5: 10^6 spheres)")
    ap.add_argument("--wait-policy", default=os.environ.get("OMP_WAIT_POLICY", "auto"),
                    help="OMP_WAIT_POLICY for granframe (default auto: passive when the load average is above half "
                         "the cores, where spinning OpenMP threads wait for descheduled partners at every barrier; "
                         "active otherwise, where a passive wake-up costs ~20 us per parallel loop; bench/HISTORY.md)")
    args = ap.parse_args()
    load_start = os.getloadavg()[0]
    if args.wait_policy == "auto":
        args.wait_policy = "passive" if load_start > 0.5 * (os.cpu_count() or 1) else "active"
    os.environ["OMP_WAIT_POLICY"] = args.wait_policy
    t_start = time.time()
    exe = os.path.join(args.build, "bin", "granframe")
    if not os.path.exists(exe):
        print("bench: building granframe")
        sh(f"cmake -S {ROOT} -B {args.build} -G Ninja -DCMAKE_BUILD_TYPE=Release -DGRANFRAME_BUILD_TESTS=OFF && cmake --build {args.build}")
    ensure_lammps()
    work = tempfile.mkdtemp(prefix="granframe_bench_")
    for f in ("contact_law_lammps.in", "lammps_bench.in", "txt2data.sh"):
        shutil.copy(os.path.join(HERE, "peer", f), work)
    shutil.copy(os.path.join(HERE, "packing8000.txt"), work)
    sh("sh txt2data.sh packing8000.txt > packing8000.data", cwd=work)
    # How dear a cache line moving between the two cores is right now (it changes with where the
    # host runs the VM's cores): bench/omp_loop.cpp's 8000-sphere update, alone and after the other
    # thread read its spheres, and its barrier; measured before and after the runs.
    # omp_loop runs on granframe's OpenMP runtime (CMakeLists.txt: LLVM's libomp with GCC where
    # installed): compiled with -fopenmp, linked against the runtime library granframe loads.
    runtime = None
    core_lib = os.path.join(args.build, "lib", "libgranframe_core.so")
    ldd = subprocess.run(["ldd", core_lib], capture_output=True, text=True).stdout if os.path.exists(core_lib) else ""
    mm = re.search(r"(libomp\S*|libgomp\S*) => (\S+)", ldd)
    if mm:
        runtime = mm.group(2)
    def line_cost():
        exe_loop = os.path.join(work, "omp_loop")
        if not os.path.exists(exe_loop):
            obj = exe_loop + ".o"
            link = [runtime, "-lpthread"] if runtime else ["-fopenmp"]
            if subprocess.run(["g++", "-O3", "-fopenmp", "-fno-math-errno", "-mavx2", "-c", os.path.join(HERE, "omp_loop.cpp"),
                               "-o", obj], capture_output=True).returncode != 0 or \
               subprocess.run(["g++", obj, "-o", exe_loop] + link, capture_output=True).returncode != 0:
                return None
        out = subprocess.run([exe_loop], capture_output=True, text=True, env=dict(os.environ, OMP_WAIT_POLICY="active")).stdout
        upd = re.search(r"upd-shared threads 2:\s+([\d.]+)", out)
        alone = re.search(r"update\s+threads 2:\s+([\d.]+)", out)
        bar = re.search(r"([\d.]+) us per barrier", out)
        region = re.search(r"([\d.]+) us per parallel region", out)
        return (float(alone.group(1)), float(upd.group(1)), float(bar.group(1)), float(region.group(1))) \
            if upd and alone and bar and region else None
    lines_before = line_cost()
    # What one core's memory gives (bench/memory_probe.cpp), against which the large-N passes are
    # read: streaming read and read-modify-write bandwidth, latency of a read missing to DRAM and
    # of one hitting the caches. On the first core, before the runs.
    def memory_probe():
        exe_probe = os.path.join(work, "memory_probe")
        if subprocess.run(["g++", "-O3", "-march=native", os.path.join(HERE, "memory_probe.cpp"), "-o", exe_probe],
                          capture_output=True).returncode != 0:
            return None
        out = subprocess.run(["taskset", "-c", str(sorted(os.sched_getaffinity(0))[0]), exe_probe],
                             capture_output=True, text=True).stdout
        got = [re.search(pat, out) for pat in (r"stream read: ([\d.]+)", r"stream rmw: ([\d.]+)",
                                                r"random read 512 MB: ([\d.]+)", r"random read 4 MB: ([\d.]+)")]
        return tuple(float(g.group(1)) for g in got) if all(got) else None
    probe = memory_probe() if args.scaling else None
    lo, hi = -1.4999053947708700e-02, 1.4999053947708700e-02
    dry = granframe_scene(work, os.path.join(work, "packing8000.txt"), lo, hi, args.steps)
    wet = granframe_scene(work, os.path.join(work, "packing8000.txt"), lo, hi, args.steps, "wet_periodic_8000.yaml")
    # The peer's arithmetic: LAMMPS runs the friction law as printed (explicit viscous force, capped
    # by Coulomb), granframe's default takes it implicitly in the sliding velocity (viscous_update:
    # relaxed, docs/laws.md), which costs a contact count per sphere and a history. The explicit
    # run is past that law's stability bound at this dt (hence --force), as the peer's run is.
    dry_explicit = os.path.join(work, "scene_dry_explicit.yaml")
    text = open(dry).read()
    assert "mu: 0.4}" in text
    open(dry_explicit, "w").write(text.replace("mu: 0.4}", "mu: 0.4, viscous_update: explicit}"))
    rows, nbinfo, rss, profile = {}, {}, {}, {}
    # One-core runs of both codes are pinned, each on each of the first two cores: a VM's two
    # cores need not be equally fast, and a ratio between runs on different cores would measure
    # the cores. Two threads / two ranks are not pinned (mpirun
    # binds its ranks itself).
    cores = sorted(os.sched_getaffinity(0))[:2]
    gf_key = lambda label, threads, cpu: (f"granframe {label}, {threads} thread{'s' if threads > 1 else ''}"
                                          + (f", core {cpu}" if cpu is not None else ""))
    lmp_key = lambda ranks, cpu: (f"LAMMPS pair granular, {ranks} MPI rank{'s' if ranks > 1 else ''}"
                                  + (f", core {cpu}" if cpu is not None else ""))
    rep_line_cost = []
    for rep in range(args.reps):
        # One repetition = every configuration once, back to back: the ratios compare runs made
        # within the same minute on a machine whose load changes.
        rep_line_cost.append(line_cost())
        for label, scene in (("dry", dry), ("wet", wet), ("dry explicit", dry_explicit)):
            for threads, cpu in [(1, c) for c in cores] + ([(2, None)] if label != "dry explicit" else []):
                t, r, nb, table = run_granframe(exe, scene, threads, work, cpu, " --force" if "explicit" in label else "")
                key = gf_key(label, threads, cpu)
                rows.setdefault(key, []).append(t)
                nbinfo[label] = nb or nbinfo.get(label)
                rss.setdefault(f"{label}, {threads}", []).append(r)
                if (label, threads) not in profile or t <= profile[(label, threads)][0]:
                    profile[(label, threads)] = (t, table)
        for ranks, cpu in [(1, c) for c in cores] + [(2, None)]:
            t, z = run_lammps(work, ranks, args.steps, 8000, cpu)
            rows.setdefault(lmp_key(ranks, cpu), []).append(t)
        print(f"bench: repetition {rep + 1}/{args.reps} done ({time.time() - t_start:.0f} s)", flush=True)
    lmp_ver = sh("lmp -h | head -3")[0].strip().splitlines()[-1] if shutil.which("lmp") else "?"
    gf_ver = sh(f"{exe} --version")[0].strip()
    m = {k: med(v) for k, v in rows.items()}
    # Ratios per repetition (runs of the same minute), then their median and range.
    def per_rep(a, b):
        return med([x / y for x, y in zip(rows[a], rows[b])])
    # Per core, then the target is judged on the less favourable core: granframe / LAMMPS and
    # wet / dry on the core where the ratio is higher, the speed-up against the faster core's
    # one-thread run (on the slower core it comes out higher).
    worst = lambda per_core, pick: pick(per_core.values(), key=lambda r: r[0])
    r_l1c = {c: per_rep(gf_key("dry", 1, c), lmp_key(1, c)) for c in cores}
    r_xc = {c: per_rep(gf_key("dry explicit", 1, c), lmp_key(1, c)) for c in cores}
    r_sc = {c: per_rep(gf_key("dry", 1, c), gf_key("dry", 2, None)) for c in cores}
    r_swc = {c: per_rep(gf_key("wet", 1, c), gf_key("wet", 2, None)) for c in cores}
    r_wc = {c: per_rep(gf_key("wet", 1, c), gf_key("dry", 1, c)) for c in cores}
    r_l1, r_s, r_sw, r_w = worst(r_l1c, max), worst(r_sc, min), worst(r_swc, min), worst(r_wc, max)
    r_x = worst(r_xc, max)
    r_l2 = per_rep(gf_key("dry", 2, None), lmp_key(2, None))
    r_w2 = per_rep(gf_key("wet", 2, None), gf_key("dry", 2, None))
    fast = min(cores, key=lambda c: m[gf_key("dry", 1, c)][0])  # the faster core (dry, one thread)
    scaling = []
    if args.scaling:
        for k in range(0, args.max_k + 1):
            pk = os.path.join(work, f"packing_{k}.txt")
            src = os.path.join(work, "packing8000.txt")
            made = small_packing(exe, src, pk, work) if k == 0 else tile_packing(src, pk, k)
            if made is None:
                print("bench: no h5py for this interpreter (use /usr/bin/python3): N-scaling starts at 8000")
                continue
            n, nlo, nhi = made
            steps = max(20, int(args.steps * 8000 / n))
            sc = granframe_scene(work, pk, nlo, nhi, steps)
            # On each core, the faster kept: one run per N is exposed to a slow spell of the core.
            # LAMMPS the same way, on the same tiling: how both codes' costs grow with N.
            runs = [run_granframe(exe, sc, 1, work, c) for c in cores]
            t, r, nb, table = min(runs, key=lambda x: x[0])
            data = os.path.join(work, f"packing_{k}.data")
            sh(f"sh txt2data.sh {pk} > {data}", cwd=work)
            tl = min(run_lammps(work, 1, steps, n, c, data)[0] for c in cores)
            scaling.append((n, steps, t, r, nb, tl, table))
            os.remove(pk)
            os.remove(data)
            print(f"bench: N = {n}: {t:.3g} s per particle-step (LAMMPS {tl:.3g}), peak RSS {r} kB "
                  f"({time.time() - t_start:.0f} s)", flush=True)
    # Where the growth is: each part's time per particle-step at each N (the kept run's
    # timer table), and the largest N's whole table.
    parts = [("geometry", "(kernel) contact geometry"), ("assembly", "(kernel) force assembly"),
             ("contact laws", "(kernel) contact laws"), ("integrator", "velocity_verlet")]
    def part_ns(table, n):
        got, total = {}, 0.0
        for l in table.splitlines():
            mm = re.match(r"\s*[0-9.]+ %\s+[0-9.e+-]+ s\s+([0-9.e+-]+) us/step\s+(.*)$", l)
            if mm:
                # The contact model's row names its laws after a colon: matched by its prefix.
                name = mm.group(2).strip().split(":")[0]
                got[name] = got.get(name, 0.0) + float(mm.group(1)) * 1e3 / n
                total += float(mm.group(1)) * 1e3 / n
        named = [got.get(name, 0.0) for _, name in parts]
        return named + [total - sum(named)]
    per = {sc[0]: part_ns(sc[6], sc[0]) for sc in scaling if sc[6]}
    lines_after = line_cost()
    load = os.getloadavg()
    cpu = platform.processor() or platform.machine()
    try:
        cpu = next(l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name"))
    except (OSError, StopIteration):
        pass
    ok = lambda v, target, below=True: "met" if (v <= target if below else v >= target) else "**not met**"
    lines = ["# Peer benchmark results", "",
             f"Produced by `/usr/bin/python3 bench/run_bench.py --steps {args.steps} --reps {args.reps}"
             f"{' --scaling --max-k ' + str(args.max_k) if args.scaling else ''}` on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} "
             f"in {time.time() - t_start:.0f} s; machine: {cpu}, {os.cpu_count()} cores, {platform.platform()}; "
             f"load average at the start {load_start:.1f}, at the end {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} (1 / 5 / 15 min"
             + ("; the benchmark's own runs make about 1: the machine was otherwise quiet" if load_start < 0.5 * (os.cpu_count() or 1)
                else ": other jobs share the cores, so absolute times are slowed") + "; the ratios compare runs made back to back).", "",
             f"- granframe: `{gf_ver}`, `{os.path.relpath(exe, ROOT)} run SCENE --threads N` (scenes: bench/dry_periodic_8000.yaml, "
             f"bench/wet_periodic_8000.yaml, {args.steps} steps); time = the run's own measured step-loop time (end-of-run timer "
             "table; set-up, with the first neighbour build and the first force evaluation, excluded: docs/output.md).",
             f"- LAMMPS: {lmp_ver} (Debian `lammps`), `lmp -in bench/peer/lammps_bench.in -var nsteps {args.steps}` "
             "(and `mpirun -np 2`); time = LAMMPS's \"Loop time\".",
             "- Same packing (shared/bench/packing8000.txt), periodic, dt = 1e-6 s, from rest, skin 1e-4 m, kn = 1000 N/m, "
             "alpha_n = 0.8, gamma_t = 1 N s/m, mu = 0.4; wet: capillary/richefeu kappa = 0.4 N/m, liquid/homogeneous w = 0.007.",
             f"- {args.reps} repetitions; each repetition runs every configuration once, back to back. "
             f"OMP_WAIT_POLICY={args.wait_policy} for granframe (chosen from the load average at the start unless given; "
             "bench/HISTORY.md: spinning threads on a loaded machine, or passive wake-ups on a quiet one, cost the "
             "2-thread runs dearly).", "",
             "| run | s per particle-step (median) | min | max |", "|---|---|---|---|"]
    for k, (md, mn, mx) in m.items():
        lines.append(f"| {k} | {md:.3g} | {mn:.3g} | {mx:.3g} |")
    if lines_before and lines_after:
        lines += ["", "Cost of sharing between the two cores, before / after the runs (bench/omp_loop.cpp, 2 threads, on "
                  f"granframe's OpenMP runtime, {os.path.basename(runtime) if runtime else 'the compiler default'}): an "
                  f"8000-sphere integrator update {lines_before[0]:.1f} / {lines_after[0]:.1f} us alone, "
                  f"{lines_before[1]:.1f} / {lines_after[1]:.1f} us after the other thread read its spheres; a barrier "
                  f"{lines_before[2]:.2f} / {lines_after[2]:.2f} us, an empty parallel region {lines_before[3]:.2f} / "
                  f"{lines_after[3]:.2f} us. On this VM the second figure is about 12 us in some "
                  "quarter hours and about 40 us in others (bench/HISTORY.md, fifth round); the 2-thread runs follow it."]
        if all(rep_line_cost):
            lines += ["", f"Per repetition, that figure at its start and the dry 2-thread speed-up against core {fast}'s "
                      "one-thread run: "
                      + "; ".join(f"{c[1]:.0f} us, {a / b:.2f}" for c, a, b in
                                  zip(rep_line_cost, rows[gf_key("dry", 1, fast)], rows[gf_key("dry", 2, None)])) + "."]
    if probe:
        lines += ["", f"One core's memory (bench/memory_probe.cpp, core {cores[0]}, before the runs): streaming reads "
                  f"{probe[0]:.1f} GB/s, read-modify-write {probe[1]:.1f} GB/s (24 bytes a double), dependent reads at "
                  f"random {probe[2]:.0f} ns over 512 MB and {probe[3]:.1f} ns over 4 MB."]
    if len(cores) == 2:
        a, b = cores
        ga, gb = m[gf_key("dry", 1, a)][0], m[gf_key("dry", 1, b)][0]
        la, lb = m[lmp_key(1, a)][0], m[lmp_key(1, b)][0]
        lines += ["", f"The two cores, one-core runs (medians): granframe dry {ga:.3g} on core {a}, {gb:.3g} on core {b} "
                  f"(core {b} / core {a} = {gb / ga:.2f}); LAMMPS 1 rank {la:.3g} and {lb:.3g} ({lb / la:.2f}). A ratio "
                  "between the two codes compares runs on the same core; the speed-up to 2 threads is quoted against each "
                  "core's one-thread run, and judged against the faster one (bench/HISTORY.md, sixth round)."]
    per_core = lambda d: ", ".join(f"core {c}: {d[c][0]:.2f}" for c in cores)
    lines += ["", "Ratios: median over the repetitions of the ratio within a repetition (min - max); for the one-thread "
              "ratios, the less favourable core's (both cores' medians in the last column).", "",
              "| ratio | median | min - max | target | | per core |", "|---|---|---|---|---|---|",
              f"| granframe dry 1 thread / LAMMPS 1 rank | {r_l1[0]:.2f} | {r_l1[1]:.2f} - {r_l1[2]:.2f} | <= 0.5 | {ok(r_l1[0], 0.5)} | {per_core(r_l1c)} |",
              f"| granframe dry 2 threads / LAMMPS 2 ranks | {r_l2[0]:.2f} | {r_l2[1]:.2f} - {r_l2[2]:.2f} | <= 0.5 | {ok(r_l2[0], 0.5)} | |",
              f"| granframe dry speed-up 1 -> 2 threads | {r_s[0]:.2f} | {r_s[1]:.2f} - {r_s[2]:.2f} | >= 1.8 | {ok(r_s[0], 1.8, False)} | {per_core(r_sc)} |",
              f"| granframe wet speed-up 1 -> 2 threads | {r_sw[0]:.2f} | {r_sw[1]:.2f} - {r_sw[2]:.2f} | >= 1.8 | {ok(r_sw[0], 1.8, False)} | {per_core(r_swc)} |",
              f"| granframe wet / dry, 1 thread | {r_w[0]:.2f} | {r_w[1]:.2f} - {r_w[2]:.2f} | <= 1.5 | {ok(r_w[0], 1.5)} | {per_core(r_wc)} |",
              f"| granframe wet / dry, 2 threads | {r_w2[0]:.2f} | {r_w2[1]:.2f} - {r_w2[2]:.2f} | <= 1.5 | {ok(r_w2[0], 1.5)} | |",
              f"| granframe dry 1 thread with the peer's arithmetic (viscous_update: explicit) / LAMMPS 1 rank | {r_x[0]:.2f} | "
              f"{r_x[1]:.2f} - {r_x[2]:.2f} | (information) | | {per_core(r_xc)} |",
              "", "The targets are judged on granframe's default, `viscous_update: relaxed`, which takes the viscous "
              "friction implicitly in the sliding velocity and so needs each sphere's count of frictional contacts and a "
              "three-column history per contact; the last row runs the law as LAMMPS does (the printed law, past its stability bound at this dt: "
              "docs/laws.md)."]
    # What limits a target that is not met (the analysis behind it: bench/HISTORY.md).
    limits = []
    if r_l1[0] > 0.5:
        limits.append("- **granframe vs LAMMPS, 1 thread**: granframe makes three passes per step over the contact table "
                      "(geometry; the contact model's pass, in which every law of the stack works on each block of rows "
                      "in turn and which sets the force columns; the force scatter, which also lists the contact "
                      "events), where LAMMPS's "
                      "`pair granular` makes one fused pass over its neighbour list. At AVX-512 the geometry and the "
                      "scatter take eight rows at a time in registers (ninth round), the square roots and divisions run "
                      "vectorised at every level (simd.hpp: the same bits at every level), the friction's contact counts "
                      "are kept from step to step; what is left is the passes' memory traffic (about 400 bytes of "
                      "columns read or written per row and step, counted from the columns each pass touches) and the friction's two square roots and three divisions "
                      "per row. Measured against the other candidates (bench/HISTORY.md): running every pass chunk "
                      "by chunk so that the columns stay in L2, or packing each sphere's position, velocity, spin and "
                      "radius into one record, did not help (fourth round); nor did the friction over every row, its "
                      "staging by vector gathers, or the integrator in registers (ninth round). The last ratio row "
                      "shows what the default friction's stabilisation costs against the peer's arithmetic.")
    if r_l2[0] > 0.5:
        lmp_speedup = min(m[lmp_key(1, c)][0] for c in cores) / m[lmp_key(2, None)][0]
        limits.append("- **granframe vs LAMMPS, 2 threads**: bound by the speed-up from 1 to 2 threads (next item): "
                      "the ratio is the one-thread ratio times LAMMPS's speed-up over granframe's. LAMMPS's two MPI "
                      f"ranks share no memory and run {lmp_speedup:.2f} x faster than its one rank here (medians), "
                      f"granframe's two threads {r_s[0]:.2f} x faster than its one.")
    if r_s[0] < 1.8 or r_sw[0] < 1.8:
        if load_start < 0.5 * (os.cpu_count() or 1):
            limits.append("- **2 threads**: every loop is parallel and follows one split of the spheres and of the pair "
                          "rows (each thread owns a share of the spheres and the rows whose sphere i it owns); the other "
                          "shares' spheres reach a thread only as packed ghost copies, and the forces of the rows that "
                          "name them as packed hand-overs, so the results stay bit-identical for any thread count "
                          "(tests/unit/test_thread_determinism.cpp). What is left on this VM: a cache line that moves "
                          "between the two cores is dear (bench/omp_loop.cpp, above: a barrier and an empty parallel region "
                          "cost a microsecond or so, about half of what GCC's libgomp, which granframe linked "
                          "before the eleventh round, takes), a step has about 12 parallel "
                          "regions, and the two cores' cost of shared lines changes from minute to minute (2-thread "
                          "speed-ups of 1.6-1.7 and of 1.1-1.3 for the same binary within the same quarter hour, "
                          "bench/HISTORY.md): the profile below, 2 threads, shows where. MPI ranks (LAMMPS) share no "
                          "lines; granframe's threads still share the ghost and hand-over buffers. And the two cores need not be equally fast (the "
                          "one-core runs above, per core): with equal shares the slower core sets the pace, which "
                          "bounds the speed-up against the faster core's one-thread run; moving the share boundaries "
                          "to even out the threads' geometry times did not help (bench/HISTORY.md, sixth round). "
                          "Timed per thread (tenth round), each thread's geometry rows cost about 1.6 x a one-thread "
                          "run's per row, on both cores, while two one-thread runs side by side on the two cores do "
                          "not slow each other, and the geometry's 2-thread code run on one core costs only 8 % more than its "
                          "one-thread code: the loss comes with the two threads running at once, which points at what "
                          "they share (ghost records and hand-overs written by one core and read by the other in the "
                          "same step; prefetching the ghost records took 5 % off the geometry) rather than at the cores' "
                          "caches or memory; without hardware counters the VM does not say more.")
        else:
            limits.append("- **2 threads**: every per-contact and per-particle loop is parallel (bit-identical for any "
                          "thread count: tests/unit/test_thread_determinism.cpp), but on this 2-core machine shared with "
                          "other jobs (load average above) the two threads rarely run at once and each of the ~12 "
                          "parallel loops of a step ends in a barrier waiting for the descheduled one. Rerun on a quiet "
                          "machine (bench/HISTORY.md has a quiet-machine analysis).")
    if r_w[0] > 1.5:
        def row_us(table, name):  # a timer-table row's us per step (0 if absent); a prefix of its name
            mm = re.search(r"([0-9.e+-]+) us/step\s+" + re.escape(name) + r".*$", table, flags=re.M)
            return float(mm.group(1)) if mm else 0.0
        def step_us(table):
            return sum(float(x) for x in re.findall(r"([0-9.e+-]+) us/step", table))
        dry_t, wet_t = profile[("dry", 1)][1], profile[("wet", 1)][1]
        # The capillary law's share: the contact model's pass wet less the same pass dry.
        cap = row_us(wet_t, "(kernel) contact laws") - row_us(dry_t, "(kernel) contact laws")
        nbr = row_us(wet_t, "(kernel) neighbour check and rebuild") - row_us(dry_t, "(kernel) neighbour check and rebuild")
        builds = f"{nbinfo['wet'][0]} builds against {nbinfo['dry'][0]}" if nbinfo.get("wet") and nbinfo.get("dry") else "more builds"
        limits.append("- **wet / dry**: the wet packing has 30 % more candidate pairs and 60 % more interacting pairs than the "
                      "dry one, which every pass pays for (geometry, friction, assembly: each costs the same per row wet "
                      "and dry), and that alone makes the wet step about 1.3 x the dry one; the capillary law adds "
                      f"{cap:.0f} us a step, {100 * cap / step_us(dry_t):.0f} % of the dry step (the profiles below, 1 "
                      "thread: an exponential per step for each bridge across a gap, eight at a time at AVX-512: twelfth "
                      "round; the selection of the open bridges among every row), the neighbour check and rebuilds "
                      f"{nbr:.0f} us a step more than dry (the wet packing closes up: {builds}, each a 1.6 ms "
                      "search and a 2.2 ms table merge: timed one-off, bench/HISTORY.md, eleventh round). Each "
                      "round's gains on the dry step raise the ratio unless the wet step gains as much: the thirteenth "
                      "round's scatter saving a read of fn_cohesion, which the capillary law writes, applies to the dry "
                      "step only; the driver's median of this ratio has been 1.45-1.50 since the twelfth round "
                      "(bench/HISTORY.md).")
    if scaling and max(s[2] for s in scaling) / min(s[2] for s in scaling) > 1.3:
        tls = [s[5] for s in scaling]
        n_big, _, t_big, _, nb_big, tl_big, _ = scaling[-1]
        s8 = next(s for s in scaling if s[0] == 8000)
        rows_big = float(nb_big[2]) / 2 * n_big if nb_big else 3.77 * n_big
        # Bytes a step moves, counted from the arrays each pass touches (bench/HISTORY.md): per
        # pair row the contact columns, per sphere the integrator's arrays.
        rate = (400 * rows_big + 370 * n_big) / (t_big * n_big) / 1e9
        probe_text = (f"bench/memory_probe.cpp on the first core: {probe[0]:.0f} GB/s streaming reads, {probe[1]:.0f} GB/s "
                      f"read-modify-write; a read at random {probe[2]:.0f} ns over 512 MB, {probe[3]:.0f} ns over 4 MB"
                      if probe else "bench/memory_probe.cpp did not build")
        growth = ""
        if 8000 in per and n_big in per:
            g = [b / a if a > 0 else 0.0 for a, b in zip(per[8000], per[n_big])]
            growth = (f" Per part (the table below the N-scaling table), from N = 8000 to {n_big}: the geometry "
                      f"{g[0]:.1f} x, the assembly {g[1]:.1f} x, the friction {g[2]:.1f} x, the integrator {g[3]:.1f} x; the "
                      "integrator is one streaming pass over the spheres' arrays, so its growth is what leaving the caches "
                      "costs a pass that reads nothing at random; the pair passes grow more.")
        limits.append("- **N-scaling**: the step is fast while its working set (about 1 kB per sphere) fits the caches: "
                      f"at N = 8000 granframe takes {s8[2] / s8[5]:.2f} x LAMMPS's time. Beyond, every pass streams its "
                      f"columns from memory: at N = {n_big} a step moves about {rate:.0f} GB/s (counted: ~400 bytes of "
                      "columns per pair row, ~370 per sphere for the integrator), against what one core streams ("
                      f"{probe_text}).{growth} Reading sphere j at random had cost the geometry most of its growth; "
                      "since the thirteenth round its AVX-512 loop asks for each row's sphere j two groups of rows ahead "
                      "(-28 % at 216 000 spheres), and what is left of j's cost is small beside the streams: at 216 000 "
                      "spheres the geometry took 0.61 s over 74 steps with j prefetched, 0.48 s with every row's j "
                      "replaced by i + 1000 (one more sequential stream; physics wrong, timing only) and 0.37 s with "
                      "i + 1 (j's lines those of i) (bench/HISTORY.md, thirteenth round). What would flatten the "
                      "curve further is fewer bytes per step: passes fused (the geometry into the friction law, the "
                      "friction law into the scatter), which changes the contract between the kernel and the laws, "
                      "or chunked execution, which the friction law's per-sphere contact count stands in the way of. "
                      "Tried and not kept: prefetching only the rows whose j lies far from i, prefetching the output "
                      "lines for writing, huge pages (each within 2 %), non-temporal stores of the geometry's columns, "
                      "one packed record per sphere for the geometry (both slower), the Hilbert order instead of the "
                      "Morton order (within 5 %), chunked passes before the AVX-512 loops (no gain). LAMMPS on the same "
                      f"packings and cores grows by {max(tls) / min(tls):.2f} x over the same range: leaving the caches "
                      f"costs both codes; granframe takes {t_big / tl_big:.2f} x LAMMPS's time at N = {n_big}.")
    if len(scaling) >= 2 and 1024 * (scaling[-1][3] - scaling[-2][3]) / (scaling[-1][0] - scaling[-2][0]) > 1000:
        limits.append("- **memory**: the contact table is about 70 % of it (3.8 candidate pairs per sphere, each with keys, "
                      "indices, shift, gap, reduced mass, normal, relative velocity, three force columns, flags and the "
                      "friction column).")
    if limits:
        lines += ["", "## Targets not met: what limits them", ""] + limits
    for label in ("dry", "wet"):
        nb = nbinfo.get(label)
        if nb:
            lines += ["", f"granframe {label}: neighbour search over the run: {nb[0]} builds, {nb[1]} candidate pairs "
                      f"({nb[2]} per particle), {nb[3]} interacting pairs at the end "
                      f"({2 * int(nb[3]) / 8000:.2f} contacts per particle). Peak RSS (8000 spheres, whole process, 1 thread): "
                      f"{statistics.median(rss[f'{label}, 1'])} kB."]
    for label in ("dry", "wet"):
        for threads in (1, 2):
            if (label, threads) in profile:
                lines += ["", f"Profile, granframe {label}, {threads} thread{'s' if threads > 1 else ''} (the run's timer table, "
                          "fastest run):", "", "```", profile[(label, threads)][1], "```"]
    if scaling:
        lines += ["", "## N-scaling (dry, 1 thread)", "",
                  "Periodic k x k x k tilings of the packing (same density, same contacts per particle)"
                  + (f", and below them its corner cube of half the side, {scaling[0][0]} spheres, made periodic and "
                     "relaxed by 20 000 steps of the dry law (bench/run_bench.py: small_packing)"
                     if scaling[0][0] < 8000 else "") + "; steps = "
                  f"max(20, {args.steps} x 8000 / N); one run pinned on each core, the faster kept.", "",
                  "| N | steps | s per particle-step | vs N = 8000 | LAMMPS 1 rank | LAMMPS vs N = 8000 | granframe / LAMMPS "
                  "| peak RSS (kB) | RSS per particle (B) | candidate pairs per particle |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        t0, tl0 = next((s[2], s[5]) for s in scaling if s[0] == 8000)
        for n, steps, t, r, nb, tl, _ in scaling:
            lines.append(f"| {n} | {steps} | {t:.3g} | {t / t0:.2f} | {tl:.3g} | {tl / tl0:.2f} | {t / tl:.2f} | {r} | "
                         f"{1024 * r / n:.0f} | {nb[2] if nb else '?'} |")
        ts = [s[2] for s in scaling]
        tls = [s[5] for s in scaling]
        lines += ["", f"Spread of the time per particle-step over N: max/min = {max(ts) / min(ts):.2f} (target: flat within 30 %, "
                  f"i.e. <= 1.3: {ok(max(ts) / min(ts), 1.3)}); LAMMPS on the same tilings and cores: {max(tls) / min(tls):.2f}."]
        if len(scaling) >= 2:
            (n1, _, _, r1, _, _, _), (n2, _, _, r2, _, _, _) = scaling[-2], scaling[-1]
            lines += [f"Memory per particle, from the growth of the peak RSS between the two largest N (fixed costs cancel): "
                      f"{1024 * (r2 - r1) / (n2 - n1):.0f} B per particle, contacts included (aim: <= 1 kB)."]
        if 8000 in per and len(per) >= 2:
            lines += ["", "Each part's time per particle-step (ns; the kept run's timer table) and its growth against N = 8000:", "",
                      "| N | " + " | ".join(label for label, _ in parts) + " | the rest |",
                      "|---|" + "---|" * (len(parts) + 1)]
            for n, v in per.items():
                lines.append(f"| {n} | " + " | ".join(f"{x:.1f} ({x / b:.2f} x)" if b > 0 else f"{x:.1f}"
                                                      for x, b in zip(v, per[8000])) + " |")
            n_big, table_big = scaling[-1][0], scaling[-1][6]
            lines += ["", f"Profile at N = {n_big} (the kept run's timer table):", "", "```", table_big, "```"]
        try:
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
            fig, ax = plt.subplots(figsize=(5, 3.5))
            ax.semilogx([s[0] for s in scaling], ts, "o-", label="granframe, 1 thread")
            ax.semilogx([s[0] for s in scaling], tls, "s--", color="gray", label="LAMMPS pair granular, 1 rank")
            ax.set_ylim(0, max(max(ts), max(tls)) * 1.2)
            ax.set_xlabel("number of spheres N")
            ax.set_ylabel("s per particle-step")
            ax.set_title("dry paper law, periodic packing")
            ax.legend(fontsize=8)
            fig.tight_layout()
            fig.savefig(os.path.join(HERE, "scaling.png"), dpi=120)
            lines += ["", "![time per particle-step against N](scaling.png)"]
        except ImportError:
            lines += ["", "(matplotlib not available to this interpreter: no plot; use /usr/bin/python3)"]
    # Sections measured by other commands (each names its own) are kept as they are.
    results = os.path.join(HERE, "RESULTS.md")
    kept = ""
    if os.path.exists(results):
        old = open(results).read()
        at = old.find("\n" + KEPT_HEADING)
        kept = old[at:] if at >= 0 else ""
    open(results, "w").write("\n".join(lines) + "\n" + kept)
    print("\n".join(lines))
    shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
