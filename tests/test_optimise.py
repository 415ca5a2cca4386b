"""Design optimisation (issue 33): bad files in one line; the same trials on one worker or two; a client killed with
SIGKILL and resumed gives the uninterrupted run's table; a cluster over TLS lets in only clients with its
certificates. The runs are the real leg FMU's (cheap simulate runs), on real Dask clusters.
"""

import csv
import json
import math
import os
import signal
import subprocess
import sys
import time

import pytest

from conftest import ENV, ROOT, dask_processes, run_cli

pytestmark = pytest.mark.fmu
LEG = ROOT / "fmus/HexapodLeg.fmu"


def text(budget=12, batch=4, extra="", variables='speed = [10.0, 60.0]\nstroke = [20.0, 60.0]',
         objectives='max_error_m = "min"'):
    return f"""
command = "simulate"
budget = {budget}
batch = {batch}
seed = 3
[options]
fmu = "{LEG}"
scenario = "stroke"
[variables]
{variables}
[objectives]
{objectives}
{extra}
"""


def optimise(path, out, *args, timeout=600):
    return subprocess.run([sys.executable, "-m", "cosim", "optimise", str(path), "--out", str(out), "--quiet", *args],
                          cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=timeout)


def table(out):
    """trials.csv without what differs by nature (wall time, worker), in trial order."""
    with open(out / "trials.csv", newline="") as f:
        rows = [{k: v for k, v in r.items() if k not in ("wall_s", "worker")} for r in csv.DictReader(f)]
    return sorted(rows, key=lambda r: int(r["trial"]))


def one_line(proc, *fragments):
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in proc.stderr, proc.stderr
    for f in fragments:
        assert f in lines[0], lines[0]


@pytest.mark.parametrize("variables, objectives, extra, fragment", [
    ("speed = { low = 10.0 }", 'max_error_m = "min"', "", "a variable without bounds"),
    ("speed = [60.0, 10.0]", 'max_error_m = "min"', "", "reversed or empty"),
    ("speed = [10.0, 60.0]", 'max_error_m = "best"', "", 'must be "max" or "min"'),
    ("speed = [10.0, 60.0]", 'max_error_m = "min"', "[constraints]\nsteps = { min = 5, max = 1 }", "is above max"),
    ("speed = [-5.0, 60.0]", 'max_error_m = "min"', "", "speed must be a positive number of mm/s, got -5"),
    ("sped = [10.0, 60.0]", 'max_error_m = "min"', "", "unknown parameter 'sped'"),
    ("controller = [\"closed\", \"shut\"]", 'max_error_m = "min"', "", "'shut' is not a choice of --controller"),
], ids=["no-bounds", "reversed", "direction", "constraint-bounds", "bound-refused", "unknown", "choice"])
def test_bad_files_are_one_line_and_write_nothing(tmp_path, variables, objectives, extra, fragment):
    path = tmp_path / "o.toml"
    path.write_text(text(variables=variables, objectives=objectives, extra=extra))
    out = tmp_path / "out"
    one_line(optimise(path, out), fragment)
    assert not out.exists()


@pytest.mark.parametrize("budget, fragment", [(0, "budget must be a whole number >= 1"),
                                              ("2.5", "budget must be a whole number")])
def test_a_budget_of_nothing_is_one_line(tmp_path, budget, fragment):
    path = tmp_path / "o.toml"
    path.write_text(text(budget=budget))
    one_line(optimise(path, tmp_path / "out"), fragment)


@pytest.mark.parametrize("objectives, extra, fragment", [
    ('payload_kg = "max"', "", "the objective 'payload_kg' is not a number the simulate command writes"),
    ('max_error_m = "min"', "[constraints]\nmargin_mm = { min = 10.0 }", "the constraint 'margin_mm' is not"),
    ('max_eror_m = "min"', "", "summary; did you mean 'max_error_m'? it has "),
])
def test_a_number_the_command_does_not_produce_is_one_line_and_writes_nothing(tmp_path, objectives, extra, fragment):
    path = tmp_path / "o.toml"
    path.write_text(text(objectives=objectives, extra=extra))
    out = tmp_path / "out"
    proc = optimise(path, out, "--workers", "1")
    one_line(proc, fragment)
    assert not (out / "trials.csv").exists()


@pytest.mark.slow
def test_the_same_seed_gives_the_same_trials_on_one_worker_or_two(tmp_path):
    path = tmp_path / "o.toml"
    path.write_text(text(budget=16, batch=4, extra="[constraints]\nmax_abs_qdot_rad_s = { max = 0.8 }"))
    runs = {}
    for workers in (1, 2):
        proc = optimise(path, tmp_path / f"w{workers}", "--workers", str(workers))
        assert proc.returncode == 0, proc.stderr
        runs[workers] = table(tmp_path / f"w{workers}")
    assert runs[1] == runs[2] and len(runs[1]) == 16
    # The samplers were asked: not every trial is the first one again.
    assert len({(r["speed"], r["stroke"]) for r in runs[1]}) == 16
    best = json.loads((tmp_path / "w1/best.json").read_text())["best"]
    ok = [r for r in runs[1] if r["status"] == "ok" and float(r["max_abs_qdot_rad_s"]) <= 0.8]
    # best.json's trial is the table's best among those that keep the constraint, by the table's own numbers.
    assert best["trial"] == int(min(ok, key=lambda r: (float(r["max_error_m"]), int(r["trial"])))["trial"])


@pytest.mark.slow
def test_a_client_killed_then_resumed_gives_the_uninterrupted_table(tmp_path):
    path = tmp_path / "o.toml"
    # Slow enough (0.05 ms steps: about 0.4 s a trial) to be killed between the first rows and the last.
    path.write_text(text(budget=24, batch=4, extra="").replace('scenario = "stroke"', 'scenario = "stroke"\nstep = 0.00005'))
    whole = optimise(path, tmp_path / "whole", "--workers", "2")
    assert whole.returncode == 0, whole.stderr
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "cosim", "optimise", str(path), "--out", str(out), "--workers", "2",
                             "--quiet"], cwd=ROOT, env=ENV, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    journal = out / "trials.csv"
    try:
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline:
            n = journal.read_text().count("\n") - 1 if journal.is_file() else 0
            if n >= 6 or proc.poll() is not None:
                break
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGKILL)  # the client and its cluster at once
    finally:
        proc.wait(timeout=60)
    kept = journal.read_text().count("\n") - 1
    assert 0 < kept < 24, "the optimisation was to be killed mid-run"
    resumed = optimise(path, out, "--workers", "2", "--resume")
    assert resumed.returncode == 0, resumed.stderr
    assert table(out) == table(tmp_path / "whole")
    with open(journal) as f:
        assert sum(1 for _ in f) == 25  # no trial recorded twice


def test_resume_takes_only_the_trials_of_the_same_file(tmp_path):
    path, out = tmp_path / "o.toml", tmp_path / "out"
    path.write_text(text(budget=4, batch=2))
    assert optimise(path, out, "--workers", "1", "--no-plot").returncode == 0
    first = table(out)
    for old, new, key in (("seed = 3", "seed = 4", "seed"), ('scenario = "stroke"', 'scenario = "step"',
                                                             "options.scenario"),
                          ("batch = 2", "batch = 1", "batch")):
        other = tmp_path / f"{key}.toml"
        other.write_text(path.read_text().replace(old, new))
        one_line(optimise(other, out, "--workers", "1", "--resume"), "holds the trials of another optimisation",
                 f"differs in {key}")
    assert table(out) == first  # nothing of the refused runs written
    # A larger budget is the same optimisation, gone on.
    path.write_text(text(budget=6, batch=2))
    assert optimise(path, out, "--workers", "1", "--resume", "--no-plot").returncode == 0
    assert table(out)[:4] == first and len(table(out)) == 6


@pytest.mark.slow
def test_the_best_robot_file_run_as_its_comment_says_carries_the_best_payload(tmp_path):
    import shlex
    import tomllib

    data = tomllib.loads((ROOT / "sweeps/optimise/payload_lengths.toml").read_text())
    lines = [f"{k} = {json.dumps(v)}" for k, v in {**data, "budget": 2, "batch": 2}.items() if not isinstance(v, dict)]
    tables = [f"[{name}]\n" + "\n".join(f"{k} = {json.dumps(v)}" for k, v in data[name].items())
              for name in ("options", "variables", "objectives")]
    path = tmp_path / "o.toml"
    path.write_text("\n".join(lines + tables).replace('"fmus/', f'"{ROOT}/fmus/') + "\n")
    proc = optimise(path, tmp_path / "out", "--workers", "1")
    assert proc.returncode == 0, proc.stderr
    best = json.loads((tmp_path / "out/best.json").read_text())["best"]
    robot = (tmp_path / "out/best_robot.toml").read_text()
    assert tomllib.loads(robot)["name"] == f"best of o.toml, trial {best['trial']}"
    payload = next(line for line in robot.splitlines() if line.startswith("#   python -m cosim payload "))
    argv = shlex.split(payload[len("#   python -m cosim "):])
    assert argv[-2:] == ["--out", str(tmp_path / "out/best_payload")]
    again = run_cli(*argv)
    assert again.returncode == 0, again.stderr
    carried = json.loads((tmp_path / "out/best_payload/payload.json").read_text())
    # The robot file's lengths and the comment's options are the trial's: the same search, the same answer.
    assert carried["payload_kg"] == best["objectives"]["payload_kg"]
    lengths = [leg["lengths"] for leg in tomllib.loads(robot)["legs"]]
    assert all(abs(l2 - best["variables"]["L2"]) < 1e-12 and abs(l3 - best["variables"]["L3"]) < 1e-12
               for _, l2, l3 in lengths)


def _certificates(tmp):
    """A certificate authority, and a certificate and key signed by it for a peer on 127.0.0.1, with openssl."""
    def run(*args):
        subprocess.run(["openssl", *args], cwd=tmp, check=True, capture_output=True)

    run("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", "ca.key", "-out", "ca.pem", "-days", "2",
        "-subj", "/CN=cosim test CA")
    (tmp / "san.cnf").write_text("subjectAltName = IP:127.0.0.1, DNS:localhost\n")
    run("req", "-newkey", "rsa:2048", "-nodes", "-keyout", "peer.key", "-out", "peer.csr", "-subj", "/CN=127.0.0.1")
    run("x509", "-req", "-in", "peer.csr", "-CA", "ca.pem", "-CAkey", "ca.key", "-CAcreateserial", "-out",
        "peer.pem", "-days", "2", "-extfile", "san.cnf")
    return {name: str(tmp / f) for name, f in (("ca", "ca.pem"), ("cert", "peer.pem"), ("key", "peer.key"))}


@pytest.mark.slow
def test_a_cluster_over_tls_runs_an_optimisation_and_refuses_a_client_without_certificates(tmp_path):
    import shutil

    if shutil.which("openssl") is None:
        pytest.skip("openssl is not installed")
    certs = _certificates(tmp_path)
    tls = ["--tls-ca-file", certs["ca"], "--tls-cert", certs["cert"], "--tls-key", certs["key"]]
    with dask_processes(tmp_path, tls=tls) as (address, _):
        assert address.startswith("tls://127.0.0.1:")
        path = tmp_path / "o.toml"
        path.write_text(text(budget=4, batch=4))
        ok = optimise(path, tmp_path / "out", "--scheduler", address, "--tls-ca", certs["ca"], "--tls-cert",
                      certs["cert"], "--tls-key", certs["key"], "--connect-timeout", "20")
        assert ok.returncode == 0, ok.stderr
        assert len(table(tmp_path / "out")) == 4
        refused = optimise(path, tmp_path / "refused", "--scheduler", address, "--connect-timeout", "5")
        one_line(refused, f"cannot reach the Dask scheduler at {address}", "--tls-ca, --tls-cert and --tls-key")
        assert not (tmp_path / "refused").exists()
        half = run_cli("sweep", path, "--scheduler", address, "--tls-ca", certs["ca"], "--out", tmp_path / "x")
        one_line(half, "needs --tls-ca, --tls-cert and --tls-key")


@pytest.mark.slow
def test_a_robust_trials_band_is_its_samples_walked_again_from_the_command_line(tmp_path):
    import statistics

    path = tmp_path / "o.toml"
    path.write_text(text(budget=3, batch=3, variables="stroke = [20.0, 60.0]", objectives='max_abs_qdot_rad_s = "min"',
                         extra="""
[robust]
n = 3
seed = 4
speed = { scale = [0.8, 1.2] }
""").replace('scenario = "stroke"', 'scenario = "stroke"\nspeed = 30.0'))
    proc = optimise(path, tmp_path / "out", "--workers", "1", "--robust")
    assert proc.returncode == 0, proc.stderr
    best = json.loads((tmp_path / "out/best.json").read_text())["best"]
    samples = best["samples"]
    assert len(samples) == 3
    values = []
    for s in samples:
        design = best["variables"]
        # Each sample the design at a speed perturbed by the file's rule: 30 mm/s scaled within 0.8-1.2.
        assert 24.0 <= s["speed"] <= 36.0 and s["stroke"] == design["stroke"]
        out = tmp_path / f"direct{len(values)}"
        run = run_cli("simulate", "--fmu", LEG, "--scenario", "stroke", "--speed", repr(s["speed"]), "--stroke",
                      repr(s["stroke"]), "--out", out)
        assert run.returncode == 0, run.stderr
        values.append(json.loads((out / "summary.json").read_text())["summary"]["max_abs_qdot_rad_s"])
    assert len(set(values)) == 3, "the samples were to differ"
    assert [s["max_abs_qdot_rad_s"] for s in samples] == values  # each sample's own score, in order
    band = best["bands"]["max_abs_qdot_rad_s"]
    assert (band["min"], band["median"], band["max"]) == (min(values), statistics.median(values), max(values))
    # The objective the optimiser was told is the band's worst: its maximum, for a "min" objective.
    assert best["objectives"]["max_abs_qdot_rad_s"] == max(values)


def staircase(points):
    """The non-dominated points of (a, b) pairs, both to be made smaller, by the textbook sweep: sorted by a (then b),
    a point is on the front when its b is below every b before it. An algorithm of its own, not the package's
    pairwise comparison.
    """
    front, last = [], (math.inf, math.inf)
    for key, a, b in sorted(points, key=lambda p: (p[1], p[2])):
        if b < last[1] or (a, b) == last:  # an equal point does not dominate: both are on the front
            front.append(key)
            last = (a, b)
    return sorted(front)


@pytest.mark.slow
def test_two_objectives_give_the_front_of_the_table_by_a_sweep_of_its_own(tmp_path):
    path = tmp_path / "o.toml"
    # One objective down, one up: the front depends on each direction's sign being right.
    path.write_text(text(budget=16, batch=4, objectives='max_error_m = "min"\nmax_abs_qdot_rad_s = "max"'))
    proc = optimise(path, tmp_path / "out", "--workers", "1")
    assert proc.returncode == 0, proc.stderr
    rows = [r for r in table(tmp_path / "out") if r["status"] == "ok" and not r["same_as"]]  # a design once
    assert len(rows) >= 10
    expected = staircase([(int(r["trial"]), float(r["max_error_m"]), -float(r["max_abs_qdot_rad_s"])) for r in rows])
    with open(tmp_path / "out/pareto.csv", newline="") as f:
        front = list(csv.DictReader(f))
    assert [int(r["trial"]) for r in front] == expected
    assert 1 < len(expected) < len(rows)  # a front, not one design nor every one
    data = json.loads((tmp_path / "out/best.json").read_text())
    assert data["sampler"] == "nsga2"  # several objectives' default
    assert [p["trial"] for p in data["pareto"]] == expected
    # The best is the front's best by the first objective.
    assert data["best"]["trial"] == min(expected, key=lambda t: float(rows[[int(r["trial"]) for r in rows]
                                                                            .index(t)]["max_error_m"]))
    assert (tmp_path / "out/pareto.png").stat().st_size > 10_000
    # NSGA-II's crossover asks some designs twice: the repeat takes the first trial's answer without a run.
    by_trial = {int(r["trial"]): r for r in table(tmp_path / "out")}
    repeats = [r for r in by_trial.values() if r["same_as"]]
    assert repeats, "this seed's NSGA-II repeats a design (trials 4 and 6 of 16)"
    for r in repeats:
        first = by_trial[int(r["same_as"])]
        assert not first["same_as"] and int(first["trial"]) < int(r["trial"])
        assert [r[k] for k in ("speed", "stroke", "max_error_m", "status")] == [
            first[k] for k in ("speed", "stroke", "max_error_m", "status")]
    with open(tmp_path / "out/trials.csv", newline="") as f:
        walls = {int(r["trial"]): float(r["wall_s"]) for r in csv.DictReader(f)}
    assert all((walls[int(r["trial"])] == 0.0) == bool(r["same_as"]) for r in by_trial.values())
    designs = {(r["speed"], r["stroke"]) for r in by_trial.values()}
    assert len(designs) == len(by_trial) - len(repeats)  # every other trial a design of its own
