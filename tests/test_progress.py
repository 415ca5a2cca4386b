"""Progress bars (cosim.jobs.progress): drawn on a terminal, silent into a pipe or a file, off with --quiet."""

import fcntl
import io
import os
import select
import struct
import subprocess
import sys
import termios

import pytest

from conftest import ROOT
from cosim.jobs import progress


def _pty():
    """A pseudo-terminal 120 columns wide: (master fd, slave fd)."""
    master, slave = os.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 40, 120, 0, 0))
    return master, slave


def _drain(fd, timeout=0.5):
    out = b""
    while select.select([fd], [], [], timeout)[0]:
        try:
            data = os.read(fd, 65536)
        except OSError:  # EIO: the other side closed
            break
        if not data:
            break
        out += data
    return out.decode(errors="replace")


def _on_terminal(cmd, timeout=120):
    """Run ``cmd`` (in the project, stdout piped) with its stderr on a pseudo-terminal: (process, stdout, terminal text)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    master, slave = _pty()
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=slave, stdin=subprocess.DEVNULL)
    os.close(slave)
    chunks = []
    while out := _drain(master, timeout=timeout):
        chunks.append(out)
    stdout, _ = proc.communicate(timeout=300)
    os.close(master)
    return proc, stdout, "".join(chunks)


def _count_to_three(**kwargs):
    b = progress.bar(total=3, unit="walk", desc="payload tripod", **kwargs)
    for _ in range(3):
        b.update(1)
    b.close()


def test_a_bar_is_drawn_on_a_terminal(monkeypatch):
    master, slave = _pty()
    with os.fdopen(slave, "w") as tty:
        monkeypatch.setattr(sys, "stderr", tty)
        _count_to_three(leave=True)  # the finished bar stays: 3/3
        tty.flush()
        out = _drain(master)
    os.close(master)
    assert "payload tripod" in out and "3/3" in out


@pytest.mark.parametrize("quiet", [False, True])
def test_no_bar_into_a_file_and_none_with_quiet(monkeypatch, quiet):
    err = io.StringIO()  # not a terminal
    monkeypatch.setattr(sys, "stderr", err)
    _count_to_three(quiet=quiet)
    assert err.getvalue() == ""


def test_quiet_wins_on_a_terminal(monkeypatch):
    master, slave = _pty()
    with os.fdopen(slave, "w") as tty:
        monkeypatch.setattr(sys, "stderr", tty)
        _count_to_three(quiet=True)
        tty.flush()
        out = _drain(master)
    os.close(master)
    assert out == ""


def test_lines_go_to_stdout_above_the_bar(monkeypatch, capsys):
    b = progress.bar(total=1, quiet=True)
    progress.write(b, "  [ 1] body 1.0000 kg")
    b.close()
    assert capsys.readouterr().out == "  [ 1] body 1.0000 kg\n"


#: The Python loop over fifteen cycles: slow enough (several seconds, on a fast machine too) that the bar,
#: shown after one second, appears.
WALK = [sys.executable, "-m", "cosim", "walk", "--cycles", "15", "--no-plot", "--engine", "python"]


def _walk(stderr, *args):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.Popen(WALK + [str(a) for a in args], cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=stderr,
                            stdin=subprocess.DEVNULL)


@pytest.mark.slow
@pytest.mark.fmu
def test_a_walk_shows_its_steps_on_a_terminal_only(tmp_path):
    proc, _, on_tty = _on_terminal(WALK + ["--out", str(tmp_path / "tty")], timeout=60)
    assert proc.returncode == 0, on_tty
    assert "/40000 " in on_tty and "step" in on_tty, on_tty[-2000:]  # 15 cycles of 8/3 s at 1 ms
    piped = _walk(subprocess.PIPE, "--out", tmp_path / "pipe")
    out, err = piped.communicate(timeout=300)
    assert piped.returncode == 0 and err == b"", err.decode()[-2000:]
    quiet_tty_master, quiet_slave = _pty()
    proc = _walk(quiet_slave, "--out", tmp_path / "quiet", "--quiet")
    os.close(quiet_slave)
    proc.communicate(timeout=300)
    quiet = _drain(quiet_tty_master, timeout=1)
    assert quiet == "", quiet[-2000:]
    os.close(quiet_tty_master)


@pytest.mark.slow
@pytest.mark.fmu
def test_payload_shows_its_walks_and_the_mass_tried_on_a_terminal_only(tmp_path, dyn_fmu):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    cmd = [sys.executable, "-m", "cosim", "payload", "--fmu", dyn_fmu, "--gait", "tripod"]
    proc, stdout, on_tty = _on_terminal(cmd + ["--out", str(tmp_path / "tty")])
    assert proc.returncode == 0, on_tty
    lines = [line for line in stdout.decode().splitlines() if line.startswith("  [")]
    assert f"payload tripod: {len(lines)} walks done" in on_tty  # one per walk line on stdout
    assert "walking with body 0.8000 kg" in on_tty  # the first mass tried: the robot file's body mass
    piped = subprocess.run(cmd + ["--out", str(tmp_path / "pipe")], cwd=ROOT, env=env, capture_output=True,
                           timeout=300)
    assert piped.returncode == 0 and piped.stderr == b""
    assert sum(line.startswith("  [") for line in piped.stdout.decode().splitlines()) == len(lines)


@pytest.mark.slow
@pytest.mark.fmu
def test_the_sweep_bar_counts_the_failures(tmp_path, leg_fmu):
    # Three strokes, the last far beyond the leg's reach (L1 + L2 + L3 = 250 mm): one point fails.
    sweep = tmp_path / "s.toml"
    sweep.write_text(f'command = "simulate"\n\n[options]\nfmu = "{leg_fmu}"\nspeed = 50.0\n\n'
                     "[grid]\nstroke = [10.0, 20.0, 1000.0]\n")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    cmd = [sys.executable, "-m", "cosim", "sweep", str(sweep), "--workers", "1", "--no-plot"]
    _, _, on_tty = _on_terminal(cmd + ["--out", str(tmp_path / "tty")])
    assert "sweep:" in on_tty and "3/3" in on_tty and "failed=1" in on_tty, on_tty
    piped = subprocess.run(cmd + ["--out", str(tmp_path / "pipe")], cwd=ROOT, env=env, capture_output=True,
                           timeout=300)
    assert "point/s" not in piped.stderr.decode() and "failed=" not in piped.stderr.decode()


def test_the_report_counts_its_sections_on_a_terminal(monkeypatch):
    from types import SimpleNamespace

    from cosim import report
    from cosim.leg import STUDY_LEG

    # Every section made instantly: what is under test is the bar around them.
    run = SimpleNamespace(q=None, meta={"fmu_sha256": "0" * 64})
    monkeypatch.setattr(report, "simulate_runs", lambda *a, **k: [run, run])
    monkeypatch.setattr(report.analysis, "analyse", lambda *a, **k: None)
    monkeypatch.setattr(report, "file_sha256", lambda path: "1" * 64)
    monkeypatch.setattr(report, "hexapod_section", lambda *a, **k: "")
    monkeypatch.setattr(report, "dynamic_robot_section", lambda *a, **k: "")
    for module in (report.sections_kinematics, report.sections_simulation, report.sections_dynamics,
                   report.sections_controller):
        for name in dir(module):
            if not name.startswith("_") and callable(getattr(module, name)) and getattr(
                    getattr(module, name), "__module__", "") == module.__name__:
                monkeypatch.setattr(module, name, lambda *a, **k: "")
    master, slave = _pty()
    with os.fdopen(slave, "w") as tty:
        monkeypatch.setattr(sys, "stderr", tty)
        text = report.render("leg.fmu", leg=STUDY_LEG, dynamic_fmu="dyn.fmu")
        tty.flush()
        out = _drain(master)
        report.render("leg.fmu", leg=STUDY_LEG, dynamic_fmu="dyn.fmu", quiet=True)
        tty.flush()
        quiet = _drain(master)
    os.close(master)
    assert text.count("<h2>") == len(report.SECTIONS)
    # One step for the analysis and the runs, then one per section.
    assert "report:   0%" in out and f"/{len(report.SECTIONS) + 1} [" in out and quiet == ""


def test_writers_are_counted_by_name_on_a_terminal_and_the_files_are_theirs(monkeypatch, tmp_path):
    import time

    def slow(results, target):  # long enough for the bar's one-second delay
        time.sleep(1.2)
        open(target("slow.txt"), "w").close()
        return ["slow.txt"]

    slow.label = "slow.txt"

    def quick(results, target):
        return []

    master, slave = _pty()
    with os.fdopen(slave, "w") as tty:
        monkeypatch.setattr(sys, "stderr", tty)
        writers, b = progress.counted((slow, quick), desc="figures")
        names = [n for w in writers for n in w(None, lambda name: tmp_path / name)]
        b.close()
        tty.flush()
        out = _drain(master)
    os.close(master)
    assert names == ["slow.txt"] and (tmp_path / "slow.txt").is_file()
    assert "figures: 1/2" in out and "quick" in out
