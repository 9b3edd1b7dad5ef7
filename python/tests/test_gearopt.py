"""Tests of the Python module against the CLI (the same library behind both).

The CLI binary is $GEAROPT_BIN or target/release/gearopt of this clone
(`cargo build --release` first; .ci/run does).
"""

import csv
import json
import math
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import gearopt

ROOT = Path(__file__).resolve().parents[2]
SPUR = ROOT / "designs" / "spur-reducer.toml"
CASES = ROOT / "tests" / "fixtures" / "load-cases.toml"
BIN = Path(os.environ.get("GEAROPT_BIN", ROOT / "target" / "release" / "gearopt"))


def cli(*args, check=True):
    """Run the CLI; its completed process."""
    assert BIN.is_file(), f"the CLI binary {BIN} is missing: cargo build --release"
    return subprocess.run(
        [str(BIN), *map(str, args)], capture_output=True, text=True, check=check
    )


def cli_json(*args):
    return json.loads(cli(*args, "--json", "--quiet").stdout)


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def test_load_and_from_toml_are_the_same_design():
    a = gearopt.Design.load(SPUR)
    b = gearopt.Design.from_toml(SPUR.read_text())
    assert a.name == b.name == "Spur reducer, 2 stages, 120 N m, 2000-16000 rpm"
    assert a.warnings == [] and a.load_cases == []
    assert a.simulate(9000.0) == b.simulate(9000.0)
    assert gearopt.Design.load(CASES).load_cases == ["drive", "coast"]


def test_missing_file_raises_input_error_naming_it():
    with pytest.raises(gearopt.InputError) as e:
        gearopt.Design.load(ROOT / "designs" / "no-such.toml")
    assert "no-such.toml" in str(e.value)
    assert isinstance(e.value, gearopt.GearoptError)


@pytest.mark.parametrize(
    "key, value, field",
    [
        ("mesh.damping_ratio", [-1.0, 0.05], "mesh.damping_ratio[0]"),
        ("phi2", 1.5, "phi2"),
        ("teeth", [3, 40, 20, 60], "teeth"),
    ],
)
def test_bad_value_raises_with_the_field_as_the_cli(key, value, field):
    d = gearopt.Design.load(SPUR)
    with pytest.raises(gearopt.InputError) as e:
        d.set(key, value)
    assert e.value.field is not None and e.value.field.startswith(field)
    assert e.value.expected
    # The CLI's message for the same --set, exit 2.
    text = gearopt._toml(value)
    p = cli("check", SPUR, "--set", f"{key}={text}", check=False)
    assert p.returncode == 2
    assert str(e.value) in p.stderr


def test_unknown_key_and_bad_arguments():
    text = SPUR.read_text() + "\n[mesh2]\nx = 1\n"
    with pytest.raises(gearopt.InputError) as e:
        gearopt.Design.from_toml(text)
    assert "mesh2" in str(e.value)
    d = gearopt.Design.load(SPUR)
    with pytest.raises(gearopt.InputError) as e:
        d.simulate(9000.0, phi2=1.0)
    assert e.value.field == "phi2"
    with pytest.raises(gearopt.InputError) as e:
        d.sweep(speed_rpm=[1000.0], direction="sideways")
    assert e.value.field == "direction"
    with pytest.raises(gearopt.InputError) as e:
        d.sweep(speed_rpm=(3000, 2000, 500))
    assert e.value.field == "speed_rpm"
    with pytest.raises(gearopt.InputError) as e:
        d.load_case("regen")
    assert "regen" in str(e.value)


def test_set_equals_the_cli_set():
    d = gearopt.Design.load(SPUR).set("operating.input_torque_nm", 60.0)
    ours = d.simulate(9000.0)
    theirs = cli_json("simulate", SPUR, "--set", "operating.input_torque_nm=60.0",
                      "--speed-rpm", 9000)
    for k in ("omega1", "rms", "period", "mesh_force_rms", "orders"):
        assert ours[k] == theirs[k], k


def test_check_equals_cli_check_json():
    ours = gearopt.Design.load(CASES).check()
    theirs = cli_json("check", CASES)
    theirs.pop("jumps")
    assert ours.to_dict() == theirs
    assert ours.decision == theirs["decision"] and len(ours.load_cases) == 2


def test_progress_counts_the_simulations_and_mounting_inverts(monkeypatch):
    d = gearopt.Design.load(CASES)
    counts = []
    r = d.check(progress=counts.append)
    assert len(counts) > 10 and all(n >= 1 for n in counts)
    # Every simulation is counted once: the check's own count (stderr of
    # the CLI) is the sum.
    p = cli("check", CASES)
    assert f": {sum(counts)} simulations" in p.stderr
    # The mounting angle gives back its phasing (relative here: the fixture
    # has no layout angle; the doc-test of phi2_of_mounting is absolute).
    assert abs(d.phi2_of_mounting(r.mounting.angle_deg) - r.mounting.phi2) < 1e-9
    # A dimensionless design's mounting is relative to phi_2 = 0.
    paper = gearopt.Design.load(ROOT / "designs" / "paper-40-20.toml")
    assert abs(paper.phi2_of_mounting(-0.25 * 360 / 20) - 0.25) < 1e-12
    with pytest.raises(gearopt.InputError) as e:
        paper.phi2_of_mounting(float("nan"))
    assert e.value.field == "mounting_angle_deg"
    # A callback that raises does not stop the run; its exception is
    # reported as unraisable.
    seen = []
    monkeypatch.setattr(sys, "unraisablehook", seen.append)

    def bad(n):
        raise ValueError("callback")

    s = d.sweep(speed_rpm=[3000.0, 6000.0], progress=bad)
    assert len(s.points) == 2
    assert seen and all(isinstance(u.exc_value, ValueError) for u in seen)


def test_check_work_is_the_dry_run():
    ours = gearopt.Design.load(CASES).check_work()
    theirs = cli_json("check", CASES, "--dry-run")
    for k in ("simulations", "steps", "steps_max", "memory_bytes", "seconds", "seconds_max"):
        assert ours[k] == theirs[k], k
    assert ours.seconds > 0 and ours.seconds <= ours.seconds_max


def test_sweep_columns_equal_the_cli_csv(tmp_path):
    d = gearopt.Design.load(SPUR)
    s = d.sweep(speed_rpm=(2000, 12000, 2500), phi2=[0.0, 0.25], direction="both")
    cli("sweep", SPUR, "--speed-rpm", "2000:12000:2500", "--phi2", "0:0.25:0.25",
        "--direction", "both", "--out", tmp_path, "--quiet")
    header, rows = read_csv(tmp_path / "sweep.csv")
    assert list(s.columns.keys()) == header
    assert len(rows) == 5 * 2 * 2
    for j, name in enumerate(header):
        col = s.columns[name]
        cells = [r[j] for r in rows]
        if isinstance(col, np.ndarray):
            assert col.dtype == np.float64
            want = np.array([float(c) if c else math.nan for c in cells])
            np.testing.assert_array_equal(col, want, err_msg=name)
        else:
            assert col == cells, name
    assert s.columns.direction[:5] == ["up"] * 5
    # The JSON points are the CSV's bounded rows.
    assert len(s.points) == len(rows) - len(s.unbounded)
    assert s.points[0].rms.dq1 == s.columns.rms_dq1[0]


def test_stiffness_curve_equals_the_cli_csv(tmp_path):
    k = gearopt.Design.load(SPUR).stiffness()
    out = tmp_path / "k.csv"
    cli("stiffness", SPUR, "--csv", out)
    header, rows = read_csv(out)
    for j, name in enumerate(header):
        want = np.array([float(r[j]) for r in rows])
        np.testing.assert_array_equal(k.curve[name], want, err_msg=name)
    theirs = cli_json("stiffness", SPUR)
    assert k.to_dict() | {"curve": None} == theirs | {"curve": None}
    iso = k.stages[0].iso6336_c_gamma_alpha
    assert 0.5 < k.stages[0].mesh_stiffness.mean / iso < 2.0


def test_loaded_te_equals_the_cli():
    ours = gearopt.Design.load(ROOT / "designs" / "e-axle.toml").loaded_te([-100.0, 100.0])
    theirs = cli_json("te", ROOT / "designs" / "e-axle.toml", "--torque", "-100:100:200")
    assert ours.to_dict() == theirs


def test_report_writes_the_review(tmp_path):
    out = tmp_path / "review.md"
    r = gearopt.Design.load(CASES).report(out)
    assert r.report == str(out)
    assert r.files[-1] == "review.md"
    for f in r.files:
        assert (tmp_path / f).stat().st_size > 0
    text = out.read_text()
    assert r.check.decision.split(".")[0] in text
    assert "library call" in text
    # No temporary file is left beside the report.
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(r.files)
    with pytest.raises(gearopt.InputError) as e:
        gearopt.Design.load(CASES).report(tmp_path / "review.txt")
    assert e.value.field == "out"


def test_recommend_equals_the_cli(tmp_path):
    ours = gearopt.recommend("4", teeth=(18, 40), pool=1, references=0)
    theirs = cli_json("recommend", "--ratio", "4", "--teeth", "18:40", "--pool", 1,
                      "--references", 0, "--out", tmp_path / "r.md")
    assert ours.to_dict() == theirs
    with pytest.raises(gearopt.InputError) as e:
        gearopt.recommend("4", teeth=(3, 40))
    assert e.value.field == "teeth"


def test_the_gil_is_released_during_a_sweep():
    d = gearopt.Design.load(SPUR)
    # A sweep long enough to tell (denser on a faster machine).
    step = 100.0
    while True:
        speeds = (2000, 16000, step)
        start = time.monotonic()
        d.sweep(speed_rpm=speeds)
        alone = time.monotonic() - start
        if alone > 0.2 or step < 1.0:
            break
        step /= 2
    assert alone > 0.2, "the sweep is too short to tell"
    done = threading.Event()

    def work():
        d.sweep(speed_rpm=speeds)
        done.set()

    t = threading.Thread(target=work)
    ticks = 0
    start = time.monotonic()
    t.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    t.join()
    # With the GIL held this loop could not run while the sweep computes:
    # a handful of ticks. Released, it ticks every millisecond or so.
    assert ticks > 0.25 * alone / 0.001, (ticks, alone)


def python_block_of_readme():
    """The Python lines of the README's "Use from Python"."""
    text = (ROOT / "README.md").read_text()
    section = text.split("## Use from Python", 1)[1]
    return section.split("```python\n", 1)[1].split("```", 1)[0]


def test_the_readme_python_lines_run(monkeypatch, capsys):
    code = python_block_of_readme()
    assert 3 <= len(code.strip().splitlines()) <= 10
    monkeypatch.chdir(ROOT)
    exec(compile(code, "README.md", "exec"), {})
    printed = capsys.readouterr().out
    assert "Mount gear 3" in printed or "phasing" in printed


def test_the_example_redraws_the_review_figure(tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "rms.png"
    p = subprocess.run(
        [sys.executable, str(ROOT / "python" / "examples" / "rms_vs_speed.py"), str(SPUR), str(out)],
        capture_output=True, text=True,
    )
    assert p.returncode == 0, p.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "wrote" in p.stdout
