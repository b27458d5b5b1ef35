"""The command line as a user meets it, each check in a fresh process: bad input and the
instant commands answer without loading JAX (read from `sys.modules`, not the clock), and
Ctrl-C (SIGINT) stops a simulation or a sweep with exit code 130, one line and nothing
half-written, a sweep resumable afterwards."""

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

# Run `drilljax.cli.main.main(argv)` in a fresh interpreter and report its exit code and the
# JAX modules loaded by then, after a marker on stdout.
PROBE = """
import json, sys
from drilljax.cli.main import main
try:
    rc = main(sys.argv[1:])
except SystemExit as e:  # --help and --version exit from argparse
    rc = e.code
jax = sorted(m for m in sys.modules if m.split(".")[0] in ("jax", "jaxlib"))
sys.stdout.write("\\n@@" + json.dumps({"rc": rc, "jax": jax}))
"""


def probe(*argv, cwd=None):
    p = subprocess.run([sys.executable, "-c", PROBE, *argv], capture_output=True, text=True, stdin=subprocess.DEVNULL,
                       cwd=cwd, timeout=300)
    out, _, report = p.stdout.rpartition("\n@@")
    return json.loads(report), out, p.stderr


BAD_INPUT = [  # (argv, what the one line must name)
    (["modes", "rbo"], "did you mean rob"),
    (["simulate", "rob", "--set", "impactors.clearence=0.02"], "did you mean impactors.clearance"),
    (["simulate", "rob", "--set", "sections.drill_pipe.length=nan"], "sections.drill_pipe.length"),
    (["simulate", "rob", "--set", "impactors.masses=[31.8, -5.0]"], "impactors.masses"),
    (["simulate", "rob", "--set", "sections.drill_collar.inner_diameter=0.2"], "inner_diameter"),
    (["simulate", "rob", "--set", "impactors.clearance=0"], "impactors.clearance"),
    (["simulate", "rob", "--duration", "nan"], "--duration"),
    (["simulate", "rob", "--random-start", "0", "--set", "impactors.enabled=false"], "--random-start"),
    (["modes", "rob", "--rpm-range", "100", "50"], "--rpm-range"),
    (["campbell", "da", "--rpm-range", "0", "100", "--points", "1"], "--points"),
    (["sweep", "rob", "--grid", "impactors.clearence=0.01,0.02", "--out", "s.nc"], "did you mean impactors.clearance"),
    (["sweep", "rob", "--grid", "simulation.rtol=1e-6,1e-7", "--out", "s.nc"], "fixed when the case is built"),
    (["sweep", "rob", "--grid", "sections.pipe.length=70:90:3", "--out", "s.nc"], "no section 'pipe'"),
    (["sweep", "rob", "--grid", "impactors.clearance=0.01:0.03:3", "--ensemble", "0", "--out", "s.nc"],
     "--ensemble"),
    (["sweep", "rob", "--grid", "impactors.clearance=0.01:0.03:3", "--method", "steady", "--ensemble", "4",
      "--out", "s.nc"], "--ensemble"),
    (["sweep", "rob", "--grid", "sections.drill_collar.inner_diameter=0.05:0.2:4", "--out", "s.nc"],
     "inner_diameter"),
    (["reproduce", "--out", "/proc/drilljax"], "--out"),
    (["simulate", "bad.toml"], "malformed TOML"),
    (["simulate", "rob", "--frobnicate"], "--frobnicate"),
]


@pytest.mark.parametrize("argv,names", BAD_INPUT, ids=[" ".join(a) for a, _ in BAD_INPUT])
def test_bad_input_answers_in_one_line_without_jax(tmp_path, argv, names):
    (tmp_path / "bad.toml").write_text("[sections.drill_pipe\nlength = 1\n")
    report, out, err = probe(*argv, cwd=tmp_path)
    assert report["rc"] == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("drilljax: error: ") and names in lines[0], err
    assert report["jax"] == [], f"loaded {report['jax'][:5]} before reporting bad input"
    assert out == "" and sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]  # nothing written


@pytest.mark.parametrize("argv", [["case", "list"], ["case", "show", "da"], ["--help"], ["--version"],
                                  ["simulate", "--help"]])
def test_instant_commands_do_not_load_jax(argv):
    report, out, err = probe(*argv)
    assert report["rc"] == 0, err
    assert report["jax"] == []
    assert out.strip()


def test_case_show_is_the_case_a_run_builds(tmp_path):
    """`case show` prints the resolved case without building it; the printed TOML builds the same case."""
    import drilljax

    report, out, _ = probe("case", "show", "da", "--set", "impactors.clearance=0.02")
    (tmp_path / "da.toml").write_text(out)
    a = drilljax.load_case(tmp_path / "da.toml")
    b = drilljax.load_case("da", ["impactors.clearance=0.02"])
    np.testing.assert_array_equal(np.asarray(a.impactors.clearance), np.asarray(b.impactors.clearance))
    assert set(np.asarray(a.impactors.clearance).tolist()) == {0.02}
    np.testing.assert_array_equal(np.asarray(a.impactors.offsets), np.asarray(b.impactors.offsets))
    assert a.n_nodes == b.n_nodes and a.points == b.points


class _Running:
    """A `drilljax` command in a subprocess, its stderr collected by a thread as it comes."""

    def __init__(self, argv, cwd):
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        self.p = subprocess.Popen([sys.executable, "-m", "drilljax.cli", *argv], stdout=subprocess.DEVNULL,
                                  stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, cwd=cwd, env=env)
        self.err = bytearray()
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def _read(self):
        for chunk in iter(lambda: self.p.stderr.read1(4096), b""):
            self.err += chunk

    def interrupt_when(self, ready, timeout=600):
        """Wait until `ready()` (polled), send SIGINT; return (exit code, stderr text)."""
        t0 = time.monotonic()
        while not ready():
            assert self.p.poll() is None, bytes(self.err).decode()
            assert time.monotonic() - t0 < timeout, "the command never got going"
            time.sleep(0.05)
        self.p.send_signal(signal.SIGINT)
        self.p.wait(timeout=120)
        self.reader.join(timeout=60)
        return self.p.returncode, bytes(self.err).decode().replace("\r", "\n")


def test_ctrl_c_during_a_simulation(tmp_path):
    """SIGINT while the solve runs (its progress bar is moving): exit 130, one closing line, no
    traceback, and no output folder."""
    run = _Running(["simulate", "rob", "--duration", "600", "--progress", "--out", "run"], tmp_path)
    # once the bar has moved past 0 %, the program is compiled and the solve is stepping
    rc, err = run.interrupt_when(lambda: any(float(x) > 0 for x in re.findall(rb"([\d.]+)%\|", bytes(run.err))))
    assert rc == 130, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert lines[-1] == "drilljax: interrupted; nothing written", err[-500:]
    assert "Traceback" not in err and "KeyboardInterrupt" not in err
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_during_a_sweep_keeps_finished_chunks_and_resumes(tmp_path):
    """SIGINT after a sweep's first chunk: exit 130, one line saying what was kept, no dataset
    and no temporary file; the same command then resumes from the kept chunks."""
    # 16 runs of 2 s, one per chunk: long enough that the signal lands before the last chunk, even
    # with every program in the run's disk cache
    n = 16
    argv = ["sweep", "da", "--grid", f"impactors.clearance=0.01:0.03:{n}", "--duration", "2", "--chunk", "1",
            "--out", "s.nc"]
    partial = tmp_path / "s.nc.partial"
    rc, err = _Running(argv, tmp_path).interrupt_when(lambda: any(partial.glob("chunk_*.npz")))
    assert rc == 130, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert lines[-1].startswith("drilljax: interrupted; kept ") and "rerun the same command to resume" in lines[-1]
    kept = int(lines[-1].split("kept ")[1].split()[0])
    assert 1 <= kept < n and kept == len(list(partial.glob("chunk_*.npz")))
    assert "Traceback" not in err
    assert not (tmp_path / "s.nc").exists()
    assert not [q for q in tmp_path.rglob(".tmp-*")]  # no temporary file left behind
    done = subprocess.run([sys.executable, "-m", "drilljax.cli", *argv], capture_output=True, text=True,
                          cwd=tmp_path, stdin=subprocess.DEVNULL, timeout=600)
    assert done.returncode == 0, done.stderr
    assert f"{n - kept} chunks computed, {kept} resumed" in done.stdout
    assert (tmp_path / "s.nc").exists() and not partial.exists()
