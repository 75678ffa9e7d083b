#!/usr/bin/env python3
"""The out-of-tree plugin path, end to end: runs the commands of docs/writing-a-plugin.md.

    test_install.py --build BUILD_DIR --source SOURCE_DIR --cxx COMPILER

Installs granframe from BUILD_DIR into a temporary prefix, copies tools/plugin_template out of
the tree, builds it against the installed package and runs its tests (the force between two
spheres and their motion against the template's law), installs the plugin into a user prefix
and runs its scene through GRANFRAME_PLUGIN_PATH. Every ```sh block of the walk-through is run
verbatim, and every ```cpp/```cmake/```yaml block must be an excerpt of the template, so the
page cannot drift from what works. Then: nothing installed points into the build tree, each
library is loaded from where it should be, and a moved prefix still works. Standard library only.
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)


def run(cmd, env, cwd, what):
    """Runs cmd (a list, or a bash script as a string); stops the test with its output if it fails."""
    if isinstance(cmd, str):
        cmd = ["bash", "-euo", "pipefail", "-c", cmd]
    p = subprocess.run(cmd, env=env, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       universal_newlines=True)
    if p.returncode != 0:
        print(p.stdout)
        print("FAIL {} (exit {})".format(what, p.returncode))
        sys.exit(1)
    return p.stdout


def fenced_blocks(markdown):
    """(info string, text) of every fenced code block."""
    return [(m.group(1), m.group(2)) for m in re.finditer(r"^```(\w*)\n(.*?)^```$", markdown, re.M | re.S)]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", required=True)
    ap.add_argument("--source", required=True)
    ap.add_argument("--cxx", required=True, help="the compiler granframe was built with")
    args = ap.parse_args()
    build = os.path.realpath(args.build)
    source = os.path.realpath(args.source)
    started = time.time()

    doc_path = os.path.join(source, "docs", "writing-a-plugin.md")
    with open(doc_path, encoding="utf-8") as f:
        blocks = fenced_blocks(f.read())
    template = os.path.join(source, "tools", "plugin_template")
    template_text = {}
    for root, _, files in os.walk(template):
        for name in files:
            with open(os.path.join(root, name), encoding="utf-8") as f:
                template_text[os.path.relpath(os.path.join(root, name), template)] = f.read()
    for info, text in blocks:
        if info in ("cpp", "cmake", "yaml"):
            first = text.strip().splitlines()[0]
            check(any(text in t for t in template_text.values()),
                  "docs/writing-a-plugin.md ```{} block starting '{}' is an excerpt of tools/plugin_template".format(
                      info, first[:60]))
    script = "\n".join(text for info, text in blocks if info == "sh")
    check(script.count("\n") >= 8, "the walk-through has its commands (```sh blocks)")

    work = tempfile.mkdtemp(prefix="granframe-install-test-")
    try:
        # A granframe source folder as the reader has it: build/ and tools/ (links to the real ones).
        checkout = os.path.join(work, "granframe")
        home = os.path.join(work, "home")
        os.makedirs(checkout)
        os.makedirs(home)
        os.symlink(build, os.path.join(checkout, "build"))
        os.symlink(os.path.join(source, "tools"), os.path.join(checkout, "tools"))
        env = dict(os.environ)
        env.pop("GRANFRAME_PLUGIN_PATH", None)
        env.pop("CMAKE_PREFIX_PATH", None)
        env.update(HOME=home, CXX=args.cxx, CMAKE_BUILD_PARALLEL_LEVEL="2")

        print("--- the walk-through's commands, in", checkout, flush=True)
        out = run("set -x\n" + script, env, checkout, "the commands of docs/writing-a-plugin.md")
        print(out[-3000:], flush=True)
        check("all checks passed" in out, "check_pair passes on the run with the installed plugin")

        prefix = os.path.join(home, "granframe")
        user_plugins = os.path.join(home, ".local", "lib", "granframe", "plugins")
        exe = os.path.join(prefix, "bin", "granframe")
        for rel in ["bin/granframe", "include/granframe/plugin.hpp", "include/granframe/version.hpp",
                    "lib/cmake/granframe/granframeConfig.cmake", "lib/cmake/granframe/GranframePlugin.cmake",
                    "lib/granframe/plugins/libgranframe_capillary.so",
                    "lib/granframe/plugins/libgranframe_capillary.types"]:
            check(os.path.exists(os.path.join(prefix, rel)), "installed " + rel)
        check(os.path.exists(os.path.join(user_plugins, "libgranframe_bridges.types")),
              "the template's plugin and manifest are installed in the user prefix")

        # Nothing installed may lean on the build tree (it could be deleted, or not be there).
        leaks = []
        needle = build.encode()
        for root, _, files in os.walk(prefix):
            for name in files:
                with open(os.path.join(root, name), "rb") as f:
                    if needle in f.read():
                        leaks.append(os.path.relpath(os.path.join(root, name), prefix))
        check(not leaks, "no installed file names the build tree {}{}".format(build, (": " + ", ".join(leaks)) if leaks else ""))

        # Each library from the right place: granframe's from its prefix, the template's from the user path.
        def loaded_from(executable, prefix_dir):
            scene = os.path.join(home, "mylaw", "scenes", "pair.yaml")
            run_env = dict(env, GRANFRAME_PLUGIN_PATH=user_plugins)
            log = run([executable, "run", scene, "-o", os.path.join(work, "out-verbose"), "--verbose", "--quiet"],
                      run_env, work, "granframe run --verbose from " + prefix_dir)
            paths = dict(re.findall(r"^\[debug\]\s+(\w+) \S+ \((.*)\)$", log, re.M))
            return paths

        paths = loaded_from(exe, prefix)
        check(paths.get("bridges", "").startswith(user_plugins + os.sep),
              "bridges loaded from GRANFRAME_PLUGIN_PATH: " + paths.get("bridges", "(not loaded)"))
        for lib in ("contact", "liquid", "integrators", "output"):
            check(paths.get(lib, "").startswith(os.path.join(prefix, "lib", "granframe", "plugins") + os.sep),
                  "{} loaded from the installed prefix: {}".format(lib, paths.get(lib, "(not loaded)")))

        # A moved installation still finds its plugins (relative paths only).
        moved = prefix + "-moved"
        shutil.move(prefix, moved)
        listing = run([os.path.join(moved, "bin", "granframe"), "plugins"], env, work, "moved granframe plugins")
        check("capillary/richefeu" in listing and "velocity_verlet" in listing,
              "a moved prefix still lists its own plugins")
        paths = loaded_from(os.path.join(moved, "bin", "granframe"), moved)
        check(paths.get("contact", "").startswith(moved + os.sep),
              "a moved prefix loads its plugins from the new place: " + paths.get("contact", "(not loaded)"))
    finally:
        if failures:
            print("kept for inspection:", work)
        else:
            shutil.rmtree(work, ignore_errors=True)
    print("{:.1f} s".format(time.time() - started))
    if failures:
        print("{} check(s) failed".format(len(failures)))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
