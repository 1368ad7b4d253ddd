"""The Python package against the CLI on the shipped small scenes: every function, arrays compared
with what `soilbin replay` exports from the same log, errors with their place, an interrupted run
leaving a readable log.  Needs the package installed (`maturin develop --release` in python/, or
`pip install ./python`) and the CLI built (`cargo build --release`; SOILBIN_BIN names another)."""

import csv
import io
import math
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import soilbin
from soilbin import responses as R

ROOT = Path(__file__).resolve().parents[2]
SCENES = ROOT / "scenes"
BIN = Path(os.environ.get("SOILBIN_BIN", ROOT / "target" / "release" / "soilbin"))


def cli(*args):
    if not BIN.exists():
        pytest.fail(f"the soilbin CLI is not built at {BIN}: run `cargo build --release` (or set SOILBIN_BIN)")
    return subprocess.run([str(BIN), *map(str, args)], check=True, capture_output=True, text=True)


@pytest.fixture(scope="session")
def impact_log(tmp_path_factory):
    out = tmp_path_factory.mktemp("impact") / "impact.mcap"
    done = soilbin.run(SCENES / "two-spheres-impact.ron", out=out)
    assert done["log"] == str(out)
    return out


@pytest.fixture(scope="session")
def pour_log(tmp_path_factory):
    out = tmp_path_factory.mktemp("pour") / "pour.mcap"
    soilbin.run(SCENES / "pour-bin.ron", out=out, overrides={"seed": 4})
    return out


def test_check_derives_what_the_cli_prints():
    info = soilbin.check(SCENES / "two-spheres-impact.ron")
    text = cli("check", SCENES / "two-spheres-impact.ron").stdout
    assert info["report"] == text
    assert info["name"] == "two-spheres-impact"
    assert info["particles"] == 2 and info["from_factories"] == 0
    assert 0 < info["time_step_s"] < info["rayleigh_time_s"]
    assert f"{info['steps']} steps" in text
    assert info["materials"] == ["glass", "steel"]


def test_bad_scene_raises_scene_error_with_its_place(tmp_path):
    good = (SCENES / "two-spheres-impact.ron").read_text()
    assert "restitution" in good
    bad = tmp_path / "bad.ron"
    bad.write_text(good.replace("restitution", "restitutoin", 1))
    line = next(i for i, l in enumerate(bad.read_text().splitlines(), 1) if "restitutoin" in l)
    with pytest.raises(soilbin.SceneError) as e:
        soilbin.check(bad)
    assert e.value.file == str(bad)
    assert e.value.line == line
    assert e.value.column >= 1
    assert "restitutoin" in e.value.message
    assert isinstance(e.value, ValueError)
    with pytest.raises(soilbin.SceneError):
        soilbin.run(bad, out=tmp_path / "never.mcap")
    assert not (tmp_path / "never.mcap").exists()


def test_bad_override_path_is_a_scene_error(tmp_path):
    with pytest.raises(soilbin.SceneError) as e:
        soilbin.run(SCENES / "two-spheres-impact.ron", out=tmp_path / "x.mcap",
                    overrides={"interactions[glass,sand].restitution": 0.5})
    assert "sand" in str(e.value)


def test_series_match_replay_csv(impact_log, tmp_path):
    log = soilbin.Log(impact_log)
    for topic in ["/diagnostics", "/geometry/floor/wrench", "/particles/probe"]:
        out = tmp_path / "t.csv"
        cli("replay", impact_log, "--topic", topic, "--csv", out)
        rows = list(csv.reader(io.StringIO(out.read_text())))
        header, body = rows[0], rows[1:]
        cols = log.series(topic, as_frame=False)
        assert list(cols) == header, topic
        for j, name in enumerate(header):
            expected = np.array([float(r[j]) for r in body])
            np.testing.assert_array_equal(cols[name], expected, err_msg=f"{topic} {name}")
    frame = log.series("/diagnostics")
    assert list(frame.columns)[0] == "time_s"  # pandas is installed in CI's environment
    assert len(frame) == log.topics["/diagnostics"][1]


def test_frames_match_the_lammps_dump(pour_log, tmp_path):
    log = soilbin.Log(pour_log)
    dump = tmp_path / "pour.dump"
    cli("replay", pour_log, "--lammps-dump", dump)
    snapshots = dump.read_text().split("ITEM: TIME\n")[1:]
    frames = list(log.frames())
    assert len(frames) == len(snapshots) == len(log) >= 5
    for f, snap in zip(frames, snapshots):
        lines = snap.splitlines()
        assert math.isclose(float(lines[0]), f.time_s, rel_tol=1e-12, abs_tol=1e-12)
        atoms = lines[lines.index("ITEM: ATOMS id type radius x y z speed") + 1:]
        table = np.array([[float(v) for v in a.split()] for a in atoms])
        assert f.positions.shape == (300, 3) and f.positions.dtype == np.float32
        np.testing.assert_array_equal(f.ids, table[:, 0] - 1)
        np.testing.assert_array_equal(f.radii, table[:, 2].astype(np.float32))
        np.testing.assert_array_equal(f.positions, table[:, 3:6].astype(np.float32))
        np.testing.assert_array_equal(f.speed, table[:, 6].astype(np.float32))
        # the velocity vectors are the logged speeds' components (float32 rounding)
        np.testing.assert_allclose(np.linalg.norm(f.velocities, axis=1), f.speed, rtol=1e-5, atol=1e-7)
    # views, not copies: no array owns its data
    assert not frames[-1].positions.flags.owndata and not frames[-1].positions.flags.writeable


def test_metadata_records_the_overrides(pour_log):
    log = soilbin.Log(pour_log)
    assert log.metadata["soilbin"]["seed"] == "4"
    assert "// set: seed = 4" in log.scene
    assert log.damage is None
    cps = log.checkpoints()
    assert cps and cps[-1]["version"] is not None
    assert math.isclose(cps[-1]["time_s"], 0.25, abs_tol=1e-4)


def test_threads_do_not_change_the_bits(tmp_path):
    a = soilbin.run(SCENES / "pour-bin.ron", out=tmp_path / "one.mcap", threads=1, end=0.05)
    b = soilbin.run(SCENES / "pour-bin.ron", out=tmp_path / "two.mcap", threads=2, end=0.05)
    assert a["steps"] == b["steps"]
    fa, fb = soilbin.Log(a["log"]).frame(), soilbin.Log(b["log"]).frame()
    np.testing.assert_array_equal(fa.positions, fb.positions)
    np.testing.assert_array_equal(fa.velocities, fb.velocities)
    with pytest.raises(ValueError):
        soilbin.run(SCENES / "pour-bin.ron", out=tmp_path / "zero.mcap", threads=0)


def test_interrupted_run_leaves_a_readable_log(tmp_path):
    out = tmp_path / "cut.mcap"
    calls = []

    def progress(p):
        calls.append(p)
        if p["time_s"] > 0.02:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        soilbin.run(SCENES / "pour-bin.ron", out=out, progress=progress)
    assert calls and set(calls[0]) == {"steps", "total_steps", "time_s", "end_s", "rate"}
    log = soilbin.Log(out)
    assert log.damage is None  # closed cleanly, summary and all
    last = log.frame()
    assert 0.02 < log.checkpoints()[-1]["time_s"] < 0.2  # the scene ends at 0.25 s
    assert last.positions.shape == (300, 3)
    assert np.isfinite(last.positions).all()
    # the CLI reads it too
    assert "particles" in cli("replay", out).stdout


def test_progress_bar_and_callback(tmp_path):
    seen = []
    soilbin.run(SCENES / "pour-bin.ron", out=tmp_path / "p.mcap", end=0.05, progress=seen.append)
    assert seen and seen[-1]["total_steps"] >= seen[-1]["steps"] >= seen[0]["steps"]
    soilbin.run(SCENES / "pour-bin.ron", out=tmp_path / "q.mcap", end=0.02, progress=True)
    with pytest.raises(TypeError):
        soilbin.run(SCENES / "pour-bin.ron", out=tmp_path / "r.mcap", progress="yes")


def test_responses_of_a_log(pour_log):
    v = soilbin.measure(pour_log, {
        "height": R.bed_height(),
        "phi": R.solid_fraction((-0.02, -0.02, 0.0), (0.02, 0.02, 0.01)),
        "rho": R.bulk_density((-0.02, -0.02, 0.0), (0.02, 0.02, 0.01)),
        "floor": R.series("/geometry/bin/wrench", "force_n_z", "Mean", time_s=(0.2, 0.25)),
    })
    # 300 spheres of 1.8-2.2 mm in a 50 mm square bin: a bed about 3-4 layers deep
    assert 0.006 < v["height"] < 0.016
    assert 0.3 < v["phi"] < 0.7
    assert math.isclose(v["rho"], 2650.0 * v["phi"], rel_tol=1e-9)
    # the bin carries the bed's weight once it has settled: m g within 10 %
    frame = soilbin.Log(pour_log).frame()
    weight = (2650.0 * 4.0 / 3.0 * np.pi * frame.radii.astype(float) ** 3).sum() * 9.81
    assert abs(-v["floor"] - weight) < 0.1 * weight, (v["floor"], weight)
    with pytest.raises(soilbin.LogError):
        soilbin.measure(pour_log, {"none": R.series("/soil_resistance", "fx_n", "Max")})
    lax = soilbin.measure(pour_log, {"none": R.series("/soil_resistance", "fx_n", "Max")}, strict=False)
    assert math.isnan(lax["none"])
    with pytest.raises(soilbin.SceneError) as e:
        soilbin.measure(pour_log, {"bad": "Series(topic: \"/x\", field: \"y\", stat: Peak)"})
    assert e.value.field == "responses[bad]"


def test_trial_is_the_same_run(tmp_path):
    params = {"interactions[soil,soil].static_friction": 0.6}
    defs = {"height": R.bed_height(), "phi": R.solid_fraction((-0.02, -0.02, 0.0), (0.02, 0.02, 0.01))}
    kept = tmp_path / "kept.mcap"
    a = soilbin.trial(SCENES / "pour-bin.ron", params, 3, defs, out=kept)
    assert soilbin.measure(kept, defs) == a
    assert soilbin.Log(kept).metadata["soilbin"]["seed"] == "3"
    b = soilbin.trial(SCENES / "pour-bin.ron", params, 3, defs)  # a temporary log
    assert a == b  # same parameters and seed, same bits
    c = soilbin.trial(SCENES / "pour-bin.ron", params, 5, defs)
    assert c != a  # another seed, another bed
    with pytest.raises(soilbin.SceneError):
        soilbin.trial(SCENES / "pour-bin.ron", {"interactions[soil,soil].static_friction": -1.0}, 1, defs)


def test_repose_of_a_heap(tmp_path):
    """`soilbin.repose` against `soilbin repose --json` on the same log."""
    out = tmp_path / "pour.mcap"
    soilbin.run(SCENES / "pour-bin.ron", out=out, end=0.1)
    try:
        angle = soilbin.repose(out)
    except soilbin.LogError as e:
        # a bed in a bin is not a heap: both faces must refuse it alike
        r = subprocess.run([str(BIN), "repose", str(out), "--json"], capture_output=True, text=True)
        assert r.returncode != 0, (str(e), r.stdout)
        return
    import json

    cli_angle = json.loads(cli("repose", out, "--json").stdout)["angle_deg"]
    assert math.isclose(angle, cli_angle, rel_tol=1e-12)


def test_response_helpers_write_campaign_ron():
    assert R.series("/soil_resistance", "fx_n", "AbsMax", angle_deg=(216, 339)) == \
        'Series(topic: "/soil_resistance", field: "fx_n", stat: AbsMax, window: Angle(216.0, 339.0))'
    assert R.angle_of_repose(plate_z=0.0) == "AngleOfRepose(plate_z: Some(0.0))"
    assert R.bed_height(first=True) == "BedHeight(first: true)"
    with pytest.raises(ValueError):
        R.series("/t", "f", "Peak")
    with pytest.raises(ValueError):
        R.bulk_density((0, 0), (1, 1, 1))


def test_version():
    assert soilbin.__version__ == cli("--version").stdout.split()[-1]


def test_ctrl_c_stops_the_run_and_keeps_the_log(tmp_path):
    """A real SIGINT to a Python process inside soilbin.run: KeyboardInterrupt is raised within a
    fraction of a second, and the log is finished and readable."""
    import signal
    import sys
    import time

    out = tmp_path / "sigint.mcap"
    script = (
        "import soilbin, sys\n"
        "try:\n"
        f"    soilbin.run({str(SCENES / 'heap-small.ron')!r}, out={str(out)!r}, threads=1,\n"
        "                progress=lambda p: print('t', p['time_s'], flush=True))\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True); sys.exit(3)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    for line in p.stdout:  # wait until the run is under way
        if line.startswith("t ") and float(line.split()[1]) > 0.01:
            break
    sent = time.time()
    p.send_signal(signal.SIGINT)
    rest = p.stdout.read()
    assert p.wait(timeout=60) == 3, rest
    assert time.time() - sent < 10
    assert "interrupted" in rest
    log = soilbin.Log(out)
    assert log.damage is None
    # stopped where the signal came, not at the scene's end (1.0 s)
    assert 0.01 < log.checkpoints()[-1]["time_s"] < 0.5


def test_tine_models_meet_rankine_and_order_as_the_rust_tests_say():
    # a smooth vertical face: Rankine's K_p γ d² w / 2 in the plane and on the log spiral
    inputs = dict(width_m=1.0, depth_m=0.2, friction_angle_deg=30.0, interface_angle_deg=0.0,
                  bulk_density_kg_m3=1500.0)
    kp = math.tan(math.radians(60.0)) ** 2
    rankine = 0.5 * kp * 1500.0 * 9.81 * 0.2**2
    for model in ("wedge_2d", "log_spiral"):
        f = soilbin.tine_forces(model, **inputs)
        assert f["draft_n"] == pytest.approx(rankine, rel=1e-6), (model, f)
    # a rough face: the curve below the plane, the narrow tine above its centre
    rough = dict(inputs, interface_angle_deg=20.0, width_m=0.06)
    plane = soilbin.tine_forces("wedge_2d", **rough)
    curve = soilbin.tine_forces("log_spiral", **rough)
    tine = soilbin.tine_forces("log_spiral_tine", **rough)
    assert curve["draft_n"] < plane["static_draft_n"]
    assert tine["draft_n"] > curve["draft_n"]
    # the inertial term of the planar tine is quadratic in speed
    slow = soilbin.tine_forces("mckyes_ali", **rough, speed_m_s=1.0)
    fast = soilbin.tine_forces("mckyes_ali", **rough, speed_m_s=2.0)
    assert fast["draft_n"] - slow["draft_n"] == pytest.approx(3.0 * slow["speed2_coefficient"])
    # Godwin & O'Dogherty: the curved centre on wider crescents (w + d(2m+1)/3 against McKyes &
    # Ali's w + 2md/3) above the log-spiral tine, its inertia on w + 0.6 d below McKyes & Ali's
    go = soilbin.tine_forces("godwin_odogherty", **rough, speed_m_s=1.0)
    assert go["static_draft_n"] > tine["draft_n"]
    assert go["speed2_coefficient"] < slow["speed2_coefficient"]
    assert go["draft_n"] == pytest.approx(go["static_draft_n"] + go["speed2_coefficient"])


def test_tine_models_name_a_bad_input():
    with pytest.raises(ValueError, match="depth_m is -0.1"):
        soilbin.tine_forces("wedge_2d", width_m=0.06, depth_m=-0.1, friction_angle_deg=30.0,
                            interface_angle_deg=20.0, bulk_density_kg_m3=1500.0)
    with pytest.raises(ValueError, match="expected"):
        soilbin.tine_forces("plough", width_m=0.06, depth_m=0.1, friction_angle_deg=30.0,
                            interface_angle_deg=20.0, bulk_density_kg_m3=1500.0)
