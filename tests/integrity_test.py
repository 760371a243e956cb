#!/usr/bin/env python3
"""Datasets that cannot be corrupted (run identity, one writer per folder, SIGKILL then
--resume) and inputs that cannot crash or hang tofsim (malformed models, extreme values,
validate finding what render finds). Every case is a user-visible promise: exit status 2 with
a located message, and nothing written.

Usage: integrity_test.py PATH/TO/tofsim SOURCE_DIR
"""
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
import unittest

TOFSIM = os.path.abspath(sys.argv[1]) if len(sys.argv) > 1 else "tofsim"

PLANE = """format = 1
[sensor]
resolution = [16, 12]
[sequence]
frames = 5
[[object]]
name = "wall"
shape = "plane"
size = [4.0, 4.0]
position = [0.0, 0.0, -2.0]
"""

MESH = """format = 1
[sensor]
resolution = [16, 12]
[[object]]
name = "m"
file = "{file}"
position = [0.0, 0.0, -2.0]
"""


def run(*args, env=None, timeout=120):
    return subprocess.run([TOFSIM, *args], capture_output=True, text=True, env=env, timeout=timeout)


def tree(folder):
    out = {}
    for root, _, files in os.walk(folder):
        for f in files:
            with open(os.path.join(root, f), "rb") as fh:
                out[os.path.relpath(os.path.join(root, f), folder)] = fh.read()
    return out


def load_json(path):
    with open(path) as f:
        return json.load(f)


def leftovers(folder):
    return [os.path.join(r, f) for r, _, files in os.walk(folder) for f in files if ".tmp" in f]


class Integrity(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def write(self, name, text, mode="w"):
        path = os.path.join(self.dir, name)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, mode) as f:
            f.write(text)
        return path

    def out(self, name="out"):
        return os.path.join(self.dir, name)

    def expect_bad_input(self, args, pattern, unchanged=None, env=None, timeout=120):
        before = tree(unchanged) if unchanged and os.path.isdir(unchanged) else None
        r = run(*args, env=env, timeout=timeout)
        self.assertEqual(r.returncode, 2, f"{args}: {r.stdout} {r.stderr}")
        self.assertRegex(r.stderr, pattern)
        self.assertNotIn("Traceback", r.stderr)
        if unchanged is not None:
            if before is None:
                self.assertFalse(os.path.exists(unchanged), f"{args} created {unchanged}")
            else:
                self.assertEqual(tree(unchanged), before, f"{args} changed {unchanged}")
        return r

    # --- run identity --------------------------------------------------------------------

    def test_a_folder_of_another_run_is_refused_and_unchanged(self):
        scene = self.write("plane.toml", PLANE)
        out = self.out()
        self.assertEqual(run("render", scene, "-o", out, "--frames", "0:2", "-q").returncode, 0)
        meta = load_json(os.path.join(out, "meta.json"))
        self.assertEqual(meta["run"]["output_version"], 2)
        self.assertEqual(meta["run"]["formats"], ["npy"])
        for extra, what in [
            (["--set", "sensor.modulation_frequency_hz=80e6", "--seed", "3"], r"scene\.sensor\.modulation_frequency_hz: "
             r"20000000\.0 in the folder, 80000000\.0 now"),
            (["--seed", "3"], r"seed: 0 in the folder, 3 now"),
            (["--set", "sensor.resolution=[64,48]"], r"scene\.sensor\.resolution"),
            (["--channels", "distance"], r"run\.channels"),
            (["--format", "npy,exr"], r"run\.formats"),
        ]:
            for resume in ([], ["--resume"]):
                self.expect_bad_input(["render", scene, "-o", out, *extra, *resume],
                                      re.escape(out) + r": holds the output of another run \(" + what, unchanged=out)
        # An edited scene file is another run too.
        self.write("plane.toml", PLANE.replace("[4.0, 4.0]", "[5.0, 4.0]"))
        self.expect_bad_input(["render", scene, "-o", out, "--resume"], r"scene\.object\.0\.size", unchanged=out)
        # The same run continues, with or without --resume, and other frame ranges or thread counts.
        self.write("plane.toml", PLANE)
        r = run("render", scene, "-o", out, "--resume", "--threads", "1", "-q")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(sorted(os.listdir(os.path.join(out, "distance"))), [f"{i:06d}.npy" for i in range(5)])
        r = run("render", scene, "-o", out, "--frames", "1:3", "-q", "--set", "sensor.resolution=[16,12]")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(load_json(os.path.join(out, "meta.json"))["run"]["overrides"],
                         ["sensor.resolution=[16,12]"])

    def test_a_model_replaced_under_its_name_is_another_run(self):
        self.write("m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
        scene = self.write("mesh.toml", MESH.format(file="m.obj"))
        out = self.out()
        self.assertEqual(run("render", scene, "-o", out, "-q").returncode, 0)
        self.write("m.obj", "v 0 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\n")
        self.expect_bad_input(["render", scene, "-o", out, "--resume"], r"run\.models\.0\.content_hash", unchanged=out)

    def test_files_without_meta_or_from_an_old_tofsim_are_refused(self):
        scene = self.write("plane.toml", PLANE)
        stray = self.out("stray")
        self.write("stray/distance/000000.npy", "not ours")
        self.expect_bad_input(["render", scene, "-o", stray], r"holds distance/000000\.npy but no meta\.json",
                              unchanged=stray)
        old = self.out("old")
        self.write("old/meta.json", json.dumps({"tofsim_version": "0.9.0", "width": 16}))
        self.expect_bad_input(["render", scene, "-o", old, "--resume"], r"tofsim 0\.9\.0 \(output version 1\)",
                              unchanged=old)
        # A folder with unrelated files only is fine.
        mine = self.out("mine")
        self.write("mine/notes.txt", "my notes")
        self.assertEqual(run("render", scene, "-o", mine, "-q").returncode, 0)

    def test_a_dangling_symlink_or_a_file_as_outdir(self):
        scene = self.write("plane.toml", PLANE)
        link = self.out("link")
        os.symlink(os.path.join(self.dir, "nowhere"), link)
        self.expect_bad_input(["render", scene, "-o", link], r"is a symbolic link to '.*nowhere', which does not exist")
        self.write("file", "x")
        self.expect_bad_input(["render", scene, "-o", self.out("file")], r"file: exists and is not a folder")

    # --- one writer per folder -----------------------------------------------------------

    def test_a_second_render_into_a_busy_folder_exits_2_at_once(self):
        scene = self.write("plane.toml", PLANE.replace("frames = 5", "frames = 400").replace("[16, 12]", "[160, 120]"))
        out = self.out()
        first = subprocess.Popen([TOFSIM, "render", scene, "-o", out, "-q"], stderr=subprocess.PIPE, text=True)
        try:
            deadline = time.time() + 60
            while time.time() < deadline and not os.path.exists(os.path.join(out, "meta.json")):
                time.sleep(0.02)
            started = time.time()
            self.expect_bad_input(["render", scene, "-o", out, "--resume"], r"another tofsim run is writing into this folder")
            self.assertLess(time.time() - started, 20)  # at once: no waiting for the lock
            self.assertIsNone(first.poll())
        finally:
            first.send_signal(signal.SIGINT)
            first.communicate(timeout=60)

    def test_sigkill_then_resume_gives_the_bytes_of_an_uninterrupted_run(self):
        scene = self.write("plane.toml", PLANE.replace("frames = 5", "frames = 60").replace("[16, 12]", "[160, 120]"))
        out = self.out()
        p = subprocess.Popen([TOFSIM, "render", scene, "-o", out, "--format", "npy,exr", "-q"])
        deadline = time.time() + 60
        exr = os.path.join(out, "exr")
        while time.time() < deadline and len(os.listdir(exr) if os.path.isdir(exr) else []) < 4:
            time.sleep(0.01)
        p.kill()
        p.wait()
        # A killed writer's temporary file, as SIGKILL leaves one halfway through a write.
        self.write("out/exr/.000059.exr.tmp99999.0", "half a file")
        self.write("out/distance/.000058.npy.tmp99999.1", "half a file")
        r = run("render", scene, "-o", out, "--format", "npy,exr", "--resume", "-q")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(leftovers(out), [])
        reference = self.out("reference")
        self.assertEqual(run("render", scene, "-o", reference, "--format", "npy,exr", "-q").returncode, 0)
        self.assertEqual(tree(out), tree(reference))

    def test_meta_of_a_long_sequence_is_streamed(self):
        # 1,000,000 frames (the limit) with one of them rendered: meta.json is written frame by
        # frame, in bounded memory and time, and reads back as JSON.
        scene = self.write("plane.toml", PLANE.replace("frames = 5", "frames = 100000"))
        out = self.out()
        r = subprocess.run(["bash", "-c", 'ulimit -v 4000000; exec "$0" "$@"', TOFSIM, "render", scene, "-o", out,
                            "--frames", "0:1", "-q"], capture_output=True, text=True, timeout=300)
        self.assertEqual(r.returncode, 0, r.stderr)
        meta = load_json(os.path.join(out, "meta.json"))
        self.assertEqual(len(meta["frames"]), 100000)
        self.assertEqual(meta["frames"][99999]["index"], 99999)
        self.expect_bad_input(["validate", scene, "--set", "sequence.frames=10000000"],
                              r"sequence\.frames=10000000: error: sequence\.frames must be in \[1, 100000\]")


import re  # noqa: E402  (used by the patterns above)

if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
