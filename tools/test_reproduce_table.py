#!/usr/bin/env python3
"""The rules of tools/reproduce's paper-vs-granframe table, without any run: rows that hold by
construction or are derived from other rows are shown but never counted; "close" is within 1.5
times the agreement band; the document's header names the commit and whether the tree was dirty.
Standard library only (ctest: reproduction_table_rules).
"""
import importlib.machinery
import importlib.util
import os
import subprocess
import sys
import tempfile
import types
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))


def load_tool():
    loader = importlib.machinery.SourceFileLoader("reproduce", os.path.join(HERE, "reproduce"))
    spec = importlib.util.spec_from_loader("reproduce", loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


R = load_tool()


def write(path, text):
    with open(path, "w") as f:
        f.write(text)


def row(key, test):
    return R.Row(key, "pm ~ 0", key, "paper", "value", "±0.1", test)


def paper_results():
    """A results dict in which granframe measures exactly the paper's values (σ = 0)."""
    out = {}
    for key, _, _, paper, _, _ in R.QUANTITIES:
        if isinstance(paper, R.Unlike):
            out[key] = (paper.x + 1.0, 0.0, [])
        elif key == "u_peak1":
            out[key] = ((2, 3), None, [])
        elif isinstance(paper, (bool, tuple)):
            out[key] = (paper, None, [])
        else:
            out[key] = (float(paper), 0.0, [])
    return out


class NotCounted(unittest.TestCase):
    def test_the_rows_the_setup_guarantees_are_marked(self):
        # The cap of the capillary law, the pm ~ 0 definition and the 100 Pa servo target.
        for key in ("u_ft", "u_pm", "c_pm"):
            self.assertEqual(R.NOT_COUNTED[key][0], R.BY_CONSTRUCTION, key)
        self.assertEqual(R.NOT_COUNTED["u_zdiff"][0], R.DERIVED)
        # z is what the preparation is calibrated on (docs/protocol.md): matched, not predicted.
        self.assertEqual(R.NOT_COUNTED["u_z"][0], R.CALIBRATED)
        keys = {q[0] for q in R.QUANTITIES}
        self.assertTrue(set(R.NOT_COUNTED) <= keys, "NOT_COUNTED names a row that is not in the table")

    def test_excluded_rows_show_their_kind_and_are_not_counted(self):
        rows = [row("u_zp", "agrees"), row("c_zm", "differs"), row("u_ft", "agrees"), row("c_pm", "agrees"),
                row("u_zdiff", "differs")]
        self.assertEqual([r.verdict for r in rows], ["agrees", "differs", R.BY_CONSTRUCTION, R.BY_CONSTRUCTION,
                                                     R.DERIVED])
        n, left = R.counts(rows)
        self.assertEqual(n, {"agrees": 1, "differs": 1})
        self.assertEqual([r.key for r in left], ["u_ft", "c_pm", "u_zdiff"])
        line = R.counts_line(rows)
        self.assertTrue(line.startswith("1 of 2 rows agree, 0 close, 1 differ; 3 rows not counted: "), line)
        self.assertIn("2 by construction", line)
        self.assertIn("1 derived", line)
        # Every left-out row has its note.
        self.assertEqual(R.table_notes(rows).count("\n") + 1, 3)

    def test_a_perfect_table_counts_only_the_tested_rows(self):
        rows = R.table(paper_results())
        counted = [r for r in rows if r.counted]
        self.assertEqual(len(counted), len(R.QUANTITIES) - len(R.NOT_COUNTED))
        self.assertEqual({r.verdict for r in counted}, {"agrees"})
        for r in rows:
            if not r.counted:
                self.assertEqual(r.verdict, R.NOT_COUNTED[r.key][0])
                self.assertEqual(r.test, "agrees")   # what the numbers say is kept for the notes
        self.assertTrue(R.counts_line(rows).startswith("{0} of {0} rows agree, 0 close, 0 differ; {1} rows not "
                                                       "counted".format(len(counted), len(R.NOT_COUNTED))))


class CloseRule(unittest.TestCase):
    # paper 1.0, tolerance 0.1, sigma 0.05: the agreement band is 0.1 + 2 x 0.05 = 0.2.
    def verdict(self, value, paper=1.0):
        return R.verdict("x", paper, 0.1, value, 0.05)

    def test_close_is_within_one_and_a_half_bands(self):
        self.assertEqual(R.CLOSE_FACTOR, 1.5)
        self.assertEqual(self.verdict(1.2), "agrees")
        self.assertEqual(self.verdict(0.8), "agrees")
        self.assertEqual(self.verdict(1.29), "close")
        self.assertEqual(self.verdict(0.71), "close")
        self.assertEqual(self.verdict(1.31), "differs")
        self.assertEqual(self.verdict(1.39), "differs")   # close under the old rule (twice the band)

    def test_unlike_mirrors_the_rule(self):
        unlike = R.Unlike(1.0)
        self.assertEqual(self.verdict(1.21, unlike), "agrees")
        self.assertEqual(self.verdict(0.79, unlike), "agrees")
        self.assertEqual(self.verdict(1.15, unlike), "close")     # 0.15 x 1.5 > 0.2
        self.assertEqual(self.verdict(1.13, unlike), "differs")   # 0.13 x 1.5 < 0.2
        self.assertEqual(self.verdict(1.0, unlike), "differs")    # the old rule passed anything beyond 2 sigma

    def test_the_rule_is_stated(self):
        self.assertIn("1.5 × (tolerance + 2σ)", R.RULE)
        self.assertNotIn("twice", R.RULE)

    def test_not_measured(self):
        self.assertEqual(self.verdict(float("nan")), "not measured")
        self.assertEqual(self.verdict(None), "not measured")


class Header(unittest.TestCase):
    def git(self, repo, *args):
        return subprocess.run(["git", "-C", repo, "-c", "user.name=t", "-c", "user.email=t@example.org"] + list(args),
                              capture_output=True, text=True, check=True).stdout.strip()

    def header(self, repo, outputs=()):
        return R.header_line(types.SimpleNamespace(seeds=3), "reduced", [], outputs,
                             source=R.source_commit(repo, outputs))

    def test_names_the_commit_and_a_dirty_tree(self):
        with tempfile.TemporaryDirectory() as repo:
            self.git(repo, "init", "-q")
            os.makedirs(os.path.join(repo, "docs"))
            for name in ("source.txt", os.path.join("docs", "reproduction.md")):
                write(os.path.join(repo, name), "a\n")
            self.git(repo, "add", ".")
            self.git(repo, "commit", "-q", "-m", "first")
            sha = self.git(repo, "rev-parse", "--short=12", "HEAD")
            doc = os.path.join(repo, "docs", "reproduction.md")
            clean = self.header(repo, (doc,))
            self.assertIn("commit {}".format(sha), clean)
            self.assertNotIn("uncommitted", clean)
            # Rewriting the document is what the tool does: the tree stays clean.
            write(doc, "b\n")
            self.assertNotIn("uncommitted", self.header(repo, (doc,)))
            # Nor does any other change under docs/ (what the tools write): it changes no run.
            write(os.path.join(repo, "docs", "figure.txt"), "b\n")
            self.assertNotIn("uncommitted", self.header(repo))
            write(os.path.join(repo, "source.txt"), "b\n")
            self.assertIn("commit {} (with uncommitted changes)".format(sha), self.header(repo, (doc,)))

    def test_names_the_runs_commit_when_it_differs(self):
        args = types.SimpleNamespace(seeds=3)
        records = [{"commit": "0123456789ab", "dirty": False}]
        text = R.header_line(args, "full", records, (), source=("ba9876543210", False))
        self.assertIn("from commit ba9876543210", text)
        self.assertIn("runs were made from commit 0123456789ab", text)
        same = R.header_line(args, "full", records, (), source=("0123456789ab", False))
        self.assertIn("the runs were made from the same commit", same)
        old = R.header_line(args, "full", [{"exit": 0}], (), source=("0123456789ab", False))
        self.assertIn("the runs did not record their commit", old)

    def test_this_checkout(self):
        sha = subprocess.run(["git", "-C", HERE, "rev-parse", "--short=12", "HEAD"], capture_output=True,
                             text=True).stdout.strip()
        if not sha:
            self.skipTest("not a git checkout")
        self.assertIn("commit " + sha, R.header_line(types.SimpleNamespace(seeds=3), "full", [], ()))


if __name__ == "__main__":
    sys.exit(unittest.main())
